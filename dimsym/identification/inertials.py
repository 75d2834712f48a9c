"""The inertials a URDF or MJCF file gives, on the mechanism's rows: the prior of the
feasible fit, and the map from the file's links (bodies) to the rows that carry them, which
the export writes back through.

Why a map: the importers lump a link below a `fixed` joint (an MJCF body without a joint)
into the row of its parent (urdf.py, mjcf.py), so that row's standard parameters are those
of the rigid union. Each link is placed here in the frame of its carrier row, walking the
file as the importer does (the same names, the same composite placements); a link whose
carrier is the fixed base carries nothing that moves.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..io.convert import origin_transform, unique_names
from ..io.urdf import urdf_inertial
from ..numeric.model import transfer
from .feasible import BODY


@dataclass(frozen=True)
class Carried:
    """A link (MJCF body) of the file and the row that carries it: its frame in that row's."""

    link: str
    row: str  # "base": welded to the fixed base
    frame: np.ndarray  # 4x4, the link frame in the row's body frame
    own: bool = False  # the link is its row (not lumped into another)


def standard10(mass: float, com: np.ndarray, inertia_com: np.ndarray, T: np.ndarray) -> np.ndarray:
    """[XX XY XZ YY YZ ZZ MX MY MZ M] about the origin of a frame in which the inertial's frame is T."""
    c = np.asarray(com, dtype=float)
    I_o = np.asarray(inertia_com, dtype=float) + mass * (c @ c * np.eye(3) - np.outer(c, c))
    J, h, m = transfer(T, I_o, mass * c, mass)
    return np.array([J[0, 0], J[0, 1], J[0, 2], J[1, 1], J[1, 2], J[2, 2], *h, m])


# ---------------------------------------------------------------- URDF
def urdf_links(path: str | Path, keep_fixed: bool = False, floating_base: bool = False) -> dict[str, Carried]:
    """Each link of a URDF and the row carrying it (urdf.urdf_document's walk)."""
    from ..io.urdf import UrdfReader, read_xml, tree_order

    root, rd = read_xml(path), UrdfReader(str(path))
    links = [rd.attr(link, "name", "link") for link in root.findall("link")]
    body = dict(zip(links, unique_names(links, taken={"base"}), strict=True))
    rows_in = []
    for element in root.findall("joint"):
        parent, child = (rd.child_attr(element, t, "link", "joint") for t in ("parent", "child"))
        rows_in.append((element, rd.attr(element, "name", "joint"), rd.attr(element, "type", "joint"), parent, child))
    children = {r[4] for r in rows_in}
    top = next(link for link in links if link not in children)
    out = {top: Carried(top, body[top] if floating_base else "base", np.eye(4), floating_base)}
    for element, _, kind, parent, child in tree_order(rows_in, top, rd):
        if kind == "fixed" and not keep_fixed:
            origin = element.find("origin")
            xyz = rd.numbers(None if origin is None else origin.get("xyz"), 3, "origin", (0.0, 0.0, 0.0))
            rpy = rd.numbers(None if origin is None else origin.get("rpy"), 3, "origin", (0.0, 0.0, 0.0))
            above = out[parent]
            out[child] = Carried(child, above.row, above.frame @ origin_transform(xyz, rpy))
        else:
            out[child] = Carried(child, body[child], np.eye(4), True)
    return out


def urdf_prior(path: str | Path, mech, keep_fixed: bool = False, floating_base: bool = False) -> np.ndarray:
    """The standard vector of a URDF's own inertials on the mechanism's rows (NaN where none)."""
    from ..io.urdf import UrdfReader, read_xml

    root, rd = read_xml(path), UrdfReader(str(path))
    carried = urdf_links(path, keep_fixed, floating_base)
    parts = {}
    for element in root.findall("link"):
        found = urdf_inertial(element, rd)
        if found is not None:
            parts.setdefault(carried[element.get("name")].row, []).append(
                standard10(*found, carried[element.get("name")].frame)
            )
    return _vector(mech, parts)


