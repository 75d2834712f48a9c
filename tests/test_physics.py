"""`dimsym check --physics`: results against the robot file's own engine (dimsym/checks/physics.py)."""
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("mujoco")

from dimsym.checks.engines import random_states  # noqa: E402
from dimsym.checks.mujoco_engine import MujocoEngine  # noqa: E402
from dimsym.checks.physics import check_physics  # noqa: E402
from dimsym.checks.urdf_engine import UrdfEngine  # noqa: E402
from dimsym.checks.verify import check_result  # noqa: E402
from dimsym.io.mjcf import mjcf_document  # noqa: E402
from dimsym.io.parse import load, parse_mechanism  # noqa: E402
from dimsym.pipeline import analyze  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent

# one free body with two hinges, written for both engines (the same inertias and frames)
FREE_MJCF = """<mujoco model="free">
  <worldbody>
    <body name="trunk" pos="0.3 -0.2 1.0" quat="0.9 0.1 0.2 0.1">
      <freejoint/>
      <inertial mass="5" pos="0.02 0.01 -0.03" fullinertia="0.2 0.3 0.4 0.01 -0.02 0.03"/>
      <body name="a" pos="0.2 0.1 0">
        <joint name="ja" axis="0 1 0"/>
        <inertial mass="1" pos="0.1 0.02 0.01" fullinertia="0.01 0.02 0.02 0.001 0 0.002"/>
        <body name="b" pos="0.3 0 0.05">
          <joint name="jb" axis="1 0 0"/>
          <inertial mass="0.5" pos="0.05 0.01 0.02" fullinertia="0.003 0.004 0.005 0 0.0005 0"/>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>"""

FREE_URDF = """<robot name="free">
  <link name="trunk"><inertial><mass value="5"/><origin xyz="0.02 0.01 -0.03"/>
    <inertia ixx="0.2" iyy="0.3" izz="0.4" ixy="0.01" ixz="-0.02" iyz="0.03"/></inertial></link>
  <link name="a"><inertial><mass value="1"/><origin xyz="0.1 0.02 0.01"/>
    <inertia ixx="0.01" iyy="0.02" izz="0.02" ixy="0.001" ixz="0" iyz="0.002"/></inertial></link>
  <link name="b"><inertial><mass value="0.5"/><origin xyz="0.05 0.01 0.02"/>
    <inertia ixx="0.003" iyy="0.004" izz="0.005" ixy="0" ixz="0.0005" iyz="0"/></inertial></link>
  <joint name="ja" type="continuous"><parent link="trunk"/><child link="a"/><origin xyz="0.2 0.1 0"/>
    <axis xyz="0 1 0"/></joint>
  <joint name="jb" type="continuous"><parent link="a"/><child link="b"/><origin xyz="0.3 0 0.05"/>
    <axis xyz="1 0 0"/></joint>
</robot>"""

# a fixed-base arm: a continuous joint, a link welded below a joint, a mimic joint (inertias
# of the centre of mass in a rotated frame)
ARM_URDF = """<robot name="arm">
  <link name="root"><inertial><mass value="1"/><origin xyz="0 0 0.05"/>
    <inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="a"><inertial><mass value="2"/><origin xyz="0.1 0.02 0.01" rpy="0.1 0.2 0.3"/>
    <inertia ixx="0.02" iyy="0.03" izz="0.04" ixy="0.001" ixz="0" iyz="0"/></inertial></link>
  <link name="b"><inertial><mass value="1.5"/><origin xyz="0.2 0 0.03"/>
    <inertia ixx="0.01" iyy="0.02" izz="0.02" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="tool"><inertial><mass value="0.3"/><origin xyz="0.01 0 0"/>
    <inertia ixx="0.001" iyy="0.001" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="f1"><inertial><mass value="0.2"/><origin xyz="0.01 0.02 0"/>
    <inertia ixx="0.001" iyy="0.001" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="f2"><inertial><mass value="0.2"/><origin xyz="0.01 -0.02 0"/>
    <inertia ixx="0.001" iyy="0.001" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="j1" type="continuous"><parent link="root"/><child link="a"/><origin xyz="0 0 0.1"/>
    <axis xyz="0 0 1"/></joint>
  <joint name="j2" type="revolute"><parent link="a"/><child link="b"/><origin xyz="0.3 0 0.05" rpy="{roll} 0 0"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="jt" type="fixed"><parent link="b"/><child link="tool"/><origin xyz="0.4 0 0"/></joint>
  <joint name="jf1" type="prismatic"><parent link="tool"/><child link="f1"/><origin xyz="0.05 0.01 0"/>
    <axis xyz="0 1 0"/><limit lower="0" upper="0.04" effort="1" velocity="1"/></joint>
  <joint name="jf2" type="prismatic"><parent link="tool"/><child link="f2"/><origin xyz="0.05 -0.01 0"/>
    <axis xyz="0 -1 0"/><limit lower="0" upper="0.04" effort="1" velocity="1"/>
    <mimic joint="jf1" multiplier="1" offset="0"/></joint>
</robot>"""

