"""Shared driver for the two configurations on a semi-infinite domain (annular
and shear-gravity): a threshold pencil in the log-mapped wall distance u,
cut where the WKB decay has reached exp(-22), re-cut until the cut is
consistent with the excess found."""

from __future__ import annotations

from collections.abc import Callable

from ._base import Solve
from .errors import ConvergenceError


def spectral_threshold(
    name: str,
    size: float,
    bc: str,
    rtol: float,
    e_guess: float,
    cut: Callable[[float], float],
    coeffs: Callable,
    wall: tuple[float, float] | None = None,
) -> Solve:
    """``cut(e) -> U`` (domain [0, U] in u), ``coeffs(u) -> (a2, a1, a0, w)`` of
    ``a2 g'' + a1 g' + a0 g = e w g``; the wall (u = 0) takes ``bc``, the cut is
    Dirichlet.  The cut is chosen for an excess at least as large as the one
    found, so the decay exponent actually reached is >= 22.  ``wall`` overrides
    the (alpha, beta) of the wall condition alpha g + beta g' = 0."""
    from .stability.collocation import adaptive
    from .stability.collocation import solve as csolve

    bc_wall = wall or ((0.0, 1.0) if bc == "neumann" else (1.0, 0.0))
    guess = e_guess
    for _ in range(8):
        U = cut(guess)

        def build(n, U=U):
            return csolve(n, 0.0, U, coeffs, bc_wall, (1.0, 0.0), vectors=False)

        r = adaptive(build, "smallest_positive", rtol, what=f"{name} threshold")
        if r.value <= guess * (1.0 + 1e-6):
            return Solve(r.value, r.error, "spectral", r.n)
        guess = r.value * 1.05
    raise ConvergenceError(f"{name}: the domain cut did not settle for size {size:g}")

