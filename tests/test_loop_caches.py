"""The loops' caches change nothing but the time: W at a re-drawn geometry is the same with
them on and off, and the cached nominal configuration closes the loops."""
import numpy as np
import pytest

import dimsym
from dimsym.numeric import loops
from dimsym.numeric.model import build_model
from dimsym.numeric.observation import observe
from dimsym.types import ObservationSpec

from conftest import CASES


@pytest.fixture
def caches():
    yield
    loops.clear_caches()


def test_w_at_a_redrawn_geometry_is_the_same_with_and_without_caches(caches):
    """The re-drawn W after the nominal one (which fills the caches, as analyze does) equals
    the re-drawn W computed with the caches cleared."""
    mech = dimsym.load(CASES / "fourbar.yaml")
    geometry = {k: v * 1.1 for k, v in mech.geometry.items()}
    out = {}
    for cached in (False, True):
        loops.clear_caches()
        if cached:
            observe(mech, None, ObservationSpec(seed=0))
        out[cached] = observe(mech, geometry, ObservationSpec(seed=0))
    assert np.array_equal(out[False], out[True])


def test_the_file_nominal_is_closed_once_and_handed_out_as_copies(caches, monkeypatch):
    mech = dimsym.load(CASES / "fourbar.yaml")
    loops.clear_caches()
    calls = []
    closed = loops.closed_nominal
    monkeypatch.setattr(loops, "closed_nominal", lambda lc: calls.append(1) or closed(lc))
    q1, _ = loops.file_nominal(mech)
    q1[:] = 99.0  # a caller's change must not reach the cache
    q2, _ = loops.file_nominal(mech)
    assert len(calls) == 1 and not np.any(q2 == 99.0)
    lc = loops.LoopConstraints(build_model(mech))
    assert np.linalg.norm(lc.residual(q2)) < loops.RESIDUAL_TOL  # it closes the loops
