"""Special-function constants and the mpmath machinery of the oracle routes.

mpmath is imported lazily and always with scoped precision (``workdps``); its
own exceptions never escape: they become ConvergenceError.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from functools import cache

import numpy as np

from ..errors import ConvergenceError
from . import errormodel as em

AIRY_AIP_ZERO1 = 1.0187929716474710890
"""|a'_1|, the first zero of Ai' (DLMF table 9.9.1)."""

AIRY_AI_ZERO1 = 2.3381074104597670385
"""|a_1|, the first zero of Ai (DLMF table 9.9.1)."""


AIRY_CEPHES_TOP = 10.0
"""scipy.special.airy evaluates cephes on [-10, 10] (0.1 us a point) and AMOS beyond
(1-3 us); ``airye`` is AMOS everywhere, and its scaled Ai' is off by up to 200 ulp on
[1, 2].  :func:`airy_prime_ratio` uses cephes up to here and the asymptotic series
beyond."""

_TAYLOR_WINDOW = (1.0, 2.1)
"""Where cephes sums Ai' from a power series that cancels (up to 74 ulp measured):
:func:`airy_prime_ratio` takes Ai' there from its Taylor series about 1.55."""

_TAYLOR_AT = 1.55
_AI_AT = 0.0670133701300650484764133142239  # Ai(1.55) (mpmath, 30 digits)
_AIP_AT = -0.0920943451479038145997108646631  # Ai'(1.55)
_TAYLOR_TERMS = 21


def _taylor_aip() -> tuple[float, ...]:
    """Coefficients of Ai'(1.55 + h) in h, from y'' = x y about 1.55: (n+2)(n+1) a_{n+2} =
    1.55 a_n + a_{n-1} for Ai's own, then the derivative's."""
    a = [_AI_AT, _AIP_AT, 0.5 * _TAYLOR_AT * _AI_AT]
    for n in range(1, _TAYLOR_TERMS - 1):
        a.append((_TAYLOR_AT * a[n] + a[n - 1]) / ((n + 2) * (n + 1)))
    return tuple((n + 1) * a[n + 1] for n in range(_TAYLOR_TERMS))


_AIP_TAYLOR = _taylor_aip()

_SERIES_TERMS = 8


def _series_v() -> tuple[float, ...]:
    """v_k of the asymptotic series of Ai' and Bi' (DLMF 9.7.2): u_k = (2k+1)(2k+3)...(6k-1)
    / (216^k k!), v_k = -(6k+1)/(6k-1) u_k, k = 0.._SERIES_TERMS (the last one only bounds
    the truncation)."""
    u, v = 1.0, [1.0]
    for k in range(1, _SERIES_TERMS + 1):
        u *= (6 * k - 5) * (6 * k - 3) * (6 * k - 1) / ((2 * k - 1) * 216.0 * k)
        v.append(-(6 * k + 1) / (6 * k - 1) * u)
    return tuple(v)


_SERIES_V = _series_v()


