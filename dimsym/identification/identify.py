"""Least-squares identification of the base parameters from measured torques.

Data: the log's columns, limits and checks are logs.py's; preprocess.py resamples, filters
and differentiates it (signals.py) and splits a hold-out part off; validation.py computes the
errors on fit and validation data. A joint logged as motor current i_<b> has
tau_b = k_b i_b, k_b given (`Drives`) or identified with the parameters (`estimate`).

Estimation: tau = W_b phi_b stacked over the samples (rows sample by sample, joints in the
order of `mechanism.actuated`; decimated as dimsym.identification.signals says). Ordinary least squares: phi = W^+ tau,
sigma^2 = |r|^2 / (m - n), cov = sigma^2 (W^T W)^-1. Weighted (Gautier's WLS): each joint's noise
sigma_j^2 = |r_j|^2 / (N - rank W_j) comes from the OLS of that joint's equations alone; rows
are divided by sigma_j and solved again, cov = (W^T S^-1 W)^-1. std = sqrt(diag cov), relative std in % of |value|.
The condition number is that of the stacked W_b as it is (the parameters' own units).

The estimate here is the unconstrained one; physically consistent standard parameters
(positive masses, PSD pseudo-inertias) fitting the same torques are feasible.py's
(`identify --feasible`), and the robot written back with them export.py's (`--export`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .. import linalg
from ..errors import InputError
from ..linalg import with_capped_blas_threads
from .logs import BASE_COLUMNS, Trajectory, read_log, read_mechanism_log  # noqa: F401 (BASE_COLUMNS, Trajectory)
from .preprocess import stacked_rows

if TYPE_CHECKING:
    from ..types import Result
    from .signals import Applied, Processing
    from .validation import Check


def read_trajectory(path: str | Path, coordinates: tuple[str, ...], floating: bool = False,
                    processing: Processing | None = None, spherical: tuple[str, ...] = ()) -> Trajectory:
    """A measured trajectory of the actuated `coordinates` (those on spherical joints named in
    `spherical`), and of a floating base (module doc), processed as `processing` says
    (dimsym.identification.signals; default: `Processing()`)."""
    from .preprocess import prepare
    return prepare(read_log(path, coordinates, floating, spherical), processing)


def derivatives(q: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """qd and qdd of sampled q by central differences (`numpy.gradient`, uneven t allowed);
    no filter: dimsym.identification.preprocess low-passes q first."""
    from .signals import derivative
    qd = derivative(q, t)
    return qd, derivative(qd, t)


@dataclass
class Estimate:
    method: str  # OLS | WLS
    values: np.ndarray
    std: np.ndarray
    gains: np.ndarray | None = None  # identified drive gains, in the order of Identification.gains_identified
    gains_std: np.ndarray | None = None


@dataclass(frozen=True)
class Drives:
    """Drive gains k_b (tau_b = k_b i_b) of the joints whose log holds motor currents i_<b>:
    `gains` the given ones, as (body, k) pairs; the others are identified with the parameters."""
    gains: tuple[tuple[str, float], ...] = ()

    def __post_init__(self):
        from ..types import OptionError
        for b, k in self.gains:
            if not (isinstance(k, (int, float)) and math.isfinite(k) and k != 0):
                raise OptionError(f"gain of {b}", "a finite non-zero number", k)
        if len({b for b, _ in self.gains}) < len(self.gains):
            raise OptionError("gains", "one gain per joint", [b for b, _ in self.gains])

    def of(self, body: str) -> float | None:
        return dict(self.gains).get(body)


@dataclass(frozen=True)
class IdentifyOptions:
    """The options of `dimsym identify` beyond the estimator: the processing of the logs, the
    drive gains, and the validation data (`holdout` fraction or a `validate` file, not both)."""
    weighted: bool = False
    processing: Processing | None = None
    drives: Drives = Drives()
    holdout: float | None = None
    validate: str | None = None

    def __post_init__(self):
        from ..types import OptionError
        if self.holdout is not None and self.validate is not None:
            raise OptionError("holdout", "not given with validate (one validation set)", self.holdout)
        if self.holdout is not None and not (isinstance(self.holdout, (int, float)) and 0 < self.holdout < 1):
            raise OptionError("holdout", "a fraction between 0 and 1", self.holdout)


@dataclass
class Identification:
    names: list[str]
    coordinates: tuple[str, ...]  # the equations: the base wrench's (floating base), then the joints'
    ordinary: Estimate
    weighted: Estimate
    condition_number: float
    residual_rms: dict[str, float]  # per joint, of the chosen estimate
    noise_std: dict[str, float]  # per joint (the WLS weights, see joint_noise)
    samples: int
    derived: tuple[str, ...]
    chosen: str  # OLS | WLS
    measured: np.ndarray  # (N, n_act), torques (currents times their gains)
    predicted: np.ndarray  # (N, n_act), of the chosen estimate
    t: np.ndarray | None = None  # the samples' times, when the file has them
    leads: list[str] | None = None  # the lead standard parameter of each base parameter
    gains: dict[str, float] | None = None  # the drive gain of each current column: given or identified
    gains_identified: tuple[str, ...] = ()  # the equations whose gain was identified
    applied: Applied | None = None  # the processing of the fit data (dimsym.identification.signals)
    validation: Check | None = None  # the estimate's torques on validation data (dimsym.identification.validation)
    friction_kinds: tuple[str, ...] = ()  # as asked in the mechanism file (viscous, coulomb, offset)

    @property
    def estimate(self) -> Estimate:
        return self.weighted if self.chosen == "WLS" else self.ordinary


NOISE_SPREAD = 10.0  # the joints' noise levels differ more than this: identify suggests --weighted


def _least_squares(R: np.ndarray, c: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """phi and the inverse normal matrix (W^T W)^-1 = (R^T R)^-1 from W's R and Q^T y
    (linalg.reduced_system), through the SVD of R (rank checked by the caller)."""
    U, s, Vt = np.linalg.svd(R)
    phi = Vt.T @ ((U.T @ c) / s)
    return phi, (Vt.T / s ** 2) @ Vt


def _weighted(W: np.ndarray, y: np.ndarray, noise: np.ndarray, samples: int) -> tuple[np.ndarray, np.ndarray]:
    """_least_squares of W phi = y, each sample's equation j divided by noise[j] (WLS)."""
    scale = np.tile(1.0 / noise, samples)
    return _least_squares(*linalg.reduced_system(W * scale[:, None], y * scale))


