r"""What annular shear and planar shear with gravity share (not itself a
registered configuration): a wall at u = 0 of a log-mapped coordinate u, a
field singular at u = -infinity, an unbounded far side, and a closed form
(Bessel K of imaginary order, Whittaker W) that scipy cannot evaluate.

The ``spectral`` route solves the configuration's ODE in u as the
symmetric-definite threshold pencil

.. math:: -(p(u) g')' + q(u) g = e\, r(u)\, g, \qquad q \ge 0,

whose smallest eigenvalue is the excess e = mu_w - mu_s (the ground state, by
Sturm-Liouville theory), on [0, U] with U where the WKB decay exponent of the
mode reaches CUT_DECAY = 40 (the cut moves the eigenvalue by ~exp(-80)), with
elements graded from the Airy length at the wall (uniform ones when the mode
fills the cut), solved at degree 24 with the estimate from the eigenvector's
degree-20 interpolant (numerics.pencil.coarse_difference; errormodel: SAFETY *
(difference + rounding)).

The same pencil gives three more routes: ``spectral_many`` (many sizes at once:
each on its own mesh, the meshes stacked and the eigenpair continued from size to
size), ``growth_rates``
(a phase-grid row: the family in the excess with the weight w = r / f, since a
growth rate lambda shifts mu_s to mu_s + lambda) and ``spectral_law`` (a law not
affine in mu: Newton's method on the growth rate).  The cuts of the linear law
are closed forms (``cut_from``).
"""

from __future__ import annotations

import math
from functools import cache

import numpy as np

from ..errors import ConvergenceError
from ..materials import Material
from ..numerics import errormodel as em
from ..numerics.pencil import (
    LAW_ORDERS,
    LAW_TOP,
    RowValues,
    coarse_root,
    family_row_within,
    law_row,
    marginal_root,
    stack_row,
    start_from,
    two_orders,
)
from ..numerics.roots import wkb_cuts
from ..numerics.sem import DIRICHLET, NATURAL, Form, FormStack, Mesh, element_nodes, graded_into, subdivided
from ..numerics.special import AIRY_AI_ZERO1, AIRY_AIP_ZERO1, mp_root
from .base import (
    Configuration,
    Outer,
    Route,
    Solve,
    Walls,
    eigen_route,
    law_forms,
    law_guess,
    law_route,
    law_source,
    stacked_roots,
)

CUT_DECAY = 40.0
CUT_AHEAD = 1e-2
"""The any-law route from a start excess e0 (a locus's neighbouring sizes) cuts the
domain for e0 + min(CUT_AHEAD e0, (mu_max - mu_s - e0) / 10) and grades the wall for
e0: the cut grows with the excess, so it holds for every root up to that, and the
law's wall layer there (it thins as the excess grows) is still at least 0.9 of e0's
(the step is at most a tenth of the gap left to mu_max), within the single route's
rule (half); the root's own cut is needed only beyond it (starts extrapolated from
the three sizes before are within ~2e-3, interpolated ones ~1e-6)."""
ELEMENTS = 3
ORDERS = (20, 24)
"""The threshold pencils' degrees: solved at 24, the estimate from the degree-20
interpolant of that solution (numerics.pencil.coarse_difference), which measures the
degree-20 error.  A fine degree of 28 gave estimates of the same size (max 4.2e-14
against 3.9e-14 relative over sizes 0.01..1e5 A, annular and shear-gravity, both
walls, mu_s 1e-3..1, A 1e-2..10) and the same actual/estimate on every reference
point (tests/margins.py), on 84 unknowns instead of 72."""
_MP_DIGITS = 30
MANY_MIN = 8
MANY_PASSES = 3
"""Fewer sizes than MANY_MIN are solved one by one (``spectral_many``), as are those
whose cut is still too short after MANY_PASSES."""
GROWTH_ELEMENTS = 4
"""Uniform elements over the cut domain added to the wall-graded ones for phase rows."""
GROWTH_PASSES = 4
GROWTH_BINDING_MIN = 1e-3
"""Phase-row points with mu_s + lambda below this fraction of mu_s (weakly bound
modes, whose cut runs far out) are left to the generic solver."""
GROWTH_CUT_MAX = 30.0

MPMATH_MAX = 1e4
"""size/A beyond which the mpmath closed forms are not tried: their series stop
converging at 30 digits near there (measured: shear-gravity at 1e4 took 68 s,
both fail from 1e4 to 3e4) -- the route says so at once instead."""


