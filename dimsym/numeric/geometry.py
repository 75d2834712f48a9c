"""The geometry of the symbolic stage: the named constants (or slot quantities) with their
nominal values, random re-draws of them, and a pool of weights recomputed at re-drawn
geometries (through a `beta_at` callable handed in: this module never calls the numeric
stages itself)."""
from __future__ import annotations

import copy
import functools
import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

import numpy as np
import sympy as sp

from ..errors import MechanismError
from ..io.mechanism import characteristic_length

MATCH_TOL = 1e-6  # relative agreement of a candidate with a re-drawn weight
POOL_BYTES = 48 * 2**20  # the weights of re-drawn geometries a large fit may hold (RedrawnWeights.affords)
UNDRAWABLE = (MechanismError, np.linalg.LinAlgError)  # a geometry where W cannot be had: draw another
COVERED_ANGLES = (0.0, math.pi / 6, math.pi / 4)  # sin, cos are rationals times the structural factors


def prefetch(beta_at: Callable[[dict], np.ndarray], geometries: Iterable[dict[str, float]]) -> None:
    """Tell `beta_at` the geometries it is about to be asked, in that order, when it can compute
    them ahead (a `prefetch` method: the pipeline's computes them on worker threads, and reads
    `geometries` only as far as it uses them: drawn lazily, they cost nothing where no thread
    computes them). A hint only: what beta_at then returns, or raises, is what it would have
    without it."""
    ahead = getattr(beta_at, "prefetch", None)
    if ahead is not None:
        ahead(geometries)


def of_columns(beta_at: Callable[[dict], np.ndarray], columns: list[int] | None) -> Callable[[dict], np.ndarray]:
    """`beta_at` solving only those columns of beta where it can (an `of_columns` method:
    SplitWeights; the other columns are then NaN), else `beta_at` itself (every column)."""
    restricted = getattr(beta_at, "of_columns", None)
    return beta_at if columns is None or restricted is None else restricted(columns)


def agrees(a: float, b: float, scale: float) -> bool:
    """a and b agree to MATCH_TOL, relative to |b| or to `scale` (below which a value is zero)."""
    return abs(a - b) <= MATCH_TOL * max(abs(b), scale)


@dataclass
class Geometry:
    """The named constants (lengths, then angles) with their nominal values, and the bare
    angles of the file, whose sin/cos are fixed factors of the search (never re-drawn)."""

    lengths: dict[str, float]
    angles: dict[str, float]
    structural: tuple[float, ...] = ()
    radicals: tuple[int, ...] = (3, 2)  # k of the factors sqrt(k) a weight may carry (see radicals())
    ratio_denominator: int = 1  # the weights' rationals may have denominators dividing its square (ratio_denominator())

    @property
    def values(self) -> dict[str, float]:
        """The named constants only: what a re-drawn geometry changes."""
        return {**self.lengths, **self.angles}

    @property
    def n_angles(self) -> int:
        return len(self.angles) + len(self.structural)

    def arrays(self, values: dict[str, float]) -> tuple[np.ndarray, np.ndarray]:
        """Lengths, and named angles followed by the structural ones, at a geometry."""
        return (np.array([values[n] for n in self.lengths], dtype=float),
                np.array([values[n] for n in self.angles] + list(self.structural), dtype=float))

    def redraw(self, rng: np.random.Generator, spread: float = 1.0, wide: bool = False,
               angles: dict[str, float] | None = None, signs: bool = False) -> dict[str, float]:
        """A random geometry. Narrow (closed loops, which must still assemble): lengths scaled
        by U(0.6, 1.6), angles moved by U(-0.4, 0.4) rad. Wide (open chains): every length
        drawn anew, log-uniform within a decade below the largest one, so that no length is
        negligible next to another (a term e^2 beside L^2 with e = L/10^4 would hide), and
        angles anywhere. `spread` narrows both when a geometry cannot be evaluated; `angles`,
        when given, are kept as they are (only the lengths move); `signs` gives each length a
        random sign (a polynomial fit is then better conditioned)."""
        largest = characteristic_length(self.lengths.values())
        out = {}
        for n, v in self.lengths.items():
            if wide:
                drawn = largest * 10 ** rng.uniform(-1, 0)
                sign = rng.choice((-1.0, 1.0)) if signs else (np.sign(v) or 1.0)
                out[n] = sign * (abs(v) ** (1 - spread) * drawn ** spread)
            else:
                out[n] = v * (1 + spread * rng.uniform(-0.4, 0.6)) if v != 0 else spread * rng.uniform(0.05, 0.5)
        turn = np.pi if wide else 0.4
        for n, v in self.angles.items():
            out[n] = angles[n] if angles is not None else v + spread * rng.uniform(-turn, turn)
        return out

    def at(self, values: dict[str, float]) -> Geometry:
        """The same constants with `values` as their nominal values."""
        return Geometry({n: values[n] for n in self.lengths}, {n: values[n] for n in self.angles}, self.structural,
                        self.radicals, self.ratio_denominator)

    @functools.cached_property
    def nominal(self) -> tuple[np.ndarray, np.ndarray]:
        """arrays at the nominal values, read-only (built once: the search asks them thousands of
        times, and a Geometry is not changed after it is made)."""
        arrays = self.arrays(self.values)
        for a in arrays:
            a.setflags(write=False)
        return arrays

    def searchable(self) -> tuple[list[int], list[int]]:
        """Constants the search can use at the nominal geometry: non-zero lengths, angles
        with non-zero sine and cosine (a weight cannot show a factor that is zero there)."""
        lengths, angles = self._searchable
        return list(lengths), list(angles)

    @functools.cached_property
    def _searchable(self) -> tuple[tuple[int, ...], tuple[int, ...]]:
        lengths, angles = self.nominal
        return (tuple(k for k, v in enumerate(lengths) if v != 0),
                tuple(k for k, a in enumerate(angles) if abs(np.sin(a)) > 1e-12 and abs(np.cos(a)) > 1e-12))

    @functools.cached_property
    def symbols(self) -> tuple[list[sp.Symbol], list[sp.Expr]]:
        """Symbols of the named constants; the structural angles as exact multiples of pi (built
        once: a Geometry is not changed after it is made)."""
        fixed = []
        for t in self.structural:
            r = sp.nsimplify(t / np.pi, rational=True, tolerance=1e-10)
            fixed.append(r * sp.pi if r.q <= 360 else sp.Float(t))
        return [sp.Symbol(n) for n in self.lengths], [sp.Symbol(n) for n in self.angles] + fixed


