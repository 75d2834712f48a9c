"""dimsym: symbolic base inertial parameters by dimensional analysis."""
from .errors import InputError, MechanismError
from .mechanism import Mechanism, load
from .pipeline import analyze
from .regressor import base_regressor
from .equivalence import Equivalence, equivalence
from .types import AnalysisOptions, BaseParameter, Result, Status, Term
from .version import __version__

__all__ = ["AnalysisOptions", "BaseParameter", "Equivalence", "InputError", "Mechanism", "MechanismError", "Result",
           "Status", "Term", "analyze", "base_regressor", "equivalence", "load", "__version__"]
