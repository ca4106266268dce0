"""Threshold along a parameter p of a family of fields mu(x; p): the p at which
the growth rate lambda(p) crosses zero.

* ``affine_threshold``: mu = f0(x) + p f1(x) with f1 >= 0 and the linear law.
  lambda = 0 is then the generalized eigenproblem
  (A^2 lap + f0 - mu_s) g = p (-f1) g, solved directly; lambda(p) increases
  with p (f1 >= 0), so the threshold is its smallest positive eigenvalue once
  lambda(0) < 0 is checked.
* ``threshold_in``: any family, Brent root of lambda(p) = 0 in a bracket.
* ``parameter_threshold``: picks one of the two for ``field(x, p)``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from ..errors import ConvergenceError, InputError, NoThresholdError
from ..special import DECAY_EXPONENT as GAMMA
from .collocation import EPS, adaptive, pick
from .problem import StabilityProblem
from .solver import EigenResult, _Disc, _reference_solve, growth_rate, mode, window


@dataclass(frozen=True)
class ParameterThreshold:
    """Outcome of a threshold search along a parameter (immutable).

    ``value`` is the parameter at lambda = 0, ``error_estimate`` its absolute
    error; ``method`` is ``"generalized eigenproblem"`` or ``"brentq"``;
    ``x``/``eigenfunction`` the marginal mode (max |g| = 1), ``resolution`` the
    Chebyshev points per element, ``domain_used`` the (truncated) domain."""

    parameter: str
    value: float
    error_estimate: float
    method: str
    resolution: int
    x: np.ndarray
    eigenfunction: np.ndarray
    domain_used: tuple[float, float]
    converged: bool
    message: str

    def to_dict(self) -> dict:
        return {
            "parameter": self.parameter, "value": self.value, "error_estimate": self.error_estimate,
            "method": self.method, "resolution": self.resolution, "domain_used": list(self.domain_used),
            "converged": self.converged, "message": self.message,
        }


def _probe(p: StabilityProblem) -> np.ndarray:
    a, b = p.domain
    if math.isinf(b):
        return a + max(abs(a), p.material.A, 1.0) * np.geomspace(1e-6, 1e8, 600)
    return np.linspace(a, b, 801)


def affine_threshold(
    base: StabilityProblem,
    direction: Callable[[np.ndarray], np.ndarray],
    rtol: float = 1e-10,
    name: str = "p",
    guess: float | None = None,
) -> ParameterThreshold:
    """Threshold p of mu = f0 + p f1 (``base.field`` = f0, ``direction`` = f1 >= 0).

    For an infinite end the truncation is chosen for the field at a guess
    p_g >= p (the cut for a larger p lies farther out) and re-chosen until that
    holds; the change from moving the cut out (decay exp(-22) to exp(-33)) is
    added to the error estimate.
    """
    if base.material.law != "linear":
        raise InputError("the generalized eigenproblem needs the linear law; use threshold_in with a bracket")
    x = _probe(base)
    f1 = np.asarray(direction(x), float) * np.ones_like(x)
    f0 = np.asarray(base.field(x), float) * np.ones_like(x)
    if not (np.all(np.isfinite(f1)) and np.all(np.isfinite(f0))):
        raise InputError("the field is not finite on the domain")
    if np.any(f1 < -1e-14 * np.max(np.abs(f1))) or not np.any(f1 > 0):
        raise InputError(f"d mu / d {name} must be >= 0 and not zero on the domain for the generalized eigenproblem; "
                         "give a bracket to root-find instead")
    lam0 = growth_rate(base, rtol=1e-8)
    if lam0.growth_rate >= 0:
        raise NoThresholdError(f"growth rate at {name}=0 is {lam0.growth_rate:.3g} >= 0: the field flows already, "
                               f"no positive threshold in {name}")
    mu_s = base.material.mu_s
    pos = f1 > 0
    p_min = float(np.min((mu_s - f0[pos]) / f1[pos]))  # below it S < 0 everywhere: lambda < 0
    g = guess if guess is not None else 2.0 * p_min
    for _ in range(12):
        at_g = replace(base, field=lambda x, g=g: base.field(x) + g * direction(x))
        lo, X = window(at_g)
        r = _pencil(base, direction, lo, X, rtol, name)
        cut = (lo, X) != base.domain
        if not cut or r[0] <= g * (1 + 1e-6):
            break
        g = 1.05 * r[0]
    else:
        raise ConvergenceError(f"the truncation of the domain did not settle for {name}")
    value, err, n, disc, d, i = r
    msg = f"generalized eigenproblem converged at n={n}"
    if cut:  # measure the truncation: cut at decay exp(-33) (finite) or twice as far (infinite)
        lo2, X2 = window(at_g, 1.5 * GAMMA)
        v2, e2 = _reference_solve(lambda t, _a: _pencil(base, direction, lo2, X2, t, name), rtol)[:2]
        shift = abs(v2 - value)
        err = max(err, shift + e2)  # the farther cut is the reference (its cut error ~exp(-66))
        msg += f"; truncation to {lo:.6g}:{X:.6g} changed {name} by {shift:.1e} when moved out"
    xs, gs = mode(disc, d, i)
    return ParameterThreshold(name, value, err, "generalized eigenproblem", n, xs, gs,
                              (lo, X), err <= max(rtol * abs(value), 64 * EPS * abs(value)), msg)


def _pencil(base, direction, lo, X, rtol, name):
    disc = _Disc(base, X, weight=direction, lo=lo)

    def build(n):
        return disc.solve(n, vectors=True)

    # round-off floor: eps n^2 times the larger of the eigenvalue and the diffusion
    # scale A^2/span^2 (M is near-singular when diffusion dominates, e.g. a narrow
    # Neumann chute); the factor 8 covers what was measured (<= 6.4 at W/d = 1)
    D = base.material.A ** 2 / (X - lo) ** 2
    floor = lambda n, v: 8.0 * EPS * n * n * max(abs(v), D)  # noqa: E731
    r = adaptive(build, "smallest_positive", rtol, schedule=disc.schedule(), what=f"threshold in {name}", floor=floor)
    return r.value, r.error, r.n, disc, r.disc, r.index


def affine_threshold_at(base: StabilityProblem, direction: Callable, n: int, guess: float) -> float:
    """The pencil's threshold at one fixed resolution ``n`` (no adaptivity, no
    error estimate): what the work-precision benchmark times.  The domain is
    cut (``window``) for the field at ``guess`` (>= the threshold)."""
    lo, X = window(replace(base, field=lambda x: base.field(x) + guess * direction(x)))
    d = _Disc(base, X, weight=direction, lo=lo).solve(n, vectors=False)
    i = pick(d.values, "smallest_positive")
    if i < 0:
        raise ConvergenceError(f"no positive threshold eigenvalue at n={n}")
    return float(d.values[i].real)


def threshold_in(
    make: Callable[[float], StabilityProblem],
    bracket: tuple[float, float],
    rtol: float = 1e-10,
    name: str = "p",
) -> ParameterThreshold:
    """Root of lambda(p) = 0 for a family ``make(p)`` in ``bracket`` (Brent).

    The error maps the growth-rate error through the local slope
    d lambda / d p.  Raises NoThresholdError when lambda keeps one sign over
    the bracket.
    """
    from scipy.optimize import brentq

    lo, hi = (float(v) for v in bracket)
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise InputError(f"bracket {lo!r}:{hi!r} is not valid; allowed: finite lo < hi")
    cache: dict[float, EigenResult] = {}
    rlo, rhi = growth_rate(make(lo), rtol=rtol), growth_rate(make(hi), rtol=rtol)
    flo, fhi = rlo.growth_rate, rhi.growth_rate
    if flo * fhi > 0:
        sign = "negative (no flow)" if flo < 0 else "positive (flows)"
        raise NoThresholdError(f"growth rate is {sign} over {name} in [{lo:g}, {hi:g}]: no threshold there")
    # lambda accuracy that gives rtol on p: through the secant slope of lambda(p)
    # (steep for a stiff source, e.g. the Jop law near mu_2)
    slope0 = max(abs(fhi - flo) / (hi - lo), 1e-300)
    atol = 0.05 * rtol * max(abs(lo), abs(hi)) * slope0

    def lam(v):
        r = growth_rate(make(v), rtol=rtol, atol=atol)
        cache[v] = r
        return r.growth_rate

    root = brentq(lambda v: flo if v == lo else (fhi if v == hi else lam(v)), lo, hi,
                  xtol=1e-15 * max(abs(lo), abs(hi)), rtol=4 * EPS)
    r = cache.get(root) or growth_rate(make(root), rtol=rtol, atol=atol)
    h = 1e-6 * max(abs(root), 1e-12)
    slope = (lam(root + h) - lam(root - h)) / (2 * h)
    if slope == 0 or not math.isfinite(slope):
        raise ConvergenceError(f"growth rate is flat in {name} at {root:g}; the threshold is ill-defined")
    err = (r.error_estimate + abs(r.growth_rate)) / abs(slope) + 4 * EPS * abs(root)
    return ParameterThreshold(name, root, err, "brentq", r.resolution, r.x, r.eigenfunction, r.domain_used,
                              err <= max(rtol * abs(root), 64 * EPS * abs(root)),
                              f"brentq on lambda({name}); {r.message}")


def is_affine(field: Callable[[np.ndarray, float], np.ndarray], x: np.ndarray) -> bool:
    """Whether p -> field(x, p) is affine (checked at p = 0, 1, 2, 3 on ``x``)."""
    try:
        with np.errstate(all="ignore"):
            f = [np.asarray(field(x, p), float) * np.ones_like(x) for p in (0.0, 1.0, 2.0, 3.0)]
    except (ArithmeticError, ValueError, InputError):
        return False
    if not all(np.all(np.isfinite(v)) for v in f):
        return False
    scale = max(float(np.max(np.abs(v))) for v in f) or 1.0
    d1, d2, d3 = f[1] - f[0], f[2] - f[1], f[3] - f[2]
    return bool(np.max(np.abs(d2 - d1)) <= 1e-12 * scale and np.max(np.abs(d3 - d1)) <= 1e-12 * scale)


def parameter_threshold(
    field: Callable[[np.ndarray, float], np.ndarray],
    domain: tuple[float, float],
    name: str = "p",
    bracket: tuple[float, float] | None = None,
    rtol: float = 1e-10,
    **problem,
) -> ParameterThreshold:
    """Threshold in p of the field family ``field(x, p)`` (vectorised in x).

    With the linear law and mu affine in p with d mu/dp >= 0, and no bracket
    given, the generalized eigenproblem gives p directly; otherwise lambda(p) = 0
    is root-found in ``bracket`` (required then).  ``problem`` holds the other
    StabilityProblem arguments (material, geometry, bc_left, bc_right,
    singular_point, breakpoints).

    >>> import numpy as np
    >>> r = parameter_threshold(lambda x, mu_w: mu_w + 0 * x, (0.0, 10.0), "mu_w",
    ...                         bc_left="neumann", bc_right="dirichlet")
    >>> round(r.value, 12) == round(0.272 + 0.81 * (np.pi / 20) ** 2, 12)
    True
    """
    base = StabilityProblem(lambda x: field(x, 0.0), domain, **problem)
    if bracket is None:
        if base.material.law == "linear" and is_affine(field, _probe(base)):
            return affine_threshold(base, lambda x: field(x, 1.0) - field(x, 0.0), rtol, name)
        raise InputError(f"mu is not affine in {name} (or the law is not linear): give a bracket lo:hi for {name}")
    return threshold_in(lambda v: StabilityProblem(lambda x: field(x, v), domain, **problem), bracket, rtol, name)
