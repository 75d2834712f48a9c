"""The kernels of the search: the numba and numpy forms build the same halves to the bit and
find the same matches, numba is imported only when a numba kernel first runs (never by the
default engine), and the kernels work where no cache can be written."""
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from dimsym.symbolic import halves, search
from dimsym.symbolic.search import Query, SearchSettings, find_monomials, search_indexed_numba, search_indexed_numpy

ROOT = Path(__file__).resolve().parent.parent


def both_forms(target, dimension, lengths, angles, settings):
    """The matches of the indexed engine's numba form and of its numpy form, simplest first."""
    query = Query.of(target, dimension, lengths, angles, settings)
    return search_indexed_numba(query)[0].simplest(), search_indexed_numpy(query)[0].simplest()


@pytest.mark.parametrize("seed", range(6))
def test_jitted_indexed_engine_equals_the_numpy_form(seed):
    """Same match sets on random geometries and targets (random monomials of the search space
    and arbitrary numbers), every dimension; the numpy form is the default engine."""
    rng = np.random.default_rng(seed)
    for d in (0, 1, 2):
        lengths = rng.uniform(0.05, 2.0, rng.integers(1, 7))
        angles = rng.uniform(0.1, 1.4, rng.integers(0, 4)) * rng.choice([-1, 1])
        targets = [rng.uniform(-3, 3)]
        targets.append(float(np.prod(rng.choice(lengths, d)) * np.sin(angles).prod() * 2 / 3))
        for t in targets:
            for kw in ({}, {"alpha_factors": 2}, {"length_factors": d + 2}):
                a, b = both_forms(t, d, lengths, angles, SearchSettings(**kw))
                assert a == b
        assert find_monomials(targets[1], d, lengths, angles)  # the constructed target is found


@pytest.mark.parametrize("seed", range(4))
def test_angle_only_searches_fold_the_coefficients_into_the_lambda_half_and_find_the_same(seed):
    """A weight's angle coefficient is searched with no length (a lambda half of one entry):
    the coefficients then join that half, not the alpha half, in both forms; their match sets
    agree at 4 and 6 factors over up to 5 angles."""
    rng = np.random.default_rng(100 + seed)
    angles = rng.uniform(0.1, 1.4, rng.integers(2, 6)) * rng.choice([-1, 1])
    picked = rng.choice(angles.size, 2)
    targets = [rng.uniform(-3, 3), float(-3 / 4 * np.sin(angles[picked[0]]) ** 2 / np.cos(angles[picked[1]]))]
    for t in targets:
        for factors in (4, 6):
            a, b = both_forms(t, 0, np.zeros(0), angles, SearchSettings(alpha_factors=factors, rel_tol=1e-7))
            assert a == b
    assert both_forms(targets[1], 0, np.zeros(0), angles, SearchSettings(rel_tol=1e-7))[0]


@pytest.mark.parametrize("n_lengths, d, m", [(0, 0, 0), (1, 0, 1), (5, 1, 1), (6, 2, 1), (8, 2, 2), (13, 1, 2),
                                            (30, 2, 1), (300, 0, 1)])
def test_the_numpy_length_half_is_the_kernels_to_the_bit(n_lengths, d, m):
    """Same entries, same order, same log values (each summed factor by factor from 0)."""
    from dimsym.symbolic import kernels
    logs = np.log(np.random.default_rng(n_lengths).uniform(0.05, 0.4, n_lengths))
    a = kernels.length_half(logs, d, m, search.table_halves(n_lengths, 0, d, 0, d + 2 * m)[0])
    b = halves.length_half(logs, d, m)
    assert a[0].tobytes() == b[0].tobytes() and np.array_equal(a[1], b[1]) and np.array_equal(a[2], b[2])


@pytest.mark.parametrize("n_angles, n_alpha", [(0, 4), (1, 0), (1, 4), (3, 4), (4, 6), (10, 3), (33, 2)])
def test_the_numpy_alpha_half_is_the_kernels_to_the_bit(n_angles, n_alpha):
    from dimsym.symbolic import kernels
    angles = np.random.default_rng(n_angles).uniform(0.1, 1.4, n_angles)
    functions = np.log(np.abs(np.concatenate((np.sin(angles), np.cos(angles)))))
    coefficients = np.log([float(c) for c in search.DEFAULT_COEFFICIENTS])
    a = kernels.alpha_half(functions, n_alpha, coefficients, search.table_halves(0, n_angles, 0, n_alpha, None, 1)[1])
    b = halves.alpha_half(functions, n_alpha, coefficients)
    assert a[0].tobytes() == b[0].tobytes() and np.array_equal(a[1], b[1]) and np.array_equal(a[2], b[2])


def _run(code: str, env: dict, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", code], env=env, cwd=cwd, capture_output=True, text=True,
                          timeout=600)


def test_importing_the_search_does_not_import_numba(tmp_path):
    """Nor does the default engine, whatever the size of its halves; the numba form loads the kernels."""
    code = ("import sys, numpy as np; import dimsym.symbolic.search as s, dimsym; assert 'numba' not in sys.modules; "
            "s.find_monomials(0.5, 1, [0.5, 0.7], [0.3]); assert 'numba' not in sys.modules, 'small'; "
            "s.find_monomials(0.5, 2, np.linspace(0.1, 1, 30), [0.3]); assert 'numba' not in sys.modules, 'large'; "
            "s.search_indexed_numba(s.Query.of(0.5, 2, [0.5, 0.7], [0.3])); assert 'numba' in sys.modules; "
            "print('ok')")
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    out = _run(code, env, tmp_path)
    assert out.returncode == 0 and out.stdout.strip() == "ok", out.stderr


@pytest.mark.slow
def test_kernels_run_uncached_where_no_cache_can_be_written(tmp_path):
    """HOME, NUMBA_CACHE_DIR and the package's __pycache__ all unwritable (a file where the
    directory would be: true for root too): numba finds no locator; dimsym compiles the kernels
    uncached and both engines give the same answers as here."""
    package = tmp_path / "site"
    shutil.copytree(ROOT / "dimsym", package / "dimsym", ignore=shutil.ignore_patterns("__pycache__"))
    (package / "dimsym" / "symbolic" / "__pycache__").write_text("not a directory")
    blocked = tmp_path / "blocked"
    blocked.write_text("not a directory")
    env = {**os.environ, "PYTHONPATH": str(package), "HOME": str(blocked), "NUMBA_CACHE_DIR": str(blocked / "numba"),
           "XDG_CACHE_HOME": str(blocked / "cache"), "PYTHONDONTWRITEBYTECODE": "1"}
    code = ("import dimsym, dimsym.symbolic.search as s; from dimsym.symbolic import kernels; "
            f"assert dimsym.__file__.startswith({str(package)!r}); "
            "q = s.Query.of(0.5 * 0.7, 2, [0.5, 0.7], [0.3]); "
            "r = [s.search_indexed_numba(q)[0].simplest(), s.search_enumerate(q).simplest()]; "
            "print(kernels.CACHED, r[0] == r[1], r[0][0])")
    out = _run(code, env, tmp_path)
    assert out.returncode == 0, out.stderr
    here = find_monomials(0.5 * 0.7, 2, [0.5, 0.7], [0.3])[0]
    assert out.stdout.strip().split(maxsplit=2) == ["False", "True", repr(here)]
