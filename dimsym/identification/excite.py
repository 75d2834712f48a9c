"""Excitation design: joint trajectories whose stacked base regressor is well conditioned.

Trajectory (Swevers, Ganseman, Tukel, De Schutter & Van Brussel 1997): per actuated joint i,
a finite Fourier series of L harmonics of the base pulsation w = 2 pi f,
    q_i(t) = q0_i + sum_l a_il/(w l) sin(w l t) - b_il/(w l) cos(w l t),
so qd_i = sum_l a_il cos(w l t) + b_il sin(w l t), qdd_i = w l (b_il cos - a_il sin).
Rest at both ends: qd and qdd are linear in (a, b), so qd_i = qdd_i = 0 at t = 0 and t = T
are four linear equations on each joint's 2L coefficients (two when T is a whole number of
periods, where the end repeats the start). The coefficients are written c_i = N z_i with N
a basis of their null space: every z gives a trajectory at rest at both ends, exactly, and the
optimiser's variables (q0_i, z_i) are free of equality constraints.

Criterion over a grid of `grid` times (rows of W_b stacked over them): `cond`, the 2-norm
condition number of W_b (minimised as its logarithm), or `logdet`, D-optimality (maximise
log det W_b^T W_b, which no column scaling changes but by a constant). Both are functions of
the singular triplets, d sigma = u^T dW v, and W_b's derivatives along the trajectory come
from those of each sample's W_b in q, qd (central differences) and qdd (exact: W_b is affine
in qdd), chained through the Fourier basis: 5n + 1 regressor evaluations a grid time per
gradient instead of one trajectory per variable.

Limits (limits.py): position, velocity and acceleration, linear in (q0, z), as inequality
constraints at 4 * grid + 1 times; then every CSV sample is checked, and a joint whose
samples would pass a limit between those times has its motion about q0 scaled down by the
factor that brings it inside (which keeps the rest at both ends). The condition numbers
reported are `np.linalg.cond` of the unscaled W_b stacked over every CSV row, computed from
the values as written.

Optimiser: scipy.optimize.minimize, SLSQP by default (trust-constr on request); measured in
docs/excitation.md. Start: a seeded random z, each joint scaled to its tightest limit, q0 at
the middle of its position range.
"""
from __future__ import annotations

import json
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .. import linalg
from ..errors import InputError, LoopsUnreachable, MechanismError
from ..types import OptionError
from .limits import JointLimits

if TYPE_CHECKING:
    from ..numeric.regressor import BaseRegressor
    from ..types import Result

CRITERIA = ("cond", "logdet")
COMMAND_LINE = ("harmonics", "base_frequency", "duration", "sample_rate", "criterion", "grid", "iterations", "seed",
                "optimizer", "position_limit", "velocity_limit", "acceleration_limit")  # the options' flags
OPTIMIZERS = ("slsqp", "trust-constr")
STEP = 1e-6  # of the central differences of W_b in q and qd
CHUNK_STATES = 4000  # states whose W_b a gradient holds at once
MAX_SAMPLES = 200_000  # rows of the CSV (dimsym identify reads at most as many)
MAX_GRID = 10_000  # times of the criterion's grid (the default is 100; the limits are imposed at 4 grid + 1)
REST_TOL = 1e-9  # rank tolerance of the rest equations, relative
FEASIBLE = 1e-6  # an iterate passing a limit by more (relative) is not kept as the best
FLOOR = 1e-14  # singular values below this fraction of the largest count as this