# two four-bar fingers (driver, rocker, finger pinned to the driver), the drivers coupled by a
# joint equality and driven through a fixed tendon, as the Robotiq 2F-85 is written
LINKAGE_GRIPPER = """<mujoco model="linkage_gripper">
  <worldbody>
    <body name="palm" pos="0 0 0.1">
      <inertial mass="0.5" pos="0 0 0.02" diaginertia="0.001 0.001 0.001"/>
{fingers}
    </body>
  </worldbody>
  <equality>
    <connect body1="r_finger" body2="r_driver" anchor="0 -0.02 -0.005"/>
    <connect body1="l_finger" body2="l_driver" anchor="0 -0.02 -0.005"/>
    <joint joint1="l_drive" joint2="r_drive" polycoef="0 1 0 0 0"/>
  </equality>
  <tendon><fixed name="split"><joint joint="r_drive" coef="0.5"/><joint joint="l_drive" coef="0.5"/></fixed></tendon>
  <actuator><general name="fingers" tendon="split" gear="2"/></actuator>
</mujoco>"""
FINGER = """      <body name="{s}_driver" pos="0 {y1} 0.05" quat="{q}">
        <joint name="{s}_drive" axis="1 0 0" damping="0.3" armature="0.01" stiffness="0.2"/>
        <inertial mass="0.02" pos="0.001 0.004 0.02" quat="0.9 0.2 0.1 0" diaginertia="3e-6 2e-6 1e-6"/>
      </body>
      <body name="{s}_rocker" pos="0 {y2} 0.05" quat="{q}">
        <joint name="{s}_rock" axis="1 0 0" frictionloss="0.1"/>
        <inertial mass="0.03" pos="0 0.003 0.022" diaginertia="4e-6 3e-6 2e-6"/>
        <body name="{s}_finger" pos="0 0 0.045">
          <joint name="{s}_tip" axis="1 0 0"/>
          <inertial mass="0.015" pos="0 -0.008 0.012" diaginertia="2e-6 2e-6 1e-6"/>
        </body>
      </body>"""


def linkage_gripper() -> str:
    return LINKAGE_GRIPPER.format(fingers="\n".join(
        [FINGER.format(s="r", y1=0.03, y2=0.05, q="1 0 0 0"), FINGER.format(s="l", y1=-0.03, y2=-0.05, q="0 0 0 1")]))


def cli(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "dimsym.cli", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd)


