"""Make ``tests/data/flows.csv``: steady NGF flows above the threshold, to >= 20
significant digits, by a method that shares nothing with the package (imports
nothing from ``flowthreshold``).

    A^2 (w g')' / w + S(mu) g - b mu g^2 / sqrt(p) = 0,   w = r^m (geometry),

Method: Taylor-series shooting in mpmath at DPS digits (the Series arithmetic of
make_generic_references.py; the nonlinear term by its Cauchy-product
recurrence, O(n^2) a step), with the step set by the series' own tail.  The
shooting runs in the direction in which the wanted solution grows, so the
unwanted one dies out:

* a semi-infinite layer: from a far point X with the decaying solution
  (linear there: g ~ exp(-D) is below 1e-25 of its peak), inward to the wall;
  two X must agree; the unknown is the amplitude at X, found by Illinois on
  the wall condition (g' = 0 or g = 0) in log(amplitude), the root whose shot
  stays positive (``positive_root`` searches for it where widening finds another);
* a finite cell: from the far wall (g' = 0, or g = 0 with the slope unknown)
  inward, the same;
* the incline (p = z, the g^2 coefficient singular at the free surface): from
  the surface in s = sqrt(z), where g is smooth, with the Frobenius start
  g = g0 + (4/3) (b mu g0^2 / A^2) z^{3/2} - (S g0 / 2A^2) z^2 (error O(z^{5/2})
  at z = 1e-30), outward to the base, Illinois on g(H) = 0 in g0.

The speed functional v = int k mu g dx is integrated term by term with the
series.  Columns: case, configuration, size, bc, material, mu_wall, extent (far
wall or inf), v, and for the incline mean_speed (1/H int z mu g dz) as well.

Run:  python tests/data/make_flow_references.py   (about 40 minutes on 2 cores; WORKERS=n sets the
processes, FLOWS_OUT another output file; names on the command line run those cases only)
"""

from __future__ import annotations

import csv
import os
import sys
from multiprocessing import Pool
from pathlib import Path

import mpmath as mp

sys.path.insert(0, str(Path(__file__).parent))
from make_generic_references import Series, _eval  # noqa: E402

DPS = 30
BLOWUP = mp.mpf(10) ** 6
"""|g| beyond which a shot is taken to blow up (the flows here have g <= 30)."""
OUT = Path(os.environ.get("FLOWS_OUT", Path(__file__).with_name("flows.csv")))
Series.n = 36

# decimal material parameters: they differ from the package's doubles by ~1e-17, which moves S by
# 1e-17/(mu_2 - mu) relative near the Jop law's limit; in these cases (mu_2 - mu >= 0.17) that is < 1e-16
DISKS = {"mu_s": "0.272", "b": "1.168", "A": "0.9"}
BEADS = {"mu_s": "0.3819", "mu_2": "0.6435", "I0": "0.279", "A": "0.48"}


class Case:
    """mu(x) and p(x) as functions of a Series x (physical coordinate), the
    geometry weight exponent m with x = r - origin, the speed kernel k(x)."""

    def __init__(self, name, config, size, mu_w, material, bc, extent, mu, p, kernel, m=0, origin=0, far=None,
                 surface=False, mean=None):
        self.name, self.config, self.size, self.bc = name, config, mp.mpf(size), bc
        self.mu_w = mp.mpf(float(mu_w))  # the double the package is given, exactly
        self.material = material
        self.extent = extent  # a number (far wall), or "inf"
        self.mu, self.p, self.kernel, self.m, self.origin = mu, p, kernel, m, mp.mpf(origin)
        self.far = far or []
        self.surface = surface
        self.mean = mean
        mat = BEADS if material == "glass-beads" else DISKS
        self.A = mp.mpf(mat["A"])
        self.mu_s = mp.mpf(mat["mu_s"])
        if "mu_2" in mat:
            self.mu_2 = mp.mpf(mat["mu_2"])
            self.b = (self.mu_2 - self.mu_s) / mp.mpf(mat["I0"])
        else:
            self.mu_2 = None
            self.b = mp.mpf(mat["b"])

    def S(self, mu):
        if self.mu_2 is None:
            return mu - self.mu_s
        return (self.mu_2 - self.mu_s) * (mu - self.mu_s) / (self.mu_2 - mu)

    def coefficients(self, x0):
        """Series about x0 of S, c = b mu / sqrt(p), m/r, and k mu."""
        x = Series.var(x0)
        mu = self.mu(x)
        c = mu * self.b / self.p(x).sqrt()
        q = (self.m / (x + self.origin)) if self.m else Series.const(0)
        return self.S(mu), c, q, self.kernel(x) * mu