def joint_noise(blocks: np.ndarray, tau: np.ndarray) -> np.ndarray:
    """Gautier's per-joint noise: sigma_j^2 = |tau_j - W_j phi_j|^2 / (N - rank W_j), with phi_j
    the OLS solution of joint j's equations alone (so noisy joints do not leak into quiet ones)."""
    out = np.zeros(blocks.shape[1])
    for j in range(blocks.shape[1]):
        Wj = blocks[:, j, :]
        phi, _, rank, _ = np.linalg.lstsq(Wj, tau[:, j], rcond=None)
        out[j] = np.sqrt(np.sum((tau[:, j] - Wj @ phi) ** 2) / max(len(Wj) - rank, 1))
    return np.where(out > 0, out, max(out.max(), 1e-300))


def _with_gains(blocks: np.ndarray, y: np.ndarray, data: Trajectory, drives: Drives,
                source: str | None) -> tuple[np.ndarray, np.ndarray, dict[str, float], list[int]]:
    """The current columns turned into torques: times a given gain, or (unknown gain) moved to
    the left as a column -i_j of its own, so that k_j joins the parameters: W phi - k_j i_j = 0."""
    currents = {data.equations[j] for j in data.current}
    for b, _ in drives.gains:  # a gain nothing reads was ignored without a word
        if b not in currents:
            what = (f"its log is a torque (tau_{b}), and a gain applies to a motor current i_{b}" if b in data.equations
                    else f"no such joint (the joints: {', '.join(data.equations)})")
            raise InputError(source, "--gain", f"{b}=...: {what}")
    y, given, unknown = y.copy(), {}, []
    for j in data.current:
        k = drives.of(data.equations[j])
        if k is None:
            unknown.append(j)
        else:
            y[:, j] *= k
            given[data.equations[j]] = float(k)
    if unknown and len(unknown) == len(data.equations):
        raise InputError(source, "--gain", "every joint's log is a motor current: the torques' scale is unknown; "
                                           "expected at least one gain (--gain BODY=K) or a tau_ column")
    if unknown:
        extra = np.zeros(blocks.shape[:2] + (len(unknown),))
        for c, j in enumerate(unknown):
            extra[:, j, c] = -y[:, j]
            y[:, j] = 0.0
        blocks = np.concatenate([blocks, extra], axis=2)
    return blocks, y, given, unknown


