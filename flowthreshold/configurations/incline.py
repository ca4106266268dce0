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


CONFIGURATION = Incline()
