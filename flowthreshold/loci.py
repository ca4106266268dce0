"""Loci (threshold against size), the thesis' Fig. 3.6 comparison, and phase
grids (growth rate over size x mu_wall).  No terminal code: long runs report
through an optional ``progress(done, total)`` callback."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from . import checks, configurations
from .configurations.base import METHODS, Configuration
from .errors import ConvergenceError, FlowThresholdError, InputError, NoThresholdError, UnresolvedError
from .materials import DISKS, Material
from .numerics import errormodel as em
from .results import Locus, LocusArrays, LocusPoint, PhaseGrid, PlateauLocus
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
    checks.sizes(grid, material.A, cfg.size_symbol)
    walls = walls_for(cfg, material, bc, surface, outer_radius, depth, float(np.max(grid)) if outer_radius else None)
    method = checks.choice("method", method, METHODS)
    tol = checks.rtol(rtol) if rtol is not None else default_rtol(cfg, material, walls, method)
    # where a smaller system is more stable: below a size proven to have no threshold
    # (growth rate negative up to mu_max) there is none either
    inherit = cfg.stabler_when_smaller(walls)
    proof: list[tuple[float, str]] = []  # the largest size proven so, and the proof's words
    arrays = _interpolated(cfg, grid, material, walls, method, tol, proof if inherit else None)
    if arrays is not None:
        return _at_once(cfg, walls, material, arrays, f"chebyshev interpolation in log(size), {arrays.resolution} "
                        "nodes", progress)
    never, why = proof[0] if proof else (None, "")
    batch: list = [None] * grid.size
    above = np.nonzero(grid > never)[0] if never is not None else np.arange(grid.size)
    for i, b in zip(above.tolist(), _batch(cfg, grid[above], material, walls, method, tol), strict=True):
        batch[i] = b
    if batch and all(b is not None for b in batch):
        return _at_once(cfg, walls, material, LocusArrays(grid, np.array([b.excess for b in batch]),
                                                          np.array([b.error for b in batch]), batch[0].method,
                                                          batch[0].resolution), "vectorised", progress)
    route_name = "vectorised" if any(b is not None for b in batch) else "per-point"
    points: list[LocusPoint | None] = [None] * grid.size
    unresolved: tuple[float, str] | None = None  # the largest size whose threshold is shown above a point
    for done, i in enumerate(np.argsort(-grid, kind="stable").tolist() if inherit else range(grid.size)):
        s = float(grid[i])
        sv = batch[i]
        r = None if sv is None else result(cfg, s, material, walls, sv)
        if r is None and never is not None and s == never:  # proven at an interpolation node
            points[i] = LocusPoint(s, None, why)
        elif r is None and never is not None and s < never:
            points[i] = LocusPoint(s, None, f"no threshold: none at {cfg.size_symbol}/d = {never:g} ({why}), and "
                                   "a smaller system is more stable at every mu_wall")
        elif r is None and unresolved is not None and s < unresolved[0]:
            points[i] = LocusPoint(s, None, f"unresolved: at {cfg.size_symbol}/d = {unresolved[0]:g} "
                                   f"{unresolved[1]}; a smaller system is more stable at every mu_wall, so its "
                                   "threshold, if any, lies there too")
        elif r is None:
            try:
                r = result(cfg, s, material, walls, solve(cfg, s, material, walls, method, tol))
            except FlowThresholdError as exc:
                if isinstance(exc, InputError):
                    raise
                points[i] = LocusPoint(s, None, _reason(exc))
                if inherit and (never is None or s > never) and isinstance(exc, NoThresholdError) and \
                        exc.reason == "never":
                    never, why = s, _reason(exc)
                if inherit and unresolved is None and isinstance(exc, UnresolvedError):
                    unresolved = (s, f"the growth rate is still negative at mu_wall = "
                                     f"{material.mu_s + exc.where:.10g}, next to mu_max = {material.law.mu_max:g}")
        if r is not None:
            points[i] = LocusPoint(s, r)
        if progress is not None:
            progress(done + 1, grid.size)
    return Locus(cfg, walls, material, tuple(p for p in points if p is not None), route_name)


def _at_once(cfg: Configuration, walls, material: Material, arrays: LocusArrays, route: str,
             progress: Progress | None) -> Locus:
    """A locus computed for every size at once: held as arrays, no per-point objects."""
    if progress is not None:
        progress(arrays.sizes.size, arrays.sizes.size)
    return Locus(cfg, walls, material, arrays, route)


def plateau(configuration: str | Configuration, sizes: Sequence[float] | np.ndarray, v: float,
            material: Material = DISKS, *, bc: str | None = None, surface: str | None = None,
            outer_radius: float | None = None, depth: float | None = None, progress: Progress | None = None
            ) -> PlateauLocus:
    """The threshold locus and, beside it, mu_wall of the steady flow at the imposed
    speed ``v`` at each size (what a DEM run at that wall speed measures)."""
    from .flows import flow_curve

    grid = np.atleast_1d(np.asarray(sizes, dtype=float))
    n = grid.size

    def first(done: int, total: int) -> None:
        if progress is not None:
            progress(done, 2 * n)

    def second(done: int, total: int) -> None:
        if progress is not None:
            progress(n + done, 2 * n)

    L = locus(configuration, grid, material, bc=bc, surface=surface, outer_radius=outer_radius, depth=depth,
              progress=first)
    C = flow_curve(configuration, grid, material, v=[v], bc=bc, surface=surface, outer_radius=outer_radius,
                   depth=depth, progress=second)
    return PlateauLocus(L, C, float(v))


INTERPOLATE_MIN = 40
"""Loci of at least this many points (over more than 1 % in size) are interpolated
when the configuration's first route asks for it (Route.interpolate)."""
NODES = (17, 21, 25, 33, 41, 49, 65, 97, 129, 257, 513)
"""Node counts, from the route's Route.node_start for the range; after a count that
falls short, the one with the fewest nodes not yet solved among those the
coefficients' decay says suffice (chebfit.needed), the larger of two that cost the
same: the points of n nodes are among those of 2n - 1, so 25 -> 49 costs 24 more
solves (as 25 -> 33) where 33 -> 65 costs 32.  21 (and 41 after it) is shear with
gravity's start for ranges up to e^5; 257 and 513 serve wide loci of many points (a
chute locus over W/d = 0.01..1e6: 257 or 513 nodes, its widths below 0.1 A in
mpmath); ``worth`` keeps every count below half the points.  A nested route
(Route.nested: the any-law routes) doubles instead, n -> 2n - 1 from its start,
skipping the counts the decay forecasts to fall short, while STACKED_COST says they
are worth it."""
CHECKS = 4
STACKED_COST = 1 / 3
"""What a node a nested route solves at once from an interpolant costs, against a
point solved on its own (measured on glass-bead loci: 0.2-0.35 ms a node in a stack,
0.6-2 ms a point continued from its neighbours): such a route's counts are worth
solving while its first count plus STACKED_COST x the rest and the checks are at most
the points (a 40-point locus over 1..200 takes 49 nodes in ~30 ms instead of 40 solves
of 50-80 ms)."""


