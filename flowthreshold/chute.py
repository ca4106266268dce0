r"""Vertical chute of width W: mu(x) = mu_w |x| / (W/2), x from the centre line.

By symmetry g'(0) = 0 on the centre line; at the wall g'(W/2) = 0 (Neumann,
default) or g(W/2) = 0 (Dirichlet).  With :math:`c = (2 A d \mu_w / W)^{2/3}`,
:math:`s_0 = \mu_s / c` and :math:`s_1 = (\mu_s - \mu_w)/c` the threshold is the
smallest root of (thesis eq. 3.19)

.. math:: \mathrm{Ai}'(s_0)\mathrm{Bi}'(s_1) - \mathrm{Bi}'(s_0)\mathrm{Ai}'(s_1) = 0
          \quad\text{(Neumann)},\qquad
          \mathrm{Ai}'(s_0)\mathrm{Bi}(s_1) - \mathrm{Bi}'(s_0)\mathrm{Ai}(s_1) = 0
          \quad\text{(Dirichlet)}.

Double-precision route (``closed``): the equation is divided by Bi'(s0) and the
ratio Ai'(s0)/Bi'(s0) = (eAi'/eBi') exp(-4/3 s0^{3/2}) is taken from scipy's
*scaled* Airy functions (``airye``; exact underflow to 0 at large W), while the
oscillatory side s1 <= 0 uses the unscaled ``airy`` (``airye`` is NaN there).
The unknown is the excess e = mu_w - mu_s, so s1 = -e/c keeps full relative
precision at large W.  The first sign change is located on a geometric grid of
e (ratio 1.3, below the >= 1.7x gap to the second root, so no root is skipped) and refined by
Brent's method.  Error estimate: the function's rounding noise
(10 eps x the size of its two terms) over its slope, plus the bracket.
About 0.15 ms a threshold.
"""

from __future__ import annotations

import math

from ._base import Configuration, Solve
from .errors import ConvergenceError, InputError
from .materials import Material
from .special import EPS, airy_zero

_RATIO = 1.3  # geometric scan of e: one interval cannot hold two roots (they are >= 1.7x apart)


def _scan_grid(size: float, material: Material, bc: str):
    """e from 1e-3 x min(the large-W law, mu_s) up to 10 (mu_s + (pi A/W)^2), which bounds
    the small-W limits (Neumann: e -> mu_s; Dirichlet: e ~ (pi A/W)^2 / <f>)."""
    import numpy as np

    lo = 1e-3 * min(asymptotic(size, material, bc), material.mu_s)
    hi = max(1e3 * asymptotic(size, material, bc), 10.0 * (material.mu_s + (math.pi * material.A / size) ** 2))
    return np.geomspace(lo, hi, int(math.log(hi / lo) / math.log(_RATIO)) + 2)


def _G(e, s: float, mu_s: float, bc: str):
    """Characteristic function divided by Bi'(s0), and the size of its terms."""
    import numpy as np
    from scipy.special import airy, airye

    e = np.asarray(e, float)
    mu_w = mu_s + e
    c = np.cbrt((2.0 * mu_w / s) ** 2)
    s0 = mu_s / c
    s1 = -e / c
    _, eaip0, _, ebip0 = airye(s0)
    with np.errstate(under="ignore"):
        r0 = (eaip0 / ebip0) * np.exp(-(4.0 / 3.0) * s0 * np.sqrt(s0))
    ai1, aip1, bi1, bip1 = airy(s1)
    if bc == "neumann":
        t1, t2 = r0 * bip1, aip1
    else:
        t1, t2 = r0 * bi1, ai1
    return t1 - t2, np.abs(t1) + np.abs(t2)


def closed(size: float, material: Material, bc: str) -> Solve:
    import numpy as np
    from scipy.optimize import brentq

    s = size / material.A
    mu_s = material.mu_s
    grid = _scan_grid(size, material, bc)
    g, _ = _G(grid, s, mu_s, bc)
    flips = np.nonzero(np.signbit(g[:-1]) != np.signbit(g[1:]))[0]
    if flips.size == 0 or not np.all(np.isfinite(g[: flips[0] + 2])):
        raise ConvergenceError(f"chute: no sign change of the Airy characteristic function for W/d={size:g}")
    a, b = grid[flips[0]], grid[flips[0] + 1]
    f = lambda e: float(_G(e, s, mu_s, bc)[0])  # noqa: E731
    e = brentq(f, a, b, xtol=1e-300, rtol=4 * EPS, maxiter=200)
    h = 1e-6 * e
    (gp, gm), _ = _G(np.array([e + h, e - h]), s, mu_s, bc)
    slope = (gp - gm) / (2 * h)
    _, scale = _G(e, s, mu_s, bc)
    err = 10 * EPS * float(scale) / abs(slope) + 4 * EPS * e
    if not math.isfinite(err):
        raise ConvergenceError(f"chute: root at W/d={size:g} has no finite error estimate")
    return Solve(float(e), float(err), "closed", None)


