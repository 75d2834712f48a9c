"""Stage 5: the length dimension of each weight, from the units of the two parameters.

A base parameter has the units of its lead phi1_i; beta_ij phi2_j must have them too,
so beta_ij has units m^(dim(phi1_i) - dim(phi2_j)). Dimensions are exponents of the
metre with the mass factored out (inertias kg m^2 -> 2, first moments kg m -> 1, mass 0).
Friction parameters are no mass properties: they get None and never combine with others.
"""
from __future__ import annotations

import numpy as np

from ..io.mechanism import Mechanism, characteristic_length

_INERTIAL_DIMENSION = {"XX": 2, "XY": 2, "XZ": 2, "YY": 2, "YZ": 2, "ZZ": 2, "MX": 1, "MY": 1, "MZ": 1, "M": 0}


def parameter_dimensions(mech: Mechanism) -> list[int | None]:
    """Length exponent of each standard parameter (None for friction)."""
    out = []
    for kind, body in mech.parameters:
        if kind in _INERTIAL_DIMENSION:
            out.append(_INERTIAL_DIMENSION[kind])
        elif kind == "IA":  # a rotor inertia on a revolute joint, a reflected mass on a prismatic one
            out.append(2 if mech.body(body).joint == "revolute" else 0)
        else:
            out.append(None)
    return out


def weight_dimension(lead: int | None, dependent: int | None) -> int | None:
    """Length exponent of beta_ij, or None when friction is involved."""
    if lead is None or dependent is None:
        return None
    return lead - dependent


def column_scales(mech: Mechanism) -> np.ndarray:
    """L^dimension of each parameter (1 for friction), L the largest named length (or 1 m):
    the column of a parameter times this has the units of the others."""
    length = characteristic_length(mech.lengths.values())
    return np.array([length ** d if d is not None else 1.0 for d in parameter_dimensions(mech)])