def _interpolated(cfg: Configuration, grid: np.ndarray, material: Material, walls, method: str,
                  tol: float, proof: list[tuple[float, str]] | None = None) -> LocusArrays | None:
    """The locus from solves at Chebyshev nodes in t = log(size), interpolating
    y(t) = log(excess) - power t (smooth, and flat at large sizes, where the excess
    follows size^power).  Per point: relative error estimate = SAFETY x (the
    coefficient tail + the largest node error x the Lebesgue constant); checked
    against direct solves at CHECKS points between nodes (the node count doubles
    while they disagree beyond the estimate).  None when it does not apply or fails:
    the per-point route takes over.  ``proof`` (a smaller system is more stable): the
    nodes a route leaves are solved from the largest down, and the first found
    without a threshold below mu_max is put there as (size, the reason), for the
    per-point route to give the smaller sizes."""
    from .numerics import chebfit

    routes = cfg.routes(material, walls)
    if (method != "auto" or not routes[0].interpolate or grid.size < max(INTERPOLATE_MIN, routes[0].interpolate_from)
            or cfg.no_size_effect(walls)):
        return None
    lo, hi = float(np.min(grid)), float(np.max(grid))
    if hi <= 1.01 * lo:
        return None
    a, b = math.log(lo), math.log(hi)
    power = cfg.power
    cache: dict[float, object] = {}

    node_tol = max(0.1 * tol, 1e-13)  # what the nodes' routes reach (their estimates carry SAFETY)

    def node(t: float):
        if t not in cache:
            try:
                cache[t] = solve(cfg, math.exp(t), material, walls, "auto", node_tol)
            except NoThresholdError as exc:
                if proof is not None and exc.reason == "never":
                    proof.append((math.exp(t), _reason(exc)))
                raise
        return cache[t]

    many, refine = routes[0].many, routes[0].refine

    def nodes(ts: np.ndarray, guide: np.ndarray | None = None, spread: float = 0.0) -> list:
        """The nodes not yet solved, at once by the first route's vectorised form
        where it has one (its values meeting node_tol are kept), the rest one by one;
        by its ``refine`` from the interpolant with coefficients ``guide`` where both
        are given (``spread``: that interpolant's estimated relative error)."""
        todo = [float(t) for t in ts if float(t) not in cache]
        got = []
        if refine is not None and guide is not None and todo:
            tt = np.array(todo)
            got = refine(np.exp(tt), np.exp(chebfit.evaluate(guide, tt, a, b) + power * tt), material, walls, spread)
        elif many is not None and len(todo) > 1:
            got = many(np.exp(np.array(todo)), material, walls)
        for t, sv in zip(todo, got, strict=False):
            if sv is not None and sv.excess > 0 and em.meets(sv.error, sv.excess, node_tol):
                cache[t] = sv
        if proof is not None:  # the rest one by one from the largest: a proof there covers the smaller
            for t in sorted(todo, reverse=True):
                node(t)
        return [node(float(t)) for t in ts]

    first = next(n for width, n in routes[0].node_start if b - a <= width)

    def worth(n: int) -> bool:  # the nodes and checks cost less than the points themselves
        if routes[0].nested:  # the first count one by one, the later nodes and checks at STACKED_COST
            return first + STACKED_COST * (n - first + CHECKS) <= grid.size
        return n + CHECKS <= grid.size // 2

    if routes[0].nested:  # n -> 2n - 1, every count's nodes among the next's
        counts = [m for m in ((first - 1) * 2 ** k + 1 for k in range(12)) if worth(m)]
    else:
        counts = [n for n in NODES if n >= first and worth(n)]
    guide, spread = None, 0.0  # the coefficients of the last count that fell short (starts for the next), its estimate
    try:
        while counts:
            n = counts.pop(0)
            ts = chebfit.nodes(n, a, b)
            # the checks between the nodes (midpoints of CHECKS gaps): solved with them by
            # a vectorised route, and by a Newton route (refine) where the last count's
            # coefficients forecast that this one suffices (from its interpolant, at
            # once with the nodes); otherwise only once the estimate meets the
            # tolerance, from the interpolant under test (the start only speeds each
            # solve, which is bracketed and estimated on its own)
            mids = 0.5 * (ts[1:] + ts[:-1])
            pick = mids[np.linspace(0, mids.size - 1, CHECKS).round().astype(int)]
            ahead = refine is None or (guide is not None and chebfit.needed(guide, 0.5 * tol / em.SAFETY) <= n)
            sv = nodes(np.concatenate([ts, pick]) if ahead else ts, guide, spread)[:n]
            e = np.array([v.excess for v in sv])
            if not np.all(e > 0):
                return None
            c = chebfit.coefficients(np.log(e) - power * ts)
            node_rel = max(v.error / v.excess for v in sv)
            est = em.SAFETY * chebfit.tail(c) + chebfit.lebesgue(n) * node_rel + em.SAFETY * 8 * em.EPS
            if est > 0.5 * tol:
                # skip the counts that the coefficients' decay says fall short
                want = chebfit.needed(c, max(0.5 * tol - chebfit.lebesgue(4 * n) * node_rel, 0.05 * tol) / em.SAFETY)
                if routes[0].nested:  # nested: every count's nodes are the next's, so only the starts differ
                    if math.isfinite(want):  # (coefficients that do not fall: the next count)
                        counts = [m for m in counts if m >= want] or counts[-1:]
                else:
                    counts = sorted((m for m in counts if m >= min(want, NODES[-1])),
                                    key=lambda m: (sum(float(t) not in cache for t in chebfit.nodes(m, a, b)), -m))
                guide, spread = c, est
                continue
            direct = nodes(pick, c, est)
            interp = np.exp(chebfit.evaluate(c, pick, a, b) + power * pick)
            worst = max(0.0, max(abs(i - d.excess) / d.excess - d.error / d.excess
                                 for i, d in zip(interp, direct, strict=True)))
            if worst > est / 3:
                guide, spread = c, est
                continue
            break
        else:
            return None  # no count left that is worth solving
    except (ConvergenceError, NoThresholdError, ArithmeticError):  # a node without a threshold: per point
        return None
    t_all = np.log(grid)
    e_all = np.exp(chebfit.evaluate(c, t_all, a, b) + power * t_all)
    if not np.all(np.isfinite(e_all) & (e_all > 0)):
        return None
    return LocusArrays(grid, e_all, est * e_all, "interpolated", n)