class KeptWeights:
    """Some entries of a matrix of weights, read as B[a, b] (a, b one of `entries`): what a
    pool keeps of each geometry's weights where only those are asked (a large robot's B is
    megabytes, and the fits keep hundreds of geometries)."""

    def __init__(self, entries: Iterable[tuple[int, int]]):
        self.position = {ab: k for k, ab in enumerate(dict.fromkeys(entries))}
        self.rows, self.columns = (np.array([ab[i] for ab in self.position], dtype=int) for i in (0, 1))
        self.values = np.zeros(0)

    def of(self, B: np.ndarray) -> KeptWeights:
        """These entries of B."""
        kept = copy.copy(self)
        kept.values = B[self.rows, self.columns]
        return kept

    def __getitem__(self, ab: tuple[int, int]) -> float:
        return self.values[self.position[ab]]


class RedrawnWeights:
    """The weights beta recomputed at re-drawn geometries, drawn on demand and shared by all
    weights of a mechanism. A geometry at which `beta_at` fails (a loop that does not
    assemble) is replaced by a nearer one. With `angles`, only the lengths are re-drawn; with
    `entries`, only those weights are kept of each geometry (KeptWeights), and only their
    columns computed where `beta_at` can (an `of_columns` method: SplitWeights)."""

    def __init__(self, geometry: Geometry, beta_at: Callable[[dict], np.ndarray], rng: np.random.Generator,
                 wide: bool = False, angles: dict[str, float] | None = None, signs: bool = False,
                 entries: Iterable[tuple[int, int]] | None = None):
        self.geometry, self.beta_at, self.rng = geometry, beta_at, rng
        self.wide = wide  # draw every geometry wide (see Geometry.redraw)
        self.angles, self.signs = angles, signs
        self.kept = None if entries is None else KeptWeights(entries)
        if self.kept is not None:  # the columns of the kept entries only, where it can
            self.beta_at = of_columns(beta_at, sorted(set(self.kept.columns.tolist())))
        self.points: list[tuple[dict[str, float], Any]] = []  # (geometry, its B or KeptWeights of it)
        self.weight_bytes = 0  # of one geometry's whole B, where only some entries are kept (affords)
        self.failures: list[str] = []
        self._arrays = (np.zeros((0, len(geometry.lengths))), np.zeros((0, geometry.n_angles)))

    @property
    def possible(self) -> bool:
        return bool(self.geometry.values)

    def take(self, k: int) -> list[tuple[dict[str, float], Any]]:
        """At least k re-drawn geometries with their weights (fewer only if none can be drawn).
        The geometries the draws will give, when every one can be evaluated, are told to beta_at
        ahead (drawn from a copy of the generator: the draws themselves are unchanged)."""
        if self.possible and k - len(self.points) > 1:
            rng = copy.deepcopy(self.rng)
            prefetch(self.beta_at, (self._redrawn(rng, 0) for _ in range(k - len(self.points))))
        while self.possible and len(self.points) < k:
            point = self._draw()
            if point is None:
                break
            self.points.append(point)
        return self.points[:k]

    def affords(self, k: int) -> bool:
        """Whether the weights of k points, as matrices, are within POOL_BYTES (a fit asking
        for hundreds of geometries of a large robot would compute a W for each)."""
        if k <= len(self.points) or not self.points:
            return True
        each = self.points[0][1].nbytes if self.kept is None else self.weight_bytes
        return k * each <= POOL_BYTES

    def arrays(self, k: int) -> tuple[np.ndarray, np.ndarray]:
        """Geometry.arrays of the first k points (of those drawn), stacked: lengths and angles,
        one point a row; each point's once (the fits ask for the same points thousands of times)."""
        L, A = self._arrays
        if len(L) < min(k, len(self.points)):
            new = [self.geometry.arrays(g) for g, _ in self.points[len(L):]]
            self._arrays = L, A = (np.vstack([L] + [lengths[None] for lengths, _ in new]),
                                   np.vstack([A] + [angles[None] for _, angles in new]))
        return L[:k], A[:k]

    def _redrawn(self, rng: np.random.Generator, attempt: int) -> dict[str, float]:
        return self.geometry.redraw(rng, spread=0.8 ** attempt, wide=self.wide, angles=self.angles, signs=self.signs)

    def _draw(self):
        for attempt in range(12):
            g = self._redrawn(self.rng, attempt)
            try:
                B = self.beta_at(g)
            except UNDRAWABLE as exc:
                self.failures.append(str(exc))
                continue
            if self.kept is None:
                return g, B
            self.weight_bytes = B.nbytes
            return g, self.kept.of(B)
        return None



