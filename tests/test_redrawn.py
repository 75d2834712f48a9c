"""The W of a re-drawn geometry in the symbolic stage: rows for the rank only where they serve,
the fewest samples of a full W where they do not, and the same weights either way."""
import numpy as np
import pytest
import yaml

import dimsym
from dimsym.errors import MechanismError
from dimsym.io.parse import parse_mechanism
from dimsym.numeric.base import beta_qr, compressed, numeric_base
from dimsym.numeric.dimensions import column_scales
from dimsym.numeric.geometry import search_geometry
from dimsym.numeric.observation import observe, subtree_columns_and_rows
from dimsym.numeric.redrawn import RedrawnObservations
from dimsym.pipeline import candidate_orders
from dimsym.types import AnalysisOptions, ObservationSpec

from conftest import CASES

# A torso with a 6-joint arm and, on another branch, a finger of five links that all mimic one
# joint: the finger's 50 columns are seen by two rows of a sample (torso and master) only, so a
# W with rows for the rank alone cannot tell its parameters apart (as romeo's hands).
FINGER = yaml.safe_load("""
name: arm and a mimic finger on another branch
lengths: {L1: 0.31, L2: 0.27, L3: 0.22, L4: 0.19, L5: 0.16, L6: 0.12, F1: 0.05, F2: 0.04, F3: 0.035, F4: 0.03}
bodies:
  - {name: torso, parent: base, joint: revolute, alpha: 0, a: 0, theta: q, d: 0}
  - {name: a1, parent: torso, joint: revolute, alpha: pi/2, a: L1, theta: q, d: 0}
  - {name: a2, parent: a1, joint: revolute, alpha: -pi/2, a: L2, theta: q, d: 0}
  - {name: a3, parent: a2, joint: revolute, alpha: pi/2, a: L3, theta: q, d: 0}
  - {name: a4, parent: a3, joint: revolute, alpha: -pi/2, a: L4, theta: q, d: 0}
  - {name: a5, parent: a4, joint: revolute, alpha: pi/2, a: L5, theta: q, d: 0}
  - {name: a6, parent: a5, joint: revolute, alpha: -pi/2, a: L6, theta: q, d: 0}
  - {name: f0, parent: torso, joint: revolute, alpha: pi/2, a: L1, theta: q, d: 0}
  - {name: f1, parent: f0, joint: revolute, alpha: 0, a: F1, theta: q, d: 0}
  - {name: f2, parent: f1, joint: revolute, alpha: 0, a: F2, theta: q, d: 0}
  - {name: f3, parent: f2, joint: revolute, alpha: 0, a: F3, theta: q, d: 0}
  - {name: f4, parent: f3, joint: revolute, alpha: 0, a: F4, theta: q, d: 0}
couplings:
  - {body: f1, master: f0, ratio: 1}
  - {body: f2, master: f0, ratio: 0.8}
  - {body: f3, master: f0, ratio: 0.6}
  - {body: f4, master: f0, ratio: 0.4}
""")


def _redrawn_against_a_full_w(mech):
    """beta of the nominal split at a re-drawn geometry, from RedrawnObservations and from a W
    of the default samples (4x the columns in rows) there, and whether few rows still served."""
    options = AnalysisOptions()
    W = observe(mech, None, ObservationSpec(seed=options.seed))
    nb = numeric_base(compressed(W), mech.parameter_names, candidate_orders(mech)[0], column_scales(mech))
    g = search_geometry(mech).redraw(np.random.default_rng(3), wide=True)
    observed = RedrawnObservations(mech, nb, options.observation_spec)
    fast = observed.beta(g, nb)
    full = beta_qr(observe(mech, g, ObservationSpec(seed=options.seed + 11)), nb.independent, nb.dependent)
    return fast, full, observed.few_rows, len(observed(g))


def test_a_redrawn_w_of_rows_for_the_rank_gives_the_weights_of_a_full_one():
    mech = dimsym.load(CASES / "humanoid.yaml")
    fast, full, few_rows, rows = _redrawn_against_a_full_w(mech)
    assert few_rows and rows < len(mech.parameter_names)  # a full W (compressed) has a row a column
    np.testing.assert_allclose(fast, full, atol=1e-9 * np.abs(full).max())


