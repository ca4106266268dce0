"""Make ``tests/data/generic.csv``: growth rates (top eigenvalues) and thresholds
of the generic linear-stability problem for ordinary fields a user will try,
to >= 25 significant digits, by a method that shares nothing with the package
(imports nothing from ``flowthreshold``).

Method: Taylor-series shooting in mpmath at DPS digits.  The fields are written
with a small truncated-power-series arithmetic (``Series``: +, -, *, /, exp,
sqrt, tanh), so the ODE

    A^2 (x^m g')' / x^m + (S(x) - lambda) g = 0,      S = mu(x) - mu_s,

has exact Taylor coefficients about any regular point; each step sums the
series to 10^-(DPS+5), with the step set by the series' own radius.  The top
eigenvalue is found with the Pruefer angle theta = atan2(g, A^2 x^m g'),
which is continuous, decreases strictly with lambda, and increases by pi
across each zero of g: the ground state is the largest lambda with
theta(end) equal to the first target angle (pi/2 for a Neumann end, pi for a
Dirichlet end, etc.) above theta(end; lambda_up), found by Illinois on that
monotone function (near-degenerate pairs are separated exactly this way).
Shooting runs from the left end to the right; on an infinite end it starts at
a far point X with the decaying WKB solution and runs inward (X moved out until
the answer stops changing: two X agree to 1e-25).  Kinks are integration stops
with the field's pieces on each side.  Thresholds along a parameter: Illinois
on lambda(p) = 0.

Run:  python tests/data/make_generic_references.py   (about 30 minutes on 2 cores)
Columns: case, kind (growth_rate or threshold), value (30 digits), note.
"""

from __future__ import annotations

import csv
import inspect
import sys
from multiprocessing import Pool
from pathlib import Path

import mpmath as mp

DPS = 32
DEGREE = 40
OUT = Path(__file__).with_name("generic.csv")


# ---------------------------------------------------------------- power series

class Series:
    """Truncated Taylor series c[0] + c[1] t + ... about a point (t = x - x0)."""

    def __init__(self, c):
        self.c = list(c)

    n = DEGREE

    @classmethod
    def const(cls, v):
        return cls([mp.mpf(v)] + [mp.mpf(0)] * cls.n)

    @classmethod
    def var(cls, x0):
        return cls([mp.mpf(x0), mp.mpf(1)] + [mp.mpf(0)] * (cls.n - 1))

    def _lift(self, o):
        return o if isinstance(o, Series) else Series.const(o)

    def __add__(self, o):
        o = self._lift(o)
        return Series([a + b for a, b in zip(self.c, o.c, strict=True)])

    __radd__ = __add__

    def __neg__(self):
        return Series([-a for a in self.c])

    def __sub__(self, o):
        return self + (-self._lift(o))

    def __rsub__(self, o):
        return self._lift(o) - self

    def __mul__(self, o):
        if not isinstance(o, Series):
            o = mp.mpf(o)
            return Series([a * o for a in self.c])
        a, b = self.c, o.c
        return Series([mp.fsum(a[i] * b[k - i] for i in range(k + 1)) for k in range(self.n + 1)])

    __rmul__ = __mul__

    def recip(self):
        a = self.c
        r = [1 / a[0]]
        for k in range(1, self.n + 1):
            r.append(-mp.fsum(a[i] * r[k - i] for i in range(1, k + 1)) / a[0])
        return Series(r)

    def __truediv__(self, o):
        if not isinstance(o, Series):
            return self * (1 / mp.mpf(o))
        return self * o.recip()

    def __rtruediv__(self, o):
        return self._lift(o) * self.recip()

    def __pow__(self, k: int):
        out = Series.const(1)
        for _ in range(k):
            out = out * self
        return out

    def exp(self):
        a = self.c
        e = [mp.exp(a[0])]
        for k in range(1, self.n + 1):
            e.append(mp.fsum(j * a[j] * e[k - j] for j in range(1, k + 1)) / k)
        return Series(e)

    def sqrt(self):
        a = self.c
        s = [mp.sqrt(a[0])]
        for k in range(1, self.n + 1):
            s.append((a[k] - mp.fsum(s[j] * s[k - j] for j in range(1, k))) / (2 * s[0]))
        return Series(s)

    def tanh(self):
        return 1 - 2 / ((2 * self).exp() + 1)


