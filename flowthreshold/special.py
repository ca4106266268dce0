"""Special-function helpers: Airy zeros, large-size asymptotics, WKB decay
lengths, and the mpmath closed forms (imported lazily)."""

from __future__ import annotations

import math

EPS = 2.220446049250313e-16

# First zeros of Ai' and Ai (DLMF 9.9, table 9.9.1), absolute values.
AIRY_AIP_ZERO1 = 1.0187929716474710890
AIRY_AI_ZERO1 = 2.3381074104597670385


def airy_zero(bc: str) -> float:
    """|a'_1| for a Neumann wall, |a_1| for a Dirichlet wall."""
    return AIRY_AIP_ZERO1 if bc == "neumann" else AIRY_AI_ZERO1


DECAY_EXPONENT = 22.0
"""WKB decay exponent at which a semi-infinite domain (or a decayed region) is
truncated: the eigenfunction there is exp(-22) ~ 3e-10 of its turning-point
value; the eigenvalue shift of the Dirichlet cut is of order the square, ~1e-19."""


def annular_cut(P: float, mu_s: float, mu_w: float, gamma: float) -> float:
    """u = log(r/R) at which the WKB decay integral beyond the turning point,
    P * int sqrt(mu_s e^{2u} - mu_w) du, equals ``gamma``.  Closed form of the
    integral: P (w - sqrt(mu_w) atan(w/sqrt(mu_w))), w = sqrt(mu_s e^{2u} - mu_w)."""
    from scipy.optimize import brentq

    sq = math.sqrt(mu_w)
    f = lambda w: P * (w - sq * math.atan(w / sq)) - gamma  # noqa: E731
    hi = 1.0
    while f(hi) < 0:
        hi *= 2.0
    w = brentq(f, 0.0, hi, xtol=1e-12 * hi)
    return 0.5 * math.log((w * w + mu_w) / mu_s)


def annular_decay(P: float, mu_s: float, mu_w: float, U: float) -> float:
    """The WKB decay exponent reached at u = U (0 before the turning point)."""
    w2 = mu_s * math.exp(2.0 * U) - mu_w
    if w2 <= 0:
        return 0.0
    w, sq = math.sqrt(w2), math.sqrt(mu_w)
    return P * (w - sq * math.atan(w / sq))


def shear_decay(L: float, mu_s: float, mu_w: float, U: float) -> float:
    """The WKB decay exponent reached at u = log(Z/L) = U."""
    a, b = mu_s, mu_w * L
    c2 = a * L * math.exp(U) / b
    if c2 <= 1:
        return 0.0
    th = math.acosh(math.sqrt(c2))
    return (b / math.sqrt(a)) * (math.sinh(th) * math.cosh(th) - th)


def shear_cut(L: float, mu_s: float, mu_w: float, gamma: float) -> float:
    """u = log(Z/L), Z = (z + l)/A, at which the WKB decay integral
    int sqrt(mu_s - mu_w L / Z) dZ from the turning point equals ``gamma``.
    With Z = (b/a) cosh^2(theta), a = mu_s, b = mu_w L the integral is
    (b/sqrt a)(sinh theta cosh theta - theta)."""
    from scipy.optimize import brentq

    a, b = mu_s, mu_w * L
    f = lambda th: (b / math.sqrt(a)) * (math.sinh(th) * math.cosh(th) - th) - gamma  # noqa: E731
    hi = 1.0
    while f(hi) < 0:
        hi *= 2.0
    th = brentq(f, 0.0, hi, xtol=1e-13 * hi)
    Z = (b / a) * math.cosh(th) ** 2
    return math.log(Z / L)


def mp_threshold(F, start, dps: int):
    """The Solve of an mpmath closed form F(excess), rooted next to ``start``
    (a double-precision Solve).  Error estimate: the final bracket, plus
    10^(4-dps) relative, plus two roundings to double."""
    from ._base import Solve

    root, width = mp_refine(F, start.excess, start.error, dps)
    e = float(root)
    return Solve(e, float(width) + 10.0 ** (4 - dps) * e + 2 * EPS * e, "mpmath", dps)


def mp_refine(F, e0: float, err0: float, dps: int):
    """Refine a root of the mpmath function F (of the excess) near ``e0`` by the
    Illinois method on a sign-change bracket; returns (root as mpf, bracket width).

    The bracket starts at +-max(100 err0, 1e-9 e0) and is widened tenfold up to
    five times; no sign change means the double-precision root was wrong, which
    is reported, never papered over."""
    import mpmath as mp

    from .errors import ConvergenceError

    with mp.workdps(dps):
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
            raise ConvergenceError(f"mpmath closed form has no sign change near excess {e0:.16g}")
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
                return c, mp.mpf(0)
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
        return (a + b) / 2, abs(b - a)
