"""Least-squares identification of the base parameters from measured torques.

Data (CSV, untrusted): a header, then one row per sample, in time order. Columns, for each
actuated body <b> (its name in the mechanism file): `q_<b>`, `qd_<b>`, `qdd_<b>`, `tau_<b>`
(radians or metres, per second, per second squared, N m or N), and optionally `t` (seconds).
Any other column is refused. When `qd_<b>` or `qdd_<b>` is missing it is derived from `q_<b>`
and `t` with a stated filter (`derivatives`): q is smoothed by a centred moving average of
SMOOTHING samples (zero phase: the window is symmetric, shrinking at the ends), then
differentiated twice by second-order central differences (`numpy.gradient`); the time steps
must then be even within EVEN_STEPS (a moving average over samples assumes it, and timing
jitter is amplified twice by differentiation). Limits: MAX_BYTES, MAX_ROWS, MAX_COLUMNS; a non-numeric or non-finite cell is an
InputError naming the file, the line and the column.

A floating base (`base: floating`) adds its own columns, all required (none is derived):
`q_base_x, _y, _z` and the unit quaternion `q_base_qx, _qy, _qz, _qw` (pinocchio's free-flyer
configuration; normalised when within QUATERNION_TOL of unit length), `qd_base_vx, _vy, _vz,
_wx, _wy, _wz` and `qdd_base_...` (its twist and acceleration in the base frame), and
`tau_base_fx, _fy, _fz, _mx, _my, _mz`, the wrench the world exerts on the base in the base
frame (zero for a robot in free flight). Its six equations come first.

Estimation: tau = W_b phi_b stacked over the samples (rows sample by sample, joints in the
order of `mechanism.actuated`). Ordinary least squares: phi = W^+ tau,
sigma^2 = |r|^2 / (m - n), cov = sigma^2 (W^T W)^-1. Weighted (Gautier's WLS): each joint's noise
sigma_j^2 = |r_j|^2 / (N - rank W_j) comes from the OLS of that joint's equations alone; rows
are divided by sigma_j and solved again, cov = (W^T S^-1 W)^-1. std = sqrt(diag cov), relative std in % of |value|.
The condition number is that of the stacked W_b as it is (the parameters' own units).

Not done: the projection onto physically consistent parameters (positive masses, inertia
tensors that satisfy the triangle inequalities). The base parameters are combinations of
standard ones, so consistency is a constraint on a standard vector realising phi_b (an SDP,
e.g. Sousa & Cortesao 2014); the estimate here is the unconstrained one.
"""
from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from . import linalg
from .errors import InputError

if TYPE_CHECKING:
    from .types import Result

MAX_BYTES = 64 * 2 ** 20
MAX_ROWS = 200_000
MAX_COLUMNS = 1_000
MAX_CELL = 64  # characters in one cell
SMOOTHING = 5  # samples of the centred moving average before differentiation
EVEN_STEPS = 1e-3  # deriving qd/qdd needs time steps within this fraction of the median step
SIGNALS = ("q", "qd", "qdd", "tau")
TWIST = ("vx", "vy", "vz", "wx", "wy", "wz")
BASE_COLUMNS = {"q": ("x", "y", "z", "qx", "qy", "qz", "qw"), "qd": TWIST, "qdd": TWIST,
                "tau": ("fx", "fy", "fz", "mx", "my", "mz")}  # a floating base's, after "<signal>_base_"
QUATERNION_TOL = 1e-3  # a base orientation further from unit length is refused


@dataclass
class Trajectory:
    """Measured samples, one row per sample, one column per actuated coordinate."""
    coordinates: tuple[str, ...]
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    tau: np.ndarray
    t: np.ndarray | None = None
    derived: tuple[str, ...] = ()  # columns computed from q and t
    floating: bool = False  # the first 7 columns of q and 6 of qd, qdd, tau are the base's

    def __len__(self) -> int:
        return len(self.q)

    @property
    def equations(self) -> tuple[str, ...]:
        """The name of each column of tau: the base wrench's, then the coordinates."""
        return tuple(f"base_{c}" for c in BASE_COLUMNS["tau"] if self.floating) + self.coordinates


def _base_columns() -> list[str]:
    return [f"{s}_base_{c}" for s, components in BASE_COLUMNS.items() for c in components]