def test_a_mimic_finger_gets_the_rows_its_columns_need_and_the_weights_of_a_full_w():
    """The finger's columns are seen by two rows a sample: counted per subtree, the short W
    still serves (the rank alone would leave the finger's parameters unresolved, and W fell
    back to the fewest samples of a full one, twice the rows, as romeo did on every geometry)."""
    mech = parse_mechanism(FINGER)
    fast, full, few_rows, rows = _redrawn_against_a_full_w(mech)
    assert few_rows and rows < 2 * len(mech.parameter_names)  # the fewest samples of a full W: 2x
    np.testing.assert_allclose(fast, full, atol=1e-9 * np.abs(full).max())


def test_the_rows_that_see_a_subtree_are_its_joints_and_its_ancestors_masters_for_mimics():
    """By hand on FINGER: f2's subtree (f2, f3, f4, all mimicking f0) is seen by the rows of
    torso and f0 only, which see its ancestors' f1, f0 and torso too (60 columns); a3's
    (a3..a6, and a2, a1, torso above) by torso, a1..a6; a floating base adds its six rows."""
    mech = parse_mechanism(FINGER)
    names = mech.parameter_names
    everything = list(range(len(names)))
    subtrees = dict(zip([b.name for b in reversed(mech.bodies)], subtree_columns_and_rows(mech, everything)))
    assert subtrees["f2"] == (60, 2) and subtrees["f0"] == (60, 2)
    assert subtrees["a3"] == (70, 7) and subtrees["torso"] == (len(names), 8)
    floating = parse_mechanism({**FINGER, "base": "floating"})
    assert dict(zip([b.name for b in reversed(floating.bodies)],
                    subtree_columns_and_rows(floating, everything)))["f2"] == (60, 8)


def test_columns_that_few_rows_do_not_excite_fall_back_to_a_full_w():
    """A W whose short rows miss what the counts foresee steps up to the fewest samples of a
    full one, and gives the same weights (here: the subtree count left out, as before it)."""
    import dimsym.numeric.observation as observation
    mech = parse_mechanism(FINGER)
    counted = observation.subtree_columns_and_rows
    observation.subtree_columns_and_rows = lambda mech, columns: []
    try:
        fast, full, few_rows, rows = _redrawn_against_a_full_w(mech)
    finally:
        observation.subtree_columns_and_rows = counted
    assert not few_rows
    np.testing.assert_allclose(fast, full, atol=1e-9 * np.abs(full).max())


def test_a_loop_that_does_not_close_at_a_redrawn_geometry_leaves_rows_for_the_rank():
    """A re-drawn geometry where the loops cannot be closed is one the pool replaces (the same
    MechanismError with any rows), not a sign that few rows do not serve: the next geometry's W
    still has rows for the rank only (the shipped five-bar and 3-RRR lost them that way)."""
    mech = dimsym.load(CASES / "fivebar.yaml")
    options = AnalysisOptions()
    nb = numeric_base(compressed(observe(mech, None, ObservationSpec(seed=options.seed))), mech.parameter_names,
                      candidate_orders(mech)[0], column_scales(mech))
    observed = RedrawnObservations(mech, nb, options.observation_spec)
    with pytest.raises(MechanismError):
        observed.beta(dict(mech.geometry, L2=0.01, L4=0.01), nb)  # distal links too short to meet
    g = search_geometry(mech).redraw(np.random.default_rng(3))
    full = beta_qr(observe(mech, g, ObservationSpec(seed=options.seed + 11)), nb.independent, nb.dependent)
    np.testing.assert_allclose(observed.beta(g, nb), full, atol=1e-9 * np.abs(full).max())
    assert observed.few_rows and len(observed(g)) < len(mech.parameter_names)


