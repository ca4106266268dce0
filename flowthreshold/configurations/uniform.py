r"""A uniform stress ratio on a layer 0 <= z <= H: the closed form shared by the
incline and planar shear (not itself a registered configuration).

With mu = mu_wall everywhere the linearised fluidity equation is
:math:`A^2 g'' + S(\mu_w) g = 0`, whose ground state is a cosine or sine with
wavenumber k: k H = pi/2 with one Dirichlet end (g = cos(pi z / 2H)), pi with
two (g = sin(pi z / H)), and 0 with none (no size effect: the threshold is mu_s).
The threshold is S(mu_w) = (k A / H)^2, i.e. the excess
e = S^-1((k A/H)^2), computed by the law without cancellation (linear law:
e = E; Jop law: e = E dmu / (dmu + E)).  An explicit formula: about a
microsecond, error 4 ulp (errormodel.rounding_formula) times SAFETY.
"""

from __future__ import annotations

import math

import numpy as np

from ..materials import Material
from ..numerics import errormodel as em
from .base import Configuration, Route, Solve, Walls, eigen_route


class UniformLayer(Configuration):
    """mu = mu_wall on 0 <= z <= H with a condition at each end (see the module docstring)."""

    geometry = "cartesian"
    power = -2.0

    def dirichlet_ends(self, walls: Walls) -> int:
        raise NotImplementedError

    def shape(self, x, size):
        return np.ones_like(np.asarray(x, float))

    def deficit(self, x, size):
        return np.zeros_like(np.asarray(x, float))

    def domain(self, size: float, walls: Walls) -> tuple[float, float]:
        return (0.0, float(size))

    def wavenumber(self, walls: Walls) -> float:
        """k H of the ground state: 0, pi/2 or pi for 0, 1, 2 Dirichlet ends."""
        return 0.5 * math.pi * self.dirichlet_ends(walls)

    def no_size_effect(self, walls: Walls) -> bool:
        return self.dirichlet_ends(walls) == 0

    def asymptotic(self, size: float, material: Material, walls: Walls) -> float:
        return material.law.excess_for_source((self.wavenumber(walls) * material.A / size) ** 2)

    def closed(self, size: float, material: Material, walls: Walls, rtol: float) -> Solve:
        e = self.asymptotic(size, material, walls)
        return Solve(e, em.estimate(0.0, em.rounding_formula(e)), "closed", None)

    def closed_many(self, sizes: np.ndarray, material: Material, walls: Walls) -> list:
        k = self.wavenumber(walls)
        E = (k * material.A / np.asarray(sizes, float)) ** 2
        e = np.atleast_1d(np.asarray(material.law.excess_for_source(E), float))  # elementwise, as one size
        err = em.SAFETY * em.FORMULA_ULPS * em.EPS * e
        return [Solve(float(a), float(b), "closed", None) for a, b in zip(e, err, strict=True)]

    def growth_rates(self, mu_walls: np.ndarray, size: float, material: Material, walls: Walls, rtol: float
                     ) -> tuple[np.ndarray, np.ndarray, int]:
        """lambda = S(mu_w) - (k A / H)^2 exactly (the cosine or sine ground state),
        with the error model's rounding estimate of the formula."""
        S = np.asarray(material.law.source_excess(np.asarray(mu_walls, float) - material.mu_s), float)
        E = (self.wavenumber(walls) * material.A / size) ** 2
        lam = S - E
        return lam, em.SAFETY * em.FORMULA_ULPS * em.EPS * (np.abs(S) + E), 0

    def critical_size(self, excess: float, material: Material, walls: Walls) -> float:
        """H/d at which ``excess`` is the threshold (the closed form inverted)."""
        E = float(material.law.source_excess(excess))
        return self.wavenumber(walls) * material.A / math.sqrt(E)

    def routes(self, material: Material, walls: Walls) -> tuple[Route, ...]:
        return (Route("closed", self.closed, self.closed_many), eigen_route(self))

    def methods(self) -> tuple[str, ...]:
        return ("closed", "eigen")
