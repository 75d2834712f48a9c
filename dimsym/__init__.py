"""dimsym: symbolic base inertial parameters by dimensional analysis."""
from .errors import InputError, MechanismError
from .mechanism import Mechanism, load
from .pipeline import BaseParameter, Result, analyze
from .regressor import base_regressor
from .equivalence import Equivalence, equivalence

__all__ = ["BaseParameter", "Equivalence", "InputError", "Mechanism", "MechanismError", "Result", "analyze",
           "base_regressor", "equivalence", "load"]
__version__ = "0.1.0"
