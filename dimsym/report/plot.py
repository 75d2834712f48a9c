"""Optional: the singular value spectrum of the base regressor as a PNG (needs matplotlib,
the `plot` extra; imported only when a plot is asked for)."""
from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import TYPE_CHECKING

from ..errors import InputError

if TYPE_CHECKING:
    from ..types import Result

SOFTWARE = "dimsym"  # the PNG's Software text: io.files.written_by_dimsym knows dimsym's plots by it


def save_figure(fig, path: Path) -> None:
    """A matplotlib figure as a PNG marked as dimsym's (Software text), written atomically (a
    temporary file beside it, then renamed). The command line checks the path first
    (io.files.check_output: not over an input, a folder, or a file dimsym did not write)."""
    from ..version import __version__

    path = Path(os.path.realpath(path)) if path.is_symlink() else path  # the file a link names, as atomic_write
    temp = None
    try:
        path.parent.mkdir(parents=True, exist_ok=True)  # check_output has found it can be created
        fd, temp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
        os.close(fd)
        fig.savefig(temp, format="png", metadata={"Software": f"{SOFTWARE} {__version__}"})
        mask = os.umask(0o022)
        os.umask(mask)
        os.chmod(temp, 0o666 & ~mask)  # as a new file gets (the temporary file's own is 0600)
        os.replace(temp, path)
    except OSError as exc:
        raise InputError(str(path), None, f"cannot write the plot ({exc.strerror or exc})") from None
    finally:
        if temp is not None and os.path.exists(temp):
            os.unlink(temp)


def plot_spectrum(result: Result, path: Path) -> None:
    """Both spectra (unscaled and with unit-norm columns) on a log scale, one point per singular value."""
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
        save_figure(fig, path)
    finally:
        plt.close(fig)