def write(tmp_path, name: str, text: str) -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def test_free_joint_conventions_agree_between_the_engines(tmp_path):
    """MuJoCo's free joint (world linear velocity, body angular velocity, quaternion w x y z)
    and pinocchio's free-flyer (twist in the body frame, x y z w) give the same base wrench and
    joint torques for the same body at the same dimsym states, once converted by physics.py:
    the conversions are checked by running both engines, not from memory."""
    mjcf, urdf = write(tmp_path, "free.xml", FREE_MJCF), write(tmp_path, "free.urdf", FREE_URDF)
    mech_m, mech_u = load(mjcf), load(urdf, floating_base=True)
    assert mech_m.floating and mech_u.floating and mech_m.actuated == mech_u.actuated
    m_engine, u_engine = MujocoEngine(str(mjcf), mech_m), UrdfEngine(str(urdf), mech_u)
    states = random_states(mech_m, 20, np.random.default_rng(3), walk=False)
    tau_m = np.array([m_engine.torques(e) for e in m_engine.states(states)])
    tau_u = np.array([u_engine.torques(e) for e in u_engine.states(states)])
    assert np.abs(tau_m).max() > 1.0  # the states move the body
    np.testing.assert_allclose(tau_m, tau_u, rtol=1e-10, atol=1e-10 * np.abs(tau_u).max())
    # the file's own inertials, read by each engine, are the same standard parameters
    np.testing.assert_allclose(m_engine.standard_parameters(), u_engine.standard_parameters(), atol=1e-12)


def test_free_body_with_two_hinges_has_24_base_parameters_from_urdf_and_mjcf(tmp_path):
    """The free-flyer carries the trunk's ten parameters: 24 base parameters, from both files,
    equal to each engine's own rank, and the torques are the engine's."""
    mjcf, urdf = write(tmp_path, "free.xml", FREE_MJCF), write(tmp_path, "free.urdf", FREE_URDF)
    for mech, path in ((load(mjcf), mjcf), (load(urdf, floating_base=True), urdf)):
        result = analyze(mech, redraws=2)
        assert result.n_base == 24, path.name
        report = check_physics(path, mech, result.to_dict(), "<result>")
        assert report.ok and report.rank == 24 and report.error < 1e-9, "\n".join(report.lines())


def test_physics_catches_the_trunk_without_its_parameters(tmp_path):
    """The importer error of the issue (the trunk welded massless to the free-flyer: 17 base
    parameters instead of 24), simulated by editing the imported document: `check` accepts the
    result, because it re-reads the same mechanism; the engine does not."""
    mjcf = write(tmp_path, "free.xml", FREE_MJCF)
    doc = mjcf_document(mjcf)
    root = next(r for r in doc["bodies"] if r["parent"] == "base")
    root["massless"] = True
    wrong = parse_mechanism(doc, str(mjcf))
    result = analyze(wrong, redraws=2)
    assert result.n_base == 17
    assert check_result(wrong, result.to_dict(), "<result>", redraws=2).ok
    report = check_physics(mjcf, wrong, result.to_dict(), "<result>")
    assert not report.ok and report.rank == 24 and report.error > 1e-2
    assert any("the engine's regressor has rank 24, the result 17" in line for line in report.lines())


def test_cli_physics_passes_in_one_line_on_a_urdf_arm(tmp_path):
    """A continuous joint, a welded link and a mimic joint, against pinocchio's own model."""
    urdf = write(tmp_path, "arm.urdf", ARM_URDF.format(roll="1.5707963267948966"))
    out = tmp_path / "arm.json"
    assert cli("run", urdf, "--json", out, "--quiet").returncode == 0
    done = cli("check", urdf, out, "--physics")
    assert done.returncode == 0, done.stdout + done.stderr
    physics = [line for line in done.stdout.splitlines() if line.startswith("physics")]
    assert len(physics) == 1 and physics[0].endswith(": ok")
    assert "pinocchio URDF model" in physics[0] and "rank 13, n_base 13" in physics[0]


@pytest.mark.parametrize("robot", ["urdf", "mjcf"])
def test_physics_with_joint_parameters_counts_them_beside_the_engines_regressor(tmp_path, robot):
    """--friction and --armature add joint parameters that regroup with inertial ones (IA with
    a first joint's ZZ): the engine's regressor (its joint terms off) with their columns has the
    rank of the result (it said MISMATCH, 25 against 35, on the MJCF arm); without the flags
    check says which options run had."""
    if robot == "mjcf":
        pytest.importorskip("mujoco")
        source = ROOT / "cases" / "mjcf" / "arm.xml"
    else:
        source = write(tmp_path, "arm.urdf", ARM_URDF.format(roll="1.5707963267948966"))
    flags = ["--friction", "viscous,coulomb,offset", "--armature"]
    out = tmp_path / "arm.json"
    assert cli("run", source, "--json", out, "--quiet", *flags).returncode == 0
    done = cli("check", source, out, "--physics", *flags)
    physics = [line for line in done.stdout.splitlines() if line.startswith("physics")]
    assert done.returncode == 0 and len(physics) == 1 and physics[0].endswith(": ok"), done.stdout + done.stderr
    n_base = json.loads(out.read_text())["n_base"]
    assert f"rank {n_base}, n_base {n_base}" in physics[0]
    done = cli("check", source, out)
    assert done.returncode == 2 and "--friction, --armature" in done.stderr