def _step_series(case, x0, g0, dg0, ser):
    """Taylor coefficients of g about x0 (g'' = (c g^2 - S g)/A^2 - (m/r) g')."""
    S, c, q, _ = ser
    n = Series.n
    a = [g0, dg0] + [mp.mpf(0)] * (n - 1)
    sq = []  # coefficients of g^2
    A2 = case.A**2
    for k in range(n - 1):
        sq.append(mp.fsum(a[i] * a[k - i] for i in range(k + 1)))
        cg2 = mp.fsum(c.c[j] * sq[k - j] for j in range(k + 1))
        sg = mp.fsum(S.c[j] * a[k - j] for j in range(k + 1))
        qg = mp.fsum(q.c[j] * (k - j + 1) * a[k - j + 1] for j in range(k + 1))
        a[k + 2] = ((cg2 - sg) / A2 - qg) / ((k + 1) * (k + 2))
    return a


def _integral(a, w, h):
    """int_0^h (sum a t^k)(sum w t^k) dt."""
    n = Series.n
    prod = [mp.fsum(a[i] * w[k - i] for i in range(k + 1)) for k in range(n + 1)]
    return mp.fsum(prod[k] * h ** (k + 1) / (k + 1) for k in range(n + 1))


def integrate(case, x0, x1, g, dg, cap=None, lows=None):
    """Shoot from x0 to x1 (either direction): (g, g', int k mu g, int x k mu g) at x1;
    ``lows`` (a list): the smallest g at the steps is appended to it."""
    tol = mp.mpf(10) ** (-(DPS + 3))
    x = mp.mpf(x0)
    sgn = 1 if x1 > x0 else -1
    v = mp.mpf(0)
    vm = mp.mpf(0)
    low = g
    for _ in range(200000):
        low = min(low, g)
        if x == x1:
            if lows is not None:
                lows.append(low)
            return g, dg, v, vm
        ser = case.coefficients(x)
        a = _step_series(case, x, g, dg, ser)
        top = max(abs(a[0]), mp.mpf(10) ** (-DPS * 3))
        tail = max(abs(a[-1]), abs(a[-2]) ** (mp.mpf(Series.n) / (Series.n - 1)), mp.mpf(10) ** (-10 * DPS))
        h = mp.mpf("0.5") * (tol * top / tail) ** (mp.mpf(1) / Series.n)
        if cap is not None:
            h = min(h, cap(x))
        h = min(h, abs(x1 - x)) * sgn
        w = ser[3].c
        v += _integral(a, w, h)
        if case.mean is not None:
            xw = (Series.var(0) + x).c  # x0 + t
            vm += _integral(a, [mp.fsum(xw[i] * w[k - i] for i in range(k + 1)) for k in range(Series.n + 1)], h)
        g, dg = _eval(a, h)
        x = x + h if abs(x1 - (x + h)) > abs(h) * mp.mpf(10) ** (-DPS) else x1
        if abs(g) > BLOWUP:  # the shot blows up (the g^2 term): report it at the end with its signs
            return mp.sign(g) * BLOWUP, sgn * mp.sign(g) * BLOWUP, v, vm
    raise RuntimeError(f"{case.name}: too many steps")


def illinois(F, lo, flo, hi, fhi, tol):
    for _ in range(400):
        if abs(hi - lo) <= tol * max(1, abs(hi)):
            break
        c = (lo * fhi - hi * flo) / (fhi - flo)
        if not (min(lo, hi) < c < max(lo, hi)):
            c = (lo + hi) / 2
        fc = F(c)
        if fc == 0:
            return c
        if (fc > 0) == (flo > 0):
            lo, flo = c, fc
            fhi /= 2
        else:
            hi, fhi = c, fc
            flo /= 2
    return (lo + hi) / 2


def bracket(F, x0, factor):
    """A sign change of F around x0 by geometric widening: (lo, flo, hi, fhi)."""
    lo, hi = x0 / factor, x0 * factor
    flo, fhi = F(lo), F(hi)
    for _ in range(80):
        if (flo > 0) != (fhi > 0):
            return lo, flo, hi, fhi
        lo, hi = lo / factor, hi * factor
        flo, fhi = F(lo), F(hi)
    raise RuntimeError("no bracket")


