"""Every URDF of example-robot-data through dimsym (marked robots: run with --robots after
pip install -e '.[robots]'). The reading tests take about 20 s each for the 69 files, the
whole analysis about 2 minutes; --robot-seconds S and --robot-memory GB make a robot over
them fail instead of holding up the others (see scripts/bench_robots.txt).

For each file the test decides by itself, from the XML, whether the
robot can be analysed on a fixed base (`unreadable`): a file with no link, no moving joint
or a mimic naming no joint must give one clear InputError line naming the file; any other
must give a result whose count is pinocchio's rank of its own regressor
(`buildModelFromUrdf`: fixed base, fixed joints lumped, gravity -z), whose expressions pass
the row-space check, and whose every weight has its expression (none numeric)."""
from __future__ import annotations

import math
import signal
import xml.etree.ElementTree as ET
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pytest

from dimsym.errors import InputError

from robot_data import ABSENT, urdf_files

SNAP = 1e-3  # radians: docs/FORMAT.md's snapping of rpy values (to multiples of pi/12) and axis components
ZERO_LENGTH = 1e-6  # metres: docs/FORMAT.md's zero translation


def robot_id(path: Path) -> str:
    """<package>/<file stem>: stems alone repeat (two anymal.urdf)."""
    return f"{path.parent.parent.name.removesuffix('_description')}/{path.stem}"


ROBOTS = urdf_files()  # the URDF files the installed example-robot-data ships (none if absent)


def unreadable(root: ET.Element) -> str | None:
    """Why this URDF cannot be analysed on a fixed base, or None if it can."""
    joints = root.findall("joint")
    if not root.findall("link"):
        return "no link"
    if all(j.get("type") == "fixed" for j in joints):
        return "no moving joint"
    names = {j.get("name") for j in joints}
    if any(m.get("joint") not in names for m in root.iter("mimic")):
        return "a mimic naming no joint"
    return None


def snapped(root: ET.Element) -> str:
    """The URDF text with docs/FORMAT.md's rules applied: joint rpy values within SNAP of a
    multiple of pi/12 put on it, xyz components below ZERO_LENGTH and (normalised) axis
    components below SNAP made 0."""
    step = math.pi / 12
    for joint in root.iterfind("joint"):
        origin, axis = joint.find("origin"), joint.find("axis")
        if origin is not None and origin.get("rpy"):
            values = [float(v) for v in origin.get("rpy").split()]
            values = [round(v / step) * step if abs(v - round(v / step) * step) <= SNAP else v for v in values]
            origin.set("rpy", " ".join(repr(v) for v in values))
        if origin is not None and origin.get("xyz"):
            values = [float(v) for v in origin.get("xyz").split()]
            origin.set("xyz", " ".join(repr(v if abs(v) >= ZERO_LENGTH else 0.0) for v in values))
        if axis is not None and axis.get("xyz") and joint.get("type") != "fixed":  # fixed joints have 0 0 0 too
            values = np.array([float(v) for v in axis.get("xyz").split()])
            values = np.where(np.abs(values / np.linalg.norm(values)) > SNAP, values, 0.0)
            axis.set("xyz", " ".join(repr(float(v)) for v in values / np.linalg.norm(values)))
    return ET.tostring(root, encoding="unicode")


def coupling_map(model, root: ET.Element) -> np.ndarray:
    """G (nv x independent): the velocities of all joints from those of the independent ones,
    `<mimic>` joints following their master (q_f = multiplier * q_m + offset)."""
    mimics = {j.get("name"): (j.find("mimic").get("joint"), float(j.find("mimic").get("multiplier", "1")))
              for j in root.findall("joint") if j.find("mimic") is not None and j.get("type") != "fixed"}
    index = {n: model.joints[model.getJointId(n)].idx_v for n in (*mimics, *(m for m, _ in mimics.values()))}
    free = [k for k in range(model.nv) if k not in {index[f] for f in mimics}]
    G = np.zeros((model.nv, len(free)))
    G[free, range(len(free))] = 1.0

    def resolve(name, depth=0):  # a mimic of a mimic follows the root master
        assert depth < len(mimics), "a loop of mimic joints"
        master, ratio = mimics[name]
        if master in mimics:
            resolve(master, depth + 1)
        G[index[name]] = ratio * G[index[master]]
    for name in mimics:
        resolve(name)
    return G


def pinocchio_rank(model, G: np.ndarray, samples: int = 30) -> int:
    """Rank of pinocchio's joint-torque regressor at random states, projected on the
    independent joints: W = [G^T Y(q, v, a)] stacked."""
    import pinocchio as pin
    data, rng = model.createData(), np.random.default_rng(5)
    blocks = []
    for _ in range(samples):
        q = pin.integrate(model, pin.neutral(model), G @ rng.uniform(-np.pi, np.pi, G.shape[1]))  # continuous: cos, sin
        v, a = G @ rng.standard_normal(G.shape[1]), G @ rng.standard_normal(G.shape[1])
        blocks.append(G.T @ pin.computeJointTorqueRegressor(model, data, q, v, a))
    W = np.vstack(blocks)
    W = W[:, np.linalg.norm(W, axis=0) > 1e-9]
    return int(np.linalg.matrix_rank(W / np.linalg.norm(W, axis=0), 1e-9))


