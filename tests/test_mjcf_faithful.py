"""MJCF read as MuJoCo simulates it, or refused: closures to the world on a floating base,
disabled gravity, allocations a file asks of MuJoCo's compiler, snapped axes and frames."""
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("mujoco", reason="the MJCF reader needs the optional extra dimsym[mjcf]")

from dimsym.checks.physics import check_physics  # noqa: E402
from dimsym.errors import InputError  # noqa: E402
from dimsym.io.mjcf import mjcf_document  # noqa: E402
from dimsym.io.parse import load  # noqa: E402
from dimsym.pipeline import analyze  # noqa: E402
from dimsym.types import Status  # noqa: E402

# a trunk and three links whose tip is held by a connect to the world (body2 omitted)
CHAIN = """<mujoco model="chain">
  <worldbody>
    <body name="trunk" pos="{trunk}">{free}
      <inertial pos="0.02 0.01 -0.03" mass="5" diaginertia="0.1 0.2 0.15"/>
      <body name="l1" pos="0.1 0 0">
        <joint name="a" axis="0 1 0"/>
        <inertial pos="0.05 0 0" mass="1" diaginertia="0.01 0.02 0.03"/>
        <body name="l2" pos="0.1 0 0">
          <joint name="b" axis="0 1 0"/>
          <inertial pos="0.15 0 0.05" mass="1" diaginertia="0.01 0.02 0.03"/>
          <body name="l3" pos="0.3 0 0.2">
            <joint name="c" axis="0 1 0"/>
            <inertial pos="0.1 0 -0.1" mass="1" diaginertia="0.01 0.02 0.03"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <equality>{equality}</equality>
  <actuator><motor joint="a"/></actuator>
</mujoco>"""
TIP_TO_WORLD = '<connect name="tipfix" body1="l3" anchor="0 0 -0.25"/>'


