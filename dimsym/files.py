"""Writing outputs: atomically (temp file + os.replace), and never over a file dimsym did not write."""
from __future__ import annotations

import os
import tempfile
from pathlib import Path

from .errors import InputError

MARKERS = ('"generator": "dimsym', "<!-- written by dimsym -->", "% written by dimsym")


def written_by_dimsym(path: Path) -> bool:
    """True when the file starts like one of dimsym's reports."""
    head = path.read_text(errors="replace")[:400]
    return any(m in head for m in MARKERS)


def atomic_write(path: Path, text: str) -> None:
    """Write text so that a reader (or a killed process) sees the old file or the new, never half."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, temp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w") as f:
            f.write(text)
        os.replace(temp, path)
    except BaseException:
        os.unlink(temp)
        raise


def write_output(path: Path, text: str, protected: tuple[Path, ...] = ()) -> None:
    """Write a report atomically; an existing file is replaced only if dimsym wrote it."""
    if any(path.resolve() == p.resolve() for p in protected):
        raise InputError(str(path), None, "refusing to write a report over an input file")
    if path.exists() and not written_by_dimsym(path):
        raise InputError(str(path), None, "exists and was not written by dimsym; not overwriting it "
                                          "(remove it or choose another name)")
    atomic_write(path, text)
