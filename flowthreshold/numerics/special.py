"""Special-function constants and the mpmath machinery of the oracle routes.

mpmath is imported lazily and always with scoped precision (``workdps``); its
own exceptions never escape: they become ConvergenceError.
"""

from __future__ import annotations

from collections.abc import Callable

from ..errors import ConvergenceError

AIRY_AIP_ZERO1 = 1.0187929716474710890
"""|a'_1|, the first zero of Ai' (DLMF table 9.9.1)."""

AIRY_AI_ZERO1 = 2.3381074104597670385
"""|a_1|, the first zero of Ai (DLMF table 9.9.1)."""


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