def wall_value(case, g, dg):
    return dg if case.bc == "neumann" else g


def solve_inward(case, X, amp_guess):
    """From the far end X inward to the wall at 0: returns v.  The unknown is
    log(amplitude) at X (decaying start: g' = -kappa g with kappa from S(X);
    a far wall: g' = 0, or g = 0 with slope -amplitude)."""
    X = mp.mpf(X)
    A2 = case.A**2
    if case.extent == "inf":
        S_far = case.S(case.mu(Series.const(X)).c[0])
        kappa = mp.sqrt(-S_far / A2)

        def start(amp):
            return amp, -kappa * amp
    elif case.bc == "neumann":
        def start(amp):
            return amp, mp.mpf(0)
    else:
        def start(amp):
            return mp.mpf(0), -amp

    cache = {}

    def shot(la):  # (wall condition, v, the shot stays positive, it blows up: a blown shot appends no low)
        if la not in cache:
            g, dg = start(mp.exp(la))
            lows: list = []
            g0, dg0, v, _ = integrate(case, X, mp.mpf(0), g, dg, lows=lows)
            cache[la] = wall_value(case, g0, dg0), v, bool(lows) and lows[0] > 0, not lows
        return cache[la]

    def Fv(la):
        return shot(la)[0]

    if case.extent == "inf":  # g(X) ~ g_wall exp(-D(X)), D from where S = 0 (WKB)
        zc = mp.findroot(lambda z: case.S(case.mu(Series.const(z)).c[0]), mp.mpf(1))
        D = mp.quad(lambda z: mp.sqrt(max(-case.S(case.mu(Series.const(z)).c[0]), 0)) / case.A, [zc, X])
        amp_guess = case.S(case.mu_w) / (case.b * case.mu_w) * mp.exp(-D)
    la0 = mp.log(amp_guess)
    tol = mp.mpf(10) ** (-(DPS - 8))
    try:
        lo, flo, hi, fhi = bracket_additive(Fv, la0, mp.mpf("0.5"))
        la = illinois(Fv, lo, flo, hi, fhi, tol)
        found = shot(la)[2]
    except RuntimeError:
        found = False
    if not found:
        la = positive_root(shot, la0, tol)
    return -shot(la)[1]  # integrated from X down to 0: int_X^0 = -int_0^X


def positive_root(shot, la0, tol):
    """The root of the wall condition whose shot stays positive (the steady state:
    unique, since S - c g falls with g), where widening from la0 finds none or one
    whose shot oscillates through zero: far above the threshold the linear problem
    has several growing modes, the shots of small amplitude oscillate and the
    positive steady state lies in a narrow window between the amplitudes whose
    shots cross zero and those whose shots blow up (ann-26-beads-0.60: a window of
    ~0.2 in log amplitude, holding two sign changes of the wall condition between
    two grid points of one sign).  log(amplitude) is scanned from la0 - 12 to
    la0 + 3 (step 1/4), every sign change refined by Illinois from the top down;
    then each cell whose ends behave differently (crossing zero, staying positive,
    blowing up) is scanned at 50 points, from the top down, the same way.
    ``shot(la)``: (wall condition, v, the shot stays positive, it blows up)."""

    def Fv(la):
        return shot(la)[0]

    def search(grid):  # the root with a positive shot, or None; and the grid's shots
        got = [shot(la) for la in grid]
        vals = [g[0] for g in got]
        for i in reversed(range(len(grid) - 1)):
            if (vals[i] > 0) != (vals[i + 1] > 0):
                la = illinois(Fv, grid[i], vals[i], grid[i + 1], vals[i + 1], tol)
                if shot(la)[2]:
                    return la, got
        return None, got

    grid = [la0 + mp.mpf(k) / 4 for k in range(-48, 13)]
    la, got = search(grid)
    kinds = [(pos, blown) for _, _, pos, blown in got]
    for j in reversed(range(len(grid) - 1)):
        if la is not None:
            return la
        if kinds[j] != kinds[j + 1]:
            la, _ = search([grid[j] + (grid[j + 1] - grid[j]) * mp.mpf(k) / 50 for k in range(51)])
    if la is not None:
        return la
    raise RuntimeError("no root of the wall condition with a positive shot")


