"""Stage 4b: W and its numeric base -> how well the base parameters can be identified.

With W2 = W1 beta the torques are W phi = W1 (phi1 + beta phi2) = W1 phi_b: the base
regressor is W_b = W1, the columns of the independent parameters (in the order of the
base parameters). An identification engineer looks at:
- the singular values of W_b and its condition number; unscaled they mix units
  (an inertia column beside a mass column), so they are also given for W_b with
  unit-norm columns (`scaled_*`), which depends on the excitation alone;
- the standard deviation of each base parameter estimated by least squares from these
  rows under unit, white torque noise: sigma_i = sqrt(diag((W_b^T W_b)^-1)), in the units
  of the base parameter (kg m^2, kg m, kg, or friction units) per unit of torque noise; it
  falls as 1/sqrt(rows), and for another noise level sigma_n it is sigma_n sigma_i;
- the inflation factor sigma_i |W_b[:, i]| (1 for a column orthogonal to the others, large
  for one the others nearly explain): dimensionless, independent of units and noise level;
- where nominal values of the standard parameters are given, the relative standard
  deviation sigma_i / |phi_b,i| (the base values are phi1 + beta phi2 at those values;
  None where a value it needs is missing or the base value is 0).
The excitation is the random one of the analysis (its observation and rows), not an
optimized trajectory.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .base import NumericBase


@dataclass
class Identifiability:
    observation: str
    rows: int
    names: list[str]  # base parameters, in the order of the columns of W_b
    singular_values: list[float]  # of W_b, largest first
    scaled_singular_values: list[float]  # of W_b with unit-norm columns
    condition: float
    scaled_condition: float
    std: list[float]  # sigma_i under unit torque noise, the base parameter's units
    inflation: list[float]  # sigma_i |W_b[:, i]|, dimensionless
    relative_std: list[float | None] | None = None  # sigma_i / |phi_b,i| at nominal values, when given

    def to_dict(self) -> dict:
        out = {"observation": self.observation, "rows": self.rows, "condition": self.condition,
               "scaled_condition": self.scaled_condition, "singular_values": self.singular_values,
               "scaled_singular_values": self.scaled_singular_values,
               "parameters": [{"name": n, "std": s, "inflation": f} for n, s, f in
                              zip(self.names, self.std, self.inflation)]}
        if self.relative_std is not None:
            for row, r in zip(out["parameters"], self.relative_std):
                row["relative_std"] = r
        return out


def base_regressor(W: np.ndarray, nb: NumericBase) -> tuple[np.ndarray, list[int]]:
    """W_b = W[:, phi1] (columns in the order of the standard parameters) and those indices."""
    columns = sorted(nb.independent)
    return W[:, columns], columns


def _condition(s: np.ndarray) -> float:
    return float("inf") if len(s) and s[-1] == 0 else float(s[0] / s[-1]) if len(s) else 1.0


def identifiability_report(W: np.ndarray, nb: NumericBase, names: list[str] | None = None, observation: str = "",
                           nominal: np.ndarray | None = None) -> Identifiability:
    """The identifiability numbers of the base set of `nb` from the rows of W (module doc).
    names: the base parameters' names in the order of their leads (default: the leads);
    nominal: values of the standard parameters, for the relative standard deviations (NaN for
    an unknown one: the base parameters that involve it get None)."""
    Wb, columns = base_regressor(W, nb)
    norms = np.linalg.norm(Wb, axis=0)
    U = Wb / np.where(norms > 0, norms, 1.0)
    s_scaled = np.linalg.svd(U, compute_uv=False)
    s = np.linalg.svd(Wb, compute_uv=False)
    _, su, Vt = np.linalg.svd(U, full_matrices=False)
    with np.errstate(divide="ignore"):
        inflation = np.sqrt(np.sum((Vt / su[:, None]) ** 2, axis=0))  # sqrt(diag((U^T U)^-1))
        std = inflation / norms
    relative = None
    if nominal is not None:
        beta = {i: nb.beta[a] for a, i in enumerate(nb.independent)}
        values = [nominal[i] + beta[i] @ nominal[nb.dependent] for i in columns]
        relative = [float(sd / abs(v)) if np.isfinite(v) and v != 0 else None for sd, v in zip(std, values)]
    return Identifiability(observation, len(W), names or [nb.names[i] for i in columns], s.tolist(),
                           s_scaled.tolist(), _condition(s), _condition(s_scaled), std.tolist(),
                           inflation.tolist(), relative)
