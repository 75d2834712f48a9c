"""Public MuJoCo Menagerie models and one of MuJoCo's own (meshes stripped, inertials kept:
tests/data/mjcf/README.md)
against MuJoCo itself: n_base is the rank of MuJoCo's own regressor, every weight is verified,
and `check --physics` finds the torques W_b phi_b equal to mj_inverse's."""
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("mujoco")

from dimsym.checks.physics import check_physics  # noqa: E402
from dimsym.io.parse import load  # noqa: E402
from dimsym.pipeline import analyze  # noqa: E402

DATA = Path(__file__).resolve().parent / "data" / "mjcf"
MODELS = {
    "ur10e": "universal_robots_ur10e/ur10e.xml",  # a 6-joint arm
    "panda": "franka_emika_panda/panda.xml",  # a 7-joint arm, its hand: coupled fingers, a tendon actuator, a keyframe
    "leap_hand": "leap_hand/right_hand.xml",  # a 16-joint hand
    "go2": "unitree_go2/go2.xml",  # a quadruped on a free joint
    "berkeley_humanoid": "berkeley_humanoid/berkeley_humanoid.xml",  # a humanoid on a free joint
    "cube": "mujoco_cube/cube_3x3x3.xml",  # MuJoCo's Rubik's cube: 20 cubelets on ball joints, 6 on hinges
    "robotiq_2f85": "robotiq_2f85/2f85.xml",  # a gripper: two four-bar loops, coupled drivers, a tendon actuator
}
_results: dict = {}


def result_of(name: str):
    """The analysis of a model, computed once for the tests of this module."""
    if name not in _results:
        _results[name] = analyze(load(DATA / MODELS[name]))
    return _results[name]


@pytest.mark.parametrize("name", list(MODELS))
def test_n_base_is_mujocos_rank_and_the_torques_are_mujocos(name):
    """`check --physics` (physics.check_physics): the rank of MuJoCo's own regressor, built from
    mj_inverse alone (each moving body's parameters set to random physical inertias in a copy of
    the model, projected on the actuated coordinates by MuJoCo's equality constraints, at states
    MuJoCo closes), is n_base; the torques W_b phi_b are mj_inverse's."""
    result = result_of(name)
    report = check_physics(DATA / MODELS[name], result.mechanism, result.to_dict(), "<result>")
    assert report.rank == result.n_base
    assert report.ok, "\n".join(report.lines())
    assert report.error <= max(1e-9, 5 * report.frames)  # rounding, or what the snapped angles explain


@pytest.mark.parametrize("name", [n for n in MODELS if n not in ("panda", "robotiq_2f85")])
def test_rank_agrees_with_the_plain_tree_rank(name):
    """Without equality constraints (the Panda's fingers, the gripper's loops) the tree's rank from tests/mujoco_rank.py (another
    implementation, every body's ten columns at once) is the same number."""
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from mujoco_rank import mujoco_rank
    rank, _ = mujoco_rank(DATA / MODELS[name])
    assert rank == result_of(name).n_base


@pytest.mark.parametrize("name", list(MODELS))
def test_every_weight_is_verified(name):
    counts = result_of(name).status_counts()
    assert counts["numeric"] == 0 and counts["nominal-only"] == 0, counts


def test_check_physics_on_the_command_line(tmp_path):
    path = DATA / MODELS["ur10e"]
    out = tmp_path / "ur10e.json"
    out.write_text(result_of("ur10e").to_json())
    done = subprocess.run([sys.executable, "-m", "dimsym.cli", "check", str(path), str(out), "--physics"],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stdout + done.stderr
    assert done.stdout.splitlines()[-1].startswith("physics (MuJoCo mj_inverse")


def test_the_stripped_files_have_no_meshes_and_name_their_licence():
    import mujoco
    for name, rel in MODELS.items():
        path = DATA / rel
        m = mujoco.MjModel.from_xml_path(str(path))
        assert m.nmesh == 0 and m.ntex == 0 and m.nhfield == 0, name
        assert any(f.name.startswith("LICENSE") for f in path.parent.iterdir()), name
        assert path.stat().st_size < 32_000, name