def bracket_additive(F, x0, step):
    lo, hi = x0 - step, x0 + step
    flo, fhi = F(lo), F(hi)
    for _ in range(80):
        if (flo > 0) != (fhi > 0):
            return lo, flo, hi, fhi
        lo, hi = lo - step, hi + step
        step *= 2
        flo, fhi = F(lo), F(hi)
    raise RuntimeError("no bracket")


def solve_incline(case):
    """From the free surface in s = sqrt(z) outward; Illinois on g(H) = 0 in g0."""
    A2 = case.A**2
    mu = case.mu_w
    S = case.S(mu)
    H = case.size
    z0 = mp.mpf(10) ** -30

    def shoot(g0):
        k = case.b * mu * g0**2 / A2
        g = g0 + mp.mpf(4) / 3 * k * z0 ** mp.mpf("1.5") - S * g0 / (2 * A2) * z0**2
        dg = 2 * k * z0 ** mp.mpf("0.5") - S * g0 / A2 * z0
        return integrate_s(case, z0, H, g, dg)

    def F(g0):
        return shoot(g0)[0]

    g_loc = mp.sqrt(H) * S / (case.b * mu)
    lo, flo, hi, fhi = bracket(F, g_loc / 4, mp.mpf(2))
    g0 = illinois(F, lo, flo, hi, fhi, mp.mpf(10) ** (-(DPS - 8)))
    _, _, v, vm = shoot(g0)
    return v, vm / H


def integrate_s(case, z0, z1, g, dgz):
    """The incline in s = sqrt(z): g_ss = g_s/s + (4 s/A^2)(b mu g^2 - s S g),
    from z0 to z1; returns (g, dg/dz, int mu g dz, int z mu g dz)."""
    A2 = case.A**2
    mu = case.mu_w
    S = case.S(mu)
    bm = case.b * mu
    s = mp.sqrt(z0)
    s1 = mp.sqrt(z1)
    gs = dgz * 2 * s  # dg/ds
    tol = mp.mpf(10) ** (-(DPS + 3))
    v = mp.mpf(0)
    vm = mp.mpf(0)
    n = Series.n
    for _ in range(200000):
        if s == s1:
            return g, gs / (2 * s), v, vm
        t = Series.var(s)
        inv = (1 / t).c
        a = [g, gs] + [mp.mpf(0)] * (n - 1)
        sq = []
        tc = t.c
        t2 = (t * t).c
        for k in range(n - 1):
            sq.append(mp.fsum(a[i] * a[k - i] for i in range(k + 1)))
            term1 = mp.fsum(inv[j] * (k - j + 1) * a[k - j + 1] for j in range(k + 1))
            sg2 = mp.fsum(tc[j] * sq[k - j] for j in range(k + 1))
            s2g = mp.fsum(t2[j] * a[k - j] for j in range(k + 1))
            a[k + 2] = (term1 + 4 / A2 * (bm * sg2 - S * s2g)) / ((k + 1) * (k + 2))
        top = max(abs(a[0]), mp.mpf(10) ** (-DPS * 3))
        tail = max(abs(a[-1]), abs(a[-2]) ** (mp.mpf(n) / (n - 1)), mp.mpf(10) ** (-10 * DPS))
        h = min(mp.mpf("0.5") * (tol * top / tail) ** (mp.mpf(1) / n), mp.mpf("0.5") * s, s1 - s)
        # dz = 2 s ds: int mu g dz = int 2 s mu g ds; int z mu g dz = int 2 s^3 mu g ds
        w1 = (2 * mu * t).c
        w3 = (2 * mu * t * t * t).c
        v += _integral(a, w1, h)
        vm += _integral(a, w3, h)
        g, gs = _eval(a, h)
        s = s + h if s1 - (s + h) > h * mp.mpf(10) ** (-DPS) else s1
    raise RuntimeError("too many steps")


# ---------------------------------------------------------------- the cases

