"""Which candidate splits the pipeline analyses: each phi2 once (two priority orders that give
the same dependent parameters give the same weights); and what it says of the weights of the
one chosen that stay numeric."""
import dataclasses
import math

import dimsym
from dimsym import pipeline
from dimsym.checks.verify import check_result
from dimsym.numeric.base import compressed, greedy_split
from dimsym.numeric.observation import observe
from dimsym.pipeline import tilted_axes_note
from dimsym.types import ObservationSpec, Status

from conftest import CASES


def test_each_dependent_set_is_analysed_once(monkeypatch):
    """Without sums the PUMA 560's classical split leaves weights numeric, so the other orders
    are tried; of its four orders two give the same phi2 (greedy_split on W, here), and the
    symbolic stage runs once for each distinct one. The set chosen is still a correct base set."""
    mech = dimsym.load(CASES / "puma560.yaml")
    nb, _ = pipeline.numeric_stage(mech)
    W = compressed(observe(mech, None, ObservationSpec(seed=0)))
    distinct = {frozenset(greedy_split(W, [k for k in order if k not in nb.no_effect])[1])
                for order in pipeline.candidate_orders(mech)}
    assert len(distinct) < len(pipeline.candidate_orders(mech))
    analysed = []
    stage = pipeline._symbolic_stage
    monkeypatch.setattr(pipeline, "_symbolic_stage",
                        lambda mech, split, *args: analysed.append(frozenset(split.dependent)) or
                        stage(mech, split, *args))
    result = dimsym.analyze(mech, sums=False)
    assert sorted(analysed, key=sorted) == sorted(distinct, key=sorted)
    assert result.settings["split"] != "classical"
    assert check_result(result.mechanism, result.to_dict()).ok


def test_another_split_of_more_weights_than_the_bound_is_not_analysed(monkeypatch):
    """The PUMA 560 without sums tries its other splits; with SPLIT_RETRY_WEIGHTS between the
    smallest and the largest weight count of those, the larger ones are not analysed (each
    would cost more than the classical one did) and the smaller ones are."""
    mech = dimsym.load(CASES / "puma560.yaml")
    nb, _ = pipeline.numeric_stage(mech)
    W = compressed(observe(mech, None, ObservationSpec(seed=0)))
    others = [s for s in (pipeline.split_by(W, nb, o) for o in pipeline.candidate_orders(mech)[1:]) if s is not None]
    counts = {frozenset(s.dependent): pipeline.weight_count(s, W) for s in others}
    counts.pop(frozenset(nb.dependent), None)
    assert len(set(counts.values())) > 1
    bound = min(counts.values())
    monkeypatch.setattr(pipeline, "SPLIT_RETRY_WEIGHTS", max(bound, pipeline.weight_count(nb, W)))
    analysed = []
    stage = pipeline._symbolic_stage
    monkeypatch.setattr(pipeline, "_symbolic_stage",
                        lambda mech, split, *args: analysed.append(frozenset(split.dependent)) or
                        stage(mech, split, *args))
    dimsym.analyze(mech, sums=False)
    limit = pipeline.SPLIT_RETRY_WEIGHTS
    assert analysed[0] == frozenset(nb.dependent)
    assert set(analysed[1:]) == {d for d, n in counts.items() if n <= limit}
    assert any(n > limit for n in counts.values())

TILTED = """
name: a chain with a tilted joint axis
gravity: [0, 0, -9.81]
lengths: {L1: 0.31, L2: 0.27, L3: 0.22}
bodies:
  - {name: b1, parent: base, joint: revolute, origin: {xyz: [0, 0, L1]}}
  - {name: b2, parent: b1, joint: revolute, origin: {xyz: [L2, 0, 0]}, axis: [AX, 0, AZ]}
  - {name: b3, parent: b2, joint: revolute, origin: {xyz: [L3, 0, 0]}, axis: [0, 1, 0]}
"""


def test_weights_across_a_tilted_axis_are_verified_with_the_file_s_numbers(write_case):
    """b2 turns about (sin t, 0, cos t) with t = 0.3 rad written as numbers: every weight is
    verified, its coefficients those numbers, and nothing is said; a weight left numeric
    across b2 would be counted in a warning naming b2 (tilted_axes_note)."""
    tilted = TILTED.replace("AX", repr(math.sin(0.3))).replace("AZ", repr(math.cos(0.3)))
    result = dimsym.analyze(write_case(tilted))
    assert result.status_counts()["numeric"] == 0
    assert not [w for w in result.warnings if "off the coordinate axes" in w]
    assert check_result(result.mechanism, result.to_dict()).ok
    across = [(p, t) for p in result.base_parameters for t in p.terms if t.parameter.endswith("b3") and
              p.lead.endswith("b2") and t.weight != 1]
    assert across
    p, t = across[0]
    numeric = dataclasses.replace(t, status=Status.NUMERIC)
    marked = dataclasses.replace(p, terms=tuple(numeric if u is t else u for u in p.terms))
    params = [marked if q is p else q for q in result.base_parameters]
    note = tilted_axes_note(result.mechanism, params)
    assert len(note) == 1 and note[0].startswith("1 numeric weights") and "(b2)" in note[0]
    aligned = dimsym.analyze(write_case(TILTED.replace("AX", "0").replace("AZ", "1"), "aligned.yaml"))
    assert aligned.status_counts()["numeric"] == 0
    assert not tilted_axes_note(aligned.mechanism, list(aligned.base_parameters))

def test_other_splits_are_skipped_when_every_numeric_weight_runs_through_a_coupling(write_case):
    """The mimic gripper: a numeric weight between the motor and the coupled tip is a quotient
    of the coupling (another split keeps it so), one between the two wrist links is not; the
    other splits are skipped only when every numeric weight is of the first kind, and none is
    nominal-only. A mechanism without couplings never skips them on this account."""
    from test_coupled_trees import GRIPPER

    from dimsym.pipeline import _numeric_through_couplings, numeric_stage
    from dimsym.types import Status, Term
    mech = dimsym.load(write_case(GRIPPER))
    nb, _ = numeric_stage(mech)
    names = mech.parameter_names

    def pair(lead_body: str, dependent_body: str) -> tuple[int, int]:
        a = next(i for i, k in enumerate(nb.independent) if names[k].endswith(lead_body))
        b = next(j for j, k in enumerate(nb.dependent) if names[k].endswith(dependent_body))
        return a, b

    def term(status):
        return Term("", 0.5, 0.5, 0, status)

    through, beside = pair("motor", "tip"), pair("wrist1", "wrist2")
    assert _numeric_through_couplings(mech, nb, {through: term(Status.NUMERIC), beside: term(Status.VERIFIED)})
    assert not _numeric_through_couplings(mech, nb, {through: term(Status.NUMERIC), beside: term(Status.NUMERIC)})
    assert not _numeric_through_couplings(mech, nb, {through: term(Status.NUMERIC), beside: term(Status.NOMINAL_ONLY)})
    assert not _numeric_through_couplings(mech, nb, {through: term(Status.VERIFIED)})
    plain = dimsym.load(CASES / "puma560.yaml")
    nb_plain, _ = numeric_stage(plain)
    assert not _numeric_through_couplings(plain, nb_plain, {(0, 0): term(Status.NUMERIC)})
