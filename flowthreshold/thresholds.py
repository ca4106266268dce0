"""Flow thresholds of the configurations: ``threshold`` and ``critical_size``.

A configuration name is resolved here, once; everything below works with the
Configuration object.
"""

from __future__ import annotations

import math

from . import checks, configurations
from .configurations.base import METHODS, Configuration, Solve, Walls
from .errors import ConvergenceError, InputError, NoThresholdError, UnresolvedError
from .materials import DISKS, Material
from .numerics import errormodel as em
from .numerics import roots
from .results import CriticalSizeResult, ThresholdResult

DEFAULT_RTOL = 1e-12
"""Default tolerance on the excess for the closed, spectral and mpmath routes."""
EIGEN_RTOL = 1e-10
"""Default tolerance when the generic solver does the work (``eigen``, the Jop
law off the incline, a finite outer wall)."""


def walls_for(cfg: Configuration, material: Material, bc=None, surface=None, outer_radius=None, depth=None,
              size: float | None = None) -> Walls:
    """Validated Walls of ``cfg`` from user arguments (``outer_radius`` or ``depth``,
    whichever the configuration has)."""
    if not isinstance(material, Material):
        raise InputError(f"material={material!r} is not a Material; allowed: flowthreshold.DISKS, GLASS_BEADS, "
                         "or a Material")
    outer = None
    for key, value in (("outer_radius", outer_radius), ("depth", depth)):
        if value is None:
            continue
        if cfg.outer is None or cfg.outer.name != key:
            owners = [c.name for c in configurations.REGISTRY.values() if c.outer is not None and c.outer.name == key]
            raise InputError(f"{key} applies to {', '.join(owners)} only, not {cfg.name}")
        outer = value
    return cfg.walls(bc, surface, outer, size)


def default_rtol(cfg: Configuration, material: Material, walls: Walls, method: str) -> float:
    routes = [r.method for r in cfg.routes(material, walls)]
    generic = method == "eigen" or (method == "auto" and (routes[0] == "eigen" or not material.law.affine))
    return EIGEN_RTOL if generic else DEFAULT_RTOL


def solve(cfg: Configuration, size: float, material: Material, walls: Walls, method: str, rtol: float) -> Solve:
    """One threshold: ``auto`` walks the configuration's routes in order and
    returns the first whose estimate meets ``rtol``; a named method must meet
    it or raise ConvergenceError saying what it attained."""
    routes = cfg.routes(material, walls)
    if method == "auto":
        chosen = routes
    else:
        chosen = tuple(r for r in routes if r.method == method)
        if not chosen:
            have = ", ".join(r.method for r in routes)
            why = (f"is not a method of {cfg.name}" if method not in cfg.methods()
                   else f"does not apply to {cfg.name} with the {material.law.name} law and these walls")
            raise InputError(f"method={method!r} {why}; allowed: auto, {have}")
    notes, best, unresolved = [], None, None
    for route in chosen:
        try:
            s = route.solve(size, material, walls, rtol)
        except ConvergenceError as exc:
            if method != "auto":
                raise
            notes.append(f"{route.method}: {exc}")
            if exc.attained is not None:
                best = exc.attained if best is None else min(best, exc.attained)
            if isinstance(exc, UnresolvedError):
                unresolved = exc
            continue
        if s.excess == 0.0 or em.meets(s.error, s.excess, rtol):
            return s
        rel = s.error / s.excess
        best = rel if best is None else min(best, rel)
        notes.append(f"{route.method} attained relative error {rel:.1e}")
        if method != "auto":
            break
    message = f"{cfg.name} at {cfg.size_symbol}/d={size:g}: no route met rtol={rtol:.1e} ({'; '.join(notes)})"
    if unresolved is not None:  # the threshold lies above a shown point: a smaller system's too (loci)
        raise UnresolvedError(message, unresolved.where)
    raise ConvergenceError(message, best)


