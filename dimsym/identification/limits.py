"""Joint limits (position, velocity, acceleration) of a mechanism's actuated coordinates.

They bound the excitation trajectories of `dimsym excite` (excite.py). Each of the three
limits of each actuated joint comes from the first of:
1. the file: a URDF joint's `<limit lower upper velocity>` (a `continuous` joint has no
   position limits; a velocity of 0 or less, which some files write for "unset", counts as
   absent), an MJCF hinge or slide joint's `range` when the joint is limited (minus its
   `qpos0`: dimsym's q is qpos - qpos0), a mechanism file's optional `limits` section
   (docs/FORMAT.md);
2. the value given as an option (the command line's --position-limit, --velocity-limit,
   --acceleration-limit), for every joint the file gives none;
3. DEFAULTS, by joint kind.
Neither URDF nor MJCF has acceleration limits, so those come from 2 or 3. A position limit
given as a number P (option or default) is the range q0 - P .. q0 + P around the row's q0.
A spherical joint has no one range (MuJoCo's ball `range` is a cone): it gets none.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..errors import InputError

if TYPE_CHECKING:
    from ..io.mechanism import Mechanism

KINDS = ("position", "velocity", "acceleration")
# per joint kind: half-range of q around q0 (rad or m), speed (rad/s or m/s), acceleration (rad/s^2 or m/s^2)
DEFAULTS = {"revolute": {"position": math.pi, "velocity": 2.0, "acceleration": 5.0},
            "prismatic": {"position": 0.5, "velocity": 0.5, "acceleration": 2.0}}
MAX_LIMIT = 1e6  # in size, any limit


@dataclass(frozen=True)
class JointLimits:
    """The limits of one actuated coordinate and where each came from (file | option | default)."""
    lower: float
    upper: float
    velocity: float
    acceleration: float
    sources: tuple[str, str, str]  # of position, velocity, acceleration

    def to_dict(self) -> dict:
        return {"position": [self.lower, self.upper], "velocity": self.velocity, "acceleration": self.acceleration,
                "source": dict(zip(KINDS, self.sources, strict=True))}


def joint_limits(path: str | Path, mech: Mechanism, given: dict[str, float | None] | None = None
                 ) -> dict[str, JointLimits]:
    """The limits of every actuated body of `mech` (read from `path`), see the module doc;
    `given` maps position/velocity/acceleration to the value asked for joints without one."""
    suffix = Path(path).suffix.lower()
    if suffix == ".urdf":
        found = _urdf_limits(path)
    elif suffix == ".xml":
        found = _mjcf_limits(path)
    else:
        found = _section_limits(path, mech)
    given = given or {}
    out = {}
    for name in mech.actuated:
        body = mech.body(name)
        if body.joint != "spherical":  # no one range (MuJoCo's is a cone): dimsym excite refuses it
            out[name] = _resolved(found.get(name, {}), body.joint, body.q0, given)
    return out


def _resolved(found: dict, joint: str, q0: float, given: dict) -> JointLimits:
    """One joint's limits: the file's, else the option's, else the default (module doc)."""
    values, sources = {}, []
    for kind in KINDS:
        if kind in found:
            values[kind], source = found[kind], "file"
        elif given.get(kind) is not None:
            values[kind], source = given[kind], "option"
        else:
            values[kind], source = DEFAULTS[joint][kind], "default"
        sources.append(source)
    position = values["position"]
    lower, upper = position if isinstance(position, tuple) else (q0 - position, q0 + position)
    return JointLimits(float(lower), float(upper), float(values["velocity"]), float(values["acceleration"]),
                       tuple(sources))


# ---------------------------------------------------------------- mechanism files
def _section_limits(path: str | Path, mech: Mechanism) -> dict[str, dict]:
    """The `limits` section of a mechanism file: {body: {position: [lo, hi], velocity, acceleration}}."""
    from ..io.reading import read_document
    data, lines = read_document(path)
    raw = data.get("limits") if isinstance(data, dict) else None
    if raw is None:
        return {}
    name = str(path)

    def where(*key) -> tuple[str, int | None]:
        """The key as an error names it, and its line (YAML)."""
        return ".".join(map(str, ("limits",) + key)), lines.get(("limits",) + key)

    if not isinstance(raw, dict):
        raise InputError(name, "limits", "expected a mapping of actuated body names to their limits",
                         lines.get(("limits",)))
    out = {}
    for body, entry in raw.items():
        key, line = where(body)
        if str(body) not in mech.actuated:
            raise InputError(name, key, f"expected the name of an actuated body ({', '.join(mech.actuated)})", line)
        if not isinstance(entry, dict) or not entry or set(entry) - set(KINDS):
            raise InputError(name, key, "expected a mapping with position: [lower, upper], velocity, acceleration "
                                        f"(any of them), got {str(entry)[:60]!r}", line)
        out[str(body)] = {kind: _section_value(entry[kind], kind, name, where(body, kind)) for kind in entry}
    return out


