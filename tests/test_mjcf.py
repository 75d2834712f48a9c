"""MJCF through the mujoco package: the arm's inverse dynamics are MuJoCo's own (mj_inverse
with the model's inertias equals W phi), the MJCF four-bar gives cases/fourbar.yaml's set,
equalities become closures and couplings, and what cannot be read is refused clearly."""
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

from dimsym.errors import InputError
from dimsym.io.mechanism import INERTIAL
from dimsym.io.parse import load
from dimsym.numeric.model import build_model
from dimsym.numeric.observation import sample_matrix
from dimsym.types import Status

mujoco = pytest.importorskip("mujoco", reason="the MJCF reader needs the optional extra dimsym[mjcf]")

from dimsym.io.mjcf import mjcf_document, quaternion_rotation  # noqa: E402  (after the skip)

ROOT = Path(__file__).resolve().parent.parent
MJCF = ROOT / "cases" / "mjcf"


def body_parameters(m, b: int) -> np.ndarray:
    """[XX XY XZ YY YZ ZZ MX MY MZ M] of MuJoCo body b about its frame origin, in its frame."""
    mass, c = m.body_mass[b], m.body_ipos[b]
    R = quaternion_rotation(m.body_iquat[b])
    J = R @ np.diag(m.body_inertia[b]) @ R.T + mass * (c @ c * np.eye(3) - np.outer(c, c))
    return np.array([J[0, 0], J[0, 1], J[0, 2], J[1, 1], J[1, 2], J[2, 2], *(mass * c), mass])


def lumped(m, b: int, child: int) -> np.ndarray:
    """Body b's parameters with a welded child's added (the child placed by body_pos/quat)."""
    p, R = m.body_pos[child], quaternion_rotation(m.body_quat[child])
    mass, c = m.body_mass[child], p + R @ m.body_ipos[child]
    Rc = R @ quaternion_rotation(m.body_iquat[child])
    J = Rc @ np.diag(m.body_inertia[child]) @ Rc.T + mass * (c @ c * np.eye(3) - np.outer(c, c))
    extra = np.array([J[0, 0], J[0, 1], J[0, 2], J[1, 1], J[1, 2], J[2, 2], *(mass * c), mass])
    return body_parameters(m, b) + extra


def test_arm_inverse_dynamics_are_mujocos():
    path = MJCF / "arm.xml"
    m, mech = mujoco.MjModel.from_xml_path(str(path)), load(path)
    d, model = mujoco.MjData(m), build_model(mech)
    name = lambda i: mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, i)
    ids = {name(i): i for i in range(m.nbody)}
    massive = [b.name for b in mech.bodies if not b.massless]
    assert massive == ["turret", "upper", "fore", "slider", "wrist"]  # the welded tool lumped into the wrist
    phi = np.concatenate([lumped(m, ids[n], ids["tool"]) if n == "wrist" else body_parameters(m, ids[n])
                          for n in massive])
    moving = [b.name for b in mech.bodies if b.joint != "fixed"]
    assert len(moving) == m.njnt
    order = [model.q_index(n) for n in moving]  # dimsym's index of MuJoCo joint j
    rng = np.random.default_rng(2)
    for _ in range(5):
        q, v, a = rng.uniform(-1, 1, m.nv), rng.standard_normal(m.nv), rng.standard_normal(m.nv)
        d.qpos[:], d.qvel[:], d.qacc[:] = m.qpos0 + q, v, a
        mujoco.mj_inverse(m, d)
        qo, vo, ao = np.zeros(m.nv), np.zeros(m.nv), np.zeros(m.nv)
        qo[order], vo[order], ao[order] = q, v, a
        tau = sample_matrix(model, qo, vo, ao) @ phi
        np.testing.assert_allclose(tau[order], d.qfrc_inverse, rtol=1e-9, atol=1e-9)


@pytest.mark.slow
def test_fourbar_gives_fourbar_yaml_set():
    """Same expressions once bodies and lengths are renamed (crank 1, coupler 2, rocker 3)."""
    from dimsym.pipeline import analyze
    mj, ref = analyze(load(MJCF / "fourbar.xml"), redraws=2), analyze(load(ROOT / "cases" / "fourbar.yaml"), redraws=2)
    assert mj.n_base == ref.n_base == 8
    rename = {"L_coupler_x": "L1", "L_rocker_x": "L2", "L_pin_a_x": "L3", "L_pin_b_x": "L0"}
    bodies = {"crank": "1", "coupler": "2", "rocker": "3"}
    rename |= {p + b: p + n for b, n in bodies.items() for p in INERTIAL}
    ours = {}
    for name, expr in mj.expressions.items():
        for b, n in bodies.items():
            name = name.replace(b, n)
        ours[name] = expr.xreplace({sp.Symbol(k): sp.Symbol(v) for k, v in rename.items()})
    assert set(ours) == set(ref.expressions)
    for name, expr in ref.expressions.items():
        assert sp.simplify(ours[name] - expr) == 0, name
    from dimsym.checks.verify import check_result
    data = mj.to_dict() if hasattr(mj, "to_dict") else mj.to_json()
    report = check_result(mj.mechanism, data, "<result>", redraws=1)
    assert report.ok, "\n".join(report.lines())


