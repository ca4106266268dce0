"""Library entry points: ``threshold``, ``critical_size`` and the registry."""

from __future__ import annotations

import math

from . import annular, chute, incline, shear_gravity
from ._base import Configuration
from .errors import ConvergenceError, InputError, check_positive
from .materials import DISKS, Material
from .results import CriticalSizeResult, ThresholdResult

CONFIGURATIONS: dict[str, Configuration] = {
    m.CONFIG.name: m.CONFIG for m in (incline, shear_gravity, annular, chute)
}
METHODS = ("auto", "closed", "spectral", "mpmath", "eigen")


def get_configuration(name: str) -> Configuration:
    try:
        return CONFIGURATIONS[name]
    except KeyError:
        raise InputError(f"configuration={name!r} is not known; allowed: {', '.join(CONFIGURATIONS)}") from None


SCALED_SIZE_RANGE = (1e-4, 1e15)
"""size/(A d) accepted: references cover 1e-3 to 1e9, the double-precision
routes were checked finite and consistent to 1e15 (excess ~1e-10) and 1e-4."""

DEFAULT_RTOL = 1e-12
EXTREME_RTOL = 1e-10
"""Default tolerances: 1e-12 on the excess, 1e-10 for the generic solver and at
extreme sizes (size/(A d) < 1 or > 1e5), where double-precision collocation is
limited by round-off (measured 3e-12 to 1e-8 for small l/(A d)) and auto would
otherwise fall back to mpmath at 10-100x the cost."""


def check_scaled_size(size: float, material: Material) -> None:
    s = size / material.A
    lo, hi = SCALED_SIZE_RANGE
    if not lo <= s <= hi:
        raise InputError(f"size={size:g} is out of range for A={material.A:g}: size/A={s:.3g}; allowed: "
                         f"{lo:g} <= size/A <= {hi:g}, i.e. {lo * material.A:.3g} <= size <= {hi * material.A:.3g}")


def default_rtol(size: float, material: Material, method: str, cfg: Configuration | None = None) -> float:
    if method == "auto" and cfg is not None and cfg.auto_chain(material) == ("eigen",):
        method = "eigen"  # auto means the generic solver here (the Jop law off the incline)
    s = size / material.A
    return EXTREME_RTOL if (method == "eigen" or not 1.0 <= s <= 1e5) else DEFAULT_RTOL


def _check_common(cfg: Configuration, bc: str | None, surface: str | None, method: str, rtol: float | None):
    bc = bc or cfg.default_bc
    if bc not in cfg.bcs:
        raise InputError(f"bc={bc!r} is not allowed for {cfg.name}; allowed: {', '.join(cfg.bcs)}")
    if surface is not None:
        if cfg.name != "incline":
            raise InputError(f"surface={surface!r}: a free-surface condition applies to incline only")
        if surface not in ("neumann", "dirichlet"):
            raise InputError(f"surface={surface!r} is not allowed; allowed: neumann, dirichlet")
    elif cfg.name == "incline":
        surface = "neumann"
    if method not in METHODS:
        raise InputError(f"method={method!r} is not known; allowed: {', '.join(METHODS)}")
    if rtol is None:
        return bc, surface, None
    rtol = check_positive("rtol", rtol)
    if not 1e-15 <= rtol <= 1e-2:
        raise InputError(f"rtol={rtol!r} is out of range; allowed: 1e-15 <= rtol <= 1e-2")
    return bc, surface, rtol


def _warnings(cfg: Configuration, material: Material, value: float) -> tuple[str, ...]:
    if material.mu_valid_max is not None and value > material.mu_valid_max:
        return (
            f"{cfg.wall_symbol}={value:.4g} is above {material.mu_valid_max:g}, the upper end of the range in which "
            f"the {material.name} local law was fitted; computed anyway",
        )
    return ()


