"""Excitation design (`dimsym excite`): the CSV read back and checked against the limits and the
rest conditions sample by sample, the reported condition number recomputed from the CSV with
dimsym's base regressor and np.linalg.cond, the JSON's coefficients evaluated by the published
formula, limits read from URDF, MJCF and a mechanism file's section, and the CSV identified by
`dimsym identify` after torques from pinocchio's RNEA (not dimsym's regressor) are added."""
import csv
import json
import subprocess
import sys

import numpy as np
import pytest
from test_observation import rnea_torque

import dimsym
from dimsym.errors import MechanismError
from dimsym.identification.excite import ExciteOptions, FourierBasis
from dimsym.identification.excite import excite as excite_mechanism
from dimsym.identification.limits import DEFAULTS, joint_limits
from dimsym.numeric.model import build_model
from dimsym.numeric.regressor import base_regressor, base_values

from conftest import CASES

REST = 1e-3
LIMITS_2R = """
limits:
  "1": {position: [-1.0, 0.5], velocity: 0.8, acceleration: 1.5}
  "2": {velocity: 1.1}
"""


def excite(*args, check=True):
    proc = subprocess.run([sys.executable, "-m", "dimsym.cli", "excite", *map(str, args)], capture_output=True,
                          text=True)
    if check:
        assert proc.returncode == 0, proc.stderr
    return proc


def read_csv(path):
    with open(path) as f:
        rows = list(csv.reader(f))
    return rows[0], np.array(rows[1:], dtype=float)


def signals(header, values, coordinates):
    return {s: values[:, [header.index(f"{s}_{c}") for c in coordinates]] for s in ("q", "qd", "qdd")}


def stacked_condition(mech, x):
    """np.linalg.cond of W_b stacked over every sample, by dimsym's base regressor."""
    W = base_regressor(dimsym.analyze(mech))(x["q"], x["qd"], x["qdd"])
    return np.linalg.cond(W.reshape(-1, W.shape[-1]))


def assert_within(x, limits, coordinates):
    for j, c in enumerate(coordinates):
        lim = limits[c]
        lower, upper = lim["position"]
        assert np.all(x["q"][:, j] >= lower) and np.all(x["q"][:, j] <= upper), c
        assert np.max(np.abs(x["qd"][:, j])) <= lim["velocity"], c
        assert np.max(np.abs(x["qdd"][:, j])) <= lim["acceleration"], c


@pytest.fixture(scope="module")
def planar2r(tmp_path_factory):
    """The planar 2R with a limits section, designed with 3 harmonics (the file, the CSV, the JSON)."""
    folder = tmp_path_factory.mktemp("excite")
    case = folder / "planar2r.yaml"
    case.write_text((CASES / "planar2r.yaml").read_text() + LIMITS_2R)
    excite(case, "-o", folder / "traj.csv", "--json", folder / "traj.json", "--harmonics", 3, "--iterations", 40)
    header, values = read_csv(folder / "traj.csv")
    return case, header, values, json.loads((folder / "traj.json").read_text())


def test_the_csv_respects_every_limit_at_every_sample(planar2r):
    case, header, values, report = planar2r
    assert header == ["t", "q_1", "qd_1", "qdd_1", "q_2", "qd_2", "qdd_2"]
    x = signals(header, values, ("1", "2"))
    # the file's section, else the defaults (joint 2's position and acceleration)
    expected = {"1": {"position": [-1.0, 0.5], "velocity": 0.8, "acceleration": 1.5},
                "2": {"position": [-np.pi, np.pi], "velocity": 1.1,
                      "acceleration": DEFAULTS["revolute"]["acceleration"]}}
    for c in ("1", "2"):
        got = {k: report["limits"][c][k] for k in ("position", "velocity", "acceleration")}
        assert got == expected[c]
    assert report["limits"]["2"]["source"] == {"position": "default", "velocity": "file", "acceleration": "default"}
    assert_within(x, expected, ("1", "2"))
    # the motion uses the room it has: some limit of each joint is nearly reached
    for j, c in enumerate(("1", "2")):
        lim = expected[c]
        use = [np.max(np.abs(x["qd"][:, j])) / lim["velocity"], np.max(np.abs(x["qdd"][:, j])) / lim["acceleration"],
               (np.max(x["q"][:, j]) - lim["position"][0]) / np.diff(lim["position"])[0]]
        assert max(use) > 0.9, (c, use)


