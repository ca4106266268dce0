"""Work-precision benchmark of the steady-flow solver: one steady state, and a
40-point flow curve, against what a researcher would write by hand -- scipy's
``solve_bvp`` at three tolerances, and the thesis' approach (explicit time
stepping of the dynamical equation with second-order finite differences until
it stops changing).  Errors are relative to the shipped references (the mpmath
Taylor-shooting values of tests/data/flows.csv, copied to
flowthreshold/data/flow_references.csv).  No terminal code here.

Timing by bench.timed: a warm-up call, then repeats until its budget is spent,
the median reported; a call is bounded by TIMEOUT seconds.
"""

from __future__ import annotations

import csv
import time
from collections.abc import Callable
from dataclasses import dataclass
from importlib import resources

import numpy as np

from .bench import machine, timed
from .configurations.annular import CONFIGURATION as ANNULAR
from .configurations.base import Configuration
from .configurations.chute import CONFIGURATION as CHUTE
from .configurations.shear_gravity import CONFIGURATION as SHEAR_GRAVITY
from .materials import DISKS

A, MU_S, B = DISKS.A, DISKS.mu_s, DISKS.law.b
TIMEOUT = 120.0
"""Seconds allowed per timed call."""


@dataclass(frozen=True)
class FlowCase:
    """A finite DEM cell, written out as a hand-written script would: mu(x), the
    pressure p(x), the geometry exponent m of the Laplacian (radius r0 + x), the
    speed kernel k(x), Neumann walls at 0 and L."""

    name: str
    configuration: Configuration
    size: float
    mu_wall: float
    length: float
    mu: Callable[[np.ndarray], np.ndarray]
    p: Callable[[np.ndarray], np.ndarray]
    kernel: Callable[[np.ndarray], np.ndarray]
    m: int = 0
    r0: float = 0.0
    kw: tuple = ()


CASES = (
    FlowCase("sg-23.5-0.33-depth60", SHEAR_GRAVITY, 23.5, 0.33, 60.0, lambda z: 0.33 / (1 + z / 23.5),
             lambda z: 1 + z / 23.5, lambda z: np.full_like(z, 1 / 23.5), kw=(("depth", 60.0),)),
    FlowCase("ann-26-0.36-outer52", ANNULAR, 26.0, 0.36, 26.0, lambda t: 0.36 * (26 / (26 + t)) ** 2,
             lambda t: np.ones_like(t), lambda t: 1 / (26 + t), m=1, r0=26.0, kw=(("outer_radius", 52.0),)),
    FlowCase("chute-20-0.40", CHUTE, 20.0, 0.40, 10.0, lambda x: 0.40 * x / 10, lambda x: np.ones_like(x),
             lambda x: np.full_like(x, 2 / 20)),
)


@dataclass(frozen=True)
class FlowBenchRow:
    case: str
    method: str
    relative_error: float | None
    seconds: float | None
    status: str


@dataclass(frozen=True)
class FlowBench:
    rows: tuple[FlowBenchRow, ...]
    machine: str

    COLUMNS = ("case", "method", "relative_error", "seconds", "status")

    def rows_csv(self) -> list[list]:
        return [[r.case, r.method, r.relative_error, r.seconds, r.status] for r in self.rows]


def references() -> dict[str, float]:
    with resources.files("flowthreshold").joinpath("data/flow_references.csv").open() as fh:
        return {r["case"]: float(r["v"]) for r in csv.DictReader(fh)}


def _source(mu):
    return mu - MU_S


def _local(mu: np.ndarray, p: np.ndarray) -> np.ndarray:
    """The local fluidity sqrt(p) S/(b mu) where S > 0, else 0."""
    S = _source(mu)
    return np.where(S > 0, np.sqrt(p) * np.maximum(S, 0.0) / (B * np.maximum(mu, MU_S)), 0.0)


def solve_bvp_competitor(case: FlowCase, tol: float) -> float:
    """scipy.integrate.solve_bvp on y = (g, g', V), V' = k mu g: Neumann walls,
    V(0) = 0; started from the local solution."""
    from scipy.integrate import solve_bvp

    def f(x, y):
        mu = case.mu(x)
        rad = (case.m / (case.r0 + x)) if case.m else 0.0
        g2 = -(_source(mu) * y[0] - B * mu * y[0] ** 2 / np.sqrt(case.p(x))) / A**2 - rad * y[1]
        return np.vstack([y[1], g2, case.kernel(x) * mu * y[0]])

    def bc(ya, yb):
        return np.array([ya[1], yb[1], ya[2]])

    x = np.linspace(0.0, case.length, 200)
    mu = case.mu(x)
    g0 = _local(mu, case.p(x)) + 1e-4
    sol = solve_bvp(f, bc, x, np.vstack([g0, np.zeros_like(x), np.zeros_like(x)]), tol=tol, bc_tol=tol,
                    max_nodes=200_000)
    if not sol.success:
        raise ArithmeticError(sol.message)
    return float(sol.y[2, -1])


