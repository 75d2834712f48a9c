"""Stage 3: model + states -> the stacked observation matrix W, with tau = W phi.

Columns follow `Mechanism.parameter_names`: the inertial parameters of each body
with mass, then IA/FV/FC of each joint that has them. A floating base adds the six
equations of its free-flyer joint (rows of W, no columns). For closed loops every
sample is projected on the actuated coordinates, W = G^T W_tree; couplings of an open
tree are projected the same way, with a constant G.

Two observations (Theorems 2 and 3 of the 1994 MLC paper say they have the same base set):
- `dynamic`: the inverse dynamics at random (q, qd, qdd);
- `hg`: at random q, the upper-triangular entries of the inertia matrix H(q) (reduced to
  G^T H G for loops) and the gravity load tau_g(q) (G^T tau_g), as linear maps of the
  parameters. Armature is inertia (IA_k adds to H_kk); friction is neither, so its rows are
  appended from the samples' velocities (FV qd + FC sign(qd) at each joint) and the base set
  of `hg` is the dynamic one for every mechanism.
A `part` keeps one block of `hg`: `inertia` (the H rows: Theorem 3's MLCs of the inertial
part) or `gravity` (the tau_g rows: what a static identification from poses at rest can reveal,
Theorem 4). Friction has no effect on either part.
"""
from __future__ import annotations

import collections
import dataclasses
import math
import weakref

import numpy as np
import pinocchio as pin

from ..choices import OBSERVATIONS, PARTS
from ..errors import InputError
from ..io.mechanism import Mechanism
from ..types import ObservationSpec
from .model import Model, Samples, build_model

PART_QUANTITY = {"full": "the motion", "inertia": "the inertia matrix", "gravity": "the gravity load"}
TIGHT_SUBTREE = 1.2  # known_split_sample_count: a subtree this far above the whole tree counts for itself
FEWEST_SAMPLES = {"dynamic": 30, "hg": 10}  # hg samples are whole matrices: fewer configurations suffice


def coordinates(model: Model) -> int:
    """The independent coordinates: the actuated ones of a closed loop, every joint of a tree."""
    mech = model.mechanism
    if mech.closures:
        return len(mech.actuated) + (6 if mech.floating else 0)
    return len(model.free_velocities)


def rows_per_sample(model: Model, observation: str = "dynamic", part: str = "full") -> int:
    """Rows one sample adds to W: n torques, or n(n+1)/2 entries of H, n of tau_g and the friction rows."""
    return _rows_of(coordinates(model), model.mechanism, observation, part)


