"""The friction offset FO<b> (options.friction: [..., offset]): a constant torque at each joint.
Its column is checked against pinocchio's RNEA plus the offsets (not dimsym's regressor), in
the dynamic and the hg observations alike, and it is its own base parameter where nothing
else makes a constant torque at its joint."""
import numpy as np
import pytest
from test_regressor import open_chain_check

import dimsym
from dimsym.errors import InputError
from dimsym.numeric.model import build_model
from dimsym.numeric.observation import observation_matrix, random_samples

from conftest import CASES


def with_offset(case: str, write_case, kinds="[viscous, coulomb, offset]") -> dimsym.Result:
    text = (CASES / case).read_text()
    assert "friction: [viscous, coulomb]" in text
    return dimsym.analyze(write_case(text.replace("friction: [viscous, coulomb]", f"friction: {kinds}")))


@pytest.mark.parametrize("case", ["planar3r_friction.yaml", "puma560_friction.yaml", "torso_two_arms_friction.yaml"])
def test_offsets_are_their_own_base_parameters_and_the_regressor_is_rnea_plus_offsets(case, write_case):
    plain = dimsym.analyze(CASES / case)
    result = with_offset(case, write_case)
    mech = result.mechanism
    offsets = [f"FO{b}" for b in mech.joint_parameter_bodies]
    assert set(offsets) <= set(mech.parameter_names) and result.n_base == plain.n_base + len(offsets)
    for name in offsets:
        assert str(result.expressions[name]) == name
    assert open_chain_check(result, seed=5) < 1e-9


def test_the_hg_observation_sees_the_offsets_as_the_dynamic_one(write_case):
    """FO joins the gravity rows of hg (the torque at rest): the same base set either way,
    also on the SCARA, whose vertical prismatic joint with armature makes a constant force of
    its own (there FO3 regroups with inertial parameters)."""
    for case in ("planar3r_friction.yaml", "scara_friction.yaml"):
        text = (CASES / case).read_text().replace("friction: [viscous, coulomb]",
                                                  "friction: [viscous, coulomb, offset]")
        path = write_case(text, name=case)
        dynamic = dimsym.analyze(path)
        hg = dimsym.analyze(path, observation="hg")
        assert hg.n_base == dynamic.n_base
        assert [p.lead for p in hg.base_parameters] == [p.lead for p in dynamic.base_parameters]


def test_the_offset_column_is_a_constant_torque(write_case):
    result = with_offset("planar3r_friction.yaml", write_case)
    mech = result.mechanism
    model = build_model(mech)
    rng = np.random.default_rng(1)
    samples = random_samples(model, 4, rng)
    W = observation_matrix(model, samples)
    for b in mech.actuated:
        column = W[:, mech.parameter_names.index(f"FO{b}")].reshape(4, -1)
        expected = np.zeros((4, len(mech.actuated)))
        expected[:, model.v_index(b)] = 1.0
        np.testing.assert_array_equal(column, expected)


def test_friction_true_still_means_viscous_and_coulomb_and_a_wrong_kind_is_named(write_case):
    text = (CASES / "planar3r_friction.yaml").read_text()
    mech = dimsym.load(write_case(text.replace("friction: [viscous, coulomb]", "friction: true")))
    assert mech.options.friction == ("viscous", "coulomb")
    with pytest.raises(InputError, match="viscous, coulomb, offset"):
        dimsym.load(write_case(text.replace("friction: [viscous, coulomb]", "friction: [offset, stiction]")))


def test_theorem_5_takes_the_offsets_as_they_are_and_refuses_where_they_may_regroup(write_case):
    """--method mlc1994: on the PUMA 560 with offsets the closed-form set has FO<b> = FO<b>, the
    default method's; the SCARA with armature (a vertical prismatic joint) is refused, since
    there FO3 regroups with the masses (test above)."""
    from dimsym.errors import MechanismError
    path = write_case((CASES / "puma560_friction.yaml").read_text()
                      .replace("friction: [viscous, coulomb]", "friction: [viscous, coulomb, offset]"))
    closed, default = dimsym.analyze(path, method="mlc1994"), dimsym.analyze(path)
    assert closed.n_base == default.n_base
    for b in closed.mechanism.actuated:
        assert str(closed.expressions[f"FO{b}"]) == f"FO{b}"
    scara = write_case((CASES / "scara_friction.yaml").read_text()
                       .replace("friction: [viscous, coulomb]", "friction: [viscous, coulomb, offset]"), "scara.yaml")
    with pytest.raises(MechanismError, match="friction offset"):
        dimsym.analyze(scara, method="mlc1994")
