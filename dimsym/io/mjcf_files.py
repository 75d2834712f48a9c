"""MJCF files read safely: the compiled model, its includes and assets, bounded.

An MJCF file is untrusted: before MuJoCo compiles it, every file it names (includes, meshes,
textures, asset folders) must be a regular file inside the model's folder, the includes at
most MAX_INCLUDES files nested MAX_INCLUDE_DEPTH deep, and what MuJoCo would allocate on a
file's word (generated textures, height fields, its arena, keyframes, user numbers, the
bodies and elements of nested `<replicate>`s multiplied out) bounded, so that no file makes
the compile hang or exhaust memory; MuJoCo's own errors become InputErrors.
"""
from __future__ import annotations

import math
import os
import re
import sys
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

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
    warnings: list[str] = []
    before = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(warnings.append)  # said in dimsym's message, not printed by MuJoCo
    try:
        model = mujoco.MjModel.from_xml_path(str(path))
    except ValueError as exc:
        raise InputError(str(path), None, f"MuJoCo cannot compile it: {str(exc).strip()}".replace("\n", " ")) from None
    finally:
        mujoco.set_mju_user_warning(before)
    _check_finite(model, str(path), warnings)
    for text in warnings:
        print(f"dimsym: note: {path}: MuJoCo: {text}", file=sys.stderr)
    return model


FINITE_FIELDS = (("body", "body_pos", "pos"), ("body", "body_quat", "orientation"),
                 ("body", "body_ipos", "inertial pos"), ("body", "body_iquat", "inertial orientation"),
                 ("body", "body_mass", "mass"),
                 ("body", "body_inertia", "inertia"), ("joint", "jnt_pos", "pos"), ("joint", "jnt_axis", "axis"),
                 ("joint", "qpos0", "ref"), ("site", "site_pos", "pos"), ("site", "site_quat", "orientation"),
                 ("equality", "eq_data", "data"))  # the compiled numbers the reading uses, by element


def _check_finite(model, path: str, warnings: list[str]) -> None:
    """A NaN or inf among the compiled numbers the reading uses (a `pos="0 0 nan"`) is an input
    error naming the element, and so is a NaN MuJoCo warned of and replaced (its line named)."""
    import mujoco

    kinds = {"body": mujoco.mjtObj.mjOBJ_BODY, "joint": mujoco.mjtObj.mjOBJ_JOINT, "site": mujoco.mjtObj.mjOBJ_SITE,
             "equality": mujoco.mjtObj.mjOBJ_EQUALITY}
    for element, field, what in FINITE_FIELDS:
        values = np.asarray(getattr(model, field), dtype=float)
        bad = np.flatnonzero(~np.isfinite(values.reshape(len(values), -1)).all(axis=1)) if values.size else []
        if field == "qpos0":  # an entry of qpos, in its joint (a ball's four, a free joint's seven)
            bad = np.searchsorted(model.jnt_qposadr, bad, side="right") - 1
        if len(bad):
            name = mujoco.mj_id2name(model, kinds[element], int(bad[0])) or f"number {bad[0]}"
            raise InputError(path, f"{element}[{name}]", f"its {what} is not finite; expected finite numbers")
    if any("NaN" in text for text in warnings):  # MuJoCo compiles some (a geom's mass="nan": from its density)
        line = next((k for k, text in enumerate(Path(path).read_text(errors="replace").splitlines(), 1)
                     if re.search(r'=\s*"[^"]*\bnan\b', text, re.IGNORECASE)), None)
        raise InputError(path, "a number", "a NaN, which MuJoCo would replace (it warns: it contains a 'NaN'); "
                                           "expected finite numbers", line=line)