def result(cfg: Configuration, size: float, material: Material, walls: Walls, s: Solve) -> ThresholdResult:
    if not (math.isfinite(s.excess) and math.isfinite(s.error) and s.excess >= 0):
        raise ConvergenceError(f"{cfg.name}: no finite threshold at {cfg.size_symbol}/d={size:g}")
    return ThresholdResult.of(cfg, size, walls, material, s.excess, s.error, s.method, s.resolution)


def threshold(configuration: str | Configuration, size: float, material: Material = DISKS, *, bc: str | None = None,
              surface: str | None = None, outer_radius: float | None = None, depth: float | None = None,
              method: str = "auto", rtol: float | None = None) -> ThresholdResult:
    """The flow threshold mu_wall (tan(theta_stop) on the incline) at one size.

    Parameters
    ----------
    configuration : str or Configuration
        ``incline``, ``shear-gravity``, ``annular``, ``chute``, ``planar-shear``.
    size : float
        H/d, l/d, R/d, W/d or H/d [-], with 1e-4 <= size/A <= 1e15.
    material : Material
        Default :data:`flowthreshold.DISKS`.
    bc : str, optional
        Wall condition ``neumann`` (g' = 0) or ``dirichlet`` (g = 0); default:
        Dirichlet rough base on the incline, Neumann walls otherwise.
    surface : str, optional
        Incline only: the free-surface condition (default ``neumann``).
    outer_radius, depth : float, optional
        The finite DEM cells: annular outer wall R_o/d > R/d, shear-gravity
        bottom wall at this depth/d; the same condition ``bc`` holds there.
    method : str
        ``auto`` (the configuration's routes in order) or one route
        (``closed``, ``spectral``, ``mpmath``, ``eigen``, as the configuration has them).
    rtol : float, optional
        Relative tolerance on the excess: 1e-12 by default, 1e-10 where the
        generic solver does the work.  A route that cannot meet it raises
        ConvergenceError (``auto`` tries the next).

    Examples
    --------
    >>> r = threshold("incline", 10)
    >>> round(r.threshold, 6), round(r.theta_deg, 3)
    (0.291986, 16.277)
    """
    cfg = configurations.get(configuration)
    if not isinstance(material, Material):
        walls_for(cfg, material)  # raises the material message
    size = checks.size(size, material.A, cfg.size_symbol)
    walls = walls_for(cfg, material, bc, surface, outer_radius, depth, size)
    method = checks.choice("method", method, METHODS)
    rtol = checks.rtol(rtol) if rtol is not None else default_rtol(cfg, material, walls, method)
    return result(cfg, size, material, walls, solve(cfg, size, material, walls, method, rtol))


