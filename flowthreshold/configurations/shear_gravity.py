r"""Planar shear with gravity: moving wall at z = 0, mu(z) = mu_w/(1 + z/l) for
z >= 0, l = P_wall/(phi rho_s G) the loading length; unbounded below, or the
same wall condition at a bottom wall at ``depth`` (the finite DEM cell; generic solver).

With :math:`\tilde z = 2\sqrt{\mu_s}(z + l)/(A d)`, :math:`\alpha = \mu_w l/(2\sqrt{\mu_s} A d)`
and :math:`z_0 = 2\sqrt{\mu_s} l/(A d)` the decaying solution is Whittaker's
:math:`W_{\alpha,1/2}(\tilde z)` and the threshold is the smallest root of (thesis eq. 3.12)

.. math:: (z_0/2 - \alpha) W_{\alpha,1/2}(z_0) - W_{\alpha+1,1/2}(z_0) = 0 \quad\text{(Neumann)},\qquad
          W_{\alpha,1/2}(z_0) = 0 \quad\text{(Dirichlet)}.

scipy's ``hyperu`` is NaN from l/d ~ 42, so ``spectral`` solves the ODE in
u = log(1 + z/l), L = l/(A d), in self-adjoint form
:math:`-(e^{-u} g')' + L^2 \mu_s (e^u - 1) g = e L^2 g` (see ``semi_infinite``).
The WKB decay exponent in Z = (z + l)/A is (b/sqrt a)(sinh t cosh t - t) with
Z = (b/a) cosh^2 t, a = mu_s, b = mu_w L.  ``mpmath`` evaluates eq. 3.12 with ``whitw``.
"""

from __future__ import annotations

import math

import numpy as np

from ..materials import Material
from ..numerics.ops import NUMPY, ops_for
from .base import Outer, Walls, infinite
from .semi_infinite import CUT_DECAY, SemiInfinite


class ShearGravity(SemiInfinite):
    name = "shear-gravity"
    title = "planar shear with gravity"
    figure_36 = True
    size_symbol = "l"
    size_label = "loading length l/d"
    field_text = "mu_wall/(1 + z/l) for z >= 0 (z from the moving wall)"
    bcs = ("neumann", "dirichlet")
    default_bc = "neumann"
    outer = Outer("depth", "layer depth/d", radius=False)
    node_start = ((3.0, 17), (5.0, 21), (7.0, 25), (math.inf, 33))
    """21 nodes up to a range of e^5: with the linear law they met 1e-12 on 36 of 36
    materials x windows of a factor 100 (A 0.1..3, mu_s 0.05..1, from 0.3..50 d);
    annular shear missed on 13 of 36 (from size/A <= ~3) and starts at 25."""

    def shape(self, x, size):
        return 1.0 / (1.0 + np.asarray(x, float) / size)

    def deficit(self, x, size):
        z = np.asarray(x, float) / size
        return z / (1.0 + z)

    def domain(self, size: float, walls: Walls) -> tuple[float, float]:
        return (0.0, infinite(walls))

    def ends(self, walls: Walls) -> tuple[str, str]:
        return (walls.bc, "decay" if walls.outer is None else walls.bc)

    def singular_point(self, size: float) -> float | None:
        return -float(size)

    def asymptotic(self, size: float, material: Material, walls: Walls) -> float:
        """z1 (mu_s A d/l)^{2/3}, z1 = |a'_1| (Neumann) or |a_1| (Dirichlet)."""
        return self.airy_zero(walls) * (material.mu_s * material.A / size) ** (2.0 / 3.0)

    def coefficients(self, u, size, material):
        L2 = (size / material.A) ** 2
        return np.exp(-u), material.mu_s * L2 * np.expm1(u), L2

    def airy_length(self, size, material):
        return (material.mu_s * (size / material.A) ** 2) ** (-1.0 / 3.0)

    def cut_from(self, size, material, a, mu_w):
        """The decay exponent beyond the turning point is (mu_w L/sqrt a)(sinh t cosh t - t)
        with cosh^2 t = a e^u/mu_w: t from Newton's method on the convex, increasing
        psi(t) = sinh t cosh t - t from above (psi >= 2t^3/3 and >= e^{2t}/4 - 1/4 - t
        give the start), then u."""
        xp = ops_for(size, a, mu_w)
        if xp is NUMPY:
            mu_w, a = np.asarray(mu_w, float), np.asarray(a, float)
        L = size / material.A
        K = CUT_DECAY * xp.sqrt(a) / (mu_w * L)
        t = xp.minimum(xp.cbrt(1.5 * K), 0.5 * xp.log(4.0 * K + 1.0) + 2.0)
        t = xp.where(0.5 * xp.sinh(2 * t) - t >= K, t, xp.cbrt(1.5 * K))
        for _ in range(100):
            step = (0.5 * xp.sinh(2 * t) - t - K) / (2.0 * xp.sinh(t) ** 2)
            t = t - step
            if xp.all(xp.abs(step) <= 1e-12 * t):
                break
        return xp.maximum(xp.log(mu_w * xp.cosh(t) ** 2 / a), 0.0)

    def field_u(self, u):
        return np.exp(-u), -np.expm1(-u)

    def growth_weight(self, u, size, material):
        return (size / material.A) ** 2 * np.exp(u)

    def charfun(self, size, material, walls):
        """Eq. (3.12) with mpmath's whitw."""
        import mpmath as mp

        L = mp.mpf(size) / mp.mpf(material.A)
        mu_s = mp.mpf(material.mu_s)
        z0 = 2 * mp.sqrt(mu_s) * L
        neu = walls.bc == "neumann"

        def F(e):
            k = (mu_s + e) * L / (2 * mp.sqrt(mu_s))
            if neu:
                return (z0 / 2 - k) * mp.whitw(k, 0.5, z0) - mp.whitw(k + 1, 0.5, z0)
            return mp.whitw(k, 0.5, z0)

        return F


    creeps = True
    speed_text = "v = (1/l) int mu g dz = (v_wall/l) sqrt(m/P_wall) (z from the moving wall)"

    def local_speed(self, mu_wall, law):
        """Linear law: g = sqrt(p) (mu - mu_s)/(b mu) with mu = mu_w/p, p = 1 + z/l, out
        to p = s^2 = mu_w/mu_s: v = (2 mu_s / 3b) (s - 1)^2 (2s + 1)."""
        if not law.affine:
            return None
        s = np.sqrt(np.maximum(mu_wall, law.mu_s) / law.mu_s)
        return 2.0 * law.mu_s / (3.0 * law.b) * (s - 1.0) ** 2 * (2.0 * s + 1.0)

    def pressure(self, size):
        return lambda z: 1.0 + np.asarray(z, float) / size

    def speed_kernel(self, size):
        return lambda z: np.full_like(np.asarray(z, float), 1.0 / size)

    def velocity(self, state, size):
        u = state.cumulative(state.shear_rate, from_right=True)  # at rest far from the wall (or at the far wall)
        return state.x, u, float(u[0, 0])


CONFIGURATION = ShearGravity()