def time_stepping_competitor(case: FlowCase, dx: float = 0.25, tol: float = 1e-9, max_seconds: float = 60.0) -> float:
    """The thesis' approach: t0 dg/dt = A^2 lap g + S g - c g^2 by forward Euler
    on a uniform grid (second-order differences, Neumann walls by reflection),
    dt = 0.4 dx^2 / A^2, from the local solution until max |dg/dt| < tol."""
    n = int(round(case.length / dx))
    x = np.linspace(0.0, case.length, n + 1)
    h = x[1] - x[0]
    mu = case.mu(x)
    S = _source(mu)
    c = B * mu / np.sqrt(case.p(x))
    rad = (case.m / (case.r0 + x)) if case.m else np.zeros_like(x)
    g = _local(mu, case.p(x)) + 1e-4
    dt = 0.4 * h * h / A**2
    start = time.perf_counter()
    for it in range(50_000_000):
        gp = np.concatenate([[g[1]], g, [g[-2]]])
        lap = (gp[2:] - 2 * g + gp[:-2]) / (h * h) + rad * (gp[2:] - gp[:-2]) / (2 * h)
        rate = A**2 * lap + S * g - c * g * g
        g = g + dt * rate
        if it % 200 == 0:
            if float(np.max(np.abs(rate))) < tol:
                break
            if time.perf_counter() - start > max_seconds:
                raise TimeoutError(f"not steady after {max_seconds:g} s")
    w = np.full_like(x, h)
    w[0] = w[-1] = h / 2
    return float(np.sum(w * case.kernel(x) * mu * g))


def run_flow_bench(progress: Callable[[int, int], None] | None = None) -> FlowBench:
    from .flows import flow, flow_curve

    refs = references()
    rows: list[FlowBenchRow] = []
    total = len(CASES) * 6
    done = 0

    def add(case, method, fn, curve=False):
        nonlocal done
        try:
            value, sec, _ = timed(fn, TIMEOUT)
            err = None if curve else abs(value - refs[case.name]) / refs[case.name]
            rows.append(FlowBenchRow(case.name, method, err, sec, "ok"))
        except (ArithmeticError, TimeoutError, ValueError) as exc:
            rows.append(FlowBenchRow(case.name, method, None, None, " ".join(str(exc).split())[:80]))
        done += 1
        if progress is not None:
            progress(done, total)

    for case in CASES:
        kw = dict(case.kw)
        add(case, "flowthreshold flow (rtol 1e-9)", lambda case=case, kw=kw: flow(
            case.configuration, case.size, case.mu_wall, **kw).v)
        speeds = np.geomspace(1e-5, 1e-1, 40)
        add(case, "flowthreshold flow-curve, 40 speeds", lambda case=case, kw=kw, speeds=speeds: float(len(
            flow_curve(case.configuration, case.size, v=speeds, **kw).failed)), curve=True)
        for tol in (1e-6, 1e-8, 1e-10):
            add(case, f"competitor: solve_bvp tol {tol:g}", lambda case=case, tol=tol: solve_bvp_competitor(case, tol))
        add(case, "competitor: explicit time stepping (thesis), dx 0.25",
            lambda case=case: time_stepping_competitor(case))
    return FlowBench(tuple(rows), machine())


def table(bench: FlowBench):
    from .report import Table

    t = Table(title="steady flow: relative error of v against wall time (warm median)")
    for name in ("case", "method", "relative error", "time", "x flowthreshold", "status"):
        t.add_column(name, justify="left" if name in ("case", "method", "status") else "right")
    ours = {r.case: r.seconds for r in bench.rows if r.method.startswith("flowthreshold flow (") and r.seconds}
    for r in bench.rows:
        mine = ours.get(r.case)
        ratio = "" if r.seconds is None or mine is None or r.method.startswith("flowthreshold flow-curve") \
            else f"{r.seconds / mine:.3g}"
        t.add_row(r.case, r.method, "" if r.relative_error is None else f"{r.relative_error:.1e}",
                  "" if r.seconds is None else (f"{r.seconds * 1e3:.3g} ms" if r.seconds < 10 else f"{r.seconds:.3g} s"),
                  ratio, r.status)
    return t
