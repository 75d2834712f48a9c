"""Which constants a weight changes with: each constant moved alone (or several together),
the weights compared with those before the move."""
from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ...numeric.geometry import UNDRAWABLE, Geometry, prefetch

GOLDEN = (5 ** 0.5 - 1) / 2  # steps of moved_by: k * GOLDEN mod 1 never repeats


def relevant_constants(geometry: Geometry, beta_nominal: np.ndarray, beta_at: Callable[[dict], np.ndarray],
                       names: set[str] | None = None) -> dict[str, np.ndarray]:
    """For each named constant (of `names`, default all), a mask of the weights that change
    when it alone changes."""
    probed = [n for n in geometry.values if names is None or n in names]
    if len(probed) > 1:
        prefetch(beta_at, (_moved(geometry, [n]) for n in probed))
    return {n: moved_by(geometry, beta_nominal, beta_at, [n]) for n in probed}


def _moved(geometry: Geometry, names) -> dict[str, float]:
    """The geometry with the constants `names` moved, each by its own step (equal steps could
    keep a ratio of two lengths)."""
    g = dict(geometry.values)
    for k, name in enumerate(sorted(names)):
        step = 0.1 + 0.1 * (k * GOLDEN % 1)  # no two alike (k % 7 kept L_k / L_k+7)
        g[name] = g[name] * (1 + step) if name in geometry.lengths and g[name] != 0 else g[name] + step
    return g


def moved_by(geometry: Geometry, beta_nominal: np.ndarray, beta_at: Callable[[dict], np.ndarray],
             names) -> np.ndarray:
    """A mask of the weights that change when the constants `names` change together (_moved);
    all True where that geometry cannot be drawn (cannot tell)."""
    try:
        b = beta_at(_moved(geometry, names))
    except UNDRAWABLE:
        return np.ones_like(beta_nominal, dtype=bool)
    return np.abs(b - beta_nominal) > 1e-7 * np.maximum(np.abs(beta_nominal), np.abs(b))