EQUALITIES = """<mujoco model="eq">
  <worldbody>
    <body name="a"><joint name="ja" axis="0 0 1"/><geom size="0.05" mass="1"/>
      <body name="b" pos="0.3 0 0"><joint name="jb" axis="0 0 1"/><geom size="0.05" mass="1"/></body></body>
    <body name="c" pos="0 0.2 0" euler="0 0 0.5"><joint name="jc" axis="0 0 1"/><geom size="0.05" mass="1"/></body>
  </worldbody>
  <equality>
    <connect name="pin" body1="b" body2="c" anchor="0.2 0 0"/>
    <weld name="glue" body1="a" body2="c"/>
    <joint name="gear" joint1="jc" joint2="ja" polycoef="0.1 -2 0 0 0"/>
  </equality>
  <actuator><motor joint="ja"/></actuator>
</mujoco>"""


def test_equalities(tmp_path):
    path = tmp_path / "eq.xml"
    path.write_text(EQUALITIES)
    doc = mjcf_document(path)
    pin_, glue = doc["closures"]
    assert pin_["joint"] == "spherical" and pin_["a"]["body"] == "b" and pin_["b"]["body"] == "c"
    assert [doc["lengths"][n] for n in pin_["a"]["xyz"] if n] == [0.2]
    # the anchor on c is where b's anchor is in the reference pose: (0.5, 0) seen from c at (0, 0.2) turned 0.5 rad
    m = mujoco.MjModel.from_xml_path(str(path))
    d = mujoco.MjData(m)
    mujoco.mj_kinematics(m, d)
    world = d.xpos[2] + d.xmat[2].reshape(3, 3) @ [0.2, 0, 0]
    on_c = d.xmat[3].reshape(3, 3).T @ (world - d.xpos[3])
    got = [doc["lengths"].get(v, 0) if isinstance(v, str) else v for v in pin_["b"]["xyz"]]
    np.testing.assert_allclose(got, on_c, atol=1e-12)
    assert glue["joint"] == "weld" and glue["a"]["body"] == "a" and glue["b"]["body"] == "c"
    assert doc["couplings"] == [{"body": "c", "master": "a", "ratio": -2.0, "offset": 0.1}]
    assert doc["actuated"] == ["a"]


@pytest.mark.parametrize("body, expected", [
    ('<body name="a"><freejoint/><geom size="0.1"/></body><body name="b"><freejoint/><geom size="0.1"/></body>',
     "body[b]: a second free body"),
    ('<body name="a"><freejoint/><geom size="0.1"/></body><body name="b"><joint/><geom size="0.1"/></body>',
     "body[b]: a tree fixed to the world beside the floating body a"),
    ('<body name="a"><joint name="j" axis="0 0 1"/><geom size="0.1"/><site name="s"/>'
     '<body><joint/><geom size="0.1"/><site name="t"/></body></body></worldbody>'
     '<tendon><spatial name="cable"><site site="s"/><site site="t"/></spatial></tendon>'
     '<equality><connect site1="s" site2="t"/></equality><actuator><motor name="m" tendon="cable"/></actuator>'
     '<worldbody>', "actuator[m]: tendon cable is a spatial tendon"),
    ('<body name="a"><joint name="j" axis="0 0 1"/><geom size="0.1"/><site name="s"/>'
     '<body pos="1 0 0"><joint name="k"/><geom size="0.1"/><site name="t"/></body></body></worldbody>'
     '<tendon><fixed name="both"><joint joint="j" coef="1"/><joint joint="k" coef="1"/></fixed></tendon>'
     '<equality><connect site1="s" site2="t"/></equality><actuator><motor name="m" tendon="both"/></actuator>'
     '<worldbody>', "actuator[m]: its tendon both moves 2 independent coordinates (a, a_child)"),
    ('<site name="g" pos="1 0 0"/><body name="a"><joint name="j" axis="0 0 1"/><geom size="0.1"/><site name="s"/>'
     '</body></worldbody><equality><connect site1="s" site2="g"/></equality><worldbody>', "must name its actuated"),
    ('<body name="a"><joint name="j" axis="0 0 1"/><geom size="0.1"/>'
     '<body name="b"><joint name="k" axis="0 0 1"/><geom size="0.1"/></body></body>'
     '</worldbody><equality><joint joint1="k" joint2="j" polycoef="0 1 0.5 0 0"/></equality><worldbody>',
     "expected a linear coupling"),
    ('<body name="a"><joint axis="0 0 1"/></body>', "MuJoCo cannot compile it"),
])
def test_bad_mjcf(tmp_path, body, expected):
    path = tmp_path / "bad.xml"
    path.write_text(f'<mujoco><worldbody>{body}</worldbody></mujoco>')
    with pytest.raises(InputError) as err:
        mjcf_document(path)
    assert expected in str(err.value) and str(path) in str(err.value)