def closed_many(sizes, material: Material, bc: str) -> list:
    """``closed`` at many sizes at once (a locus), vectorised over the sizes.

    The threshold decreases with W, so the root at W lies between the roots at
    the two neighbouring *anchor* widths; anchors are chosen so that those roots
    differ by less than a factor 1.6, below the >= 1.7x gap to the second root,
    which makes the anchor bracket hold exactly the first root.  Anchors are
    solved by the scalar ``closed`` (full scan); all other points by one
    vectorised Illinois iteration on their anchor brackets.  A point whose
    bracket shows no sign change gets None (the caller solves it alone)."""
    import numpy as np

    W = np.asarray(sizes, float)
    out: list = [None] * W.size
    if W.size < 8:
        return out
    lo, hi = float(W.min()), float(W.max())
    anchors = list(np.geomspace(lo, hi, max(2, int(np.log(hi / lo) / np.log(1.8)) + 2)))
    roots = {}
    while True:
        for a in anchors:
            if a not in roots:
                roots[a] = closed(a, material, bc).excess
        ea = np.array([roots[a] for a in anchors])
        wide = np.nonzero(ea[:-1] / ea[1:] >= 1.6)[0]
        if wide.size == 0 or len(anchors) > 4 * W.size:
            break
        for k in wide[::-1]:
            anchors.insert(k + 1, float(np.sqrt(anchors[k] * anchors[k + 1])))
    A = np.array(anchors)
    k = np.clip(np.searchsorted(A, W, side="right") - 1, 0, A.size - 2)
    a, b = ea[k + 1] * (1 - 1e-12), ea[k] * (1 + 1e-12)  # e(W) in [e(next anchor), e(this anchor)]
    s = W / material.A
    mu_s = material.mu_s
    fa, _ = _G(a, s, mu_s, bc)
    fb, _ = _G(b, s, mu_s, bc)
    ok = np.isfinite(fa) & np.isfinite(fb) & (np.signbit(fa) != np.signbit(fb))
    idx = np.nonzero(ok)[0]
    e = _illinois_many(lambda x, i: _G(x, s[i], mu_s, bc)[0], a[idx], b[idx], fa[idx], fb[idx], idx)
    h = 1e-6 * e
    gp, _ = _G(e + h, s[idx], mu_s, bc)
    gm, _ = _G(e - h, s[idx], mu_s, bc)
    _, scale = _G(e, s[idx], mu_s, bc)
    err = 10 * EPS * scale / np.abs((gp - gm) / (2 * h)) + 4 * EPS * e
    for j, i in enumerate(idx):
        if np.isfinite(err[j]) and e[j] > 0:
            out[i] = Solve(float(e[j]), float(err[j]), "closed", None)
    return out


def _illinois_many(F, a, b, fa, fb, idx, maxiter: int = 200):
    """Vectorised Illinois (modified regula falsi) on brackets [a, b] with
    F(a), F(b) of opposite sign; ``F(x, i)`` evaluates the functions ``idx[i]``
    at x.  Stops per element at |b - a| <= 4 eps |c| or F(c) = 0."""
    import numpy as np

    a, b, fa, fb = (np.array(v, float) for v in (a, b, fa, fb))
    c = np.where(fb != fa, (a * fb - b * fa) / (fb - fa), 0.5 * (a + b))
    side = np.zeros(a.size)
    active = np.ones(a.size, bool)
    for _ in range(maxiter):
        if not active.any():
            break
        i = np.nonzero(active)[0]
        ci = (a[i] * fb[i] - b[i] * fa[i]) / (fb[i] - fa[i])
        lo, hi = np.minimum(a[i], b[i]), np.maximum(a[i], b[i])
        ci = np.where((ci > lo) & (ci < hi), ci, 0.5 * (a[i] + b[i]))
        fc = F(ci, idx[i])
        c[i] = ci
        same_b = np.signbit(fc) == np.signbit(fb[i])
        # Illinois: halve the stale end's value when the same end moves twice
        fa[i] = np.where(same_b & (side[i] == -1), fa[i] / 2, fa[i])
        fb[i] = np.where(~same_b & (side[i] == 1), fb[i] / 2, fb[i])
        b[i] = np.where(same_b, ci, b[i])
        fb[i] = np.where(same_b, fc, fb[i])
        a[i] = np.where(same_b, a[i], ci)
        fa[i] = np.where(same_b, fa[i], fc)
        side[i] = np.where(same_b, -1, 1)
        done = (fc == 0) | (np.abs(b[i] - a[i]) <= 4 * EPS * np.abs(ci))
        active[i[done]] = False
    return c


