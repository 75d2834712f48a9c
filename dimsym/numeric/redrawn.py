"""W at re-drawn geometries, computed once for every candidate split, on threads where it gains.

The symbolic stage asks for the weights beta of a split at many re-drawn geometries; each
needs a W. `RedrawnObservations` keeps the first ones (shared by the splits), observes each
with as few rows as the known split allows (and more where those do not show it), and
prefetches them on worker threads where W is large enough (`is_large`) for threads to gain,
a few geometries ahead of those asked (AHEAD); `run_soon` starts one such computation early.
"""
from __future__ import annotations

import dataclasses
import functools
import itertools
import os
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import Future
from typing import Any

import numpy as np

from ..errors import MechanismError, NonFiniteW
from ..io.mechanism import Mechanism
from ..linalg import RANK_TOL, WELL_CONDITIONED, column_norms, worker_threads
from ..types import ObservationSpec
from .base import NumericBase, beta_split_holds, compressed, no_effect_columns
from .dimensions import column_scales
from .model import Workspace, build_model
from .observation import observe, tight_subtree_of_split

KEPT_W_BYTES = 4 * 2**20  # re-drawn W kept for the other candidate splits (the first always); past it, a W asked
# again is computed again (the same samples, the same W): no case or robot of the collection tries a second split
THREADED_WORK = 1e8  # rows x columns^2 of W (its QR's work) from which a second W is computed on a thread; below,
# the threads contend for the GIL more than they gain (docs/speed.md)
AHEAD = 1  # geometries prefetched beyond one a worker: each holds a W and its beta until asked (tiago_dual's
# whole pool at once held 30 of 4.4 MiB)


def is_large(W: np.ndarray) -> bool:
    """Whether W is large enough for a second one on a thread to gain (THREADED_WORK)."""
    return W.shape[0] * W.shape[1] ** 2 >= THREADED_WORK


def run_soon(W: np.ndarray, function: Callable, *args) -> Callable[[], Any]:
    """function(*args) started now on a worker thread where W (of the size the function will
    observe) is large enough for threads to gain, else run when asked: what it returns, or
    raises, when asked (a large robot's re-drawn W of special_geometry beside its numeric base)."""
    workers = worker_threads()
    if workers >= 2 and is_large(W):
        try:
            return _executor(workers).submit(function, *args).result
        except RuntimeError:  # no thread can start (the interpreter shuts down): when asked, as on one
            pass
    return lambda: function(*args)


