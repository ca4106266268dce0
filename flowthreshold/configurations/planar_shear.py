r"""Planar shear without gravity: a layer of thickness H between two rough walls,
one of them moving; mu = mu_wall uniform (thesis section 3.2.2, the
calibration configuration of the local law).

The same condition holds at both walls.  Neumann (g' = 0, the thesis' default)
gives the ground state g = const: no size effect, the threshold is mu_s at
every H.  Dirichlet (g = 0) gives g = sin(pi z/H) and

.. math:: \mu_w - \mu_s = \left(\frac{\pi A d}{H}\right)^2 \quad\text{(linear law)},

(Jop law: the same source, S(mu_w) = (pi A/H)^2).  Routes: ``closed``, ``eigen``.
"""

from __future__ import annotations

import numpy as np

from .base import Walls
from .uniform import UniformLayer


class PlanarShear(UniformLayer):
    name = "planar-shear"
    title = "planar shear"
    size_symbol = "H"
    size_label = "layer thickness H/d"
    field_text = "mu_wall on 0 <= z <= H between two walls"
    bcs = ("neumann", "dirichlet")
    default_bc = "neumann"

    def ends(self, walls: Walls) -> tuple[str, str]:
        return (walls.bc, walls.bc)

    def dirichlet_ends(self, walls: Walls) -> int:
        return 2 * (walls.bc == "dirichlet")


    speed_text = "v = (1/H) int_0^H mu g dz, the moving wall's speed over H (z from the moving wall)"

    def local_speed(self, mu_wall, law):
        """g = S/(b mu) uniform, v = mu g = S(mu_wall)/b (exact at every H with Neumann walls)."""
        return np.where(mu_wall > law.mu_s, law.source(mu_wall) / law.b, 0.0)

    def speed_kernel(self, size):
        return lambda z: np.full_like(np.asarray(z, float), 1.0 / size)

    def velocity(self, state, size):
        u = state.cumulative(state.shear_rate, from_right=True)  # the wall at z = H is at rest
        return state.x, u, float(u[0, 0])


CONFIGURATION = PlanarShear()
