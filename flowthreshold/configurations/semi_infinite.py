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
elements graded from the Airy length at the wall, at two polynomial degrees
(errormodel: the finer value, SAFETY * (difference + rounding)).
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ConvergenceError
from ..materials import Material
from ..numerics import errormodel as em
from ..numerics.pencil import two_orders
from ..numerics.sem import DIRICHLET, NATURAL, Form, Mesh
from ..numerics.special import AIRY_AI_ZERO1, AIRY_AIP_ZERO1, mp_root
from .base import Configuration, Outer, Route, Solve, Walls, eigen_route

CUT_DECAY = 40.0
ELEMENTS = 3
ORDERS = (20, 28)
_MP_DIGITS = 30
MPMATH_MAX = 1e4
"""size/A beyond which the mpmath closed forms are not tried: their series stop
converging at 30 digits near there (measured: shear-gravity at 1e4 took 68 s,
both fail from 1e4 to 3e4) -- the route says so at once instead."""


class SemiInfinite(Configuration):
    """Base of annular and shear-gravity (see the module docstring)."""

    outer: Outer | None = None

    # a subclass gives the pencil in u, its decay exponent and scales, and its closed form
    def coefficients(self, u: np.ndarray, size: float, material: Material):
        """(p, q, r) of the pencil at u."""
        raise NotImplementedError

    def decay(self, U: float, size: float, material: Material, e: float) -> float:
        """The WKB decay exponent from the turning point out to u = U."""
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
        """u where the decay exponent for excess ``e`` reaches CUT_DECAY."""
        from ..numerics.roots import solve_increasing

        def decay(U: float) -> float:
            try:
                return self.decay(U, size, material, e)
            except OverflowError:  # far beyond any cut
                return math.inf

        return solve_increasing(decay, CUT_DECAY, start=min(max(self.airy_length(size, material), 1e-3), 1.0))

    def edges(self, size: float, material: Material, U: float) -> np.ndarray:
        """Elements graded geometrically from the Airy length when the wall layer
        is thin (large sizes); uniform when the mode fills the cut domain (small
        sizes, where the potential grows like e^{2u} towards the cut)."""
        d = self.airy_length(size, material)
        if d < U / (ELEMENTS + 1):
            return np.concatenate([[0.0], np.exp(np.linspace(math.log(d), math.log(U), ELEMENTS))])
        return np.linspace(0.0, U, 2 * ELEMENTS + 1)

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
        if walls.outer is not None or not material.law.affine:
            return (eigen_route(self),)
        return (Route("spectral", self.spectral, interpolate=True), Route("mpmath", self.mpmath), eigen_route(self))

    def methods(self) -> tuple[str, ...]:
        return ("spectral", "mpmath", "eigen")
