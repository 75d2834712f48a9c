"""How well an identified model predicts torques: on the fit data and on validation data.

Errors, of measured torques tau (currents times their drive gains) against the predicted
tau_hat = W_b phi_b, over the processed rows (filtered and decimated as the fit's):
- relative_error: |tau - tau_hat| / |tau|, Euclidean norms over every sample and joint;
- relative_error_per_joint: the same over joint j's samples (None where |tau_j| = 0);
- rms_per_joint: sqrt(mean((tau_j - tau_hat_j)^2)).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from ..types import Result
    from .identify import Identification
    from .logs import Trajectory


def _ratio(a: float, b: float) -> float | None:
    return float(a / b) if b > 0 else None


def torque_errors(measured: np.ndarray, predicted: np.ndarray, names: tuple[str, ...]) -> dict:
    """relative_error, relative_error_per_joint, rms_per_joint and samples (module doc)."""
    r = measured - predicted
    return {"relative_error": _ratio(np.linalg.norm(r), np.linalg.norm(measured)),
            "relative_error_per_joint": {b: _ratio(np.linalg.norm(r[:, j]), np.linalg.norm(measured[:, j]))
                                         for j, b in enumerate(names)},
            "rms_per_joint": {b: float(np.sqrt(np.mean(r[:, j] ** 2))) for j, b in enumerate(names)},
            "samples": int(len(measured))}


@dataclass
class Check:
    """Measured and predicted torques on one data set, and their errors."""
    source: str | None
    t: np.ndarray | None
    measured: np.ndarray
    predicted: np.ndarray
    errors: dict


def fit_check(ident: Identification) -> Check:
    return Check(None, ident.t, ident.measured, ident.predicted,
                 torque_errors(ident.measured, ident.predicted, ident.coordinates))


def check(result: Result, ident: Identification, data: Trajectory, source: str | None = None) -> Check:
    """The chosen estimate's torques on a validation trajectory, processed as the fit's."""
    from ..numeric.regressor import base_regressor
    from .preprocess import stacked_rows
    blocks, y, t = stacked_rows(base_regressor(result), data, source)
    measured = np.array(y, dtype=float)
    for j in data.current:
        measured[:, j] *= (ident.gains or {}).get(data.equations[j], 1.0)
    predicted = blocks @ ident.estimate.values
    return Check(source, t, measured, predicted, torque_errors(measured, predicted, data.equations))


def friction(ident: Identification) -> dict:
    """Per joint, the friction parameters the file asks for (viscous FV, coulomb FC, offset FO):
    the value of the base parameter each leads (None where it leads none: it regrouped)."""
    from ..io.mechanism import FRICTION_PARAMETER
    leads = dict(zip(ident.leads or [], ident.estimate.values, strict=True))
    kinds = {FRICTION_PARAMETER[k] for k in ident.friction_kinds}
    bodies = dict.fromkeys(lead[2:] for lead in leads if lead[:2] in kinds)  # FV<b>: the body's name after 2
    out = {}
    for b in bodies:
        row = {kind: leads.get(f"{FRICTION_PARAMETER[kind]}{b}") for kind in ident.friction_kinds}
        if any(v is not None for v in row.values()):
            out[b] = {k: (None if v is None else float(v)) for k, v in row.items()}
    return out


def gains(ident: Identification) -> dict | None:
    """Per joint with a current column: its gain, given or identified (with its std)."""
    if not ident.gains:
        return None
    est = ident.estimate
    out = {}
    for b, k in ident.gains.items():
        if b in ident.gains_identified:
            c = ident.gains_identified.index(b)
            out[b] = {"gain": float(est.gains[c]), "std": float(est.gains_std[c]), "identified": True}
        else:
            out[b] = {"gain": float(k), "std": None, "identified": False}
    return out
