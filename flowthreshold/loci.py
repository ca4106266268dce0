"""Loci (threshold against size), the thesis' Fig. 3.6 comparison, and phase
grids (growth rate over size x mu_wall).  No terminal code: long runs report
through an optional ``progress(done, total)`` callback."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from . import checks, configurations
from .configurations.base import METHODS, Configuration
from .errors import FlowThresholdError, InputError
from .materials import DISKS, Material
from .numerics import errormodel as em
from .results import Locus, LocusPoint, PhaseGrid
from .thresholds import default_rtol, result, solve, walls_for

Progress = Callable[[int, int], None]


def size_grid(min_size: float = 1.0, max_size: float = 200.0, points: int = 200, log: bool = False) -> np.ndarray:
    """Sizes from ``min_size`` to ``max_size`` (linear, or geometric with ``log``)."""
    lo = checks.positive("min size", min_size)
    hi = checks.positive("max size", max_size)
    if not lo < hi:
        raise InputError(f"size range {checks.fmt(lo)}..{checks.fmt(hi)} is empty; allowed: min < max")
    points = checks.points("points", points, 2, 100_000)
    return np.geomspace(lo, hi, points) if log else np.linspace(lo, hi, points)


def _reason(exc: Exception) -> str:
    return " ".join(str(exc).split())


def locus(configuration: str | Configuration, sizes: Sequence[float] | np.ndarray | None = None,
          material: Material = DISKS, *, bc: str | None = None, surface: str | None = None,
          outer_radius: float | None = None, depth: float | None = None, method: str = "auto",
          rtol: float | None = None, progress: Progress | None = None) -> Locus:
    """Thresholds at every size (default: 200 sizes from 1 to 200, as the thesis'
    figures).  Every point carries its own error estimate; a point that cannot be
    computed is kept with its reason in ``status`` (``Locus.failed``)."""
    cfg = configurations.get(configuration)
    grid = size_grid() if sizes is None else np.atleast_1d(np.asarray(sizes, dtype=float))
    checks.sizes(grid.tolist(), material.A, cfg.size_symbol)
    walls = walls_for(cfg, material, bc, surface, outer_radius, depth, float(np.max(grid)) if outer_radius else None)
    method = checks.choice("method", method, METHODS)
    tol = checks.rtol(rtol) if rtol is not None else default_rtol(cfg, material, walls, method)
    batch = _batch(cfg, grid, material, walls, method, tol)
    points = []
    for i, s in enumerate(grid):
        s = float(s)
        r = batch[i]
        if r is None:
            try:
                r = result(cfg, s, material, walls, solve(cfg, s, material, walls, method, tol))
            except FlowThresholdError as exc:
                if isinstance(exc, InputError):
                    raise
                points.append(LocusPoint(s, None, _reason(exc)))
                r = None
        if r is not None:
            points.append(LocusPoint(s, r))
        if progress is not None:
            progress(i + 1, grid.size)
    return Locus(cfg, walls, material, tuple(points), "vectorised" if any(b is not None for b in batch) else "per-point")


def _batch(cfg: Configuration, grid: np.ndarray, material: Material, walls, method: str, tol: float) -> list:
    """The first route's vectorised form where it has one (``auto`` or that
    route named); points that miss the tolerance are left (None) to ``solve``."""
    routes = cfg.routes(material, walls)
    first = routes[0] if method == "auto" else next((r for r in routes if r.method == method), None)
    none: list = [None] * grid.size
    if first is None or first.many is None:
        return none
    out = []
    for s, sv in zip(grid, first.many(grid, material, walls), strict=True):
        ok = sv is not None and (sv.excess == 0.0 or em.meets(sv.error, sv.excess, tol))
        out.append(result(cfg, float(s), material, walls, sv) if ok else None)
    return out


def compare(sizes: Sequence[float] | np.ndarray | None = None, material: Material = DISKS, *,
            bc: str | None = None, rtol: float | None = None, names: Sequence[str | Configuration] | None = None,
            progress: Progress | None = None) -> dict[str, Locus]:
    """The loci of several configurations on one size grid, each with its default
    walls or with ``bc`` at every wall; by default the four of the thesis' Fig. 3.6."""
    grid = size_grid() if sizes is None else np.atleast_1d(np.asarray(sizes, float))
    if names is None:
        cfgs = [c for c in configurations.REGISTRY.values() if c.figure_36]
    else:
        cfgs = [configurations.get(n) for n in names]
    total, done = grid.size * len(cfgs), [0]

    def step(i, n):
        done[0] += 1
        if progress is not None:
            progress(done[0], total)

    return {c.name: locus(c, grid, material, bc=bc, rtol=rtol, progress=step) for c in cfgs}


def phase(configuration: str | Configuration, mu_walls: Sequence[float] | np.ndarray,
          sizes: Sequence[float] | np.ndarray, material: Material = DISKS, *, bc: str | None = None,
          surface: str | None = None, outer_radius: float | None = None, depth: float | None = None,
          rtol: float = 1e-8, progress: Progress | None = None) -> PhaseGrid:
    """Growth rate of g = 0 at every (size, mu_wall) (generic solver, one shared
    mesh per size row), with the threshold locus beside it.  ``rtol`` is on
    lambda relative to the size of the operator's terms."""
    from .stability.solver import growth_rates

    cfg = configurations.get(configuration)
    s_arr = np.atleast_1d(np.asarray(sizes, float))
    m_arr = np.atleast_1d(np.asarray(mu_walls, float))
    if s_arr.size == 0 or m_arr.size == 0:
        raise InputError("the phase grid is empty; allowed: one or more sizes and mu_wall values")
    checks.sizes(s_arr.tolist(), material.A, cfg.size_symbol)
    top = material.law.mu_max
    for mw in m_arr:
        checks.in_range("mu_wall", mw, 0.0, top, lo_open=True, hi_open=True)
    rtol = checks.rtol(rtol)
    walls = walls_for(cfg, material, bc, surface, outer_radius, depth)
    lam = np.full((s_arr.size, m_arr.size), math.nan)
    err = np.full_like(lam, math.nan)
    res = np.zeros(lam.shape, int)
    thr = np.full(s_arr.size, math.nan)
    status = []
    done = 0
    for i, s in enumerate(s_arr):
        s = float(s)
        w = cfg.walls(walls.bc, walls.surface, walls.outer, s)
        try:
            thr[i] = result(cfg, s, material, w, solve(cfg, s, material, w, "auto",
                                                       default_rtol(cfg, material, w, "auto"))).threshold
        except FlowThresholdError as exc:
            if isinstance(exc, InputError):
                raise
        row = growth_rates([cfg.problem(float(mw), s, material, w) for mw in m_arr], rtol)
        st = []
        for j, r in enumerate(row):
            if isinstance(r, Exception):
                st.append(_reason(r))
            else:
                lam[i, j], err[i, j], res[i, j] = r.growth_rate, r.error_estimate, r.resolution
                st.append("ok")
            done += 1
            if progress is not None:
                progress(done, lam.size)
        status.append(tuple(st))
    for a in (s_arr, m_arr, lam, err, res, thr):
        a.setflags(write=False)
    return PhaseGrid(cfg, walls, material, s_arr, m_arr, lam, err, res, thr, tuple(status))