def test_snapped_angles_are_measured_not_hidden(tmp_path):
    """The importer writes rpy 1.5708 as pi/2 (3.7e-6 rad off): the torques then differ from the
    engine's by about that, which the check explains by the frames' difference and says so."""
    urdf = write(tmp_path, "arm.urdf", ARM_URDF.format(roll="1.5708"))
    mech = load(urdf)
    report = check_physics(urdf, mech, analyze(mech, redraws=1).to_dict(), "<result>")
    assert report.ok, "\n".join(report.lines())
    assert 1e-6 < report.error < 1e-4 and 3e-6 < report.frames < 4e-6
    assert "dimsym's frames are the file's to 3.7e-06" in report.lines()[0]


def _altered(data: dict) -> dict:
    """The result with one weight of one expression changed (terms and expression alike)."""
    data = json.loads(json.dumps(data))
    for row in data["base_parameters"]:
        terms = row["terms"]
        if len(terms) > 1:
            t = terms[1]
            t["weight"] = f"1.5*({t['weight']})"
            row["expression"] = " + ".join(f"({u['weight']})*{u['parameter']}" for u in terms)
            return data
    raise AssertionError("no expression with a dependent parameter")


def test_cli_physics_catches_an_altered_expression(tmp_path):
    """A result file with one weight altered: exit 1, with the largest relative error and the
    joint where it is."""
    mjcf = ROOT / "cases" / "mjcf" / "arm.xml"
    out = tmp_path / "arm.json"
    assert cli("run", mjcf, "--json", out, "--quiet").returncode == 0
    out.write_text(json.dumps(_altered(json.loads(out.read_text()))))
    done = cli("check", mjcf, out, "--physics")
    assert done.returncode == 1, done.stdout + done.stderr
    assert "MISMATCH" in done.stdout
    line = next(line for line in done.stdout.splitlines() if line.startswith("the torques differ"))
    assert "largest relative error" in line and "(joint " in line


def test_physics_needs_a_robot_file(tmp_path):
    done = cli("check", ROOT / "cases" / "planar2r.yaml", tmp_path / "none.json", "--physics")
    assert done.returncode == 2 and "--physics" in done.stderr and "Traceback" not in done.stderr


def test_physics_of_a_closed_loop_four_bar():
    """Loops are closed by MuJoCo's own connect constraint (Newton steps on efc_pos)."""
    path = ROOT / "cases" / "mjcf" / "fourbar.xml"
    mech = load(path)
    report = check_physics(path, mech, analyze(mech, redraws=1).to_dict(), "<result>")
    assert report.ok and report.error < 1e-9 and report.rank == 8, "\n".join(report.lines())


@pytest.mark.slow
def test_physics_of_a_linkage_gripper_with_a_tendon_actuator(tmp_path):
    """Two four-bar fingers, coupled drivers, a fixed-tendon actuator; damping, armature,
    stiffness and friction loss play no part."""
    path = write(tmp_path, "gripper.xml", linkage_gripper())
    mech = load(path, merge_equal=True)
    assert mech.actuated == ("r_driver",) and mech.closures and mech.couplings
    result = analyze(mech, redraws=1)
    report = check_physics(path, mech, result.to_dict(), "<result>")
    assert report.ok and report.error < 1e-8 and report.rank == result.n_base, "\n".join(report.lines())


