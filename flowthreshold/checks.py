"""Every range and tolerance check, in one place, used by every entry point
(library functions, loci, the command line).  Each failure is an InputError
whose message names the value and the allowed range."""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np

from .errors import InputError

SCALED_SIZE_RANGE = (1e-4, 1e15)
"""size/(A d) accepted.  The reference tables cover 1e-3 to 1e9 (tests/data);
one decade below and to 1e15 above were checked finite and consistent (the
excess is then ~1e-10 of mu_s and still carried to full relative precision)."""

MU_S_RANGE = (1e-4, 10.0)
"""mu_s accepted: the references cover 1e-3 to 1; a decade beyond each end."""

A_RANGE = (1e-6, 1e3)
"""A accepted; what matters is size/(A d), checked against SCALED_SIZE_RANGE."""

RTOL_RANGE = (1e-15, 1e-2)
"""Relative tolerances accepted.  Whether a route can meet a tight one is the
route's business: one that cannot says so (ConvergenceError), never returns."""

DOMAIN_LIMIT = 1e18
"""|x| accepted at a finite end of a generic-solver domain, in grain diameters (every
configuration fits: size/A <= 1e15 with A <= 1e3)."""


def fmt(v) -> str:
    """A number as users write it (``-5``, ``1e+20``), never a numpy repr."""
    try:
        f = float(v)
    except (TypeError, ValueError):
        return repr(v)
    return f"{f:g}"


def number(name: str, value, *, finite: bool = True) -> float:
    """``value`` as a float, or InputError naming it."""
    if isinstance(value, bool):
        raise InputError(f"{name}={value!r} is not a number; allowed: a finite number")
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{name}={value!r} is not a number; allowed: a finite number") from None
    if math.isnan(v) or (finite and math.isinf(v)):
        raise InputError(f"{name}={fmt(v)} is not a finite number; allowed: a finite number")
    return v


def positive(name: str, value, *, allow_zero: bool = False) -> float:
    """A finite number > 0 (or >= 0)."""
    v = number(name, value)
    if not (v >= 0 if allow_zero else v > 0):
        raise InputError(f"{name}={fmt(v)} is out of range; allowed: a finite number {'>= 0' if allow_zero else '> 0'}")
    return v


def in_range(name: str, value, lo: float, hi: float, *, lo_open: bool = False, hi_open: bool = False,
             why: str = "") -> float:
    """A finite number in [lo, hi] (ends open where said)."""
    v = number(name, value)
    ok_lo = v > lo if lo_open else v >= lo
    ok_hi = v < hi if hi_open else v <= hi
    if not (ok_lo and ok_hi):
        left = "<" if lo_open else "<="
        right = "<" if hi_open else "<="
        raise InputError(f"{name}={fmt(v)} is out of range; allowed: {fmt(lo)} {left} {name} {right} {fmt(hi)}"
                         + (f" ({why})" if why else ""))
    return v


def rtol(value) -> float:
    return in_range("rtol", value, *RTOL_RANGE)


def mu_s(value) -> float:
    return in_range("mu_s", value, *MU_S_RANGE, why="the range the tool is tested on")


def amplitude(value) -> float:
    return in_range("A", value, *A_RANGE)


def size(value, A: float, symbol: str = "size") -> float:
    """A system size over d, checked as size/A against SCALED_SIZE_RANGE."""
    s = positive(symbol, value)
    lo, hi = SCALED_SIZE_RANGE
    if not lo <= s / A <= hi:
        raise InputError(f"{symbol}={fmt(s)} is out of range for A={fmt(A)}: {symbol}/A={s / A:.3g}; allowed: "
                         f"{fmt(lo)} <= {symbol}/A <= {fmt(hi)}, i.e. {lo * A:.3g} <= {symbol} <= {hi * A:.3g}")
    return s


def sizes(values: Iterable, A: float, symbol: str = "size") -> list[float]:
    """Every value checked as :func:`size` (an array is checked at once; the first
    value out of range is reported by the scalar check)."""
    if isinstance(values, np.ndarray) and values.dtype.kind == "f" and values.ndim == 1:
        lo, hi = SCALED_SIZE_RANGE
        with np.errstate(invalid="ignore"):
            bad = ~(np.isfinite(values) & (values > 0) & (values / A >= lo) & (values / A <= hi))
        out = [size(v, A, symbol) for v in values.tolist()] if np.any(bad) else values.tolist()
    else:
        out = [size(v, A, symbol) for v in values]
    if not out:
        raise InputError("the size list is empty; allowed: one or more sizes > 0")
    return out


def angle_deg(value) -> float:
    return in_range("angle", value, 0.0, 90.0, lo_open=True, hi_open=True, why="degrees")


def points(name: str, value, lo: int = 2, hi: int = 100_000) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        try:
            if float(value) != int(value):
                raise ValueError
            value = int(value)
        except (TypeError, ValueError):
            raise InputError(f"{name}={value!r} is not an integer; allowed: {lo} <= {name} <= {hi}") from None
    if not lo <= value <= hi:
        raise InputError(f"{name}={value} is out of range; allowed: {lo} <= {name} <= {hi}")
    return value


def choice(name: str, value, allowed: Iterable[str]) -> str:
    allowed = tuple(allowed)
    if value not in allowed:
        raise InputError(f"{name}={value!r} is not allowed; allowed: {', '.join(allowed)}")
    return str(value)


def wall_stress(cfg, mu_wall, angle):
    """mu_wall from ``mu_wall`` or, on a configuration with an angle, from ``angle``
    in degrees (its tangent); None when neither is given."""
    if angle is not None:
        if not cfg.angle:
            raise InputError(f"angle_deg applies to incline only, not {cfg.name}; give mu_wall")
        if mu_wall is not None:
            raise InputError("give mu_wall or angle_deg, not both")
        return math.tan(math.radians(angle_deg(angle)))
    return mu_wall