MAX_INCLUDES = 64  # files an MJCF may include, its includes' includes counted
MAX_INCLUDE_DEPTH = 8
MAX_PIXELS = 2 ** 24  # a generated texture's width x height, a height field's nrow x ncol
MAX_MEMORY = 2 ** 28  # bytes of MuJoCo's arena a model may ask for (<size memory=...>)
MAX_KEYS = 1000  # <size nkey>: keyframes MuJoCo allocates (each a whole state; 200000 take minutes)
MAX_USER = 64  # <size nuser_body, nuser_jnt, ...>: user numbers MuJoCo allocates per element
MAX_USERDATA = MAX_MEMORY // 8  # <size nuserdata>: numbers of MuJoCo's data, as many bytes as its arena
MAX_MODEL_BODIES = 1000  # bodies of the model, replicates multiplied out: five times the rows the analysis takes
MAX_REPLICATED = 100_000  # elements <replicate> may add (nested replicates multiply)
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
    kept, pending, seen, total = [], [(path, 0, 1, path)], 0, 0
    made = {"bodies": 0, "added": 0}  # bodies of the model and elements replicates add, multiplied out
    while pending:
        current, depth, copies, replicating = pending.pop()  # replicating: the file of the replicates around it
        seen += 1
        if seen > MAX_INCLUDES + 1 or depth > MAX_INCLUDE_DEPTH:
            raise InputError(str(current), "include", f"expected at most {MAX_INCLUDES} included files, nested at "
                                                      f"most {MAX_INCLUDE_DEPTH} deep (an include that includes "
                                                      "itself?)")
        root_element, size = _xml_root(current)
        total += size
        if total > MAX_SIZE:
            raise InputError(str(current), "include", f"the model's files hold more than {MAX_SIZE} bytes in all")
        for element, k in _multiplied(root_element, copies):
            _count_made(current if k > copies or copies == 1 else replicating, element, k, made)
            if element.tag == "model" and element.get("file") is not None:
                raise InputError(str(current), "model.file", "asset models (<model file=...>, <attach>) are not "
                                                             "read; write the model's bodies into the file")
            if element.tag == "include" and element.get("file") is not None:
                pending.append((_inside(folder, [root, current.parent], element.get("file"), str(current),
                                        "include.file"), depth + 1, k, current if k > copies else replicating))
            elif any(a.startswith("file") or a in ASSET_DIRS for a in element.attrib) or element.tag in SIZED:
                kept.append((current, element))
    return kept


SIZED = {"texture": ("width", "height"), "hfield": ("nrow", "ncol"), "size": ()}
COPIES_CAP = 10 ** 12  # multiplied counts are held below this (beyond every bound, never a huge integer)


def _multiplied(root, copies: int):
    """Each element of a file in document order with the number of copies MuJoCo makes of it:
    `copies` (the file's own, from replicates around its include) times the counts of the
    `<replicate>` elements around it."""
    pending = [(root, copies)]
    while pending:
        element, k = pending.pop()
        yield element, k
        inner = min(k * _integers(element.get("count"))[0], COPIES_CAP) if element.tag == "replicate" else k
        pending.extend((child, inner) for child in reversed(element))


def _integers(text: str | None) -> list[int]:
    """The whole numbers of an attribute (1 where absent or unreadable: MuJoCo refuses those itself)."""
    try:
        values = [max(0, int(v)) for v in (text or "").split()]
    except ValueError:
        return [1]
    return values or [1]


def _count_made(current: Path, element, k: int, made: dict[str, int]) -> None:
    """Count the bodies (a `<flexcomp>` makes one a point) and replicated elements this element
    makes, refusing a model that would make more than MuJoCo should compile for an analysis."""
    made["added"] += k - 1 if k > 1 else 0
    if made["added"] > MAX_REPLICATED:
        raise InputError(str(current), "replicate.count", f"the replicates would add more than {MAX_REPLICATED} "
                                                          "elements (nested counts multiply); expected fewer")
    points = math.prod(_integers(element.get("count"))) if element.tag == "flexcomp" else 1
    made["bodies"] += k * points if element.tag in ("body", "flexcomp") else 0
    if made["bodies"] > MAX_MODEL_BODIES:
        key = "flexcomp.count" if element.tag == "flexcomp" else "replicate.count" if k > 1 else "body"
        raise InputError(str(current), key, f"the model would have more than {MAX_MODEL_BODIES} bodies (replicates "
                                            "multiplied out, a flexcomp's points counted); dimsym analyses a few "
                                            "hundred at most")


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
    if element.tag == "size":
        _bounded_size(current, element)
    if element.tag == "size" and element.get("memory") is not None:
        text = element.get("memory").strip()
        scale = {"K": 2 ** 10, "M": 2 ** 20, "G": 2 ** 30, "T": 2 ** 40}.get(text[-1:].upper(), 1)
        try:
            memory = float(text[:-1] if scale > 1 else text) * scale
        except ValueError:
            return
        if memory > MAX_MEMORY:
            raise InputError(str(current), "size.memory", f"expected at most {MAX_MEMORY // 2 ** 20}M, got {text}")


def _bounded_size(current: Path, element) -> None:
    """Refuse `<size>` counts that make MuJoCo allocate (and fill) more than an analysis needs:
    keyframes, user numbers per element, user data."""
    bounds = {"nkey": MAX_KEYS, "nuserdata": MAX_USERDATA}
    for attribute, text in element.attrib.items():
        bound = bounds.get(attribute, MAX_USER if attribute.startswith("nuser_") else None)
        if bound is not None and _integers(text)[0] > bound:
            raise InputError(str(current), f"size.{attribute}", f"expected at most {bound}, got {text.strip()}")


def _xml_root(path: Path) -> tuple[ET.Element, int]:
    """The root element of one (untrusted) XML file of the model and its size: bounded, no DTD,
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
        return ET.fromstring(text), len(text)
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