def test_unreadable_and_snapped_decide_by_themselves():
    """The test's own helpers, on small robots written here."""
    def robot(joints: str) -> ET.Element:
        return ET.fromstring(f"<robot name='r'><link name='a'/><link name='b'/>{joints}</robot>")
    assert unreadable(ET.fromstring("<robot name='r'/>")) == "no link"
    assert (
        unreadable(robot("<joint name='j' type='fixed'><parent link='a'/><child link='b'/></joint>"))
        == "no moving joint"
    )
    mimic = "<joint name='j' type='revolute'><parent link='a'/><child link='b'/><mimic joint='k'/></joint>"
    assert unreadable(robot(mimic)) == "a mimic naming no joint"
    assert unreadable(robot(mimic.replace("'k'", "'j'"))) is None
    text = snapped(robot("<joint name='j' type='revolute'><parent link='a'/><child link='b'/>"
                         "<origin rpy='1.57 0.3 -3.1414' xyz='7e-7 -0.2 1e-6'/><axis xyz='0 -2 -1e-7'/></joint>"))
    joint = ET.fromstring(text).find("joint")
    assert [float(v) for v in joint.find("origin").get("rpy").split()] == [math.pi / 2, 0.3, -math.pi]
    assert [float(v) for v in joint.find("origin").get("xyz").split()] == [0.0, -0.2, 1e-6]
    assert [float(v) for v in joint.find("axis").get("xyz").split()] == [0.0, -1.0, 0.0]


def pinocchio_urdf(root: ET.Element, floating: bool = False):
    """Pinocchio's own model of the (snapped) URDF, on a free flyer if `floating`, and its coupling map G."""
    import pinocchio as pin
    text = snapped(root)
    model = pin.buildModelFromXML(text, pin.JointModelFreeFlyer()) if floating else pin.buildModelFromXML(text)
    return model, coupling_map(model, ET.fromstring(text))


def redrawn(root: ET.Element, seed: int = 11) -> ET.Element:
    """The snapped URDF with every non-zero joint translation scaled by a random factor in
    [0.5, 1.5] and every angle that is not snapped moved by up to 0.3 rad: a generic geometry."""
    root = ET.fromstring(snapped(root))
    rng, step = np.random.default_rng(seed), math.pi / 12
    for origin in root.iterfind("joint/origin"):
        if origin.get("xyz"):
            origin.set("xyz", " ".join(repr(float(v) * rng.uniform(0.5, 1.5)) for v in origin.get("xyz").split()))
        if origin.get("rpy"):
            values = [float(v) for v in origin.get("rpy").split()]
            origin.set(
                "rpy",
                " ".join(
                    repr(v if abs(v - round(v / step) * step) < 1e-12 else v + rng.uniform(-0.3, 0.3)) for v in values
                ),
            )
    return root


def assert_same_link_frames(root: ET.Element, mech, urdf_model, configurations: int = 3) -> None:
    """Every link frame dimsym models sits where pinocchio's URDF model puts it (world
    placement within 1e-9 m and rad) at random joint values, mimic joints following theirs."""
    import pinocchio as pin

    from dimsym.io.convert import unique_names
    from dimsym.numeric.model import build_model
    ours = build_model(mech)
    links = [link.get("name") for link in root.findall("link")]
    name = dict(zip(links, unique_names(links, taken={"base"})))
    joint_of = {j.find("child").get("link"): j for j in root.findall("joint")}
    moving = {link: j for link, j in joint_of.items() if j.get("type") != "fixed"}
    assert {name[link] for link in moving} <= {f.name for f in ours.pin_model.frames}, "a moved link was dropped"
    rng = np.random.default_rng(7)
    for _ in range(configurations):
        theta = {j.get("name"): rng.uniform(-np.pi, np.pi) for j in moving.values()}
        for j in moving.values():
            mimic = j.find("mimic")
            if mimic is not None:
                theta[j.get("name")] = (float(mimic.get("multiplier", "1")) * theta[mimic.get("joint")]
                                        + float(mimic.get("offset", "0")))
        v = np.zeros(urdf_model.nv)
        for joint, value in theta.items():
            v[urdf_model.joints[urdf_model.getJointId(joint)].idx_v] = value
        q_urdf = pin.integrate(urdf_model, pin.neutral(urdf_model), v)
        q_ours = pin.neutral(ours.pin_model)
        for link, j in moving.items():
            q_ours[ours.q_index(name[link])] = theta[j.get("name")]
        data_urdf, data_ours = urdf_model.createData(), ours.pin_model.createData()
        pin.framesForwardKinematics(urdf_model, data_urdf, q_urdf)
        pin.framesForwardKinematics(ours.pin_model, data_ours, q_ours)
        for link in links:
            if link in name and ours.pin_model.existFrame(name[link]) and name[link] != "base":
                expected = data_urdf.oMf[urdf_model.getFrameId(link, pin.FrameType.BODY)].homogeneous
                got = data_ours.oMf[ours.pin_model.getFrameId(name[link], pin.FrameType.OP_FRAME)].homogeneous
                assert np.allclose(got, expected, atol=1e-9), f"link {link}: {got} != {expected}"


