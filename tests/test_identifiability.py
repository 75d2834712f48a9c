"""The identifiability report against a plain numpy computation from the result's own
expressions: W = W_b M for the coefficient matrix M of the base set, so W_b = W M^+ and the
covariance under unit noise is inv(W_b^T W_b)."""
import json
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

import dimsym
from dimsym.cli import main
from dimsym.numeric.identifiability import identifiability_report
from dimsym.numeric.observation import observe
from dimsym.types import ObservationSpec

from conftest import CASES


def coefficient_matrix(result) -> np.ndarray:
    """M of the result's symbolic expressions at the nominal geometry."""
    mech = result.mechanism
    values = {sp.Symbol(k): v for k, v in mech.geometry.items()}
    M = np.zeros((result.n_base, result.n_standard))
    for a, p in enumerate(result.base_parameters):
        for t in p.terms:
            M[a, mech.parameter_names.index(t.parameter)] = float(sp.sympify(t.weight).subs(values))
    return M


@pytest.mark.parametrize("case, observation", [("planar2r_friction", "dynamic"), ("planar3r", "hg"),
                                               ("scara", "dynamic")])
def test_numbers_match_an_independent_computation(case, observation):
    result = dimsym.analyze(CASES / f"{case}.yaml", observation=observation, identifiability=True, redraws=2)
    W = observe(result.mechanism, None, ObservationSpec(seed=0, observation=observation))
    M = coefficient_matrix(result)
    Wb = W @ np.linalg.pinv(M)
    np.testing.assert_allclose(Wb @ M, W, atol=1e-9 * np.abs(W).max())  # W lies in the base set's row space
    idf = result.identifiability
    assert idf.rows == len(W) == result.settings["rows"] and idf.names == [p.name for p in result.base_parameters]
    s = np.linalg.svd(Wb, compute_uv=False)
    norms = np.linalg.norm(Wb, axis=0)
    s_scaled = np.linalg.svd(Wb / norms, compute_uv=False)
    np.testing.assert_allclose(idf.singular_values, s, rtol=1e-9)
    np.testing.assert_allclose(idf.scaled_singular_values, s_scaled, rtol=1e-9)
    assert idf.condition == pytest.approx(s[0] / s[-1], rel=1e-9)
    assert idf.scaled_condition == pytest.approx(s_scaled[0] / s_scaled[-1], rel=1e-9)
    std = np.sqrt(np.diag(np.linalg.inv(Wb.T @ Wb)))
    np.testing.assert_allclose(idf.std, std, rtol=1e-7)
    np.testing.assert_allclose(idf.inflation, std * norms, rtol=1e-7)
    assert min(idf.inflation) >= 1 - 1e-9  # no column is better determined than an orthogonal one


def test_standard_deviations_are_those_of_least_squares_under_unit_noise():
    """Monte Carlo: estimate phi_b from W_b phi_b + unit noise many times; the spread of the
    estimates is the reported std (within sampling error)."""
    result = dimsym.analyze(CASES / "planar2r.yaml", identifiability=True, redraws=2)
    W = observe(result.mechanism, None, ObservationSpec(seed=0))
    Wb = W @ np.linalg.pinv(coefficient_matrix(result))
    rng = np.random.default_rng(1)
    truth = rng.standard_normal(result.n_base)
    noise = rng.standard_normal((len(W), 4000))
    estimates = np.linalg.lstsq(Wb, (Wb @ truth)[:, None] + noise, rcond=None)[0]
    np.testing.assert_allclose(estimates.std(axis=1), result.identifiability.std, rtol=0.06)


def test_relative_std_at_nominal_values():
    result = dimsym.analyze(CASES / "planar2r.yaml", identifiability=True, redraws=2)
    W = observe(result.mechanism, None, ObservationSpec(seed=0))
    phi = np.random.default_rng(2).uniform(0.5, 2.0, result.n_standard)
    idf = identifiability_report(W, result.numeric, observation="dynamic", nominal=phi)
    values = coefficient_matrix(result) @ phi
    np.testing.assert_allclose(idf.relative_std, np.array(result.identifiability.std) / np.abs(values), rtol=1e-9)


def test_reports_carry_the_numbers(tmp_path):
    out = tmp_path / "r.json"
    md = tmp_path / "r.md"
    assert main(["run", str(CASES / "planar2r.yaml"), "--identifiability", "--json", str(out),
                 "--markdown", str(md), "--redraws", "1"]) == 0
    data = json.loads(out.read_text())
    idf = data["identifiability"]
    assert set(idf) == {"observation", "rows", "condition", "scaled_condition", "singular_values",
                        "scaled_singular_values", "parameters"}
    assert [p["name"] for p in idf["parameters"]] == [p["name"] for p in data["base_parameters"]]
    text = md.read_text()
    assert "## Identifiability" in text and f"{idf['condition']:.4g}" in text
    for p in idf["parameters"]:
        assert f"| `{p['name']}` | {p['std']:.4g} | {p['inflation']:.4g} |" in text
    assert main(["run", str(CASES / "planar2r.yaml"), "--json", str(out), "--redraws", "1"]) == 0
    assert "identifiability" not in json.loads(out.read_text())  # only when asked


