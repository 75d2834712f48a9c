"""The numba kernels of the search: the jitted indexed engine equals its numpy form, numba is
imported only when a kernel first runs, and the kernels work where no cache can be written."""
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from dimsym.symbolic.search import Query, SearchSettings, find_monomials, search_indexed_numba, search_indexed_numpy

ROOT = Path(__file__).resolve().parent.parent


def both_forms(target, dimension, lengths, angles, settings):
    """The matches of the indexed engine's numba form and of its numpy form, simplest first."""
    query = Query.of(target, dimension, lengths, angles, settings)
    return search_indexed_numba(query)[0].simplest(), search_indexed_numpy(query)[0].simplest()


@pytest.mark.parametrize("seed", range(6))
def test_jitted_indexed_engine_equals_the_numpy_form(seed):
    """Same match sets on random geometries and targets (random monomials of the search space
    and arbitrary numbers), every dimension; the numpy form is the former default engine."""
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
    the coefficients then join that half, not the alpha half; the match sets stay those of the
    numpy form, which folds them into the alpha half, at 4 and 6 factors over up to 5 angles."""
    rng = np.random.default_rng(100 + seed)
    angles = rng.uniform(0.1, 1.4, rng.integers(2, 6)) * rng.choice([-1, 1])
    picked = rng.choice(angles.size, 2)
    targets = [rng.uniform(-3, 3), float(-3 / 4 * np.sin(angles[picked[0]]) ** 2 / np.cos(angles[picked[1]]))]
    for t in targets:
        for factors in (4, 6):
            a, b = both_forms(t, 0, np.zeros(0), angles, SearchSettings(alpha_factors=factors, rel_tol=1e-7))
            assert a == b
    assert both_forms(targets[1], 0, np.zeros(0), angles, SearchSettings(rel_tol=1e-7))[0]


def _run(code: str, env: dict, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", code], env=env, cwd=cwd, capture_output=True, text=True,
                          timeout=600)


def test_importing_the_search_does_not_import_numba(tmp_path):
    """Nor does a search whose halves are small (its numpy form runs); a large one loads the kernels."""
    code = ("import sys, numpy as np; import dimsym.symbolic.search, dimsym; assert 'numba' not in sys.modules, 'numba imported'; "
            "dimsym.symbolic.search.find_monomials(0.5, 1, [0.5, 0.7], [0.3]); assert 'numba' not in sys.modules, 'small'; "
            "dimsym.symbolic.search.find_monomials(0.5, 2, np.linspace(0.1, 1, 30), [0.3]); assert 'numba' in sys.modules; "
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
    code = ("import dimsym, dimsym.symbolic.search as s; from dimsym.symbolic import kernels; assert dimsym.__file__.startswith(%r); "
            "q = s.Query.of(0.5 * 0.7, 2, [0.5, 0.7], [0.3]); "
            "r = [s.search_indexed_numba(q)[0].simplest(), s.search_enumerate(q).simplest()]; "
            "print(kernels.CACHED, r[0] == r[1], r[0][0])") % str(package)
    out = _run(code, env, tmp_path)
    assert out.returncode == 0, out.stderr
    here = find_monomials(0.5 * 0.7, 2, [0.5, 0.7], [0.3])[0]
    assert out.stdout.strip().split(maxsplit=2) == ["False", "True", repr(here)]
