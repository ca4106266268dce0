r"""Annular shear: inner wall of radius R, mu(r) = mu_w (R/r)^2 for r >= R.

Neumann (default) or Dirichlet at the inner wall; decay as r -> infinity, or
the same condition at an outer wall R_o (``outer_radius``, the finite DEM cell;
generic solver).  With :math:`\tilde r = \sqrt{\mu_s}\, r/(A d)` and
:math:`\alpha = \sqrt{\mu_w} R/(A d)` the decaying solution is
:math:`K_{i\alpha}(\tilde r)` and the threshold is the smallest root of (thesis eq. 3.16)

.. math:: K'_{i\alpha}\!\left(\sqrt{\mu_s} R/(A d)\right) = 0 \quad\text{(Neumann)},\qquad
          K_{i\alpha}\!\left(\sqrt{\mu_s} R/(A d)\right) = 0 \quad\text{(Dirichlet)}.

scipy has no K of imaginary order, so ``spectral`` solves the same ODE: in
u = log(r/R), P = R/(A d), :math:`-g'' + \mu_s P^2 (e^{2u} - 1) g = e P^2 g`,
e = mu_w - mu_s (see ``semi_infinite``).  The WKB decay exponent beyond the
turning point is P (w - sqrt(mu_w) atan(w/sqrt(mu_w))), w = sqrt(mu_s e^{2u} - mu_w).
``mpmath`` evaluates eq. 3.16 (K' = -(K_{v-1} + K_{v+1})/2).
"""

from __future__ import annotations

import math

import numpy as np

from ..materials import Material
from ..numerics.ops import NUMPY, ops_for
from .base import Outer, Walls, infinite
from .semi_infinite import CUT_DECAY, SemiInfinite


class Annular(SemiInfinite):
    name = "annular"
    title = "annular shear"
    figure_36 = True
    size_symbol = "R"
    size_label = "inner radius R/d"
    field_text = "mu_wall (R/r)^2 for r >= R (cylindrical; the generic problem in t = r - R)"
    bcs = ("neumann", "dirichlet")
    default_bc = "neumann"
    outer = Outer("outer_radius", "outer radius R_o/d", radius=True)
    geometry = "cylindrical"

    # the generic problem is posed in t = r - R, the distance from the inner wall
    def shape(self, x, size):
        return (size / (size + np.asarray(x, float))) ** 2

    def deficit(self, x, size):
        t = np.asarray(x, float)
        return t * (2.0 * size + t) / (size + t) ** 2

    def domain(self, size: float, walls: Walls) -> tuple[float, float]:
        return (0.0, infinite(walls) - size)

    def origin(self, size: float) -> float:
        return float(size)

    def ends(self, walls: Walls) -> tuple[str, str]:
        return (walls.bc, "decay" if walls.outer is None else walls.bc)

    def singular_point(self, size: float) -> float | None:
        return -float(size)

    def asymptotic(self, size: float, material: Material, walls: Walls) -> float:
        """z1 (2 mu_s)^{2/3} (R/(A d))^{-2/3}, z1 = |a'_1| (Neumann) or |a_1| (Dirichlet)."""
        return self.airy_zero(walls) * (2.0 * material.mu_s) ** (2.0 / 3.0) * (size / material.A) ** (-2.0 / 3.0)

    def coefficients(self, u, size, material):
        P2 = (size / material.A) ** 2
        return 1.0, material.mu_s * P2 * np.expm1(2.0 * u), P2

    def airy_length(self, size, material):
        return (2.0 * material.mu_s * (size / material.A) ** 2) ** (-1.0 / 3.0)

    def cut_from(self, size, material, a, mu_w):
        """The decay exponent beyond the turning point is P (w - sqrt(mu_w) atan(w/sqrt(mu_w))),
        w = sqrt(a e^{2u} - mu_w): w from Newton's method (from above: the function is
        convex and increasing, so every iterate is at or beyond the root), then u."""
        xp = ops_for(size, a, mu_w)
        if xp is NUMPY:
            mu_w, a = np.asarray(mu_w, float), np.asarray(a, float)
        P = size / material.A
        sq = xp.sqrt(mu_w)
        target = CUT_DECAY / P
        w = target + 0.5 * math.pi * sq  # phi(w) >= w - sq pi/2: above the root
        for _ in range(60):
            phi = w - sq * xp.atan(w / sq) - target
            step = phi * (w * w + mu_w) / (w * w)
            w = w - step
            if xp.all(xp.abs(step) <= 1e-12 * w):
                break
        return xp.maximum(0.5 * xp.log((w * w + mu_w) / a), 0.0)

    def field_u(self, u):
        return np.exp(-2.0 * u), -np.expm1(-2.0 * u)

    def growth_weight(self, u, size, material):
        return (size / material.A) ** 2 * np.exp(2.0 * u)

    def charfun(self, size, material, walls):
        """Eq. (3.16): -2 K'_{i alpha}(x) = K_{i alpha - 1}(x) + K_{i alpha + 1}(x) (Neumann) or K_{i alpha}(x)."""
        import mpmath as mp

        P = mp.mpf(size) / mp.mpf(material.A)
        mu_s = mp.mpf(material.mu_s)
        x = mp.sqrt(mu_s) * P
        neu = walls.bc == "neumann"

        def F(e):
            nu = 1j * mp.sqrt(mu_s + e) * P
            if neu:
                return mp.re(mp.besselk(nu - 1, x) + mp.besselk(nu + 1, x))
            return mp.re(mp.besselk(nu, x))

        return F


    distance_text = "from the inner wall, r - R"
    reference_text = "the inner wall's speed"
    creeps = True
    speed_text = "v = int mu g / r dr = (v_wall/R) sqrt(m/P_wall) (the inner wall rotates)"
    extra_keys = ()

    def local_speed(self, mu_wall, law):
        """Linear law: g = (mu - mu_s)/(b mu), mu = mu_w (R/r)^2, out to mu = mu_s:
        v = int (mu - mu_s)/(b r) dr = ((mu_w - mu_s) - mu_s ln(mu_w/mu_s)) / (2b)."""
        if not law.affine:
            return None
        m = np.maximum(mu_wall, law.mu_s)
        return ((m - law.mu_s) - law.mu_s * np.log(m / law.mu_s)) / (2.0 * law.b)

    def speed_kernel(self, size):
        return lambda t: 1.0 / (size + np.asarray(t, float))

    def velocity(self, state, size):
        """v_theta(r) = r int_r^Ro mu g / r' dr' (at rest at the outer wall or far out)."""
        r = size + state.x
        w = state.cumulative(state.shear_rate / r, from_right=True)
        v = r * w
        return state.x, v, float(v[0, 0])


CONFIGURATION = Annular()