@with_capped_blas_threads  # thin matrices: one BLAS thread (more only contend on a loaded machine)
def estimate(result: Result, data: Trajectory, weighted: bool = False, source: str | None = None,
             drives: Drives | None = None) -> Identification:
    """OLS and WLS estimates of the base parameters (and of the unknown drive gains) from a
    measured trajectory."""
    from ..numeric.regressor import base_regressor
    Wb = base_regressor(result)
    blocks, y_raw, t = stacked_rows(Wb, data, source)
    N, n_act, n_base = blocks.shape
    raw = blocks
    blocks, y2, given, unknown = _with_gains(blocks, y_raw, data, drives or Drives(), source)
    n_col = blocks.shape[2]
    W, y = blocks.reshape(N * n_act, n_col), y2.reshape(N * n_act)
    R, c = linalg.reduced_system(W, y)
    s = np.linalg.svd(R, compute_uv=False)  # W's
    rank = linalg.rank(s, tol=max(W.shape) * np.finfo(float).eps * 10)  # measured data: numpy's own threshold
    if rank < n_col or N * n_act <= n_col:
        gains = ", ".join(data.equations[j] for j in unknown)
        what = f"the {n_base} base parameters" if not unknown else \
            f"the {n_col} unknowns ({n_base} base parameters, and the drive gains of {gains})"
        silent = [data.equations[j] for j in unknown if not np.any(y_raw[:, j])]
        raise InputError(source, None, f"the samples excite {rank} of {what} ({N * n_act} equations): "
                                       + (f"the current of {', '.join(silent)} is all 0; " if silent else "")
                                       + "expected a richer trajectory")
    phi, inv = _least_squares(R, c)
    r = (y - W @ phi).reshape(N, n_act)
    dof = N * n_act - n_col
    ordinary = _split(Estimate("OLS", phi, np.sqrt(np.diag(inv) * (r ** 2).sum() / dof)), n_base)
    noise = joint_noise(blocks, y2)
    if not unknown:
        phi_w, inv_w = _weighted(W, y, noise, N)
    else:  # W_j phi - k_j i_j = 0 alone fits exactly (phi = 0): its noise is k_j times the current's, k_j from
        current, k = joint_noise(raw[:, unknown, :], y_raw[:, unknown]), ordinary.gains  # OLS, then twice from WLS
        for _ in range(3):  # (a gain fitted to a noisy current is biased toward 0, WLS's less than OLS's)
            noise[unknown] = np.abs(k) * current
            phi_w, inv_w = _weighted(W, y, noise, N)
            k = phi_w[n_base:]
    weighted_est = _split(Estimate("WLS", phi_w, np.sqrt(np.diag(inv_w))), n_base)
    chosen = weighted_est if weighted else ordinary
    Wb_rows = blocks[:, :, :n_base].reshape(N * n_act, n_base)
    measured = _torques(y_raw, given, unknown, chosen, data)
    predicted = (Wb_rows @ chosen.values).reshape(N, n_act)
    rms = np.sqrt(((measured - predicted) ** 2).mean(axis=0))
    cond = np.linalg.svd(R[:n_base, :n_base], compute_uv=False)  # W_b's: the leading block of W's R
    gains = dict(given)
    gains.update({data.equations[j]: float(k) for j, k in zip(unknown, chosen.gains if unknown else [])})
    mech = result.mechanism
    return Identification(list(Wb.names), data.equations, ordinary, weighted_est, float(cond[0] / cond[-1]),
                          dict(zip(data.equations, map(float, rms))), dict(zip(data.equations, map(float, noise))),
                          N, data.derived, chosen.method, measured, predicted, t,
                          [p.lead for p in result.base_parameters], gains or None,
                          tuple(data.equations[j] for j in unknown), data.applied, None, tuple(mech.options.friction))


def _split(est: Estimate, n_base: int) -> Estimate:
    """The base parameters first, then the identified gains (columns beyond n_base)."""
    if len(est.values) == n_base:
        return est
    return Estimate(est.method, est.values[:n_base], est.std[:n_base], est.values[n_base:], est.std[n_base:])


def _torques(y: np.ndarray, given: dict[str, float], unknown: list[int], est: Estimate,
             data: Trajectory) -> np.ndarray:
    """The measured torques: torque columns as read, currents times their given or identified gain."""
    out = np.array(y, dtype=float)
    for j in data.current:
        out[:, j] *= given.get(data.equations[j], 1.0)
    for c, j in enumerate(unknown):
        out[:, j] *= est.gains[c]
    return out