class RedrawnObservations:
    """W at re-drawn geometries, the first ones kept for every candidate split (KEPT_W_BYTES),
    and the weights of a split there (`beta`). The split is known, so W needs rows for its rank only
    (known_split_sample_count: a W of half the rows or fewer, the cost of a fit's geometry), and
    is used only where its independent columns are WELL_CONDITIONED, and, where a tight subtree
    set its rows, where its weights agree with a full W's at the first geometry. Where that W does not show
    the split, W is observed with more samples, for good: the fewest of a full W (joints that
    mimic others leave a hand's fingers one row a sample), then the nominal W's own count (the
    hg rows of a configuration are far from independent: a tree's W_hg can miss its rank at the
    fewest configurations that rows alone would give)."""

    ROWS = ("rank", "fewest", "default")  # the samples of W, fewest first (see observe)
    AGREEMENT = 1e-8  # relative, each weight: the short W's beta against the fewest samples' (_accurate)

    def __init__(self, mech: Mechanism, nb: NumericBase, spec: ObservationSpec, workspace: Workspace | None = None):
        self.mech, self.nb, self.spec = mech, nb, spec
        self.cache: dict[tuple, np.ndarray] = {}  # the first W, up to KEPT_W_BYTES
        self.rows = "rank" if spec.samples is None else "default"  # given samples: those at every level
        model = build_model(mech)
        self.workspace = Workspace(mech) if workspace is None else workspace  # pinocchio's, one W at a time
        tight = tight_subtree_of_split(model, nb.independent, spec.observation, spec.part)
        self.unproven = self.few_rows and tight is not None  # the short W's accuracy: see _accurate
        self.scales = column_scales(mech)  # of the no-effect check, the same at every geometry
        self.tell: Callable[[int], None] = lambda n: None  # progress: told the count of geometries observed
        self.observed = 0  # W computed, those dropped for more samples included (the count told)
        self.ahead: dict[tuple, Future] = {}  # prefetched: _ahead_key -> (W, beta), each or what it raised
        self.planned: Iterator[tuple[tuple, Callable[[], Future]]] = iter(())  # what prefetch computes next

    @property
    def few_rows(self) -> bool:
        return self.rows == "rank"

    def __call__(self, geometry: dict[str, float]) -> np.ndarray:
        key = _key(geometry)
        W = self.cache.get(key)
        if W is None:
            W = self._observed(geometry, self.rows)
            self._count(key, W)
        return W

    def _count(self, key: tuple, W: np.ndarray) -> None:
        """A W computed: kept while the cache has room, and told."""
        if not self.cache or sum(w.nbytes for w in self.cache.values()) + W.nbytes <= KEPT_W_BYTES:
            self.cache[key] = W
        self.observed += 1
        self.tell(self.observed)

    def beta(self, geometry: dict[str, float], split: NumericBase, columns: list[int] | None = None) -> np.ndarray:
        """The weights of `split` at a re-drawn geometry; MechanismError where its rank changes
        (beta_split_holds: one QR for the weights and that check). Computed each time asked
        (the pools keep what they need; nothing asks a geometry twice). `columns`: only those
        columns of beta are solved (the others NaN), as a worker computed them (prefetch); the
        first geometry of a short W of unproven accuracy is solved whole (_accurate)."""
        key = _key(geometry)
        ahead = self._ahead(_ahead_key(geometry, split, self.rows, columns))
        W = self.cache.get(key)
        if W is None and ahead is not None:  # what a worker computed, exactly as computed here
            W = _raised(ahead[0])
            self._count(key, W)
        W = self(geometry) if W is None else W  # a geometry without W (loops that do not close) fails with any rows
        try:
            B = _raised(ahead[1]) if ahead is not None and not self.unproven else \
                self._weights(W, split, self.rows, None if self.unproven else columns)
            if self.unproven:
                self.unproven = False
                self._accurate(geometry, split, W, B)
            return B
        except NonFiniteW:
            raise  # the same at any sample count
        except MechanismError:
            if self.rows == "default":
                raise
            self.rows, self.cache = self.ROWS[self.ROWS.index(self.rows) + 1], {}  # more samples, for good
            self._drop_ahead()
            return self.beta(geometry, split, columns)

    def weights_of(self, split: NumericBase) -> SplitWeights:
        """beta(., split) as the symbolic stage asks it: one geometry at a time, or many ahead."""
        return SplitWeights(self, split)

    def prefetch(self, geometries: Iterable[dict[str, float]], split: NumericBase,
                 columns: list[int] | None = None) -> None:
        """W and the weights of `split` (its `columns` of beta, where given: see beta) at the
        geometries not known yet, with the rows of now,
        computed on worker_threads() threads (one builds W, whose pinocchio calls hold the GIL,
        while another's QR runs without it), at most AHEAD beyond one a thread at a time (each
        asked starts the next), for __call__ and beta, which use them exactly as what they would
        have computed. What an earlier call planned and was not asked is dropped. The
        geometries are read only as far as they are used: none on one thread."""
        workers, rows = worker_threads(), self.rows
        if workers < 2:
            return
        geometries = iter(geometries)
        if not self.cache:  # one W of now's rows tells whether threads gain: the first one asked
            first = next(geometries, None)
            if first is None:
                return
            try:
                self(first)
            except Exception as exc:  # noqa: BLE001 (raised where it is asked, not computed again)
                self._drop_ahead()
                self.ahead[_ahead_key(first, split, rows, columns)] = _done((exc, exc))
                return
            geometries = itertools.chain([first], geometries)
        if not is_large(next(iter(self.cache.values()))):
            return
        self._drop_ahead()

        def start(g: dict[str, float]) -> Callable[[], Future]:
            W = self.cache.get(_key(g))
            return lambda: _executor(workers).submit(self._outcome, g, W, split, rows, columns)
        self.planned = ((_ahead_key(g, split, rows, columns), start(g)) for g in geometries)
        self._plan_ahead(workers + AHEAD)

    def _plan_ahead(self, most: int) -> None:
        """Start what prefetch planned until `most` are pending."""
        while len(self.ahead) < most:
            key, start = next(self.planned, (None, None))
            if start is None:
                return
            if key in self.ahead:
                continue
            try:
                self.ahead[key] = start()
            except RuntimeError:  # no thread takes work (the interpreter shuts down: a thread outliving the main one)
                self.planned = iter(())
                return

    def _ahead(self, key: tuple) -> tuple | None:
        """What prefetch computed for `key`, (W, beta) each maybe what it raised (None: nothing):
        returned once, and the next planned geometry started."""
        future = self.ahead.pop(key, None)
        if future is None:
            return None
        self._plan_ahead(len(self.ahead) + 1)
        return future.result()

    def _drop_ahead(self) -> None:
        """Forget what prefetch planned or computed (its pending work is cancelled)."""
        for future in self.ahead.values():
            future.cancel()
        self.ahead, self.planned = {}, iter(())

    def _outcome(self, geometry: dict[str, float], W: np.ndarray | None, split: NumericBase, rows: str,
                 columns: list[int] | None) -> tuple:
        """(W, beta) at a geometry on a worker thread, each replaced by the exception it raised."""
        if W is None:
            try:
                W = self._observed(geometry, rows)
            except Exception as exc:  # noqa: BLE001 (raised again where it is used, as it would have been)
                return exc, exc
        try:
            return W, self._weights(W, split, rows, columns)
        except Exception as exc:  # noqa: BLE001
            return W, exc

    def _observed(self, geometry: dict[str, float], rows: str) -> np.ndarray:
        """W at a geometry with the samples of `rows` (see ROWS); MechanismError where the
        parameters with no effect are others than at the nominal geometry."""
        few = self.nb.independent if rows == "rank" else None
        with self.workspace.data() as data:
            W = observe(self.mech, geometry, self.spec, independent=few, fewest=rows != "default", data=data)
        Wg = compressed(W)
        if no_effect_columns(Wg, self.scales) != self.nb.no_effect:
            raise MechanismError("the parameters with no effect change at a re-drawn geometry: the nominal "
                                 "geometry is special (a named length or angle at 0?); give generic values")
        return Wg

    @staticmethod
    def _weights(W: np.ndarray, split: NumericBase, rows: str, columns: list[int] | None = None) -> np.ndarray:
        return beta_split_holds(W, split.independent, split.dependent, WELL_CONDITIONED if rows == "rank" else RANK_TOL,
                                columns)

    def _accurate(self, geometry: dict[str, float], split: NumericBase, W: np.ndarray, B: np.ndarray) -> None:
        """MechanismError unless beta from the short W agrees with beta from the fewest samples of a
        full W, to AGREEMENT in each weight, at the first geometry: asked where a tight subtree set
        the short W's rows, whose margin is a count (a W two samples short of its subtree's
        count can pass the conditioning test with beta 1e-7 off: the fits' own tolerance). One W more for the
        analysis; the weights that join none of the columns' scale (scaled below 1e-6) are not compared."""
        with self.workspace.data() as data:
            W_full = observe(self.mech, geometry, self.spec, fewest=True, data=data)
        full = compressed(W_full)
        try:
            reference = beta_split_holds(full, split.independent, split.dependent, RANK_TOL)
        except MechanismError:
            return  # the full W cannot tell either: the short one stands
        norms = column_norms(W)
        scaled = np.abs(reference) * norms[split.independent][:, None] / norms[split.dependent]
        weights = scaled > 1e-6
        error = np.abs(B - reference)[weights] / np.abs(reference)[weights]
        if error.size and error.max() > self.AGREEMENT:
            raise MechanismError(f"the short W's weights are {error.max():.1e} off those of a full W")