@cache
def _wall_slope(cfg: SemiInfinite) -> float:
    """The slope of 1 - f at the wall (as (1 - f(u))/u at u = 1e-3) that the law's wall layer is measured by."""
    return float(cfg.field_u(np.array([1e-3]))[1][0]) / 1e-3


def _edges(d: np.ndarray, U: np.ndarray) -> tuple[tuple[np.ndarray, np.ndarray], ...]:
    """The threshold meshes (:meth:`SemiInfinite.edges`) of rows with Airy lengths ``d``
    and cuts ``U``, in two structures that each stack: (thin, edges (thin rows,
    ELEMENTS + 1)) for the rows whose wall layer is thin, d < U / (ELEMENTS + 1),
    graded geometrically from [0, d] to U, and (the rest, edges (rows, k + 1)) k
    uniform elements (their mode fills the cut domain), k from UNIFORM_LENGTH and the
    largest of their cuts (3 graded elements from U / 4 there left 1.7e-7)."""
    thin = d < U / (ELEMENTS + 1)
    rows, rest = np.nonzero(thin)[0], np.nonzero(~thin)[0]
    k = _uniform_elements(float(np.max(U[rest]))) if rest.size else 1
    return (rows, _graded(d[rows], U[rows])), (rest, _uniform(U[rest], k))


_GRADED = np.linspace(0.0, 1.0, ELEMENTS)


def _graded(d, U) -> np.ndarray:
    """Edges (..., ELEMENTS + 1): [0, d], then growing geometrically to U."""
    edges = np.zeros((*np.shape(d), ELEMENTS + 1))
    edges[..., 1:] = np.exp(np.log(d)[..., None] + _GRADED * np.log(U / d)[..., None])
    edges[..., -1] = U
    return edges


def _uniform(U, k: int) -> np.ndarray:
    """Edges (..., k + 1) of k uniform elements on [0, U]."""
    return np.multiply.outer(U, np.linspace(0.0, 1.0, k + 1))


UNIFORM_LENGTH = 2.5
"""The longest uniform element (in u) of a threshold mesh whose mode fills the cut
domain: the potential grows like e^{2u} (annular) or e^u towards the cut, so the
elements must not grow with it.  Measured over sizes 1e-4..300 A (annular,
shear-gravity; both walls; mu_s 1e-4..10, A 1e-6..1e3; 1,800 thresholds):
estimates <= 5.4e-14 relative with max(ELEMENTS + 1, U / 2.5) elements; a fixed 4
left 7e-10 at the smallest sizes (U ~ 20), a fixed 6 9e-13."""


def _uniform_elements(U: float) -> int:
    return max(ELEMENTS + 1, math.ceil(U / UNIFORM_LENGTH))


