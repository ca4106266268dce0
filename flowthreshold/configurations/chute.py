r"""Vertical chute of width W: mu(x) = mu_w |x| / (W/2), x from the centre line.

By symmetry g'(0) = 0 on the centre line; at the wall g'(W/2) = 0 (Neumann,
default) or g(W/2) = 0 (Dirichlet).  With :math:`c = (2 A d \mu_w / W)^{2/3}`,
:math:`s_0 = \mu_s / c` and :math:`s_1 = (\mu_s - \mu_w)/c` the threshold is the
smallest root of (thesis eq. 3.19)

.. math:: \mathrm{Ai}'(s_0)\mathrm{Bi}'(s_1) - \mathrm{Bi}'(s_0)\mathrm{Ai}'(s_1) = 0
          \quad\text{(Neumann)},\qquad
          \mathrm{Ai}'(s_0)\mathrm{Bi}(s_1) - \mathrm{Bi}'(s_0)\mathrm{Ai}(s_1) = 0
          \quad\text{(Dirichlet)}.

``closed``: the equation divided by Bi'(s0), with Ai'(s0)/Bi'(s0) from
numerics.special.airy_prime_ratio (cephes below s0 = 10, the asymptotic series
beyond, 0 where it underflows; scipy's scaled ``airye`` is 3-10x slower and off
by up to 200 ulp on [1, 2]), scipy's Airy functions on the oscillatory side
s1 <= 0; the unknown is the excess e = mu_w - mu_s,
so s1 = -e/c keeps full relative precision at large W.  The first sign change
on a geometric grid of e (ratio 1.3, below the >= 1.7x gap to the second root)
is refined by Brent's method.  Error: the function's rounding bound (its terms'
rounding and the ratio's own error) over its slope plus the bracket (errormodel).
Below W/(A d) ~ 0.1 the two terms cancel to ~10 digits and ``auto`` moves on to
``mpmath``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ConvergenceError
from ..materials import Material
from ..numerics import errormodel as em
from ..numerics import roots
from ..numerics.pencil import LAW_ORDERS, LAW_TOP, coarse_root, family_row_within, law_row, marginal_root
from ..numerics.sem import DIRICHLET, NATURAL, Form, Mesh, geometric_edges, graded_into, subdivided
from ..numerics.special import AIRY_AI_ZERO1, AIRY_AIP_ZERO1, airy_prime_ratio, mp_root, scipy_airy
from .base import (
    Configuration,
    Route,
    Solve,
    Walls,
    eigen_route,
    law_forms,
    law_guess,
    law_route,
    stacked_roots,
)

_RATIO = 1.3
_MP_DIGITS = 30


SCAN_FIRST = 30.0
"""The vectorised scan evaluates _G up to this multiple of the large-W excess first
(where the first root lies at all but the smallest widths); the rows without a sign
change there are scanned on to the grid's end, as in one scan."""


def _flips(g: np.ndarray) -> np.ndarray:
    """Where _G changes sign between neighbouring finite grid values (rows: widths)."""
    fin = np.isfinite(g)
    return fin[:, :-1] & fin[:, 1:] & (np.signbit(g[:, :-1]) != np.signbit(g[:, 1:])) & (g[:, :-1] != 0)


def _G(e, s, mu_s: float, neumann: bool):
    """The characteristic function over Bi'(s0), and a bound on its rounding."""
    value, noise, _ = _G_slope(e, s, mu_s, neumann)
    return value, noise


def _airy_parts(e, s, mu_s: float):
    """The pieces of _G: with c = (2 mu_w/s)^(2/3), s0 = mu_s/c, s1 = -e/c: r0 = Ai'(s0)/Bi'(s0),
    dr0/ds0 and a bound on r0's relative error (special.airy_prime_ratio: 0 where they
    underflow), and Ai, Ai', Bi, Bi' at s1."""
    e = np.asarray(e, float)
    mu_w = mu_s + e
    c = np.cbrt((2.0 * mu_w / s) ** 2)
    s0 = mu_s / c
    s1 = -e / c
    r0, dr0, rel0 = airy_prime_ratio(s0)
    return e, mu_w, c, s0, s1, r0, dr0, rel0, scipy_airy()(s1)


