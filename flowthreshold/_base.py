"""What every flow configuration module provides (see ``Configuration``)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import NamedTuple

from .materials import Material


class Solve(NamedTuple):
    """Raw outcome of one threshold computation (excess = mu_wall - mu_s)."""

    excess: float
    error: float
    method: str
    resolution: int | None = None


@dataclass(frozen=True)
class Configuration:
    """One flow configuration: its mu-field, size, wall conditions and solvers.

    ``solve(size, material, bc, method, rtol, surface)`` returns a ``Solve``;
    ``asymptotic(size, material, bc, surface)`` the leading large-size excess.
    ``field(x, mu_wall, size)`` is the stress-ratio field on ``domain(size)``
    with ``geometry`` for the Laplacian, used by the generic eigen solver.
    """

    name: str
    size_symbol: str
    size_label: str
    wall_symbol: str
    bcs: tuple[str, ...]
    default_bc: str
    methods: tuple[str, ...]
    solve: Callable[..., Solve]
    asymptotic: Callable[..., float]
    field: Callable
    domain: Callable[[float], tuple[float, float]]
    geometry: str
    power: float  # large-size law: excess ~ size^power
    chain: tuple[str, ...] = ()  # --method auto: routes tried in this order (linear law)
    # vectorised first route for a whole locus: (sizes, material, bc) -> list of Solve or None
    solve_many: Callable | None = None

    def auto_chain(self, material: Material) -> tuple[str, ...]:
        """Routes ``auto`` tries, fastest first, until one meets the tolerance."""
        if material.law != "linear" and self.name != "incline":
            return ("eigen",)
        return self.chain or (self.methods[0],)
