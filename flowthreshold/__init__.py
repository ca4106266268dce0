"""flowthreshold: flow thresholds of dense granular flows under the nonlocal
granular fluidity (NGF) model.

>>> import flowthreshold as ft
>>> r = ft.threshold("chute", size=20)
>>> round(r.threshold, 10)
0.3788922448

The public names are loaded lazily, so ``import flowthreshold`` is cheap.
"""

from __future__ import annotations

__version__ = "0.1.0"

_EXPORTS = {
    "threshold": "api", "critical_size": "api", "CONFIGURATIONS": "api", "get_configuration": "api",
    "locus": "loci", "compare": "loci", "size_grid": "loci", "Locus": "loci", "phase": "loci", "PhaseGrid": "loci",
    "StabilityProblem": "stability", "BC": "stability", "growth_rate": "stability", "EigenResult": "stability",
    "parameter_threshold": "stability", "affine_threshold": "stability", "threshold_in": "stability",
    "ParameterThreshold": "stability", "eigen_study": "stability", "parse_expression": "stability",
    "read_profile": "stability",
    "Material": "materials", "DISKS": "materials", "GLASS_BEADS": "materials", "MATERIALS": "materials",
    "get_material": "materials",
    "ThresholdResult": "results", "CriticalSizeResult": "results",
    "FlowThresholdError": "errors", "InputError": "errors", "ConvergenceError": "errors",
    "NoThresholdError": "errors",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    mod = _EXPORTS.get(name)
    if mod is None:
        raise AttributeError(f"module 'flowthreshold' has no attribute {name!r}")
    import importlib

    value = getattr(importlib.import_module(f".{mod}", __name__), name)
    globals()[name] = value
    return value


def __dir__():
    return __all__