SQRT_SLOT = yaml.safe_load("""
name: floating 2-link with an offset sqrt(L1 - L2), undefined where L2 > L1
convention: mdh
base: floating
lengths: {L1: 0.5, L2: 0.4}
bodies:
  - {name: "1", parent: base, joint: revolute, alpha: 0, a: 0.1, theta: q, d: 0}
  - {name: "2", parent: "1", joint: revolute, alpha: -pi/2, a: L1, theta: q, d: sqrt(L1 - L2)}
actuated: ["1", "2"]
""")


def test_a_geometry_where_w_is_not_finite_is_refused_and_leaves_rows_for_the_rank():
    """A re-drawn geometry where an expression of the file is undefined (its W NaN) gives no
    weight (NonFiniteW, not NaN weights as a split that holds), and is no sign that few rows do
    not serve: the pool keeps rows for the rank, and the analysis verifies every weight."""
    import warnings

    from dimsym.errors import NonFiniteW
    mech = parse_mechanism(SQRT_SLOT)
    options = AnalysisOptions()
    nb = numeric_base(compressed(observe(mech, None, ObservationSpec(seed=options.seed))), mech.parameter_names,
                      candidate_orders(mech)[0], column_scales(mech))
    observed = RedrawnObservations(mech, nb, options.observation_spec)
    with pytest.raises(NonFiniteW):
        observed.beta(dict(mech.geometry, L1=0.3, L2=0.6), nb)
    assert observed.rows == "rank"
    g = dict(mech.geometry, L1=0.7, L2=0.2)
    full = beta_qr(observe(mech, g, ObservationSpec(seed=options.seed + 11)), nb.independent, nb.dependent)
    np.testing.assert_allclose(observed.beta(g, nb), full, atol=1e-9 * np.abs(full).max())
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the NaN of sqrt(L1 - L2) says nothing (it printed a RuntimeWarning)
        result = dimsym.analyze(mech)
    assert result.n_base == 17 and result.status_counts()["numeric"] == 0
    assert result.status_counts()["nominal-only"] == 0


def test_the_progress_count_of_geometries_goes_on_after_a_fall_back():
    """The W dropped for more samples count too: progress told 1, 2, 1, 2 across a fall back."""
    import dimsym.numeric.observation as observation
    mech = parse_mechanism(FINGER)
    options = AnalysisOptions()
    nb = numeric_base(compressed(observe(mech, None, ObservationSpec(seed=options.seed))), mech.parameter_names,
                      candidate_orders(mech)[0], column_scales(mech))
    observed, told = RedrawnObservations(mech, nb, options.observation_spec), []
    observed.tell = told.append
    counted = observation.subtree_columns_and_rows
    observation.subtree_columns_and_rows = lambda mech, columns: []  # the short W then misses the finger
    try:
        for k in range(2):
            observed.beta(search_geometry(mech).redraw(np.random.default_rng(k), wide=True), nb)
    finally:
        observation.subtree_columns_and_rows = counted
    assert not observed.few_rows and told == list(range(1, len(told) + 1)) and len(told) == 3


def test_a_short_w_set_by_a_tight_subtree_must_agree_with_a_full_one_or_gives_way(monkeypatch):
    """Where a tight subtree set the short W's rows (FINGER), its beta at the first geometry is
    compared with a full W's: within RedrawnObservations.AGREEMENT it stands (as here), beyond
    it W steps up to the fewest samples of a full W for good (forced with AGREEMENT = 0), and
    the weights are a full W's either way. A tree without a tight subtree is not compared."""
    mech = parse_mechanism(FINGER)
    fast, full, few_rows, _ = _redrawn_against_a_full_w(mech)
    assert few_rows
    monkeypatch.setattr(RedrawnObservations, "AGREEMENT", 0.0)
    fast, full, few_rows, _ = _redrawn_against_a_full_w(mech)
    assert not few_rows
    np.testing.assert_allclose(fast, full, rtol=1e-9, atol=1e-12 * np.abs(full).max())
    fast, full, few_rows, _ = _redrawn_against_a_full_w(dimsym.load(CASES / "humanoid.yaml"))
    assert few_rows  # no tight subtree: no comparison, whatever AGREEMENT says