def test_floating_base_wrong_shapes_refused(tmp_path):
    path = tmp_path / "two.xml"
    path.write_text('<mujoco><worldbody><body name="a"><joint/><geom size="0.1"/></body></worldbody></mujoco>')
    with pytest.raises(InputError, match=r"body\[a\]: --floating-base makes the root body float"):
        mjcf_document(path, floating_base=True)
    path.write_text('<mujoco><worldbody><body name="a"><geom size="0.1"/></body><body name="b"><geom size="0.1"/>'
                    '</body></worldbody></mujoco>')
    with pytest.raises(InputError, match="needs one root body .* found 2: a, b"):
        mjcf_document(path, floating_base=True)


def test_hostile_mjcf_refused(tmp_path):
    path = tmp_path / "bomb.xml"
    path.write_text('<!DOCTYPE m [<!ENTITY a "aaaa">]><mujoco>&a;</mujoco>')
    with pytest.raises(InputError, match="DOCTYPE and ENTITY"):
        mjcf_document(path)


@pytest.mark.parametrize("reference", ['<include file="/etc/hostname"/>', '<include file="../outside.xml"/>',
                                       '<asset><mesh name="m" file="/dev/zero"/></asset>',
                                       '<compiler meshdir="/etc"/>'])
def test_files_outside_the_model_folder_are_never_read(tmp_path, reference):
    """MuJoCo would read any file an MJCF names; an untrusted model names only its own."""
    path = tmp_path / "model" / "robot.xml"
    path.parent.mkdir()
    (tmp_path / "outside.xml").write_text("<mujoco/>")
    path.write_text(f'<mujoco>{reference}<worldbody><body><joint type="hinge"/><geom size="0.1"/></body>'
                    '</worldbody></mujoco>')
    with pytest.raises(InputError, match="inside the model's folder|asset folders"):
        mjcf_document(path)


FREE_BODY = """<mujoco model="free body">
  <worldbody>
    <body name="trunk" pos="0 0 1" euler="0.1 0.2 0.3">
      {free}
      <geom type="box" size="0.2 0.1 0.05" mass="5"/>
      <body name="l1" pos="0.2 0 0"><joint type="hinge" axis="0 1 0"/>
        <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.03" mass="1"/>
        <body name="l2" pos="0.3 0 0"><joint type="hinge" axis="1 0 0"/>
          <geom type="capsule" fromto="0 0 0 0 0 -0.3" size="0.03" mass="1"/></body></body></body>
  </worldbody>
</mujoco>"""

FREE_BODY_URDF = """<robot name="free body">
  <link name="trunk"/><link name="l1"/><link name="l2"/>
  <joint name="j1" type="revolute"><parent link="trunk"/><child link="l1"/><origin xyz="0.2 0 0"/><axis xyz="0 1 0"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0.3 0 0"/><axis xyz="1 0 0"/></joint>
</robot>"""


def test_free_body_with_two_hinges_has_24_base_parameters(tmp_path):
    """The trunk keeps its ten parameters on a floating base, whether the file's <freejoint/>
    or --floating-base says it floats: 24, MuJoCo's own rank, as from the URDF (the importer
    dropped the trunk's parameters and gave 17)."""
    from mujoco_rank import mujoco_rank

    from dimsym.pipeline import analyze
    free, bare, urdf = tmp_path / "free.xml", tmp_path / "bare.xml", tmp_path / "free.urdf"
    free.write_text(FREE_BODY.format(free="<freejoint/>"))
    bare.write_text(FREE_BODY.format(free=""))
    urdf.write_text(FREE_BODY_URDF)
    assert mujoco_rank(free) == (24, 30)
    for mech in (load(free), load(free, floating_base=True), load(bare, floating_base=True),
                 load(urdf, floating_base=True)):
        result = analyze(mech, redraws=1)
        assert (mech.floating, result.n_standard, result.n_base) == (True, 30, 24)
        assert "Mtrunk" in mech.parameter_names
        assert not result.unresolved and all(
            t.status is Status.VERIFIED for b in result.base_parameters for t in b.terms
        )


