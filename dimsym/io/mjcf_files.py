"""MJCF files read safely: the compiled model, its includes and assets, bounded.

An MJCF file is untrusted: before MuJoCo compiles it, every file it names (includes, meshes,
textures, asset folders) must be a regular file inside the model's folder, the includes at
most MAX_INCLUDES files nested MAX_INCLUDE_DEPTH deep, and what MuJoCo would allocate on a
file's word (generated textures, height fields, its arena) bounded; MuJoCo's own errors
become InputErrors.
"""
from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING

from ..errors import InputError
from .convert import MAX_SIZE

if TYPE_CHECKING:
    import xml.etree.ElementTree as ET


def import_mujoco():
    try:
        import mujoco
    except ModuleNotFoundError:
        raise InputError(None, None, "reading MJCF needs the mujoco package: pip install 'dimsym[mjcf]'") from None
    return mujoco


def compile_model(path: str | Path):
    """The compiled MuJoCo model of an MJCF file (size-limited; MuJoCo's errors as InputError)."""
    mujoco, path = import_mujoco(), Path(path)
    try:
        size = path.stat().st_size
    except OSError as exc:
        raise InputError(str(path), None, f"cannot read the file ({exc.strerror})") from None
    if not path.is_file():
        raise InputError(str(path), None, "expected a regular file (not a device, pipe or folder)")
    if size > MAX_SIZE:
        raise InputError(str(path), None, f"the file is {size} bytes; expected at most {MAX_SIZE}")
    _check_file_references(path)
    try:
        return mujoco.MjModel.from_xml_path(str(path))
    except ValueError as exc:
        raise InputError(str(path), None, f"MuJoCo cannot compile it: {str(exc).strip()}".replace("\n", " ")) from None


MAX_INCLUDES = 64  # files an MJCF may include, its includes' includes counted
MAX_INCLUDE_DEPTH = 8
MAX_PIXELS = 2 ** 24  # a generated texture's width x height, a height field's nrow x ncol
MAX_MEMORY = 2 ** 28  # bytes of MuJoCo's arena a model may ask for (<size memory=...>)
ASSET_DIRS = ("meshdir", "texturedir", "assetdir")


def _check_file_references(path: Path) -> None:
    """MuJoCo reads every file an MJCF names (`<include>`, meshes, textures, height fields):
    an untrusted model may name only regular files of bounded size inside its own folder, so it
    can neither read elsewhere on the machine nor hang on a device such as /dev/zero. Includes
    are followed (MuJoCo resolves them from the main file's folder, then the including file's;
    `meshdir`/`texturedir`/`assetdir` from the main file's) to MAX_INCLUDE_DEPTH, at most
    MAX_INCLUDES files and MAX_SIZE bytes in all; what MuJoCo would allocate on a file's word
    (generated textures, height fields, its arena) is bounded too."""
    root = Path(os.path.abspath(path)).parent  # the folder MuJoCo resolves from: the path's, as given
    folder = root.resolve()
    elements = _model_elements(path, root, folder)
    dirs = [root] + [_inside_folder(folder, root / value, str(current), f"{element.tag}.{attribute}", value)
                     for current, element in elements for attribute in ASSET_DIRS
                     if (value := element.get(attribute)) is not None]
    for current, element in elements:
        _bounded_allocation(current, element)
        for attribute, name in element.attrib.items():
            if attribute.startswith("file") and element.tag != "include":
                _inside(folder, dirs, name, str(current), f"{element.tag}.{attribute}")


