"""Optional: the singular value spectrum of the base regressor as a PNG (needs matplotlib,
the `plot` extra; imported only when a plot is asked for)."""
from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

from ..errors import InputError

if TYPE_CHECKING:
    from ..types import Result


def plot_spectrum(result: Result, path: Path, save: Callable) -> None:
    """Both spectra (unscaled and with unit-norm columns) on a log scale, one point per singular
    value, written by `save(figure, path)` (the command line's io.files.save_figure)."""
    idf = result.identifiability
    if idf is None:
        raise InputError(str(path), None, "no identifiability numbers to plot (analyze with identifiability=True)")
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        raise InputError(str(path), None, "plotting needs matplotlib: pip install 'dimsym[plot]'") from None
    fig, ax = plt.subplots(figsize=(6, 3.5))
    k = range(1, len(idf.singular_values) + 1)
    ax.semilogy(k, idf.singular_values, "o-", label=f"W_b (condition {idf.condition:.3g})")
    ax.semilogy(k, idf.scaled_singular_values, "s-", label=f"unit-norm columns (condition {idf.scaled_condition:.3g})")
    ax.set_xlabel("index")
    ax.set_ylabel("singular value")
    ax.set_title(f"{result.mechanism.name}: base regressor, {idf.rows} rows ({idf.observation})")
    ax.legend()
    fig.tight_layout()
    fig.set_dpi(120)
    try:
        save(fig, path)
    finally:
        plt.close(fig)
