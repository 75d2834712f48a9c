"""Identification end to end on logs simulated without dimsym (tests/simulated_arm.py: a
pinocchio model built from physical parameters, pin.rnea plus armature, viscous, Coulomb and
offset friction, Gaussian noise): estimates against the base values of the true parameters,
raw logs (no qd/qdd, jittered stamps), hold-out and validation errors against numpy, drive
gains, and the refusals."""
import json
import subprocess
import sys

import numpy as np
import pinocchio as pin
import pytest
import simulated_arm as arm

import dimsym
from dimsym.cli import main
from dimsym.errors import InputError
from dimsym.identification.identify import Drives, IdentifyOptions, identify
from dimsym.numeric.regressor import base_values, minimum_norm_standard

RATE, DURATION = 100.0, 20.0


@pytest.fixture(scope="module")
def result(tmp_path_factory):
    path = tmp_path_factory.mktemp("case") / "planar3r_offsets.yaml"
    path.write_text(arm.CASE)
    return dimsym.analyze(path)


@pytest.fixture(scope="module")
def truth(result):
    return base_values(result, arm.standard_parameters(result.mechanism.parameter_names))


def simulated(path, seed=1, t=None, derivatives=True, **kw):
    t = np.arange(int(DURATION * RATE)) / RATE if t is None else t
    q, qd, qdd = arm.fourier(t, seed)
    tau = arm.torques(q, qd, qdd, noise_seed=seed + 100)
    arm.write_log(path, t, q, *(qd, qdd) if derivatives else (None, None), tau=tau, **kw)
    return path


@pytest.mark.parametrize("weighted", [False, True])
def test_estimates_are_within_a_few_sigma_of_the_true_base_values(result, truth, tmp_path, weighted):
    ident = identify(result, simulated(tmp_path / "log.csv"), weighted=weighted)
    est = ident.estimate
    z = (est.values - truth) / est.std
    assert np.all(np.abs(z) < 4), dict(zip(ident.names, np.round(z, 2), strict=True))
    for b, (_, fv, fc, fo) in arm.JOINTS.items():  # friction is its own base parameter here
        for name, value in (("FV", fv), ("FC", fc), ("FO", fo)):
            k = ident.names.index(f"{name}{b}")
            assert abs(est.values[k] - value) < 4 * est.std[k]
    np.testing.assert_allclose([ident.noise_std[b] for b in "123"], arm.NOISE, rtol=0.1)


def test_a_raw_log_without_qd_qdd_and_with_jittered_stamps(result, truth, tmp_path):
    """Only t, q, tau, the stamps jittered by up to 30 % of the step as a robot records them:
    resampled, low-passed, differentiated and decimated by default, the estimate is still
    within 5 sigma or 1 % of the truth (the derivatives of filtered q are not exact)."""
    rng = np.random.default_rng(7)
    h = 1 / 200.0
    t = np.arange(int(DURATION / h)) * h + rng.uniform(-0.3, 0.3, int(DURATION / h)) * h
    ident = identify(result, simulated(tmp_path / "raw.csv", t=t, derivatives=False))
    assert ident.derived == ("qd_1", "qdd_1", "qd_2", "qdd_2", "qd_3", "qdd_3")
    applied = ident.applied
    assert applied.resampled and applied.cutoff == 20.0 and applied.decimation == 4
    assert applied.rate == pytest.approx(200, rel=1e-3)
    est = ident.estimate
    error = np.abs(est.values - truth)
    ok = (error < 5 * est.std) | (error < 0.01 * np.abs(truth))
    assert np.all(ok), dict(zip(ident.names, np.round(error / est.std, 2), strict=True))
    assert ident.samples == pytest.approx((len(t) - 2 * applied.trimmed) / 4, abs=1)


def _independent_prediction(result, est_values, q, qd, qdd) -> np.ndarray:
    """Torques of the estimate without the base regressor: a standard vector realising phi_b
    (K phi = phi_b: the true one moved by pinv(K) (phi_b - K phi_true), so that no mass is 0),
    loaded into the test's own pinocchio model, RNEA plus the joint terms."""
    mech = result.mechanism
    phi_true = arm.standard_parameters(mech.parameter_names)
    phi = phi_true + minimum_norm_standard(result, est_values - base_values(result, phi_true))
    np.testing.assert_allclose(base_values(result, phi), est_values, rtol=1e-9, atol=1e-12)
    value = dict(zip(mech.parameter_names, phi, strict=True))
    model = arm.pinocchio_model()
    for j, b in enumerate("123"):
        dyn = [value[f"{k}{b}"] for k in ("M", "MX", "MY", "MZ", "XX", "XY", "YY", "XZ", "YZ", "ZZ")]
        model.inertias[j + 1] = pin.Inertia.FromDynamicParameters(np.array(dyn))
    data = model.createData()
    tau = np.array([pin.rnea(model, data, q[k], qd[k], qdd[k]) for k in range(len(q))])
    for j, b in enumerate("123"):
        tau[:, j] += value[f"IA{b}"] * qdd[:, j] + value[f"FV{b}"] * qd[:, j] + value[f"FC{b}"] * np.sign(qd[:, j]) \
            + value[f"FO{b}"]
    return tau