def cases():
    C = []
    one = lambda x: Series.const(1)  # noqa: E731

    def sg(name, ell, mu_w, bc="neumann", depth=None, material="disks", far=(110, 140)):
        ell = mp.mpf(ell)
        C.append(Case(name, "shear-gravity", ell, mu_w, material, bc, depth or "inf",
                      lambda x: mp.mpf(float(mu_w)) / (1 + x / ell), lambda x: 1 + x / ell,
                      lambda x: Series.const(1 / ell), far=list(far)))

    def ann(name, R, mu_w, bc="neumann", outer=None, material="disks", far=(110, 140)):
        R = mp.mpf(R)
        C.append(Case(name, "annular", R, mu_w, material, bc, (outer - R) if outer else "inf",
                      lambda x: mp.mpf(float(mu_w)) * (R / (x + R)) ** 2, one, lambda x: 1 / (x + R), m=1, origin=R,
                      far=list(far)))

    def chute(name, W, mu_w, bc="neumann", material="disks"):
        W = mp.mpf(W)
        # posed from the centre line x in [0, W/2] (symmetry g' = 0 there), shooting from the centre to the wall:
        # the growing direction; kernel 2/W
        C.append(Case(name, "chute", W, mu_w, material, bc, W / 2, lambda x: mp.mpf(float(mu_w)) * x / (W / 2), one,
                      lambda x: Series.const(2 / W)))

    sg("sg-23.5-0.33", "23.5", "0.33")
    sg("sg-23.5-0.33-depth60", "23.5", "0.33", depth=mp.mpf(60))
    sg("sg-93.5-0.30", "93.5", "0.30", far=(160, 220))  # slower decay: mu reaches mu_s only at z = 9.6
    sg("sg-11.75-dirichlet", "11.75", "0.50", bc="dirichlet")  # above its Dirichlet threshold 0.464
    sg("sg-2-0.8", "2", "0.8")
    ann("ann-26-0.36", "26", "0.36")
    ann("ann-26-0.36-outer52", "26", "0.36", outer=52)
    ann("ann-11-dirichlet-outer44", "11", "0.75", bc="dirichlet", outer=44)  # threshold 0.653
    # glass beads (the Jop law): the annulus far above its threshold 0.439 needs the positive-root search
    # (positive_root: its small shots oscillate); shear with gravity near its threshold (0.4195), and with a
    # wall layer 0.0135 below mu_2 at l = 5 (threshold 0.477)
    ann("ann-26-beads-0.60", "26", "0.60", material="glass-beads")
    sg("sg-23.5-beads-0.45", "23.5", "0.45", material="glass-beads")
    sg("sg-5-beads-0.63", "5", "0.63", material="glass-beads")
    chute("chute-20-0.40", "20", "0.40")
    chute("chute-40-0.50-dirichlet", "40", "0.50", bc="dirichlet")  # threshold 0.444
    # glass beads: a wall layer of the Jop law (mu_2 - mu_w = 0.0435 and 0.0135)
    chute("chute-3-beads-0.60", "3", "0.60", material="glass-beads")  # threshold 0.554
    chute("chute-30-beads-0.63", "30", "0.63", material="glass-beads")  # threshold 0.436
    # deeper inclines (H = 20 at 24 deg, H = 40 at 25 deg with glass beads) did not finish in 40 CPU-minutes
    # each (the free-surface series steps are short); H = 5 checks the s = sqrt(z) map and the mean speed
    for name, H, deg, mat in (("incline-5-30deg", "5", "30", "disks"),):
        mu_w = mp.mpf(float(mp.tan(mp.radians(mp.mpf(deg)))))  # tan(theta) as the double given to the package
        C.append(Case(name, "incline", H, mu_w, mat, "dirichlet", mp.mpf(H), lambda x, m=mu_w: Series.const(m),
                      lambda x: x, one, surface=True, mean=True))
    return C


def run(name):
    try:
        return _run(name)
    except Exception as exc:  # one case failing must not lose the others
        return name, exc, None


def _run(name):
    case = next(c for c in cases() if c.name == name)
    with mp.workdps(DPS):
        if case.surface:
            v, mean = solve_incline(case)
            return case.name, v, mean
        if case.config == "chute":
            v = solve_chute(case)
            return case.name, v, None
        if case.extent == "inf":
            vals = []
            for X in case.far:
                vals.append(solve_inward(case, X, mp.mpf(10) ** -20))
            if abs(vals[-1] - vals[-2]) > mp.mpf(10) ** -20 * abs(vals[-1]):
                raise RuntimeError(f"{case.name}: far points disagree {vals}")
            return case.name, vals[-1], None
        return case.name, solve_inward(case, case.extent, mp.mpf("0.01")), None