def identify(result: Result, csv_path: str | Path, weighted: bool = False,
             options: IdentifyOptions | None = None) -> Identification:
    """Read a CSV of measurements (module doc), estimate the base parameters, and check the
    estimate on the validation data the options name (a hold-out part or a second file)."""
    from . import validation
    from .preprocess import holdout, prepare
    options = IdentifyOptions(weighted=weighted) if options is None else options
    weighted = weighted or options.weighted
    mech = result.mechanism
    log = read_mechanism_log(csv_path, mech)
    fit_log, val_log = holdout(log, options.holdout) if options.holdout is not None else (log, None)
    if options.validate is not None:
        val_log = read_mechanism_log(options.validate, mech)
    data = prepare(fit_log, options.processing)
    ident = estimate(result, data, weighted, str(csv_path), options.drives)
    if val_log is not None:
        source = options.validate or f"{csv_path} (hold-out {options.holdout:g})"
        ident.validation = validation.check(result, ident, prepare(val_log, options.processing), str(source))
    return ident


# ---------------------------------------------------------------- output
def _rows(ident: Identification, est: Estimate) -> list[dict]:
    out = []
    for name, value, std in zip(ident.names, est.values, est.std):
        rel = 100.0 * std / abs(value) if value != 0 else math.inf
        out.append({"name": name, "value": float(value), "std": float(std),
                    "relative_std_percent": float(rel) if math.isfinite(rel) else None})
    return out


def to_dict(ident: Identification, mechanism_name: str) -> dict:
    """The JSON of `dimsym identify`: base_parameters of the chosen method, both estimates, the
    errors on the fit and validation data (dimsym.identification.validation), friction and drive gains."""
    from ..version import __version__
    out = {
        "mechanism": mechanism_name,
        "generator": f"dimsym {__version__}",
        "method": ident.chosen,
        "base_parameters": _rows(ident, ident.estimate),
        "ordinary_least_squares": _rows(ident, ident.ordinary),
        "weighted_least_squares": _rows(ident, ident.weighted),
        "condition_number": ident.condition_number,
        "residual_rms": ident.residual_rms,
        "noise_std": ident.noise_std,
        "samples": ident.samples,
        "derived_columns": list(ident.derived),
        "derivative_filter": _processing_text(ident) if ident.derived else None,
        "physical_consistency": "not projected: the estimate is unconstrained least squares",
    }
    out.update(_validation_keys(ident))
    return out


def _processing_text(ident: Identification) -> str | None:
    from .signals import describe
    if ident.applied is None:
        return None
    return describe(ident.applied) or "central differences (numpy.gradient) of the positions as read"


def _validation_keys(ident: Identification) -> dict:
    """The report's keys on prediction: fit, validation, friction, drive_gains, processing."""
    from . import validation
    keys = ("relative_error", "relative_error_per_joint", "rms_per_joint", "samples")
    fit = validation.fit_check(ident).errors
    val = ident.validation
    return {"fit": {k: fit[k] for k in keys},
            "validation": None if val is None else dict({k: val.errors[k] for k in keys}, source=val.source),
            "friction": validation.friction(ident),
            "drive_gains": validation.gains(ident),
            "processing": None if ident.applied is None else ident.applied.to_dict()}


def _number(x: float | None) -> str:
    return "—" if x is None else f"{x:.6g}"


