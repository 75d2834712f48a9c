"""Optional: the singular value spectrum of the base regressor as a PNG (needs matplotlib,
the `plot` extra; imported only when a plot is asked for)."""
from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from ..errors import InputError

if TYPE_CHECKING:
    from ..types import Result


def plot_spectrum(result: Result, path: Path, protected: tuple[Path, ...] = ()) -> None:
    """Both spectra (unscaled and with unit-norm columns) on a log scale, one point per singular value."""
    idf = result.identifiability
    if idf is None:
        raise InputError(str(path), None, "no identifiability numbers to plot (analyze with identifiability=True)")
    if any(path.resolve() == p.resolve() for p in protected) or (path.exists() and path.suffix.lower() != ".png"):
        raise InputError(str(path), None, "refusing to write a plot over a file that is not a PNG")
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
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
