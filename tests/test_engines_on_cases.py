"""The indexed engine finds exactly the matches of the paper's enumeration on every weight
of every shipped case, and the pipeline gives the same result with either engine."""

import numpy as np
import pytest

import dimsym
from dimsym.numeric.dimensions import parameter_dimensions, weight_dimension
from dimsym.numeric.geometry import Geometry
from dimsym.pipeline import numeric_stage
from dimsym.symbolic.search import SearchSettings, find_monomials

from conftest import CASES

# the humanoid's 60 lengths put ~1e8 candidates per weight before the paper's search:
# scripts/bench_search.py times that size instead
ALL_CASES = sorted(p.stem for p in CASES.glob("*.yaml") if p.stem != "humanoid")


def nominal_weights(mech):
    """(target, dimension) of every non-zero weight at the nominal geometry, inverted as the pipeline does."""
    nb, W = numeric_stage(mech)
    norms = np.linalg.norm(W, axis=0)
    dims = parameter_dimensions(mech)
    out = set()
    for a, i in enumerate(nb.independent):
        for b, j in enumerate(nb.dependent):
            d = weight_dimension(dims[i], dims[j])
            if d is None or abs(nb.beta[a, b]) * norms[i] / norms[j] < 1e-9:
                continue
            out.add((round(1 / nb.beta[a, b] if d < 0 else nb.beta[a, b], 12), abs(d)))
    return sorted(out)


@pytest.mark.parametrize("case", ALL_CASES)
def test_indexed_and_enumerate_find_the_same_matches(case):
    mech = dimsym.load(CASES / f"{case}.yaml")
    geometry = Geometry(dict(mech.lengths), dict(mech.angles))
    li, ai = geometry.searchable()
    lengths, angles = (v[k] for v, k in zip(geometry.arrays(geometry.values), (li, ai)))
    for factor in (1.0, 3 ** 0.5):
        for target, d in nominal_weights(mech):
            indexed = find_monomials(target / factor, d, lengths, angles, SearchSettings("indexed"))
            enumerated = find_monomials(target / factor, d, lengths, angles, SearchSettings("enumerate"))
            assert indexed == enumerated, (target, d)


@pytest.mark.parametrize("case", ["puma560", "rx90", "fourbar"])
def test_the_pipeline_gives_the_same_result_with_either_engine(case):
    a = dimsym.analyze(CASES / f"{case}.yaml", engine="indexed")
    b = dimsym.analyze(CASES / f"{case}.yaml", engine="enumerate")
    assert a.expressions == b.expressions