def structural_angles(bare_angles: Iterable[float]) -> tuple[float, ...]:
    """The bare angles of a file whose sin and cos join the search as fixed factors (never
    re-drawn): each reduced to its representative in (0, pi/4], which gives +-sin, +-cos of
    it; those in COVERED_ANGLES are left out (the structural factors give their values)."""
    out = set()
    for value in bare_angles:
        t = _representative(value)
        if not any(abs(t - c) < 1e-12 for c in COVERED_ANGLES):
            out.add(round(t, 12))
    return tuple(sorted(out))


def _representative(angle: float) -> float:
    """The angle in [0, pi/4] whose sin and cos give those of `angle` up to sign and order."""
    t = angle % (math.pi / 2)
    return min(t, math.pi / 2 - t)


def radicals(mech) -> tuple[int, ...]:
    """The k of the factors sqrt(k) the weights of a mechanism can carry: sqrt(3) from bare
    angles at pi/6 or pi/3 (mod pi/2), sqrt(2) from those at pi/4; both where a bare angle
    joins the search as a structural one or a joint axis is not a coordinate axis (their
    products are not worth reasoning about). A radical no bare angle makes is not searched."""
    aligned = all(sum(c != 0 for c in b.axis) == 1 for b in mech.bodies)
    if structural_angles(mech.bare_angles) or not aligned:
        return (3, 2)
    reduced = [_representative(v) for v in mech.bare_angles]
    return tuple(k for k, t in ((3, math.pi / 6), (2, math.pi / 4)) if any(abs(r - t) < 1e-9 for r in reduced))


MAX_RATIO_DENOMINATOR = 100  # a coupling ratio of a larger denominator (1.0472 = 1309/1250) is no simple rational


def ratio_denominator(mech) -> int:
    """The least common multiple of the denominators of the mechanism's coupling ratios that
    are simple rationals as the file writes them (multiplier 1.3 = 13/10: 10; -0.5: 2). A
    coupled body turns at a sum of ratios relative to another, and its inertia enters with the
    square of that rate ((1 + 1.3)^2 = 529/100), so the weights' rationals have denominators
    dividing the square of this one. 1 without such ratios."""
    out = 1
    for c in mech.couplings:
        if isinstance(c.ratio, (int, float, sp.Number)):
            exact = Fraction(repr(float(c.ratio)))
            if exact.denominator <= MAX_RATIO_DENOMINATOR:
                out = math.lcm(out, exact.denominator)
    return out


def search_geometry(mech) -> Geometry:
    """The geometry the search works in for a mechanism: its named constants, the bare angles
    of its rows that join the search (structural_angles), the radicals they can make and the
    denominator of its coupling ratios."""
    return Geometry(dict(mech.lengths), dict(mech.angles), structural_angles(mech.bare_angles), radicals(mech),
                    ratio_denominator(mech))
