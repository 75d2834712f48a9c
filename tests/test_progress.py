"""Progress on a terminal, --quiet, `batch --jsonl`, and the nominal configuration dimsym
chooses (written in the result and printed) when the loops do not close at the rows' q0."""
import io
import json
import shutil
import time

import numpy as np
import pytest
import yaml

import dimsym
from dimsym.cli import TerminalProgress, main
from dimsym.io.parse import load, parse_mechanism
from dimsym.numeric.loops import LoopConstraints
from dimsym.numeric.model import build_model

from conftest import CASES


def test_the_progress_callback_gets_the_stages_in_order():
    events = []
    dimsym.analyze(load(CASES / "planar2r.yaml"), progress=lambda *e: events.append(e))
    stages = [e[0] for e in events]
    order = ["load", "numeric", "symbolic", "done"]
    assert [s for k, s in enumerate(stages) if k == 0 or stages[k - 1] != s] == order
    assert all(0 <= done <= total for _, done, total, *_ in events)
    symbolic = [e for e in events if e[0] == "symbolic"]
    assert [e[1] for e in symbolic] == sorted(e[1] for e in symbolic)  # how far, never backwards
    assert events[-1][:3] == ("done", 1, 1)


class _Terminal(io.StringIO):
    def isatty(self):
        return True


def test_the_terminal_printer_shows_the_stage_after_its_delay_and_wipes_it():
    stream = _Terminal()
    progress = TerminalProgress("case.yaml", stream, delay=0.0, tick=0.01)
    progress("symbolic", 2, 4, "re-drawn geometry 1")
    time.sleep(0.1)
    progress.close()
    text = stream.getvalue()
    assert "case.yaml: symbolic 2/4, re-drawn geometry 1" in text
    assert text.endswith("\r\033[K")
    quiet = _Terminal()
    short = TerminalProgress("case.yaml", quiet, delay=60.0, tick=0.01)  # a short run shows nothing
    short("numeric", 0, 1)
    time.sleep(0.05)
    short.close()
    assert quiet.getvalue() == ""


@pytest.mark.parametrize("extra", [[], ["--quiet"]])
def test_no_progress_when_stderr_is_no_terminal(capsys, extra):
    assert main(["run", str(CASES / "planar2r.yaml"), *extra]) == 0
    err = capsys.readouterr().err
    assert err == ""


def test_quiet_silences_the_progress_on_a_terminal(monkeypatch):
    from dimsym import cli
    made = []
    monkeypatch.setattr(cli.sys, "stderr", _Terminal())
    monkeypatch.setattr(cli, "TerminalProgress", lambda *a, **k: made.append(a) or TerminalProgress(*a, **k))
    assert main(["run", str(CASES / "planar2r.yaml"), "--quiet"]) == 0
    assert made == []
    assert main(["run", str(CASES / "planar2r.yaml")]) == 0
    assert len(made) == 1


def test_batch_jsonl_streams_one_line_per_case_matching_the_files(tmp_path, capsys):
    folder = tmp_path / "cases"
    folder.mkdir()
    for name in ("planar2r.yaml", "scara.yaml"):
        shutil.copy(CASES / name, folder / name)
    (folder / "broken.yaml").write_text("bodies: 3\n")
    out = tmp_path / "out"
    assert main(["batch", str(folder), "--out", str(out), "--jsonl", "--jobs", "1"]) == 1
    captured = capsys.readouterr()
    lines = [json.loads(line) for line in captured.out.splitlines()]
    assert [(line["path"], line["status"]) for line in lines] == [
        (str(folder / "broken.yaml"), "failed"), (str(folder / "planar2r.yaml"), "ok"),
        (str(folder / "scara.yaml"), "ok")]
    assert "bodies" in lines[0]["error"]
    for line in lines[1:]:
        written = json.loads(open(line["result"]).read())
        for key in ("mechanism", "n_standard", "n_base"):
            assert line[key] == written[key]
        assert line["weights"] == {s: sum(t["status"] == s for p in written["base_parameters"] for t in p["terms"][1:])
                                   for s in ("verified", "nominal-only", "numeric")}
        assert line["seconds"] >= 0
    assert "ok     planar2r.yaml" in captured.err  # the human lines move to stderr


def _without_q0(name: str) -> dict:
    data = yaml.safe_load((CASES / name).read_text())
    for row in data["bodies"]:
        row.pop("q0", None)
    return data


@pytest.mark.slow
@pytest.mark.parametrize("name", ["rrr3.yaml", "gough_stewart.yaml"])
def test_a_loop_without_q0_analyses_and_reports_its_nominal_configuration(tmp_path, capsys, name):
    """Every q0 removed: the run succeeds with the file's n_base, the configuration taken is
    in the JSON (`nominal_configuration`) and printed, and written back as q0 it closes."""
    case = tmp_path / name
    case.write_text(yaml.safe_dump(_without_q0(name)))
    out = tmp_path / "r.json"
    assert main(["run", str(case), "--json", str(out)]) == 0
    printed = capsys.readouterr()
    data = json.loads(out.read_text())
    reference = dimsym.pipeline.numeric_stage(load(CASES / name))[0].rank
    assert data["n_base"] == reference
    values = data["nominal_configuration"]
    assert set(values) == set(load(case).moving_joints)
    assert "nominal configuration" in printed.err and "nominal configuration" in printed.out
    pinned = _without_q0(name)
    for row in pinned["bodies"]:
        if row["name"] in values:
            row["q0"] = values[row["name"]]
    model = build_model(parse_mechanism(pinned))
    assert np.linalg.norm(LoopConstraints(model).residual(model.configuration())) < 1e-10


def test_a_file_whose_q0_close_has_no_nominal_configuration_field(tmp_path):
    out = tmp_path / "r.json"
    assert main(["run", str(CASES / "fourbar.yaml"), "--json", str(out), "--quiet"]) == 0
    assert "nominal_configuration" not in json.loads(out.read_text())