def _expected_columns(coordinates: tuple[str, ...], floating: bool = False) -> list[str]:
    return ["t"] + [f"{s}_{b}" for b in coordinates for s in SIGNALS] + (_base_columns() if floating else [])


def _read_rows(path: Path) -> tuple[list[str], list[list[str]]]:
    """Header and rows of a bounded CSV file."""
    name = str(path)
    try:
        size = path.stat().st_size
    except OSError as exc:
        raise InputError(name, None, f"cannot read the data file ({exc.strerror})") from None
    if size > MAX_BYTES:
        raise InputError(name, None, f"is {size} bytes; expected a data file of at most {MAX_BYTES} bytes")
    try:
        text = path.read_text(encoding="utf-8-sig")
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(name, None, f"cannot read the data file as UTF-8 text ({exc})") from None
    csv.field_size_limit(MAX_CELL * 4)
    reader = csv.reader(text.splitlines())
    try:
        header = next(reader, None)
        if not header:
            raise InputError(name, None, "expected a header line (q_<body>, qd_<body>, ..., tau_<body>, t)", line=1)
        rows = []
        for row in reader:
            if len(rows) >= MAX_ROWS:
                raise InputError(name, None, f"more than {MAX_ROWS} samples; expected at most {MAX_ROWS}")
            rows.append(row)
    except csv.Error as exc:
        raise InputError(name, None, f"not a CSV file ({exc})", line=reader.line_num) from None
    return [h.strip() for h in header], rows


def _checked_header(name: str, header: list[str], coordinates: tuple[str, ...], floating: bool = False) -> None:
    if len(header) > MAX_COLUMNS:
        raise InputError(name, None, f"{len(header)} columns; expected at most {MAX_COLUMNS}", line=1)
    allowed = _expected_columns(coordinates, floating)
    clash = [b for b in coordinates if floating and any(f"{s}_{b}" in _base_columns() for s in SIGNALS)]
    if clash:
        raise InputError(name, f"body {clash[0]}", "its columns would be the floating base's; rename the body")
    for column in header:
        if column not in allowed:
            raise InputError(name, f"column {column[:MAX_CELL]!r}",
                             f"unknown; expected t and q_/qd_/qdd_/tau_ of {', '.join(coordinates)}", line=1)
        if header.count(column) > 1:
            raise InputError(name, f"column {column}", "given twice", line=1)
    for b in coordinates:
        for signal in ("q", "tau"):
            if f"{signal}_{b}" not in header:
                raise InputError(name, f"column {signal}_{b}", f"missing; every actuated body needs q_{b} and "
                                                              f"tau_{b}", line=1)
        if (f"qd_{b}" not in header or f"qdd_{b}" not in header) and "t" not in header:
            raise InputError(name, f"column qd_{b}/qdd_{b}", "missing, and no t column to derive them from q", line=1)
    for column in _base_columns() if floating else ():
        if column not in header:
            raise InputError(name, f"column {column}", "missing; a floating base needs its pose (unit quaternion), "
                                                       "twist, acceleration and wrench: q_/qd_/qdd_/tau_base_*", line=1)


def _numbers(name: str, header: list[str], rows: list[list[str]]) -> np.ndarray:
    values = np.empty((len(rows), len(header)))
    for i, row in enumerate(rows):
        line = i + 2
        if len(row) != len(header):
            raise InputError(name, None, f"{len(row)} cells; expected {len(header)} (one per header column)", line=line)
        for j, cell in enumerate(row):
            try:
                if len(cell) > MAX_CELL:
                    raise ValueError
                value = float(cell)
            except ValueError:
                raise InputError(name, f"column {header[j]}", f"expected a number, got {cell[:MAX_CELL]!r}",
                                 line=line) from None
            if not math.isfinite(value):
                raise InputError(name, f"column {header[j]}", f"expected a finite number, got {cell!r}", line=line)
            values[i, j] = value
    return values