def _numpy_errors(measured, predicted):
    r = measured - predicted
    return (np.linalg.norm(r) / np.linalg.norm(measured), np.linalg.norm(r, axis=0) / np.linalg.norm(measured, axis=0),
            np.sqrt(np.mean(r ** 2, axis=0)))


def _check_errors(block, measured, predicted):
    overall, per_joint, rms = _numpy_errors(measured, predicted)
    assert block["samples"] == len(measured)
    assert block["relative_error"] == pytest.approx(overall, rel=1e-9)
    np.testing.assert_allclose([block["relative_error_per_joint"][b] for b in "123"], per_joint, rtol=1e-9)
    np.testing.assert_allclose([block["rms_per_joint"][b] for b in "123"], rms, rtol=1e-9)


def _columns(path):
    data = np.genfromtxt(path, delimiter=",", names=True)
    pick = lambda s: np.column_stack([data[f"{s}_{b}"] for b in "123"])  # noqa: E731
    return data["t"], pick("q"), pick("qd"), pick("qdd"), pick("tau")


def test_holdout_errors_are_numpy_s_on_the_last_part_in_time(result, tmp_path):
    log = simulated(tmp_path / "log.csv")
    out = tmp_path / "id.json"
    assert main(["identify", _case(tmp_path), str(log), "--holdout", "0.3", "--json", str(out)]) == 0
    doc = json.loads(out.read_text())
    t, q, qd, qdd, tau = _columns(log)
    last = t >= t[0] + 0.7 * (t[-1] - t[0])
    values = np.array([p["value"] for p in doc["base_parameters"]])
    _check_errors(doc["validation"], tau[last], _independent_prediction(result, values, q[last], qd[last], qdd[last]))
    _check_errors(doc["fit"], tau[~last], _independent_prediction(result, values, q[~last], qd[~last], qdd[~last]))
    assert doc["samples"] == int((~last).sum()) and doc["validation"]["relative_error"] < 0.05
    assert set(doc["friction"]) == {"1", "2", "3"} and set(doc["friction"]["1"]) == {"viscous", "coulomb", "offset"}
    std = {p["name"]: p["std"] for p in doc["base_parameters"]}
    for b, (_, fv, fc, fo) in arm.JOINTS.items():
        for kind, name, value in (("viscous", "FV", fv), ("coulomb", "FC", fc), ("offset", "FO", fo)):
            assert abs(doc["friction"][b][kind] - value) < 4 * std[f"{name}{b}"]


def _case(tmp_path):
    path = tmp_path / "planar3r_offsets.yaml"
    path.write_text(arm.CASE)
    return str(path)


def test_validation_on_a_second_trajectory(result, tmp_path, capsys):
    fit, val = simulated(tmp_path / "fit.csv", seed=1), simulated(tmp_path / "val.csv", seed=2)
    out, plot = tmp_path / "id.json", tmp_path / "val.png"
    assert main(["identify", _case(tmp_path), str(fit), "--validate", str(val), "--json", str(out),
                 "--plot", str(plot)]) == 0
    assert "validation: relative torque error" in capsys.readouterr().out
    doc = json.loads(out.read_text())
    _, q, qd, qdd, tau = _columns(val)
    values = np.array([p["value"] for p in doc["base_parameters"]])
    _check_errors(doc["validation"], tau, _independent_prediction(result, values, q, qd, qdd))
    assert doc["validation"]["source"] == str(val) and plot.read_bytes()[:4] == b"\x89PNG"
    # the noise is all that is left: per joint, the RMS of the validation residuals is the noise's
    np.testing.assert_allclose([doc["validation"]["rms_per_joint"][b] for b in "123"], arm.NOISE, rtol=0.15)


def test_holdout_and_validate_together_are_refused(tmp_path, capsys):
    log = simulated(tmp_path / "log.csv")
    with pytest.raises(SystemExit) as info:
        main(["identify", _case(tmp_path), str(log), "--holdout", "0.3", "--validate", str(log)])
    assert info.value.code == 2 and "not allowed with" in capsys.readouterr().err
    assert main(["identify", _case(tmp_path), str(log), "--holdout", "1.5"]) == 2
    assert "--holdout" in capsys.readouterr().err


def test_a_nan_sample_is_refused_with_file_line_and_column(result, tmp_path):
    log = simulated(tmp_path / "nan.csv", nan_at=(41, "tau_2"))
    done = subprocess.run([sys.executable, "-m", "dimsym.cli", "identify", _case(tmp_path), str(log)],
                          capture_output=True, text=True)
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert f"{log}:43: column tau_2: expected a finite number, got 'NaN'" in done.stderr
    val = simulated(tmp_path / "val_nan.csv", seed=3, nan_at=(7, "q_1"))
    with pytest.raises(InputError, match=r"val_nan.csv:9: column q_1: expected a finite number"):
        identify(result, simulated(tmp_path / "ok.csv"), options=IdentifyOptions(validate=str(val)))


