r"""Inclined plane: a layer of depth H on a rough base, mu = tan(theta) everywhere.

With z from the free surface, :math:`A^2 g'' + S(\tan\theta) g = 0` on
0 < z < H, g'(0) = 0 at the free surface and g(H) = 0 at the rough base
(thesis eq. 3.8):

.. math:: \tan\theta_{stop} - \mu_s = \left(\frac{\pi A d}{2 H}\right)^2
          \quad\text{(linear law)},\qquad
          \frac{H}{d} = \frac{\pi}{2} A \sqrt{\frac{\mu_2 - \tan\theta}{\Delta\mu\,(\tan\theta - \mu_s)}}
          \quad\text{(Jop law)}.

``surface=dirichlet`` doubles k to pi; ``bc=neumann`` at the base leaves no size
effect.  Routes: ``closed`` (exact, about a microsecond), ``eigen``.
"""

from __future__ import annotations

import math

import numpy as np

from .base import Walls
from .uniform import UniformLayer


class Incline(UniformLayer):
    name = "incline"
    title = "inclined plane"
    figure_36 = True
    size_symbol = "H"
    size_label = "layer depth H/d"
    wall_symbol = "tan(theta)"
    field_text = "tan(theta) on 0 <= z <= H (z from the free surface)"
    bcs = ("dirichlet", "neumann")
    default_bc = "dirichlet"
    surfaces = ("neumann", "dirichlet")
    angle = True

    def ends(self, walls: Walls) -> tuple[str, str]:
        return (walls.surface or "neumann", walls.bc)

    def dirichlet_ends(self, walls: Walls) -> int:
        return (walls.bc == "dirichlet") + (walls.surface == "dirichlet")


    free_surface = True
    extra_keys = ("surface_speed", "mean_speed", "froude")
    distance_text = "from the free surface"
    reference_text = "the surface speed"
    speed_text = ("u(0) = int_0^H mu g dz, the surface speed (z from the free surface; "
                  "pressure p = z, velocities in sqrt(phi G d cos theta))")

    def pressure(self, size):
        return lambda z: np.asarray(z, float)

    def speed_kernel(self, size):
        return lambda z: np.ones_like(np.asarray(z, float))

    def velocity(self, state, size):
        u = state.cumulative(state.shear_rate, from_right=True)  # at rest on the base z = H
        return state.x, u, float(u[0, 0])

    def extras(self, state, size):
        """The surface speed u(0) (the speed v itself), the mean speed
        ubar = (1/H) int_0^H u dz = (1/H) int_0^H z mu g dz, and the Froude number
        ubar / sqrt(H) (= ubar_phys / sqrt(phi G H cos theta))."""
        mean = state.integral(state.x * state.shear_rate) / size
        return {"surface_speed": state.speed, "mean_speed": mean, "froude": mean / math.sqrt(size)}


CONFIGURATION = Incline()