def read_trajectory(path: str | Path, coordinates: tuple[str, ...], floating: bool = False) -> Trajectory:
    """A measured trajectory of the actuated `coordinates`, and of a floating base (module doc)."""
    path = Path(path)
    header, rows = _read_rows(path)
    _checked_header(str(path), header, coordinates, floating)
    values = _numbers(str(path), header, rows)
    if len(values) < 3:
        raise InputError(str(path), None, f"{len(values)} samples; expected at least 3")
    column = {c: values[:, k] for k, c in enumerate(header)}
    t = column.get("t")
    if t is not None and np.any(np.diff(t) <= 0):
        k = int(np.argmax(np.diff(t) <= 0))
        raise InputError(str(path), "column t", "expected strictly increasing times", line=k + 3)
    if t is not None and any(f"{s}_{b}" not in column for b in coordinates for s in ("qd", "qdd")):
        steps = np.diff(t)
        if np.max(np.abs(steps - np.median(steps))) > EVEN_STEPS * np.median(steps):
            raise InputError(str(path), "column t", f"expected evenly spaced times (within {EVEN_STEPS:.1%}; resample first) "
                                                   "to derive qd/qdd from q")
    signals, derived = {s: [] for s in SIGNALS}, []
    for b in coordinates:
        q = column[f"q_{b}"]
        qd_derived, qdd_derived = derivatives(q, t) if t is not None else (None, None)
        for s, fallback in (("q", q), ("qd", qd_derived), ("qdd", qdd_derived), ("tau", column[f"tau_{b}"])):
            given = column.get(f"{s}_{b}")
            if given is None:
                derived.append(f"{s}_{b}")
            signals[s].append(fallback if given is None else given)
    arrays = {s: np.column_stack(v) if v else np.zeros((len(values), 0)) for s, v in signals.items()}
    if floating:
        for s, components in BASE_COLUMNS.items():
            arrays[s] = np.hstack([np.column_stack([column[f"{s}_base_{c}"] for c in components]), arrays[s]])
        arrays["q"][:, 3:7] = _unit_quaternions(str(path), arrays["q"][:, 3:7])
    return Trajectory(coordinates, arrays["q"], arrays["qd"], arrays["qdd"], arrays["tau"], t, tuple(derived),
                      floating)


def _unit_quaternions(name: str, quaternions: np.ndarray) -> np.ndarray:
    """The base orientations normalised; InputError for one off unit length by more than QUATERNION_TOL."""
    norms = np.linalg.norm(quaternions, axis=1)
    bad = np.flatnonzero(np.abs(norms - 1) > QUATERNION_TOL)
    if bad.size:
        raise InputError(name, "columns q_base_qx..q_base_qw", f"expected a unit quaternion, got one of length "
                                                               f"{norms[bad[0]]:.6g}", line=int(bad[0]) + 2)
    return quaternions / norms[:, None]


def moving_average(x: np.ndarray, width: int = SMOOTHING) -> np.ndarray:
    """Centred moving average (zero phase); the window shrinks symmetrically at the ends."""
    half, n = width // 2, len(x)
    out = np.empty(n)
    for i in range(n):
        h = min(half, i, n - 1 - i)
        out[i] = x[i - h:i + h + 1].mean()
    return out


