"""The loader: the contract's examples load, bad files get one clear message."""
import json
import math

import pytest
import sympy as sp

import dimsym
from dimsym.errors import InputError

TWO_R = """\
name: 2R
convention: mdh
gravity: [0, -9.81, 0]
lengths:
  L1: 0.5
bodies:
  - {name: "1", parent: base, joint: revolute, alpha: 0, a: 0,  theta: q, d: 0}
  - {name: "2", parent: "1",  joint: revolute, alpha: 0, a: L1, theta: q - pi/2, d: 0}
"""


def error_of(write_case, text, name="case.yaml") -> InputError:
    path = write_case(text, name)
    with pytest.raises(InputError) as info:
        dimsym.load(path)
    assert str(path) in str(info.value)
    return info.value


def test_two_r_loads_with_parameter_names_of_the_contract(write_case):
    mech = dimsym.load(write_case(TWO_R))
    assert mech.actuated == ("1", "2")
    assert mech.parameter_names[:10] == ["XX1", "XY1", "XZ1", "YY1", "YZ1", "ZZ1", "MX1", "MY1", "MZ1", "M1"]
    assert len(mech.parameter_names) == 20
    # the offset -pi/2 sits in the joint placement: Rz(-pi/2) after Tx(L1)
    placement = mech.body("2").placement
    assert sp.simplify(placement[0, 3] - sp.Symbol("L1")) == 0
    assert placement[0, 1] == 1 and placement[1, 0] == -1


def test_friction_and_armature_parameters_follow_the_inertial_ones(write_case):
    mech = dimsym.load(write_case(TWO_R + "options: {friction: [viscous, coulomb], armature: true}\n"))
    assert mech.parameter_names[20:] == ["IA1", "FV1", "FC1", "IA2", "FV2", "FC2"]


def test_json_and_toml_read_the_same_schema(write_case):
    import yaml
    data = yaml.safe_load(TWO_R)
    a = dimsym.load(write_case(json.dumps(data), "case.json"))
    toml = 'name = "2R"\nconvention = "mdh"\ngravity = [0, -9.81, 0]\n[lengths]\nL1 = 0.5\n' + "".join(
        f'[[bodies]]\nname = "{b["name"]}"\nparent = "{b["parent"]}"\njoint = "revolute"\n'
        f'alpha = 0\na = "{b["a"]}"\ntheta = "{b["theta"]}"\nd = 0\n' for b in data["bodies"])
    b = dimsym.load(write_case(toml, "case.toml"))
    assert a.parameter_names == b.parameter_names
    assert a.body("2").placement == b.body("2").placement


@pytest.mark.parametrize("edit, key, words", [
    (("alpha: 0, a: L1", "alpha: 0, a: L9"), "bodies[1].a", "unknown name(s) L9"),
    (("joint: revolute, alpha: 0, a: 0,", "joint: hinge, alpha: 0, a: 0,"), "bodies[0].joint", "expected one of"),
    (("theta: q - pi/2, d: 0", "theta: 0, d: q"), "bodies[1].d", "q belongs in 'theta'"),
    (("parent: \"1\"", "parent: \"7\""), "bodies[1].parent", "unknown parent"),
    (("convention: mdh", "convention: khalil"), "convention", "expected mdh or dh"),
    (("gravity: [0, -9.81, 0]", "gravity: [0, -9.81]"), "gravity", "three numbers"),
    (("lengths:", "lenghts:"), "lenghts", "unknown key"),
    (("theta: q - pi/2", "theta: 2*q"), "bodies[1].theta", "q plus a constant offset"),
    # values and names that would break later stages
    (("a: L1", "a: 10**400"), "bodies[1].a", "below 1e+06"),
    (("a: L1", "a: 1e300"), "bodies[1].a", "below 1e+06"),
    (("a: L1", "a: sin(10**400)*L1"), "bodies[1].a", "below 1e+06"),
    (("L1: 0.5", "L1: .nan"), "lengths.L1", "finite"),
    (("L1: 0.5\n", "L1: 0.5\n  lambda: 0.2\n"), "lengths.lambda", "not reserved"),
    (("L1: 0.5\n", "L1: 0.5\n  Float: 0.2\n"), "lengths.Float", "not reserved"),
    (("L1: 0.5\n", "L1: 0.5\n  M2: 0.2\n"), "lengths.M2", "name of a standard parameter"),
])
def test_bad_files_name_the_key_and_what_was_expected(write_case, edit, key, words):
    err = error_of(write_case, TWO_R.replace(*edit, 1))
    assert err.key == key
    assert words in err.expected


