"""Make ``tests/data/extreme.csv``: thresholds at extreme sizes, A and mu_s,
to >= 30 significant digits, by methods that share nothing with the package.

Independent of the package under test (imports nothing from ``flowthreshold``):

* incline: the exact formula, e = (k A / H)^2, k = pi/2 or pi, at DPS digits.
* chute: the thesis closed form (Airy, model.md eq. 3.19) in mpmath, unscaled.
* annular and shear-gravity: *Taylor-series shooting* of the ODE itself at DPS
  digits (the closed forms' K_{i alpha} and W_{kappa,1/2} do not converge in
  mpmath beyond sizes ~1e4, model.md section 5).  Both ODEs have polynomial
  coefficients once multiplied out,

      annular, rho = r/R, s = R/A:     rho^2 g'' + rho g' + s^2 (mu_w - mu_s rho^2) g = 0,
      shear, zeta = (z + l)/A, L = l/A:        zeta g'' + (mu_w L - mu_s zeta) g = 0,

  so the Taylor coefficients about any regular point follow from a short
  recurrence.  The solution is started at a far point X, where the WKB decay
  exponent from the turning point is >= 60 (the growing solution's share then is
  below e^-120 by the time the wall is reached), and integrated inward to the
  wall in steps of at most half the distance to the singular point 0 and at
  most 2 local wavelengths/decay lengths, each step summed until the terms are
  below 10^-(DPS + 5) of the solution.  The wall function (g' for Neumann, g
  for Dirichlet) is scanned upward in e from well below the root, its first sign
  change refined by the Illinois method to 10^-(DPS - 10), and the solution at
  the root is checked to have no interior zero (by Sturm's oscillation theorem
  the ground state, so the threshold and not a higher mode).

Run:  python tests/data/make_extreme_references.py   (about 20 minutes on 2 cores)
      python tests/data/make_extreme_references.py --bench   (the 20 references that
      ``flowthreshold bench`` ships in flowthreshold/data/bench_references.csv)
Columns: configuration, bc, mu_s, A, size, excess (mu_wall - mu_s, 32 digits),
threshold.
"""

from __future__ import annotations

import csv
import sys
from multiprocessing import Pool
from pathlib import Path

import mpmath as mp

DPS = 50
OUT = Path(__file__).with_name("extreme.csv")
SIZES = ["1e-2", "1", "1e2", "1e4", "1e6"]
AS = ["1e-3", "0.9", "10"]
MU_S = ["1e-3", "0.272", "1"]
CASES = [("incline", "dirichlet"), ("incline", "dirichlet-both"), ("chute", "neumann"), ("chute", "dirichlet"),
         ("annular", "neumann"), ("annular", "dirichlet"), ("shear-gravity", "neumann"),
         ("shear-gravity", "dirichlet")]
AI1P = mp.mpf("1.018792971647471089017324")  # |first zero of Ai'|
AI1 = mp.mpf("2.338107410459767038489197")  # |first zero of Ai|


# ---------------------------------------------------------------- Taylor shooting

def taylor_step(P, xc, g, dg, h, tol):
    """Advance (g, g') from xc to xc + h for sum_i P_i(x) g^(i) = 0, P = (P0, P1, P2)
    polynomial coefficient lists (ascending powers of x)."""
    # re-expand each P_i about xc: P_i(xc + t) = sum_j p[i][j] t^j
    p = []
    for coef in P:
        n = len(coef)
        q = [mp.mpf(0)] * n
        for k in range(n):  # binomial re-expansion
            ck = coef[k]
            if ck == 0:
                continue
            b = mp.mpf(1)
            for j in range(k + 1):
                q[j] += ck * b * xc ** (k - j)
                b = b * (k - j) / (j + 1)
        p.append(q)
    p0, p1, p2 = p
    c = [g, dg]
    val, der = g + dg * h, dg
    hp = h  # h^(k+1); becomes h^(k+2) for the new coefficient c[k+2]
    k = 0
    small = 0
    while True:
        # coefficient of t^k in the ODE: solve for c[k+2]
        s = mp.mpf(0)
        for j in range(1, len(p2)):
            if k - j + 2 >= 0 and k - j + 2 < len(c):
                s += p2[j] * (k - j + 2) * (k - j + 1) * c[k - j + 2]
        for j in range(len(p1)):
            if 0 <= k - j + 1 < len(c):
                s += p1[j] * (k - j + 1) * c[k - j + 1]
        for j in range(len(p0)):
            if 0 <= k - j < len(c):
                s += p0[j] * c[k - j]
        cn = -s / (p2[0] * (k + 2) * (k + 1))
        c.append(cn)
        dterm = (k + 2) * cn * hp  # its share of g'(xc + h)
        hp = hp * h
        term = cn * hp  # c[k+2] h^(k+2)
        val += term
        der += dterm
        mag = abs(val) + abs(der * h)
        if abs(term) <= tol * mag and abs(dterm * h) <= tol * mag:
            small += 1
            if small >= 3:
                return val, der
        else:
            small = 0
        k += 1
        if k > 4000:
            raise RuntimeError("Taylor series did not converge")