@contextmanager
def limits(seconds: float | None, memory_gb: float | None):
    """Fail the test when the block runs longer than `seconds` (checked between Python
    bytecodes, so a long numpy call finishes first) or allocates more than `memory_gb` of
    address space (a MemoryError instead of the machine running out); None: no limit."""
    import resource
    previous_memory = resource.getrlimit(resource.RLIMIT_AS)
    if memory_gb is not None:
        with open("/proc/self/statm") as statm:
            used = int(statm.read().split()[0]) * resource.getpagesize()
        resource.setrlimit(resource.RLIMIT_AS, (used + int(memory_gb * 2 ** 30), previous_memory[1]))
    def stop(signum, frame):
        pytest.fail(f"the analysis took longer than --robot-seconds={seconds:g}", pytrace=False)
    previous_handler = signal.signal(signal.SIGALRM, stop)
    if seconds is not None:
        signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    except MemoryError:
        pytest.fail(f"the analysis needed more than --robot-memory={memory_gb:g} GB", pytrace=False)
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous_handler)
        resource.setrlimit(resource.RLIMIT_AS, previous_memory)


def assert_clear_refusal(path: Path) -> None:
    from dimsym.io.parse import load
    with pytest.raises(InputError) as error:
        load(path)
    message = str(error.value)
    assert "\n" not in message and message.startswith(f"{path}: ") and error.value.expected, message


@pytest.mark.robots
@pytest.mark.skipif(not ROBOTS, reason=ABSENT)
@pytest.mark.parametrize("path", ROBOTS, ids=[robot_id(p) for p in ROBOTS])
def test_every_robot_is_read_as_pinocchio_reads_it(path):
    """The fast half: the kinematics and the numeric count of every robot (seconds for all)."""
    from dimsym.io.parse import load
    from dimsym.pipeline import numeric_stage
    root = ET.parse(path).getroot()
    if unreadable(root) is not None:
        return assert_clear_refusal(path)
    mech = load(path)
    model, G = pinocchio_urdf(root)
    assert_same_link_frames(root, mech, model)
    assert numeric_stage(mech)[0].rank == pinocchio_rank(model, G)


@pytest.mark.robots
@pytest.mark.skipif(not ROBOTS, reason=ABSENT)
@pytest.mark.parametrize("path", ROBOTS, ids=[robot_id(p) for p in ROBOTS])
def test_every_robot_on_a_floating_base_is_pinocchios_free_flyer(path):
    """--floating-base: the numeric count is the rank of pinocchio's free-flyer regressor (the
    lone quadrotor bodies too: a free body, 10 parameters)."""
    from dimsym.io.parse import load
    from dimsym.pipeline import numeric_stage
    root = ET.parse(path).getroot()
    if unreadable(root) not in (None, "no moving joint"):
        return assert_clear_refusal(path)
    assert numeric_stage(load(path, floating_base=True))[0].rank == pinocchio_rank(*pinocchio_urdf(root, floating=True))


@pytest.mark.robots
@pytest.mark.skipif(not ROBOTS, reason=ABSENT)
@pytest.mark.parametrize("path", ROBOTS, ids=[robot_id(p) for p in ROBOTS])
def test_every_robot_of_the_collection(path, request):
    """The whole analysis: a result for every readable robot, its count pinocchio's rank
    (--robot-seconds S, --robot-memory GB: a robot over them fails instead of holding up the others
    or exhausting the machine)."""
    from dimsym.checks.verify import check_result
    from dimsym.io.parse import load
    from dimsym.pipeline import analyze
    root = ET.parse(path).getroot()
    if unreadable(root) is not None:
        return assert_clear_refusal(path)
    mech = load(path)
    nominal = pinocchio_rank(*pinocchio_urdf(root))
    try:
        with limits(request.config.getoption("--robot-seconds"), request.config.getoption("--robot-memory")):
            result = analyze(mech, redraws=2)
    except InputError as error:  # refused only when W's rank at a generic geometry is another, as pinocchio says too
        assert "the nominal geometry is special" in str(error) and "\n" not in str(error), str(error)
        assert pinocchio_rank(*pinocchio_urdf(redrawn(root))) != nominal, str(error)
        return
    assert result.n_base == nominal
    data = result.to_dict()
    for p in result.base_parameters:  # every weight of the collection has its expression (docs/robots.md)
        for t in p.terms:
            assert t.status != "numeric", f"{p.name}: {t.parameter} numeric: {t.rejected[-1:] or 'no reason'}"
    report = check_result(mech, data, str(path), redraws=1)
    assert report.ok, "\n".join(report.lines())