def test_drive_gains_given_or_identified(result, truth, tmp_path):
    """Joints 2 and 3 logged as motor currents i = tau / k: with both gains given the estimate
    is the torque log's; with joint 3's gain unknown it is identified (joint 1's torque fixes
    the scale) within a few sigma, and the parameters too."""
    gains = {"2": 0.8, "3": 0.25}
    torque = identify(result, simulated(tmp_path / "tau.csv"))
    log = simulated(tmp_path / "current.csv", current=gains)
    given = identify(result, log, options=IdentifyOptions(drives=Drives((("2", 0.8), ("3", 0.25)))))
    np.testing.assert_allclose(given.estimate.values, torque.estimate.values, rtol=1e-9, atol=1e-12)
    partly = identify(result, log, options=IdentifyOptions(drives=Drives((("2", 0.8),))))
    est = partly.estimate
    assert partly.gains_identified == ("3",) and abs(est.gains[0] - 0.25) < 4 * est.gains_std[0]
    assert np.all(np.abs(est.values - truth) < 4 * est.std)
    with pytest.raises(InputError, match="scale is unknown"):
        identify(result, simulated(tmp_path / "all.csv", current={"1": 1.0, **gains}))


def test_cli_gains_and_processing_options(tmp_path, capsys):
    log = simulated(tmp_path / "current.csv", current={"2": 0.8})
    out = tmp_path / "id.json"
    assert main(["identify", _case(tmp_path), str(log), "--gain", "2=0.8", "--filter", "on", "--cutoff", "5",
                 "--json", str(out)]) == 0
    doc = json.loads(out.read_text())
    assert doc["drive_gains"] == {"2": {"gain": 0.8, "std": None, "identified": False}}
    assert doc["processing"]["cutoff_hz"] == 5 and doc["processing"]["decimation"] == 8
    for bad, words in ((["--gain", "2"], "BODY=K"), (["--cutoff", "60"], "Nyquist"), (["--decimate", "0"], "decimate")):
        code = main(["identify", _case(tmp_path), str(log), *bad]) if bad[0] != "--gain" else None
        if code is None:
            with pytest.raises(SystemExit):
                main(["identify", _case(tmp_path), str(log), *bad])
        else:
            assert code == 2
        assert words in capsys.readouterr().err
    for gain, words in (("9=1", "9=...: no such joint"), ("1=5", "its log is a torque (tau_1)")):  # were ignored
        assert main(["identify", _case(tmp_path), str(log), "--gain", gain]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and words in err


def test_the_noise_of_a_joint_logged_as_a_current_of_unknown_gain(result, tmp_path):
    """Gautier's per-joint noise fits each joint's equations alone: for a current of unknown gain
    (W_j phi - k_j i_j = 0) that fit is exact at phi = 0, and the joint was given the largest of
    the others' noise, so WLS and the weighted feasible fit weighed it wrongly. Its noise is now
    k_j times the current's: joint 3's with noise levels 100x apart, within 15 % of its noise
    when logged as a torque."""
    t = np.arange(int(DURATION * RATE)) / RATE
    q, qd, qdd = arm.fourier(t, 4)
    tau = arm.torques(q, qd, qdd) + np.array([0.2, 0.002, 0.05]) * np.random.default_rng(4).standard_normal((len(t), 3))
    noise = {}
    for label, current in (("torque", None), ("current", {"3": 2.0})):
        arm.write_log(tmp_path / f"{label}.csv", t, q, qd, qdd, tau=tau, current=current)
        noise[label] = identify(result, tmp_path / f"{label}.csv", weighted=True).noise_std
    assert abs(noise["current"]["3"] - noise["torque"]["3"]) < 0.15 * noise["torque"]["3"]
    assert noise["current"]["3"] < 0.5 * noise["torque"]["1"]  # it was given joint 1's


def test_a_current_of_unknown_gain_that_is_all_0_is_named(result, tmp_path):
    """A joint logged as a current that never moves off 0 leaves its gain unexcited; the message
    said the samples excite '20 of the 20 base parameters and 1 drive gains', as if all were."""
    t = np.arange(int(DURATION * RATE)) / RATE
    q, qd, qdd = arm.fourier(t, 4)
    tau = arm.torques(q, qd, qdd, noise_seed=3)
    tau[:, 2] = 0.0
    arm.write_log(tmp_path / "zero.csv", t, q, qd, qdd, tau=tau, current={"3": 2.0})
    with pytest.raises(InputError, match=r"excite 20 of the 21 unknowns .*the current of 3 is all 0"):
        identify(result, tmp_path / "zero.csv")
