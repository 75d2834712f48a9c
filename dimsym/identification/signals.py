"""Signal processing of measured logs before identification: resampling, filtering, derivatives
and the decimation of the stacked rows.

Order (`Processing`, one frozen set of options):
1. Non-uniform time stamps (steps further than EVEN_STEPS from the median step) are resampled
   onto a uniform grid of as many samples over the same span by a cubic spline through each
   signal (`scipy.interpolate.CubicSpline`, not-a-knot ends); a gap over MAX_GAP steps is
   refused (a spline across it would invent the motion).
2. Zero-phase low-pass: a Butterworth filter of ORDER (`scipy.signal.butter`, second-order
   sections) run forward and backward (`sosfiltfilt`: no delay, the magnitude response squared)
   on the positions, the given velocities and the torques (or currents), with the cut-off
   `cutoff` in Hz (default `default_cutoff`: DEFAULT_CUTOFF Hz, at most CUTOFF_NYQUIST of the
   Nyquist frequency). The same filter on the torques and on the states keeps them in phase.
3. Missing velocities and accelerations: second-order central differences (`numpy.gradient`)
   of the filtered positions (and of the velocities for the accelerations). Then the first and
   last EDGE_PERIODS periods of the cut-off (`edge_samples`) are dropped: there the filter had no
   past or no future (the padding sosfiltfilt extends a signal with bends its acceleration: on a
   0.5 Hz trajectory at 100 Hz cut at 20 Hz, errors in qdd of 2 % of its peak within one
   period of the ends, 0.03 % after four).
4. Decimation of the stacked rows (Gautier's parallel filtering): the rows of W_b and the
   torques, sample by sample, are low-passed by one zero-phase Butterworth of ORDER at
   DECIMATION_CUTOFF of the decimated Nyquist frequency, the same filter on both sides of
   tau = W_b phi_b (so the equation still holds), then every k-th sample is kept. The default k
   (`default_decimation`) keeps the decimated Nyquist frequency at least 1/DECIMATION_CUTOFF
   times the cut-off of step 2: the signal the model sees is kept, the noise the filter of step
   2 left correlated between neighbours is thinned out, so the residuals are closer to white and
   the sigmas of the least squares closer to true.

5. With `rest_speed` v, the (decimated) samples where some joint moves slower than v are
   dropped: there sign(qd) of the Coulomb friction is the sign of the velocity's noise, and the
   torque static friction holds is anywhere within +-FC (a robot at rest at the end of its log
   made the predicted torque chatter by +-FC). Off by default.

`filter` chooses when steps 1, 2 and 4 run: "auto" (default) runs them when a velocity or an
acceleration must be derived (a log with only t, q, tau: differentiation amplifies the noise)
or a cut-off is given, and takes a log that gives qd and qdd as already processed (used as read,
whatever its time stamps; `decimate` k > 1 still decimates it); "on" always; "off" never
(derivatives then of the raw positions, `numpy.gradient` with
the actual, possibly uneven, time stamps).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..types import OptionError

EVEN_STEPS = 1e-3  # time steps within this fraction of the median step count as uniform
MAX_GAP = 10.0  # a step over this many median steps is a gap: refused where resampling is needed
ORDER = 4  # of the Butterworth filters (halved into second-order sections; doubled by filtfilt)
DEFAULT_CUTOFF = 20.0  # Hz: above the bandwidth of robot excitation trajectories (a few Hz)
CUTOFF_NYQUIST = 0.5  # the default cut-off is at most this fraction of the Nyquist frequency
EDGE_PERIODS = 4  # periods of the cut-off dropped at each end of a filtered log
DECIMATION_CUTOFF = 0.8  # the decimation filter's cut-off, a fraction of the decimated Nyquist (as Matlab's decimate)
FILTER_MODES = ("auto", "on", "off")


@dataclass(frozen=True)
class Processing:
    """How a log is processed (module doc): `filter` auto|on|off, `cutoff` Hz (None: the
    default), `order` of the Butterworth filters, `decimate` k (None: the default; 1: none)."""
    filter: str = "auto"
    cutoff: float | None = None
    order: int = ORDER
    decimate: int | None = None
    rest_speed: float | None = None

    def __post_init__(self):
        if self.filter not in FILTER_MODES:
            raise OptionError("filter", f"one of {', '.join(FILTER_MODES)}", self.filter)
        if self.cutoff is not None and not (isinstance(self.cutoff, (int, float)) and math.isfinite(self.cutoff)
                                            and self.cutoff > 0):
            raise OptionError("cutoff", "a positive number of Hz", self.cutoff)
        if not isinstance(self.order, int) or isinstance(self.order, bool) or not 1 <= self.order <= 12:
            raise OptionError("order", "an integer from 1 to 12", self.order)
        if self.decimate is not None and (not isinstance(self.decimate, int) or isinstance(self.decimate, bool)
                                          or self.decimate < 1):
            raise OptionError("decimate", "a positive integer", self.decimate)
        if self.rest_speed is not None and not (isinstance(self.rest_speed, (int, float)) and
                                                math.isfinite(self.rest_speed) and self.rest_speed >= 0):
            raise OptionError("rest speed", "a speed of at least 0", self.rest_speed)


def is_uniform(t: np.ndarray) -> bool:
    steps = np.diff(t)
    h = np.median(steps)
    return bool(np.max(np.abs(steps - h)) <= EVEN_STEPS * h)


def largest_gap(t: np.ndarray) -> tuple[int, float]:
    """(index k of the step t[k] -> t[k+1], its length in median steps) of the longest step."""
    steps = np.diff(t)
    k = int(np.argmax(steps))
    return k, float(steps[k] / np.median(steps))


def uniform_grid(t: np.ndarray) -> np.ndarray:
    """As many times as t, evenly over its span: the mean step (robust to jitter, where the
    median of jittered steps is off by a fraction of the jitter)."""
    return np.linspace(t[0], t[-1], len(t))


def resample(t: np.ndarray, columns: np.ndarray, grid: np.ndarray) -> np.ndarray:
    """The columns (one a signal, rows at times t) at the times of `grid`: cubic splines."""
    from scipy.interpolate import CubicSpline
    return CubicSpline(t, columns, axis=0)(grid)


def default_cutoff(rate: float) -> float:
    """DEFAULT_CUTOFF Hz, at most CUTOFF_NYQUIST of the Nyquist frequency rate / 2."""
    return min(DEFAULT_CUTOFF, CUTOFF_NYQUIST * rate / 2)


def lowpass(x: np.ndarray, rate: float, cutoff: float, order: int = ORDER) -> np.ndarray:
    """Zero-phase Butterworth low-pass of the columns of x (rows in time), `cutoff` Hz."""
    from scipy.signal import butter, sosfiltfilt
    sos = butter(order, cutoff, btype="low", fs=rate, output="sos")
    pad = min(3 * (2 * len(sos) + 1), len(x) - 1)
    return sosfiltfilt(sos, x, axis=0, padlen=pad)


def edge_samples(rate: float, cutoff: float) -> int:
    """Samples dropped at each end of a log filtered at `cutoff` (EDGE_PERIODS periods)."""
    return int(math.ceil(EDGE_PERIODS * rate / cutoff))


def default_decimation(rate: float, cutoff: float) -> int:
    """The largest k whose decimation filter, at DECIMATION_CUTOFF of rate / (2 k), passes cutoff."""
    return max(1, int(math.floor(DECIMATION_CUTOFF * rate / (2 * cutoff) * (1 + 1e-3))))  # 1e-3: a rate off by jitter


def decimate(rate: float, k: int, *arrays: np.ndarray, order: int = ORDER) -> list[np.ndarray]:
    """Every k-th sample (axis 0) of each array after the same zero-phase low-pass at
    DECIMATION_CUTOFF of the decimated Nyquist frequency (Gautier's parallel filtering)."""
    if k <= 1:
        return list(arrays)
    cutoff = DECIMATION_CUTOFF * rate / (2 * k)
    out = []
    for a in arrays:
        flat = a.reshape(len(a), -1)
        out.append(lowpass(flat, rate, cutoff, order).reshape(a.shape)[::k])
    return out


def moving(qd: np.ndarray, rest_speed: float) -> np.ndarray:
    """The samples where every joint moves at least rest_speed (rad/s or m/s)."""
    return np.all(np.abs(qd) >= rest_speed, axis=1)


def derivative(x: np.ndarray, t: np.ndarray) -> np.ndarray:
    """d/dt of the columns of x by second-order central differences (one-sided at the ends)."""
    return np.gradient(x, t, axis=0)


def describe(p: Applied) -> str | None:
    """One line for the reports of what was done to a log."""
    parts = []
    if p.resampled:
        parts.append(f"resampled onto a uniform grid of {1 / p.rate:.6g} s (cubic splines)")
    if p.cutoff is not None:
        parts.append(f"zero-phase Butterworth low-pass of order {p.order} at {p.cutoff:.6g} Hz (sosfiltfilt)")
    if p.derived:
        parts.append("derivatives by central differences (numpy.gradient)")
    if p.trimmed:
        parts.append(f"{p.trimmed} samples dropped at each end (filter edges)")
    if p.rest_speed:
        parts.append(f"samples where a joint moves slower than {p.rest_speed:g} dropped")
    if p.decimation > 1:
        parts.append(f"rows decimated by {p.decimation} after a zero-phase low-pass at "
                     f"{DECIMATION_CUTOFF * p.rate / (2 * p.decimation):.6g} Hz (parallel filtering)")
    return "; ".join(parts) if parts else None


@dataclass(frozen=True)
class Applied:
    """What processing did to one log (for the reports)."""
    rate: float | None = None  # Hz, of the uniform samples (None: not uniform, or no t)
    resampled: bool = False
    cutoff: float | None = None  # Hz, None: not filtered
    order: int = ORDER
    decimation: int = 1
    derived: bool = False
    trimmed: int = 0  # samples dropped at each end
    rest_speed: float | None = None  # samples with a joint slower than this are dropped (after decimation)

    def to_dict(self) -> dict:
        return {"sample_rate_hz": self.rate, "resampled": self.resampled, "cutoff_hz": self.cutoff,
                "butterworth_order": self.order if self.cutoff is not None else None,
                "edge_samples_dropped": self.trimmed, "rest_speed": self.rest_speed,
                "decimation": self.decimation, "description": describe(self)}
