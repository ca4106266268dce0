"""Generic linear-stability solver for any stress-ratio field mu(x).

The problem (:class:`StabilityProblem`: field, domain, geometry, boundary
conditions, material and law) is defined and validated apart from the solvers:

* :func:`growth_rate` -> :class:`EigenResult` (largest eigenvalue lambda of
  L = A^2 lap + S(mu), eigenfunction, resolution, error estimate);
* :func:`parameter_threshold` / :func:`affine_threshold` / :func:`threshold_in`
  -> :class:`ParameterThreshold` (where lambda crosses zero along a parameter);
* :func:`eigen_study` builds all of it from text (expressions, CSV profiles).

>>> import numpy as np, flowthreshold as ft
>>> p = ft.StabilityProblem(lambda x: 0.35 * np.abs(x) / 10, (-10.0, 10.0), breakpoints=(0.0,))
>>> r = ft.growth_rate(p)
>>> round(r.growth_rate, 10), r.growth_rate < 0
(-0.023305999, True)
"""

from .fields import Expression, Profile, parse_expression, read_profile
from .problem import BC, StabilityProblem
from .solver import EigenResult, growth_rate
from .study import eigen_study
from .threshold import ParameterThreshold, affine_threshold, parameter_threshold, threshold_in

__all__ = [
    "BC", "EigenResult", "Expression", "ParameterThreshold", "Profile", "StabilityProblem", "affine_threshold",
    "eigen_study", "growth_rate", "parameter_threshold", "parse_expression", "read_profile", "threshold_in",
]