def _G_slope(e, s, mu_s: float, neumann: bool):
    """_G (value, rounding bound: errormodel.FUNCTION_ULPS of its terms plus r0's error beyond
    that on its term) and its derivative in e (:func:`_airy_parts`; ds0/de = -(2/3) s0/mu_w,
    ds1/de = -(1 - (2/3) e/mu_w)/c)."""
    e, mu_w, c, s0, s1, r0, dr0, rel0, (ai1, aip1, bi1, bip1) = _airy_parts(e, s, mu_s)
    dr0 = dr0 * (-(2.0 / 3.0) * s0 / mu_w)
    ds1 = -(1.0 - (2.0 / 3.0) * e / mu_w) / c
    if neumann:
        t1, t2, slope = r0 * bip1, aip1, dr0 * bip1 + (r0 * s1 * bi1 - s1 * ai1) * ds1
    else:
        t1, t2, slope = r0 * bi1, ai1, dr0 * bi1 + (r0 * bip1 - aip1) * ds1
    a1 = np.abs(t1)  # r0's error beyond the few ulp that FUNCTION_ULPS allows (errormodel.AIRY_RATIO_ULPS)
    return t1 - t2, em.rounding_function(a1 + np.abs(t2)) + (rel0 - em.AIRY_RATIO_ULPS * em.EPS) * a1, slope


def _log_slope(e, s, mu_s: float, neumann: bool):
    """d log e / d log W along the root e(s) of _G (implicit differentiation, -s G_s /
    (e G_e)): ds0/ds = (2/3) s0/s, ds1/ds = (2/3) s1/s at fixed e."""
    e, mu_w, c, s0, s1, r0, dr0, _, (ai1, aip1, bi1, bip1) = _airy_parts(e, s, mu_s)
    de0, ds0 = -(2.0 / 3.0) * s0 / mu_w, (2.0 / 3.0) * s0 / s
    de1, ds1 = -(1.0 - (2.0 / 3.0) * e / mu_w) / c, (2.0 / 3.0) * s1 / s
    if neumann:  # G = r0 Bi'(s1) - Ai'(s1)
        g0, g1 = dr0 * bip1, r0 * s1 * bi1 - s1 * ai1
    else:  # G = r0 Bi(s1) - Ai(s1)
        g0, g1 = dr0 * bi1, r0 * bip1 - aip1
    with np.errstate(all="ignore"):
        return -s * (g0 * ds0 + g1 * ds1) / (e * (g0 * de0 + g1 * de1))


def _hermite(x: np.ndarray, X: np.ndarray, Y: np.ndarray, dY: np.ndarray) -> np.ndarray:
    """The piecewise cubic Hermite interpolant of values Y and slopes dY at the
    ascending X, at x (clamped to [X[0], X[-1]]); linear where a slope is not finite."""
    k = np.clip(np.searchsorted(X, x, side="right") - 1, 0, X.size - 2)
    h = X[k + 1] - X[k]
    t = np.clip((x - X[k]) / h, 0.0, 1.0)
    d0 = np.where(np.isfinite(dY[k]), dY[k], (Y[k + 1] - Y[k]) / h)
    d1 = np.where(np.isfinite(dY[k + 1]), dY[k + 1], (Y[k + 1] - Y[k]) / h)
    t2, t3 = t * t, t * t * t
    return ((2 * t3 - 3 * t2 + 1) * Y[k] + (t3 - 2 * t2 + t) * h * d0 + (-2 * t3 + 3 * t2) * Y[k + 1]
            + (t3 - t2) * h * d1)