def _batch(cfg: Configuration, grid: np.ndarray, material: Material, walls, method: str, tol: float) -> list:
    """The first route's vectorised form where it has one (``auto`` or that
    route named): a Solve per point, None where it misses the tolerance (left to
    ``solve``)."""
    routes = cfg.routes(material, walls)
    first = routes[0] if method == "auto" else next((r for r in routes if r.method == method), None)
    none: list = [None] * grid.size
    if first is None or first.many is None:
        return none
    out = []
    for sv in first.many(grid, material, walls):
        ok = sv is not None and math.isfinite(sv.excess) and sv.excess >= 0 and (
            sv.excess == 0.0 or em.meets(sv.error, sv.excess, tol))
        out.append(sv if ok else None)
    return out


def compare(sizes: Sequence[float] | np.ndarray | None = None, material: Material = DISKS, *,
            bc: str | None = None, rtol: float | None = None, names: Sequence[str | Configuration] | None = None,
            progress: Progress | None = None) -> dict[str, Locus]:
    """The loci of several configurations on one size grid, each with its default
    walls or with ``bc`` at every wall; by default the four of the thesis' Fig. 3.6."""
    grid = size_grid() if sizes is None else np.atleast_1d(np.asarray(sizes, float))
    cfgs: list[Configuration]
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
    """Growth rate of g = 0 at every (size, mu_wall), with the threshold locus beside
    it: per size row the configuration's own route where it has one (a closed form;
    a pencil in its natural coordinate on one mesh for the row), else the generic
    solver on one shared mesh per row; ``PhaseGrid.method`` says which.  ``rtol`` is on
    lambda relative to the size of the operator's terms."""
    from .stability.solver import growth_rates

    cfg = configurations.get(configuration)
    s_arr = np.atleast_1d(np.asarray(sizes, float))
    m_arr = np.atleast_1d(np.asarray(mu_walls, float))
    if s_arr.size == 0 or m_arr.size == 0:
        raise InputError("the phase grid is empty; allowed: one or more sizes and mu_wall values")
    checks.sizes(s_arr, material.A, cfg.size_symbol)
    top = material.law.mu_max
    for mw in m_arr:
        checks.in_range("mu_wall", mw, 0.0, top, lo_open=True, hi_open=True)
    rtol = checks.rtol(rtol)
    walls = walls_for(cfg, material, bc, surface, outer_radius, depth)
    lam = np.full((s_arr.size, m_arr.size), math.nan)
    err = np.full_like(lam, math.nan)
    res = np.zeros(lam.shape, int)
    thr = np.full(s_arr.size, math.nan)
    status, methods = [], []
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
        st = ["ok"] * m_arr.size
        own = cfg.growth_rates(m_arr, s, material, w, rtol)  # the configuration's route for the row
        left = list(range(m_arr.size))
        how = ["eigen"] * m_arr.size
        if own is not None:
            lam[i], err[i] = own[0], own[1]
            mine = np.isfinite(lam[i])
            left = np.nonzero(~mine)[0].tolist()
            res[i] = np.where(mine, own[2], 0)
            kind = "pencil" if own[2] else "closed"  # unknowns per solve, 0 for a formula
            how = [kind if m else "eigen" for m in mine]
            done += m_arr.size - len(left)
            if progress is not None:
                progress(done, lam.size)
        if left:
            row = growth_rates([cfg.problem(float(m_arr[j]), s, material, w) for j in left], rtol)
            for j, r in zip(left, row, strict=True):
                if isinstance(r, Exception):
                    st[j] = _reason(r)
                else:
                    lam[i, j], err[i, j], res[i, j] = r.growth_rate, r.error_estimate, r.resolution
                done += 1
                if progress is not None:
                    progress(done, lam.size)
        status.append(tuple(st))
        methods.append(tuple(how))
    for a in (s_arr, m_arr, lam, err, res, thr):
        a.setflags(write=False)
    return PhaseGrid(cfg, walls, material, s_arr, m_arr, lam, err, res, thr, tuple(status), tuple(methods))
