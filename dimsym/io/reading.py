"""Bounded reading of a YAML, JSON or TOML file: text -> plain data, and the line of each key.

Files are untrusted: the reader refuses what could exhaust time or memory before the
data reaches the loader. A file must be a regular file of at most MAX_FILE_BYTES, UTF-8
text, nested at most MAX_DEPTH deep, and expand to at most MAX_VALUES values (a result
file of dimsym's, read back: MAX_RESULT_BYTES and MAX_RESULT_VALUES). YAML is
read with the safe loader; an alias (`*name`) may only repeat an earlier value a few
times (MAX_ALIASES, and the expanded document is still bounded), never itself. JSON keys
given twice are refused, as YAML ones are. Only the standard library and PyYAML are
imported here, so a broken file is reported before the heavy imports.
"""
from __future__ import annotations

import json
import math
import re
from pathlib import Path
from typing import Any

import yaml

from ..errors import InputError

MAX_FILE_BYTES = 2 * 1024 * 1024
MAX_DEPTH = 32  # nested mappings/lists
MAX_VALUES = 50_000  # values of the document (YAML: events; aliases expanded)
# A result file is dimsym's own output, read back by `check` and `equiv`: tiago_dual's is 2.1 MiB
# and 38 000 values, a 96-joint chain's about 6 times as many; a chain of MAX_BODIES about 4.5
# times more again. Parsed, 64 MiB of JSON takes a few hundred MiB: still bounded.
MAX_RESULT_BYTES = 64 * 1024 * 1024
MAX_RESULT_VALUES = 2_000_000
MAX_ALIASES = 100
SUFFIXES = (".yaml", ".yml", ".json", ".toml")


def read_text(path: str | Path, max_bytes: int = MAX_FILE_BYTES) -> str:
    """The text of a regular file of at most `max_bytes`, decoded as UTF-8 (a BOM is allowed)."""
    path = Path(path)
    try:
        if not path.is_file():
            what = "it is a folder" if path.is_dir() else "not a regular file" if path.exists() else "no such file"
            raise InputError(str(path), None, f"cannot read the file ({what})")
        with path.open("rb") as f:
            raw = f.read(max_bytes + 1)
    except OSError as exc:
        raise InputError(str(path), None, f"cannot read the file ({exc.strerror or exc})") from None
    if len(raw) > max_bytes:
        raise InputError(str(path), None, f"expected a file of at most {max_bytes // 2**20} MiB")
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = raw[:exc.start].count(b"\n") + 1
        raise InputError(str(path), None, f"expected UTF-8 text; byte 0x{raw[exc.start]:02x} at offset "
                                          f"{exc.start} is not UTF-8 (save the file as UTF-8)", line) from None


def _toml():
    """The TOML reader: the standard library's (Python 3.11 and up), else tomli."""
    try:
        import tomllib
    except ModuleNotFoundError:  # Python < 3.11
        import tomli as tomllib  # type: ignore[no-redef]
    return tomllib


