r"""Annular shear: inner wall of radius R, mu(r) = mu_w (R/r)^2 for r >= R.

Neumann (default) or Dirichlet at the inner wall, decay as r -> infinity.  With
:math:`\tilde r = \sqrt{\mu_s}\, r / (A d)` and :math:`\alpha = \sqrt{\mu_w} R/(A d)`
the decaying solution is :math:`K_{i\alpha}(\tilde r)` and the threshold is the
smallest root of (thesis eq. 3.16)

.. math:: K'_{i\alpha}\!\left(\sqrt{\mu_s} R / (A d)\right) = 0 \quad\text{(Neumann)},
          \qquad K_{i\alpha}\!\left(\sqrt{\mu_s} R / (A d)\right) = 0 \quad\text{(Dirichlet)}.

scipy has no Bessel K of imaginary order, so the double-precision route
(``spectral``, the default) solves the same ODE: in u = log(r/R), P = R/(A d),
it reads :math:`-g_{uu} + \mu_s P^2 (e^{2u} - 1) g = e P^2 g` with e = mu_w - mu_s
the eigenvalue, a Schroedinger problem whose smallest eigenvalue is the ground
state (no node) by Sturm-Liouville theory.  The r^-2 singularity at r = 0 moves
to u = -infinity, so Chebyshev collocation converges geometrically for every R;
the domain is cut where the WKB decay exponent reaches 22.  Error estimate:
twice the difference of two resolutions, floored at eps n^2 (round-off).  About
1 ms a threshold.  ``mpmath`` evaluates eq. 3.16 itself (K' = -(K_{v-1}+K_{v+1})/2).
"""

from __future__ import annotations

import math

from ._base import Configuration
from ._semi_infinite import PencilSpec, routes
from .materials import Material
from .special import DECAY_EXPONENT, airy_zero, annular_cut, annular_decay


def pencil(size: float, material: Material, bc: str) -> PencilSpec:
    """-g'' + mu_s P^2 (e^{2u} - 1) g = e P^2 g on u = log(r/R) in [0, U], P = R/(A d)."""
    import numpy as np

    P = size / material.A
    mu_s = material.mu_s
    P2 = P * P
    return PencilSpec(
        guess=1.5 * asymptotic(size, material, bc),
        cut=lambda e: annular_cut(P, mu_s, mu_s + e, DECAY_EXPONENT),
        decay=lambda U, e: annular_decay(P, mu_s, mu_s + e, U),
        potential=lambda u: (mu_s * P2 * np.expm1(2.0 * u), P2 + 0.0 * u),
        wall=(0.0, 1.0) if bc == "neumann" else (1.0, 0.0),
        floor_factor=1.0 if size / material.A >= 1 else 8.0,
    )


def charfun(size: float, material: Material, bc: str):
    """Eq. (3.16) as an mpmath function of the excess e, at the current precision:
    -2 K'_{i alpha}(x) = K_{i alpha - 1}(x) + K_{i alpha + 1}(x) (Neumann) or K_{i alpha}(x)."""
    import mpmath as mp

    P = mp.mpf(size) / mp.mpf(material.A)
    mu_s = mp.mpf(material.mu_s)
    x = mp.sqrt(mu_s) * P

    def F(e):
        nu = 1j * mp.sqrt(mu_s + e) * P
        if bc == "neumann":
            return mp.re(mp.besselk(nu - 1, x) + mp.besselk(nu + 1, x))
        return mp.re(mp.besselk(nu, x))

    return F


spectral, locus_many, mp_closed, solve = routes("annular", pencil, charfun)


def asymptotic(size: float, material: Material, bc: str, surface=None) -> float:
    """Leading large-R excess: z1 (2 mu_s)^{2/3} (R/(A d))^{-2/3}, z1 = |a'_1| or |a_1|."""
    return airy_zero(bc) * (2.0 * material.mu_s) ** (2.0 / 3.0) * (size / material.A) ** (-2.0 / 3.0)


def field(r, mu_wall, size):
    """mu(r) = mu_w (R/r)^2."""
    import numpy as np

    r = np.asarray(r, float)
    return mu_wall * (size / r) ** 2


CONFIG = Configuration(
    name="annular",
    size_symbol="R",
    size_label="inner radius R/d",
    wall_symbol="mu_wall",
    bcs=("neumann", "dirichlet"),
    default_bc="neumann",
    methods=("spectral", "mpmath", "eigen"),
    solve=solve,
    asymptotic=asymptotic,
    field=field,
    domain=lambda size: (size, math.inf),
    geometry="cylindrical",
    power=-2.0 / 3.0,
    chain=("spectral", "mpmath"),
    solve_many=locus_many,
)