def shoot(P, X, a, Q, tol):
    """Integrate from X (g = 0, g' = -1) down to a; returns (g(a), g'(a), sign changes)."""
    x, g, dg = X, mp.mpf(0), mp.mpf(-1)
    zeros = 0
    while x > a:
        h = min(x - a, x / 2, 2 / (mp.sqrt(abs(Q(x))) + 1 / x))
        while h * mp.sqrt(abs(Q(x - h))) > 2:  # the potential grows towards the wall
            h /= 2
        h = -h
        g2, dg2 = taylor_step(P, x, g, dg, h, tol)
        if g != 0 and mp.sign(g2) != mp.sign(g) and x + h > a:
            zeros += 1
        # rescale to keep numbers moderate (only signs and ratios matter)
        sc = abs(g2) + abs(dg2)
        x, g, dg = x + h, g2 / sc, dg2 / sc
    return g, dg, zeros


def ode(config, size, mu_s, A, e):
    """(P, wall point, Q = |potential| for step control, far point function)."""
    mu_w = mu_s + e
    if config == "annular":
        s = size / A
        P = ([s * s * mu_w, 0, -s * s * mu_s], [0, 1], [0, 0, 1])
        Q = lambda x: s * s * (mu_w / x**2 - mu_s)  # noqa: E731
        turn = mp.sqrt(mu_w / mu_s)
        expo = lambda X: s * mp.quad(lambda r: mp.sqrt(mu_s - mu_w / r**2), [turn, X])  # noqa: E731
        return P, mp.mpf(1), Q, turn, expo
    L = size / A
    P = ([mu_w * L, -mu_s], [0], [0, 1])
    Q = lambda x: mu_w * L / x - mu_s  # noqa: E731
    turn = mu_w * L / mu_s
    expo = lambda X: mp.quad(lambda z: mp.sqrt(mu_s - mu_w * L / z), [turn, X])  # noqa: E731
    return P, L, Q, turn, expo


def far_point(config, size, mu_s, A, e_hi, target=60):
    _, a, _, turn, expo = ode(config, size, mu_s, A, e_hi)
    start = max(turn, a)
    d = max(start - a, start * mp.mpf("1e-15"))
    X = start + d
    while mp.re(expo(X)) < target:
        d *= 2
        X = start + d
    return X


def shoot_threshold(config, bc, size, mu_s, A):
    tol = mp.mpf(10) ** (-(DPS + 5))
    guess = asym(config, bc, size, mu_s, A)
    # The scan start only saves time: whatever root is found is certified as the
    # ground state by its eigenfunction having no interior zero (checked below).
    e_lo = guess / 2
    e_hi = guess * 10  # widened below: small sizes lie far above the large-size law
    while True:
        X = far_point(config, size, mu_s, A, e_hi)

        def F(e, X=X):
            P, a, Q, _, _ = ode(config, size, mu_s, A, e)
            g, dg, _ = shoot(P, X, a, Q, tol)
            return dg if bc == "neumann" else g

        e, f = e_lo, F(e_lo)
        step = mp.mpf("1.4")  # any step: the root found is certified nodeless below
        found = None
        while e < e_hi:
            e2 = e * step
            f2 = F(e2)
            if mp.sign(f2) != mp.sign(f):
                found = (e, e2, f, f2)
                break
            e, f = e2, f2
        if found:
            break
        e_lo, e_hi = e_hi / 2, e_hi * 100
    a, b, fa, fb = found
    root = illinois(F, a, b, fa, fb)
    P, wall, Q, _, _ = ode(config, size, mu_s, A, root)
    _, _, zeros = shoot(P, X, wall, Q, tol)
    if zeros:
        raise RuntimeError(f"{config} {bc} {size} {mu_s} {A}: root has {zeros} interior zeros")
    return root