def test_rest_at_both_ends_and_the_rows_are_one_trajectory(planar2r):
    _, header, values, report = planar2r
    t = values[:, 0]
    assert t[0] == 0 and t[-1] == pytest.approx(10.0) and len(t) == 1001 == report["trajectory"]["samples"]
    x = signals(header, values, ("1", "2"))
    for end in (0, -1):
        assert np.all(np.abs(x["qd"][end]) < REST) and np.all(np.abs(x["qdd"][end]) < REST)
    # qd and qdd are the derivatives of q (central differences, inside)
    dt = t[1] - t[0]
    for lower, upper in (("q", "qd"), ("qd", "qdd")):
        diff = (x[lower][2:] - x[lower][:-2]) / (2 * dt)
        np.testing.assert_allclose(diff, x[upper][1:-1], atol=1e-3 * np.max(np.abs(x[upper])))


def test_the_coefficients_give_the_csv_by_the_published_formula(planar2r):
    _, header, values, report = planar2r
    t, f = values[:, 0], report["trajectory"]["base_frequency"]
    x = signals(header, values, ("1", "2"))
    for j, c in enumerate(("1", "2")):
        k = report["coefficients"][c]
        q = np.full_like(t, k["q0"])
        for harmonic, (a, b) in enumerate(zip(k["a"], k["b"], strict=True), start=1):
            w = 2 * np.pi * f * harmonic
            q += a / w * np.sin(w * t) - b / w * np.cos(w * t)
        np.testing.assert_allclose(q, x["q"][:, j], atol=1e-12)


def test_the_reported_condition_number_is_the_csv_s_and_the_optimiser_lowered_it(planar2r):
    case, header, values, report = planar2r
    mech = dimsym.load(case)
    assert stacked_condition(mech, signals(header, values, ("1", "2"))) == pytest.approx(report["condition_number"],
                                                                                         rel=1e-9)
    assert report["condition_number"] < report["initial_condition_number"]


def test_rest_holds_over_a_duration_that_is_no_whole_period(tmp_path):
    """Four rest equations a joint (no period closes the motion): still at rest at t = T."""
    out = tmp_path / "t.csv"
    excite(CASES / "planar2r.yaml", "-o", out, "--duration", 7.3, "--harmonics", 3, "--iterations", 5,
           "--sample-rate", 50)
    header, values = read_csv(out)
    assert values[0, 0] == 0 and values[-1, 0] == pytest.approx(7.3)
    x = signals(header, values, ("1", "2"))
    assert np.all(np.abs(x["qd"][[0, -1]]) < REST) and np.all(np.abs(x["qdd"][[0, -1]]) < REST)
    assert np.max(np.abs(x["qd"])) > 0.1  # and it moves


def test_the_rest_basis_is_at_rest():
    for duration in (10.0, 7.3):
        series = FourierBasis(4, 0.1, duration)
        for m in (series.velocity, series.acceleration):
            assert np.abs(m(np.array([0.0, duration])) @ series.null).max() < 1e-12
        assert series.null.shape[1] == 8 - (2 if duration == 10.0 else 4)


def test_d_optimality_raises_the_determinant(tmp_path):
    out, report = tmp_path / "d.csv", tmp_path / "d.json"
    excite(CASES / "planar2r.yaml", "-o", out, "--json", report, "--criterion", "logdet", "--harmonics", 3,
           "--iterations", 20)
    d = json.loads(report.read_text())
    header, values = read_csv(out)
    x = signals(header, values, ("1", "2"))
    W = base_regressor(dimsym.analyze(CASES / "planar2r.yaml"))(x["q"], x["qd"], x["qdd"])
    W = W.reshape(-1, W.shape[-1])
    assert np.linalg.slogdet(W.T @ W)[1] == pytest.approx(d["log_det"], rel=1e-9)
    assert d["log_det"] > d["initial_log_det"] and d["criterion"] == "logdet"


