"""flowthreshold: flow thresholds of dense granular flows under the nonlocal
granular fluidity (NGF) model.

>>> import flowthreshold as ft
>>> r = ft.threshold("chute", 20)
>>> round(r.threshold, 10)
0.3788922448

The public names load lazily, so ``import flowthreshold`` is cheap.
"""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING, Any

__version__ = "0.11.0"

_EXPORTS = {
    # thresholds of the configurations
    "threshold": "thresholds", "critical_size": "thresholds", "locus": "loci", "compare": "loci", "phase": "loci",
    "configurations": None, "Configuration": "configurations.base", "Walls": "configurations.base",
    # steady flow above the threshold
    "flow": "flows", "flow_curve": "flows", "FlowResult": "results", "FlowCurve": "results",
    # calibration
    "fit": "calibration", "FitResult": "calibration",
    # any mu-field
    "StabilityProblem": "stability.problem", "BC": "stability.problem", "growth_rate": "stability.solver",
    "Family": "stability.threshold", "parameter_threshold": "stability.threshold",
    # materials
    "Material": "materials", "LinearLaw": "materials", "JopLaw": "materials", "DISKS": "materials",
    "GLASS_BEADS": "materials", "get_material": "materials",
    # results
    "ThresholdResult": "results", "CriticalSizeResult": "results", "Locus": "results", "PhaseGrid": "results",
    "EigenResult": "stability.solver", "ParameterThreshold": "stability.threshold",
    # errors
    "FlowThresholdError": "errors", "InputError": "errors", "ConvergenceError": "errors",
    "NoThresholdError": "errors", "NoFlowError": "errors",
}

__all__ = sorted(_EXPORTS)

if TYPE_CHECKING:  # for type checkers and IDEs; at run time the names load on first use
    from . import configurations
    from .calibration import FitResult, fit
    from .configurations.base import Configuration, Walls
    from .errors import ConvergenceError, FlowThresholdError, InputError, NoFlowError, NoThresholdError
    from .flows import flow, flow_curve
    from .loci import compare, locus, phase
    from .materials import DISKS, GLASS_BEADS, JopLaw, LinearLaw, Material, get_material
    from .results import CriticalSizeResult, FlowCurve, FlowResult, Locus, PhaseGrid, ThresholdResult
    from .stability.problem import BC, StabilityProblem
    from .stability.solver import EigenResult, growth_rate
    from .stability.threshold import Family, ParameterThreshold, parameter_threshold
    from .thresholds import critical_size, threshold


def __getattr__(name: str) -> Any:
    if name not in _EXPORTS:
        raise AttributeError(f"module 'flowthreshold' has no attribute {name!r}")
    mod = _EXPORTS[name]
    value = import_module(f".{name}", __name__) if mod is None else getattr(import_module(f".{mod}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return __all__
