"""Result types and analysis options: validation once, and the renderings round-trip."""
import json

import pytest
import sympy as sp

import dimsym
from dimsym.checks.verify import check_result
from dimsym.cli import main
from dimsym.types import AnalysisOptions, OptionError, Status, Term

from conftest import CASES


@pytest.mark.parametrize("bad", [dict(redraws=-2), dict(alpha_factors=-1), dict(engine="fastest"),
                                 dict(samples=-1), dict(seed=-3), dict(redraws=2.5), dict(redraws=True),
                                 dict(sums="no")])
def test_invalid_options_are_refused_when_built(bad):
    with pytest.raises(OptionError, match=next(iter(bad))):
        AnalysisOptions(**bad)


@pytest.mark.parametrize("bad", [dict(redraws=-2), dict(alpha_factors=-1), dict(engine="fastest"),
                                 dict(samples=-1), dict(colour="red")])
def test_analyze_refuses_invalid_options_before_any_work(bad, monkeypatch):
    from dimsym import pipeline
    monkeypatch.setattr(pipeline, "load", lambda m: pytest.fail("the file was read before the options were checked"))
    with pytest.raises(ValueError):
        dimsym.analyze("never-read.yaml", **bad)


def test_options_are_frozen_and_overrides_replace_fields():
    o = AnalysisOptions(redraws=5)
    with pytest.raises(AttributeError):
        o.redraws = 1
    from dimsym.pipeline import make_options
    assert make_options(o, seed=2) == AnalysisOptions(redraws=5, seed=2)
    assert make_options(None) == AnalysisOptions()


def test_cli_option_error_names_the_flag(monkeypatch, capsys):
    """A value argparse lets through but the options refuse becomes exit 2 naming the flag."""
    import dimsym.cli as cli
    monkeypatch.setattr(cli, "_count", int)  # let a negative count through argparse
    assert main(["run", str(CASES / "planar2r.yaml"), "--redraws=-2"]) == 2
    err = capsys.readouterr().err
    assert "--redraws" in err and "Traceback" not in err and err.count("\n") == 1


def test_term_status_is_the_enum_and_serialises_as_its_string():
    t = Term("M2", sp.Symbol("L1"), 0.5, 1, "verified", ["x"])
    assert t.status is Status.VERIFIED and t.rejected == ("x",)
    assert json.dumps(t.status) == '"verified"' and str(t.status) == "verified"
    with pytest.raises(ValueError):
        Term("M2", sp.Integer(1), 1.0, 0, "guessed")
    with pytest.raises(AttributeError):
        t.value = 1.0


def test_result_dict_json_text_round_trip_and_check():
    result = dimsym.analyze(CASES / "planar2r.yaml")
    d = result.to_dict()
    assert json.loads(result.to_json()) == d  # the text is the dict
    assert [p["name"] for p in d["base_parameters"]] == [p.name for p in result.base_parameters]
    assert {t["status"] for p in d["base_parameters"] for t in p["terms"]} <= {s.value for s in Status}
    assert check_result(result.mechanism, json.loads(result.to_json())).ok  # independent: rank of [W; M]


def test_result_repr_str_and_latex():
    result = dimsym.analyze(CASES / "planar2r.yaml")
    c = result.status_counts()
    r = repr(result)
    assert r.count("\n") == 0 and result.mechanism.name in r
    assert f"n_base={result.n_base}" in r and f"verified={c['verified']}" in r
    text = str(result)
    assert all(p.name in text for p in result.base_parameters) and text.splitlines()[0].startswith(
        result.mechanism.name
    )
    latex = result._repr_latex_()
    assert latex.startswith("$$") and latex.endswith("$$") and latex.count("&=") == result.n_base
    with pytest.raises(AttributeError):
        result.n_base = 1


def test_cli_json_output_is_to_json(tmp_path):
    out = tmp_path / "r.json"
    assert main(["run", str(CASES / "planar2r.yaml"), "--json", str(out)]) == 0
    assert json.loads(out.read_text()) == {**dimsym.analyze(CASES / "planar2r.yaml").to_dict(),
                                           "timings": json.loads(out.read_text())["timings"]}


def test_options_that_would_hang_or_exhaust_memory_are_bounded(capsys):
    """--redraws 10^9 ran for hours, excite --grid 10^8 and rank --samples 700000 (2 GiB of W,
    its reduction more) ran out of memory: each is refused at once, one line, exit 2."""
    from dimsym.identification.excite import MAX_GRID, ExciteOptions
    from dimsym.types import MAX_REDRAWS
    AnalysisOptions(redraws=MAX_REDRAWS)
    with pytest.raises(OptionError):
        AnalysisOptions(redraws=MAX_REDRAWS + 1)
    with pytest.raises(OptionError):
        ExciteOptions(grid=MAX_GRID + 1)
    for args in (["run", str(CASES / "puma560.yaml"), "--redraws", "1000000000"],
                 ["rank", str(CASES / "puma560.yaml"), "--samples", "700000"]):
        assert main(args) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and ("--redraws" in err or "samples" in err)


@pytest.mark.parametrize("edit, key", [
    (lambda d: d.update(n_base="nine"), "n_base"), (lambda d: d.update(n_base=1e300), "n_base"),
    (lambda d: d.update(n_base=True), "n_base"), (lambda d: d.update(n_standard=-1), "n_standard"),
    (lambda d: d["base_parameters"][1].update(name=d["base_parameters"][0]["name"]), "base_parameters[1].name"),
    (lambda d: d["base_parameters"][0].update(name="ZZ\x1b[2J"), "base_parameters[0].name"),
    (lambda d: d["base_parameters"][0].update(name=7), "base_parameters[0].name"),
])
def test_a_hand_edited_result_of_the_wrong_type_is_refused(tmp_path, capsys, edit, key):
    """check ignored an n_base or n_standard of another type (and passed) and took a duplicate,
    numeric or escape-code name (printed as it is by check and equiv): each is one input error."""
    out = tmp_path / "r.json"
    assert main(["run", str(CASES / "planar2r.yaml"), "--json", str(out), "--redraws", "1"]) == 0
    data = json.loads(out.read_text())
    edit(data)
    out.write_text(json.dumps(data))
    capsys.readouterr()
    assert main(["check", str(CASES / "planar2r.yaml"), str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f": {key}: expected" in err


def test_long_names_of_run_are_checked_and_a_link_loop_is_one_line(tmp_path, capsys):
    """check refused run's own result where a regrouped name passed 64 characters (an MJCF row's
    reach 66); a --json path that is a symbolic link loop ended in a traceback."""
    text = (CASES / "planar2r.yaml").read_text().replace('name: "1"', f'name: "{"b" * 62}"').replace(
        'parent: "1"', f'parent: "{"b" * 62}"').replace('"1"', f'"{"b" * 62}"')
    case = tmp_path / "long.yaml"
    case.write_text(text)
    out = tmp_path / "r.json"
    assert main(["run", str(case), "--json", str(out), "--redraws", "1"]) == 0
    assert max(len(p["name"]) for p in json.loads(out.read_text())["base_parameters"]) > 64
    assert main(["check", str(case), str(out)]) == 0
    loop = tmp_path / "loop.json"
    loop.symlink_to(loop.name)
    capsys.readouterr()
    assert main(["run", str(CASES / "planar2r.yaml"), "--json", str(loop)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "symbolic link loop" in err
