"""Make the high-precision reference thresholds in ``tests/data/thresholds.csv``.

Independent of the package under test: this script imports nothing from
``flowthreshold``.  It evaluates the thesis' closed forms (model.md section 3)
with mpmath at ``DPS`` significant digits, in their plain unscaled form
(mpmath's exponent range makes scaling unnecessary), finds the *first* sign
change of the characteristic function by scanning the excess
e = mu_wall - mu_s upward from 0 in steps of a tenth of the large-size
asymptotic estimate (far below the gap to the second root, which is at least
1.7x the first), and refines it by bracketed root finding.

The flowthreshold code under test uses other routes (scaled double-precision
Airy functions, Chebyshev collocation of the ODE in a log-mapped coordinate), so
agreement is a check of one method by another.

Run:  python tests/data/make_references.py  (about 5-15 minutes on 2 cores).
Columns: configuration, bc, mu_s, A, mu_2, size, excess (mu_wall - mu_s, 35
significant digits), threshold.
"""

from __future__ import annotations

import csv
import sys
from pathlib import Path

import mpmath as mp

DPS = 45
OUT = Path(__file__).with_name("thresholds.csv")

AI1P = mp.mpf("1.018792971647471089017324")  # |first zero of Ai'|
AI1 = mp.mpf("2.338107410459767038489197")   # |first zero of Ai|

SIZES = [1, 2, 5, 10, 11, 11.75, 20, 23.5, 26, 30, 40, 47, 50, 51, 60,
         93.5, 100, 101, 200, 500, 1000]


def asym(config, bc, size, mu_s, A):
    """Leading large-size excess, used only to set the scan step."""
    z = AI1P if bc == "neumann" else AI1
    if config == "chute":
        return z * (2 * A * mu_s / size) ** (mp.mpf(2) / 3)
    if config == "annular":
        return z * (2 * mu_s) ** (mp.mpf(2) / 3) * (size / A) ** (-mp.mpf(2) / 3)
    if config == "shear-gravity":
        return z * (mu_s * A / size) ** (mp.mpf(2) / 3)
    raise ValueError(config)


def charfun(config, bc, size, mu_s, A):
    size = mp.mpf(size)
    if config == "chute":
        def F(e):
            mu_w = mu_s + e
            c = (2 * A * mu_w / size) ** (mp.mpf(2) / 3)
            s0, s1 = mu_s / c, -e / c
            a0p, b0p = mp.airyai(s0, 1), mp.airybi(s0, 1)
            if bc == "neumann":
                return a0p * mp.airybi(s1, 1) - b0p * mp.airyai(s1, 1)
            return a0p * mp.airybi(s1) - b0p * mp.airyai(s1)
    elif config == "annular":
        x = mp.sqrt(mu_s) * size / A
        def F(e):
            nu = 1j * mp.sqrt(mu_s + e) * size / A
            if bc == "neumann":
                return mp.re(mp.besselk(nu - 1, x) + mp.besselk(nu + 1, x))
            return mp.re(mp.besselk(nu, x))
    elif config == "shear-gravity":
        z0 = 2 * mp.sqrt(mu_s) * size / A
        def F(e):
            k = (mu_s + e) * size / (2 * mp.sqrt(mu_s) * A)
            if bc == "neumann":
                return (z0 / 2 - k) * mp.whitw(k, 0.5, z0) - mp.whitw(k + 1, 0.5, z0)
            return mp.whitw(k, 0.5, z0)
    else:
        raise ValueError(config)
    return F


def refine(F, a, b, fa, fb):
    """Illinois (modified regula falsi) on a sign-change bracket, to DPS-8 digits."""
    tol = mp.mpf(10) ** (8 - mp.mp.dps)
    side = 0
    while abs(b - a) > tol * abs(b):
        c = (a * fb - b * fa) / (fb - fa)
        if not (min(a, b) < c < max(a, b)):
            c = (a + b) / 2
        fc = F(c)
        if fc == 0:
            return c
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
    return (a + b) / 2


def first_root(config, bc, size, mu_s, A):
    F = charfun(config, bc, size, mu_s, A)
    step = asym(config, bc, mp.mpf(size), mu_s, A) / 10
    a = step / 100
    fa = F(a)
    for _ in range(2000):
        b = a + step
        fb = F(b)
        if mp.sign(fa) != mp.sign(fb):
            return refine(F, a, b, fa, fb)
        a, fa = b, fb
    raise RuntimeError(f"no root found: {config} {bc} {size}")


def main() -> None:
    rows = []
    with mp.workdps(DPS):
        for mu_s_s, A_s in (("0.272", "0.9"), ("0.3819", "0.48")):
            mu_s, A = mp.mpf(mu_s_s), mp.mpf(A_s)
            sizes = SIZES if mu_s_s == "0.272" else [1, 10, 100, 1000]
            for config in ("chute", "annular", "shear-gravity"):
                for bc in ("neumann", "dirichlet"):
                    for size in sizes:
                        e = first_root(config, bc, size, mu_s, A)
                        rows.append((config, bc, mu_s_s, A_s, "", repr(size), mp.nstr(e, 35), mp.nstr(mu_s + e, 35)))
                        print(*rows[-1], flush=True, file=sys.stderr)
        # Inclined plane, linear law (exact formula) and Jop law (glass beads).
        for mu_s_s, A_s, mu2_s in (("0.272", "0.9", ""), ("0.3819", "0.48", "0.6435")):
            mu_s, A = mp.mpf(mu_s_s), mp.mpf(A_s)
            for bc, k in (("dirichlet", mp.pi / 2), ("dirichlet-both", mp.pi)):
                for size in SIZES:
                    E = (k * A / mp.mpf(size)) ** 2
                    if mu2_s:
                        dmu = mp.mpf(mu2_s) - mu_s
                        e = E * dmu / (dmu + E)
                    else:
                        e = E
                    rows.append(("incline", bc, mu_s_s, A_s, mu2_s, repr(size), mp.nstr(e, 35), mp.nstr(mu_s + e, 35)))
    with OUT.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["configuration", "bc", "mu_s", "A", "mu_2", "size", "excess", "threshold"])
        w.writerows(rows)
    print(f"wrote {len(rows)} rows to {OUT}", file=sys.stderr)


if __name__ == "__main__":
    main()
