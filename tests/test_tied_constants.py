"""Equal named constants tied by default: only those the nominal rank needs equal, each
group checked against W computed here at geometries that keep the tie and that part it."""
import numpy as np
import pytest

import dimsym
from dimsym.checks.verify import check_result
from dimsym.io.parse import load
from dimsym.numeric.base import numeric_rank
from dimsym.numeric.dimensions import column_scales
from dimsym.numeric.observation import observe
from dimsym.types import ObservationSpec

CASE = """name: RPRR, joint 3 coaxial with joint 1 where B1 = B2; L4 only happens to share their value
gravity: [0, 0, -9.81]
lengths: {L1: 0.2, B1: 0.04, B2: 0.04, L4: 0.04}
bodies:
  - {name: "1", parent: base, joint: revolute, origin: {xyz: [L1, 0, 0]}}
  - {name: "2", parent: "1", joint: prismatic, origin: {xyz: [0, B1, 0]}}
  - {name: "3", parent: "2", joint: revolute, origin: {xyz: [0, ROW3, 0]}}
  - {name: "4", parent: "3", joint: revolute, origin: {xyz: [L4, 0, 0], rpy: [pi/2, 0, 0]}}
"""


def _rank(mech, geometry) -> int:
    return numeric_rank(
        observe(mech, geometry, ObservationSpec(seed=0, observation="dynamic", part="full")), column_scales(mech)
    )[0]


@pytest.mark.parametrize("row3", ["-B2", "B1 - B2 - B1"])  # a bare name, and a slot that the tie makes -B1
def test_a_constant_that_only_shares_the_value_is_not_tied(write_case, row3):
    mech = load(write_case(CASE.replace("ROW3", row3)))
    result = dimsym.analyze(mech, redraws=2)
    assert [sorted(g) for g in result.mechanism.tied] == [["B1", "B2"]]
    assert "L4**2*M4" in str(result.expressions["ZZR3"])  # L4 stays L4
    # W computed here: B1 = B2 keeps the nominal rank, parting them raises it; L4 may move
    nominal = _rank(mech, mech.geometry)
    assert _rank(mech, {**mech.geometry, "B1": 0.06, "B2": 0.06, "L4": 0.3}) == nominal
    assert _rank(mech, {**mech.geometry, "B1": 0.06, "B2": 0.05}) > nominal
    assert check_result(mech, result.to_dict()).ok


def test_a_row_difference_that_a_tie_makes_zero_is_structural(write_case):
    """`B1 - B2` tied is 0: no quantity of the search is left standing for it (it crashed)."""
    text = CASE.replace("ROW3", "-B2").replace('origin: {xyz: [0, B1, 0]}', 'origin: {xyz: [0, B1 - B2, L1]}')
    mech = load(write_case(text))
    result = dimsym.analyze(mech, redraws=2)
    assert not result.unresolved and check_result(mech, result.to_dict()).ok


def test_opposite_signs_are_written_with_their_minus(write_case):
    text = CASE.replace("B2: 0.04", "B2: -0.04").replace("ROW3", "B2")
    result = dimsym.analyze(load(write_case(text)), redraws=2)
    assert "B1 = -B2" in result.warnings[0]
    np.testing.assert_allclose(result.mechanism.lengths["B1"], 0.04)