def gauss(x, c, w, p=2):
    return (-(((x - c) / w) ** p)).exp()


def near(c, w, inside):
    """A step cap around a narrow feature at c of width w: ``inside`` within 12 w
    of it, and outside no step past the edge of that window (a truncated series
    about a point outside the feature cannot see it)."""
    c, w, inside = mp.mpf(c), mp.mpf(w), mp.mpf(inside)
    return lambda x: inside if abs(x - c) < 12 * w else max(abs(x - c) - 12 * w, inside)


# ---------------------------------------------------------------- shooting

def _taylor(P, Q, g0, dg0):
    """Coefficients of g about the point for g'' + P g' + Q g = 0."""
    n = Series.n
    a = [g0, dg0] + [mp.mpf(0)] * (n - 1)
    p, q = P.c, Q.c
    for k in range(n - 1):
        s = (mp.fdot([p[j] for j in range(k + 1)], [(k - j + 1) * a[k - j + 1] for j in range(k + 1)])
             + mp.fdot(q[: k + 1], a[k::-1]))
        a[k + 2] = -s / ((k + 2) * (k + 1))
    return a


def _eval(a, h):
    """g(h), g'(h) by Horner's rule."""
    g = a[-1]
    dg = mp.mpf(0)
    for c in reversed(a[:-1]):
        dg = dg * h + g
        g = g * h + c
    return g, dg


class Case:
    """One generic problem: S(x) = mu(x) - mu_s as a Series of x (``mu``),
    kinks (``pieces``, where ``mu(x, side)`` picks the piece on the side of
    travel), a step cap for narrow features, far points for an infinite end."""

    def __init__(self, name, mu, a, b, left="neumann", right="neumann", m=0, A="0.9", mu_s="0.272",
                 pieces=(), step=None, far=None, lam_up="1", lam_span="0.2", note=""):
        self.name, self.mu, self.a = name, mu, mp.mpf(a)
        self.b = mp.inf if b == "inf" else mp.mpf(b)
        self.left, self.right, self.m = left, right, m
        self.A, self.mu_s = mp.mpf(A), mp.mpf(mu_s)
        self.pieces = [mp.mpf(p) for p in pieces]
        self.step, self.far, self.note = step, far, note
        self.lam_up, self.lam_span = mp.mpf(lam_up), mp.mpf(lam_span)

    def S(self, xs, side):
        takes_side = "side" in inspect.signature(self.mu).parameters
        mu = self.mu(xs, side=side) if takes_side else self.mu(xs)
        return mu - self.mu_s


def _bc_state(bc, lam):
    """(g, g') at a finite end for a condition given along +x."""
    if bc == "dirichlet":
        return mp.mpf(0), mp.mpf(1)
    if bc == "neumann":
        return mp.mpf(1), mp.mpf(0)
    return mp.mpf(1), mp.mpf(bc.split(":")[1])  # robin:k, g' = k g


def _target(bc, p, s):
    """Pruefer angle in [0, pi) of the end condition, theta = atan2(g, p dg/dy), dy = s dx.
    ``bc`` is dirichlet, neumann, or a ratio g'/g along +x (a number)."""
    if bc == "dirichlet":
        return mp.mpf(0)
    if bc == "neumann":
        return mp.pi / 2
    return mp.atan2(1, p * s * bc) % mp.pi


