r"""Planar shear with gravity: moving wall at z = 0, mu(z) = mu_w / (1 + z/l) for
z >= 0, l = P_wall / (phi rho_s G) the loading length; unbounded below.

Neumann (default) or Dirichlet at the wall, decay as z -> infinity.  With
:math:`\tilde z = 2\sqrt{\mu_s}(z + l)/(A d)`, :math:`\alpha = \mu_w l / (2\sqrt{\mu_s} A d)`
and :math:`z_0 = 2\sqrt{\mu_s}\, l/(A d)` the decaying solution is Whittaker's
:math:`W_{\alpha,1/2}(\tilde z)` and the threshold is the smallest root of
(thesis eq. 3.12)

.. math:: \left(\frac{z_0}{2} - \alpha\right) W_{\alpha,1/2}(z_0) - W_{\alpha+1,1/2}(z_0) = 0
          \quad\text{(Neumann)},\qquad W_{\alpha,1/2}(z_0) = 0 \quad\text{(Dirichlet)}.

scipy's ``hyperu`` is NaN from l/d ~ 42 on, so the double-precision route
(``spectral``, the default) solves the ODE in u = log(1 + z/l), L = l/(A d):
:math:`-g_{uu} + g_u + L^2 \mu_s e^u (e^u - 1) g = e L^2 e^u g`, solved as
:math:`-h_{uu} + (1/4 + L^2 \mu_s e^u (e^u - 1)) h = e L^2 e^u h`, g = e^{u/2} h, e = mu_w - mu_s
the eigenvalue (smallest = ground state).  The 1/z singularity at z = -l goes to
u = -infinity; the domain is cut where the WKB decay exponent reaches 22.  Error
estimate: twice the difference of two resolutions, floored at eps n^2.  About
1 ms a threshold.  ``mpmath`` evaluates eq. 3.12 with ``whitw``.
"""

from __future__ import annotations

import math

from ._base import Configuration
from ._semi_infinite import PencilSpec, routes
from .materials import Material
from .special import DECAY_EXPONENT, airy_zero, shear_cut, shear_decay


def pencil(size: float, material: Material, bc: str) -> PencilSpec:
    """-h'' + (1/4 + L^2 mu_s e^u (e^u - 1)) h = e L^2 e^u h on u = log(1 + z/l), L = l/(A d):
    g = e^{u/2} h removes the first-derivative term (self-adjoint form, far less
    round-off); the Neumann wall g_u = 0 becomes h_u + h/2 = 0."""
    import numpy as np

    L = size / material.A
    mu_s = material.mu_s
    L2 = L * L

    def potential(u):
        eu = np.exp(u)
        return 0.25 + L2 * mu_s * eu * np.expm1(u), L2 * eu

    return PencilSpec(
        guess=1.3 * asymptotic(size, material, bc),
        cut=lambda e: shear_cut(L, mu_s, mu_s + e, DECAY_EXPONENT),
        decay=lambda U, e: shear_decay(L, mu_s, mu_s + e, U),
        potential=potential,
        wall=(0.5, 1.0) if bc == "neumann" else (1.0, 0.0),
        floor_factor=1.0 if size / material.A >= 1 else 8.0,
    )


def charfun(size: float, material: Material, bc: str):
    """Eq. (3.12) as an mpmath function of the excess e, at the current precision."""
    import mpmath as mp

    L = mp.mpf(size) / mp.mpf(material.A)
    mu_s = mp.mpf(material.mu_s)
    z0 = 2 * mp.sqrt(mu_s) * L

    def F(e):
        k = (mu_s + e) * L / (2 * mp.sqrt(mu_s))
        if bc == "neumann":
            return (z0 / 2 - k) * mp.whitw(k, 0.5, z0) - mp.whitw(k + 1, 0.5, z0)
        return mp.whitw(k, 0.5, z0)

    return F


spectral, locus_many, mp_closed, solve = routes("shear-gravity", pencil, charfun)


def asymptotic(size: float, material: Material, bc: str, surface=None) -> float:
    """Leading large-l excess: z1 (mu_s A d / l)^{2/3}, z1 = |a'_1| or |a_1|."""
    return airy_zero(bc) * (material.mu_s * material.A / size) ** (2.0 / 3.0)


def field(z, mu_wall, size):
    """mu(z) = mu_w / (1 + z/l)."""
    import numpy as np

    return mu_wall / (1.0 + np.asarray(z, float) / size)


CONFIG = Configuration(
    name="shear-gravity",
    size_symbol="l",
    size_label="loading length l/d",
    wall_symbol="mu_wall",
    bcs=("neumann", "dirichlet"),
    default_bc="neumann",
    methods=("spectral", "mpmath", "eigen"),
    solve=solve,
    asymptotic=asymptotic,
    field=field,
    domain=lambda size: (0.0, math.inf),
    geometry="cartesian",
    power=-2.0 / 3.0,
    chain=("spectral", "mpmath"),
    solve_many=locus_many,
)