def test_spectrum_plot(tmp_path):
    assert main(["run", str(CASES / "planar2r.yaml"), "--plot-spectrum", str(tmp_path / "s.png")]) == 2
    pytest.importorskip("matplotlib")
    png = tmp_path / "s.png"
    assert main(["run", str(CASES / "planar2r.yaml"), "--identifiability", "--plot-spectrum", str(png),
                 "--redraws", "1"]) == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_a_plot_never_replaces_a_png_dimsym_did_not_write(tmp_path, capsys):
    """An existing PNG of the user's was replaced by --plot-spectrum (and identify --plot), and a
    folder or an unwritable path ended in matplotlib's traceback: now a PNG is replaced only when
    dimsym wrote it (its Software text), and the others are one-line input errors, exit 2."""
    pytest.importorskip("matplotlib")
    import matplotlib.pyplot as plt
    args = ["run", str(CASES / "planar2r.yaml"), "--identifiability", "--redraws", "1", "--plot-spectrum"]
    photo = tmp_path / "photo.png"
    fig = plt.figure()
    fig.savefig(photo)
    plt.close(fig)
    before = photo.read_bytes()
    folder = tmp_path / "folder.png"
    folder.mkdir()
    for target, words in ((photo, "was not written by dimsym"), (folder, "is a folder"),
                          (Path("/proc/s.png"), "cannot be written")):
        assert main([*args, str(target)]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and words in err
    assert photo.read_bytes() == before
    ours = tmp_path / "ours.png"
    assert main([*args, str(ours)]) == 0 and main([*args, str(ours)]) == 0  # dimsym's own: replaced
    log = CASES / "data" / "planar3r_synthetic.csv"
    assert main(["identify", str(CASES / "planar3r.yaml"), str(log), "--plot", str(photo)]) == 2
    assert photo.read_bytes() == before


def test_nominal_values_from_a_file(tmp_path, capsys):
    """Relative std = std / |phi_b| with phi_b = M phi at the file's values; a base parameter
    that needs a value the file does not give has none."""
    values = {"ZZ1": 0.5, "ZZ2": 0.2, "MX1": 0.8, "MY1": 0.01, "MX2": 0.3, "MY2": -0.02, "M2": 2.0}
    nominal = tmp_path / "nominal.yaml"
    nominal.write_text("".join(f"{k}: {v}\n" for k, v in values.items() if k != "MY2"))
    out = tmp_path / "r.json"
    assert main(["run", str(CASES / "planar2r.yaml"), "--identifiability", "--nominal", str(nominal),
                 "--json", str(out), "--redraws", "1"]) == 0
    data = json.loads(out.read_text())
    result = dimsym.analyze(CASES / "planar2r.yaml", redraws=1)
    phi = np.array([values.get(n, 0.0) for n in result.mechanism.parameter_names])
    base = coefficient_matrix(result) @ phi
    for p, b, row in zip(result.base_parameters, base, data["identifiability"]["parameters"]):
        if p.name == "MY2":
            assert row["relative_std"] is None
        else:
            assert row["relative_std"] == pytest.approx(row["std"] / abs(b), rel=1e-9)
    nominal.write_text("M7: 1.0\n")
    assert main(["run", str(CASES / "planar2r.yaml"), "--identifiability", "--nominal", str(nominal)]) == 2
    nominal.write_text("M2: heavy\n")
    assert main(["run", str(CASES / "planar2r.yaml"), "--identifiability", "--nominal", str(nominal)]) == 2
    assert "M2" in capsys.readouterr().err


def test_a_plot_goes_into_a_new_folder_and_through_a_link(tmp_path, capsys):
    """A plot in a folder not made yet ended in a traceback after the work; one through a link
    replaced the link; a PNG whose Software text only begins with 'dimsym' was taken for ours."""
    pytest.importorskip("matplotlib")
    from dimsym.io.files import SOFTWARE
    args = ["run", str(CASES / "planar2r.yaml"), "--identifiability", "--redraws", "1", "--plot-spectrum"]
    assert main([*args, str(tmp_path / "new" / "deep" / "s.png")]) == 0
    assert (tmp_path / "new" / "deep" / "s.png").read_bytes()[:4] == b"\x89PNG"
    (tmp_path / "real").mkdir()
    link = tmp_path / "s.png"
    link.symlink_to(tmp_path / "real" / "s.png")
    assert main([*args, str(link)]) == 0 and link.is_symlink() and (tmp_path / "real" / "s.png").stat().st_size
    import matplotlib.pyplot as plt
    other = tmp_path / "other.png"
    fig = plt.figure()
    fig.savefig(other, metadata={"Software": f"{SOFTWARE}-like viewer"})
    plt.close(fig)
    capsys.readouterr()
    assert main([*args, str(other)]) == 2 and "not written by dimsym" in capsys.readouterr().err
