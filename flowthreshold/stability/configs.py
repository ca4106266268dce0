"""The four configurations through the generic solver (``--method eigen``):
the physical mu-field in x, lambda(mu_wall) = 0 by root finding.  This is the
independent check of the closed forms, and the route for the Jop law."""

from __future__ import annotations

import math

from .._base import Solve
from ..materials import Material
from .problem import StabilityProblem
from .threshold import affine_threshold, affine_threshold_at, threshold_in


def problem_for(name: str, size: float, mu_wall: float, material: Material, bc: str,
                surface: str | None = None, outer: float | None = None) -> StabilityProblem:
    """The configuration as a StabilityProblem at wall stress ratio ``mu_wall``.

    ``outer`` closes the unbounded direction with a second wall at that
    distance (outer radius R_o of the annular cell, depth of the shear layer),
    where the same wall condition ``bc`` holds."""
    from ..api import get_configuration

    cfg = get_configuration(name)
    a, b = cfg.domain(size)
    if outer is not None:
        b = outer
    f = lambda x: cfg.field(x, mu_wall, size)  # noqa: E731
    if name == "incline":  # z from the free surface (left) to the base (right)
        return StabilityProblem(f, (a, b), material, "cartesian", surface or "neumann", bc)
    if name == "chute":  # centre line (symmetry, left) to the wall (right)
        return StabilityProblem(f, (a, b), material, "cartesian", "neumann", bc)
    right = "decay" if math.isinf(b) else bc
    if name == "annular":
        return StabilityProblem(f, (a, b), material, "cylindrical", bc, right)
    return StabilityProblem(f, (a, b), material, "cartesian", bc, right, singular_point=-size)


def solve_configuration(name: str, size: float, material: Material, bc: str, rtol: float,
                        surface: str | None = None, outer: float | None = None) -> Solve:
    """Threshold excess through the generic solver.  Linear law: the field is
    mu_wall f(x), so with mu_wall = mu_s + e the pencil
    (A^2 lap + mu_s (f - 1)) g = e (-f) g gives the excess e itself (no
    cancellation at large sizes).  Jop law: Brent on lambda(e) = 0."""
    from ..api import get_configuration

    cfg = get_configuration(name)
    rtol = max(rtol, 1e-11)
    e_as = cfg.asymptotic(size, material, bc, surface)
    if e_as == 0.0 and outer is None:  # incline with Neumann at both ends: no size effect
        return Solve(0.0, 0.0, "eigen", None)
    if material.law == "linear":
        shape = lambda x: cfg.field(x, 1.0, size)  # noqa: E731
        base = problem_for(name, size, material.mu_s, material, bc, surface, outer)
        r = affine_threshold(base, shape, rtol=rtol, name="excess", guess=1.5 * e_as)
    else:
        # start from the linear-law threshold E mapped as on the incline, e = E dmu/(dmu + E):
        # a tight bracket keeps mu_wall away from mu_2, where the Jop source is stiff
        from ..errors import ConvergenceError, NoThresholdError
        from ..materials import Material as _M

        dmu = material.mu_2 - material.mu_s
        lin = _M("linear", material.mu_s, material.A)
        E = solve_configuration(name, size, lin, bc, 1e-6, surface, outer).excess
        guess = E * dmu / (dmu + E)
        mk = lambda e: problem_for(name, size, material.mu_s + e, material, bc, surface, outer)  # noqa: E731
        lo, hi = 0.7 * guess, min(1.5 * guess, 0.999 * dmu)
        for _ in range(6):
            try:
                r = threshold_in(mk, (lo, hi), rtol=rtol, name="excess")
                break
            except ConvergenceError as exc:
                raise ConvergenceError(
                    f"{name} with the Jop law at size {size:g}: {exc}; near the threshold guess mu_wall ~ "
                    f"{material.mu_s + guess:.4g} the source dmu (mu - mu_s)/(mu_2 - mu) is stiff (mu_2 = "
                    f"{material.mu_2:g}), which the generic solver could not resolve") from None
            except NoThresholdError as exc:
                if "negative" in str(exc):  # no flow even at hi: move up
                    lo, hi = hi, min(hi + 2 * (hi - lo), hi + 0.5 * (0.999 * dmu - hi))
                else:
                    lo, hi = 0.5 * lo, lo
        else:
            raise NoThresholdError(f"{name}: no Jop-law threshold found below mu_2={material.mu_2:g}")
    return Solve(float(r.value), float(r.error_estimate), "eigen", r.resolution)


def eigen_at(name: str, size: float, material: Material, bc: str, n: int, surface: str | None = None) -> float:
    """Excess from the generic solver at one fixed resolution (linear law)."""
    from ..api import get_configuration

    cfg = get_configuration(name)
    base = problem_for(name, size, material.mu_s, material, bc, surface)
    return affine_threshold_at(base, lambda x: cfg.field(x, 1.0, size), n, 1.5 * cfg.asymptotic(size, material, bc, surface))
