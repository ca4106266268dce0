"""Loci (threshold against size) and the four-configuration comparison.

No terminal code here: long runs report through an optional
``progress(done, total)`` callback.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from .api import CONFIGURATIONS, get_configuration, threshold
from .errors import InputError, check_positive
from .materials import DISKS, Material
from .results import ThresholdResult

CSV_COLUMNS = (
    "configuration", "bc", "surface", "material", "law", "mu_s", "A", "mu_2", "size", "threshold", "excess",
    "error_estimate", "theta_deg", "method", "resolution", "warning",
)

Progress = Callable[[int, int], None]


def size_grid(min_size: float = 1.0, max_size: float = 200.0, points: int = 200, log: bool = False) -> np.ndarray:
    """Sizes from ``min_size`` to ``max_size`` (linear, or geometric with ``log``)."""
    lo = check_positive("min size", min_size)
    hi = check_positive("max size", max_size)
    if not lo < hi:
        raise InputError(f"size range {lo:g}..{hi:g} is empty; allowed: min < max")
    if not (isinstance(points, (int, np.integer)) and 2 <= points <= 100000):
        raise InputError(f"points={points!r} is out of range; allowed: 2 <= points <= 100000")
    return np.geomspace(lo, hi, points) if log else np.linspace(lo, hi, points)


@dataclass(frozen=True)
class Locus:
    """Thresholds of one configuration over a set of sizes.

    Arrays ``sizes``, ``thresholds``, ``excess``, ``error_estimates`` (absolute)
    and, for the incline, ``theta_deg``; the per-point records in ``results``.
    """

    configuration: str
    bc: str
    material: Material
    results: tuple[ThresholdResult, ...]
    surface: str | None = None
    sizes: np.ndarray = field(init=False, repr=False)
    thresholds: np.ndarray = field(init=False, repr=False)
    excess: np.ndarray = field(init=False, repr=False)
    error_estimates: np.ndarray = field(init=False, repr=False)

    def __post_init__(self):
        for name, attr in (("sizes", "size"), ("thresholds", "threshold"), ("excess", "excess"),
                           ("error_estimates", "error_estimate")):
            a = np.array([getattr(r, attr) for r in self.results], float)
            a.setflags(write=False)
            object.__setattr__(self, name, a)

    @property
    def theta_deg(self) -> np.ndarray | None:
        if self.configuration != "incline":
            return None
        return np.degrees(np.arctan(self.thresholds))

    def rows(self):
        return [result_row(r) for r in self.results]

    def to_csv(self, path) -> None:
        """Write one self-describing row per point (atomically; ``-`` = stdout)."""
        from .export import write_csv

        write_csv(path, CSV_COLUMNS, self.rows())


def result_row(r: ThresholdResult) -> list:
    m = r.material
    return [
        r.configuration, r.bc, r.surface, m.name, m.law, m.mu_s, m.A, m.mu_2, r.size, r.threshold, r.excess,
        r.error_estimate, r.theta_deg, r.method, r.resolution, "; ".join(r.warnings) or None,
    ]


def locus(
    configuration: str,
    sizes: Sequence[float] | np.ndarray | None = None,
    material: Material = DISKS,
    bc: str | None = None,
    method: str = "auto",
    surface: str | None = None,
    rtol: float | None = None,
    progress: Progress | None = None,
) -> Locus:
    """Thresholds at each size (default: 200 sizes from 1 to 200, as the thesis
    figures).  Every point is an independent ``threshold`` call, so each carries
    its own error estimate."""
    cfg = get_configuration(configuration)
    if sizes is None:
        sizes = size_grid()
    sizes = np.atleast_1d(np.asarray(sizes, dtype=float))
    if sizes.size == 0:
        raise InputError("sizes is empty; allowed: one or more sizes > 0")
    for s in sizes:
        check_positive("size", s)
    fast = _batch(cfg, sizes, material, bc, method, surface, rtol)
    out = []
    for i, s in enumerate(sizes):
        out.append(fast[i] or threshold(cfg.name, float(s), material, bc, method, surface, rtol))
        if progress is not None:
            progress(i + 1, sizes.size)
    return Locus(cfg.name, out[0].bc, material, tuple(out), out[0].surface)


def _batch(cfg, sizes, material, bc, method, surface, rtol) -> list:
    """The configuration's vectorised first route where it has one (``auto`` or
    that route named), each point kept only if it meets its tolerance; None
    marks the points left to the per-point chain."""
    from .api import _check_common, default_rtol, make_result

    none = [None] * sizes.size
    chain = cfg.auto_chain(material)
    if cfg.solve_many is None or (material.law != "linear" and cfg.name != "incline") or method not in ("auto", chain[0]):
        return none
    bc, surface, tol = _check_common(cfg, bc, surface, method, rtol)
    extra = (surface,) if cfg.name == "incline" else ()
    out = []
    for s, r in zip(sizes, cfg.solve_many(sizes, material, bc, *extra), strict=True):
        t = tol if tol is not None else default_rtol(float(s), material, method, cfg)
        out.append(make_result(cfg, float(s), material, bc, surface, r) if r and r.error <= t * r.excess else None)
    return out


def compare(
    sizes: Sequence[float] | np.ndarray | None = None,
    material: Material = DISKS,
    rtol: float | None = None,
    progress: Progress | None = None,
) -> dict[str, Locus]:
    """All four loci with their default wall conditions on one size grid
    (thesis Fig. 3.6)."""
    if sizes is None:
        sizes = size_grid()
    sizes = np.atleast_1d(np.asarray(sizes, float))
    total = sizes.size * len(CONFIGURATIONS)
    done = [0]

    def step(i, n):
        done[0] += 1
        if progress is not None:
            progress(done[0], total)

    return {name: locus(name, sizes, material, rtol=rtol, progress=step) for name in CONFIGURATIONS}


PHASE_COLUMNS = (
    "configuration", "bc", "surface", "material", "mu_s", "A", "size", "mu_wall", "growth_rate", "growth_rate_error",
    "flows", "threshold", "resolution",
)


@dataclass(frozen=True)
class PhaseGrid:
    """Growth rate lambda on a (size, mu_wall) grid: flow where lambda > 0.

    ``growth_rate[i, j]`` is at ``sizes[i]``, ``mu_walls[j]`` (generic solver);
    ``thresholds[i]`` is the threshold at ``sizes[i]`` (default route), so the
    sign of lambda can be read against it."""

    configuration: str
    bc: str
    material: Material
    surface: str | None
    sizes: np.ndarray
    mu_walls: np.ndarray
    growth_rate: np.ndarray
    growth_rate_error: np.ndarray
    resolution: np.ndarray
    thresholds: np.ndarray

    @property
    def flows(self) -> np.ndarray:
        return self.growth_rate > 0

    def rows(self):
        m = self.material
        for i, s in enumerate(self.sizes):
            for j, mw in enumerate(self.mu_walls):
                yield [self.configuration, self.bc, self.surface, m.name, m.mu_s, m.A, float(s), float(mw),
                       float(self.growth_rate[i, j]), float(self.growth_rate_error[i, j]),
                       bool(self.growth_rate[i, j] > 0), float(self.thresholds[i]), int(self.resolution[i, j])]

    def to_csv(self, path) -> None:
        """One row per grid point (long format: pandas reads it as is)."""
        from .export import write_csv

        write_csv(path, PHASE_COLUMNS, self.rows())


def phase(
    configuration: str,
    mu_walls: Sequence[float] | np.ndarray,
    sizes: Sequence[float] | np.ndarray,
    material: Material = DISKS,
    bc: str | None = None,
    surface: str | None = None,
    rtol: float = 1e-8,
    progress: Progress | None = None,
) -> PhaseGrid:
    """Growth rate of g = 0 at every (size, mu_wall) (generic solver), with the
    threshold locus beside it.  ``rtol`` is on lambda relative to the size of
    the operator's terms."""
    from .stability.configs import problem_for
    from .stability.solver import growth_rate

    cfg = get_configuration(configuration)
    sizes = np.atleast_1d(np.asarray(sizes, float))
    mws = np.atleast_1d(np.asarray(mu_walls, float))
    if sizes.size == 0 or mws.size == 0:
        raise InputError("the phase grid is empty; allowed: one or more sizes and mu_wall values")
    for s in sizes:
        check_positive("size", s)
    for mw in mws:
        check_positive("mu_wall", mw)
        if material.law == "jop" and mw >= material.mu_2:
            raise InputError(f"mu_wall={mw:g} is out of range; allowed: < mu_2={material.mu_2:g} (Jop law)")
    first = threshold(cfg.name, float(sizes[0]), material, bc, "auto", surface)
    bc, surface = first.bc, first.surface
    lam = np.empty((sizes.size, mws.size))
    err = np.empty_like(lam)
    res = np.empty(lam.shape, int)
    thr = np.empty(sizes.size)
    total, done = lam.size, 0
    for i, s in enumerate(sizes):
        thr[i] = threshold(cfg.name, float(s), material, bc, "auto", surface).threshold
        for j, mw in enumerate(mws):
            r = growth_rate(problem_for(cfg.name, float(s), float(mw), material, bc, surface), rtol=rtol)
            lam[i, j], err[i, j], res[i, j] = r.growth_rate, r.error_estimate, r.resolution
            done += 1
            if progress is not None:
                progress(done, total)
    for a in (sizes, mws, lam, err, res, thr):
        a.setflags(write=False)
    return PhaseGrid(cfg.name, bc, material, surface, sizes, mws, lam, err, res, thr)