BALLS = """<mujoco model="ball">
  <worldbody>
    <body name="upper" pos="0 0 1">
      <joint name="shoulder" type="ball" pos="0 0 0.02"/>
      <inertial mass="2" pos="0.02 0.01 -0.15" quat="0.9 0.1 0.2 0.3" diaginertia="0.02 0.03 0.01"/>
      <body name="lower" pos="0.01 0.02 -0.3" euler="0.2 0 0">
        <joint name="elbow" axis="0 1 0"/>
        <inertial mass="1" pos="0.01 0 -0.12" diaginertia="0.01 0.012 0.004"/>
        <body name="hand" pos="0 0 -0.25">
          <joint name="wrist" type="ball"/>
          <inertial mass="0.4" pos="0.01 0.02 -0.05" quat="0.8 0.3 0.1 0.2" diaginertia="0.001 0.002 0.0015"/>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>"""


def test_ball_joints_against_mujoco(tmp_path):
    """A ball joint (off its body's origin, and at it) is a spherical row; MuJoCo's qpos is its
    quaternion w x y z (pinocchio's x y z w), its qvel and qacc the body-frame angular velocity
    and acceleration as pinocchio's, at random unit quaternions: a wrong order or frame would
    show in the torques."""
    path = write(tmp_path, "ball.xml", BALLS)
    mech = load(path)
    assert [mech.body(b).joint for b in mech.actuated] == ["spherical", "revolute", "spherical"]
    result = analyze(mech, redraws=1)
    report = check_physics(path, mech, result.to_dict(), "<result>")
    assert report.ok and report.error < 1e-9 and report.rank == result.n_base == 25, "\n".join(report.lines())
    unnamed = write(tmp_path, "unnamed.xml", BALLS.replace(' name="wrist"', ""))
    labels = MujocoEngine(str(unnamed), load(unnamed)).labels  # the file's joint names, the importer's if none
    assert labels[:2] == ["upper_shoulder x (joint shoulder)", "upper_shoulder y (joint shoulder)"]
    assert labels[-1] == "hand z (joint hand_ball)"


def test_physics_catches_a_ball_placed_at_its_body_origin(tmp_path):
    """The shoulder turning about the body origin instead of its anchor (0.02 above it): the
    torques are not MuJoCo's."""
    path = write(tmp_path, "ball.xml", BALLS)
    doc = mjcf_document(path)
    rows = {r["name"]: r for r in doc["bodies"]}
    assert rows["upper_shoulder"]["joint"] == "spherical" and rows["upper"]["parent"] == "upper_shoulder"
    rows["upper"]["origin"]["xyz"] = [0, 0, 0]
    wrong = parse_mechanism(doc, str(path))
    report = check_physics(path, wrong, analyze(wrong, redraws=1).to_dict(), "<result>")
    assert not report.ok and report.error > 1e-3, "\n".join(report.lines())


def test_floating_base_option_on_a_file_without_a_free_joint(tmp_path):
    """--floating-base makes the jointless root body float; MuJoCo's model is given the same
    free joint for the check."""
    path = write(tmp_path, "trunk.xml", FREE_MJCF.replace("<freejoint/>", ""))
    mech = load(path, floating_base=True)
    result = analyze(mech, redraws=1)
    report = check_physics(path, mech, result.to_dict(), "<result>")
    assert report.ok and report.rank == result.n_base == 24 and report.error < 1e-9, "\n".join(report.lines())


def test_check_of_a_floating_result_without_the_flag_says_which_options_to_give(tmp_path):
    """A result of `run --floating-base` checked without the flag is of another mechanism (20
    standard parameters against 10): exit 2 naming n_standard and the import options, not a
    complaint about the number of base parameters; with the flag the set is correct."""
    urdf = write(tmp_path, "free.urdf", FREE_URDF)
    out = tmp_path / "free.json"
    assert cli("run", urdf, "--floating-base", "--quiet", "--json", out).returncode == 0
    without = cli("check", urdf, out)
    assert without.returncode == 2 and "n_standard" in without.stderr and "--floating-base" in without.stderr
    assert len(without.stderr.strip().splitlines()) == 1, without.stderr
    assert cli("check", urdf, out, "--floating-base").returncode == 0