def _integrate(case, lam, x0, x1, g, dg):
    """Unwrapped Pruefer angle from x0 to x1 (either direction)."""
    A2 = case.A**2
    s = 1 if x1 > x0 else -1
    rho = (lambda xx: xx**case.m) if case.m else (lambda xx: mp.mpf(1))
    theta = mp.atan2(g, A2 * rho(x0) * s * dg)
    x = x0
    stops = sorted({p for p in case.pieces if (p - x0) * s > 0 and (x1 - p) * s > 0} | {x1}, reverse=(s < 0))
    for stop in stops:
        while (stop - x) * s > 0:
            xs = Series.var(x)
            Q = (case.S(xs, s) - lam) / A2
            P = (case.m / xs) if case.m else Series.const(0)
            a = _taylor(P, Q, g, dg)
            tail = max(abs(a[-1]), abs(a[-2]) ** (mp.mpf(DEGREE) / (DEGREE - 1)), mp.mpf(10) ** (-4 * DPS))
            scale = max(abs(g), abs(dg), mp.mpf(10) ** (-4 * DPS))
            h = 0.5 * (mp.mpf(10) ** (-(DPS + 5)) * scale / tail) ** (mp.mpf(1) / DEGREE)
            if case.step is not None:
                h = min(h, case.step(x))
            h = min(h, abs(stop - x))
            last = mp.atan2(g, A2 * rho(x) * s * dg)
            g1, dg1 = _eval(a, s * h)
            t1 = mp.atan2(g1, A2 * rho(x + s * h) * s * dg1)
            d = (t1 - last + mp.pi) % (2 * mp.pi) - mp.pi
            if abs(d) > mp.pi / 4:  # sub-steps so the angle moves by < pi/4 between evaluations
                d, prev = mp.mpf(0), last
                for j in range(1, 17):
                    gj, dgj = _eval(a, s * h * j / 16)
                    t = mp.atan2(gj, A2 * rho(x + s * h * j / 16) * s * dgj)
                    d += (t - prev + mp.pi) % (2 * mp.pi) - mp.pi
                    prev = t
            theta += d
            g, dg = g1, dg1
            x = stop if abs(stop - x - s * h) <= mp.mpf(10) ** (-DPS + 8) * max(1, abs(stop)) else x + s * h
    return theta


def _setup(case, lam, X):
    """(x0, x1, g0, g0', end condition) of the integration."""
    A2 = case.A**2
    if X is None:  # finite: from a to b
        g, dg = _bc_state(case.left, lam)
        end = case.right if case.right in ("dirichlet", "neumann") else mp.mpf(case.right.split(":")[1])
        return case.a, case.b, g, dg, end
    # infinite: from the far point X (decaying WKB solution) in to the wall
    Sx = case.S(Series.var(X), -1).c[0]
    kappa = mp.sqrt((lam - Sx) / A2)
    if case.m and case.a == 0:  # to the regular solution at r0 (g'/g = -Q0 r0/(1 + m))
        r0 = mp.mpf("1e-10")
        Q0 = (case.S(Series.var(0), 1).c[0] - lam) / A2
        end = -Q0 * r0 / (1 + case.m)
        return mp.mpf(X), r0, mp.mpf(1), -kappa, end
    end = case.left if case.left in ("dirichlet", "neumann") else mp.mpf(case.left.split(":")[1])
    return mp.mpf(X), case.a, mp.mpf(1), -kappa, end


def top_eigenvalue(case, X=None):
    """The largest lambda (see the module docstring)."""
    A2 = case.A**2
    rho = (lambda xx: xx**case.m) if case.m else (lambda xx: mp.mpf(1))

    def angle(lam):
        x0, x1, g, dg, end = _setup(case, lam, X)
        th = _integrate(case, lam, x0, x1, g, dg)
        return th, _target(end, A2 * rho(x1), 1 if x1 > x0 else -1)

    th_up, t = angle(case.lam_up)
    while t <= th_up:
        t += mp.pi
    branch = t - _target_base(angle, case.lam_up)

    def F(lam):  # decreasing in lam, negative at lam_up
        th, base = angle(lam)
        return th - (base + branch)

    floor = -mp.inf
    if X is not None:  # stay above the continuum S(X) of the far end
        floor = case.S(Series.var(X), -1).c[0]
    lo = max(case.lam_up - case.lam_span, floor + (case.lam_up - floor) * mp.mpf("1e-4"))
    flo = F(lo)
    while flo < 0:
        lo = max(case.lam_up - 2 * (case.lam_up - lo), floor + (lo - floor) * mp.mpf("1e-4"))
        flo = F(lo)
    return _illinois(F, lo, flo, case.lam_up, th_up - t, case.lam_span)


