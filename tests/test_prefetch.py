"""Re-drawn W computed ahead on worker threads (numeric.redrawn.RedrawnObservations.prefetch): a hint
only, so every weight, expression, failure and fall back is what one geometry at a time gives."""
import multiprocessing
import os
import subprocess
import sys
import threading

import numpy as np
import pytest
from test_redrawn import FINGER

import dimsym
import dimsym.numeric.observation as observation
import dimsym.numeric.redrawn as redrawn
import dimsym.pipeline as pipeline
from dimsym.errors import MechanismError
from dimsym.io.parse import parse_mechanism
from dimsym.linalg import worker_threads
from dimsym.numeric.base import compressed, numeric_base
from dimsym.numeric.dimensions import column_scales
from dimsym.numeric.geometry import RedrawnWeights, search_geometry
from dimsym.numeric.observation import observe
from dimsym.numeric.redrawn import RedrawnObservations
from dimsym.pipeline import candidate_orders
from dimsym.types import AnalysisOptions, ObservationSpec

from conftest import CASES, ROOT


@pytest.fixture
def counted_prefetch(monkeypatch):
    """Threads for every W however small, and a count of the prefetched outcomes used."""
    monkeypatch.setattr(redrawn, "THREADED_WORK", 0)
    used = []
    ahead = RedrawnObservations._ahead

    def counting(self, key):
        outcome = ahead(self, key)
        used.append(outcome is not None)
        return outcome
    monkeypatch.setattr(RedrawnObservations, "_ahead", counting)
    return used


def _nominal_split(mech, options: AnalysisOptions | None = None):
    options = options or AnalysisOptions()
    W = observe(mech, None, ObservationSpec(seed=options.seed))
    return numeric_base(compressed(W), mech.parameter_names, candidate_orders(mech)[0], column_scales(mech))


def _outcome(mech):
    r = dimsym.analyze(mech)
    return ([(p.name, str(p.expression)) for p in r.base_parameters], r.status_counts(), r.warnings,
            [(str(u), ) for u in r.unresolved])


@pytest.mark.parametrize("case", ["puma560.yaml", "fourbar.yaml", "prs3.yaml", "finger"])
def test_prefetched_weights_are_those_of_one_geometry_at_a_time(case, counted_prefetch, monkeypatch):
    """The whole analysis with two worker threads equals the one with none: an open chain, a
    four-bar, the 3-PRS (the rational path, its relevance probed around a geometry), and the
    mimic finger whose short W falls back to more samples (its tight subtree not counted)."""
    if case == "finger":
        monkeypatch.setattr(observation, "subtree_columns_and_rows", lambda mech, columns: [])
        mech = parse_mechanism(FINGER)
    else:
        mech = dimsym.load(CASES / case)
    monkeypatch.setenv("DIMSYM_WORKERS", "1")
    alone = _outcome(mech)
    assert not any(counted_prefetch)
    monkeypatch.setenv("DIMSYM_WORKERS", "2")
    assert _outcome(mech) == alone
    assert any(counted_prefetch)


def test_a_failure_computed_ahead_is_raised_where_its_geometry_is_asked(counted_prefetch, monkeypatch):
    """A five-bar geometry whose loop cannot close, prefetched with a good one: asked, it raises
    the MechanismError it would have; the good one's weights are bit for bit those computed
    without prefetch."""
    monkeypatch.setenv("DIMSYM_WORKERS", "2")
    mech = dimsym.load(CASES / "fivebar.yaml")
    nb, options = _nominal_split(mech), AnalysisOptions()
    geometry = search_geometry(mech)
    first, good = (geometry.redraw(np.random.default_rng(k)) for k in (3, 4))
    bad = dict(mech.geometry, L2=0.01, L4=0.01)  # distal links too short to meet
    observed = RedrawnObservations(mech, nb, options.observation_spec)
    observed.prefetch([first, bad, good], nb)  # the first W, computed now, tells whether threads gain
    with pytest.raises(MechanismError):
        observed.beta(bad, nb)
    B = observed.beta(good, nb)
    assert counted_prefetch[-1] and observed.few_rows
    np.testing.assert_array_equal(B, RedrawnObservations(mech, nb, options.observation_spec).beta(good, nb))


