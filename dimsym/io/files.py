"""Writing outputs: atomically (temp file + os.replace), and never over a file dimsym did not write."""
from __future__ import annotations

import os
import tempfile
from pathlib import Path

from ..errors import InputError

MARKERS = ('"generator": "dimsym', "<!-- written by dimsym -->", "% written by dimsym")
SOFTWARE = "dimsym"  # the Software text of a PNG save_figure writes ("dimsym VERSION"): dimsym's plots are known by it
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
PNG_MARKER = b"tEXtSoftware\x00" + SOFTWARE.encode() + b" "  # that text chunk (before the image data)


def written_by_dimsym(path: Path) -> bool:
    """True when the file starts like one of dimsym's reports, or is a PNG save_figure wrote."""
    with path.open("rb") as f:  # the head only: the file may be large
        head = f.read(4096)
    if head.startswith(PNG_SIGNATURE):
        return PNG_MARKER in head
    return any(m in head[:400].decode("utf-8", errors="replace") for m in MARKERS)


def atomic_write(path: Path, text: str) -> None:
    """Write text so that a reader (or a killed process) sees the old file or the new, never half
    (replace_atomically)."""
    def write(temp: str) -> None:
        with open(temp, "w") as f:
            f.write(text)
    replace_atomically(path, write)


def save_figure(fig, path: Path) -> None:
    """A matplotlib figure as a PNG marked as dimsym's (its Software text), written atomically;
    an OSError is an input error naming the path. The command line checks the path first
    (check_output: not over an input, a folder, or a file dimsym did not write)."""
    from ..version import __version__

    try:
        replace_atomically(path, lambda temp: fig.savefig(temp, format="png",
                                                          metadata={"Software": f"{SOFTWARE} {__version__}"}))
    except OSError as exc:
        raise InputError(str(path), None, f"cannot write the plot ({exc.strerror or exc})") from None


def replace_atomically(path: Path, write) -> None:
    """`write(temporary path)`, then the temporary file renamed over `path`: a reader (or a killed
    process) sees the old file or the new. Through a symbolic link, the file it names (the link
    stays); the folder made where missing; the permissions the umask gives a new file (the
    temporary file's own 0600 made every report private)."""
    path = Path(os.path.realpath(path)) if path.is_symlink() else path
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, temp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    try:
        write(temp)
        os.chmod(temp, 0o666 & ~_umask())
        os.replace(temp, path)
    except BaseException:
        os.unlink(temp)
        raise


def _umask() -> int:
    """The process's umask (read by setting it, then set back)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def check_output(path: Path, protected: tuple[Path, ...] = ()) -> None:
    """Refuse a report path that cannot be written (said before any work): which and why."""
    try:
        path.resolve()
    except (RuntimeError, OSError) as exc:  # a symbolic link loop
        raise InputError(str(path), None, f"cannot be resolved ({exc})") from None
    if any(path.resolve() == p.resolve() for p in protected):
        raise InputError(str(path), None, "refusing to write a report over an input file")
    if path.is_dir():
        raise InputError(str(path), None, "is a folder; expected a file name for the report")
    if path.exists():
        try:
            ours = written_by_dimsym(path)
        except OSError as exc:
            raise InputError(str(path), None, f"cannot read the existing file ({exc.strerror or exc})") from None
        if not ours:
            raise InputError(str(path), None, "exists and was not written by dimsym; not overwriting it "
                                              "(remove it or choose another name)")
    check_folder(path.parent, str(path))


def check_folder(folder: Path, what: str) -> None:
    """The folder is writable, or the nearest existing one above it is (it will be created)."""
    existing = folder
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    if not existing.is_dir():
        raise InputError(what, None, f"cannot be created: {existing} is not a folder")
    try:  # a real probe: access bits say nothing for root, nor on a read-only file system
        tempfile.TemporaryFile(dir=existing).close()
    except OSError as exc:
        raise InputError(what, None, f"cannot be written: the folder {existing} is not writable "
                                     f"({exc.strerror or exc})") from None


def write_output(path: Path, text: str, protected: tuple[Path, ...] = ()) -> None:
    """Write a report atomically; an existing file is replaced only if dimsym wrote it."""
    check_output(path, protected)
    try:
        atomic_write(path, text)
    except OSError as exc:
        raise InputError(str(path), None, f"cannot write the report ({exc.strerror or exc})") from None