@pytest.mark.slow
def test_default_options_at_least_halve_the_condition_number_of_the_iiwa(tmp_path):
    out, report = tmp_path / "iiwa.csv", tmp_path / "iiwa.json"
    excite(CASES / "kuka_iiwa.yaml", "-o", out, "--json", report)
    d = json.loads(report.read_text())
    assert d["condition_number"] <= d["initial_condition_number"] / 2
    header, values = read_csv(out)
    coordinates = tuple(str(k) for k in range(1, 8))
    x = signals(header, values, coordinates)
    assert_within(x, d["limits"], coordinates)
    assert stacked_condition(dimsym.load(CASES / "kuka_iiwa.yaml"), x) == pytest.approx(d["condition_number"], rel=1e-9)


def body_parameters(mass, com, principal):
    c = np.asarray(com, dtype=float)
    J = np.diag(principal) + mass * (c @ c * np.eye(3) - np.outer(c, c))
    return [J[0, 0], J[0, 1], J[0, 2], J[1, 1], J[1, 2], J[2, 2], *(mass * c), mass]


def test_dimsym_identify_recovers_the_base_parameters_from_the_designed_csv(tmp_path):
    """Torques added by pinocchio's RNEA with known parameters, as a simulator would: the
    estimate is the truth (no noise)."""
    case = CASES / "planar3r.yaml"
    traj = tmp_path / "traj.csv"
    excite(case, "-o", traj, "--harmonics", 3, "--iterations", 20)
    mech = dimsym.load(case)
    phi = np.concatenate([body_parameters(m, c, p) for m, c, p in
                          ((2.0, (0.25, 0.01, 0), (0.002, 0.045, 0.045)), (1.5, (0.2, -0.02, 0), (0.0015, 0.02, 0.022)),
                           (1.0, (0.15, 0.03, 0), (0.001, 0.008, 0.0085)))])
    header, values = read_csv(traj)
    model = build_model(mech)
    rows = [model.v_index(b) for b in mech.actuated]
    x = signals(header, values, mech.actuated)
    tau = []
    for k in range(len(values)):
        full = [np.zeros(model.pin_model.nv) for _ in range(3)]
        for f, s in zip(full, ("q", "qd", "qdd"), strict=True):
            f[rows] = x[s][k]
        tau.append(rnea_torque(model, phi, *full)[rows])
    tau = np.array(tau)
    data = tmp_path / "data.csv"
    with data.open("w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(header + [f"tau_{b}" for b in mech.actuated])
        writer.writerows([[repr(float(v)) for v in row] for row in np.hstack([values, tau])])
    out = tmp_path / "id.json"
    proc = subprocess.run([sys.executable, "-m", "dimsym.cli", "identify", str(case), str(data), "--json", str(out)],
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    got = {r["name"]: r["value"] for r in json.loads(out.read_text())["base_parameters"]}
    result = dimsym.analyze(case)
    truth = dict(zip([p.name for p in result.base_parameters], base_values(result, phi), strict=True))
    assert got.keys() == truth.keys()
    for name in truth:
        assert got[name] == pytest.approx(truth[name], rel=1e-6, abs=1e-8), name


def test_urdf_limits_are_the_file_s(tmp_path):
    """The Panda's joints: asymmetric ranges and velocities from <limit>; accelerations the
    option's (URDF has none); the mimic finger is no coordinate."""
    urdf = CASES / "urdf" / "panda.urdf"
    mech = dimsym.load(urdf)
    limits = joint_limits(urdf, mech, {"acceleration": 3.0})
    assert limits["panda_link4"].lower == -3.0718 and limits["panda_link4"].upper == -0.0698
    assert limits["panda_link7"].velocity == 2.61 and limits["panda_leftfinger"].upper == 0.04
    assert all(lim.acceleration == 3.0 and lim.sources == ("file", "file", "option") for lim in limits.values())
    assert "panda_rightfinger" not in limits and len(limits) == len(mech.actuated) == 8
    out, report = tmp_path / "p.csv", tmp_path / "p.json"
    excite(urdf, "-o", out, "--json", report, "--harmonics", 2, "--iterations", 2, "--grid", 10,
           "--acceleration-limit", 3.0, "--sample-rate", 20)
    d = json.loads(report.read_text())
    header, values = read_csv(out)
    assert_within(signals(header, values, mech.actuated), d["limits"], mech.actuated)
    assert d["limits"]["panda_link4"]["position"] == [-3.0718, -0.0698]


MJCF = """<mujoco model="limited">
  <compiler angle="radian"/>
  <worldbody>
    <body name="a" pos="0 0 0.1">
      <joint name="j1" type="hinge" axis="0 0 1" range="-1 2" limited="true" ref="0.5"/>
      <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.02" mass="1"/>
      <body name="b" pos="0.3 0 0">
        <joint name="j2" type="hinge" axis="0 1 0" pos="0.05 0 0" range="-0.4 0.4" limited="true"/>
        <geom type="capsule" fromto="0 0 0 0.2 0 0" size="0.02" mass="0.5"/>
        <body name="c" pos="0.2 0 0">
          <joint name="j3" type="slide" axis="1 0 0"/>
          <geom type="box" size="0.02 0.02 0.02" mass="0.2"/>
          <body name="d" pos="0.1 0 0">
            <joint name="j4" type="ball"/>
            <geom type="sphere" size="0.02" pos="0.02 0.01 0" mass="0.1"/>
            <body name="e" pos="0.1 0 0">
              <joint name="j5" type="hinge" axis="0 0 1" range="-0.3 0.2" limited="true"/>
              <geom type="sphere" size="0.02" pos="0.02 0.01 0.01" mass="0.1"/>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
"""


def test_mjcf_limits_are_the_ranges_about_the_reference_pose(tmp_path):
    """Read on the rows as mjcf.py builds them: a joint off its body's origin, a ball joint."""
    pytest.importorskip("mujoco")
    path = tmp_path / "limited.xml"
    path.write_text(MJCF)
    mech = dimsym.load(path)
    # j2 sits off b's origin: a row of its own; the ball j4 is d's spherical row
    assert mech.actuated == ("a", "b_j2", "c", "d", "e") and mech.spherical == ("d",)
    limits = joint_limits(path, mech, {"velocity": 1.5})
    assert (limits["a"].lower, limits["a"].upper) == pytest.approx((-1.5, 1.5))  # q = qpos - ref
    assert (limits["b_j2"].lower, limits["b_j2"].upper) == pytest.approx((-0.4, 0.4))
    assert (limits["c"].lower, limits["c"].upper) == (-0.5, 0.5)  # unlimited: the prismatic default
    assert (limits["e"].lower, limits["e"].upper) == pytest.approx((-0.3, 0.2))  # after the ball's rows
    assert "d" not in limits  # a ball's range is a cone: no one range
    assert limits["c"].sources == ("default", "option", "default") and limits["a"].velocity == 1.5
    with pytest.raises(MechanismError, match="d turns on a spherical joint"):
        excite_mechanism(path, mech)


@pytest.mark.parametrize("section, key", [
    ('limits: {"3": {velocity: 1}}', "limits.3"),
    ('limits: {"1": {position: [1, -1]}}', "limits.1.position"),
    ('limits: {"1": {velocity: -2}}', "limits.1.velocity"),
    ('limits: {"1": {velocity: "fast"}}', "limits.1.velocity"),
    ('limits: {"1": {jerk: 3}}', "limits.1"),
    ("limits: [1, 2]", "limits"),
])
def test_a_bad_limits_section_is_one_input_error(tmp_path, section, key):
    case = tmp_path / "bad.yaml"
    case.write_text((CASES / "planar2r.yaml").read_text() + section + "\n")
    proc = excite(case, "-o", tmp_path / "t.csv", check=False)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1 and key in proc.stderr, proc.stderr
    assert not (tmp_path / "t.csv").exists()


@pytest.mark.parametrize("args, words", [
    (["--harmonics", "1"], "--harmonics"),
    (["--base-frequency", "nan"], "--base-frequency"),
    (["--velocity-limit", "-1"], "--velocity-limit"),
])
def test_bad_options_are_refused(tmp_path, args, words):
    proc = excite(CASES / "planar2r.yaml", "-o", tmp_path / "t.csv", *args, check=False)
    assert proc.returncode == 2 and words in proc.stderr and "Traceback" not in proc.stderr


def test_an_existing_csv_is_kept_without_force_and_a_floating_base_is_refused(tmp_path):
    out = tmp_path / "t.csv"
    out.write_text("mine\n")
    proc = excite(CASES / "planar2r.yaml", "-o", out, check=False)
    assert proc.returncode == 2 and "--force" in proc.stderr and out.read_text() == "mine\n"
    floating = tmp_path / "floating.yaml"
    floating.write_text((CASES / "planar2r.yaml").read_text() + "base: floating\n")
    proc = excite(floating, "-o", tmp_path / "f.csv", check=False)
    assert proc.returncode == 2 and "floating" in proc.stderr and "Traceback" not in proc.stderr


def test_options_are_checked_when_built():
    with pytest.raises(ValueError, match="criterion"):
        ExciteOptions(criterion="a-optimal")
    with pytest.raises(ValueError, match="harmonics"):
        ExciteOptions(harmonics=1)
    assert ExciteOptions(base_frequency=0.2).period == 5.0 and ExciteOptions().samples == 1001


@pytest.mark.parametrize("name", ["puma560_friction.yaml", "planar2r_horizontal_friction.yaml", "torso_two_arms.yaml"])
def test_the_design_s_batched_regressor_is_dimsym_s(name):
    """Stacker (BaseRegressor.trees, one product) against BaseRegressor's own call, state by
    state, with friction and armature columns and on a tree."""
    from dimsym.identification.excite import Stacker
    Wb = base_regressor(dimsym.analyze(CASES / name))
    rng = np.random.default_rng(4)
    q, qd, qdd = rng.standard_normal((3, 20, len(Wb.coordinates)))
    np.testing.assert_allclose(Stacker(Wb)(q, qd, qdd), Wb(q, qd, qdd), rtol=1e-12, atol=1e-12)


def test_a_closed_loop_is_excited_at_its_actuated_coordinate(tmp_path):
    """The four-bar's crank: limits and rest hold, and the condition number recomputed with the
    base regressor (which closes the loop at every sample) is the one reported."""
    out, report = tmp_path / "f.csv", tmp_path / "f.json"
    excite(CASES / "fourbar.yaml", "-o", out, "--json", report, "--harmonics", 2, "--iterations", 3, "--grid", 15,
           "--sample-rate", 10, "--position-limit", 1.0)
    d = json.loads(report.read_text())
    header, values = read_csv(out)
    assert header == ["t", "q_1", "qd_1", "qdd_1"]
    x = signals(header, values, ("1",))
    assert d["limits"]["1"]["position"] == pytest.approx([1.570796 - 1, 1.570796 + 1])  # about the row's q0
    assert_within(x, d["limits"], ("1",))
    assert np.all(np.abs(x["qd"][[0, -1]]) < REST) and np.all(np.abs(x["qdd"][[0, -1]]) < REST)
    assert stacked_condition(dimsym.load(CASES / "fourbar.yaml"), x) == pytest.approx(d["condition_number"], rel=1e-9)


def test_a_trajectory_the_loops_cannot_follow_and_the_input_as_output_say_so(tmp_path):
    """The shipped hexapod with the default position limits (q0 +- 0.5 m for its legs): the design's
    start moves farther than the loops reach, and the message gave a log's advice (samples in time
    order); -o naming the case with --force said the file exists and to give --force."""
    done = excite(CASES / "gough_stewart.yaml", "-o", tmp_path / "gs.csv", check=False)
    assert done.returncode == 2 and done.stderr.count("\n") == 1
    assert "farther than the loops reach" in done.stderr and "smaller --position-limit" in done.stderr
    case = tmp_path / "planar2r.yaml"
    case.write_text((CASES / "planar2r.yaml").read_text())
    done = excite(case, "-o", case, "--force", check=False)
    assert done.returncode == 2 and "is the input file" in done.stderr
    assert case.read_text() == (CASES / "planar2r.yaml").read_text()
