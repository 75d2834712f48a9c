"""The samples of a nominal W count the rows that see each subtree: a hand of mimic fingers
is seen by the rows of its master and its ancestors only, whatever rows the rest of the tree
adds, so a count from the whole tree's rows can leave W short of its rank (a wrong base set
that `dimsym check`, observing as many samples, would confirm)."""
import numpy as np

from dimsym.io.parse import parse_mechanism
from dimsym.numeric.base import beta_qr, compressed, numeric_base, numeric_rank
from dimsym.numeric.dimensions import column_scales
from dimsym.numeric.geometry import search_geometry
from dimsym.numeric.model import build_model
from dimsym.numeric.observation import default_sample_count, minimum_sample_count, observe
from dimsym.numeric.redrawn import RedrawnObservations
from dimsym.pipeline import candidate_orders
from dimsym.types import AnalysisOptions, ObservationSpec


def _finger_and_leg(fingers: int = 10, leg: int = 20) -> dict:
    """A root joint carrying a finger of `fingers` links that all mimic its first (100 columns
    seen by two rows of a sample: the root's and the master's) and a leg of `leg` joints of
    which only the last has mass (rows with almost no columns: the whole tree looks loose)."""
    lengths = {"T0": 0.3, "H": 0.2}
    bodies = [{"name": "t0", "parent": "base", "joint": "revolute", "alpha": 0, "a": 0, "theta": "q", "d": 0},
              {"name": "f0", "parent": "t0", "joint": "revolute", "alpha": "pi/2", "a": "T0", "theta": "q", "d": "H"}]
    couplings = []
    for f in range(1, fingers):
        lengths[f"F{f}"] = 0.03 + 0.007 * f
        bodies.append({"name": f"f{f}", "parent": f"f{f - 1}", "joint": "revolute", "alpha": 0, "a": f"F{f}",
                       "theta": "q", "d": 0})
        couplings.append({"body": f"f{f}", "master": "f0", "ratio": round(1.0 - 0.07 * f, 3)})
    parent = "t0"
    for k in range(leg):
        lengths[f"G{k}"] = 0.1 + 0.01 * k
        bodies.append({"name": f"g{k}", "parent": parent, "joint": "revolute", "alpha": "pi/2" if k % 2 else "-pi/2",
                       "a": f"G{k}", "theta": "q", "d": 0, **({"massless": True} if k < leg - 1 else {})})
        parent = f"g{k}"
    return {"name": "a mimic finger and a massless leg", "lengths": lengths, "bodies": bodies, "couplings": couplings}


def test_the_default_w_of_a_tight_subtree_has_the_rank_of_a_w_of_many_more_samples():
    assert _default_and_many_rank(parse_mechanism(_finger_and_leg()), "dynamic") == (72, 72)  # 72: 120 or 480 states


def test_the_default_hg_w_of_a_tight_subtree_has_the_rank_of_a_w_of_many_more_samples():
    """hg: 10 configurations gave rank 50 (5 rows a configuration see the finger)."""
    assert _default_and_many_rank(parse_mechanism(_finger_and_leg()), "hg") == (72, 72)


def test_the_hg_counts_give_each_subtree_rows_for_its_columns():
    """By hand: t0's and f0's coordinates see the finger's and t0's 110 columns in the 3 entries
    of H and 2 of tau_g between them, and 44 of the gravity part in those 2: rows >= 2x those."""
    model = build_model(parse_mechanism(_finger_and_leg()))
    assert default_sample_count(model, "hg") == 44 and default_sample_count(model, "hg", "gravity") == 44


def _default_and_many_rank(mech, observation):
    """The rank of W at the default samples and at 4x as many (nothing else depends on them)."""
    scales = column_scales(mech)
    n = default_sample_count(build_model(mech), observation)
    return tuple(
        numeric_rank(
            compressed(observe(mech, None, ObservationSpec(samples=s, seed=0, observation=observation))), scales
        )[0]
        for s in (None, 4 * n)
    )


def test_the_sample_counts_give_each_subtree_rows_for_its_columns():
    """By hand: the rows of t0 and f0 alone, 2 a state, see the finger's 100 columns and t0's
    10: the default W has twice as many rows for them, the fewest as many."""
    model = build_model(parse_mechanism(_finger_and_leg()))
    assert default_sample_count(model) == 110 and minimum_sample_count(model) == 55


def _hand_under_a_short_torso(links: int = 8) -> dict:
    """Two joints (r, r2), a master m0 on r2 with `links` mimic links, and one plain joint a0
    on r2: the hand's columns, with those of r and r2 above it, are seen by 3 rows of 4."""
    lengths = {"R0": 0.25, "A0": 0.2, "H0": 0.1, "D0": 0.05}
    bodies = [{"name": "r", "parent": "base", "joint": "revolute", "alpha": "pi/2", "a": 0, "theta": "q", "d": 0},
              {"name": "r2", "parent": "r", "joint": "revolute", "alpha": "pi/2", "a": "R0", "theta": "q", "d": 0},
              {"name": "a0", "parent": "r2", "joint": "revolute", "alpha": "-pi/2", "a": "A0", "theta": "q", "d": 0},
              {"name": "m0", "parent": "r2", "joint": "revolute", "alpha": "pi/2", "a": "H0", "theta": "q", "d": "D0"}]
    couplings = []
    for f in range(links):
        lengths[f"F{f}"] = 0.03 + 0.005 * f
        bodies.append({"name": f"f{f}", "parent": "m0" if f == 0 else f"f{f - 1}", "joint": "revolute",
                       "alpha": "pi/2" if f % 3 == 2 else 0, "a": f"F{f}", "theta": "q", "d": 0})
        couplings.append({"body": f"f{f}", "master": "m0", "ratio": round(0.95 - 0.11 * f, 3)})
    return {"name": "a mimic hand under a short torso", "lengths": lengths, "bodies": bodies, "couplings": couplings}


def test_the_rows_of_a_subtree_count_its_ancestors_columns_and_the_short_w_serves():
    """The rows that see the hand see r's and r2's columns too (their joints are among them):
    counted without those, the hand was within 1.2x of the whole tree's columns per row, the
    short W missed the split at every re-drawn geometry and fell back to twice the columns
    in rows; counted with them, it holds, and gives the weights of a W of 4x the columns in rows."""
    mech = parse_mechanism(_hand_under_a_short_torso())
    options = AnalysisOptions()
    nb = numeric_base(compressed(observe(mech, None, ObservationSpec(seed=options.seed))), mech.parameter_names,
                      candidate_orders(mech)[0], column_scales(mech))
    observed = RedrawnObservations(mech, nb, options.observation_spec)
    for seed in (3, 4):
        g = search_geometry(mech).redraw(np.random.default_rng(seed), wide=True)
        fast = observed.beta(g, nb)
        full = beta_qr(observe(mech, g, ObservationSpec(seed=options.seed + 11)), nb.independent, nb.dependent)
        big = np.abs(full) > 1e-9 * np.abs(full).max()
        assert observed.few_rows
        np.testing.assert_allclose(fast[big], full[big], rtol=1e-8)