@dataclass(frozen=True)
class ExciteOptions:
    """How `design` works; every value is checked here (OptionError naming the option).

    harmonics: L, harmonics of the Fourier series (>= 2: rest at both ends takes two
    combinations a joint); base_frequency: f in Hz; duration: T in s (None: one period 1/f);
    sample_rate: of the CSV, Hz (rows at t = k T / K, K = round(T * rate)); criterion: cond
    or logdet; grid: times whose rows the criterion stacks (the limits are imposed at
    4 grid + 1); iterations: of the optimiser at most; seed: of the random start; optimizer:
    slsqp or trust-constr; position_limit, velocity_limit, acceleration_limit: for joints
    whose file gives none (None: limits.DEFAULTS)."""
    harmonics: int = 5
    base_frequency: float = 0.1
    duration: float | None = None
    sample_rate: float = 100.0
    criterion: str = "cond"
    grid: int = 100
    iterations: int = 100
    seed: int = 0
    optimizer: str = "slsqp"
    position_limit: float | None = None
    velocity_limit: float | None = None
    acceleration_limit: float | None = None

    def __post_init__(self):
        for name, low in (("harmonics", 2), ("grid", 10), ("iterations", 0), ("seed", 0)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < low:
                raise OptionError(name, f"a whole number >= {low}", value)
        if self.harmonics > 50:
            raise OptionError("harmonics", "at most 50", self.harmonics)
        if self.grid > MAX_GRID:  # 10^8 ran out of memory after 12 s
            raise OptionError("grid", f"at most {MAX_GRID}", self.grid)
        for name in ("base_frequency", "sample_rate", "duration", "position_limit", "velocity_limit",
                     "acceleration_limit"):
            value = getattr(self, name)
            if value is not None and not (isinstance(value, (int, float)) and not isinstance(value, bool)
                                          and 0 < value < 1e6):
                raise OptionError(name, "a number > 0 and < 1e6", value)
        if self.criterion not in CRITERIA:
            raise OptionError("criterion", f"one of {', '.join(CRITERIA)}", self.criterion)
        if self.optimizer not in OPTIMIZERS:
            raise OptionError("optimizer", f"one of {', '.join(OPTIMIZERS)}", self.optimizer)
        if self.samples > MAX_SAMPLES:
            raise OptionError("sample_rate", f"at most {MAX_SAMPLES} samples over the duration", self.samples)

    @property
    def period(self) -> float:
        return self.duration if self.duration is not None else 1.0 / self.base_frequency

    @property
    def samples(self) -> int:
        """Rows of the CSV, t = 0 and t = T included."""
        return max(round(self.period * self.sample_rate), 2) + 1

    def given_limits(self) -> dict[str, float | None]:
        return {"position": self.position_limit, "velocity": self.velocity_limit,
                "acceleration": self.acceleration_limit}


# ---------------------------------------------------------------- the Fourier basis
class FourierBasis:
    """Position, velocity and acceleration of the series as matrices (times x 2L) acting on a
    joint's coefficients c = (a_1..a_L, b_1..b_L), and the null space of the rest equations."""

    def __init__(self, harmonics: int, base_frequency: float, duration: float):
        self.pulsations = 2 * np.pi * base_frequency * np.arange(1, harmonics + 1)
        self.duration = duration
        rest = np.vstack([m(np.array([0.0, duration])) for m in (self.velocity, self.acceleration)])
        _, s, Vt = np.linalg.svd(rest)
        rank = linalg.rank(s, REST_TOL)
        self.null = Vt[rank:].T  # 2L x k: c = null @ z is at rest at both ends

    def position(self, t: np.ndarray) -> np.ndarray:
        wt, w = np.outer(t, self.pulsations), self.pulsations
        return np.hstack([np.sin(wt) / w, -np.cos(wt) / w])

    def velocity(self, t: np.ndarray) -> np.ndarray:
        wt = np.outer(t, self.pulsations)
        return np.hstack([np.cos(wt), np.sin(wt)])

    def acceleration(self, t: np.ndarray) -> np.ndarray:
        wt, w = np.outer(t, self.pulsations), self.pulsations
        return np.hstack([-w * np.sin(wt), w * np.cos(wt)])

    def reduced(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The three matrices on z (times x k)."""
        return tuple(m(t) @ self.null for m in (self.position, self.velocity, self.acceleration))


@dataclass
class Trajectory:
    """The variables x = (q0 of the n joints, then z of each joint) and their trajectory."""
    q0: np.ndarray  # n
    z: np.ndarray  # k x n

    @staticmethod
    def of(x: np.ndarray, n: int) -> Trajectory:
        return Trajectory(x[:n], x[n:].reshape(n, -1).T)

    def vector(self) -> np.ndarray:
        return np.concatenate([self.q0, self.z.T.ravel()])

    def states(self, B: tuple[np.ndarray, np.ndarray, np.ndarray]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return self.q0 + B[0] @ self.z, B[1] @ self.z, B[2] @ self.z


# ---------------------------------------------------------------- W_b along a trajectory
class Stacker:
    """W_b (N, n, n_base) at N states of the actuated coordinates, fast for open chains on a
    fixed base without couplings (BaseRegressor.trees), through BaseRegressor otherwise."""

    def __init__(self, regressor: BaseRegressor):
        self.regressor = regressor
        mech = regressor.mechanism
        self.plain = not (mech.closures or mech.couplings or mech.floating)
        self.rows = [regressor.model.v_index(c) for c in regressor.coordinates]

    def __call__(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        if not self.plain:
            return self.regressor(q, qd, qdd)
        nv = self.regressor.model.pin_model.nv
        full = [np.zeros((len(q), nv)) for _ in range(3)]
        for x, given in zip(full, (q, qd, qdd), strict=True):
            x[:, self.rows] = given
        return self.regressor.trees(*full)[:, self.rows]

    def derivatives(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, W0: np.ndarray) -> np.ndarray:
        """The derivatives of W_b (W0 at the N states) in q, qd and qdd of each joint:
        (3, N, n_joint, n, nb), central differences in q and qd, exact in qdd (affine)."""
        N, n = q.shape
        steps = np.concatenate([STEP * np.eye(n), -STEP * np.eye(n)])
        shifted = []
        for kind, step in ((0, steps), (1, steps), (2, np.eye(n))):
            states = [np.repeat(x[:, None], len(step), axis=1) for x in (q, qd, qdd)]
            states[kind] += step
            W = self(*(x.reshape(-1, n) for x in states)).reshape(N, len(step), *W0.shape[1:])
            shifted.append((W[:, :n] - W[:, n:]) / (2 * STEP) if kind < 2 else W - W0[:, None])
        return np.stack(shifted)


# ---------------------------------------------------------------- the criterion
def criterion_value(W: np.ndarray, criterion: str) -> tuple[float, np.ndarray]:
    """The value to minimise and its gradient in W (same shape): log cond, or -log det(W^T W)
    divided by the number of columns (the scale of log cond)."""
    U, s, Vt = np.linalg.svd(W, full_matrices=False)
    if s[-1] <= s[0] * FLOOR:  # a direction unexcited: a large finite value (an optimiser's step can land here)
        s = np.maximum(s, s[0] * FLOOR)
    if criterion == "cond":
        grad = np.outer(U[:, 0], Vt[0]) / s[0] - np.outer(U[:, -1], Vt[-1]) / s[-1]
        return float(np.log(s[0] / s[-1])), grad
    m = len(s)
    return float(-2 * np.sum(np.log(s)) / m), -2 * (U / s) @ Vt / m


class Objective:
    """The criterion of a trajectory and its gradient in x, cached at the last x (the
    optimiser asks value and gradient at one point in turn)."""

    def __init__(self, stacker: Stacker, basis: tuple[np.ndarray, ...], n: int, criterion: str):
        self.stacker, self.basis, self.n, self.criterion = stacker, basis, n, criterion
        self.evaluations, self._cache = 0, {}

    def value(self, x: np.ndarray) -> float:
        key = x.tobytes()
        if key not in self._cache:
            W = self.stacker(*Trajectory.of(x, self.n).states(self.basis))
            self._cache = {key: criterion_value(W.reshape(-1, W.shape[-1]), self.criterion)[0]}
            self.evaluations += 1
        return self._cache[key]

    def gradient(self, x: np.ndarray) -> np.ndarray:
        """d criterion / dx: the criterion's gradient G in W_b contracted with each sample's
        derivatives (a chunk of times at a time, to bound the memory), chained through the basis."""
        q, qd, qdd = Trajectory.of(x, self.n).states(self.basis)
        W0 = self.stacker(q, qd, qdd)
        f, G = criterion_value(W0.reshape(-1, W0.shape[-1]), self.criterion)
        G = G.reshape(W0.shape)
        g = np.zeros((3,) + q.shape)  # in q, qd, qdd: times x joints
        chunk = max(1, CHUNK_STATES // (5 * self.n))
        for start in range(0, len(q), chunk):
            part = slice(start, start + chunk)
            dW = self.stacker.derivatives(q[part], qd[part], qdd[part], W0[part])
            g[:, part] = np.einsum("trc,ktjrc->ktj", G[part], dW)
        z = sum(B.T @ gk for B, gk in zip(self.basis, g, strict=True))  # k x n
        self._cache = {x.tobytes(): f}
        return Trajectory(g[0].sum(axis=0), z).vector()


# ---------------------------------------------------------------- limits as constraints
def limit_constraints(basis: tuple[np.ndarray, ...], limits: list[JointLimits]) -> tuple[np.ndarray, np.ndarray]:
    """A, b with A x <= b for every limit of every joint at the basis' times."""
    Bq, Bv, Ba = basis
    n, k = len(limits), Bq.shape[1]
    rows, bounds = [], []
    for j, lim in enumerate(limits):
        for B, low, high, on_q0 in ((Bq, lim.lower, lim.upper, 1.0), (Bv, -lim.velocity, lim.velocity, 0.0),
                                    (Ba, -lim.acceleration, lim.acceleration, 0.0)):
            block = np.zeros((len(B), n + n * k))
            block[:, j] = on_q0
            block[:, n + j * k:n + (j + 1) * k] = B
            rows += [block, -block]
            bounds += [np.full(len(B), high), np.full(len(B), -low)]
    return np.vstack(rows), np.concatenate(bounds)


def fitted(traj: Trajectory, basis: tuple[np.ndarray, ...], limits: list[JointLimits]) -> tuple[Trajectory, np.ndarray]:
    """The trajectory with each joint's motion about q0 scaled down just enough to respect
    its limits at the basis' times (factor 1 where it does), and the factors."""
    q0 = np.array([min(max(q, lim.lower), lim.upper) for q, lim in zip(traj.q0, limits, strict=True)])
    p, v, a = (B @ traj.z for B in basis)
    factors = np.ones(len(limits))
    for j, lim in enumerate(limits):
        candidates = [(lim.velocity, np.max(np.abs(v[:, j]))), (lim.acceleration, np.max(np.abs(a[:, j]))),
                      (lim.upper - q0[j], np.max(p[:, j])), (q0[j] - lim.lower, -np.min(p[:, j]))]
        allowed = [room / reach for room, reach in candidates if reach > 0]  # a joint at rest needs no factor
        factors[j] = min(1.0, (1 - 1e-12) * min(allowed, default=1.0))
    return Trajectory(q0, traj.z * factors), factors


# ---------------------------------------------------------------- the design
@dataclass
class Excitation:
    """A designed trajectory: its samples (the CSV), coefficients and what the design measured."""
    coordinates: tuple[str, ...]
    options: ExciteOptions
    limits: dict[str, JointLimits]
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    q0: np.ndarray
    a: np.ndarray  # n x L
    b: np.ndarray  # n x L
    initial_condition_number: float
    condition_number: float
    initial_log_det: float
    log_det: float
    n_base: int
    optimizer: dict = field(default_factory=dict)


def _csv_values(x: np.ndarray) -> np.ndarray:
    """The samples as the CSV holds them (repr round-trips a float: the same numbers)."""
    return np.vectorize(lambda v: float(repr(float(v))))(x)


def _measures(regressor: BaseRegressor, q, qd, qdd) -> tuple[float, float]:
    """cond and log det(W^T W) of W_b stacked over the samples, by dimsym's base regressor."""
    W = regressor(q, qd, qdd)
    W = W.reshape(-1, W.shape[-1])
    sign, logdet = np.linalg.slogdet(W.T @ W)
    return float(np.linalg.cond(W)), float(logdet) if sign > 0 else -math.inf


def _check_mechanism_name(mech) -> None:
    """A floating base is refused: its motion is not the design's to choose; so is a spherical
    joint: the design's Fourier series are of one joint angle each."""
    if mech.floating:
        raise MechanismError(f"{mech.name}: excitation design moves the actuated joints of a fixed base; a floating "
                             "base's motion follows from the dynamics and its contacts, which dimsym does not model "
                             "(design the joints' trajectory on the fixed-base mechanism: base: fixed)")
    if mech.spherical:
        raise MechanismError(f"{mech.name}: excitation design moves one-variable joints (a Fourier series per joint "
                             f"angle); {', '.join(mech.spherical)} {'turns' if len(mech.spherical) == 1 else 'turn'} "
                             "on a spherical joint, whose orientation it cannot design yet (write it as three "
                             "revolute rows about x, y, z at one point to design the three angles)")


def _check_mechanism(result: Result) -> None:
    mech = result.mechanism
    _check_mechanism_name(mech)
    if not result.base_parameters:
        raise MechanismError(f"{mech.name}: no base parameter to excite")


def design(result: Result, limits: dict[str, JointLimits], options: ExciteOptions = ExciteOptions(),
           progress: Callable | None = None) -> Excitation:
    """The optimised excitation trajectory of `result`'s actuated coordinates (module doc)."""
    from ..numeric.regressor import base_regressor
    _check_mechanism(result)
    regressor = base_regressor(result)
    coordinates, T = regressor.coordinates, options.period
    order = [limits[c] for c in coordinates]
    series = FourierBasis(options.harmonics, options.base_frequency, T)
    if series.null.shape[1] == 0:
        raise InputError(None, "--harmonics", "too few harmonics to start and end at rest over this duration")
    times = {name: np.linspace(0, T, count) for name, count in
             (("grid", options.grid), ("limits", 4 * options.grid + 1), ("csv", options.samples))}
    basis = {name: series.reduced(t) for name, t in times.items()}
    start = _start((basis["limits"], basis["csv"]), order, series.null.shape[1], options.seed)
    objective = Objective(Stacker(regressor), basis["grid"], len(coordinates), options.criterion)
    _check_excited(objective.stacker, start, basis["grid"])
    t0 = time.perf_counter()
    x, info = _optimise(objective, start, limit_constraints(basis["limits"], order), options, progress)
    info["seconds"] = time.perf_counter() - t0
    final, factors = fitted(Trajectory.of(x, len(coordinates)), basis["csv"], order)
    info["limit_scaling"] = dict(zip(coordinates, map(float, factors), strict=True))
    initial = _measures(regressor, *(_csv_values(s) for s in start.states(basis["csv"])))
    samples = [_csv_values(s) for s in final.states(basis["csv"])]
    measured = _measures(regressor, *samples)
    coefficients = series.null @ final.z  # 2L x n
    L = options.harmonics
    return Excitation(coordinates, options, dict(limits), _csv_values(times["csv"]), *samples, final.q0,
                      coefficients[:L].T, coefficients[L:].T, initial[0], measured[0], initial[1], measured[1],
                      regressor.n_base, info)


def _check_excited(stacker: Stacker, start: Trajectory, basis: tuple[np.ndarray, ...]) -> None:
    """InputError where the random start leaves base parameters unexcited on the grid."""
    W = stacker(*start.states(basis))
    W = W.reshape(-1, W.shape[-1])
    rank = linalg.rank(np.linalg.svd(W, compute_uv=False))
    if rank < W.shape[1]:
        raise InputError(None, "--grid/--harmonics", f"the starting trajectory excites {rank} of the {W.shape[1]} "
                                                     f"base parameters over the grid ({W.shape[0]} rows of W_b): "
                                                     "expected more grid times or harmonics")


def _start(bases: tuple[tuple[np.ndarray, ...], ...], limits: list[JointLimits], k: int, seed: int) -> Trajectory:
    """A seeded random trajectory, each joint scaled to its tightest limit at the times of
    every basis (the constraints' and the CSV's), q0 mid-range."""
    rng = np.random.default_rng(seed)
    q0 = np.array([(lim.lower + lim.upper) / 2 for lim in limits])
    start = Trajectory(q0, rng.standard_normal((k, len(limits))))
    for basis in bases:
        start = fitted(start, basis, limits)[0]
    return start


def _optimise(objective: Objective, start: Trajectory, constraints: tuple[np.ndarray, np.ndarray],
              options: ExciteOptions, progress: Callable | None) -> tuple[np.ndarray, dict]:
    """scipy.optimize.minimize from `start` under A x <= b; the best feasible x seen is kept."""
    from scipy.optimize import LinearConstraint, minimize
    A, b = constraints
    x0 = start.vector()
    best = {"x": x0, "f": objective.value(x0), "iterations": 0}

    def keep(xk):
        f = objective.value(xk)
        if f < best["f"] and np.all(A @ xk <= b + FEASIBLE * (1 + np.abs(b))):  # fitted() scales what is left
            best.update(x=np.array(xk), f=f)

    def step(xk, *_):
        best["iterations"] += 1
        keep(xk)
        if progress is not None:
            shown = _shown(best["f"], options)
            progress("optimise", best["iterations"], options.iterations, f"{options.criterion} {shown} on the grid")

    if options.optimizer == "slsqp":
        constraint = {"type": "ineq", "fun": lambda x: b - A @ x, "jac": lambda x: -A}
        out = minimize(objective.value, x0, jac=objective.gradient, method="SLSQP", constraints=[constraint],
                       callback=step, options={"maxiter": options.iterations, "ftol": 1e-6})
    else:
        out = minimize(objective.value, x0, jac=objective.gradient, method="trust-constr",
                       constraints=[LinearConstraint(A, -np.inf, b)], callback=step,
                       options={"maxiter": options.iterations})
    keep(out.x)
    return best["x"], {"method": options.optimizer, "iterations": best["iterations"],
                       "evaluations": objective.evaluations, "message": str(out.message)}


def _shown(f: float, options: ExciteOptions) -> str:
    return f"{math.exp(f):.4g}" if options.criterion == "cond" else f"{f:.4g}"


def excite(path, mech, options: ExciteOptions = ExciteOptions(), progress: Callable | None = None) -> Excitation:
    """`dimsym excite`: the limits read from the file at `path` (or given, or the defaults),
    the base set of `mech` by `analyze` with default options (the set `dimsym identify`
    uses), then the design."""
    from ..pipeline import analyze
    from .limits import joint_limits
    _check_mechanism_name(mech)  # before the limits and the analysis
    limits = joint_limits(path, mech, options.given_limits())
    result = analyze(mech, progress=progress)
    return design(result, limits, options, progress)


def command(args, load: Callable, progress_context: Callable) -> int:
    """`dimsym excite` (cli.py parses): outputs checked, the case loaded, the design, the files."""
    from ..io.files import check_folder, check_output, write_output
    case, csv_path = Path(args.case), Path(args.output)
    if args.json and Path(args.json).resolve() == csv_path.resolve():
        raise InputError(None, "-o/--json", "expected a different file for each output")
    if csv_path.resolve() == case.resolve():
        raise InputError(str(csv_path), None, "is the input file; expected another name for the trajectory")
    if csv_path.exists() and not args.force:
        raise InputError(str(csv_path), None, "exists; not overwriting it (give --force to replace it)")
    check_folder(csv_path.parent, args.output)
    if args.json:
        check_output(Path(args.json), protected=(case, csv_path))
    try:
        options = ExciteOptions(**{k: getattr(args, k) for k in COMMAND_LINE})
    except OptionError as exc:
        raise InputError(None, "--" + exc.option.replace("_", "-"), str(exc)) from None
    mech = load()
    with progress_context(args, case.name) as progress:
        try:
            ex = excite(case, mech, options, progress)
        except LoopsUnreachable as exc:  # its advice is a log's (samples in time order), not the design's
            raise InputError(str(case), "--position-limit", "the trajectory moves the actuated joints farther than "
                             "the loops reach; expected limits in the file (limits:) or a smaller --position-limit "
                             f"(dimsym: the loops cannot be followed to the actuated position {exc.position})"
                             ) from None
    write_csv(csv_path, ex)
    if args.json:
        write_output(Path(args.json), json.dumps(to_dict(ex, mech.name), indent=1) + "\n", (case, csv_path))
    print(to_text(ex, mech.name))
    return 0


# ---------------------------------------------------------------- output
def write_csv(path: Path, ex: Excitation) -> None:
    """The CSV written atomically (a killed run leaves the old file or the new)."""
    from ..io.files import atomic_write
    try:
        atomic_write(path, csv_text(ex))
    except OSError as exc:
        raise InputError(str(path), None, f"cannot write the trajectory ({exc.strerror or exc})") from None


def csv_text(ex: Excitation) -> str:
    """t, then q_, qd_, qdd_ of each actuated body (the columns `dimsym identify` reads, but tau_)."""
    header = ["t"] + [f"{s}_{c}" for c in ex.coordinates for s in ("q", "qd", "qdd")]
    columns = [ex.t] + [x[:, j] for j in range(len(ex.coordinates)) for x in (ex.q, ex.qd, ex.qdd)]
    lines = [",".join(header)] + [",".join(repr(float(v)) for v in row) for row in np.column_stack(columns)]
    return "\n".join(lines) + "\n"


def to_dict(ex: Excitation, mechanism_name: str) -> dict:
    """The JSON of `dimsym excite` (docs/excitation.md)."""
    from ..version import __version__
    o = ex.options
    return {
        "generator": f"dimsym {__version__}",
        "mechanism": mechanism_name,
        "trajectory": {"harmonics": o.harmonics, "base_frequency": o.base_frequency, "duration": o.period,
                       "sample_rate": o.sample_rate, "samples": len(ex.t),
                       "formula": "q(t) = q0 + sum_l a_l/(w l) sin(w l t) - b_l/(w l) cos(w l t), w = 2 pi f"},
        "coefficients": {c: {"q0": float(ex.q0[j]), "a": ex.a[j].tolist(), "b": ex.b[j].tolist()}
                         for j, c in enumerate(ex.coordinates)},
        "criterion": o.criterion,
        "initial_condition_number": ex.initial_condition_number,
        "condition_number": ex.condition_number,
        "initial_log_det": ex.initial_log_det,
        "log_det": ex.log_det,
        "n_base": ex.n_base,
        "limits": {c: ex.limits[c].to_dict() for c in ex.coordinates},
        "optimizer": {**ex.optimizer, "grid": o.grid, "limit_times": 4 * o.grid + 1, "seed": o.seed,
                      "max_iterations": o.iterations},
    }


def to_text(ex: Excitation, mechanism_name: str) -> str:
    info = ex.optimizer
    return (f"{mechanism_name}: {len(ex.t)} samples over {ex.options.period:g} s, {ex.options.harmonics} harmonics "
            f"of {ex.options.base_frequency:g} Hz; condition number of W_b {ex.initial_condition_number:.4g} -> "
            f"{ex.condition_number:.4g} ({info['method']}, {info['iterations']} iterations, "
            f"{info['seconds']:.1f} s)")