def airy_prime_ratio(x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For x >= 0: r = Ai'(x)/Bi'(x), its derivative q = dr/dx = x/(pi Bi'(x)^2) (Ai'' = x Ai,
    Bi'' = x Bi, Wronskian 1/pi), both underflowing to 0 rather than overflowing, and a bound
    on r's relative error: (errormodel.AIRY_RATIO_ULPS + 3 zeta) eps, zeta = 2/3 x^1.5 (the
    exponential's argument is rounded), beyond AIRY_CEPHES_TOP plus twice the first
    neglected term of the series.

    Up to AIRY_CEPHES_TOP: scipy's (cephes) Ai' and Bi', Ai' on _TAYLOR_WINDOW from its
    Taylor series; beyond, with P(t) = sum v_k t^k (DLMF 9.7.6, 9.7.8):
    r = -exp(-2 zeta) P(-1/zeta) / (2 P(1/zeta)), q = sqrt(x) exp(-2 zeta) / P(1/zeta)^2."""
    x = np.asarray(x, float)
    if x.size == 1:  # a root finder's single point: the same arithmetic on floats
        one = _airy_prime_ratio_one(float(x.reshape(-1)[0]))
        return tuple(np.full(x.shape, v) for v in one)  # type: ignore[return-value]
    r, q, rel = np.empty(x.shape), np.empty(x.shape), np.empty(x.shape)
    high = x > AIRY_CEPHES_TOP
    low = ~high  # NaN goes to cephes (and stays NaN)
    if np.any(low):
        xl = x[low]
        _, aip, _, bip = scipy_airy()(xl)
        window = (xl > _TAYLOR_WINDOW[0]) & (xl <= _TAYLOR_WINDOW[1])
        if np.any(window):
            aip[window] = _aip_taylor(xl[window] - _TAYLOR_AT)
        r[low], q[low] = aip / bip, xl / (math.pi * bip * bip)
        rel[low] = _ratio_bound((2.0 / 3.0) * xl * np.sqrt(xl))
    if np.any(high):
        xh = x[high]
        r[high], q[high], rel[high] = _airy_series(xh, np.sqrt(xh))
    return r, q, rel


def _ratio_bound(zeta):
    """The bound on the ratio's rounding: (errormodel.AIRY_RATIO_ULPS + 3 zeta) eps."""
    return em.EPS * (em.AIRY_RATIO_ULPS + 3.0 * zeta)


def _aip_taylor(h):
    """Ai'(_TAYLOR_AT + h) from its Taylor series (floats or arrays)."""
    out = 0.0
    for c in _AIP_TAYLOR[::-1]:
        out = out * h + c
    return out


def _airy_series(x, root):
    """(r, q, the bound on r's relative error) from the asymptotic series, x > AIRY_CEPHES_TOP
    (floats or arrays; ``root`` = sqrt(x))."""
    zeta = (2.0 / 3.0) * x * root
    t = 1.0 / zeta
    tt = t * t
    even, odd = 0.0, 0.0
    for k in range((_SERIES_TERMS - 1) // 2 * 2, -1, -2):  # P(t) = even(t^2) + t odd(t^2)
        even = even * tt + _SERIES_V[k]
        if k + 1 < _SERIES_TERMS:
            odd = odd * tt + _SERIES_V[k + 1]
    plus, minus = even + t * odd, even - t * odd
    with np.errstate(under="ignore"):
        damp = np.exp(-2.0 * zeta)
    rel = 2.0 * abs(_SERIES_V[_SERIES_TERMS]) * t ** _SERIES_TERMS + _ratio_bound(zeta)
    return -0.5 * damp * minus / plus, root * damp / (plus * plus), rel


@cache
def scipy_airy():
    """scipy.special.airy, imported on first use (scipy.special is not needed to import
    flowthreshold)."""
    from scipy.special import airy

    return airy


def _airy_prime_ratio_one(x: float) -> tuple[float, float, float]:
    """:func:`airy_prime_ratio` at one point (the same operations, on floats)."""
    if not x > AIRY_CEPHES_TOP:
        _, aip, _, bip = scipy_airy()(x)
        if _TAYLOR_WINDOW[0] < x <= _TAYLOR_WINDOW[1]:
            aip = _aip_taylor(x - _TAYLOR_AT)
        return float(aip / bip), float(x / (math.pi * bip * bip)), _ratio_bound((2.0 / 3.0) * x * math.sqrt(x))
    return tuple(float(v) for v in _airy_series(x, math.sqrt(x)))  # type: ignore[return-value]


def mp_root(make: Callable[[], Callable], e0: float, err0: float, dps: int) -> tuple[float, float]:
    """Refine a root of the mpmath function ``make()`` (of the excess; made inside
    the working precision, so its constants carry ``dps`` digits) next to ``e0``.

    The bracket starts at +-max(100 err0, 1e-9 e0) and widens tenfold up to five
    times; then the Illinois method runs to 10^(4 - dps) relative.  Returns
    (root as a float, final bracket width).  Any mpmath failure (no convergence
    of a special function at this precision) is a ConvergenceError."""
    import mpmath as mp

    try:
        with mp.workdps(dps):
            F = make()
            e0m = mp.mpf(e0)
            d = mp.mpf(max(100 * err0, 1e-9 * e0))
            for _ in range(6):
                a, b = e0m - d, e0m + d
                if a <= 0:
                    a = e0m / 2
                fa, fb = F(a), F(b)
                if mp.sign(fa) != mp.sign(fb):
                    break
                d *= 10
            else:
                raise ConvergenceError(f"the mpmath closed form has no sign change near excess {e0:.16g}")
            tol = mp.mpf(10) ** (4 - dps)
            side = 0
            for _ in range(400):
                if abs(b - a) <= tol * abs(b):
                    break
                c = (a * fb - b * fa) / (fb - fa)
                if not (min(a, b) < c < max(a, b)):
                    c = (a + b) / 2
                fc = F(c)
                if fc == 0:
                    return float(c), 0.0
                if mp.sign(fc) == mp.sign(fb):
                    b, fb = c, fc
                    if side == -1:
                        fa /= 2
                    side = -1
                else:
                    a, fa = c, fc
                    if side == 1:
                        fb /= 2
                    side = 1
            return float((a + b) / 2), float(abs(b - a))
    except ConvergenceError:
        raise
    except (mp.libmp.NoConvergence, ZeroDivisionError, ValueError, OverflowError) as exc:
        msg = " ".join(str(exc).split())[:120] or type(exc).__name__
        raise ConvergenceError(f"mpmath could not evaluate the closed form at {dps} digits ({msg})") from None