@dataclass(frozen=True)
class NewtonRoots:
    """:func:`_newton_many`'s result per element: the root, its width (the last step
    or bracket, at least 4 eps of it), the bound on _G's rounding and its slope at the
    last evaluation (for the error estimate), and whether the root is proven: a
    Newton step's zero, or a bracket of 16 eps whose ends were both evaluated, with
    opposite signs (not one that closed on an end only assumed to have a sign).  NaN
    where an element did not stop."""

    root: np.ndarray
    width: np.ndarray
    noise: np.ndarray
    slope: np.ndarray
    proven: np.ndarray


def _newton_many(e, lo, hi, flo, s, mu_s: float, neumann: bool, maxiter: int = 60) -> NewtonRoots:
    """Newton's method on _G for every element at once, each kept in its bracket
    [lo, hi] (only the sign of flo = _G(lo) is used; bisection when a step leaves it).
    An element stops at a step below 4 eps of the iterate, at a step below 1e-10 of it
    and 1e-3 of the step before (the update then kept, its width the quadratic model
    of its error times errormodel.NEWTON_MODEL_SAFETY), or at the rounding floor of _G: once
    steps are below 1e-10 of it, when a step no longer halves, or when the bracket is
    within 16 eps."""
    e, lo, hi = (np.array(v, float) for v in (e, lo, hi))
    out, width, noise, slope = (np.full(e.size, np.nan) for _ in range(4))
    proven = np.zeros(e.size, bool)
    lo_seen, hi_seen = np.zeros(e.size, bool), np.zeros(e.size, bool)
    prev = np.full(e.size, np.inf)
    live = np.arange(e.size)
    for _ in range(maxiter):
        if live.size == 0:
            break
        x = e[live]
        F, F_noise, dF = _G_slope(x, s[live], mu_s, neumann)
        same = np.signbit(F) == np.signbit(flo[live])
        lo[live] = np.where(same, x, lo[live])
        hi[live] = np.where(same, hi[live], x)
        lo_seen[live] |= same
        hi_seen[live] |= ~same
        with np.errstate(all="ignore"):
            step = np.abs(F / dF)
            new = x - F / dF
        inside = np.isfinite(new) & (new >= lo[live]) & (new <= hi[live])
        floor = inside & (step <= 1e-10 * np.abs(x)) & (step > 0.5 * prev[live])
        # converging quadratically (a step below 1e-10 of the iterate and 1e-3 of the
        # one before): the update is kept unevaluated, its error ~ (step/prev^2) step^2
        settled = inside & (step <= 1e-10 * np.abs(x)) & (step <= 1e-3 * prev[live])
        tight = hi[live] - lo[live] <= 16 * em.EPS * np.abs(x)  # the bracket itself at the rounding floor
        stepped = (F == 0) | (inside & (step <= 4 * em.EPS * np.abs(x))) | floor | settled
        done = stepped | tight
        new = np.where(F == 0, x, np.where(inside, new, 0.5 * (lo[live] + hi[live])))
        with np.errstate(all="ignore"):
            step = np.where(settled & ~(step <= 4 * em.EPS * np.abs(x)),
                            em.NEWTON_MODEL_SAFETY * step * (step / prev[live]) ** 2, step)
        step = np.where(F == 0, 0.0, np.where(tight & ~inside, hi[live] - lo[live], step))
        e[live] = new
        prev[live] = np.where(inside, step, np.inf)
        d = live[done]
        out[d], noise[d], slope[d] = new[done], F_noise[done], dF[done]
        proven[d] = stepped[done] | (lo_seen[d] & hi_seen[d])
        width[d] = np.maximum(step[done], 4 * em.EPS * np.abs(new[done]))
        live = live[~done]
    return NewtonRoots(out, width, noise, slope, proven)