def read_document(path: str | Path, result: bool = False) -> tuple[Any, dict[tuple, int]]:
    """Parse a YAML/JSON/TOML file; returns the data and the line of each key (YAML). A
    `result` file (dimsym's output read back) may be larger: MAX_RESULT_BYTES and
    MAX_RESULT_VALUES instead of MAX_FILE_BYTES and MAX_VALUES."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in SUFFIXES:
        raise InputError(str(path), None, "expected a .yaml, .yml, .json or .toml file")
    most = MAX_RESULT_VALUES if result else MAX_VALUES
    text = read_text(path, MAX_RESULT_BYTES if result else MAX_FILE_BYTES)
    name = suffix[1:].upper().replace("YML", "YAML")
    try:
        if suffix == ".json":
            data = json.loads(text, object_pairs_hook=_no_duplicates(str(path)), parse_constant=_no_constant)
            lines: dict[tuple, int] = {}
        elif suffix == ".toml":
            data, lines = _toml().loads(text), {}
        else:
            data, lines = _yaml_with_lines(text, str(path), most)
    except RecursionError:
        raise InputError(str(path), None, f"expected data nested at most {MAX_DEPTH} deep") from None
    except (yaml.YAMLError, json.JSONDecodeError, ValueError) as exc:
        mark = getattr(exc, "problem_mark", None)
        line = mark.line + 1 if mark is not None else getattr(exc, "lineno", None)
        message = " ".join(str(exc).split())
        raise InputError(str(path), None, f"not a valid {name} file ({_shorten(message, 200)})", line) from None
    _check_size(data, str(path), most)
    return data, lines


def key_text(key: tuple) -> str:
    """A key path as messages name it: bodies[2].theta."""
    out = ""
    for k in key:
        k = k if isinstance(k, int) or re.fullmatch(r"[A-Za-z0-9_]+", str(k)) else _shorten(repr(k), 60)
        out += f"[{k}]" if isinstance(k, int) else (f".{k}" if out else str(k))
    return out


def _shorten(text: str, width: int) -> str:
    return text if len(text) <= width else text[:width] + "..."


def _no_constant(name: str):
    raise ValueError(f"{name} is not a number of the file format's contract")


def _no_duplicates(path: str):
    """A json object hook that refuses a key given twice, as YAML files are checked."""
    def hook(pairs):
        seen = set()
        for k, _ in pairs:
            if k in seen:
                raise InputError(path, _shorten(k, 60), "this key is given twice")
            seen.add(k)
        return dict(pairs)
    return hook


def _check_size(data: Any, path: str, most: int) -> None:
    """Depth and number of values (at most `most`) of parsed data, walked without recursion
    (shared parts counted each time they appear)."""
    count, stack = 0, [(data, 1)]
    while stack:
        value, depth = stack.pop()
        count += 1
        if count > most:
            raise InputError(path, None, f"expected at most {most} values in the file")
        if depth > MAX_DEPTH:
            raise InputError(path, None, f"expected data nested at most {MAX_DEPTH} deep")
        if isinstance(value, dict):
            stack.extend((v, depth + 1) for v in value.values())
        elif isinstance(value, list):
            stack.extend((v, depth + 1) for v in value)
        elif isinstance(value, float) and not math.isfinite(value):
            pass  # refused where a number is expected, with the key


# ---------------------------------------------------------------- YAML
_Loader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)  # libyaml where it is installed: ten times faster


def _check_events(text: str, path: str, most: int) -> None:
    """One streaming pass over the YAML events (no recursion, nothing built): refuses a
    document of more than `most` events, nested deeper than MAX_DEPTH or with more
    than MAX_ALIASES aliases, before anything recursive reads it."""
    depth = aliases = 0
    for count, event in enumerate(yaml.parse(text, Loader=_Loader)):
        line = event.start_mark.line + 1
        if count > most:
            raise InputError(path, None, f"expected at most {most} values in the file (a mechanism has at "
                                         "most a few hundred body rows)", line)
        if isinstance(event, yaml.AliasEvent):
            aliases += 1
            if aliases > MAX_ALIASES:
                raise InputError(path, None, f"expected at most {MAX_ALIASES} YAML aliases (*name)", line)
        elif isinstance(event, yaml.CollectionStartEvent):
            depth += 1
            if depth > MAX_DEPTH:
                raise InputError(path, None, f"expected data nested at most {MAX_DEPTH} deep", line)
        elif isinstance(event, yaml.CollectionEndEvent):
            depth -= 1


def _yaml_with_lines(text: str, path: str, most: int) -> tuple[Any, dict[tuple, int]]:
    _check_events(text, path, most)
    node = yaml.compose(text, Loader=_Loader)
    if node is None:
        return None, {}
    lines = _key_lines(node, path, most)
    return yaml.SafeLoader("").construct_document(node), lines


def _expanded_size(root: yaml.Node, path: str, most: int) -> int:
    """How many values the node graph expands to (an alias counts as a copy; past `most`,
    most + 1), computed once per node without recursion; an alias inside the value it names
    is refused."""
    size: dict[int, int] = {}
    on_path: set[int] = set()
    stack: list[tuple[Any, bool, tuple]] = [(root, False, ())]
    while stack:
        node, children_done, key = stack.pop()
        if isinstance(node, yaml.MappingNode):
            children = [(key + (k.value,), c) for k, v in node.value for c in (k, v)]
        else:
            children = (
                [(key + (i,), c) for i, c in enumerate(node.value)] if isinstance(node, yaml.SequenceNode) else []
            )
        if children_done:
            on_path.discard(id(node))
            size[id(node)] = min(1 + sum(size[id(c)] for _, c in children), most + 1)
            continue
        if id(node) in size:
            continue
        on_path.add(id(node))
        stack.append((node, True, key))
        for child_key, c in children:
            if id(c) in on_path:
                raise InputError(path, key_text(child_key), "a YAML alias refers to the value that contains it",
                                 c.start_mark.line + 1)
            if id(c) not in size:
                stack.append((c, False, child_key))
    return size[id(root)]


def _key_lines(root: yaml.Node, path: str, most: int) -> dict[tuple, int]:
    """The line of every key, walked without recursion; a key given twice, a key that is not
    a plain value, an alias inside itself or an expansion past `most` values is refused."""
    if _expanded_size(root, path, most) > most:
        raise InputError(path, None, f"expected at most {most} values in the file "
                                     "(YAML aliases expand to copies)")
    lines: dict[tuple, int] = {}
    stack: list[tuple[Any, tuple]] = [(root, ())]
    while stack:
        node, key = stack.pop()
        lines.setdefault(key, node.start_mark.line + 1)
        if isinstance(node, yaml.MappingNode):
            seen = set()
            for k, v in node.value:
                if not isinstance(k, yaml.ScalarNode):
                    raise InputError(path, key_text(key) or None, "expected plain keys (names), got a list or "
                                                                  "mapping as a key", k.start_mark.line + 1)
                if k.value in seen:
                    raise InputError(path, key_text(key + (k.value,)), "this key is given twice",
                                     k.start_mark.line + 1)
                seen.add(k.value)
                stack.append((v, key + (k.value,)))
        elif isinstance(node, yaml.SequenceNode):
            stack.extend((v, key + (i,)) for i, v in enumerate(node.value))
    return lines