def test_what_was_computed_ahead_with_fewer_rows_is_dropped_when_w_steps_up(counted_prefetch, monkeypatch):
    """The finger without its tight subtree counted: the short W fails at the second geometry,
    prefetched with a third at the short rows; W steps up to more samples, and the third's
    weights are then those of more samples, as without prefetch."""
    monkeypatch.setenv("DIMSYM_WORKERS", "2")
    monkeypatch.setattr(observation, "subtree_columns_and_rows", lambda mech, columns: [])
    mech = parse_mechanism(FINGER)
    nb, options = _nominal_split(mech), AnalysisOptions()
    g0, g1, g2 = (search_geometry(mech).redraw(np.random.default_rng(k), wide=True) for k in range(3))
    observed = RedrawnObservations(mech, nb, options.observation_spec)
    with pytest.raises(MechanismError):  # the W of g0 alone, to have one W: the short W fails
        observed._weights(observed(g0), nb, "rank")
    observed.prefetch([g1, g2], nb)
    assert len(observed.ahead) == 2  # one (W, beta) a geometry
    observed.beta(g1, nb)
    assert not observed.few_rows and not observed.ahead
    one_by_one = RedrawnObservations(mech, nb, options.observation_spec)
    for g in (g1, g2):
        np.testing.assert_array_equal(observed.beta(g, nb), one_by_one.beta(g, nb))


class _Told:
    """A beta_at that records what it is told ahead and what it is asked."""

    def __init__(self):
        self.told, self.asked = [], []

    def __call__(self, g):
        self.asked.append(g)
        return np.array([[sum(g.values())]])

    def prefetch(self, geometries):
        self.told.extend(geometries)


def test_a_pool_tells_ahead_the_geometries_it_then_draws():
    """RedrawnWeights.take tells beta_at the geometries of the points it is about to draw, in
    order, and draws the very points a pool without prefetch draws."""
    geometry = search_geometry(dimsym.load(CASES / "puma560.yaml"))
    told = _Told()
    pool = RedrawnWeights(geometry, told, np.random.default_rng(5), wide=True)
    plain = RedrawnWeights(geometry, lambda g: np.array([[sum(g.values())]]), np.random.default_rng(5), wide=True)
    pool.take(1)
    pool.take(6)
    assert told.told == told.asked[1:] and len(told.told) == 5
    assert [g for g, _ in pool.points] == [g for g, _ in plain.take(6)]


@pytest.mark.parametrize("value, load, expected", [("3", 9.0, 3), ("0", 0.0, 1), ("many", 0.3, 2), ("many", 1.6, 1),
                                                   (None, 1.4, 2), (None, 2.7, 1)])
def test_worker_threads_are_read_from_the_environment_or_the_load(value, load, expected, monkeypatch):
    """DIMSYM_WORKERS=N whatever the load; otherwise 2 on 2 CPUs where the 1-minute load
    average leaves one free (at most 1.5), 1 where another process keeps one busy."""
    monkeypatch.setattr(os, "cpu_count", lambda: 2)
    monkeypatch.setattr(os, "getloadavg", lambda: (load, load, load))
    if value is None:
        monkeypatch.delenv("DIMSYM_WORKERS", raising=False)
    else:
        monkeypatch.setenv("DIMSYM_WORKERS", value)
    assert worker_threads() == expected


@pytest.mark.skipif(not hasattr(os, "register_at_fork"), reason="no fork here")
def test_a_process_forked_after_prefetch_ran_threads_gets_threads_of_its_own(counted_prefetch, monkeypatch):
    """A child forked once prefetch's worker threads run (multiprocessing's default on Linux)
    inherits their pool but not the threads: its prefetch must not wait for them forever. The
    child's analysis finishes, with prefetched outcomes, and gives the parent's n_base."""
    monkeypatch.setenv("DIMSYM_WORKERS", "2")
    mech = dimsym.load(CASES / "puma560.yaml")
    n_base = dimsym.analyze(mech).n_base
    assert any(counted_prefetch)  # the parent's pool has run
    context = multiprocessing.get_context("fork")
    queue = context.Queue()

    def child():
        counted_prefetch.clear()
        queue.put((dimsym.analyze(mech).n_base, any(counted_prefetch)))
    process = context.Process(target=child)
    process.start()
    process.join(30)
    hung = process.is_alive()
    if hung:
        process.kill()
    assert not hung and process.exitcode == 0
    assert queue.get(timeout=5) == (n_base, True)