def spectral(size: float, material: Material, bc: str, rtol: float) -> Solve:
    """Chebyshev collocation in y = (W/2 - x)/A (distance from the wall):
    -g'' + mu_s (y/H) g = e (1 - y/H) g, H = W/(2A), cut at the WKB point where
    the decay towards the centre has reached exp(-22) when that lies inside."""
    from .special import DECAY_EXPONENT
    from .stability.collocation import adaptive
    from .stability.collocation import solve as csolve

    H = 0.5 * size / material.A
    mu_s = material.mu_s
    gam = DECAY_EXPONENT
    bc_wall = (0.0, 1.0) if bc == "neumann" else (1.0, 0.0)

    def build_for(e_guess):
        mu_w = mu_s + e_guess
        # decay from the turning point y_t = e H / mu_w to the centre: (2/3)(H/mu_w) mu_s^1.5
        Y = H
        if (2.0 / 3.0) * (H / mu_w) * mu_s**1.5 > gam:
            Y = H - (H / mu_w) * (mu_s - (1.5 * gam * mu_w / H) ** (2.0 / 3.0))

        def build(n):
            return csolve(
                n, 0.0, Y, lambda y: (-1.0, 0.0, mu_s * y / H, 1.0 - y / H), bc_wall, (0.0, 1.0), vectors=False
            )

        return build

    e_guess = asymptotic(size, material, bc)
    for _ in range(6):
        r = adaptive(build_for(e_guess), "smallest_positive", rtol / 2, what="chute threshold")
        if r.value <= e_guess * (1 + 1e-3):
            # x2: round-off on narrow chutes (W/d < 10) was measured up to 1.05x
            # the generic estimate; this route is the cross-check of `closed`.
            return Solve(r.value, 2.0 * r.error, "spectral", r.n)
        e_guess = r.value * 1.01
    raise ConvergenceError(f"chute spectral: truncation did not settle for W/d={size:g}")


def mp_closed(size: float, material: Material, bc: str, dps: int = 30) -> Solve:
    """The thesis formula (3.19) evaluated with mpmath at ``dps`` digits, rooted
    next to the double-precision root.  Error estimate: 10^(4-dps) relative plus
    the final rounding to double."""
    import mpmath as mp

    from .special import mp_threshold

    start = closed(size, material, bc)
    with mp.workdps(dps):
        F = charfun(size, material, bc)
    return mp_threshold(F, start, dps)


def charfun(size: float, material: Material, bc: str):
    """Eq. (3.19) as an mpmath function of the excess e, at the current precision."""
    import mpmath as mp

    s = mp.mpf(size) / mp.mpf(material.A)
    mu_s = mp.mpf(material.mu_s)

    def F(e):
        c = mp.cbrt((2 * (mu_s + e) / s) ** 2)
        s0, s1 = mu_s / c, -e / c
        a0p, b0p = mp.airyai(s0, 1), mp.airybi(s0, 1)
        if bc == "neumann":
            return a0p * mp.airybi(s1, 1) - b0p * mp.airyai(s1, 1)
        return a0p * mp.airybi(s1) - b0p * mp.airyai(s1)

    return F


def solve(size: float, material: Material, bc: str, method: str, rtol: float, surface=None) -> Solve:
    if method == "eigen" or (method == "auto" and material.law == "jop"):
        from .stability.configs import solve_configuration

        return solve_configuration("chute", size, material, bc, rtol)
    if material.law != "linear":
        raise InputError(f"method={method!r}: the chute closed form holds for the linear law only; use --method eigen")
    if method in ("auto", "closed"):
        return closed(size, material, bc)
    if method == "spectral":
        return spectral(size, material, bc, rtol)
    if method == "mpmath":
        return mp_closed(size, material, bc)
    raise InputError(f"method={method!r} is not available for chute; allowed: auto, closed, spectral, mpmath, eigen")


def asymptotic(size: float, material: Material, bc: str, surface=None) -> float:
    """Leading large-W excess: |a'_1| or |a_1| times (2 A d mu_s / W)^{2/3}."""
    return airy_zero(bc) * (2.0 * material.A * material.mu_s / size) ** (2.0 / 3.0)


def field(x, mu_wall, size):
    """mu(x) = mu_w |x| / (W/2)."""
    import numpy as np

    return mu_wall * np.abs(np.asarray(x, float)) / (0.5 * size)


CONFIG = Configuration(
    name="chute",
    size_symbol="W",
    size_label="chute width W/d",
    wall_symbol="mu_wall",
    bcs=("neumann", "dirichlet"),
    default_bc="neumann",
    methods=("closed", "spectral", "mpmath", "eigen"),
    solve=solve,
    asymptotic=asymptotic,
    field=field,
    domain=lambda size: (0.0, 0.5 * size),
    geometry="cartesian",
    power=-2.0 / 3.0,
    chain=("closed", "spectral", "mpmath"),
    solve_many=closed_many,
)