def test_yaml_errors_carry_the_line(write_case):
    err = error_of(write_case, TWO_R.replace("a: L1", "a: L9"))
    assert err.line == 8  # the second body row
    syntax = error_of(write_case, TWO_R + "  - {name: [\n")
    assert syntax.line is not None and "not a valid YAML" in syntax.expected


def test_closed_loops_must_name_their_actuated_joints(write_case):
    text = (
        TWO_R + 'closures:\n  - {joint: revolute, a: {body: "2", xyz: [L1, 0, 0]}, b: {body: base, xyz: [L1, 0, 0]}}\n'
    )
    err = error_of(write_case, text)
    assert err.key == "actuated"


def test_clashing_parameter_names_are_refused(write_case):
    text = TWO_R.replace('name: "2", parent: "1"', 'name: "X1", parent: "1"')
    text += '  - {name: "1b", parent: "X1", joint: revolute, alpha: 0, a: 0, theta: q, d: 0}\n'
    err = error_of(write_case, text)  # M + X1 = MX1 would clash with MX of body 1
    assert "MX1" in err.expected


def test_a_regrouped_name_taken_by_a_body_s_own_parameter_is_made_distinct(write_case):
    """A body named R1 owns ZZR1; the regrouped ZZ of body 1 (Khalil's ZZR1) was given that name
    too: two base parameters of one name. The regrouped one is now ZZR_1, every name once, and
    each base parameter's expression is that of its lead."""
    result = dimsym.analyze(write_case("""\
name: planar 2R with a body R1
convention: mdh
gravity: [0, -9.81, 0]
lengths: {L1: 0.5}
bodies:
  - {name: "1", parent: base, joint: revolute, alpha: 0, a: 0, theta: q, d: 0}
  - {name: R1, parent: "1", joint: revolute, alpha: 0, a: L1, theta: q, d: 0}
"""))
    names = [p.name for p in result.base_parameters]
    assert len(set(names)) == len(names) and "ZZR_1" in names and "ZZR1" in names
    lead = {p.name: p.lead for p in result.base_parameters}
    assert lead["ZZR_1"] == "ZZ1" and lead["ZZR1"] == "ZZR1"


def test_a_file_with_nothing_to_identify_is_refused(write_case):
    err = error_of(write_case, TWO_R.replace("d: 0}", "d: 0, massless: true}"))
    assert err.key == "bodies" and "nothing to identify" in err.expected


def test_bare_angles_are_collected_and_the_search_keeps_the_uncovered_ones(write_case):
    """The loader collects every bare angle; the symbolic stage reduces pi/12 and 5*pi/12 (in
    rpy and inside cos of an xyz) to one representative and leaves out pi/2, pi/4 and 2*pi/3,
    covered by rational, sqrt(2) and sqrt(3) factors."""
    from dimsym.numeric.geometry import structural_angles
    text = TWO_R.replace("alpha: 0, a: L1", "alpha: 2*pi/3, a: L1*cos(5*pi/12)") + \
        '  - {name: "3", parent: "2", joint: revolute, origin: {xyz: [L1, 0, 0], rpy: [pi/2, pi/4, -pi/12]}}\n'
    mech = dimsym.load(write_case(text))
    assert {round(a, 9) for a in mech.bare_angles} >= {round(a, 9) for a in (2 * math.pi / 3, 5 * math.pi / 12,
                                                                              math.pi / 2, math.pi / 4, -math.pi / 12)}
    assert structural_angles(mech.bare_angles) == (pytest.approx(math.pi / 12),)


def test_a_huge_integer_is_refused(write_case):
    err = error_of(write_case, TWO_R.replace("a: L1", "a: 1" + "0" * 400))
    assert err.key == "bodies[1].a" and "below 1e+06" in err.expected


@pytest.mark.parametrize("text, words", [("", "the file is empty; expected a mapping with name and bodies"),
                                         ("# only a comment\n", "the file is empty"),
                                         ("[1, 2]\n", "expected a mapping, got a list"),
                                         ("name: x\nbodies:\n  -\n", "expected a mapping, got nothing")])
def test_an_empty_or_misshapen_file_says_what_it_holds(write_case, text, words):
    assert words in str(error_of(write_case, text))