def _vector(mech, parts: dict[str, list[np.ndarray]]) -> np.ndarray:
    """The standard vector with each row's parts summed (NaN for rows without any, and for
    the joint parameters)."""
    names = mech.parameter_names
    phi = np.full(len(names), np.nan)
    for b in mech.bodies:
        if not b.massless and b.name in parts:
            k = names.index(f"XX{b.name}")
            phi[k : k + BODY] = np.sum(parts[b.name], axis=0)
    return phi


# ---------------------------------------------------------------- MJCF
def mjcf_bodies(model, keep_fixed: bool = False, floating_base: bool = False, path: str = "") -> list[Carried]:
    """Each body of a compiled MuJoCo model (index 0..nbody-1) and the row carrying it
    (mjcf.mjcf_document's walk: a body with a joint, or the floating root, is its own row;
    one without is lumped into its parent's row)."""
    import mujoco

    from ..io.mjcf import ModelNames, floating_root, needed_bodies, pose_matrix

    names = ModelNames(model, mujoco)
    root = floating_root(model, names, path, floating_base)
    needed = needed_bodies(model, keep_fixed)
    out = [Carried("", "base", np.eye(4))]
    for b in range(1, model.nbody):
        if model.body_jntnum[b] or b == root or (keep_fixed and b in needed):
            out.append(Carried(names.body[b], names.body[b], np.eye(4), True))
        else:
            above = out[int(model.body_parentid[b])]
            out.append(
                Carried(names.body[b], above.row, above.frame @ pose_matrix(model.body_pos[b], model.body_quat[b]))
            )
    return out


def mjcf_joint_rows(path: str | Path, model, keep_fixed: bool = False, floating_base: bool = False) -> dict[int, str]:
    """The row of each hinge and slide joint's variable (mjcf._body_rows' map)."""
    import mujoco

    from ..io.convert import Symbols
    from ..io.mjcf import HINGE, SLIDE, ModelNames, body_rows, floating_root, needed_bodies

    names = ModelNames(model, mujoco)
    root = floating_root(model, names, str(path), floating_base)
    needed = needed_bodies(model, keep_fixed) | ({root} if root is not None else set())
    _, joint_row = body_rows(model, names, Symbols(False), str(path), needed, root, keep_fixed)
    return {j: row for j, row in joint_row.items() if int(model.jnt_type[j]) in (HINGE, SLIDE)}


def mjcf_prior(path: str | Path, mech, keep_fixed: bool = False, floating_base: bool = False) -> np.ndarray:
    """The standard vector of an MJCF's body inertials (as MuJoCo compiles them) on the rows."""
    from ..io.mjcf import quaternion_rotation
    from ..io.mjcf_files import compile_model

    model = compile_model(path)
    parts = {}
    for b, carried in enumerate(mjcf_bodies(model, keep_fixed, floating_base, str(path))):
        if b == 0 or model.body_mass[b] == 0:
            continue
        R = quaternion_rotation(model.body_iquat[b])
        I_c = R @ np.diag(model.body_inertia[b]) @ R.T
        parts.setdefault(carried.row, []).append(
            standard10(float(model.body_mass[b]), model.body_ipos[b], I_c, carried.frame)
        )
    return _vector(mech, parts)


def file_prior(path: str | Path, mech, **import_options) -> np.ndarray | None:
    """The prior standard vector of a robot file (URDF or MJCF), None for a mechanism file."""
    suffix = Path(path).suffix.lower()
    try:
        if suffix == ".urdf":
            return urdf_prior(
                path, mech, import_options.get("keep_fixed", False), import_options.get("floating_base", False)
            )
        if suffix == ".xml":
            return mjcf_prior(
                path, mech, import_options.get("keep_fixed", False), import_options.get("floating_base", False)
            )
    except ValueError as exc:
        raise InputError(str(path), "inertial", str(exc)) from None
    return None
