r"""Inclined plane: a layer of depth H on a rough base, mu = tan(theta) everywhere.

With z from the free surface, the linearised fluidity equation is
:math:`A^2 g'' + S(\tan\theta) g = 0` on :math:`0 < z < H`, with
:math:`g'(0) = 0` at the free surface and :math:`g(H) = 0` at the rough base
(thesis eq. 3.8).  The ground state is :math:`\cos(\pi z / 2H)`, so

.. math:: \tan\theta_{stop} - \mu_s = \left(\frac{\pi A d}{2 H}\right)^2
          \quad\text{(linear law)},\qquad
          \frac{H}{d} = \frac{\pi}{2} A
          \sqrt{\frac{\mu_2 - \tan\theta}{\Delta\mu\,(\tan\theta - \mu_s)}}
          \quad\text{(Jop law)}.

Dirichlet at both ends doubles k = pi/2 to pi; Neumann at both ends leaves no
size effect (tan theta_stop = mu_s).  The formula is exact: evaluation costs
about a microsecond and its error estimate is a rounding bound (4 ulp).
"""

from __future__ import annotations

import math

from ._base import Configuration, Solve
from .errors import InputError
from .materials import Material
from .special import EPS


def wavenumber(bc: str, surface: str) -> float:
    """k H of the ground state: pi/2 (one Dirichlet end), pi (both), 0 (none)."""
    n_dir = (bc == "dirichlet") + (surface == "dirichlet")
    return (0.0, math.pi / 2, math.pi)[n_dir]


def excess_from_E(E: float, material: Material) -> float:
    """tan(theta) - mu_s from E = (k A / H)^2 (Jop: E dmu / (dmu + E), no cancellation)."""
    if material.law == "linear":
        return E
    dmu = material.dmu
    return E * dmu / (dmu + E)


def solve(size: float, material: Material, bc: str, method: str, rtol: float, surface: str | None) -> Solve:
    if method not in ("auto", "closed", "eigen"):
        raise InputError(f"method={method!r} is not available for incline; allowed: auto, closed, eigen")
    surface = surface or "neumann"
    if method == "eigen":
        from .stability.configs import solve_configuration

        return solve_configuration("incline", size, material, bc, rtol, surface=surface)
    k = wavenumber(bc, surface)
    E = (k * material.A / size) ** 2
    e = excess_from_E(E, material)
    return Solve(e, 4 * EPS * e, "closed", None)


def critical_size_closed(excess: float, material: Material, bc: str, surface: str) -> float:
    """H/d for a given tan(theta) - mu_s (inverse of the closed form)."""
    k = wavenumber(bc, surface)
    if material.law == "linear":
        E = excess
    else:
        dmu = material.dmu
        E = excess * dmu / (dmu - excess)
    return k * material.A / math.sqrt(E)


def solve_many(sizes, material: Material, bc: str, surface: str | None = None) -> list[Solve]:
    """The exact formula at many depths (a locus)."""
    k = wavenumber(bc, surface or "neumann")
    out = []
    for H in sizes:
        e = excess_from_E((k * material.A / float(H)) ** 2, material)
        out.append(Solve(e, 4 * EPS * e, "closed", None))
    return out


def asymptotic(size: float, material: Material, bc: str, surface: str | None = None) -> float:
    k = wavenumber(bc, surface or "neumann")
    return excess_from_E((k * material.A / size) ** 2, material)


def field(x, mu_wall, size):
    """mu(z) = tan(theta) everywhere on 0 <= z <= H."""
    import numpy as np

    return np.full_like(np.asarray(x, float), mu_wall)


CONFIG = Configuration(
    name="incline",
    size_symbol="H",
    size_label="layer depth H/d",
    wall_symbol="tan(theta)",
    bcs=("dirichlet", "neumann"),
    default_bc="dirichlet",
    methods=("closed", "eigen"),
    solve=solve,
    asymptotic=asymptotic,
    field=field,
    domain=lambda size: (0.0, size),
    geometry="cartesian",
    power=-2.0,
    chain=("closed",),
    solve_many=solve_many,
)
