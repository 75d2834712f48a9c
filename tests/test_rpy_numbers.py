"""Rotations of a robot file that are numbers of the file: rpy triples of three non-zero
angles, as CAD exports write them, on an arm whose joints also turn about a tilted axis
(tests/data/tilted/rpy_arm.urdf, written for this test).

By default the importer keeps such angles as the file's numbers (fixed, never re-drawn):
every weight is a polynomial in the named lengths whose coefficients are those numbers.
The expressions are checked here against pinocchio's own reading of the file with its
lengths changed (the URDF rewritten, not dimsym's model of it): at any lengths, the base
parameters evaluated from the expressions give pinocchio's torques.
"""
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

import dimsym
from dimsym.checks.verify import check_result
from dimsym.io.urdf import urdf_document
from dimsym.types import Status

pin = pytest.importorskip("pinocchio")

ARM = Path(__file__).parent / "data" / "tilted" / "rpy_arm.urdf"
PINOCCHIO_ORDER = ("M", "MX", "MY", "MZ", "XX", "XY", "YY", "XZ", "YZ", "ZZ")  # about the joint frame


@pytest.fixture(scope="module")
def result():
    return dimsym.analyze(ARM)


def test_the_file_s_angles_are_numbers_and_every_weight_is_verified(result):
    doc = urdf_document(ARM)
    assert doc["angles"] == {}
    row = next(r for r in doc["bodies"] if r["name"] == "l2")
    assert row["origin"]["rpy"] == [0.3, 0.2, 0.1]
    assert result.n_base == 22
    assert all(t.status is Status.VERIFIED for p in result.base_parameters for t in p.terms)
    assert check_result(result.mechanism, result.to_dict()).ok


def _urdf_with_lengths(lengths: dict[str, float]) -> str:
    """The file's text with each joint origin's xyz set from the named lengths L_<joint>_<x|y|z>."""
    root = ET.parse(ARM).getroot()
    for joint in root.iter("joint"):
        origin = joint.find("origin")
        xyz = [float(v) for v in origin.get("xyz").split()]
        xyz = [lengths.get(f"L_{joint.get('name')}_{a}", v) for a, v in zip("xyz", xyz)]
        origin.set("xyz", " ".join(repr(v) for v in xyz))
    return ET.tostring(root, encoding="unicode")


def _base_values(result, phi: dict[str, float], lengths: dict[str, float]) -> np.ndarray:
    at = {sp.Symbol(k): v for k, v in {**lengths, **{n: phi[n] for n in phi}}.items()}
    return np.array([float(p.expression.xreplace(at)) for p in result.base_parameters])


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_pinocchio_s_torques_at_other_lengths(result, seed):
    rng = np.random.default_rng(seed)
    lengths = {n: float(rng.uniform(0.05, 0.5)) for n in urdf_document(ARM)["lengths"]}
    model = pin.buildModelFromXML(_urdf_with_lengths(lengths))
    data = model.createData()
    names = [f"{p}{model.names[j].replace('j', 'l')}" for j in range(1, model.njoints) for p in PINOCCHIO_ORDER]
    phi = dict(zip(names, rng.normal(size=len(names)), strict=True))
    leads = [names.index(p.lead) for p in result.base_parameters]
    base = _base_values(result, phi, lengths)
    for _ in range(4):
        q, v, a = (rng.uniform(-2, 2, model.nv) for _ in range(3))
        W = pin.computeJointTorqueRegressor(model, data, q, v, a)
        tau = W @ np.array([phi[n] for n in names])
        assert np.allclose(W[:, leads] @ base, tau, rtol=1e-9, atol=1e-9 * np.abs(tau).max())


def test_name_angles_writes_them_as_named_angles():
    doc = urdf_document(ARM, name_angles=True)
    assert doc["angles"]["A_j2_roll"] == 0.3
    row = next(r for r in doc["bodies"] if r["name"] == "l2")
    assert row["origin"]["rpy"] == ["A_j2_roll", "A_j2_pitch", "A_j2_yaw"]


def test_check_with_name_angles_of_a_result_without_them_says_so(result, tmp_path, capsys):
    from dimsym.cli import main
    out = tmp_path / "result.json"
    out.write_text(result.to_json())
    assert main(["check", str(ARM), str(out), "--name-angles"]) == 2
    assert "--name-angles" in capsys.readouterr().err