class SemiInfinite(Configuration):
    """Base of annular and shear-gravity (see the module docstring)."""

    node_start: tuple[tuple[float, int], ...] = Route.node_start
    """Route.node_start of the linear-law loci (the Route default)."""

    outer: Outer | None = None

    # a subclass gives the pencil in u, its decay exponent and scales, and its closed form
    def coefficients(self, u: np.ndarray, size: float | np.ndarray, material: Material):
        """(p, q, r) of the pencil at u (``size`` an array broadcast against u: many sizes)."""
        raise NotImplementedError

    def field_u(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(f, 1 - f) at u, mu = mu_w f, each without cancellation."""
        raise NotImplementedError

    def growth_weight(self, u: np.ndarray, size: float, material: Material) -> np.ndarray:
        """w(u) of the growth-rate pencil -(p g')' + q g - e r g = -lambda w g."""
        raise NotImplementedError

    def airy_length(self, size: float, material: Material) -> float:
        """The width in u of the wall layer at large sizes."""
        raise NotImplementedError

    def charfun(self, size: float, material: Material, walls: Walls):
        """The thesis' characteristic function as an mpmath function of the excess."""
        raise NotImplementedError

    def airy_zero(self, walls: Walls) -> float:
        return AIRY_AIP_ZERO1 if walls.bc == "neumann" else AIRY_AI_ZERO1

    # ---------------------------------------------------------------- routes
    def cut(self, size: float, material: Material, e: float) -> float:
        """u where the WKB decay exponent of the marginal mode at excess ``e`` reaches CUT_DECAY."""
        return float(self.cut_from(size, material, material.mu_s, material.mu_s + e))

    def cut_from(self, size: float | np.ndarray, material: Material, a, mu_w) -> np.ndarray:
        """u where the WKB decay exponent (from the turning point) of a mode of the ODE
        with mu_s replaced by ``a`` (a growth rate lambda shifts mu_s to mu_s + lambda)
        reaches CUT_DECAY, for every (size, a, mu_w) given (arrays, broadcast)."""
        raise NotImplementedError

    def edges(self, size: float, material: Material, U: float) -> np.ndarray:
        """Elements graded geometrically from the Airy length when the wall layer
        is thin (large sizes); uniform when the mode fills the cut domain (small
        sizes, where the potential grows like e^{2u} towards the cut)."""
        d = self.airy_length(size, material)
        return _graded(d, U) if d < U / (ELEMENTS + 1) else _uniform(U, _uniform_elements(U))  # as _edges

    def _cut_edges(self, size: float, material: Material, U: float) -> np.ndarray:
        """:meth:`edges` with every element at most U / GROWTH_ELEMENTS long (the phase
        rows and the any-law route, whose modes reach further out than the threshold's)."""
        return subdivided(self.edges(size, material, U), U / GROWTH_ELEMENTS)

    def spectral(self, size: float, material: Material, walls: Walls, rtol: float) -> Solve:
        left = NATURAL if walls.bc == "neumann" else DIRICHLET

        def make(mesh: Mesh) -> Form:
            p, q, r = self.coefficients(mesh.element_nodes(), size, material)
            return Form(mesh, p, q, r, left, DIRICHLET)

        # above the excess at every size (measured ratio excess/asymptotic <= 2.7 at
        # size/A = 1, <= 1.2 beyond 20), so that one pass usually suffices
        guess = (1.3 + 2.0 * material.A / size) * self.asymptotic(size, material, walls)
        for _ in range(10):
            U = self.cut(size, material, guess)
            pv = two_orders(make, Mesh(self.edges(size, material, U), ORDERS[0]), *ORDERS,
                            truncation=math.exp(-2 * CUT_DECAY) * guess, upper=guess)
            if pv.value <= guess:  # the cut was made for an excess at least as large: long enough
                return Solve(pv.value, pv.error, "spectral", pv.unknowns)
            guess = 1.05 * pv.value
        raise ConvergenceError(f"{self.name}: the domain cut did not settle at {self.size_symbol}/d={size:g}")

    def growth_rates(self, mu_walls: np.ndarray, size: float, material: Material, walls: Walls, rtol: float
                     ) -> tuple[np.ndarray, np.ndarray, int] | None:
        """A phase-grid row with the linear law and no outer wall: the pencil in u
        with the weight w (lambda shifts mu_s to mu_s + lambda), on one mesh for the
        row, graded from the wall and cut where the slowest-decaying mode of the row
        has decayed by exp(-CUT_DECAY) (the cut is moved out until it is so for every
        point's own lambda); two degrees give each point's estimate.  NaN marks a
        point left to the generic solver (its estimate missed ``rtol``, or it is too
        weakly bound to cut)."""
        if walls.outer is not None:
            return None
        if not material.law.affine:
            return self._law_growth_rates(np.asarray(mu_walls, float), size, material, walls, rtol)
        mu_w = np.asarray(mu_walls, float)
        mu_s = material.mu_s
        left = NATURAL if walls.bc == "neumann" else DIRICHLET

        def make(mesh: Mesh) -> tuple[Form, np.ndarray]:
            u = mesh.element_nodes()
            p, q, r = self.coefficients(u, size, material)
            w = self.growth_weight(u, size, material)
            return Form(mesh, p, q, w, left, DIRICHLET), np.broadcast_to(np.asarray(r, float), u.shape)

        def cut_needed(lam: np.ndarray, mw: np.ndarray) -> tuple[float, np.ndarray]:
            live = mu_s + lam > GROWTH_BINDING_MIN * mu_s
            if not np.any(live):
                return math.inf, live
            return float(np.max(self.cut_from(size, material, mu_s + lam[live], mw[live]))), live

        def row_on(U: float, t: np.ndarray, tol: float) -> RowValues:
            edges = self._cut_edges(size, material, U)
            return family_row_within(make, edges, t, tol, truncation=math.exp(-2 * CUT_DECAY))

        # the cut: from a guessed lambda at the row's ends, refined on those two points
        # until it fits their own lambda; then the whole row, the cut moved out until it
        # is long enough for every point's own lambda
        ends = np.array([int(np.argmin(mu_w)), int(np.argmax(mu_w))])
        lam = mu_w - mu_s - 2.0 * (1.0 + material.A / size) * self.asymptotic(size, material, walls)
        lam = np.maximum(lam, (2.0 * GROWTH_BINDING_MIN - 1.0) * mu_s)
        need = float(np.max(self.cut_from(size, material, mu_s + lam[ends], mu_w[ends])))
        for _ in range(GROWTH_PASSES):
            if not need <= GROWTH_CUT_MAX:
                return None
            U = 1.05 * need
            probe = row_on(U, mu_w[ends] - mu_s, 1e-6)
            if not np.all(np.isfinite(probe.value)):
                return None
            lam[ends] = -probe.value
            need, live = cut_needed(lam[ends], mu_w[ends])
            if not np.all(live) or 0.8 * U <= need <= U:
                break
        for _ in range(GROWTH_PASSES):
            if not need <= GROWTH_CUT_MAX:
                return None
            U = 1.05 * need
            row = row_on(U, mu_w - mu_s, rtol)
            lam = np.where(np.isfinite(row.value), -row.value, lam)
            need, live = cut_needed(lam, mu_w)
            if need <= U:
                good = live & np.isfinite(row.value)
                if not np.any(good):
                    return None
                return np.where(good, lam, np.nan), np.where(good, row.error, np.nan), row.unknowns
        return None

    def _law_growth_rates(self, mu_w: np.ndarray, size: float, material: Material, walls: Walls, rtol: float
                          ) -> tuple[np.ndarray, np.ndarray, int] | None:
        """A phase-grid row with a law not affine in mu (Jop): sigma = -lambda of
        -(p g')' - w S(mu_w f) g = sigma w g in u at each mu_w, on one mesh for the row
        (graded into the law's wall layer of the row's largest mu_w), continued along
        mu_w (numerics.pencil.law_row) at the threshold route's degrees.  The cut is
        where the WKB exponent of sqrt(w (lambda - S)/p) of every point's own lambda
        reaches CUT_DECAY (moved out until it fits them all).  NaN marks a point left
        to the generic solver: its estimate missed ``rtol``, mu_w is within LAW_TOP of
        mu_max, or its mode is too weakly bound to cut (lambda - S(0) below
        GROWTH_BINDING_MIN |S(0)|, S(0) the source far from the wall)."""
        law, mu_s = material.law, material.mu_s
        top = law.mu_max - mu_s
        e = mu_w - mu_s
        s_far = float(law_source(material, np.zeros(1), np.ones(1), 0.0)[0][0])  # S at mu = 0
        live = (mu_w > 0) & (e < (1.0 - LAW_TOP) * top) & (s_far < 0)
        if not np.any(live):
            return None
        idx = np.nonzero(live)[0]
        ex = e[idx]

        def cuts(lam: np.ndarray, x: np.ndarray) -> np.ndarray:
            # 513 points: the cut within ~0.3 % of the converged one (measured), inside the 1.05 margin
            return self._law_cuts(size, material, lam, x)

        bound = GROWTH_BINDING_MIN * abs(s_far)
        # lambda guessed below its value (the turning point, and so the cut, lies further out)
        linear = self.asymptotic(size, material, walls)
        S_wall = law_source(material, np.ones_like(ex), np.zeros_like(ex), ex)[0]  # type: ignore[arg-type]
        lam = np.maximum(S_wall - 2.0 * (1.0 + material.A / size) * linear, s_far + 2.0 * bound)
        graded_for = 0.5 * self._law_layer(size, material, float(np.max(ex)))
        need = float(np.max(cuts(lam, ex)))
        for _ in range(GROWTH_PASSES):
            if not need <= GROWTH_CUT_MAX:
                return None
            U = 1.05 * need
            edges = self._cut_edges(size, material, U)
            mesh = Mesh(graded_into(edges, graded_for), LAW_ORDERS[0])
            row = law_row(self._law_forms(size, material, walls), mesh, LAW_ORDERS[1], ex,
                          truncation=math.exp(-2 * CUT_DECAY))
            good = np.isfinite(row.value) & (-row.value - s_far > bound)
            lam = np.where(good, -row.value, lam)
            need = float(np.max(cuts(lam[good], ex[good]))) if np.any(good) else math.inf
            if need <= U:
                ok = good & (row.error <= rtol * np.maximum(np.abs(row.value), row.scale))
                if not np.any(ok):
                    return None
                lam_out, err_out = np.full(mu_w.size, np.nan), np.full(mu_w.size, np.nan)
                lam_out[idx[ok]], err_out[idx[ok]] = -row.value[ok], row.error[ok]
                return lam_out, err_out, row.unknowns
        return None

    def _law_forms(self, size: float, material: Material, walls: Walls):
        """:func:`~.base.law_forms` of the growth-rate pencil in u."""

        def parts(mesh: Mesh) -> tuple:
            u = mesh.element_nodes()
            return (self.coefficients(u, size, material)[0], self.growth_weight(u, size, material), *self.field_u(u))

        return law_forms(material, parts, NATURAL if walls.bc == "neumann" else DIRICHLET, DIRICHLET)

    def _law_cuts(self, size: float, material: Material, lam: np.ndarray, e: np.ndarray, points: int = 513
                  ) -> np.ndarray:
        """u where the WKB exponent of sqrt(w (lambda - S(mu_w f))/p) from the turning
        point reaches CUT_DECAY, for every (lambda, e) given (lambda = 0: the marginal
        mode), by the trapezoid rule from 1.5 x the linear law's cut at the largest e."""
        return wkb_cuts(lambda u: self._law_decay(u[None, :], size, material, lam[:, None], e[:, None]), CUT_DECAY,
                        1.5 * self.cut(size, material, float(np.max(e))), points)

    def _law_decay(self, u: np.ndarray, size, material: Material, lam, e) -> np.ndarray:
        """The WKB decay rate sqrt(w (lambda - S(mu_w f))/p) (0 before the turning
        point) at u, for (size, lambda, e) broadcast against u (one row per problem)."""
        f, c = self.field_u(u)
        w = self.growth_weight(u, size, material)
        p = np.broadcast_to(np.asarray(self.coefficients(u, size, material)[0], float), np.shape(w))
        S = law_source(material, f, c, e)[0]
        return np.sqrt(np.maximum(w * (lam - S) / p, 0.0))

    def _law_layer(self, size: float, material: Material, e: float) -> float:
        """The width in u of the law's wall layer at excess e: where mu_max - mu doubles
        (the Jop source's pole lies just beyond the wall as mu_w -> mu_max)."""
        top = material.law.mu_max - material.mu_s
        if not math.isfinite(top):
            return math.inf
        return (top - e) / ((material.mu_s + e) * _wall_slope(self))

    def spectral_law(self, size: float, material: Material, walls: Walls, rtol: float,
                     start: float | None = None) -> Solve:
        """Any law (the Jop law: S not affine in mu): the threshold is the excess e at
        which the growth-rate pencil in u, -(p g')' - w S(mu_w f) g = sigma w g, has
        sigma = 0.  Newton's method on the coarse degree (d sigma/d e by
        Hellmann-Feynman, -int w S'(mu) f g^2 / int w g^2), bracketed; then a Newton
        step on the fine degree (numerics.pencil.marginal_root).  The cut is where the
        WKB exponent of sqrt(-w S / p) reaches CUT_DECAY (trapezoid rule).  Error:
        SAFETY * (the difference of the two degrees' roots + the fine step's remainder
        + the cut + rounding, over the slope).  The mesh is graded into the law's wall
        layer (where mu_max - mu doubles; the Jop source's pole lies just beyond the
        wall as the threshold nears mu_max).  A threshold within LAW_TOP of mu_max, or none below
        it, is left to the generic solver (ConvergenceError)."""
        law = material.law
        mu_s = material.mu_s
        top = law.mu_max - mu_s  # the largest excess (mu_2 - mu_s)

        make = self._law_forms(size, material, walls)

        def cut(e: float) -> float:
            return float(self._law_cuts_rows(np.array([size]), material, np.array([e]))[0])

        def layer(e: float) -> float:
            return self._law_layer(size, material, e)

        if start is not None and 0.0 < start < top:
            e = start
            made_for = e + min(CUT_AHEAD * e, 0.1 * (top - e))
        else:
            e = law_guess(self, size, material, walls)
            made_for = e
        U = 1.05 * cut(made_for)
        root = None
        try:
            for _ in range(6):  # the cut and the wall grading for the root found
                edges = self._cut_edges(size, material, U)
                graded_for = layer(e)
                mesh = Mesh(graded_into(edges, 0.5 * graded_for), LAW_ORDERS[0])
                e, root = coarse_root(make, mesh, e, top, LAW_TOP, root, continued=start is not None and root is None,
                                      var=law)
                # the cut grows with e, so the one made for more holds; the layer thins,
                # but up to made_for it stays at least 0.9 of the one graded for (CUT_AHEAD)
                if e <= made_for:
                    break
                made_for = e
                need = 1.05 * cut(e)
                if need <= U and layer(e) >= 0.5 * graded_for:
                    break
                U = max(need, U)
            else:
                raise ConvergenceError("the domain cut did not settle")
            r = marginal_root(make, mesh, LAW_ORDERS[1], e, root, top, truncation=math.exp(-2 * CUT_DECAY))
        except ConvergenceError as exc:
            raise ConvergenceError(f"{self.name} at {self.size_symbol}/d={size:g}: {exc}; left to the generic "
                                   "solver") from None
        return Solve(r.value, r.error, "spectral", r.unknowns)

    def _law_cuts_rows(self, sizes: np.ndarray, material: Material, e: np.ndarray, points: int = 513
                       ) -> np.ndarray:
        """:meth:`_law_cuts` of the marginal mode (lambda = 0) for many (size, e) at
        once, each row on its own scale: the trapezoid rule in s = u / h, h 1.5 x the
        linear law's cut at that e; ``spectral_law``'s cut is the one row of its size.
        On 513 points (2049 cost 11x as much for 49 rows, and 70 us of a 0.57 ms
        threshold): the cut is the first point past the target, so a coarser rule
        gives a longer one, never a shorter (measured: at most 0.22 % longer than on
        2049, glass beads, sizes 1..1e5)."""
        h = 1.5 * np.asarray(self.cut_from(sizes, material, material.mu_s, material.mu_s + e), float)

        def kappa(x):
            return h[:, None] * self._law_decay(h[:, None] * x[None, :], sizes[:, None], material, 0.0, e[:, None])

        return h * wkb_cuts(kappa, CUT_DECAY, 1.0, points)

    def spectral_law_started(self, sizes: np.ndarray, starts: np.ndarray, material: Material, walls: Walls,
                             spread: float = 0.0) -> list[Solve | None]:
        """``spectral_law`` at many sizes from starts near their roots (Route.refine:
        an interpolant of a locus's solved nodes): each size cut and graded for its
        start as there, the sizes whose meshes share a structure solved at once
        (numerics.lawroots.law_roots: the same Newton steps, tests and estimate); a
        size it leaves, or whose root is beyond what its cut was made for, is solved
        by ``spectral_law`` from its start.  None where that fails."""
        sizes, starts = np.asarray(sizes, float), np.asarray(starts, float)
        top = material.law.mu_max - material.mu_s
        live = np.nonzero((starts > 0) & (starts < top))[0]
        e0 = starts[live]
        made_for = e0 + np.minimum(max(CUT_AHEAD, spread) * e0, 0.1 * (top - e0))
        U = 1.05 * self._law_cuts_rows(sizes[live], material, made_for) if live.size else e0
        edges = [graded_into(self._cut_edges(float(sizes[j]), material, float(u)),
                             0.5 * self._law_layer(float(sizes[j]), material, float(e)))
                 for j, u, e in zip(live.tolist(), U.tolist(), e0.tolist(), strict=True)]

        def parts(sz):
            return lambda x: (self.coefficients(x, sz, material)[0], self.growth_weight(x, sz, material),
                              *self.field_u(x))

        return stacked_roots(sizes, starts, live, edges, material, parts, NATURAL if walls.bc == "neumann" else
                             DIRICHLET, DIRICHLET, lambda rows, root: root <= made_for[rows],
                             lambda s, start: self.spectral_law(s, material, walls, 0.0, start=start),
                             truncation=math.exp(-2 * CUT_DECAY))

    def spectral_many(self, sizes: np.ndarray, material: Material, walls: Walls) -> list[Solve | None]:
        """``spectral`` at many sizes at once: each size on the mesh and at the degrees
        ``spectral`` would use there (cut for a guessed excess), the meshes of one
        structure stacked (sem.FormStack) and the lowest eigenpair continued from size
        to size in log-log (numerics.pencil.stack_row): the thin-layer sizes (graded
        meshes) upwards, then the others (uniform meshes) downwards from the smallest
        of those, its vector carried to their nodes (pencil.start_from).  Each size
        keeps its own estimate, and its own cut is checked for the excess found (cut
        again for 1.05 times it, up to MANY_PASSES); None marks a size left to
        ``spectral``."""
        sizes = np.asarray(sizes, float)
        out: list[Solve | None] = [None] * sizes.size
        if sizes.size < MANY_MIN:
            return out
        left = NATURAL if walls.bc == "neumann" else DIRICHLET
        order = np.argsort(sizes)
        s = sizes[order]
        todo = np.arange(s.size)
        guess = (1.3 + 2.0 * material.A / s) * self.asymptotic(s, material, walls)  # type: ignore[arg-type]
        for _ in range(MANY_PASSES):
            U = self.cut_from(s[todo], material, material.mu_s, material.mu_s + guess)
            again: list[int] = []
            before: tuple[FormStack, RowValues, np.ndarray] | None = None
            (thin, graded), (wide, uniform) = _edges(self.airy_length(s[todo], material), U)  # type: ignore[arg-type]
            # the thin-layer sizes ascending, then the rest descending from the smallest of those
            for rows, edges in ((thin, graded), (wide[::-1], uniform[::-1])):
                if rows.size == 0:
                    continue
                st = s[todo[rows]]
                p, q, r = self.coefficients(element_nodes(edges, ORDERS[1]), st[:, None, None], material)
                stack = FormStack(edges, ORDERS[1], p, q, r, left, DIRICHLET)
                try:
                    row = stack_row(stack, st, ORDERS[0], self.power, truncation=math.exp(-2 * CUT_DECAY),
                                    first_upper=float(guess[rows[0]]),
                                    start=start_from(*before, stack) if before is not None else None)
                except ConvergenceError:
                    continue
                before = (stack, row, st)
                e, err = row.value, row.error
                ok = np.isfinite(e) & (e > 0)
                cut = np.full(st.size, np.inf)
                cut[ok] = self.cut_from(st[ok], material, material.mu_s, material.mu_s + e[ok])
                for k in np.nonzero(ok & (cut <= U[rows]))[0]:
                    out[int(order[todo[rows[k]]])] = Solve(float(e[k]), float(err[k]), "spectral", row.unknowns)
                # cut for a smaller excess than found: again, cut for 1.05 times it (as ``spectral``)
                retry = ok & ~(cut <= U[rows])
                again += rows[retry].tolist()
                guess[rows[retry]] = 1.05 * e[retry]
            if len(again) < MANY_MIN:
                break
            keep = np.array(sorted(again))
            todo, guess = todo[keep], guess[keep]
        return out

    def mpmath(self, size: float, material: Material, walls: Walls, rtol: float, dps: int = _MP_DIGITS) -> Solve:
        """The thesis' closed form in mpmath at ``dps`` digits, rooted next to the spectral root."""
        if size / material.A > MPMATH_MAX:
            raise ConvergenceError(f"the mpmath closed form of {self.name} is limited to {self.size_symbol}/A <= "
                                   f"{MPMATH_MAX:g} (beyond, its series do not converge at {dps} digits)")
        try:
            start = self.spectral(size, material, walls, 1e-6)
            e0, err0 = start.excess, start.error
        except ConvergenceError:
            e0 = self.asymptotic(size, material, walls)
            err0 = 0.5 * e0
        e, width = mp_root(lambda: self.charfun(size, material, walls), e0, max(err0, 1e-9 * e0), dps)
        return Solve(e, em.estimate(width, em.rounding_mpmath(e, dps)), "mpmath", dps)

    def routes(self, material: Material, walls: Walls) -> tuple[Route, ...]:
        if walls.outer is not None:
            return (eigen_route(self),)
        if not material.law.affine:
            return (law_route(self, self.spectral_law, self.spectral_law_started),
                    eigen_route(self))
        return (Route("spectral", self.spectral, self.spectral_many, interpolate=True, node_start=self.node_start),
                Route("mpmath", self.mpmath), eigen_route(self))

    def methods(self) -> tuple[str, ...]:
        return ("spectral", "mpmath", "eigen")
