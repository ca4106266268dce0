"""The error model: how every error estimate flowthreshold reports is made.

One rule for every route.  A raw estimate is the sum of the parts a route can
name:

* ``truncation`` -- what the discretisation or the iteration leaves: the
  difference between two resolutions (the finer value is returned, so the
  difference over-estimates its error by the convergence factor; for a
  symmetric pencil the coarse value may be the Rayleigh quotient of the fine
  eigenvector's coarse interpolant, pencil.coarse_difference), a root
  bracket, the tail of a series, or a proven domain-cut bound;
* ``rounding`` -- the floor set by double precision, from :func:`rounding`;

and the reported estimate is ``SAFETY * (truncation + rounding)``.

SAFETY = 4.  The parts above bound the actual error on every reference point
measured (tests/data/thresholds.csv, tests/data/extreme.csv, the generic-solver
cases in tests/): the largest ratio actual/raw found was 0.3 (README,
"Accuracy"), so 4 leaves a margin of at least 3 on every point -- the margin the
estimate promises -- with room for rounding that differs between machines,
BLAS builds and thread counts.  The test suite asserts actual <= estimate / 3
at every reference point.
"""

from __future__ import annotations

import math

EPS = 2.220446049250313e-16
"""Double-precision unit roundoff (2^-52)."""

SAFETY = 4.0
"""Factor between the raw estimate and the reported one (see the module docstring)."""

MARGIN = 3.0
"""The margin promised: actual error <= estimate / MARGIN at every reference point."""

NEWTON_MODEL_SAFETY = 100.0
"""The factor on the quadratic model of the error of a Newton update applied without
being evaluated (once a step shows quadratic convergence): the chute's closed-form
loci (model (step / previous step^2) step^2) and the any-law routes' fine step
(model step^2 / min(e, mu_max - mu_s - e)).  The model's own constant is only known
to its order of magnitude, hence a factor well above SAFETY."""

# Rounding floors, each measured on the reference tables (the README's accuracy
# section lists the measured maxima of actual/raw for each).
FORMULA_ULPS = 4.0
"""An explicit formula of a few operations: 4 ulp of the value."""

FUNCTION_ULPS = 10.0
"""A characteristic function built from special functions (scipy's Airy functions on
the negative axis are good to a few ulp of their envelope; 10 ulp of the size of its
terms covers two products and a difference)."""

AIRY_RATIO_ULPS = 5.0
"""Ai'(x)/Bi'(x) on x >= 0 as special.airy_prime_ratio forms it is within
(AIRY_RATIO_ULPS + 3 zeta) eps, zeta = 2/3 x^1.5 (the exponential's argument is
rounded), plus twice the series' first neglected term beyond 10.  Measured against
mpmath (tests/test_physics.py): <= 4.5 ulp below 1, <= 2 on (1, 2.1] (Ai' from its
Taylor series there, where cephes cancels to 74 ulp and scipy's airye, AMOS, is off
by up to 200), <= 5.5 up to 4, <= 33 at 10 (bound 68), on the series beyond 10 at
most 0.76 of the bound.  The first AIRY_RATIO_ULPS are among the few ulp that
FUNCTION_ULPS allows each special function; a characteristic function adds only
the rest, (bound - AIRY_RATIO_ULPS eps) x its term."""

QUOTIENT_ULPS = 4.0
"""A Rayleigh quotient summed from n quadrature terms: QUOTIENT_ULPS * eps * sqrt(n)
times the sum of the absolute terms (rounding of a sum of n terms grows like
sqrt(n) for random-sign errors; measured <= 1.2 eps sqrt(n) on the tables)."""

GRADING_EXPONENT = 1.5
"""Elements far smaller than the mode's own length (a mesh graded into a field
singularity) lose accuracy in the factorisations: the floor grows like
(l/h)^1.5 * eps * 1e-8 (measured on a uniform-field test with a Neumann end:
3e-15 at l/h = 7e6, 3.7e-12 at 7e8, 1.6e-9 at 7e10), so the solver does not
grade below h = 1e-7 l."""


def rounding_formula(value: float, ulps: float = FORMULA_ULPS) -> float:
    """Rounding of an explicit formula: ``ulps`` units of the last place."""
    return ulps * EPS * abs(value)


def rounding_quotient(scale: float, n: int, grading: float = 1.0) -> float:
    """Rounding of a Rayleigh quotient over ``n`` degrees of freedom whose terms
    have absolute size ``scale`` (sum of the absolute values over the norm), on a
    mesh whose smallest element is 1/``grading`` of the mode's local length."""
    g = max(grading, 1.0)
    extra = EPS * g**GRADING_EXPONENT * 1e-8 if g > 1e5 else 0.0  # negligible below L/h = 1e5 (measured)
    return QUOTIENT_ULPS * EPS * math.sqrt(max(n, 1)) * abs(scale) + extra * abs(scale)


def rounding_function(terms: float, ulps: float = FUNCTION_ULPS) -> float:
    """Rounding noise of a function value whose terms have absolute size ``terms``."""
    return ulps * EPS * abs(terms)


def rounding_root(noise: float, slope: float) -> float:
    """Rounding of a root: the function's rounding noise over its slope."""
    if slope == 0 or not math.isfinite(slope):
        return math.inf
    return abs(noise / slope)


def rounding_mpmath(value: float, dps: int) -> float:
    """An mpmath evaluation at ``dps`` digits, rooted to 10^(4-dps), then rounded to double."""
    return (10.0 ** (4 - dps) + 2 * EPS) * abs(value)


def estimate(truncation: float = 0.0, rounding: float = 0.0) -> float:
    """The reported error estimate: SAFETY * (truncation + rounding)."""
    total = abs(truncation) + abs(rounding)
    return SAFETY * total if math.isfinite(total) else math.inf


def meets(error: float, value: float, rtol: float, atol: float = 0.0) -> bool:
    """Whether an estimate meets a relative tolerance on ``value`` (or ``atol``)."""
    return math.isfinite(error) and error <= max(rtol * abs(value), atol)