def _model_elements(path: Path, root: Path, folder: Path) -> list[tuple[Path, ET.Element]]:
    """(file, element) of every element that names a file or folder or sizes an allocation,
    in the main file and every file it includes."""
    kept, pending, seen, total = [], [(path, 0)], 0, 0
    while pending:
        current, depth = pending.pop()
        seen += 1
        if seen > MAX_INCLUDES + 1 or depth > MAX_INCLUDE_DEPTH:
            raise InputError(str(current), "include", f"expected at most {MAX_INCLUDES} included files, nested at "
                                                      f"most {MAX_INCLUDE_DEPTH} deep (an include that includes "
                                                      "itself?)")
        elements, size = _xml_elements(current)
        total += size
        if total > MAX_SIZE:
            raise InputError(str(current), "include", f"the model's files hold more than {MAX_SIZE} bytes in all")
        for element in elements:
            if element.tag == "model" and element.get("file") is not None:
                raise InputError(str(current), "model.file", "asset models (<model file=...>, <attach>) are not "
                                                             "read; write the model's bodies into the file")
            if element.tag == "include" and element.get("file") is not None:
                pending.append((_inside(folder, [root, current.parent], element.get("file"), str(current),
                                        "include.file"), depth + 1))
            elif any(a.startswith("file") or a in ASSET_DIRS for a in element.attrib) or element.tag in SIZED:
                kept.append((current, element))
    return kept


SIZED = {"texture": ("width", "height"), "hfield": ("nrow", "ncol"), "size": ()}


def _bounded_allocation(current: Path, element) -> None:
    """Refuse what would make MuJoCo allocate beyond MAX_PIXELS or MAX_MEMORY on a file's word."""
    if element.tag in ("texture", "hfield"):
        a, b = (element.get(k, "0") for k in SIZED[element.tag])
        try:
            pixels = int(float(a)) * int(float(b))
        except ValueError:
            return  # MuJoCo refuses it itself
        if pixels > MAX_PIXELS:
            raise InputError(str(current), f"{element.tag}.{'/'.join(SIZED[element.tag])}",
                             f"expected at most {MAX_PIXELS} entries, got {a} x {b}")
    if element.tag == "size" and element.get("memory") is not None:
        text = element.get("memory").strip()
        scale = {"K": 2 ** 10, "M": 2 ** 20, "G": 2 ** 30, "T": 2 ** 40}.get(text[-1:].upper(), 1)
        try:
            memory = float(text[:-1] if scale > 1 else text) * scale
        except ValueError:
            return
        if memory > MAX_MEMORY:
            raise InputError(str(current), "size.memory", f"expected at most {MAX_MEMORY // 2 ** 20}M, got {text}")


def _xml_elements(path: Path) -> tuple[list, int]:
    """The elements of one (untrusted) XML file of the model and its size: bounded, no DTD,
    well-formed."""
    import xml.etree.ElementTree as ET
    with open(path, "rb") as file:
        text = file.read(MAX_SIZE + 1)
    if len(text) > MAX_SIZE:
        raise InputError(str(path), None, f"the file is over {MAX_SIZE} bytes; expected at most that")
    if b"\0" in text:
        raise InputError(str(path), None, "expected a UTF-8 (or ASCII) XML file")
    if b"<!DOCTYPE" in text.upper() or b"<!ENTITY" in text.upper():
        raise InputError(str(path), None, "DOCTYPE and ENTITY declarations are refused (untrusted XML)")
    try:
        return list(ET.fromstring(text).iter()), len(text)
    except ET.ParseError as exc:
        raise InputError(str(path), None, f"not a valid XML file ({exc})") from None


def _inside(folder: Path, bases: list[Path], name: str, where: str, key: str) -> Path:
    """The file `name` as MuJoCo may resolve it against each of `bases` (in that order): every
    reading, symbolic links followed, must be inside `folder`, and those that exist regular
    files of at most MAX_SIZE bytes; the first that exists is the one MuJoCo reads."""
    found = []
    for base in bases:
        target = _inside_folder(folder, base / name, where, key, name)
        if target.exists():
            found.append(base / name if target.is_file() and target.stat().st_size <= MAX_SIZE else None)
    if not found or None in found:
        raise InputError(where, key, f"{name!r}: expected a regular file of at most {MAX_SIZE} bytes inside the "
                                     "model's folder")
    return found[0]  # type: ignore[return-value]  # None refused above; as MuJoCo names it: an include's own includes resolve from its folder so named


def _inside_folder(folder: Path, target: Path, where: str, key: str, name: str) -> Path:
    resolved = target.resolve()
    if resolved != folder and folder not in resolved.parents:
        raise InputError(where, key, f"{name!r}: expected a file or folder inside the model's folder")
    return resolved