def write(tmp_path: Path, text: str, name: str = "robot.xml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def cli(*args) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "dimsym.cli", *map(str, args)], capture_output=True, text=True)


@pytest.mark.parametrize("trunk, equality, element, kind", [
    ("0 0 0", TIP_TO_WORLD, "equality[tipfix]", "connect"),
    ("0 0 1", TIP_TO_WORLD, "equality[tipfix]", "connect"),
    ("0 0 1", '<weld body1="trunk"/>', "equality[eq0]", "weld"),
])
def test_a_closure_to_the_world_on_a_floating_base_is_refused(tmp_path, trunk, equality, element, kind):
    """MuJoCo holds the tip to the world; read on the floating base, the world's anchor became a
    point of the moving trunk (28 base parameters where MuJoCo's rank is 30)."""
    path = write(tmp_path, CHAIN.format(trunk=trunk, free="<freejoint/>", equality=equality))
    done = cli("run", path, "--quiet")
    assert done.returncode == 2 and done.stdout == ""
    message = done.stderr.strip()
    assert "\n" not in message and str(path) in message and element in message
    assert f"a {kind} to the world on a floating base (the root body trunk floats) is not supported" in message
    assert "remove its free joint" in message


def test_the_same_closure_on_a_fixed_base_is_mujocos(tmp_path):
    """The model the refusal points to (no free joint) reads as MuJoCo simulates it; with
    --floating-base it is refused as the free joint is."""
    path = write(tmp_path, CHAIN.format(trunk="0 0 0", free="", equality=TIP_TO_WORLD))
    mech = load(path)
    result = analyze(mech, redraws=1)
    report = check_physics(path, mech, result.to_dict(), "<result>")
    assert report.ok and report.rank == result.n_base == 8, "\n".join(report.lines())
    with pytest.raises(InputError, match=r"equality\[tipfix\]: a connect to the world on a floating base"):
        mjcf_document(path, floating_base=True)


def test_disabled_gravity_is_no_gravity(tmp_path):
    """`<flag gravity="disable"/>`: MuJoCo applies no gravity, so the first moments of a
    vertical hinge's body have no effect (rank 1, not 3)."""
    path = write(tmp_path, """<mujoco model="nograv">
      <option><flag gravity="disable"/></option>
      <worldbody><body name="a"><joint name="h" axis="0 1 0"/>
        <inertial pos="0.1 0 0.05" mass="1" diaginertia="0.01 0.02 0.03"/></body></worldbody>
    </mujoco>""")
    mech = load(path)
    assert mech.gravity == (0.0, 0.0, 0.0)
    result = analyze(mech, redraws=1)
    report = check_physics(path, mech, result.to_dict(), "<result>")
    assert report.ok and report.rank == result.n_base == 1, "\n".join(report.lines())
    enabled = load(write(tmp_path, path.read_text().replace('<flag gravity="disable"/>', ""), "g.xml"))
    assert enabled.gravity == (0.0, 0.0, -9.81) and analyze(enabled, redraws=1).n_base == 3


ONE_BODY = '<body name="p" pos="0 0 0.5"><joint axis="0 1 0"/><inertial pos="0 0 -0.2" mass="1" diaginertia="1 1 1"/>'


def nested_replicates(count: int, levels: int, inner: str = ONE_BODY + "</body>") -> str:
    opened = "".join(f'<replicate count="{count}" offset="0.5 0 0">' for _ in range(levels))
    return f"<mujoco><worldbody>{opened}{inner}{'</replicate>' * levels}</worldbody></mujoco>"


@pytest.mark.parametrize("text, key, expected", [
    ('<mujoco><size nkey="200000"/><worldbody/></mujoco>', "size.nkey", "expected at most 1000, got 200000"),
    ('<mujoco><size nuser_body="100000000"/><worldbody/></mujoco>', "size.nuser_body", "expected at most 64"),
    ('<mujoco><size nuser_jnt="65"/><worldbody/></mujoco>', "size.nuser_jnt", "expected at most 64, got 65"),
    ('<mujoco><size nuserdata="100000000"/><worldbody/></mujoco>', "size.nuserdata", "expected at most"),
    (nested_replicates(100, 3), "replicate.count", "the replicates would add more than 100000 elements"),
    (nested_replicates(11, 3), "replicate.count", "the model would have more than 1000 bodies"),
    ('<mujoco><worldbody><flexcomp name="f" type="grid" count="40 40 40" spacing="0.1 0.1 0.1" dim="3" '
     'mass="1"/></worldbody></mujoco>', "flexcomp.count", "the model would have more than 1000 bodies"),
])
def test_what_would_hang_or_exhaust_the_compiler_is_refused_before_it(tmp_path, text, key, expected):
    """Each of these made MuJoCo's compile take minutes or gigabytes; refused before compiling."""
    path = write(tmp_path, text)
    done = cli("import", path, "-o", tmp_path / "out.yaml")
    assert done.returncode == 2, done.stderr
    assert f"{path}: {key}: {expected}" in done.stderr


def test_replicates_within_the_bounds_are_read_and_an_include_inside_one_counts_as_often(tmp_path):
    """A thousand bodies (10 x 10 x 10) compile; an include inside a replicate of 11 x 11
    multiplies the 9 bodies of the included file to 1089."""
    path = write(tmp_path, nested_replicates(10, 3))
    assert mjcf_document(path)["bodies"]  # compiled (no analysis of a thousand rows here)
    unnamed = ONE_BODY.replace(' name="p"', "") + "</body>"
    write(tmp_path, "<mujoco>" + unnamed * 9 + "</mujoco>", "part.xml")
    path = write(tmp_path, nested_replicates(11, 2, '<include file="part.xml"/>'), "outer.xml")
    with pytest.raises(InputError, match=r"outer.xml: replicate.count: the model would have more than 1000"):
        mjcf_document(path)
    assert len(mjcf_document(write(tmp_path, nested_replicates(3, 2, '<include file="part.xml"/>'), "small.xml"))
               ["bodies"]) == 81


PARAX = """<mujoco model="parax">
  <worldbody>
    <body name="l1" pos="0 0 0.1">
      <joint name="j1" axis="0 0 1"/>
      <inertial pos="0.05 0.01 0.02" mass="1" diaginertia="0.01 0.02 0.03"/>
      <body name="l2" pos="0.3 0 0" euler="{euler} 0 0">
        <joint name="j2" axis="{axis}"/>
        <inertial pos="0.1 0.02 0" mass="0.5" diaginertia="0.004 0.005 0.006"/>
      </body>
    </body>
  </worldbody>
</mujoco>"""


def snap_warnings(result) -> list[str]:
    return [w for w in result.warnings if w.startswith("the importer ")]


def test_a_snapped_axis_is_said_and_the_file_as_written_is_mujocos(tmp_path):
    """An axis 9e-4 rad off z is snapped to z (docs/FORMAT.md): the snapped model has fewer base
    parameters than MuJoCo's, and `run` says so, naming the joint and the size; the YAML of
    `dimsym import` with the file's axis put back has the tilt's parameters again."""
    path = write(tmp_path, PARAX.format(euler=0, axis="0.0009 0 1"))
    mech = load(path)
    result = analyze(mech, redraws=1)
    report = check_physics(path, mech, result.to_dict(), "<result>")
    assert not report.ok and result.n_base == 4 < report.rank
    warning, = snap_warnings(result)
    assert "joint[j2].axis by 9.0e-04 rad" in warning and "the result is for the snapped model" in warning
    assert cli("import", path, "-o", tmp_path / "parax.yaml").returncode == 0
    text = (tmp_path / "parax.yaml").read_text()
    assert "# Warning: the importer snapped values" in text
    row = "{name: l2, parent: l1, joint: revolute, origin: {xyz: [L_l2_x, 0, 0], rpy: [0, 0, 0]}"
    exact = text.replace(row + "}", row + ", axis: [0.0009, 0, 1]}")
    assert exact != text
    assert analyze(load(write(tmp_path, exact, "exact.yaml")), redraws=1).n_base > 4  # the tilt's parameters back


def test_snapped_rpy_of_mjcf_and_urdf_is_said_and_rounding_is_not(tmp_path):
    """A body turned 90.05 degrees is snapped to 90 (8.7e-4 rad, said); 90 degrees exactly,
    compiled by MuJoCo to a quaternion, only rounds (no warning). The URDF reader shares it:
    rpy 1.5708 is snapped by 3.7e-6 rad, said; pi/2 to 17 digits is not."""
    turned = load(write(tmp_path, PARAX.format(euler=90.05, axis="0 0 1")))
    warning, = snap_warnings(analyze(turned, redraws=1))
    assert "the roll of l2 by 8.7e-04 rad" in warning
    assert not snap_warnings(analyze(load(write(tmp_path, PARAX.format(euler=90, axis="0 0 1"), "r.xml")), redraws=1))
    urdf = """<robot name="r"><link name="a"/><link name="b"><inertial><mass value="1"/>
      <inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>
      <joint name="j" type="continuous"><parent link="a"/><child link="b"/><origin rpy="{roll} 0 0"/>
      <axis xyz="0 0 1"/></joint></robot>"""
    warning, = snap_warnings(analyze(load(write(tmp_path, urdf.format(roll=1.5708), "a.urdf")), redraws=1))
    assert "the roll of j by 3.7e-06 rad" in warning
    exact = load(write(tmp_path, urdf.format(roll=repr(1.5707963267948966)), "b.urdf"))
    assert not exact.notes and not snap_warnings(analyze(exact, redraws=1))


def test_a_translation_zeroed_is_said_and_a_cad_rounding_of_zero_is_not(tmp_path):
    """Translations below 1e-6 m are 0 (docs/FORMAT.md): one of 4e-7 m is said, with its row,
    axis and size, as snapped angles are; a CAD export's 7.4e-9 for 0 only rounds (no warning).
    The MJCF reader shares it."""
    urdf = """<robot name="r"><link name="a"/><link name="b"><inertial><mass value="1"/>
      <inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>
      <joint name="j" type="continuous"><parent link="a"/><child link="b"/><origin xyz="0.2 0 {z}"/>
      <axis xyz="1 0 0"/></joint></robot>"""
    warning, = snap_warnings(analyze(load(write(tmp_path, urdf.format(z=4e-7), "a.urdf")), redraws=1))
    assert warning.startswith("the importer set the file's translations below 1e-06 m to 0 (docs/FORMAT.md): "
                              "the z of j (4.0e-07 m); the result is for the snapped model")
    rounded = load(write(tmp_path, urdf.format(z=7.4e-9), "b.urdf"))
    assert not rounded.notes and not snap_warnings(analyze(rounded, redraws=1))
    mjcf = load(write(tmp_path, PARAX.format(euler=0, axis="0 0 1").replace('pos="0.3 0 0"', 'pos="0.3 0 4e-7"'),
                      "c.xml"))
    assert any("(4.0e-07 m)" in note for note in mjcf.notes)


TENDON_CHAIN = """<mujoco model="teq">
  <compiler angle="radian"/>
  <worldbody>
    <body name="l1" pos="0 0 0.1">
      <joint name="j1" axis="0 0 1" ref="0.3"/>
      <inertial pos="0.05 0.01 0.02" mass="1" diaginertia="0.01 0.02 0.03"/>
      <body name="l2" pos="0.3 0 0" euler="1.5707963267948966 0 0">
        <joint name="j2" axis="0 0 1" ref="-0.5"/>
        <inertial pos="0.1 0.02 0" mass="0.5" diaginertia="0.004 0.005 0.006"/>
        <body name="l3" pos="0.25 0 0.05">
          <joint name="j3" axis="0 0 1" ref="0.7"/>
          <inertial pos="0.1 0 0" mass="0.3" diaginertia="0.001 0.002 0.003"/>
        </body>
      </body>
    </body>
  </worldbody>
  <tendon><fixed name="t1">{tendon}</fixed></tendon>
  <equality>{equalities}</equality>
</mujoco>"""
J2, J3 = '<joint joint="j2" coef="2"/>', '<joint joint="j3" coef="-3"/>'
JOINT_EQ, TENDON_EQ = '<joint name="eqj" joint1="j2" joint2="j1"/>', '<tendon tendon1="t1" polycoef="0.3 0 0 0 0"/>'


@pytest.mark.parametrize("tendon", [J2 + J3, J3 + J2], ids=["j2-first", "j3-first"])
@pytest.mark.parametrize("equalities", [JOINT_EQ + TENDON_EQ, TENDON_EQ + JOINT_EQ], ids=["joint-eq-first", "tendon-eq-first"])
def test_a_tendon_equality_chains_onto_a_coupled_joint_in_any_order(tmp_path, tendon, equalities):
    """j2 follows j1 (a joint equality) and the tendon 2 j2 - 3 j3 = c0 holds j3 to j2: the
    tendon's follower is the joint not yet coupled, whichever the tendon lists first (it said
    "'l2' is coupled twice" when j2 came first); the torques and rank are MuJoCo's."""
    path = write(tmp_path, TENDON_CHAIN.format(tendon=tendon, equalities=equalities))
    mech = load(path)
    assert sorted((c.body, c.master) for c in mech.couplings) == [("l2", "l1"), ("l3", "l2")]
    result = analyze(mech, redraws=1)
    report = check_physics(path, mech, result.to_dict(), "<result>")
    assert report.ok and report.rank == result.n_base == 13, "\n".join(report.lines())


ANCHORED = """<mujoco model="anch2">
  <worldbody>
    <body name="a" pos="0 0 0.1">
      <joint name="j1" axis="1 0 0"/>
      <inertial pos="0.05 0.01 0.02" mass="1" diaginertia="0.01 0.02 0.03"/>
      <body name="b" pos="{pos}" euler="0 0 {yaw}">
        <joint name="j2" axis="0 1 0" pos="0 0.02 0"/>
        <inertial pos="0.1 0 0" mass="0.5" diaginertia="0.004 0.005 0.006"/>
      </body>
    </body>
  </worldbody>
</mujoco>"""


@pytest.mark.parametrize("pos, yaw, anchor_row, n_base", [
    ("0.3 0 0", 0, ["L_b_j2_x", "L_b_j2_anchor_y", 0], 10),
    ("0 0.3 0", 90, ["-L_b_j2_anchor_y", "L_b_j2_y", 0], 6),  # turned: j2 parallel to j1
])
def test_a_zero_of_a_body_with_its_joint_off_its_origin_stays_structural(tmp_path, pos, yaw, anchor_row, n_base):
    """A body at a 0 component with its joint's anchor off the origin: the anchor row takes the
    anchor's own names there, so the body (back at -anchor) keeps its 0 at re-drawn geometries
    (named as one composite, the 0 became L - L_anchor and no weight could be verified)."""
    path = write(tmp_path, ANCHORED.format(pos=pos, yaw=yaw))
    rows = {r["name"]: r for r in mjcf_document(path)["bodies"]}
    assert rows["b_j2"]["origin"]["xyz"] == anchor_row and rows["b"]["origin"]["xyz"] == [0, "-L_b_j2_anchor_y", 0]
    mech = load(path)
    result = analyze(mech, redraws=2)
    weights = [t for p in result.base_parameters for t in p.terms[1:]]
    assert weights and all(t.status is Status.VERIFIED for t in weights) and not result.warnings
    report = check_physics(path, mech, result.to_dict(), "<result>")
    assert report.ok and report.rank == result.n_base == n_base, "\n".join(report.lines())


FOURBAR = """<mujoco model="fourbar">
  <worldbody>
    <body name="crank">
      <joint name="a" axis="0 1 0"/>
      <inertial pos="0.05 0 0" mass="1" diaginertia="0.01 0.02 0.03"/>
      <body name="coupler" pos="0.1 0 0">
        <joint name="b" axis="0 1 0"/>
        <inertial pos="0.15 0 0.05" mass="1" diaginertia="0.01 0.02 0.03"/>
      </body>
    </body>
    <body name="rocker" pos="0.4 0 0">
      <joint name="c" axis="0 1 0"/>
      <inertial pos="0 0 0.1" mass="1" diaginertia="0.01 0.02 0.03"/>
    </body>
  </worldbody>
  <equality><connect name="pin" body1="coupler" body2="rocker" anchor="0.3 0 0.25"/></equality>
  <tendon><fixed name="tt"><joint joint="a" coef="-2"/><joint joint="c" coef="1"/></fixed></tendon>
  <actuator>{actuator}</actuator>
</mujoco>"""


def test_a_tendon_actuator_across_one_loop_is_refused_for_what_it_is(tmp_path):
    """A four-bar has one degree of freedom: a tendon over its crank and rocker is one actuated
    coordinate through a transmission that changes with the configuration (not read). The
    refusal says so and points to a joint actuator, not to an equality that would over-constrain
    the loop; the model it points to is MuJoCo's."""
    path = write(tmp_path, FOURBAR.format(actuator='<motor tendon="tt"/>'))
    done = cli("run", path, "--quiet")
    assert done.returncode == 2 and done.stdout == ""
    assert "its tendon tt runs over joints a and c of the loop closed by equality[pin]" in done.stderr
    assert "a tendon actuator across the joints of one loop is not supported" in done.stderr
    assert "a motor on joint a" in done.stderr and "equality, or" not in done.stderr
    path = write(tmp_path, FOURBAR.format(actuator='<motor joint="a"/>'), "joint.xml")
    mech = load(path)
    result = analyze(mech, redraws=1)
    report = check_physics(path, mech, result.to_dict(), "<result>")
    assert report.ok and report.rank == result.n_base == 8, "\n".join(report.lines())
