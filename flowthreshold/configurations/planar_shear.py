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


CONFIGURATION = PlanarShear()