BALLS = """<mujoco model="balls">
  <worldbody>
    <body name="a" pos="0 0 1"><joint name="shoulder" type="ball" pos="0 0 0.05"/>
      <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.03" mass="1"/>
      <body name="b" pos="0.3 0 0"><joint type="hinge" axis="0 1 0"/>
        <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.03" mass="1"/>
        <body name="c" pos="0.3 0.1 0"><joint type="ball"/><geom type="sphere" size="0.05" mass="1"/></body>
      </body></body>
  </worldbody>
  <keyframe><key name="home" qpos="0.9238795 0.3826834 0 0  0.3  0.9238795 0 0 0.3826834"/></keyframe>
</mujoco>"""


def test_ball_joints_are_spherical_rows_at_their_anchor(tmp_path):
    """A ball is one spherical row at its anchor (a massless row and the body back at its origin
    when the anchor is off it); the keyframe's quaternions (w x y z) are its q0 as x y z w."""
    path = tmp_path / "balls.xml"
    path.write_text(BALLS)
    rows = {r["name"]: r for r in mjcf_document(path)["bodies"]}
    shoulder, c = rows["a_shoulder"], rows["c"]
    assert (shoulder["joint"], shoulder["massless"], rows["a"]["joint"], rows["a"]["parent"]) == \
        ("spherical", True, "fixed", "a_shoulder")
    assert shoulder["origin"]["xyz"][2] and rows["a"]["origin"]["xyz"][2]  # the anchor, then back to the body
    assert c["joint"] == "spherical" and "massless" not in c and "axis" not in c and "c_ball" not in rows
    np.testing.assert_allclose(shoulder["q0"], [np.sin(np.pi / 8), 0, 0, np.cos(np.pi / 8)], atol=1e-6)
    np.testing.assert_allclose(c["q0"], [0, 0, np.sin(np.pi / 8), np.cos(np.pi / 8)], atol=1e-6)