def threshold(
    configuration: str,
    size: float,
    material: Material = DISKS,
    bc: str | None = None,
    method: str = "auto",
    surface: str | None = None,
    rtol: float | None = None,
    outer: float | None = None,
) -> ThresholdResult:
    """Flow threshold (mu_wall, or tan(theta) on the incline) of one configuration.

    Parameters
    ----------
    configuration : {"incline", "shear-gravity", "annular", "chute"}
    size : float
        H/d, l/d, R/d or W/d [-], finite and > 0.
    material : Material
        Default :data:`flowthreshold.DISKS`.
    bc : str, optional
        Wall condition, ``"neumann"`` or ``"dirichlet"`` (default: Dirichlet rough
        base for the incline, Neumann walls otherwise).
    method : {"auto", "closed", "spectral", "mpmath", "eigen"}
        ``auto`` picks the fastest route meeting ``rtol``: the exact formula
        (incline), scaled Airy functions (chute), log-mapped Chebyshev
        collocation of the Bessel/Whittaker ODE (annular, shear-gravity).
        ``mpmath`` evaluates the thesis closed form at 30 digits (slow; an oracle).
    surface : {"neumann", "dirichlet"}, optional
        Incline only: free-surface condition (default Neumann).
    rtol : float, optional
        Relative tolerance on the excess (default 1e-12; 1e-10 for ``eigen`` and
        at extreme sizes, size/(A d) < 1 or > 1e5).  A route that cannot meet it
        raises ConvergenceError; ``auto`` then tries the next route.
    outer : float, optional
        The finite DEM cell instead of the unbounded closed-form geometry:
        outer wall radius R_o/d > R/d (annular) or layer depth/d (shear-gravity),
        where the same wall condition ``bc`` holds.  Solved by the generic
        eigen solver (``method`` auto or eigen).

    Returns
    -------
    ThresholdResult
        ``.threshold`` (also ``.value``), ``.excess`` = threshold - mu_s with full
        relative precision, ``.error_estimate`` (absolute).

    Examples
    --------
    >>> r = threshold("incline", 10)
    >>> round(r.threshold, 6), round(r.theta_deg, 3)
    (0.291986, 16.277)
    """
    cfg = get_configuration(configuration)
    size = check_positive("size", size)
    if not isinstance(material, Material):
        raise InputError(f"material={material!r} is not a Material")
    check_scaled_size(size, material)
    bc, surface, rtol = _check_common(cfg, bc, surface, method, rtol)
    if rtol is None:
        rtol = default_rtol(size, material, "eigen" if outer is not None else method, cfg)
    if outer is None:
        s = solve(cfg, size, material, bc, method, rtol, surface)
    else:
        s = _solve_outer(cfg, size, material, bc, method, rtol, outer)
    return make_result(cfg, size, material, bc, surface, s, outer)


def make_result(cfg: Configuration, size: float, material: Material, bc: str, surface: str | None, s,
                outer: float | None = None) -> ThresholdResult:
    """The ThresholdResult of one raw Solve (checked finite)."""
    value = material.mu_s + s.excess
    if not (math.isfinite(value) and math.isfinite(s.error) and s.excess >= 0):
        raise ConvergenceError(f"{cfg.name}: no finite threshold at size={size:g}")
    return ThresholdResult(
        configuration=cfg.name, bc=bc, material=material, size=size, threshold=value, excess=s.excess,
        error_estimate=s.error, method=s.method, resolution=s.resolution, surface=surface,
        warnings=_warnings(cfg, material, value), outer=outer,
    )


def solve(cfg: Configuration, size: float, material: Material, bc: str, method: str, rtol: float,
          surface: str | None = None):
    """One threshold by ``method``; ``auto`` walks the configuration's chain
    (fastest first) and returns the first route whose error estimate meets
    ``rtol`` (relative to the excess).  An explicit method that misses ``rtol``
    raises ConvergenceError naming what it attained."""
    notes = []
    for m in (cfg.auto_chain(material) if method == "auto" else (method,)):
        try:
            s = cfg.solve(size, material, bc, m, rtol, surface)
        except ConvergenceError as e:
            if method != "auto":
                raise
            notes.append(f"{m}: {e}")
            continue
        if s.error <= rtol * s.excess or s.excess == 0.0:
            return s
        notes.append(f"{m} attained relative error {s.error / s.excess:.1e}")
    raise ConvergenceError(f"{cfg.name} at size {size:g}: no route met rtol={rtol:.1e} ({'; '.join(notes)})")


def _solve_outer(cfg: Configuration, size, material, bc, method, rtol, outer):
    from .stability.configs import solve_configuration

    if cfg.name not in ("annular", "shear-gravity"):
        raise InputError(f"outer applies to annular (outer radius) and shear-gravity (depth) only, not {cfg.name}")
    what = "outer radius" if cfg.name == "annular" else "depth"
    lo = size if cfg.name == "annular" else 0.0
    outer = check_positive(what, outer)
    if not outer > lo:
        raise InputError(f"{what}={outer:g} is out of range; allowed: > {lo:g} (the inner radius R/d)")
    if method not in ("auto", "eigen"):
        raise InputError(f"method={method!r} does not take a finite {what}; allowed: auto, eigen")
    return solve_configuration(cfg.name, size, material, bc, rtol, outer=outer)


