"""`run --file-numbers trig`: coefficients that are numbers of the file written as sin/cos of
the file's angles. The tilted arm's joints turn about (0, cos a, sin a), a = 10 degrees: the
weights of YY are cot(a), cot(a)^2 and 1/sin(a)^2 (tests/test_file_numbers.py), here written
with sin and cos of the angle read from the file."""
import json
import math
import xml.etree.ElementTree as ET
from pathlib import Path

import sympy as sp

import dimsym
from dimsym.cli import main
from dimsym.symbolic.file_angles import with_file_angles

DATA = Path(__file__).parent / "data" / "tilted"
ARM, RPY_ARM = DATA / "tilted_arm.urdf", DATA / "rpy_arm.urdf"


def _file_angle() -> float:
    axis = ET.parse(ARM).getroot().find("joint[@name='j2']/axis").get("xyz").split()
    return math.atan2(float(axis[2]), float(axis[1]))


def _weights(result) -> dict[tuple[str, str], sp.Expr]:
    return {(p.name, t.parameter): t.weight for p in result.base_parameters for t in p.terms}


def test_the_tilted_arm_s_cotangents_are_written_with_the_file_s_angle():
    a = _file_angle()
    result = with_file_angles(dimsym.analyze(ARM))
    weight = _weights(result)[("ZZRl1", "YYl3")]
    (sin,) = weight.atoms(sp.sin)
    assert abs(float(sin.args[0]) - a) < 1e-12
    assert weight == sp.cos(sin.args[0], evaluate=False) ** 2 / sin ** 2
    assert result.settings["file_numbers"] == "trig"


def test_every_rewritten_weight_keeps_its_value_and_check_accepts_the_file(tmp_path, capsys):
    for robot in (ARM, RPY_ARM):
        out = tmp_path / f"{robot.stem}.json"
        assert main(["run", str(robot), "--file-numbers", "trig", "--json", str(out), "--quiet"]) == 0
        rewritten = 0
        for p in json.loads(out.read_text())["base_parameters"]:
            for t in p["terms"]:
                rewritten += "sin(" in t["weight"] or "cos(" in t["weight"]
                if not sp.sympify(t["weight"]).free_symbols:
                    assert math.isclose(float(sp.sympify(t["weight"])), t["value"], rel_tol=1e-9)
        assert rewritten, robot.name
        assert main(["check", str(robot), str(out), "--physics"]) == 0
    assert "physics (pinocchio URDF model" in capsys.readouterr().out


def test_a_mechanism_without_file_angles_is_unchanged():
    result = dimsym.analyze(Path(__file__).parents[1] / "cases" / "planar2r.yaml")
    assert with_file_angles(result) is result
