"""From a data file as read (logs.Log) to the trajectory identified (logs.Trajectory):
resampling, filtering and derivatives as dimsym.identification.signals says, the hold-out split, and the
stacked rows of W_b and tau the least squares take (`stacked_rows`: decimated, at rest dropped).

A hold-out fraction F keeps the last part in time for validation: the samples from
t0 + (1 - F)(t_end - t0) on (from sample ceil((1 - F) N) without a t column). The two parts are
then processed apart, each as a log of its own, so that no filter carries the validation samples
into the fit.
"""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from ..errors import InputError
from . import signals
from .logs import BASE_COLUMNS, CURRENT, SPHERICAL_COLUMNS, Log, Trajectory, spherical_columns, unit_quaternions
from .signals import Applied, Processing

MIN_PART = 3  # samples in each part of a hold-out split


def holdout(log: Log, fraction: float) -> tuple[Log, Log]:
    """(fit, validation): the last `fraction` of the log in time for validation (module doc)."""
    if not (isinstance(fraction, (int, float)) and 0 < fraction < 1):
        raise InputError(None, "--holdout", f"expected a fraction between 0 and 1, got {fraction!r}")
    t, n = log.t, len(log)
    if t is not None:
        split = int(np.searchsorted(t, t[0] + (1 - fraction) * (t[-1] - t[0])))
    else:
        split = int(math.ceil((1 - fraction) * n))
    if split < MIN_PART or n - split < MIN_PART:
        raise InputError(log.source, "--holdout", f"{fraction:g} leaves {split} samples to fit and {n - split} to "
                                                  f"validate; expected at least {MIN_PART} in each")
    return log.rows(0, split), log.rows(split, n)


def _signal_names(log: Log) -> list[str]:
    """The columns that are signals (all but t), in the order of the header."""
    return [c for c in log.header if c != "t"]


def _missing(log: Log) -> list[str]:
    """The qd_/qdd_ columns to derive from q_ (a spherical joint's are all given)."""
    return [f"{s}_{b}" for b in log.coordinates if b not in log.spherical for s in ("qd", "qdd")
            if f"{s}_{b}" not in log.columns]


def _uniform(log: Log, signal_names: list[str]) -> tuple[np.ndarray, dict[str, np.ndarray], bool]:
    """(t, columns, resampled): the log on a uniform grid, resampled if its stamps are uneven."""
    t = log.t
    if signals.is_uniform(t):
        return t, {c: log.columns[c] for c in signal_names}, False
    k, gap = signals.largest_gap(t)
    if gap > signals.MAX_GAP:
        raise InputError(log.source, "column t", f"a gap of {gap:.3g} median steps after this sample; expected "
                                                 f"steps of at most {signals.MAX_GAP:g} median steps to resample "
                                                 "onto a uniform grid (split the log there)",
                         line=log.first_line + k)
    grid = signals.uniform_grid(t)
    stacked = signals.resample(t, np.column_stack([log.columns[c] for c in signal_names]), grid)
    return grid, {c: stacked[:, j] for j, c in enumerate(signal_names)}, True


def prepare(log: Log, processing: Processing | None = None) -> Trajectory:
    """The trajectory of a log: resampled, filtered and derived as `processing` says (dimsym.identification.signals)."""
    processing = Processing() if processing is None else processing
    missing = _missing(log)
    filtering = processing.filter == "on" or (processing.filter == "auto" and (bool(missing) or
                                                                              processing.cutoff is not None))
    t, columns, applied = log.t, dict(log.columns), Applied()
    if filtering or (processing.decimate or 1) > 1:
        if t is None:
            raise InputError(log.source, "column t", "missing; filtering and decimation need the time stamps")
        names = _signal_names(log)
        t, uniform, resampled = _uniform(log, names)
        columns.update(uniform)
        rate = 1.0 / float(np.median(np.diff(t)))
        cutoff = None
        if filtering:
            cutoff = signals.default_cutoff(rate) if processing.cutoff is None else float(processing.cutoff)
            if cutoff >= rate / 2:
                raise InputError(log.source, "--cutoff", f"{cutoff:g} Hz; expected below the Nyquist frequency "
                                                         f"{rate / 2:g} Hz of the samples")
            trim = signals.edge_samples(rate, cutoff)
            if len(t) < 2 * trim + MIN_PART:
                raise InputError(log.source, None, f"{len(t)} samples; expected at least {2 * trim + MIN_PART} to "
                                                   f"filter at {cutoff:g} Hz ({trim} are dropped at each end)")
            filtered = signals.lowpass(np.column_stack([columns[c] for c in names]), rate, cutoff, processing.order)
            columns.update({c: filtered[:, j] for j, c in enumerate(names)})
        decimation = processing.decimate or (signals.default_decimation(rate, cutoff) if filtering else 1)
        applied = Applied(rate, resampled, cutoff, processing.order, decimation, bool(missing),
                          trim if filtering else 0)
    elif missing:
        applied = Applied(derived=True)
    if processing.rest_speed:
        applied = replace(applied, rest_speed=float(processing.rest_speed))
    return _trajectory(log, t, columns, missing, applied)