def _section_value(value: Any, kind: str, name: str, where: tuple[str, int | None]) -> Any:
    """A limit of a `limits` section: a range [lower < upper], or a positive number."""
    if kind == "position":
        if not isinstance(value, list) or len(value) != 2:
            raise InputError(name, where[0], f"expected [lower, upper], got {str(value)[:60]!r}", where[1])
        lower, upper = (_number(v, name, where) for v in value)
        if not lower < upper:
            raise InputError(name, where[0], f"expected lower < upper, got [{lower:g}, {upper:g}]", where[1])
        return lower, upper
    number = _number(value, name, where)
    if number <= 0:
        raise InputError(name, where[0], f"expected a number > 0, got {number:g}", where[1])
    return number


def _number(value: Any, name: str, where: tuple[str, int | None]) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not abs(value) <= MAX_LIMIT:
        raise InputError(name, where[0], f"expected a finite number of size at most {MAX_LIMIT:g}, got "
                                         f"{str(value)[:40]!r}", where[1])
    return float(value)


# ---------------------------------------------------------------- robot files
def _urdf_limits(path: str | Path) -> dict[str, dict]:
    """Each moving joint's `<limit>`, under the name of its child link's row (urdf.py's naming)."""
    from ..io.convert import unique_names
    from ..io.urdf import read_xml
    root, name = read_xml(path), str(path)
    links = [link.get("name", "") for link in root.findall("link")]
    body = dict(zip(links, unique_names(links, taken={"base"}), strict=True))
    out = {}
    for joint in root.findall("joint"):
        kind, child, limit = joint.get("type"), joint.find("child"), joint.find("limit")
        if kind not in ("revolute", "prismatic", "continuous") or child is None or limit is None:
            continue
        where = f"joint[{joint.get('name')}].limit"
        entry = {}
        lower, upper, velocity = (_attribute(limit, a, name, where) for a in ("lower", "upper", "velocity"))
        if kind != "continuous" and lower is not None and upper is not None:
            if not lower < upper:
                raise InputError(name, where, f"expected lower < upper, got {lower:g} and {upper:g}")
            entry["position"] = (lower, upper)
        if velocity is not None and velocity > 0:
            entry["velocity"] = velocity
        if child.get("link") in body:
            out[body[child.get("link")]] = entry
    return out


def _attribute(element, attribute: str, name: str, where: str) -> float | None:
    text = element.get(attribute)
    if text is None:
        return None
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not abs(value) <= MAX_LIMIT:
        raise InputError(name, f"{where}.{attribute}", f"expected a finite number of size at most {MAX_LIMIT:g}, "
                                                       f"got {text[:40]!r}")
    return value


def _mjcf_limits(path: str | Path) -> dict[str, dict]:
    """Each limited hinge or slide joint's range minus qpos0, under its row's name (mjcf.py's
    rows, built as `mjcf_document` builds them; a ball joint's range is a cone: not read)."""
    from ..io.convert import Symbols
    from ..io.mjcf import HINGE, SLIDE, ModelNames, body_rows, floating_root, needed_bodies
    from ..io.mjcf_files import compile_model, import_mujoco
    m, name = compile_model(path), str(path)
    names = ModelNames(m, import_mujoco())
    root = floating_root(m, names, name, False)
    needed = needed_bodies(m, False) | ({root} if root is not None else set())
    _, joint_row = body_rows(m, names, Symbols(False), name, needed, root, False)
    out = {}
    for j, row in joint_row.items():
        low, high = (float(x) - float(m.qpos0[m.jnt_qposadr[j]]) for x in m.jnt_range[j])
        if int(m.jnt_type[j]) in (HINGE, SLIDE) and m.jnt_limited[j] and low < high:
            out[row] = {"position": (low, high)}
    return out