def critical_size(configuration: str | Configuration, mu_wall: float | None = None, material: Material = DISKS, *,
                  angle_deg: float | None = None, bc: str | None = None, surface: str | None = None,
                  outer_radius: float | None = None, depth: float | None = None, method: str = "auto",
                  rtol: float | None = None) -> CriticalSizeResult:
    """The inverse question: the size at which ``mu_wall`` (tan(theta); or
    ``angle_deg`` on the incline) is the threshold.  Smaller systems do not flow.

    The excess falls strictly with size, so the root is unique: Brent's method
    in log(size) from the large-size law (the closed form inverted on the incline
    and planar shear).  Error: the threshold's error through the slope
    d log(excess)/d log(size), plus the root bracket.
    """
    cfg = configurations.get(configuration)
    walls = walls_for(cfg, material, bc, surface, outer_radius, depth)
    method = checks.choice("method", method, METHODS)
    mu_wall = checks.wall_stress(cfg, mu_wall, angle_deg)
    if mu_wall is None:
        raise InputError("give mu_wall (or angle_deg on the incline)")
    mu_wall = checks.number("mu_wall", mu_wall)
    mu_s, top = material.mu_s, material.law.mu_max
    if not mu_s < mu_wall < top:
        rng = f"{mu_s:g} < mu_wall < {top:g}" if math.isfinite(top) else f"mu_wall > mu_s={mu_s:g}"
        raise InputError(f"mu_wall={checks.fmt(mu_wall)} is out of range; allowed: {rng}")
    warn = material.warnings_for(mu_wall, cfg.wall_symbol)
    excess = mu_wall - mu_s
    if cfg.no_size_effect(walls):
        return CriticalSizeResult(cfg, mu_wall, walls, material, 0.0, 0.0, "closed",
                                  warn + ("no size effect with Neumann conditions everywhere: flows at every size",))
    lo_s, hi_s = (v * material.A for v in checks.SCALED_SIZE_RANGE)
    out_of_range = InputError(
        f"mu_wall={checks.fmt(mu_wall)} gives a critical size outside {lo_s:.3g} <= {cfg.size_symbol} <= {hi_s:.3g} "
        f"({cfg.size_symbol}/A from {checks.SCALED_SIZE_RANGE[0]:g} to {checks.SCALED_SIZE_RANGE[1]:g}); allowed: "
        "mu_wall between the thresholds at those sizes")
    inverse = getattr(cfg, "critical_size", None)
    if inverse is not None and method in ("auto", "closed") and walls.outer is None:
        H = inverse(excess, material, walls)
        if not lo_s <= H <= hi_s:
            raise out_of_range
        return CriticalSizeResult(cfg, mu_wall, walls, material, H, em.estimate(0.0, em.rounding_formula(H)),
                                  "closed", warn)
    tol = rtol if rtol is None else checks.rtol(rtol)
    last: dict[float, Solve] = {}

    def f(logsize: float) -> float:
        size = math.exp(logsize)
        if not lo_s <= size <= hi_s:
            raise out_of_range
        w = cfg.walls(walls.bc, walls.surface, walls.outer, size)
        try:
            s = solve(cfg, size, material, w, method, tol or default_rtol(cfg, material, w, method))
        except (NoThresholdError, UnresolvedError) as exc:
            # none below (never), or one above (unresolved), the point .where next to a
            # law's pole: above mu_wall too, so this size is below the critical one; the
            # bound stands in for the value (the bracket only needs its sign)
            if (isinstance(exc, NoThresholdError) and exc.reason != "never") or exc.where is None \
                    or not exc.where > excess:
                raise
            return math.log(exc.where) - math.log(excess)
        last[logsize] = s
        return math.log(s.excess) - math.log(excess)

    e1 = cfg.asymptotic(1.0, material, walls)
    try:
        guess = (excess / e1) ** (1.0 / cfg.power)
    except (OverflowError, ZeroDivisionError):
        guess = math.inf
    if not lo_s * 1e-3 < guess < hi_s * 1e3:
        raise out_of_range
    lo, hi = math.log(min(max(guess, lo_s), hi_s)) - 1.0, math.log(min(max(guess, lo_s), hi_s)) + 1.0
    lo, hi = max(lo, math.log(lo_s)), min(hi, math.log(hi_s))
    flo, fhi = f(lo), f(hi)
    for _ in range(80):
        if flo > 0 > fhi:
            break
        if flo <= 0:
            if lo <= math.log(lo_s):
                raise out_of_range
            hi, fhi = lo, flo
            lo = max(lo - 2.0, math.log(lo_s))
            flo = f(lo)
        else:
            if hi >= math.log(hi_s):
                raise out_of_range
            lo, flo = hi, fhi
            hi = min(hi + 2.0, math.log(hi_s))
            fhi = f(hi)
    else:
        raise ConvergenceError(f"{cfg.name}: could not bracket the critical size for mu_wall={mu_wall:g}")
    x, width = roots.brent(f, lo, hi, flo, fhi, xtol=1e-14, rtol=1e-15)
    size = math.exp(x)
    s = last.get(x) or last[min(last, key=lambda k: abs(k - x))]
    h = 1e-4
    slope = (f(x + h) - f(x - h)) / (2 * h)  # d log e / d log size
    err = size * (s.error / s.excess) / abs(slope) + em.estimate(size * width, em.rounding_formula(size))
    return CriticalSizeResult(cfg, mu_wall, walls, material, size, err, s.method, warn)