def test_ball_joints_in_a_model_with_loops_are_three_hinges(tmp_path):
    """Loops are closed over one-variable joints: there a ball is three hinge rows x, y, z at its
    anchor, no length between them, its keyframe as x-y-z angles."""
    loop = BALLS.replace("</worldbody>", '<body name="d" pos="0.5 0 1"><joint axis="0 1 0"/><geom size="0.05" '
                         'mass="1"/></body></worldbody><equality><connect body1="c" body2="d" anchor="0 0 0"/>'
                         '</equality><actuator><motor joint="elbow"/></actuator>')
    path = tmp_path / "loop.xml"
    path.write_text(loop.replace('<joint type="hinge" axis="0 1 0"/>', '<joint name="elbow" axis="0 1 0"/>'))
    doc = mjcf_document(path)
    rows = {r["name"]: r for r in doc["bodies"]}
    assert [rows[n].get("axis", [0.0, 0.0, 1.0]) for n in ("a_shoulder_x", "a_shoulder_y", "a_shoulder_z")] == \
        [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
    assert rows["a_shoulder_y"]["origin"]["xyz"] == [0, 0, 0] and rows["c"]["joint"] == "revolute"
    np.testing.assert_allclose([rows[n]["q0"] for n in ("c_ball_x", "c_ball_y", "c")], [0, 0, np.pi / 4], atol=1e-6)
    assert not any(r["joint"] == "spherical" for r in doc["bodies"]) and doc["closures"]


GRIPPER = """<mujoco model="gripper">
  <worldbody>
    <body name="left"><joint name="drive_l" axis="0 0 1"/><geom size="0.02" mass="0.1"/>
      <body name="tip_l" pos="0.1 0 0"><joint name="tip_l" axis="0 0 1"/><geom size="0.02" mass="0.1"/>
        <site name="s_l" pos="0.05 0 0"/></body></body>
    <body name="right" pos="0 0.1 0"><joint name="drive_r" axis="0 0 1"/><geom size="0.02" mass="0.1"/>
      <body pos="0.1 0 0"><joint axis="0 0 1"/><geom size="0.02" mass="0.1"/></body></body>
    <body name="bar" pos="0.15 0 0"><joint name="bar" axis="0 0 1"/><geom size="0.02" mass="0.1"/>
      <site name="s_b" pos="0 0 0"/></body>
  </worldbody>
  <tendon><fixed name="split"><joint joint="drive_l" coef="0.5"/><joint joint="drive_r" coef="0.5"/></fixed>
    <fixed name="pair"><joint joint="drive_l" coef="2"/><joint joint="drive_r" coef="4"/></fixed></tendon>
  <equality><tendon name="mirror" tendon1="pair" polycoef="0.2 0 0 0 0"/>
    <connect site1="s_l" site2="s_b"/></equality>
  <actuator><general name="fingers" tendon="split"/></actuator>
  {keyframe}
</mujoco>"""


def test_tendons_couple_and_actuate(tmp_path):
    """A fixed-tendon equality 2 q_l + 4 q_r = 0.2 is the coupling q_l = -2 q_r + 0.1, and the
    tendon actuator over both drives the one coordinate they follow, q_r."""
    path = tmp_path / "gripper.xml"
    path.write_text(GRIPPER.format(keyframe=""))
    doc = mjcf_document(path)
    assert doc["couplings"] == [{"body": "left", "master": "right", "ratio": -2.0, "offset": 0.1}]
    assert doc["actuated"] == ["right"]
    assert [r["name"] for r in doc["bodies"] if r["parent"] == "right"] == ["right_child"]  # unnamed: after its parent


def test_keyframe_of_a_coupled_joint_is_its_masters(tmp_path):
    path = tmp_path / "gripper.xml"
    consistent = '<keyframe><key name="home" qpos="-0.5 0 0.3 0 0"/></keyframe>'  # q_l = -2 (0.3) + 0.1
    path.write_text(GRIPPER.format(keyframe=consistent))
    rows = {r["name"]: r for r in mjcf_document(path)["bodies"]}
    assert "q0" not in rows["left"] and rows["right"]["q0"] == pytest.approx(0.3)
    path.write_text(GRIPPER.format(keyframe=consistent.replace("-0.5", "0.5")))
    with pytest.raises(InputError, match=r"keyframe\[home\]: joint drive_l is at 0.5 .* joint drive_r"):
        mjcf_document(path)


def test_unnamed_joints_are_named_after_their_body(tmp_path):
    path = tmp_path / "unnamed.xml"
    path.write_text('<mujoco><worldbody><body name="link1"><joint/><geom size="0.1"/><body pos="1 0 0">'
                    '<joint pos="0.1 0 0"/><geom size="0.1"/></body></body></worldbody></mujoco>')
    names = [r["name"] for r in mjcf_document(path)["bodies"]]
    assert names == ["link1", "link1_child_joint", "link1_child"]


def test_includes_and_asset_folders_inside_the_model_folder(tmp_path):
    """Included files are read (resolved, as MuJoCo does, from the main file's folder) and so
    are meshdir files inside the folder; one naming a file outside is refused, however deep."""
    (tmp_path / "parts").mkdir()
    (tmp_path / "parts" / "arm.xml").write_text('<mujoco><include file="parts/joint.xml"/></mujoco>')
    (tmp_path / "parts" / "joint.xml").write_text(
        '<mujoco><worldbody><body name="a"><joint/><geom size="0.1"/></body></worldbody></mujoco>')
    main = tmp_path / "robot.xml"
    main.write_text('<mujoco><compiler meshdir="parts"/><include file="parts/arm.xml"/></mujoco>')
    assert [r["name"] for r in mjcf_document(main)["bodies"]] == ["a"]
    (tmp_path / "parts" / "joint.xml").write_text(
        '<mujoco><asset><mesh name="m" file="../../x.stl"/></asset>'
        '<worldbody><body><joint/><geom size="0.1"/></body></worldbody></mujoco>'
    )
    with pytest.raises(InputError, match=r"joint.xml: mesh.file: '../../x.stl': expected a file or folder inside"):
        mjcf_document(main)
    (tmp_path / "parts" / "joint.xml").write_text('<mujoco><include file="parts/joint.xml"/></mujoco>')
    with pytest.raises(InputError, match="include: expected at most"):
        mjcf_document(main)


FIVE_BAR = """<mujoco model="adaptive finger">
  <worldbody>
    <body name="driver"><joint name="drive" axis="0 0 1"/><geom size="0.02" mass="0.1"/>
      <body name="coupler" pos="0.1 0 0"><joint name="c" axis="0 0 1"/><geom size="0.02" mass="0.1"/></body></body>
    <body name="spring_link" pos="0 0.05 0"><joint name="spring" axis="0 0 1" stiffness="{stiffness}"/>
      <geom size="0.02" mass="0.1"/>
      <body name="follower" pos="0.12 0 0"><joint name="f" axis="0 0 1"/><geom size="0.02" mass="0.1"/>
        <site name="tip" pos="0.04 -0.03 0"/></body></body>
  </worldbody>
  <equality><connect body1="follower" body2="coupler" anchor="0.04 -0.03 0"/></equality>
  <actuator><motor joint="drive"/></actuator>
</mujoco>"""


def test_spring_loaded_joints_left_free_by_the_actuators_are_coordinates(tmp_path):
    """A planar five-bar with one motor has two degrees of freedom: the spring-loaded joint the
    motor leaves free is the second independent coordinate (as in the Robotiq 2F-85); without
    the spring it is not taken, and the analysis says the motion is not determined."""
    from dimsym.errors import MechanismError
    from dimsym.pipeline import analyze
    path = tmp_path / "finger.xml"
    path.write_text(FIVE_BAR.format(stiffness=0.05))
    assert mjcf_document(path)["actuated"] == ["driver", "spring_link"]
    assert analyze(load(path), redraws=1).n_base > 0
    path.write_text(FIVE_BAR.format(stiffness=0))
    assert mjcf_document(path)["actuated"] == ["driver"]
    with pytest.raises(MechanismError, match="do not determine the motion"):
        analyze(load(path), redraws=1)


def test_errors_in_the_imported_reading_name_rows_not_document_keys(tmp_path):
    path = tmp_path / "cycle.xml"
    path.write_text('<mujoco><worldbody><body name="a"><joint name="j"/><geom size="0.1"/><body name="b">'
                    '<joint name="k"/><geom size="0.1"/></body></body></worldbody><equality>'
                    '<joint joint1="j" joint2="k"/><joint joint1="k" joint2="j"/></equality></mujoco>')
    with pytest.raises(InputError) as err:
        load(path)
    assert str(err.value).startswith(f"{path}: coupling of a")
    assert "couplings[" not in str(err.value) and "dimsym import" in str(err.value)


def test_floating_base_torques_are_mujocos_in_pinocchio_coordinates(tmp_path):
    """W phi with the file's inertials equals mj_inverse on a free body with two hinges, once
    MuJoCo's free-joint state is converted as docs/mjcf.md says (quaternion w last, linear
    velocity and force into the body frame, the acceleration's ω × v term)."""
    path = tmp_path / "free.xml"
    path.write_text(FREE_BODY.format(free="<freejoint/>"))
    m, mech = mujoco.MjModel.from_xml_path(str(path)), load(path)
    d, model = mujoco.MjData(m), build_model(mech)
    assert [b.name for b in mech.bodies] == ["trunk", "l1", "l2"]
    phi = np.concatenate([body_parameters(m, b) for b in (1, 2, 3)])
    rng = np.random.default_rng(4)
    for _ in range(5):
        qpos = m.qpos0.copy()
        mujoco.mj_integratePos(m, qpos, rng.uniform(-2, 2, m.nv), 1.0)
        v, a = rng.standard_normal(m.nv), rng.standard_normal(m.nv)
        d.qpos[:], d.qvel[:], d.qacc[:] = qpos, v, a
        mujoco.mj_inverse(m, d)
        R = np.zeros(9)
        mujoco.mju_quat2Mat(R, qpos[3:7])
        R = R.reshape(3, 3)
        linear = R.T @ v[:3]
        q = np.r_[qpos[:3], qpos[4:7], qpos[3], qpos[7:] - m.qpos0[7:]]
        tau = sample_matrix(model, q, np.r_[linear, v[3:]], np.r_[R.T @ a[:3] - np.cross(v[3:6], linear), a[3:]]) @ phi
        np.testing.assert_allclose(tau, np.r_[R.T @ d.qfrc_inverse[:3], d.qfrc_inverse[3:]], rtol=1e-9, atol=1e-9)


def test_joints_off_the_body_origin_share_their_anchor(tmp_path):
    """Two joints in one body, the second off its origin: the anchor is one named length, the
    body row goes back by its negative, so re-drawn geometries are MuJoCo's own family (apart,
    the body origin left the first joint's axis there and every weight was nominal-only)."""
    from mujoco_rank import mujoco_rank

    from dimsym.pipeline import analyze
    path = tmp_path / "two.xml"
    path.write_text('<mujoco model="two"><worldbody><body name="l1" pos="0 0 0.5"><joint name="j1a" axis="0 0 1"/>'
                    '<joint name="j1b" axis="1 0 0" pos="0.1 0 0"/><geom type="sphere" size="0.05" mass="1"/>'
                    '</body></worldbody></mujoco>')
    rows = {r["name"]: r for r in mjcf_document(path)["bodies"]}
    assert rows["l1_j1b"]["origin"]["xyz"] == ["L_l1_j1b_anchor_x", 0, 0]
    assert rows["l1"]["origin"]["xyz"] == ["-L_l1_j1b_anchor_x", 0, 0]
    result = analyze(load(path), redraws=2)
    assert result.n_base == mujoco_rank(path)[0] and not result.warnings
    assert all(t.status is Status.VERIFIED for p in result.base_parameters for t in p.terms[1:])


def test_a_weld_with_an_anchor_closes_where_mujoco_says(tmp_path):
    """MuJoCo's weld puts body2's anchor (eq_data[0:3]) at relpose in body1: the closure frames
    coincide at qpos0 (before, the anchor was dropped and the loop could not be closed)."""
    path = tmp_path / "weld.xml"
    path.write_text(
        '<mujoco><worldbody><body name="a" pos="0.1 0.2 0.3" euler="0.3 0.2 0.1"><joint axis="0 0 1"/>'
        '<geom size=".1"/><body name="b" pos="0.4 0 0"><joint axis="0 1 0"/><geom size=".1"/></body></body>'
        '<body name="c" pos="0.5 -0.1 0.2" euler="0.5 -0.4 0.7"><joint axis="1 0 0"/><geom size=".1"/>'
        '</body></worldbody><equality><weld body1="b" body2="c" anchor="0.1 0.05 -0.02"/></equality>'
        '<actuator><motor joint="a_joint"/></actuator></mujoco>'.replace(
            '<joint axis="0 0 1"/>', '<joint name="a_joint" axis="0 0 1"/>'
        )
    )
    doc = mjcf_document(path)
    m = mujoco.MjModel.from_xml_path(str(path))
    d = mujoco.MjData(m)
    mujoco.mj_kinematics(m, d)
    world = lambda body, frame: (d.xpos[body] + d.xmat[body].reshape(3, 3) @ frame)
    numbers = lambda xyz: [doc["lengths"].get(v, 0.0) if isinstance(v, str) else v for v in xyz]
    (weld,) = doc["closures"]
    np.testing.assert_allclose(world(2, numbers(weld["a"]["xyz"])), world(3, numbers(weld["b"]["xyz"])), atol=1e-12)


@pytest.mark.parametrize(
    "text, expected",
    [
        (
            '<mujoco><asset><texture name="t" type="2d" builtin="checker" width="40000" height="40000"/></asset>'
            '<worldbody><body><joint/><geom size="0.1"/></body></worldbody></mujoco>',
            "texture.width/height: expected at most",
        ),
        (
            '<mujoco><size memory="100G"/><worldbody><body><joint/><geom size="0.1"/></body></worldbody></mujoco>',
            "size.memory: expected at most",
        ),
        ('<mujoco><asset><model name="m" file="other.xml"/></asset><worldbody/></mujoco>', "asset models"),
    ],
)
def test_allocations_and_asset_models_a_file_asks_for_are_refused(tmp_path, text, expected):
    (tmp_path / "other.xml").write_text("<mujoco/>")
    path = tmp_path / "robot.xml"
    path.write_text(text)
    with pytest.raises(InputError, match=expected):
        mjcf_document(path)


def test_the_main_file_must_be_a_regular_file_and_includes_resolve_as_mujoco_does(tmp_path):
    import os
    fifo = tmp_path / "fifo.xml"
    os.mkfifo(fifo)
    with pytest.raises(InputError, match="expected a regular file"):
        mjcf_document(fifo)
    (tmp_path / "sub").mkdir()  # a nested include found beside the including file, after the main folder
    (tmp_path / "sub" / "inner.xml").write_text('<mujoco><include file="x.xml"/></mujoco>')
    (tmp_path / "sub" / "x.xml").write_text('<mujoco><worldbody><body name="a"><joint/><geom size="0.1"/></body>'
                                            '</worldbody></mujoco>')
    main = tmp_path / "robot.xml"
    main.write_text('<mujoco><include file="sub/inner.xml"/></mujoco>')
    assert [r["name"] for r in mjcf_document(main)["bodies"]] == ["a"]
    outside = tmp_path / "outside"  # a main file that is a link: includes resolve from the link's folder
    (outside / "model").mkdir(parents=True)
    (tmp_path / "model").mkdir()
    (outside / "model" / "real.xml").write_text('<mujoco><include file="inc.xml"/></mujoco>')
    (outside / "model" / "inc.xml").write_text("<mujoco/>")
    (tmp_path / "model" / "inc.xml").symlink_to(tmp_path / "sub" / "x.xml")
    (tmp_path / "model" / "robot.xml").symlink_to(outside / "model" / "real.xml")
    with pytest.raises(InputError, match="inside the model's folder"):
        mjcf_document(tmp_path / "model" / "robot.xml")


def test_chained_couplings_with_a_keyframe_and_ball_actuators(tmp_path):
    path = tmp_path / "chain.xml"
    body = ('<body name="l1"><joint name="j1" axis="0 0 1"/><geom size="0.05" mass="1"/><body name="l2" pos="0.3 0 0">'
            '<joint name="j2" axis="0 1 0"/><geom size="0.05" mass="1"/><body name="l3" pos="0.3 0 0">'
            '<joint name="j3" axis="0 1 0"/><geom size="0.05" mass="1"/></body></body></body>')
    path.write_text(f'<mujoco><worldbody>{body}</worldbody><equality><joint joint1="j2" joint2="j1" '
                    'polycoef="0 0.5 0 0 0"/><joint joint1="j3" joint2="j2" polycoef="0 2 0 0 0"/></equality>'
                    '<keyframe><key name="home" qpos="0.2 0.1 0.2"/></keyframe></mujoco>')
    rows = {r["name"]: r for r in mjcf_document(path)["bodies"]}
    assert rows["l1"]["q0"] == pytest.approx(0.2) and "q0" not in rows["l2"] and "q0" not in rows["l3"]
    path.write_text(
        '<mujoco><worldbody><body name="a"><joint name="jb" type="ball"/><geom size="0.1"/><site name="s"/>'
        '<body name="b" pos="1 0 0"><joint name="k"/><geom size="0.1"/><site name="t" pos="0.1 0 0"/></body>'
        '</body></worldbody><equality><connect site1="s" site2="t"/></equality>'
        '<actuator><motor name="m" joint="jb" gear="0 0 1"/></actuator></mujoco>'
    )
    with pytest.raises(InputError, match=r"actuator\[m\]: an actuator on the ball joint jb is not read"):
        mjcf_document(path)


def test_joints_of_a_body_at_one_point_share_its_anchor(tmp_path):
    """A universal hip (two hinges at one anchor off the thigh's origin) is one point: one set
    of anchor lengths, nothing tied, MuJoCo's rank (named twice, the anchors' equal values
    made the nominal geometry special)."""
    from mujoco_rank import mujoco_rank

    from dimsym.pipeline import analyze
    path = tmp_path / "hip.xml"
    path.write_text('<mujoco model="hip"><worldbody><body name="torso" pos="0 0 1"><freejoint/>'
                    '<geom size="0.1" mass="5"/><body name="thigh" pos="0 0.1 -0.1">'
                    '<joint name="hip_x" axis="1 0 0" pos="0 0 0.05"/><joint name="hip_y" axis="0 1 0" pos="0 0 0.05"/>'
                    '<geom type="capsule" fromto="0 0 0 0 0 -0.3" size="0.03" mass="1"/></body></body>'
                    '</worldbody></mujoco>')
    rows = {r["name"]: r for r in mjcf_document(path)["bodies"]}
    assert rows["thigh_hip_y"]["origin"]["xyz"] == [0, 0, 0]
    assert rows["thigh"]["origin"]["xyz"][:2] == [0, 0] and rows["thigh"]["origin"]["xyz"][2].endswith("_anchor_z")
    result = analyze(load(path), redraws=2)
    assert result.n_base == mujoco_rank(path)[0] and not result.mechanism.tied and not result.warnings


ARM_XML = Path(__file__).resolve().parents[1] / "cases" / "mjcf" / "arm.xml"


@pytest.mark.parametrize("old, new, words", [
    ('pos="0.4 0 0"', 'pos="0.4 0 nan"', "body[fore]: its pos is not finite"),
    ('axis="0 0 1" pos="-0.02', 'axis="nan 0 1" pos="-0.02', "joint[elbow]: its axis is not finite"),
    ('euler="0 0 20"', 'euler="inf 0 20"', "body[fore]: its orientation is not finite"),
    ('mass="1.5"', 'mass="nan"', ":13: a number: a NaN, which MuJoCo would replace"),
    ('name="elbow" type="hinge"', 'name="elbow" type="hinge" ref="inf"', "joint[elbow]: its ref is not finite"),
])
def test_a_nan_or_inf_of_an_mjcf_is_one_input_error(tmp_path, capsys, old, new, words):
    """A NaN or inf in an MJCF ended in a traceback (convert's pi_multiple), or, in a geom's mass,
    was replaced by MuJoCo from the density without a word; MuJoCo's warning was printed beside.
    Now: one line naming the element (or the line), exit 2."""
    from dimsym.cli import main
    text = ARM_XML.read_text()
    assert old in text
    path = tmp_path / "arm.xml"
    path.write_text(text.replace(old, new, 1))
    assert main(["run", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and words in err and "Traceback" not in err and "WARNING" not in err
