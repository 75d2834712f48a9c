"""dimsym: symbolic base inertial parameters by dimensional analysis.

The public names are imported on first use (PEP 562), so that `import dimsym.cli` and
`dimsym --help` do not import sympy, pinocchio or numba.
"""
from .errors import InputError, MechanismError
from .version import __version__

_LAZY = {"Mechanism": "io.mechanism", "load": "io.parse", "analyze": "pipeline", "base_regressor": "regressor",
         "Equivalence": "theory.equiv", "equivalence": "theory.equiv", "AnalysisOptions": "types",
         "BaseParameter": "types", "Result": "types", "Status": "types", "Term": "types"}
__all__ = ["AnalysisOptions", "BaseParameter", "Equivalence", "InputError", "Mechanism", "MechanismError", "Result",
           "Status", "Term", "analyze", "base_regressor", "equivalence", "load", "__version__"]


def __getattr__(name: str):
    if name not in _LAZY:
        raise AttributeError(f"module 'dimsym' has no attribute {name!r}")
    import importlib
    value = getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(_LAZY))