def critical_size(
    configuration: str,
    mu_wall: float | None = None,
    material: Material = DISKS,
    bc: str | None = None,
    method: str = "auto",
    surface: str | None = None,
    angle_deg: float | None = None,
    rtol: float | None = None,
) -> CriticalSizeResult:
    """The inverse question: the size at which ``mu_wall`` is the flow threshold
    (smaller systems need a larger mu_wall to flow).

    Give ``mu_wall`` (tan(theta) for the incline) or, for the incline,
    ``angle_deg``.  The threshold decreases strictly with size, so the root is
    unique; it is found by Brent's method in log(size) from the asymptotic
    estimate (closed-form inverse for the incline).
    """
    cfg = get_configuration(configuration)
    bc, surface, rtol = _check_common(cfg, bc, surface, method, rtol)
    if angle_deg is not None:
        if cfg.name != "incline":
            raise InputError("angle_deg applies to incline only; give mu_wall")
        if mu_wall is not None:
            raise InputError("give mu_wall or angle_deg, not both")
        a = check_positive("angle_deg", angle_deg)
        if a >= 90:
            raise InputError(f"angle_deg={angle_deg!r} is out of range; allowed: 0 < angle < 90")
        mu_wall = math.tan(math.radians(a))
    if mu_wall is None:
        raise InputError("give mu_wall (or angle_deg for the incline)")
    mu_wall = check_positive("mu_wall", mu_wall)
    mu_s = material.mu_s
    upper = material.mu_2 if material.law == "jop" else math.inf
    if not mu_s < mu_wall < upper:
        rng = f"{mu_s:g} < mu_wall < {upper:g}" if material.law == "jop" else f"mu_wall > mu_s={mu_s:g}"
        raise InputError(f"mu_wall={mu_wall:g} is out of range; allowed: {rng}")
    excess = mu_wall - mu_s
    warn = _warnings(cfg, material, mu_wall)
    if cfg.name == "incline" and method in ("auto", "closed"):
        if bc == "neumann" and surface == "neumann":
            return CriticalSizeResult(
                cfg.name, bc, material, mu_wall, 0.0, 0.0, "closed", surface,
                warn + ("no size effect with Neumann conditions at both ends: flows at every depth",),
            )
        H = incline.critical_size_closed(excess, material, bc, surface)
        return CriticalSizeResult(cfg.name, bc, material, mu_wall, H, 4 * 2.2e-16 * H, "closed", surface, warn)
    if cfg.name == "incline" and bc == "neumann" and surface == "neumann":
        raise InputError("incline with Neumann at both ends has no size effect; no critical size")
    from scipy.optimize import brentq

    # excess(size) ~ C size^power: invert the leading law for a start
    e1 = cfg.asymptotic(1.0, material, bc, surface)
    smin, smax = (v * material.A for v in SCALED_SIZE_RANGE)
    out_of_range = InputError(
        f"mu_wall={mu_wall!r} gives a critical size outside {smin:.3g} <= size <= {smax:.3g} (size/A from "
        f"{SCALED_SIZE_RANGE[0]:g} to {SCALED_SIZE_RANGE[1]:g}); allowed: mu_wall between the thresholds at those sizes")
    try:
        guess = (excess / e1) ** (1.0 / cfg.power)
    except (OverflowError, ZeroDivisionError):
        guess = math.inf
    if not (smin * 1e-3 < guess < smax * 1e3):
        raise out_of_range
    last = {}
    tol = rtol

    def f(logsize):
        size = math.exp(logsize)
        if not smin <= size <= smax:
            raise out_of_range
        r = solve(cfg, size, material, bc, method, tol or default_rtol(size, material, method, cfg), surface)
        last[logsize] = r
        return math.log(r.excess) - math.log(excess)

    lo, hi = math.log(guess) - 1.0, math.log(guess) + 1.0
    flo, fhi = f(lo), f(hi)
    for _ in range(60):
        if flo > 0 > fhi:
            break
        if flo <= 0:
            hi, fhi = lo, flo
            lo -= 2.0
            flo = f(lo)
        else:
            lo, flo = hi, fhi
            hi += 2.0
            fhi = f(hi)
    else:
        raise ConvergenceError(f"{cfg.name}: could not bracket the critical size for mu_wall={mu_wall:g}")
    x = brentq(f, lo, hi, xtol=1e-14, rtol=8.9e-16)
    size = math.exp(x)
    check_scaled_size(size, material)
    r = last.get(x) or solve(cfg, size, material, bc, method, tol or default_rtol(size, material, method, cfg), surface)
    # slope d log e / d log size from the final bracket, to map the threshold error
    h = 1e-4
    slope = (f(x + h) - f(x - h)) / (2 * h)
    err = size * (r.error / r.excess) / abs(slope) + size * 1e-13
    return CriticalSizeResult(cfg.name, bc, material, mu_wall, size, err, r.method, surface, warn)
