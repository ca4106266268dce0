"""Threshold pencils on a fixed mesh at two polynomial degrees: the value of the
finer, and the error model's estimate from their difference."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from . import errormodel as em
from .sem import Eigen, Form, Mesh, lowest


@dataclass(frozen=True)
class PencilValue:
    value: float
    error: float
    unknowns: int
    eigen: Eigen


def two_orders(make: Callable[[Mesh], Form], mesh: Mesh, coarse: int, fine: int, truncation: float = 0.0,
               polish: bool = False) -> PencilValue:
    """The lowest eigenvalue of ``make(mesh)`` at degrees ``coarse`` and ``fine``:
    the fine value, error SAFETY * (|difference| + truncation + rounding)."""
    e1 = lowest(make(mesh.with_order(coarse)), k=1, polish=polish)
    e2 = lowest(make(mesh.with_order(fine)), k=1, polish=polish)
    err = em.estimate(abs(e2.value - e1.value) + truncation, em.rounding_quotient(e2.scale, e2.unknowns, mesh.grading()))
    return PencilValue(e2.value, err, e2.unknowns, e2)