def test_below_the_threaded_work_prefetch_computes_no_w_more(monkeypatch):
    """Where threads do not gain, DIMSYM_WORKERS=2 computes the very W that 1 does: the five-bar,
    whose first re-drawn geometry cannot close (the W prefetch computes to decide, failed there,
    is raised where it is asked, not computed a second time)."""
    observed = RedrawnObservations._observed
    computed = []

    def counting(self, geometry, rows):
        computed.append((tuple(sorted(geometry.items())), rows))
        return observed(self, geometry, rows)
    monkeypatch.setattr(RedrawnObservations, "_observed", counting)
    mech = dimsym.load(CASES / "fivebar.yaml")
    counts = {}
    for workers in ("1", "2"):
        monkeypatch.setenv("DIMSYM_WORKERS", workers)
        computed.clear()
        counts[workers] = (_outcome(mech), list(computed))
    assert counts["2"] == counts["1"]


def test_the_loops_file_nominal_is_shared_safely_by_worker_threads(monkeypatch):
    """prefetch's workers observe a floating closed loop at once, each W a fresh fixed-base
    mechanism, so each misses loops.file_nominal's cache and evicts its oldest entry: from
    several threads that switch often, no call fails (main: 'dictionary changed size during
    iteration', a KeyError where two popped the same entry) and the cache keeps its 16 at most."""
    import sys

    from dimsym.numeric import loops

    class _Mech:
        """Stands for a fresh mechanism: file_nominal keys by it and keeps it."""

    monkeypatch.setattr(loops, "closed_nominal", lambda lc: (np.zeros(2), ()))  # the eviction alone
    monkeypatch.setattr(loops, "_FILE_NOMINAL", {})
    failures, sizes = [], []

    def evicting():
        try:
            for _ in range(3000):
                loops.file_nominal(_Mech(), loops=object())
                sizes.append(len(loops._FILE_NOMINAL))
        except Exception as exc:  # noqa: BLE001 (what the worker would have stored and raised)
            failures.append(exc)
    interval = sys.getswitchinterval()
    sys.setswitchinterval(1e-6)
    try:
        threads = [threading.Thread(target=evicting) for _ in range(4)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
    finally:
        sys.setswitchinterval(interval)
    assert not failures and max(sizes) <= 16


@pytest.mark.parametrize("workers, most", [("1", 0), ("2", 1)])
def test_where_no_thread_computes_them_the_geometries_ahead_are_not_drawn(workers, most, monkeypatch):
    """A pool's geometries ahead are drawn (from a copy of its generator, their cost: 1% of
    tiago_dual's analysis) only as far as prefetch uses them: none with one worker, and below
    THREADED_WORK only the first, whose W tells whether threads gain (then used as asked)."""
    monkeypatch.setenv("DIMSYM_WORKERS", workers)
    redrawn = RedrawnWeights._redrawn
    ahead = []

    def counting(self, rng, attempt):
        ahead.append(rng is not self.rng)
        return redrawn(self, rng, attempt)
    monkeypatch.setattr(RedrawnWeights, "_redrawn", counting)
    dimsym.analyze(dimsym.load(CASES / "puma560.yaml"))
    assert len(ahead) > sum(ahead) and sum(ahead) <= most


_LATE = """
import sys, threading
import dimsym
if sys.argv[2] == "imported":
    import dimsym.pipeline
def work():
    threading.main_thread().join()  # the main thread has ended: the interpreter is shutting down
    import dimsym.numeric.redrawn
    dimsym.numeric.redrawn.THREADED_WORK = 0
    print(dimsym.analyze(sys.argv[1]).n_base)
threading.Thread(target=work).start()
"""


@pytest.mark.parametrize("pipeline", ["imported", "not imported"])
def test_an_analysis_in_a_thread_that_outlives_the_main_one_is_done_one_geometry_at_a_time(pipeline):
    """Python lets a thread run on after the main one, but its thread pools then take no work
    and the first import of concurrent.futures' threads fails: prefetch, a hint, leaves the
    geometries to the sequential path there, and importing the pipeline starts no pool (main:
    RuntimeError 'cannot schedule new futures after interpreter shutdown', and 'can't register
    atexit after shutdown' where the thread imported the pipeline)."""
    case = CASES / "puma560.yaml"
    proc = subprocess.run([sys.executable, "-c", _LATE, str(case), pipeline], capture_output=True, text=True,
                          timeout=120, cwd=ROOT, env={**os.environ, "DIMSYM_WORKERS": "2", "PYTHONPATH": str(ROOT)})
    assert proc.stdout.split() == [str(dimsym.analyze(case).n_base)], proc.stderr[-400:]


def test_the_redrawn_rank_computed_beside_the_numeric_base_says_what_it_says_after_it(monkeypatch, tmp_path):
    """special_geometry's W at a re-drawn geometry, on a worker thread beside the numeric base
    (run_soon, forced on small W): the planar 2R with L1 = 0 warns as before, and the 2R whose
    twist al = 0 is refused with the same message; a thread ran each time."""
    from test_special_geometry import TWISTED

    from dimsym.errors import InputError
    monkeypatch.setattr(redrawn, "THREADED_WORK", 0)
    threads = []
    redrawn_rank = pipeline.redrawn_rank

    def recorded(*args):
        threads.append(threading.current_thread().name.startswith("dimsym-redrawn"))
        return redrawn_rank(*args)
    monkeypatch.setattr(pipeline, "redrawn_rank", recorded)
    zero = tmp_path / "l0.yaml"
    zero.write_text((CASES / "planar2r.yaml").read_text().replace("L1: 0.5", "L1: 0"))
    twisted = tmp_path / "twisted.yaml"
    twisted.write_text(TWISTED)
    outcomes = []
    for workers in ("1", "2"):
        monkeypatch.setenv("DIMSYM_WORKERS", workers)
        with pytest.raises(InputError) as refused:
            dimsym.analyze(twisted)
        outcomes.append((dimsym.analyze(zero).warnings, str(refused.value)))
    assert outcomes[0] == outcomes[1] and any("holds at the nominal geometry only" in w for w in outcomes[0][0])
    assert threads == [False, False, True, True]


def test_relevance_of_some_columns_is_the_whole_relevance_there_and_probed_again_for_others():
    """Relevance asked for some columns of beta solves only those at each moved geometry: its
    masks there are those of a probe of every column; asked later for another column, it moves
    the constants again, and the mask there is then the whole probe's too. (Compared at the
    weights that are not zero: a zero weight's mask is its rounding's, and no fit asks it.)"""
    from dimsym.symbolic.weights import Relevance
    mech = dimsym.load(CASES / "puma560.yaml")
    nb, options = _nominal_split(mech), AnalysisOptions()
    geometry = search_geometry(mech)

    def relevance():
        observed = RedrawnObservations(mech, nb, options.observation_spec)
        pool = RedrawnWeights(geometry, observed.weights_of(nb), np.random.default_rng(2), wide=True)
        pool.take(1)
        return Relevance(geometry, pool, observed.weights_of(nb)), observed, pool.points[0][1]

    names = set(geometry.values)
    whole = relevance()[0].probe(names)
    some, observed, B1 = relevance()
    solved, beta = [], observed.beta
    observed.beta = lambda g, split, columns=None: solved.append(columns) or beta(g, split, columns)
    weights = np.abs(B1) > 1e-9 * np.abs(B1).max()
    asked = [0, 3]
    masks = some.probe(names, asked)
    assert any(masks[n][:, asked][weights[:, asked]].any() for n in names)  # some weight moves with some constant
    for n in names:
        np.testing.assert_array_equal(masks[n][:, asked][weights[:, asked]], whole[n][:, asked][weights[:, asked]])
    assert solved == [asked] * len(names)
    some.probe(names, asked)  # known there: not moved again
    row = int(np.flatnonzero(weights[:, 3])[0])
    assert some.of((row, 3))() == {n for n in names if whole[n][row, 3]}  # the monomial search's ask, held
    assert len(solved) == len(names)
    later = some.probe(names, [5])
    assert solved[len(names):] == [[5]] * len(names)
    both = asked + [5]
    for n in names:
        np.testing.assert_array_equal(later[n][:, both][weights[:, both]], whole[n][:, both][weights[:, both]])
