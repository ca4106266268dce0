"""Root finding: scalar Brent, vectorised Illinois, a safeguarded Newton
iteration with a bracket, and sign-change scans.  Pure Python and numpy (no
scipy.optimize import on any path: it costs ~0.4 s cold)."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from ..errors import ConvergenceError
from .errormodel import EPS


def brent(f: Callable[[float], float], a: float, b: float, fa: float | None = None, fb: float | None = None,
          xtol: float = 0.0, rtol: float = 4 * EPS, maxiter: int = 200) -> tuple[float, float]:
    """A root of ``f`` in [a, b] (f(a), f(b) of opposite sign) by Brent's method.

    Returns (root, final bracket width).  Stops when the bracket is below
    ``xtol + rtol |root|`` or f is exactly zero."""
    fa = f(a) if fa is None else fa
    fb = f(b) if fb is None else fb
    if fa == 0:
        return a, 0.0
    if fb == 0:
        return b, 0.0
    if (fa > 0) == (fb > 0):
        raise ConvergenceError(f"no sign change in [{a:.6g}, {b:.6g}]")
    c, fc = a, fa
    d = e = b - a
    for _ in range(maxiter):
        if (fb > 0) == (fc > 0):
            c, fc = a, fa
            d = e = b - a
        if abs(fc) < abs(fb):
            a, b, c = b, c, b
            fa, fb, fc = fb, fc, fb
        tol = 2 * EPS * abs(b) + 0.5 * (xtol + rtol * abs(b))
        m = 0.5 * (c - b)
        if fb == 0:  # an exact zero: the root's uncertainty is f's own (the caller's estimate)
            return b, 0.0
        if abs(m) <= tol:
            return b, abs(c - b)
        if abs(e) >= tol and abs(fa) > abs(fb):
            s = fb / fa
            if a == c:
                p, q = 2 * m * s, 1 - s
            else:
                q, r = fa / fc, fb / fc
                p = s * (2 * m * q * (q - r) - (b - a) * (r - 1))
                q = (q - 1) * (r - 1) * (s - 1)
            if p > 0:
                q = -q
            else:
                p = -p
            if 2 * p < min(3 * m * q - abs(tol * q), abs(e * q)):
                e, d = d, p / q
            else:
                d = e = m
        else:
            d = e = m
        a, fa = b, fb
        b = b + (d if abs(d) > tol else math.copysign(tol, m))
        fb = f(b)
    raise ConvergenceError(f"Brent's method did not converge in {maxiter} iterations near {b:.16g}")


def sign_changes(values: np.ndarray) -> np.ndarray:
    """Indices k with values[k], values[k + 1] of opposite sign (finite values only)."""
    v = np.asarray(values, float)
    ok = np.isfinite(v[:-1]) & np.isfinite(v[1:])
    return np.nonzero(ok & (np.signbit(v[:-1]) != np.signbit(v[1:])) & (v[:-1] != 0))[0]


def newton_bracketed(f: Callable[[float], tuple[float, float]], lo: float, hi: float, flo: float, fhi: float,
                     x0: float, xtol: float, maxiter: int = 60) -> tuple[float, float, int]:
    """Root of f in [lo, hi] (f(lo), f(hi) of opposite signs) by Newton's method
    with the bracket as a safeguard (bisection when a step leaves it).

    ``f(x)`` returns (value, derivative).  Returns (root, last step size or
    bracket width, evaluations).  Stops when a step is below ``xtol``."""
    if (flo > 0) == (fhi > 0):
        raise ConvergenceError(f"no sign change in [{lo:.6g}, {hi:.6g}]")
    rising = fhi > 0
    x = min(max(x0, lo), hi)
    step = hi - lo
    for k in range(1, maxiter + 1):
        fx, dfx = f(x)
        if fx == 0:
            return x, 0.0, k
        if (fx > 0) == rising:
            hi = x
        else:
            lo = x
        new = x - fx / dfx if dfx != 0 and math.isfinite(dfx) else math.nan
        if not (lo < new < hi):
            new = 0.5 * (lo + hi)
        step = abs(new - x)
        x = new
        if step <= xtol or hi - lo <= xtol:
            return x, max(step, 0.0), k
    raise ConvergenceError(f"Newton's method did not converge in {maxiter} steps near {x:.16g}")


def solve_increasing(f: Callable[[float], float], target: float, start: float = 1.0,
                     rtol: float = 1e-13) -> float:
    """x >= 0 with f(x) = target for f increasing from f(0) <= target (doubling, then Brent)."""
    lo, hi = 0.0, max(start, 1e-300)
    flo = f(lo) - target
    if flo > 0:
        return 0.0
    fhi = f(hi) - target
    for _ in range(2000):
        if fhi >= 0:
            break
        lo, flo = hi, fhi
        hi *= 2.0
        fhi = f(hi) - target
    else:
        raise ConvergenceError("solve_increasing: the target is not reached")
    return brent(lambda x: f(x) - target, lo, hi, flo, fhi, rtol=rtol)[0]


def wkb_cut(kappa: Callable[[np.ndarray], np.ndarray], target: float, start: float = 1.0,
            points: int = 2049) -> float:
    """The smallest U >= 0 with int_0^U kappa(u) du >= ``target`` for a local decay
    rate kappa >= 0 (zero before the turning point), by the trapezoid rule on
    [0, U_max], U_max doubled from ``start`` until it holds."""
    return float(wkb_cuts(lambda u: np.asarray(kappa(u), float)[None, :], target, start, points)[0])


def wkb_cuts(kappa: Callable[[np.ndarray], np.ndarray], target: float, start: float = 1.0,
             points: int = 2049) -> np.ndarray:
    """:func:`wkb_cut` for many rates at once: ``kappa(u)`` gives one row of rates per
    problem, (n, u.size); the cut of every row (U_max doubled until all reach it)."""
    hi = max(start, 1e-6)
    for _ in range(200):
        u = np.linspace(0.0, hi, points)
        k = np.asarray(kappa(u), float)
        cum = np.concatenate([np.zeros((k.shape[0], 1)), np.cumsum(0.5 * (k[:, 1:] + k[:, :-1]) * np.diff(u), axis=1)],
                             axis=1)
        if np.all(cum[:, -1] >= target):
            return u[np.argmax(cum >= target, axis=1)]
        hi *= 2.0
    raise ConvergenceError("wkb_cut: the decay exponent does not reach its target")
