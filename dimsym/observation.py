"""Stage 3: model + states -> the stacked observation matrix W, with tau = W phi.

Columns follow `Mechanism.parameter_names`: the inertial parameters of each body
with mass, then IA/FV/FC of each joint that has them. A floating base adds the six
equations of its free-flyer joint (rows of W, no columns). For closed loops every
sample is projected on the actuated coordinates, W = G^T W_tree; couplings of an open
tree are projected the same way, with a constant G.
"""
from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from .errors import InputError
from .mechanism import Mechanism
from .model import Model, Samples, build_model


def _rows_per_sample(model: Model) -> int:
    mech = model.mechanism
    return len(mech.actuated) if mech.closures else len(model.free_velocities)


def default_sample_count(model: Model) -> int:
    """Enough samples for rows >= 4x columns, at least 30."""
    return max(30, math.ceil(4 * len(model.mechanism.parameter_names) / _rows_per_sample(model)))


def minimum_sample_count(model: Model) -> int:
    """Fewer samples than this (rows < 2x columns) could hide dependencies in W."""
    return math.ceil(2 * len(model.mechanism.parameter_names) / _rows_per_sample(model))


def random_samples(model: Model, n: int, rng: np.random.Generator) -> Samples:
    """Random states of an open tree: revolute q0 + U(-pi, pi), prismatic q0 + U(-L, L), v, a ~ N(0, 1)
    for the free coordinates. A floating base is placed in U(-L, L)^3 with a uniformly random
    orientation (a normalised Gaussian quaternion). Coupled joints follow their masters, and
    W is then projected on the free coordinates by the constant G."""
    mech = model.mechanism
    q = np.tile(model.configuration(), (n, 1))
    scale = model.characteristic_length
    for b in mech.bodies:
        if b.joint != "fixed" and b.name not in mech.coupled:
            half = math.pi if b.joint == "revolute" else scale
            q[:, model.q_index(b.name)] += rng.uniform(-half, half, n)
    if mech.floating:
        q[:, :3] = rng.uniform(-scale, scale, (n, 3))
        quaternion = rng.standard_normal((n, 4))
        q[:, 3:7] = quaternion / np.linalg.norm(quaternion, axis=1, keepdims=True)
    q = np.array([model.couple(row) for row in q])
    free = len(model.free_velocities)
    v, a = rng.standard_normal((n, free)), rng.standard_normal((n, free))
    if not mech.couplings:
        return Samples(q, v, a)
    G = model.coupling_matrix()
    return Samples(q, v @ G.T, a @ G.T, np.tile(G, (n, 1, 1)))


def _joint_columns(model: Model, v: np.ndarray, a: np.ndarray) -> np.ndarray:
    """Tree-space columns of IA (a), FV (v) and FC (sign v), in parameter-name order."""
    kinds = model.mechanism.joint_parameter_kinds
    bodies = model.mechanism.joint_parameter_bodies
    out = np.zeros((len(v), len(kinds) * len(bodies)))
    signal = {"IA": a, "FV": v, "FC": np.sign(v)}
    for i, b in enumerate(bodies):
        k = model.v_index(b)
        for j, kind in enumerate(kinds):
            out[k, i * len(kinds) + j] = signal[kind][k]
    return out


def sample_matrix(model: Model, q: np.ndarray, v: np.ndarray, a: np.ndarray, data=None) -> np.ndarray:
    """The tree observation matrix at one state (nv x n_standard)."""
    data = model.pin_model.createData() if data is None else data
    Y = pin.computeJointTorqueRegressor(model.pin_model, data, q, v, a).reshape(model.pin_model.nv, -1)
    return np.hstack([Y @ model.parameter_map, _joint_columns(model, v, a)])


def observation_matrix(model: Model, samples: Samples) -> np.ndarray:
    """W stacked over the samples (projected on the actuated coordinates for loops)."""
    data = model.pin_model.createData()
    blocks = []
    for k in range(len(samples)):
        Wk = sample_matrix(model, samples.q[k], samples.v[k], samples.a[k], data)
        blocks.append(Wk if samples.projection is None else samples.projection[k].T @ Wk)
    return np.vstack(blocks)


def draw_samples(model: Model, n: int, rng: np.random.Generator) -> Samples:
    """Random states: free for open trees, on the constraint manifold for closed loops."""
    if model.mechanism.closures:
        from .loops import closed_samples
        return closed_samples(model, n, rng)
    return random_samples(model, n, rng)


def observe(mech: Mechanism, geometry: dict[str, float] | None, n_samples: int | None, seed: int) -> np.ndarray:
    """The stacked observation matrix of `mech` at a geometry (None: the nominal one), from
    seeded random states; too few samples for the columns is an input error."""
    model = build_model(mech, geometry)
    n = default_sample_count(model) if n_samples is None else n_samples
    if n < minimum_sample_count(model):
        raise InputError(mech.path, "samples", f"{n} samples give too few rows for {len(mech.parameter_names)} "
                                               f"parameters: at least {minimum_sample_count(model)} are needed "
                                               f"(default {default_sample_count(model)})")
    return observation_matrix(model, draw_samples(model, n, np.random.default_rng(seed)))