def _illinois(F, lo, flo, hi, fhi, span):
    """The root of F in [lo, hi] by Illinois, bisecting while the bracket is wider than span/10."""
    for _ in range(400):
        if abs(hi - lo) <= mp.mpf(10) ** (-(DPS - 6)) * max(1, abs(hi)):
            break
        c = (lo * fhi - hi * flo) / (fhi - flo)
        if not (min(lo, hi) < c < max(lo, hi)) or abs(hi - lo) > 0.1 * span:
            c = (lo + hi) / 2
        fc = F(c)
        if (fc > 0) == (flo > 0):
            lo, flo = c, fc
            fhi /= 2
        else:
            hi, fhi = c, fc
            flo /= 2
    return (lo + hi) / 2


def _target_base(angle, lam):
    return angle(lam)[1]


def growth_rate(case):
    if case.b != mp.inf:
        return top_eigenvalue(case)
    vals = [top_eigenvalue(case, X) for X in case.far]
    if abs(vals[-1] - vals[-2]) > mp.mpf(10) ** -25 * max(1, abs(vals[-1])):
        raise RuntimeError(f"{case.name}: far points disagree {vals}")
    return vals[-1]


# ---------------------------------------------------------------- the cases

def cases():
    half = mp.mpf("0.5")
    C = []

    def add(name, mu, a, b, **kw):
        C.append(Case(name, mu, a, b, **kw))

    add("gauss-w0.5", lambda x: 0.2 + 1.0 * gauss(x, 50, half), 0, 100, lam_up="0.11", lam_span="0.02",
        step=near(50, "0.5", "0.1"), note="0.2+exp(-((x-50)/0.5)^2) on 0:100, Neumann")
    add("gauss-w0.2-dd", lambda x: 0.2 + 2 * gauss(x, 50, "0.2"), 0, 100, left="dirichlet", right="dirichlet",
        lam_up="0.075", lam_span="0.02", step=near(50, "0.2", "0.04"),
        note="0.2+2exp(-((x-50)/0.2)^2) on 0:100, Dirichlet both")
    add("supergauss", lambda x: mp.mpf("0.26") + mp.mpf("0.0120001") * gauss(x, 5, "0.05", 4), 0, 10,
        left="dirichlet", right="dirichlet", lam_up="-0.085", lam_span="0.02", step=near(5, "0.05", "0.01"),
        note="0.26+0.0120001exp(-((x-5)/0.05)^4) on 0:10, Dirichlet both")
    add("gauss-w0.01", lambda x: 0.2 + mp.mpf("0.0721") * gauss(x, 5, "0.01"), 0, 10, lam_up="-0.0715",
        lam_span="0.001", step=near(5, "0.01", "0.002"), note="0.2+0.0721exp(-((x-5)/0.01)^2) on 0:10, Neumann")
    add("robin-surface", lambda x: mp.mpf("0.3") - mp.mpf("0.01") * x, 0, 10, left="robin:-50", right="robin:-50",
        lam_up="2026", lam_span="2", note="0.3-0.01x on 0:10, robin:-50 at both ends (g'=k g along +x)")
    add("far-feature", lambda x: 0.2 + 0.2 * gauss(x, 1000, 3), 0, "inf", far=[1300, 1400], lam_up="0.0292",
        lam_span="0.004", step=near(1000, 3, "0.5"), note="0.2+0.2exp(-((x-1000)/3)^2) on 0:inf")
    add("weak-bound", lambda x: 0.2 + 0.01 * gauss(x, 0, 1), 0, "inf", far=[9000, 11000], lam_up="-0.07185",
        lam_span="0.0002", step=near(0, 1, "0.2"), note="0.2+0.01exp(-x^2) on 0:inf")
    add("bound-0.012", lambda x: 0.2 + mp.mpf("0.012") * gauss(x, 0, 3), 0, "inf", far=[2800, 3400],
        lam_up="-0.0708", lam_span="0.0003", step=near(0, 3, "0.5"), note="0.2+0.012exp(-(x/3)^2) on 0:inf")
    add("wall-exp", lambda x: 0.2 + 0.1 * (-(1000 - x) / 2).exp(), 0, 1000, right="dirichlet", lam_up="-0.0719",
        lam_span="0.0003", step=near(1000, 2, "0.5"), note="0.2+0.1exp(-(1000-x)/2) on 0:1000, Dirichlet at 1000")
    for tag, a1, A, up in (("two-wells", "0.1", "0.9", "-0.045"), ("two-wells-1e-2", "0.11", "0.9", "-0.035"),
                           ("two-wells-A0.3", "0.1", "0.3", "-0.009"), ("two-wells-A0.1", "0.1", "0.1", "0.028")):
        add(tag, lambda x, a1=a1: 0.2 + mp.mpf(a1) * gauss(x, 25, 2) + 0.1 * gauss(x, 55, 2), 0, 80, A=A,
            lam_up=up, lam_span="0.02", step=lambda x: mp.mpf("0.5"),
            note=f"0.2+{a1}exp(-((x-25)/2)^2)+0.1exp(-((x-55)/2)^2) on 0:80, A={A}")
    add("off-centre-bump", lambda x: 0.2 + 0.1 * gauss(x, 30, 3), 0, 100, lam_up="-0.033", lam_span="0.005",
        step=lambda x: mp.mpf("0.5"), note="0.2+0.1exp(-((x-30)/3)^2) on 0:100")
    add("tanh-front", lambda x: mp.mpf("0.3") + mp.mpf("0.05") * ((x - 5) / mp.mpf("0.01")).tanh(), 0, 10,
        lam_up="0.052", lam_span="0.006", step=near(5, "0.01", "0.002"), note="0.3+0.05tanh((x-5)/0.01) on 0:10")
    # 0.2 + 0.4 exp(-((x-1)/0.5)^2) on 0:inf with a Dirichlet wall has no bound state (Bargmann:
    # int x |V| dx / A^2 = 0.44 < 1): its answer is the continuum edge, tested in test_generic.py
    def kink(x, side):  # 0.35 - 0.02 |x - 3|, the piece on the side of travel
        x0 = x.c[0]
        right = x0 > 3 or (x0 == 3 and side > 0)
        return mp.mpf("0.35") - mp.mpf("0.02") * ((x - 3) if right else (3 - x))

    add("sqrt-kink", kink, 0, 10, pieces=[3], lam_up="0.034", lam_span="0.005", note="0.35-0.02sqrt((x-3)^2) on 0:10")
    add("pole-outside", lambda x: mp.mpf("0.25") + mp.mpf("0.01") / x, "0.01", 20, lam_up="-0.015", lam_span="0.003",
        note="0.25+0.01/x on 0.01:20")
    add("coulomb-tail", lambda x: mp.mpf("0.262") + mp.mpf("0.05") / (1 + x), 0, "inf", far=[600, 800],
        lam_up="-0.0011", lam_span="0.0003", note="0.262+0.05/(1+x) on 0:inf")
    # spherical-gauss and end-sqrt (a regular singular start, an end singularity of the field) are
    # impractically slow here: made by make_generic_ode_references.py (DOP853 shooting) instead
    return C


def run(name):
    with mp.workdps(DPS):
        case = next(c for c in cases() if c.name == name)
        v = growth_rate(case)
        return case.name, "growth_rate", mp.nstr(v, 30), case.note


def main():
    with mp.workdps(DPS):
        todo = [c.name for c in cases()]
    names = sys.argv[1:]
    if names:
        todo = [n for n in todo if n in names]
    with Pool(2) as pool:
        for name, kind, value, note in pool.imap_unordered(run, todo):
            print(name, value, flush=True)
            save(name, kind, value, note)


def save(name, kind, value, note):
    """Merge one result into the table (each as it comes: a long run keeps what it made)."""
    old = {}
    if OUT.exists():
        with OUT.open() as fh:
            old = {r["case"]: r for r in csv.DictReader(fh)}
    old[name] = {"case": name, "kind": kind, "value": value, "note": note}
    order = [c.name for c in cases()]
    with OUT.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=["case", "kind", "value", "note"], lineterminator="\n")
        w.writeheader()
        for n in sorted(old, key=lambda k: order.index(k) if k in order else len(order)):
            w.writerow(old[n])


if __name__ == "__main__":
    main()
