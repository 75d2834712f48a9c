"""Identification: known base values (the chosen standard parameters through the symbolic
expressions) are recovered from synthetic torques (pinocchio's RNEA + noise) within 3 sigma;
the CSV reader refuses bad files with a one-line InputError."""
import csv
import importlib.util
import json

import numpy as np
import pytest
from test_observation import rnea_torque
from test_regressor import analysed

from dimsym.cli import main
from dimsym.errors import InputError
from dimsym.identification.identify import Trajectory, derivatives, estimate, identify, read_trajectory
from dimsym.numeric.loops import closed_samples
from dimsym.numeric.model import build_model
from dimsym.numeric.regressor import base_values

from conftest import CASES, ROOT

DATA = CASES / "data"


def synthetic_script():
    spec = importlib.util.spec_from_file_location("make_synthetic_data", ROOT / "scripts" / "make_synthetic_data.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def truth(robot: str, result) -> np.ndarray:
    return base_values(result, synthetic_script().chosen_parameters(robot, result.mechanism))


@pytest.mark.parametrize("robot", ["planar3r", "puma560"])
@pytest.mark.parametrize("weighted", [False, True])
def test_shipped_synthetic_data_give_the_known_base_values_within_3_sigma(robot, weighted):
    result = analysed(f"{robot}.yaml")
    ident = identify(result, DATA / f"{robot}_synthetic.csv", weighted=weighted)
    est = ident.estimate
    assert est.method == ("WLS" if weighted else "OLS") and ident.names == [p.name for p in result.base_parameters]
    z = (est.values - truth(robot, result)) / est.std
    assert np.all(np.abs(z) < 3), dict(zip(ident.names, np.round(z, 2)))
    # the noise the script added is what the residuals show (per joint, within 10 %)
    noise = synthetic_script().NOISE[robot]
    np.testing.assert_allclose([ident.noise_std[b] for b in ident.coordinates], noise, rtol=0.1)


def test_shipped_file_is_what_the_script_writes():
    _, _, header, values = synthetic_script().synthetic("planar3r")
    with (DATA / "planar3r_synthetic.csv").open() as f:
        rows = list(csv.reader(f))
    assert rows[0] == header
    np.testing.assert_allclose(np.array(rows[1:], dtype=float), values, rtol=1e-10, atol=1e-10)


def test_weights_follow_the_joint_noise():
    """WLS is no worse than OLS where joints are noisy in different amounts: on the planar 3R
    (noise 0.05, 0.03, 0.01 N m) the WLS sigmas of the distal parameters are smaller."""
    result = analysed("planar3r.yaml")
    ident = identify(result, DATA / "planar3r_synthetic.csv")
    last = [ident.names.index(n) for n in ("ZZ3", "MX3", "MY3")]
    assert np.all(ident.weighted.std[last] < ident.ordinary.std[last])


def test_derived_velocities_and_accelerations(tmp_path):
    """Without qd/qdd columns they come from q and t (zero-phase Butterworth + central
    differences, the filter's edges dropped): close to the analytic Fourier derivatives at the
    same times, and the estimate still within 3 sigma."""
    script = synthetic_script()
    _, _, header, values = script.synthetic("planar3r")
    keep = [k for k, h in enumerate(header) if not h.startswith("qd")]
    path = tmp_path / "q_only.csv"
    with path.open("w", newline="") as f:
        csv.writer(f).writerows([[header[k] for k in keep]] + [[repr(float(row[k])) for k in keep] for row in values])
    result = analysed("planar3r.yaml")
    data = read_trajectory(path, ("1", "2", "3"))
    assert data.derived == ("qd_1", "qdd_1", "qd_2", "qdd_2", "qd_3", "qdd_3")
    qdd_true = values[:, [header.index(f"qdd_{b}") for b in "123"]]
    rows = np.searchsorted(values[:, header.index("t")], data.t)
    assert 900 < len(rows) < 1000 and np.allclose(values[rows, header.index("t")], data.t)
    assert np.max(np.abs(data.qdd - qdd_true[rows])) < 1e-3 * np.max(np.abs(qdd_true))
    ident = estimate(result, data)
    z = (ident.ordinary.values - truth("planar3r", result)) / ident.ordinary.std
    assert np.all(np.abs(z) < 3)


def test_derivatives_of_a_sine():
    t = np.arange(2000) * 0.005
    qd, qdd = derivatives(np.sin(t), t)
    inner = slice(10, -10)
    assert np.max(np.abs(qd[inner] - np.cos(t[inner]))) < 1e-4
    assert np.max(np.abs(qdd[inner] + np.sin(t[inner]))) < 1e-4


def test_a_gap_in_the_times_is_refused_where_they_must_be_resampled(tmp_path):
    """Uneven stamps are resampled (test_signals), but not across a gap of over MAX_GAP steps:
    the line after which it opens is named."""
    path = tmp_path / "gap.csv"
    header = "t,q_1,tau_1,q_2,tau_2,q_3,tau_3"
    times = [0.01 * k for k in range(200)] + [2.5 + 0.01 * k for k in range(200)]
    path.write_text(header + "\n" + "\n".join(f"{t}," + ",".join(["0.1"] * 6) for t in times) + "\n")
    with pytest.raises(InputError, match=r"gap.csv:201: column t: a gap of 51"):
        read_trajectory(path, ("1", "2", "3"))


def test_a_closed_loop_is_identified_from_its_actuated_coordinates():
    result = analysed("fourbar.yaml")
    mech = result.mechanism
    model = build_model(mech)
    rng = np.random.default_rng(8)
    phi = rng.uniform(0.1, 1.0, result.n_standard)
    s = closed_samples(model, 80, rng)
    act = [model.q_index(b) for b in mech.actuated]
    tau = np.array([s.projection[k].T @ rnea_torque(model, phi, s.q[k], s.v[k], s.a[k]) for k in range(len(s))])
    tau += 0.01 * rng.standard_normal(tau.shape)
    data = Trajectory(tuple(mech.actuated), s.q[:, act], s.v[:, act], s.a[:, act], tau)
    ident = estimate(result, data)
    z = (ident.ordinary.values - base_values(result, phi)) / ident.ordinary.std
    assert np.all(np.abs(z) < 3)


def test_cli_identify_writes_json_and_markdown(tmp_path, capsys):
    out, md = tmp_path / "id.json", tmp_path / "id.md"
    assert main(["identify", str(CASES / "planar3r.yaml"), str(DATA / "planar3r_synthetic.csv"),
                 "--json", str(out), "--markdown", str(md), "--weighted"]) == 0
    doc = json.loads(out.read_text())
    assert doc["method"] == "WLS" and set(doc["residual_rms"]) == {"1", "2", "3"}
    assert [r["name"] for r in doc["base_parameters"]] == [p.name for p in analysed("planar3r.yaml").base_parameters]
    assert set(doc["base_parameters"][0]) == {"name", "value", "std", "relative_std_percent"}
    assert doc["condition_number"] > 1 and doc["physical_consistency"].startswith("not projected")
    assert "| `ZZR1` |" in md.read_text()
    assert "ZZR1" in capsys.readouterr().out


def test_cli_plot(tmp_path, capsys):
    path = tmp_path / "tau.png"
    code = main(["identify", str(CASES / "planar3r.yaml"), str(DATA / "planar3r_synthetic.csv"), "--plot", str(path)])
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        assert code == 2 and "matplotlib" in capsys.readouterr().err
        pytest.skip("matplotlib not installed: checked that --plot says so")
    assert code == 0 and path.read_bytes()[:4] == b"\x89PNG"


GOOD_HEADER = "t,q_1,qd_1,qdd_1,tau_1,q_2,qd_2,qdd_2,tau_2,q_3,qd_3,qdd_3,tau_3"
GOOD_ROW = "0," + ",".join(["0.1"] * 12)


@pytest.mark.parametrize(
    "text, words",
    [
        ("", "header"),
        (
            GOOD_HEADER + "\n" + GOOD_ROW + "\n" + GOOD_ROW.replace("0.1", "abc", 1) + "\n",
            ":3: column q_1: expected a number",
        ),
        (GOOD_HEADER + "\n" + GOOD_ROW + "\n0,1\n", ":3: 2 cells; expected 13"),
        (GOOD_HEADER + "\n" + GOOD_ROW.replace("0.1", "nan", 1) + "\n", "column q_1: expected a finite number"),
        (GOOD_HEADER + "\n" + GOOD_ROW.replace("0.1", "1e999", 1) + "\n", "finite"),
        (GOOD_HEADER + "\n" + GOOD_ROW + "\n" + GOOD_ROW[:-3] + "1e300\n",
         ":3: column tau_3: expected a measurement below 1e+12 in size"),  # it gave std inf, JSON Infinity
        (GOOD_HEADER.replace("tau_3", "torque_3") + "\n", "column 'torque_3': unknown"),
        (GOOD_HEADER.replace(",tau_3", "") + "\n", "column tau_3: missing"),
        (GOOD_HEADER.replace("t,", "").replace(",qd_2", "") + "\n", "no t column"),
        (GOOD_HEADER + ",q_1\n", "given twice"),
        (GOOD_HEADER + "\n" + "\n".join(f"{t}," + ",".join(["0.1"] * 12) for t in (0, 1, 1)) + "\n", "increasing"),
        (GOOD_HEADER + "\n" + GOOD_ROW.replace("0.1", "9" * 100, 1) + "\n", "expected a number"),
        (GOOD_HEADER + "\n" + GOOD_ROW + "\x0c\n" + GOOD_ROW + "\u2028\n" + GOOD_ROW.replace("0.1", "abc", 1) + "\n",
         ":4: column q_1: expected a number"),  # a form feed or line separator ends no line
    ],
)
def test_bad_csv_files_are_one_line_input_errors(tmp_path, capsys, text, words):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(InputError) as info:
        read_trajectory(path, ("1", "2", "3"))
    assert str(path) in str(info.value) and words in str(info.value)
    assert main(["identify", str(CASES / "planar3r.yaml"), str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err


def test_the_cells_are_read_as_float_reads_each_and_a_late_bad_one_is_named(tmp_path):
    """Every cell is float() of its text (signs, exponents, spaces, digit groups), and a bad
    cell on the last of many rows is named with its line, as on the first."""
    from dimsym.identification.logs import read_log
    rng = np.random.default_rng(3)
    forms = [" 0.25", "+1e-3", "-7", "1_000.5", "3.", ".5E+2", repr(float(rng.standard_normal()))]
    rows = [[str(t)] + [forms[(t + k) % len(forms)] for k in range(12)] for t in range(400)]
    path = tmp_path / "forms.csv"
    path.write_text(GOOD_HEADER + "\n" + "\n".join(",".join(r) for r in rows) + "\n")
    log = read_log(path, ("1", "2", "3"))
    header = GOOD_HEADER.split(",")
    assert all(np.array_equal(log.columns[c], [float(r[k]) for r in rows]) for k, c in enumerate(header))
    for bad, words in (("0x1p3", "expected a number, got '0x1p3'"), ("-inf", "expected a finite number")):
        rows[-1][5] = bad
        path.write_text(GOOD_HEADER + "\n" + "\n".join(",".join(r) for r in rows) + "\n")
        with pytest.raises(InputError, match=f":{len(rows) + 1}: column {header[5]}: {words}"):
            read_log(path, ("1", "2", "3"))


def test_a_value_too_large_for_the_dynamics_is_one_line_input_error(tmp_path, capsys):
    """A finite cell too large for the dynamics (qd = 1e200: W_b overflowed, and identify ended
    in numpy's LinAlgError) is named by its line and column, exit 2 and one line, for the fit
    and for --feasible; and where W_b or the torques are not finite all the same, the first
    such sample is named by its time."""
    from dimsym.identification.preprocess import stacked_rows
    lines = (DATA / "planar3r_synthetic.csv").read_text().splitlines()
    header = lines[0].split(",")
    row = lines[50].split(",")
    row[header.index("qd_2")] = "1e200"
    lines[50] = ",".join(row)
    path = tmp_path / "huge.csv"
    path.write_text("\n".join(lines) + "\n")
    for extra in ([], ["--feasible"]):
        assert main(["identify", str(CASES / "planar3r.yaml"), str(path), *extra]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "Traceback" not in err and "Warning" not in err
        assert f"{path}:51: column qd_2: expected a measurement below 1e+12 in size" in err
    data = read_trajectory(DATA / "planar3r_synthetic.csv", ("1", "2", "3"))

    def overflowing(q, qd, qdd):
        W = np.ones((len(q), 3, 2))
        W[10] = np.inf
        return W
    with pytest.raises(InputError, match=f"not finite at t = {data.t[10]:g} s"):
        stacked_rows(overflowing, data, "log.csv")


def test_binary_and_oversized_files_are_refused(tmp_path, monkeypatch):
    import dimsym.identification.logs as ident  # the reader's limits
    junk = tmp_path / "junk.csv"
    junk.write_bytes(b"\xff\xfe\x00\x01" * 100)
    with pytest.raises(InputError, match="UTF-8"):
        read_trajectory(junk, ("1",))
    many = tmp_path / "many.csv"
    many.write_text(GOOD_HEADER + "\n" + "\n".join(GOOD_ROW for _ in range(20)) + "\n")
    monkeypatch.setattr(ident, "MAX_ROWS", 10)
    with pytest.raises(InputError, match="more than 10 samples"):
        read_trajectory(many, ("1", "2", "3"))
    monkeypatch.setattr(ident, "MAX_BYTES", 100)
    with pytest.raises(InputError, match="at most 100 bytes"):
        read_trajectory(many, ("1", "2", "3"))


def test_a_trajectory_that_excites_too_little_is_refused(tmp_path):
    path = tmp_path / "still.csv"
    path.write_text(GOOD_HEADER + "\n" + "\n".join(f"{t}," + ",".join(["0.1"] * 12) for t in range(30)) + "\n")
    with pytest.raises(InputError, match="excite"):
        identify(analysed("planar3r.yaml"), path)


def _floating_csv(path, result, phi, n, rng, drop=None, quaternion_scale=1.0):
    """A noise-free trajectory of a floating mechanism: random states, the RNEA wrench and torques."""
    from dimsym.identification.identify import BASE_COLUMNS
    from dimsym.numeric.observation import random_samples
    mech = result.mechanism
    model = build_model(mech)
    s = random_samples(model, n, rng)
    bodies = list(mech.actuated)
    header = [f"{sig}_base_{c}" for sig, cs in BASE_COLUMNS.items() for c in cs] + \
             [f"{sig}_{b}" for b in bodies for sig in ("q", "qd", "qdd", "tau")]
    rows = []
    for k in range(n):
        tau = rnea_torque(model, phi, s.q[k], s.v[k], s.a[k])
        q = s.q[k].copy()
        q[3:7] *= quaternion_scale
        row = list(q[:7]) + list(s.v[k][:6]) + list(s.a[k][:6]) + list(tau[:6])
        for b in bodies:
            iq, iv = model.q_index(b), model.v_index(b)
            row += [q[iq], s.v[k][iv], s.a[k][iv], tau[iv]]
        rows.append(row)
    keep = [j for j, h in enumerate(header) if h != drop]
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow([header[j] for j in keep])
        w.writerows([[repr(float(r[j])) for j in keep] for r in rows])
    return path


def test_a_floating_base_is_identified_from_its_wrench_and_the_joint_torques(tmp_path):
    """The two-armed torso on a floating base, noise-free data from pinocchio's RNEA with a
    free-flyer: the estimate is the base values of the parameters that made the data."""
    import dimsym
    from dimsym.io.mechanism import floating
    result = dimsym.analyze(floating(dimsym.load(CASES / "torso_two_arms.yaml")))
    rng = np.random.default_rng(8)
    phi = rng.standard_normal(result.n_standard)
    ident = identify(result, _floating_csv(tmp_path / "float.csv", result, phi, 40, rng))
    assert ident.coordinates[:6] == ("base_fx", "base_fy", "base_fz", "base_mx", "base_my", "base_mz")
    np.testing.assert_allclose(ident.ordinary.values, base_values(result, phi), atol=1e-8)
    missing = _floating_csv(tmp_path / "missing.csv", result, phi, 40, rng, drop="tau_base_mz")
    with pytest.raises(InputError, match="tau_base_mz.*missing; a floating base needs"):
        identify(result, missing)
    skewed = _floating_csv(tmp_path / "skewed.csv", result, phi, 40, rng, quaternion_scale=1.1)
    with pytest.raises(InputError, match="expected a unit quaternion"):
        identify(result, skewed)