def _rows_of(n: int, mech: Mechanism, observation: str, part: str) -> int:
    """rows_per_sample for n coordinates: all of them, or those that see a subtree."""
    if observation == "dynamic":
        return n
    friction = n if {"FV", "FC"} & set(mech.joint_parameter_kinds) else 0
    return {"full": n * (n + 1) // 2 + n + friction, "inertia": n * (n + 1) // 2, "gravity": n}[part]


def default_sample_count(model: Model, observation: str = "dynamic", part: str = "full") -> int:
    """Enough samples for rows >= 4x columns, at least 30 states (10 configurations for hg),
    and rows >= 2x the columns of each subtree (tightest_subtree)."""
    rows = rows_per_sample(model, observation, part)
    return max(FEWEST_SAMPLES[observation], math.ceil(4 * len(model.mechanism.parameter_names) / rows),
               math.ceil(2 * tightest_subtree(model.mechanism, observation, part)))


def minimum_sample_count(model: Model, observation: str = "dynamic", part: str = "full") -> int:
    """Fewer samples than this (rows < 2x columns, or in the dynamics a subtree seen by fewer
    rows than its columns: tightest_subtree) could hide dependencies in W."""
    return max(math.ceil(2 * len(model.mechanism.parameter_names) / rows_per_sample(model, observation, part)),
               math.ceil(tightest_subtree(model.mechanism) if observation == "dynamic" else 0.0))


def tightest_subtree(mech: Mechanism, observation: str = "dynamic", part: str = "full") -> float:
    """The most columns of a subtree per row of a sample that sees them (subtree_columns_and_rows;
    hg: the entries of H and tau_g between those rows' coordinates), for the sample counts of a
    W whose rank is not known yet: a hand of fingers that mimic one joint is seen by that
    joint's and its ancestors' rows alone, however many rows the rest of the tree adds (a
    finger of 10 links beside a leg of 20 massless joints: 110 columns, the finger's and the
    root's, in 2 rows a state, where the whole tree's count gave 30 states and W rank 70 of
    72; hg: 5 rows a configuration, 10 configurations and rank 50). Kept per mechanism: asked
    at every observation. 0 for closed loops (their rows mix the branches) and for hg's
    inertia part (the one entry of H of a joint next to the base sees its body's ten columns
    at rank one: all columns would overcount there; not covered)."""
    if mech.closures or (observation, part) == ("hg", "inertia"):
        return 0.0
    if id(mech) not in _TIGHTEST:
        _TIGHTEST[id(mech)] = {}
        weakref.finalize(mech, _TIGHTEST.pop, id(mech), None)
    counts = _TIGHTEST[id(mech)]
    if (observation, part) not in counts:
        columns = _rigid_columns(mech, PART_KINDS.get(part) if observation == "hg" else None)
        counts[observation, part] = max((n / _rows_of(rows, mech, observation, part)
                                         for n, rows in subtree_columns_and_rows(mech, columns) if rows), default=0.0)
    return counts[observation, part]


_TIGHTEST: dict[int, dict[tuple[str, str], float]] = {}  # tightest_subtree of each live mechanism, dropped with it
# (asked twice at every observation)
PART_KINDS = {"gravity": ("M", "MX", "MY", "MZ")}  # the columns a part sees, where not all


def _rigid_columns(mech: Mechanism, kinds: tuple[str, ...] | None = None) -> list[int]:
    """The columns of W (of `kinds` only, if given) but the inertial ones of bodies welded to
    another: bodies on fixed joints move as one rigid body with the one they hang from, ten
    columns between them (counting the welded bodies' own would ask for many more samples),
    and none of bodies welded to a fixed base (they do not move)."""
    rigid = {}  # body -> the body it moves with (None: it does not move)
    for b in mech.bodies:  # parents before children
        if b.joint != "fixed" or (b.parent == "base" and mech.floating):
            rigid[b.name] = b.name
        else:
            rigid[b.name] = rigid.get(b.parent)
    kept, seen = [], set()
    for k, (kind, body) in enumerate(mech.parameters):
        if (kinds is not None and kind not in kinds) or rigid[body] is None:
            continue
        if kind in ("IA", "FV", "FC", "FO") or (rigid[body], kind) not in seen:
            kept.append(k)
            seen.add((rigid[body], kind))
    return kept


def known_split_sample_count(model: Model, independent: list[int], observation: str = "dynamic",
                             part: str = "full") -> int:
    """Enough samples where the split is known and only beta is solved for (the re-drawn
    geometries of the symbolic stage): rows >= 1.1x the independent columns plus one sample,
    so that those are well conditioned and a dependent one off their span shows. In the
    dynamics of an open tree, a subtree with TIGHT_SUBTREE times the whole tree's independent
    columns per row of a sample (subtree_columns_and_rows: a hand of mimic fingers under an
    arm) is counted for too, at 1.3x its columns: its nested subtrees are nearly as tight and
    share its rows; at 1.1x such a subtree's beta can be 1e-7 off, the fits' own tolerance
    (docs/speed.md). A subtree as tight as the tree needs nothing more than the tree's count."""
    need = 1.1 * len(independent) / rows_per_sample(model, observation, part)
    tight = tight_subtree_of_split(model, independent, observation, part)
    if tight is not None:
        need = max(need, 1.3 * tight)
    return min(minimum_sample_count(model, observation, part), math.ceil(need) + 1)


def tight_subtree_of_split(model: Model, independent: list[int], observation: str = "dynamic",
                           part: str = "full") -> float | None:
    """The independent columns of a known split per row of a sample, of its tightest subtree
    with TIGHT_SUBTREE times the whole tree's (known_split_sample_count), in the dynamics of an
    open tree; None where there is none (tightest_subtree is the same over all the columns, for
    a W whose split is not known yet)."""
    mech = model.mechanism
    if observation != "dynamic" or mech.closures:
        return None
    whole = len(independent) / rows_per_sample(model, observation, part)
    tight = [n / rows for n, rows in subtree_columns_and_rows(mech, independent) if n / rows >= TIGHT_SUBTREE * whole]
    return max(tight, default=None)


def subtree_columns_and_rows(mech: Mechanism, columns: list[int]) -> list[tuple[int, int]]:
    """For the subtree of each body (children before parents): how many of `columns` the rows
    that see it see, the subtree's and its ancestors' (a body's parameters are in the rows of
    its joint and its ancestors' only), and how many rows of a dynamic sample see it
    (Mechanism.subtree_rows: no other row of W has a column of the subtree)."""
    body_of = [b for _, b in mech.parameters]
    count = collections.Counter(body_of[k] for k in columns)
    above: dict[str, int] = {}  # the columns of a body's ancestors
    for b in mech.bodies:  # parents before children
        above[b.name] = above.get(b.parent, 0) + count[b.parent]
    columns_in: dict[str, int] = collections.defaultdict(int)
    out = []
    for b in reversed(mech.bodies):  # children before parents
        columns_in[b.name] += count[b.name]
        columns_in[b.parent] += columns_in[b.name]
        if columns_in[b.name]:
            out.append((columns_in[b.name] + above[b.name], mech.subtree_rows[b.name]))
    return out


def random_samples(model: Model, n: int, rng: np.random.Generator) -> Samples:
    """Random states of an open tree: revolute q0 + U(-pi, pi), prismatic q0 + U(-L, L), a
    spherical joint a uniformly random orientation, v, a ~ N(0, 1) for the free coordinates. A
    floating base is placed in U(-L, L)^3 with a uniformly random orientation. Coupled joints
    follow their masters, and W is then projected on the free coordinates by the constant G."""
    mech = model.mechanism
    q = np.tile(model.configuration(), (n, 1))
    scale = model.characteristic_length
    for b in mech.bodies:
        if b.joint == "spherical":
            q[:, model.q_indices([b.name])] = random_quaternions(n, rng)
        elif b.joint != "fixed" and b.name not in mech.coupled:
            half = math.pi if b.joint == "revolute" else scale
            q[:, model.q_index(b.name)] += rng.uniform(-half, half, n)
    if mech.floating:
        q[:, :7] = _base_poses(n, scale, rng)
    q = model.couple(q)
    free = len(model.free_velocities)
    v, a = rng.standard_normal((n, free)), rng.standard_normal((n, free))
    if not mech.couplings:
        return Samples(q, v, a)
    G = model.coupling_matrix()
    return Samples(q, v @ G.T, a @ G.T, np.tile(G, (n, 1, 1)))


def _joint_columns(model: Model, v: np.ndarray, a: np.ndarray, out: np.ndarray | None = None,
                   offset: float = 1.0) -> np.ndarray:
    """Tree-space columns of IA (a), FV (v), FC (sign v) and FO (`offset`: 1, a constant
    torque; 0 where the offset belongs to other rows, see hg_sample_matrix), in parameter-name
    order: of one state (nv rows), or of states stacked one a row (nv rows each, in sample
    order), written into `out` when given."""
    kinds = model.mechanism.joint_parameter_kinds
    bodies = model.mechanism.joint_parameter_bodies
    v, a = np.atleast_2d(v), np.atleast_2d(a)
    nv = v.shape[1]
    out = np.zeros((v.size, len(kinds) * len(bodies))) if out is None else out
    out[...] = 0.0
    signal = {"IA": a, "FV": v, "FC": np.sign(v), "FO": np.full_like(v, offset)}
    for i, b in enumerate(bodies):
        k = model.v_index(b)  # joint k's rows only
        for j, kind in enumerate(kinds):
            out[k::nv, i * len(kinds) + j] = signal[kind][:, k]
    return out


def sample_matrix(model: Model, q: np.ndarray, v: np.ndarray, a: np.ndarray, data=None) -> np.ndarray:
    """The tree observation matrix at one state (nv x n_standard)."""
    return _tree_rows(model, Samples(q[None], v[None], a[None]), data)


TREE_ROWS_BLOCK = 512  # rows of pinocchio's regressor mapped at a time: a large W costs little more than itself
# (4096 rows were all of tiago_dual's W, and its block and the map's term as large again)


def _tree_rows(model: Model, samples: Samples, data=None) -> np.ndarray:
    """The observation matrices of the samples, stacked: pinocchio's regressors written into
    one array and mapped to the contract's columns a block of TREE_ROWS_BLOCK rows at a time
    (stacking sample by sample copies as long as pinocchio computes; mapping the whole at once
    takes a multiple of W's own memory), IA/FV/FC set in place; each block projected on the
    independent coordinates by its samples' G at once (W_k = G_k^T W_tree,k), not sample by sample."""
    data = model.pin_model.createData() if data is None else data
    nv, n_inertial = model.pin_model.nv, model.parameter_map.shape[1]
    kinds, bodies = model.mechanism.joint_parameter_kinds, model.mechanism.joint_parameter_bodies
    n_columns = n_inertial + len(kinds) * len(bodies)
    G = samples.projection
    rows = nv if G is None else G.shape[2]  # rows of a sample in W
    W = np.empty((len(samples) * rows, n_columns))
    block = max(1, TREE_ROWS_BLOCK // max(nv, 1))
    Y = np.empty((min(block, len(samples)) * nv, model.parameter_map.shape[0]))
    tree = None if G is None else np.empty((len(Y), n_columns))  # a block's rows before G
    for start in range(0, len(samples), block):
        stop = min(start + block, len(samples))
        for k in range(start, stop):
            Y[(k - start) * nv:(k - start + 1) * nv] = pin.computeJointTorqueRegressor(
                model.pin_model, data, samples.q[k], samples.v[k], samples.a[k]).reshape(nv, -1)
        n = stop - start
        out = W[start * nv:stop * nv] if G is None else tree[:n * nv]
        model.in_contract_columns(Y[:n * nv], out=out[:, :n_inertial])
        _joint_columns(model, samples.v[start:stop], samples.a[start:stop], out=out[:, n_inertial:])
        if G is not None:
            np.matmul(G[start:stop].transpose(0, 2, 1), out.reshape(n, nv, n_columns),
                      out=W[start * rows:stop * rows].reshape(n, rows, n_columns))
    return W


def hg_sample_matrix(model: Model, q: np.ndarray, v: np.ndarray, G: np.ndarray | None = None, part: str = "full",
                     data=None) -> np.ndarray:
    """The `hg` rows of one configuration: the upper-triangular entries of G^T H G column by
    column (h_11, h_12, h_22, h_13, ...), then G^T tau_g, then the friction torques at velocity v
    (G = identity for a tree). Column j of H G is W(q, 0, G e_j) - W(q, 0, 0): the torques of a
    unit acceleration along the coordinate without velocity or gravity; the armature adds
    IA_k a_k at joint k. A friction offset FO_k is a constant torque, there at rest: it joins
    the tau_g rows (the torque at zero velocity and acceleration), not the friction rows, so
    that a constant the gravity rows share with it is seen as in the dynamic observation."""
    data = model.pin_model.createData() if data is None else data
    pm, nv = model.pin_model, model.pin_model.nv
    tree, G = G is None, np.eye(nv) if G is None else G
    zero = np.zeros(nv)

    def regressor(a):  # pinocchio's parameters, in the contract's below (one product for all columns)
        return pin.computeJointTorqueRegressor(pm, data, q, zero, a).reshape(nv, -1).copy()

    gravity = regressor(zero)
    blocks = []
    if part in ("full", "inertia"):
        unit_armature = _joint_columns(model, zero, np.ones(nv), offset=0.0)  # 1 at (k, IA_k); FV, FC vanish at v = 0
        if tree:  # H itself: only rows i <= j of column j are needed (halves the product with the map)
            H = np.vstack([(regressor(G[:, j]) - gravity)[:j + 1] for j in range(nv)]) @ model.parameter_map
            armature = np.vstack([(G[:, j][:, None] * unit_armature)[:j + 1] for j in range(nv)])
            blocks.append(np.hstack([H, armature]))
        else:
            HG = np.vstack([regressor(G[:, j]) - gravity for j in range(G.shape[1])]) @ model.parameter_map
            for j in range(G.shape[1]):
                column = np.hstack([HG[j * nv:(j + 1) * nv], G[:, j][:, None] * unit_armature])
                blocks.append(G[:, :j + 1].T @ column)  # rows i <= j of column j
    if part in ("full", "gravity"):
        offsets = _joint_columns(model, zero, zero)  # 1 at (k, FO_k): the torque at rest; IA, FV, FC vanish
        blocks.append(G.T @ np.hstack([gravity @ model.parameter_map, offsets]))
    if part == "full" and {"FV", "FC"} & set(model.mechanism.joint_parameter_kinds):
        friction = _joint_columns(model, v, zero, offset=0.0)  # IA columns vanish at zero acceleration
        blocks.append(G.T @ np.hstack([np.zeros((nv, model.parameter_map.shape[1])), friction]))
    return np.vstack(blocks)


def observation_matrix(model: Model, samples: Samples, observation: str = "dynamic", part: str = "full",
                       data=None) -> np.ndarray:
    """W stacked over the samples (projected on the actuated coordinates for loops). `data`:
    pinocchio's workspace, from any model of the same tree (re-drawn geometries move placements
    only; creating one is a noticeable part of a large tree's W)."""
    if observation not in OBSERVATIONS or part not in PARTS or (part != "full" and observation != "hg"):
        raise ValueError(f"observation {observation!r} with part {part!r}: expected one of {OBSERVATIONS}, "
                         f"a part of {PARTS}, and a part other than 'full' only with 'hg'")
    data = model.pin_model.createData() if data is None else data
    if observation == "dynamic":
        return _tree_rows(model, samples, data)
    return np.vstack([hg_sample_matrix(model, samples.q[k], samples.v[k],
                                       None if samples.projection is None else samples.projection[k], part, data)
                      for k in range(len(samples))])


def draw_samples(model: Model, n: int, rng: np.random.Generator) -> Samples:
    """Random states: free for open trees, on the constraint manifold for closed loops."""
    if model.mechanism.closures and model.mechanism.floating:
        return _floating_closed_samples(model, n, rng)
    if model.mechanism.closures:
        from .loops import closed_samples
        return closed_samples(model, n, rng)
    return random_samples(model, n, rng)


def _floating_closed_samples(model: Model, n: int, rng: np.random.Generator) -> Samples:
    """Closed loops on a floating base. Every closure joins two bodies of the tree (or a body
    and the moving frame `base`), so a rigid motion of the whole closes it as well: each
    constraint in world coordinates is the fixed-base one rotated (positions) or unchanged
    (axis products, relative orientations), and so are its first and second derivatives on
    the manifold. The joints therefore move as on a fixed base, and the free-flyer's state is
    drawn on its own: G = diag(I6, G_fixed)."""
    from .loops import closed_samples
    fixed = build_model(dataclasses.replace(model.mechanism, base="fixed"), model.geometry)
    S = closed_samples(fixed, n, rng)
    G = np.zeros((n, 6 + fixed.pin_model.nv, 6 + S.projection.shape[2]))
    G[:, :6, :6] = np.eye(6)
    G[:, 6:, 6:] = S.projection
    q = np.hstack([_base_poses(n, model.characteristic_length, rng), S.q])
    return Samples(q, np.hstack([rng.standard_normal((n, 6)), S.v]), np.hstack([rng.standard_normal((n, 6)), S.a]), G)


def random_quaternions(n: int, rng: np.random.Generator) -> np.ndarray:
    """n uniformly random orientations as unit quaternions (normalised Gaussian 4-vectors: the
    distribution is invariant under rotations); x y z w or w x y z alike."""
    quaternion = rng.standard_normal((n, 4))
    return quaternion / np.linalg.norm(quaternion, axis=1, keepdims=True)


def _base_poses(n: int, scale: float, rng: np.random.Generator) -> np.ndarray:
    """Free-flyer configurations: the origin in U(-L, L)^3, a uniformly random orientation."""
    quaternion = random_quaternions(n, rng)
    return np.hstack([rng.uniform(-scale, scale, (n, 3)), quaternion])


MAX_W_BYTES = 2**29  # the observation matrix a sample count may ask for: its reduction takes about three
# copies more (2 GiB of W, rank --samples 700000 on the PUMA, ran out of memory there); the 96-joint hg W is 365 MB


def maximum_sample_count(model: Model, observation: str = "dynamic") -> int:
    """More samples than this could need more than MAX_W_BYTES for W (hg: a sample is a
    whole inertia matrix and gravity vector, at most c(c+1)/2 + c rows)."""
    c = coordinates(model)
    rows = c * (c + 1) // 2 + c if observation == "hg" else c
    return MAX_W_BYTES // (8 * max(1, len(model.mechanism.parameter_names)) * max(1, rows))


def observe(mech: Mechanism, geometry: dict[str, float] | None, spec: ObservationSpec | None = None, *,
            fewest: bool = False, independent: list[int] | None = None, data=None) -> np.ndarray:
    """The stacked observation matrix W (rows x parameters) of `mech` at a geometry (None: the
    nominal one), from the spec's seeded random states; too few samples for the columns is an
    input error. With no spec.samples: the default count, or with `fewest` the fewest (enough
    where the split is known and only beta is solved for: the re-drawn geometries of the
    symbolic stage), or fewer with the split's `independent` columns given
    (known_split_sample_count). `data`: see observation_matrix. No spec: ObservationSpec()."""
    spec = spec or ObservationSpec()
    n_samples, seed, observation, part = spec.samples, spec.seed, spec.observation, spec.part
    model = build_model(mech, geometry)
    fewest_n, default = minimum_sample_count(model, observation, part), default_sample_count(model, observation, part)
    if n_samples is not None and n_samples < fewest_n:
        raise InputError(mech.path, "samples", f"{n_samples} samples give too few rows for "
                                               f"{len(mech.parameter_names)} parameters: at least {fewest_n} are "
                                               f"needed (default {default})")
    if n_samples is not None:
        n = n_samples
    elif not fewest:
        n = default
    else:
        n = fewest_n if independent is None else known_split_sample_count(model, independent, observation, part)
    most = maximum_sample_count(model, observation)
    if n > most:
        raise InputError(mech.path, "samples", f"{n} samples would need {MAX_W_BYTES * n / most / 2**30:,.1f} GiB "
                                               f"for the observation matrix; expected at most {most}")
    return observation_matrix(model, draw_samples(model, n, np.random.default_rng(seed)), observation, part, data)