def illinois(F, a, b, fa, fb):
    side = 0
    tol = mp.mpf(10) ** (10 - DPS)
    for _ in range(500):
        c = (a * fb - b * fa) / (fb - fa)
        if abs(b - a) <= tol * abs(c):
            return c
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
    raise RuntimeError("Illinois did not converge")


# ---------------------------------------------------------------- closed forms

def asym(config, bc, size, mu_s, A):
    z = AI1P if bc == "neumann" else AI1
    if config == "chute":
        return z * (2 * A * mu_s / size) ** (mp.mpf(2) / 3)
    if config == "annular":
        return z * (2 * mu_s) ** (mp.mpf(2) / 3) * (size / A) ** (-mp.mpf(2) / 3)
    return z * (mu_s * A / size) ** (mp.mpf(2) / 3)


def chute_threshold(bc, size, mu_s, A):
    def F(e):
        c = (2 * A * (mu_s + e) / size) ** (mp.mpf(2) / 3)
        s0, s1 = mu_s / c, -e / c
        a0p, b0p = mp.airyai(s0, 1), mp.airybi(s0, 1)
        if bc == "neumann":
            return a0p * mp.airybi(s1, 1) - b0p * mp.airyai(s1, 1)
        return a0p * mp.airybi(s1) - b0p * mp.airyai(s1)

    # scan upward from far below both the large-W law and mu_s
    e = min(asym("chute", bc, size, mu_s, A), mu_s) / 1000
    f = F(e)
    while True:
        e2 = e * mp.mpf("1.1")
        f2 = F(e2)
        if mp.sign(f2) != mp.sign(f):
            return illinois(F, e, e2, f, f2)
        e, f = e2, f2


def one(job):
    config, bc, size, A, mu_s = job
    with mp.workdps(DPS):
        s, a, m = mp.mpf(size), mp.mpf(A), mp.mpf(mu_s)
        if config == "incline":
            k = mp.pi / 2 if bc == "dirichlet" else mp.pi
            e = (k * a / s) ** 2
        elif config == "chute":
            e = chute_threshold(bc, s, m, a)
        else:
            e = shoot_threshold(config, bc, s, m, a)
        return [config, bc, mu_s, A, size, mp.nstr(e, 32), mp.nstr(m + e, 32)]


BENCH_OUT = Path(__file__).parents[2] / "flowthreshold" / "data" / "bench_references.csv"
BENCH_SIZES = ["1", "20", "200", "2000", "1e5"]
BENCH_CASES = [("incline", "dirichlet"), ("shear-gravity", "neumann"), ("annular", "neumann"), ("chute", "neumann")]


def main():
    out = OUT
    if sys.argv[1:] == ["--bench"]:  # the references `flowthreshold bench` ships with (disks, default walls)
        jobs = [(c, b, s, "0.9", "0.272") for c, b in BENCH_CASES for s in BENCH_SIZES]
        out = BENCH_OUT
    else:
        jobs = [(c, b, s, a, m) for c, b in CASES for s in SIZES for a in AS for m in MU_S]
        if len(sys.argv) > 1:  # a quick look at a subset: python make_extreme_references.py annular
            jobs = [j for j in jobs if j[0] in sys.argv[1:]]
            out = OUT.with_name("extreme_subset.csv")
    with Pool(2) as pool:
        rows = []
        for k, row in enumerate(pool.imap(one, jobs)):
            rows.append(row)
            print(f"{k + 1}/{len(jobs)}", *row, file=sys.stderr, flush=True)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_suffix(".tmp")
    with tmp.open("w", newline="") as fh:
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(["configuration", "bc", "mu_s", "A", "size", "excess", "threshold"])
        w.writerows(rows)
    tmp.replace(out)


if __name__ == "__main__":
    main()