def derivatives(q: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """qd and qdd from sampled q: moving average, then central differences (module doc)."""
    smooth = moving_average(q)
    qd = np.gradient(smooth, t)
    return qd, np.gradient(qd, t)


@dataclass
class Estimate:
    method: str  # OLS | WLS
    values: np.ndarray
    std: np.ndarray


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
    measured: np.ndarray  # (N, n_act)
    predicted: np.ndarray  # (N, n_act), of the chosen estimate
    t: np.ndarray | None = None  # the samples' times, when the file has them

    @property
    def estimate(self) -> Estimate:
        return self.weighted if self.chosen == "WLS" else self.ordinary


def _least_squares(W: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """phi and the inverse normal matrix (W^T W)^-1, through the SVD (rank checked by the caller)."""
    U, s, Vt = np.linalg.svd(W, full_matrices=False)
    phi = Vt.T @ ((U.T @ y) / s)
    return phi, (Vt.T / s ** 2) @ Vt


def joint_noise(blocks: np.ndarray, tau: np.ndarray) -> np.ndarray:
    """Gautier's per-joint noise: sigma_j^2 = |tau_j - W_j phi_j|^2 / (N - rank W_j), with phi_j
    the OLS solution of joint j's equations alone (so noisy joints do not leak into quiet ones)."""
    out = np.zeros(blocks.shape[1])
    for j in range(blocks.shape[1]):
        Wj = blocks[:, j, :]
        phi, _, rank, _ = np.linalg.lstsq(Wj, tau[:, j], rcond=None)
        out[j] = np.sqrt(np.sum((tau[:, j] - Wj @ phi) ** 2) / max(len(Wj) - rank, 1))
    return np.where(out > 0, out, max(out.max(), 1e-300))


def estimate(result: "Result", data: Trajectory, weighted: bool = False, source: str | None = None) -> Identification:
    """OLS and WLS estimates of the base parameters from a measured trajectory."""
    from .regressor import base_regressor
    Wb = base_regressor(result)
    blocks = Wb(data.q, data.qd, data.qdd)  # (N, n_act, n_base)
    N, n_act, n_base = blocks.shape
    W, y = blocks.reshape(N * n_act, n_base), data.tau.reshape(N * n_act)
    s = np.linalg.svd(W, compute_uv=False)
    rank = linalg.rank(s, tol=max(W.shape) * np.finfo(float).eps * 10)  # measured data: numpy's own threshold
    if rank < n_base or N * n_act <= n_base:
        raise InputError(source, None, f"the samples excite {rank} of the {n_base} base parameters "
                                       f"({N * n_act} equations): expected a richer trajectory")
    phi, inv = _least_squares(W, y)
    r = (y - W @ phi).reshape(N, n_act)
    dof = N * n_act - n_base
    ordinary = Estimate("OLS", phi, np.sqrt(np.diag(inv) * (r ** 2).sum() / dof))
    noise = joint_noise(blocks, data.tau)
    scale = np.tile(1.0 / noise, N)
    phi_w, inv_w = _least_squares(W * scale[:, None], y * scale)
    weighted_est = Estimate("WLS", phi_w, np.sqrt(np.diag(inv_w)))
    chosen = weighted_est if weighted else ordinary
    predicted = (W @ chosen.values).reshape(N, n_act)
    rms = np.sqrt(((data.tau - predicted) ** 2).mean(axis=0))
    names = list(Wb.names)
    return Identification(names, data.equations, ordinary, weighted_est, float(s[0] / s[-1]),
                          dict(zip(data.equations, map(float, rms))), dict(zip(data.equations, map(float, noise))),
                          N, data.derived, chosen.method, data.tau, predicted, data.t)


def identify(result: "Result", csv_path: str | Path, weighted: bool = False) -> Identification:
    """Read a CSV of measurements (module doc) and estimate the base parameters."""
    data = read_trajectory(csv_path, tuple(result.mechanism.actuated), result.mechanism.floating)
    return estimate(result, data, weighted, str(csv_path))


# ---------------------------------------------------------------- output
def _rows(ident: Identification, est: Estimate) -> list[dict]:
    out = []
    for name, value, std in zip(ident.names, est.values, est.std):
        rel = 100.0 * std / abs(value) if value != 0 else math.inf
        out.append({"name": name, "value": float(value), "std": float(std),
                    "relative_std_percent": float(rel) if math.isfinite(rel) else None})
    return out


def to_dict(ident: Identification, mechanism_name: str) -> dict:
    """The JSON of `dimsym identify`: base_parameters of the chosen method, both estimates."""
    from .version import __version__
    return {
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
        "derivative_filter": (f"centred moving average of {SMOOTHING} samples, then central differences "
                              "(numpy.gradient) twice") if ident.derived else None,
        "physical_consistency": "not projected: the estimate is unconstrained least squares",
    }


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
    return "\n".join(lines)


def plot(ident: Identification, path: str | Path) -> None:
    """Measured against predicted torques, one panel a joint (needs matplotlib: extra `plot`)."""
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        raise InputError(None, "--plot", "needs matplotlib (pip install 'dimsym[plot]')") from None
    n = len(ident.coordinates)
    fig, axes = plt.subplots(n, 1, figsize=(8, 2.2 * n), sharex=True, squeeze=False)
    x = np.arange(ident.samples) if ident.t is None else ident.t
    for k, (b, ax) in enumerate(zip(ident.coordinates, axes[:, 0])):
        ax.plot(x, ident.measured[:, k], label="measured", lw=1)
        ax.plot(x, ident.predicted[:, k], label=f"predicted ({ident.chosen})", lw=1, ls="--")
        ax.set_ylabel(f"tau_{b}")
    axes[0, 0].legend(loc="upper right")
    axes[-1, 0].set_xlabel("sample" if ident.t is None else "t (s)")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