def _trajectory(log: Log, t, columns: dict[str, np.ndarray], missing: list[str], applied: Applied) -> Trajectory:
    """The Trajectory of processed columns, deriving the missing qd/qdd by central differences."""
    signal_arrays = {s: [] for s in ("q", "qd", "qdd", "tau")}
    current = []
    equation = 6 if log.floating else 0  # the next column of tau
    for b in log.coordinates:
        if b in log.spherical:
            q = unit_quaternions(log.source, np.column_stack([columns[c] for c in spherical_columns(b, "q")]), b,
                                 log.first_line)
            qd, qdd = (np.column_stack([columns[c] for c in spherical_columns(b, s)]) for s in ("qd", "qdd"))
            moments = [f"{b}_{c}" for c in SPHERICAL_COLUMNS["tau"]]
        else:
            q = columns[f"q_{b}"][:, None]
            qd = columns[f"qd_{b}"][:, None] if f"qd_{b}" in columns else signals.derivative(q[:, 0], t)[:, None]
            qdd = columns[f"qdd_{b}"][:, None] if f"qdd_{b}" in columns else signals.derivative(qd[:, 0], t)[:, None]
            moments = [b]
        taus = []
        for e in moments:
            taus.append(columns[f"tau_{e}"] if f"tau_{e}" in columns else columns[f"{CURRENT}_{e}"])
            if f"tau_{e}" not in columns:
                current.append(equation)
            equation += 1
        for s, x in (("q", q), ("qd", qd), ("qdd", qdd), ("tau", np.column_stack(taus))):
            signal_arrays[s].append(x)
    n = len(t) if t is not None else len(log)
    arrays = {s: np.hstack(v) if v else np.zeros((n, 0)) for s, v in signal_arrays.items()}
    if log.floating:
        for s, components in BASE_COLUMNS.items():
            arrays[s] = np.hstack([np.column_stack([columns[f"{s}_base_{c}"] for c in components]), arrays[s]])
        arrays["q"][:, 3:7] = unit_quaternions(log.source, arrays["q"][:, 3:7], "base", log.first_line)
    keep = slice(applied.trimmed, n - applied.trimmed)
    arrays = {s: a[keep] for s, a in arrays.items()}
    return Trajectory(log.coordinates, arrays["q"], arrays["qd"], arrays["qdd"], arrays["tau"],
                      None if t is None else t[keep], tuple(missing), log.floating, tuple(current),
                      applied if applied != Applied() else None, log.spherical)


def stacked_rows(Wb, data: Trajectory, source: str | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """(blocks (N, n_eq, n_base), y (N, n_eq), t (N,) or None) of a trajectory: W_b at every
    sample and the measured column (torque or current), decimated as data.applied says, less
    the samples at rest (dimsym.identification.signals). An InputError naming `source` where
    they are not finite: finite cells can be too large for the dynamics (qd = 1e200)."""
    with np.errstate(over="ignore", invalid="ignore"):  # a value too large for the dynamics: inf or NaN, said below
        blocks, y = Wb(data.q, data.qd, data.qdd), np.array(data.tau, dtype=float)
        applied, t, qd = data.applied, data.t, data.qd
        if applied is not None and applied.decimation > 1:
            blocks, y = signals.decimate(applied.rate, applied.decimation, blocks, y, order=applied.order)
            t, qd = (None if t is None else t[::applied.decimation]), qd[::applied.decimation]
        if applied is not None and applied.rest_speed:
            moving = signals.moving(qd[:, 6:] if data.floating else qd, applied.rest_speed)
            blocks, y, t = blocks[moving], y[moving], (None if t is None else t[moving])
        finite = np.isfinite(blocks).all(axis=(1, 2)) & np.isfinite(y).all(axis=1)
    if not finite.all():
        k = int(np.argmin(finite))
        at = f"t = {t[k]:g} s" if t is not None else f"sample {k + 1} (of those used)"
        raise InputError(source, None, f"the base regressor or the torques are not finite at {at}: a value too large "
                                       "for the dynamics; expected q, qd, qdd in rad, rad/s, rad/s^2 (or m, m/s, "
                                       "m/s^2) and torques in N m (N)")
    return blocks, y, t