def _key(geometry: dict[str, float]) -> tuple:
    return tuple(sorted(geometry.items()))


def _ahead_key(geometry: dict[str, float], split: NumericBase, rows: str, columns: list[int] | None) -> tuple:
    """What prefetch computes is found by: the geometry, the split, the rows of W, the columns of beta."""
    return _key(geometry), tuple(split.independent), rows, None if columns is None else tuple(columns)


def _raised(outcome):
    """A prefetched outcome: raised if it is an exception, else returned."""
    if isinstance(outcome, Exception):
        raise outcome
    return outcome


def _done(outcome) -> Future:
    """A future that has `outcome` already."""
    future: Future = Future()
    future.set_result(outcome)
    return future


@dataclasses.dataclass(frozen=True)
class SplitWeights:
    """The weights of one split at re-drawn geometries (a `beta_at` of the symbolic stage), with
    prefetch (geometry.prefetch); `columns`: only those columns of beta are solved, the others
    NaN (of_columns)."""

    observed: RedrawnObservations
    split: NumericBase
    columns: list[int] | None = None

    def __call__(self, geometry: dict[str, float]) -> np.ndarray:
        return self.observed.beta(geometry, self.split, self.columns)

    def of_columns(self, columns: list[int]) -> SplitWeights:
        """These weights with only `columns` of beta solved: what a pool that keeps a few
        weights asks (the solve of every column is a fifth of a large robot's geometry)."""
        return dataclasses.replace(self, columns=columns)

    def prefetch(self, geometries: Iterable[dict[str, float]]) -> None:
        self.observed.prefetch(geometries, self.split, self.columns)


@functools.cache
def _executor(workers: int):
    """The worker threads of prefetch (one pool of each size, kept for the process; a forked
    child makes its own: it inherits the pools but not their threads, and would wait forever).
    Imported here: importing concurrent.futures' threads registers an exit hook, which fails
    once the interpreter shuts down (RuntimeError)."""
    from concurrent.futures import ThreadPoolExecutor
    return ThreadPoolExecutor(workers, thread_name_prefix="dimsym-redrawn")


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_executor.cache_clear)