class Chute(Configuration):
    name = "chute"
    title = "vertical chute"
    figure_36 = True
    size_symbol = "W"
    size_label = "chute width W/d"
    field_text = "mu_wall |x|/(W/2), x from the centre line (the generic problem in y = W/2 - |x|)"
    bcs = ("neumann", "dirichlet")
    default_bc = "neumann"

    # the generic problem is posed in y = W/2 - |x|, the distance from the wall
    def shape(self, x, size):
        return 1.0 - np.asarray(x, float) / (0.5 * size)

    def deficit(self, x, size):
        return np.asarray(x, float) / (0.5 * size)

    def domain(self, size: float, walls: Walls) -> tuple[float, float]:
        return (0.0, 0.5 * size)

    def ends(self, walls: Walls) -> tuple[str, str]:
        return (walls.bc, "neumann")

    def asymptotic(self, size: float, material: Material, walls: Walls) -> float:
        z1 = AIRY_AIP_ZERO1 if walls.bc == "neumann" else AIRY_AI_ZERO1
        return z1 * (2.0 * material.A * material.mu_s / size) ** (2.0 / 3.0)

    def _scan_range(self, W, material: Material, walls: Walls):
        """(the large-W excess, and the scan of e from 1e-3 min(it, mu_s) to beyond the
        small-W limits (Neumann: e -> mu_s; Dirichlet: e ~ (pi A/W)^2 / <f>)), for a
        width or an array of them."""
        e_as = np.asarray(self.asymptotic(W, material, walls))  # elementwise
        lo = 1e-3 * np.minimum(e_as, material.mu_s)
        hi = np.maximum(1e3 * e_as, 10.0 * (material.mu_s + (math.pi * material.A / W) ** 2))
        return e_as, lo, hi

    def _grid(self, size: float, material: Material, walls: Walls) -> np.ndarray:
        """The scan of e for one width (:meth:`_scan_range`), ratios <= _RATIO."""
        _, lo, hi = self._scan_range(size, material, walls)
        return np.geomspace(float(lo), float(hi), int(math.log(hi / lo) / math.log(_RATIO)) + 2)

    def closed(self, size: float, material: Material, walls: Walls, rtol: float) -> Solve:
        s, mu_s, neu = size / material.A, material.mu_s, walls.bc == "neumann"
        grid = self._grid(size, material, walls)
        g, _ = _G(grid, s, mu_s, neu)
        flips = roots.sign_changes(g)
        if flips.size == 0 or not np.all(np.isfinite(g[: flips[0] + 2])):
            raise ConvergenceError(f"chute: no sign change of the Airy characteristic function for W/d={size:g}")
        a, b = float(grid[flips[0]]), float(grid[flips[0] + 1])
        e, width = roots.brent(lambda v: float(_G(v, s, mu_s, neu)[0]), a, b, float(g[flips[0]]),
                               float(g[flips[0] + 1]), rtol=4 * em.EPS)
        return Solve(e, self._error(np.array([e]), np.array([width]), s, mu_s, neu)[0], "closed", None)

    def _first_roots(self, sizes: np.ndarray, material: Material, walls: Walls
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The root ``closed`` finds, at many sizes at once: the same scan of e (one
        point count for all, so every ratio is <= _RATIO), the first sign change with
        every value before it finite, refined by Newton's method in that bracket (all
        sizes at once): (roots, their widths, whether _G is negative below the root),
        NaN (and False) where a size has no such sign change."""
        W = np.asarray(sizes, float)
        s, mu_s, neu = W / material.A, material.mu_s, walls.bc == "neumann"
        e_as, lo, hi = self._scan_range(W, material, walls)
        m = int(np.max(np.log(hi / lo)) / math.log(_RATIO)) + 2
        grid = lo[:, None] * (hi / lo)[:, None] ** np.linspace(0.0, 1.0, m)[None, :]
        # the first root lies near e_as: scan up to SCAN_FIRST e_as, the rest only for
        # the rows without a sign change there (the values are the same as in one scan)
        c1 = min(m, int(np.max(np.argmax(grid >= SCAN_FIRST * e_as[:, None], axis=1))) + 2)
        g = np.full(grid.shape, np.nan)
        g[:, :c1] = _G(grid[:, :c1], s[:, None], mu_s, neu)[0]
        rest = np.nonzero(~np.any(_flips(g[:, :c1]), axis=1))[0]
        if rest.size and c1 < m:
            g[np.ix_(rest, np.arange(c1, m))] = _G(grid[rest, c1:], s[rest, None], mu_s, neu)[0]
        fin = np.isfinite(g)
        flip = _flips(g)
        k = np.argmax(flip, axis=1)
        rows = np.arange(W.size)
        ok = flip[rows, k] & (np.cumsum(~fin, axis=1)[rows, k + 1] == 0)
        out, width, below = np.full(W.size, np.nan), np.full(W.size, np.nan), np.zeros(W.size, bool)
        i = np.nonzero(ok)[0]
        if i.size:
            a, b = grid[i, k[i]], grid[i, k[i] + 1]
            got = _newton_many(np.sqrt(a * b), a, b, g[i, k[i]], s[i], mu_s, neu)
            out[i], width[i], below[i] = got.root, got.width, np.signbit(g[i, k[i]])
        return out, width, below

    @staticmethod
    def _error(e, width, s, mu_s, neu, noise=None, slope=None):
        """SAFETY x (the root's bracket + the function's rounding bound over its
        slope + the formula's own rounding); ``noise``, ``slope``: _G's at (or
        within the last step of) the root, if known."""
        if noise is None or slope is None:
            _, noise, slope = _G_slope(e, s, mu_s, neu)
        slope = np.abs(slope)
        with np.errstate(all="ignore"):
            noise = noise / slope
        return em.SAFETY * (width + noise + em.FORMULA_ULPS * em.EPS * e)

    def closed_many(self, sizes: np.ndarray, material: Material, walls: Walls) -> list:
        """``closed`` for a whole locus, vectorised: the threshold falls with W, so
        the root at W lies between those of the neighbouring anchor widths, chosen
        so that they differ by less than 1.6x (below the >= 1.7x gap to the second
        root); anchors by one vectorised scan, the rest by Newton's method from
        the anchors' roots interpolated in log-log, kept in that bracket (every
        point at once).  None marks a point left to the scalar route."""
        W = np.asarray(sizes, float)
        out: list = [None] * W.size
        if W.size < 8:
            return out
        lo, hi = float(W.min()), float(W.max())
        anchors = list(np.geomspace(lo, hi, max(2, int(np.log(hi / lo) / np.log(1.8)) + 2)))
        found: dict[float, tuple[float, float, bool]] = {}
        while True:
            new = [a for a in anchors if a not in found]
            at, width, below = self._first_roots(np.array(new), material, walls)
            found.update(zip(new, zip(at.tolist(), width.tolist(), below.tolist(), strict=True), strict=True))
            ea = np.array([found[a][0] for a in anchors])
            wide = np.nonzero(ea[:-1] / ea[1:] >= 1.6)[0]
            if wide.size == 0 or len(anchors) > 4 * W.size:
                break
            for k in wide[::-1]:
                anchors.insert(k + 1, float(np.sqrt(anchors[k] * anchors[k + 1])))
        A = np.array(anchors)
        k = np.clip(np.searchsorted(A, W, side="right") - 1, 0, A.size - 2)
        pad = 1e-12 * ea + 2.0 * np.array([found[a][1] for a in anchors])  # each anchor root's own width
        a, b = ea[k + 1] - pad[k + 1], ea[k] + pad[k]
        s, mu_s, neu = W / material.A, material.mu_s, walls.bc == "neumann"
        signs = {found[x][2] for x in anchors}
        if np.all(np.isfinite(ea)) and len(signs) == 1:
            # _G has one sign below the first root at every anchor: Newton needs no more
            # (a zero it reaches inside [a, b] is the first root there: the anchors'
            # roots differ by < 1.6x, the second root lies >= 1.7x above the first)
            fa = np.full(W.size, -1.0 if signs.pop() else 1.0)
            idx = np.nonzero(np.isfinite(a) & np.isfinite(b) & (a < b))[0]
        else:
            fa, fb = np.split(_G(np.concatenate([a, b]), np.concatenate([s, s]), mu_s, neu)[0], 2)
            idx = np.nonzero(np.isfinite(fa) & np.isfinite(fb) & (np.signbit(fa) != np.signbit(fb)))[0]
        # Newton from the anchors' roots interpolated in log-log (cubic Hermite, with the
        # roots' own slopes d log e/d log W), inside the bracket
        guess = np.exp(_hermite(np.log(W[idx]), np.log(A), np.log(ea), _log_slope(ea, A / material.A, mu_s, neu)))
        guess = np.clip(guess, a[idx], b[idx])
        got = _newton_many(guess, a[idx], b[idx], fa[idx], s[idx], mu_s, neu)
        err = self._error(got.root, got.width, s[idx], mu_s, neu, got.noise, got.slope)
        # a bracket that closed on an end never evaluated: the scalar route
        good = got.proven & np.isfinite(err) & (got.root > 0)
        for i, root, error in zip(idx[good].tolist(), got.root[good].tolist(), err[good].tolist(), strict=True):
            out[i] = Solve(root, error, "closed", None)
        return out

    def growth_rates(self, mu_walls: np.ndarray, size: float, material: Material, walls: Walls, rtol: float
                     ) -> tuple[np.ndarray, np.ndarray, int] | None:
        """A phase-grid row with the linear law: in y (from the wall) the growth rate is
        -sigma of -(A^2 g')' + mu_s (2y/W) g - e (1 - 2y/W) g = sigma g, e = mu_w - mu_s,
        on one mesh for the row (graded from the wall layer, of Airy length
        (A^2 W/2 / mu_w)^(1/3) at the row's largest mu_w), at two degrees; NaN marks a
        point whose estimate missed ``rtol`` (left to the generic solver).  Any other
        law: :meth:`_law_growth_rates`."""
        if not material.law.affine:
            return self._law_growth_rates(np.asarray(mu_walls, float), size, material, walls, rtol)
        mu_w = np.asarray(mu_walls, float)
        mu_s, A2 = material.mu_s, material.A ** 2
        left = NATURAL if walls.bc == "neumann" else DIRICHLET

        def make(mesh: Mesh) -> tuple[Form, np.ndarray]:
            y = mesh.element_nodes()
            return Form(mesh, A2, mu_s * self.deficit(y, size), 1.0, left, NATURAL), self.shape(y, size)

        row = family_row_within(make, self._edges(size, material, float(np.max(mu_w))), mu_w - mu_s, rtol)
        if not np.any(np.isfinite(row.value)):
            return None
        return -row.value, row.error, row.unknowns

    def _law_forms(self, size: float, material: Material, walls: Walls):
        """:func:`~.base.law_forms` of -(A^2 g')' - S(mu_w (1 - 2y/W)) g = sigma g in y."""

        def parts(mesh: Mesh) -> tuple:
            y = mesh.element_nodes()
            return material.A ** 2, 1.0, self.shape(y, size), self.deficit(y, size)

        return law_forms(material, parts, NATURAL if walls.bc == "neumann" else DIRICHLET, NATURAL)

    def _law_growth_rates(self, mu_w: np.ndarray, size: float, material: Material, walls: Walls, rtol: float
                          ) -> tuple[np.ndarray, np.ndarray, int] | None:
        """A phase-grid row with a law not affine in mu (Jop): sigma of
        -(A^2 g')' - S(mu_w (1 - 2y/W)) g = sigma g at each mu_w, on one mesh for the
        row graded from the wall layer and into the law's layer of the row's largest
        mu_w, continued along mu_w (numerics.pencil.law_row) at the degrees of the
        threshold route; NaN marks a point left to the generic solver (its estimate
        missed ``rtol``, or mu_w within LAW_TOP of mu_max or beyond)."""
        law, mu_s = material.law, material.mu_s
        top = law.mu_max - mu_s
        e = mu_w - mu_s
        live = (mu_w > 0) & (e < (1.0 - LAW_TOP) * top)
        if not np.any(live):
            return None

        e_max = float(np.max(e[live]))
        edges = graded_into(self._edges(size, material, mu_s + e_max), 0.5 * self._law_layer(size, material, e_max))
        row = law_row(self._law_forms(size, material, walls), Mesh(edges, LAW_ORDERS[0]), LAW_ORDERS[1], e[live])
        ok = np.isfinite(row.value) & (row.error <= rtol * np.maximum(np.abs(row.value), row.scale))
        if not np.any(ok):
            return None
        lam, err = np.full(mu_w.size, np.nan), np.full(mu_w.size, np.nan)
        idx = np.nonzero(live)[0][ok]
        lam[idx], err[idx] = -row.value[ok], row.error[ok]
        return lam, err, row.unknowns

    def _law_layer(self, size: float, material: Material, e: float) -> float:
        """The width in y of the law's wall layer at excess e: where mu_max - mu doubles
        (the Jop source's pole lies just beyond the wall as mu_w -> mu_max)."""
        top = material.law.mu_max - material.mu_s
        return (top - e) / (2.0 * (material.mu_s + e) / size) if math.isfinite(top) else math.inf

    def _edges(self, size: float, material: Material, mu_w: float) -> np.ndarray:
        """Elements in y graded from the wall layer (Airy length (A^2 W/2 / mu_w)^(1/3),
        ratio 4) and no longer than W/8."""
        half = 0.5 * size
        ell = (material.A ** 2 * half / max(mu_w, material.mu_s)) ** (1.0 / 3.0)
        return subdivided(geometric_edges(ell, half), half / 4)

    def spectral_law(self, size: float, material: Material, walls: Walls, rtol: float,
                     start: float | None = None) -> Solve:
        """Any law (the Jop law): the excess at which -(A^2 g')' - S(mu_w (1 - 2y/W)) g =
        sigma g has sigma = 0, by Newton's method with the Hellmann-Feynman slope
        (numerics.pencil.coarse_root, marginal_root), on a mesh graded from the wall
        layer and into the law's own layer where mu_max - mu doubles."""
        law, mu_s = material.law, material.mu_s
        top = law.mu_max - mu_s
        make = self._law_forms(size, material, walls)

        def layer(e: float) -> float:
            return self._law_layer(size, material, e)

        if start is not None and 0.0 < start < top:
            e = start
        else:
            e = law_guess(self, size, material, walls)
        root = None
        try:
            for _ in range(6):  # the wall grading for the root found
                graded_for = layer(e)
                edges = graded_into(self._edges(size, material, mu_s + e), 0.5 * graded_for)
                mesh = Mesh(edges, LAW_ORDERS[0])
                e, root = coarse_root(make, mesh, e, top, LAW_TOP, root, continued=start is not None and root is None,
                                      var=law)
                if layer(e) >= 0.5 * graded_for:
                    break
            else:
                raise ConvergenceError("the wall grading did not settle")
            r = marginal_root(make, mesh, LAW_ORDERS[1], e, root, top)
        except ConvergenceError as exc:
            raise ConvergenceError(f"chute at W/d={size:g}: {exc}; left to the generic solver") from None
        return Solve(r.value, r.error, "spectral", r.unknowns)

    def spectral_law_started(self, sizes: np.ndarray, starts: np.ndarray, material: Material, walls: Walls,
                             spread: float = 0.0) -> list[Solve | None]:
        """``spectral_law`` at many widths from starts near their roots (Route.refine):
        each width graded for its start as there, the widths whose meshes share a
        structure solved at once (numerics.lawroots.law_roots: the same Newton steps,
        tests and estimate); a width it leaves, or whose root needs a finer wall
        grading, by ``spectral_law`` from its start.  None where that fails."""
        sizes, starts = np.asarray(sizes, float), np.asarray(starts, float)
        mu_s = material.mu_s
        top = material.law.mu_max - mu_s
        live = np.nonzero((starts > 0) & (starts < top))[0]
        graded_for = np.array([self._law_layer(float(sizes[j]), material,
                                               float(starts[j]) + min(spread * float(starts[j]), 0.1 * (top - starts[j])))
                               for j in live])
        edges = [graded_into(self._edges(float(sizes[j]), material, mu_s + float(starts[j])), 0.5 * g)
                 for j, g in zip(live.tolist(), graded_for.tolist(), strict=True)]

        def parts(sz):
            return lambda y: (material.A ** 2, 1.0, self.shape(y, sz), self.deficit(y, sz))

        def fits(rows, root):  # the wall's grading, as spectral_law's
            layer = [self._law_layer(float(sizes[live[k]]), material, float(r)) if math.isfinite(r) else 0.0
                     for k, r in zip(rows.tolist(), root.tolist(), strict=True)]
            return np.array(layer) >= 0.5 * graded_for[rows]

        return stacked_roots(sizes, starts, live, edges, material, parts, NATURAL if walls.bc == "neumann" else
                             DIRICHLET, NATURAL, fits, lambda s, e0: self.spectral_law(s, material, walls, 0.0, start=e0))

    def charfun(self, size: float, material: Material, walls: Walls):
        """Eq. (3.19) as an mpmath function of the excess, at the current precision."""
        import mpmath as mp

        s = mp.mpf(size) / mp.mpf(material.A)
        mu_s = mp.mpf(material.mu_s)
        neu = walls.bc == "neumann"

        def F(e):
            c = mp.cbrt((2 * (mu_s + e) / s) ** 2)
            s0, s1 = mu_s / c, -e / c
            a0p, b0p = mp.airyai(s0, 1), mp.airybi(s0, 1)
            if neu:
                return a0p * mp.airybi(s1, 1) - b0p * mp.airyai(s1, 1)
            return a0p * mp.airybi(s1) - b0p * mp.airyai(s1)

        return F

    def mpmath(self, size: float, material: Material, walls: Walls, rtol: float, dps: int = _MP_DIGITS) -> Solve:
        """Eq. (3.19) in mpmath at ``dps`` digits, rooted next to the double-precision root."""
        try:
            start = self.closed(size, material, walls, 1e-6)
            e0, err0 = start.excess, start.error
        except ConvergenceError:
            e0, err0 = self.asymptotic(size, material, walls), 0.5 * self.asymptotic(size, material, walls)
        e, width = mp_root(lambda: self.charfun(size, material, walls), e0, err0, dps)
        return Solve(e, em.estimate(width, em.rounding_mpmath(e, dps)), "mpmath", dps)

    def routes(self, material: Material, walls: Walls) -> tuple[Route, ...]:
        if not material.law.affine:
            return (law_route(self, self.spectral_law, self.spectral_law_started),
                    eigen_route(self))
        # closed_many costs 4.6 ms at 200 widths and 10.5 ms at 1000 (129 nodes over 1..1e5: 9.2 ms)
        return (Route("closed", self.closed, self.closed_many, interpolate=True, interpolate_from=1000),
                Route("mpmath", self.mpmath),
                eigen_route(self))

    def methods(self) -> tuple[str, ...]:
        return ("closed", "spectral", "mpmath", "eigen")


    distance_text = "from the side wall"
    reference_text = "the centre-line speed"
    speed_text = "v = (2/W) int_0^{W/2} mu g dx, the centre-line speed over the half width"
    extra_keys = ("flow_rate",)

    def speed_kernel(self, size):
        return lambda y: np.full_like(np.asarray(y, float), 2.0 / size)

    def velocity(self, state, size):
        """u(y) = int_0^y mu g (y from the wall, at rest there), largest on the centre line."""
        u = state.cumulative(state.shear_rate)
        return state.x, u, float(u[-1, -1])

    def extras(self, state, size):
        """The flow rate through the whole width, 2 int_0^{W/2} u dy = 2 int_0^{W/2} (W/2 - y) mu g dy."""
        return {"flow_rate": 2.0 * state.integral((0.5 * size - state.x) * state.shear_rate)}


CONFIGURATION = Chute()