def solve_chute(case):
    """From the centre line (g' = 0, g = g0 unknown) to the wall at W/2 (g' = 0 or g = 0).
    Far above the threshold the wall condition has several roots in g0: below the
    steady state's g0 the shots oscillate (the linear problem has several growing
    modes) and meet the wall condition with g < 0 on the way.  The steady state is
    the positive one (unique: S - c g falls with g): g0 is scanned from 1e-12 (four
    points a decade) for every sign change, each refined by Illinois, and the root
    whose shot stays positive is taken; the decade cell where the shots start to blow
    up (the steady state's g0 lies just below that, next to the oscillating roots) is
    scanned at 200 points first."""
    half = case.size / 2

    def F(g0):
        g, dg, _, _ = integrate(case, mp.mpf(0), half, g0, mp.mpf(0))
        return wall_value(case, g, dg)

    coarse = [mp.mpf(10) ** (mp.mpf(k) / 4) for k in range(-48, 3)]
    cvals = [F(g0) for g0 in coarse]
    up = next((j for j, f in enumerate(cvals) if abs(f) >= BLOWUP), None)
    grid, vals = coarse, cvals
    if up is not None and up > 0:
        fine = [coarse[up - 1] * (coarse[up] / coarse[up - 1]) ** (mp.mpf(k) / 200) for k in range(1, 200)]
        grid = coarse[:up] + fine + coarse[up:]
        vals = cvals[:up] + [F(g0) for g0 in fine] + cvals[up:]
    for i in reversed(range(len(grid) - 1)):
        if (vals[i] > 0) == (vals[i + 1] > 0):
            continue
        g0 = illinois(F, grid[i], vals[i], grid[i + 1], vals[i + 1], mp.mpf(10) ** (-(DPS - 8)))
        lows: list = []
        v = integrate(case, mp.mpf(0), half, g0, mp.mpf(0), lows=lows)[2]
        if lows[0] > 0:
            return v
    raise RuntimeError(f"{case.name}: no root of the wall condition with a positive shot")


def main():
    todo = cases()
    names = sys.argv[1:]
    if names:
        todo = [c for c in todo if c.name in names]
    rows = {}
    if OUT.exists():
        with OUT.open() as fh:
            rows = {r["case"]: r for r in csv.DictReader(fh)}
    cols = ["case", "configuration", "size", "bc", "material", "mu_wall", "extent", "v", "mean_speed"]
    with Pool(int(os.environ.get("WORKERS", "2"))) as pool:
        for name, v, mean in pool.imap_unordered(run, [c.name for c in todo]):
            case = next(c for c in todo if c.name == name)
            if isinstance(v, Exception):
                print(name, "FAILED:", v, flush=True)
                continue
            with mp.workdps(DPS):
                rows[case.name] = {"case": case.name, "configuration": case.config, "size": mp.nstr(case.size, 20),
                                   "bc": case.bc, "material": case.material, "mu_wall": mp.nstr(case.mu_w, 30),
                                   "extent": case.extent if case.extent == "inf" else mp.nstr(case.extent, 20),
                                   "v": mp.nstr(v, 25), "mean_speed": "" if mean is None else mp.nstr(mean, 25)}
            print(case.name, rows[case.name]["v"], flush=True)
            order = [c.name for c in cases()]
            with OUT.open("w", newline="") as fh:
                w = csv.DictWriter(fh, fieldnames=cols, lineterminator="\n")
                w.writeheader()
                for n in sorted(rows, key=lambda k: order.index(k) if k in order else len(order)):
                    w.writerow(rows[n])


BENCH_CASES = ("sg-23.5-0.33-depth60", "ann-26-0.36-outer52", "chute-20-0.40")
BENCH_OUT = Path(__file__).resolve().parents[2] / "flowthreshold" / "data" / "flow_references.csv"
"""The rows ``bench --flow`` measures against, copied into the package (it ships without tests/)."""


def copy_bench_rows():
    with OUT.open() as fh:
        rows = {r["case"]: r for r in csv.DictReader(fh)}
    with BENCH_OUT.open("w", newline="") as fh:
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(["case", "v", "source"])
        for name in BENCH_CASES:
            if name in rows:
                w.writerow([name, rows[name]["v"], "tests/data/flows.csv (make_flow_references.py)"])


if __name__ == "__main__":
    main()
    copy_bench_rows()
