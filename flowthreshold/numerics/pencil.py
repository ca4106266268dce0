"""Threshold pencils on a fixed mesh at two polynomial degrees: the value of the
finer, and the error model's estimate from their difference."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from . import errormodel as em
from .sem import Eigen, Form, Mesh, lowest_inverse, lowest_near, lowest_standard


@dataclass(frozen=True)
class PencilValue:
    value: float
    error: float
    unknowns: int
    eigen: Eigen


def two_orders(make: Callable[[Mesh], Form], mesh: Mesh, coarse: int, fine: int, truncation: float = 0.0,
               upper: float | None = None) -> PencilValue:
    """The lowest eigenvalue of ``make(mesh)`` at degrees ``coarse`` and ``fine``:
    the fine value, error SAFETY * (|difference| + truncation + rounding).  The
    coarse solve is shifted inverse iteration from a bracket (``upper``: an
    estimate above the eigenvalue) or a symmetric eigensolve, the fine one
    inverse iteration shifted just below the coarse eigenvalue."""
    fc = make(mesh.with_order(coarse))
    e1 = lowest_inverse(fc, upper) if upper is not None else lowest_standard(fc)
    e2 = lowest_near(make(mesh.with_order(fine)), e1.value)
    err = em.estimate(abs(e2.value - e1.value) + truncation, em.rounding_quotient(e2.scale, e2.unknowns, mesh.grading()))
    return PencilValue(e2.value, err, e2.unknowns, e2)
