"""The public face of the base regressor: `base_regressor`, `base_values`, `BaseRegressor`.

W_b(q, qd, qdd) with tau = W_b phi_b; the implementation is `dimsym.numeric.regressor`.
"""
from .numeric.regressor import BaseRegressor, base_regressor, base_values

__all__ = ["BaseRegressor", "base_regressor", "base_values"]