def to_markdown(ident: Identification, mechanism_name: str) -> str:
    d = to_dict(ident, mechanism_name)
    lines = ["<!-- written by dimsym -->", f"# Identified base parameters of {mechanism_name}", "",
             f"{d['method']}, {ident.samples} samples, condition number of W_b {ident.condition_number:.4g}", "",
             "| base parameter | value | σ | σ % |", "|---|---:|---:|---:|"]
    lines += [f"| `{r['name']}` | {_number(r['value'])} | {_number(r['std'])} | {_number(r['relative_std_percent'])} |"
              for r in d["base_parameters"]]
    lines += ["", "| joint | residual RMS | noise σ |", "|---|---:|---:|"]
    lines += [f"| {b} | {ident.residual_rms[b]:.4g} | {ident.noise_std[b]:.4g} |" for b in ident.coordinates]
    lines += ["", "| joint | fit: relative error | fit: RMS | validation: relative error | validation: RMS |",
              "|---|---:|---:|---:|---:|"]
    fit, val = d["fit"], d["validation"] or {}
    for b in ident.coordinates:
        lines.append(f"| {b} | {_number(fit['relative_error_per_joint'][b])} | {_number(fit['rms_per_joint'][b])} | "
                     f"{_number(val.get('relative_error_per_joint', {}).get(b))} | "
                     f"{_number(val.get('rms_per_joint', {}).get(b))} |")
    lines.append(f"| all | {_number(fit['relative_error'])} | | {_number(val.get('relative_error'))} | |")
    if d["drive_gains"]:
        lines += ["", "| joint | drive gain | σ | |", "|---|---:|---:|---|"]
        lines += [f"| {b} | {g['gain']:.6g} | {_number(g['std'])} | {'identified' if g['identified'] else 'given'} |"
                  for b, g in d["drive_gains"].items()]
    if d["processing"] and d["processing"]["description"]:
        lines += ["", f"Processing: {d['processing']['description']}."]
    return "\n".join(lines) + "\n"


def to_text(ident: Identification, mechanism_name: str) -> str:
    d = to_dict(ident, mechanism_name)
    width = max(len(n) for n in ident.names)
    lines = [f"{mechanism_name}: {d['method']}, {ident.samples} samples, condition number "
             f"{ident.condition_number:.4g}", "",
             f"{'name':<{width}} {'value':>13} {'std':>11} {'std %':>8}"]
    lines += [f"{r['name']:<{width}} {r['value']:>13.6g} {r['std']:>11.3g} {_number(r['relative_std_percent']):>8}"
              for r in d["base_parameters"]]
    lines += ["", "residual RMS per joint: " + ", ".join(f"{b}={v:.4g}" for b, v in ident.residual_rms.items())]
    if ident.derived:
        lines.append(f"derived from q and t ({d['derivative_filter']}): {', '.join(ident.derived)}")
    for key, label in (("fit", "fit"), ("validation", "validation")):
        e = d[key]
        if e is not None:
            per = ", ".join(f"{b}={_number(v)}" for b, v in e["relative_error_per_joint"].items())
            lines.append(f"{label}: relative torque error {_number(e['relative_error'])} over {e['samples']} "
                         f"samples; per joint {per}")
    for b, g in (d["drive_gains"] or {}).items():
        lines.append(f"drive gain {b}: {g['gain']:.6g}" + (f" ± {g['std']:.3g} (identified)" if g["identified"]
                                                           else " (given)"))
    noise = [v for v in ident.noise_std.values() if v > 0]
    if ident.chosen == "OLS" and noise and max(noise) > NOISE_SPREAD * min(noise):
        lines.append(f"note: the joints' noise levels differ {max(noise) / min(noise):.0f}x (noise_std): OLS's std "
                     "assume one level, and OLS weighs the noisy joints as much as the precise ones; --weighted "
                     "gives WLS, whose std hold")
    return "\n".join(lines)


def plot(ident: Identification, path: str | Path) -> None:
    """Measured against predicted torques, one panel a joint, on the validation data when there
    are some, else on the fit data (needs matplotlib: extra `plot`)."""
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        raise InputError(None, "--plot", "needs matplotlib (pip install 'dimsym[plot]')") from None
    from .validation import fit_check
    shown = ident.validation or fit_check(ident)
    n = len(ident.coordinates)
    fig, axes = plt.subplots(n, 1, figsize=(8, 2.2 * n), sharex=True, squeeze=False)
    x = np.arange(len(shown.measured)) if shown.t is None else shown.t
    for k, (b, ax) in enumerate(zip(ident.coordinates, axes[:, 0])):
        ax.plot(x, shown.measured[:, k], label="measured", lw=1)
        ax.plot(x, shown.predicted[:, k], label=f"predicted ({ident.chosen})", lw=1, ls="--")
        ax.set_ylabel(f"tau_{b}")
    axes[0, 0].legend(loc="upper right")
    axes[0, 0].set_title(("validation" if ident.validation is not None else "fit") + " data: relative error "
                         f"{_number(shown.errors['relative_error'])}")
    axes[-1, 0].set_xlabel("sample" if shown.t is None else "t (s)")
    fig.tight_layout()
    from ..io.files import save_figure
    try:
        save_figure(fig, Path(path))
    finally:
        plt.close(fig)
