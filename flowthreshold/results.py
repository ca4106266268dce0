"""Immutable result records.  Each owns its layout: ``to_dict()`` (JSON, one
fixed set of keys, None where a field does not apply) and, for tables,
``COLUMNS`` with ``rows()`` (CSV; ``to_records()`` gives dicts that pandas
reads as is)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .configurations.base import Configuration, Walls
from .materials import Material

MATERIAL_KEYS = ("material", "law", "mu_s", "A", "b", "mu_2", "I0")


def _material(m: Material) -> dict[str, Any]:
    d = m.to_dict()
    return {"material": d["name"], "law": d["law"], "mu_s": d["mu_s"], "A": d["A"], "b": d["b"], "mu_2": d["mu_2"],
            "I0": d["I0"]}


def _walls(cfg: Configuration, walls: Walls) -> dict[str, Any]:
    outer = cfg.outer.name if cfg.outer is not None and walls.outer is not None else None
    return {"bc": walls.bc, "surface": walls.surface,
            "outer_radius": walls.outer if outer == "outer_radius" else None,
            "depth": walls.outer if outer == "depth" else None}


def _angle(tan: float) -> float:
    return math.degrees(math.atan(tan))


@dataclass(frozen=True)
class ThresholdResult:
    """The flow threshold of one configuration at one size.

    Attributes
    ----------
    configuration : Configuration
    size : float
        The configuration's size over d (H, l, R or W) [-].
    walls : Walls
        Wall conditions used (bc, surface, outer wall).
    material : Material
    threshold : float
        mu_wall at the threshold (tan(theta_stop) on the incline) [-].
    excess : float
        ``threshold - mu_s`` with full relative precision (at large sizes
        ``threshold`` rounds towards mu_s: use ``excess``).
    error_estimate : float
        Absolute, on ``threshold`` and ``excess`` alike (numerics.errormodel).
    method : str
        Route used (``closed``, ``spectral``, ``mpmath``, ``eigen``).
    resolution : int or None
        Unknowns of a spectral or eigen solve, mpmath digits, None for a formula.
    warnings : tuple of str
    """

    configuration: Configuration
    size: float
    walls: Walls
    material: Material
    threshold: float
    excess: float
    error_estimate: float
    method: str
    resolution: int | None = None
    warnings: tuple[str, ...] = ()

    COLUMNS = ("configuration", "size_symbol", "size", "bc", "surface", "outer_radius", "depth", *MATERIAL_KEYS,
               "threshold", "excess", "error_estimate", "relative_error", "theta_deg", "theta_deg_error", "method",
               "resolution", "status", "warning")

    @classmethod
    def of(cls, cfg: Configuration, size: float, walls: Walls, material: Material, excess: float, error: float,
           method: str, resolution: int | None) -> ThresholdResult:
        """The result for a computed excess, with its remarks (a threshold outside the
        law's fitted range; no size effect)."""
        value = material.mu_s + excess
        warn = material.warnings_for(value, cfg.wall_symbol)
        if cfg.no_size_effect(walls):
            warn += ("no size effect with Neumann conditions everywhere: the threshold is mu_s at every size",)
        return cls(cfg, size, walls, material, value, excess, error, method, resolution, warn)

    @property
    def relative_error(self) -> float:
        """Estimated relative error of ``excess`` (0 where the excess is exactly 0)."""
        return self.error_estimate / self.excess if self.excess else 0.0

    @property
    def theta_deg(self) -> float | None:
        """theta_stop = atan(threshold) in degrees, for a slope configuration (incline)."""
        return _angle(self.threshold) if self.configuration.angle else None

    @property
    def theta_deg_error(self) -> float | None:
        if not self.configuration.angle:
            return None
        return math.degrees(self.error_estimate / (1.0 + self.threshold**2))

    def to_dict(self) -> dict[str, Any]:
        return {"configuration": self.configuration.name, "size_symbol": self.configuration.size_symbol,
                "size": self.size, **_walls(self.configuration, self.walls), **_material(self.material),
                "threshold": self.threshold, "excess": self.excess, "error_estimate": self.error_estimate,
                "relative_error": self.relative_error, "theta_deg": self.theta_deg,
                "theta_deg_error": self.theta_deg_error, "method": self.method, "resolution": self.resolution,
                "status": "ok", "warnings": list(self.warnings)}

    def row(self) -> list:
        d = self.to_dict()
        d["warning"] = "; ".join(self.warnings) or None
        return [d[c] for c in self.COLUMNS]


@dataclass(frozen=True)
class CriticalSizeResult:
    """The size at which ``mu_wall`` is the threshold (smaller systems do not flow).

    ``size`` is 0.0 when the configuration has no size effect (then every size
    flows above mu_s; a remark in ``warnings``).  ``error_estimate`` is absolute,
    on ``size``."""

    configuration: Configuration
    mu_wall: float
    walls: Walls
    material: Material
    size: float
    error_estimate: float
    method: str
    warnings: tuple[str, ...] = ()

    def to_dict(self) -> dict[str, Any]:
        c = self.configuration
        return {"configuration": c.name, "size_symbol": c.size_symbol, "mu_wall": self.mu_wall,
                "theta_deg": _angle(self.mu_wall) if c.angle else None, **_walls(c, self.walls),
                **_material(self.material), "size": self.size, "error_estimate": self.error_estimate,
                "method": self.method, "status": "ok", "warnings": list(self.warnings)}


@dataclass(frozen=True)
class LocusPoint:
    """One size of a locus: its ThresholdResult, or why it could not be computed."""

    size: float
    result: ThresholdResult | None
    status: str = "ok"


@dataclass(frozen=True)
class LocusArrays:
    """A locus evaluated at once (an interpolant over the sizes): the excess and its
    absolute error at every size, all finite, with the route's method and resolution."""

    sizes: np.ndarray
    excess: np.ndarray
    errors: np.ndarray
    method: str
    resolution: int | None


@dataclass(frozen=True)
class Locus:
    """Thresholds of one configuration over a set of sizes.

    ``points`` hold every size in order; a point that could not be computed has
    ``result`` None and its reason in ``status``.  The arrays (``sizes``,
    ``thresholds``, ``excess``, ``error_estimates``) are NaN there.  ``route``
    says how the locus was computed.  ``given`` is the points, or the arrays of a
    locus evaluated at once (then the points are made when first asked for: a
    10,000-point locus costs its arrays, not 10,000 objects)."""

    configuration: Configuration
    walls: Walls
    material: Material
    given: tuple[LocusPoint, ...] | LocusArrays = field(repr=False)
    route: str = "per-point"
    sizes: np.ndarray = field(init=False, repr=False)
    thresholds: np.ndarray = field(init=False, repr=False)
    excess: np.ndarray = field(init=False, repr=False)
    error_estimates: np.ndarray = field(init=False, repr=False)

    COLUMNS = ThresholdResult.COLUMNS

    def __post_init__(self) -> None:
        g = self.given
        if isinstance(g, LocusArrays):
            s, ex, er = (np.array(a, float) for a in (g.sizes, g.excess, g.errors))
        else:
            def arr(attr):
                return np.array([getattr(p.result, attr) if p.result is not None else math.nan for p in g], float)

            s = np.array([p.size for p in g], float)
            ex, er = arr("excess"), arr("error_estimate")
        thr = self.material.mu_s + ex
        for name, a in (("sizes", s), ("thresholds", thr), ("excess", ex), ("error_estimates", er)):
            a.setflags(write=False)
            object.__setattr__(self, name, a)

    @property
    def points(self) -> tuple[LocusPoint, ...]:
        g = self.given
        if not isinstance(g, LocusArrays):
            return g
        made = self.__dict__.get("_points")
        if made is None:
            c, w, m = self.configuration, self.walls, self.material
            made = tuple(LocusPoint(s, ThresholdResult.of(c, s, w, m, e, r, g.method, g.resolution))
                         for s, e, r in zip(g.sizes.tolist(), g.excess.tolist(), g.errors.tolist(), strict=True))
            object.__setattr__(self, "_points", made)
        return made

    @property
    def results(self) -> tuple[ThresholdResult, ...]:
        """The points that were computed."""
        return tuple(p.result for p in self.points if p.result is not None)

    @property
    def failed(self) -> tuple[LocusPoint, ...]:
        return tuple(p for p in self.points if p.result is None)

    @property
    def theta_deg(self) -> np.ndarray | None:
        return np.degrees(np.arctan(self.thresholds)) if self.configuration.angle else None

    def rows(self) -> list[list]:
        out = []
        for p in self.points:
            if p.result is not None:
                out.append(p.result.row())
            else:
                blank: dict[str, Any] = {c: None for c in self.COLUMNS}
                blank.update({"configuration": self.configuration.name, "size_symbol": self.configuration.size_symbol,
                              "size": p.size, **_walls(self.configuration, self.walls), **_material(self.material),
                              "status": p.status})
                out.append([blank[c] for c in self.COLUMNS])
        return out

    def to_records(self) -> list[dict[str, Any]]:
        """One dict per point with the CSV columns (``pandas.DataFrame(locus.to_records())``)."""
        return [dict(zip(self.COLUMNS, r, strict=True)) for r in self.rows()]

    def to_dict(self) -> dict[str, Any]:
        return {"configuration": self.configuration.name, "route": self.route, "points": self.to_records()}

    def to_csv(self, path) -> None:
        """Write one row per point (atomically; ``-`` for stdout)."""
        from .export import write_csv

        write_csv(path, self.COLUMNS, self.rows())


@dataclass(frozen=True)
class PhaseGrid:
    """Growth rate lambda on a (size, mu_wall) grid: flow where lambda > 0.

    ``growth_rate[i, j]`` at ``sizes[i]``, ``mu_walls[j]``, with its error;
    NaN and a ``status`` where a point could not be computed; ``thresholds[i]``
    from the configuration's default route, to read the sign against;
    ``resolution`` the unknowns of each solve (0 where the growth rate is a closed
    form: the incline and planar shear); ``method`` which route gave each value:
    ``closed`` (a formula), ``pencil`` (the configuration's own pencil in its
    natural coordinate, one mesh per row) or ``eigen`` (the generic solver)."""

    configuration: Configuration
    walls: Walls
    material: Material
    sizes: np.ndarray
    mu_walls: np.ndarray
    growth_rate: np.ndarray
    growth_rate_error: np.ndarray
    resolution: np.ndarray
    thresholds: np.ndarray
    status: tuple[tuple[str, ...], ...]
    method: tuple[tuple[str, ...], ...]

    COLUMNS = ("configuration", "size_symbol", "size", "mu_wall", "bc", "surface", "outer_radius", "depth",
               *MATERIAL_KEYS, "growth_rate", "growth_rate_error", "flows", "threshold", "resolution", "method",
               "status")

    @property
    def flows(self) -> np.ndarray:
        return self.growth_rate > 0

    def rows(self) -> list[list]:
        c = self.configuration
        head = {**_walls(c, self.walls), **_material(self.material)}
        out = []
        for i, s in enumerate(self.sizes):
            for j, mw in enumerate(self.mu_walls):
                lam = float(self.growth_rate[i, j])
                ok = math.isfinite(lam)
                d = {"configuration": c.name, "size_symbol": c.size_symbol, "size": float(s), "mu_wall": float(mw),
                     **head, "growth_rate": lam if ok else None,
                     "growth_rate_error": float(self.growth_rate_error[i, j]) if ok else None,
                     "flows": bool(lam > 0) if ok else None, "threshold": float(self.thresholds[i]),
                     "resolution": int(self.resolution[i, j]) if ok else None,
                     "method": self.method[i][j] if ok else None, "status": self.status[i][j]}
                out.append([d[k] for k in self.COLUMNS])
        return out

    def to_records(self) -> list[dict[str, Any]]:
        return [dict(zip(self.COLUMNS, r, strict=True)) for r in self.rows()]

    def to_dict(self) -> dict[str, Any]:
        return {"configuration": self.configuration.name, "points": self.to_records()}

    def to_csv(self, path) -> None:
        from .export import write_csv

        write_csv(path, self.COLUMNS, self.rows())


FLOW_EXTRAS = ("surface_speed", "mean_speed", "froude", "flow_rate")
"""Configuration-specific outputs of a steady flow (None where they do not apply)."""


@dataclass(frozen=True)
class FlowResult:
    """One steady flow of one configuration at one size (immutable).

    Attributes
    ----------
    mu_wall, mu_wall_error : float
        The wall stress ratio (tan(theta) on the incline) and its absolute error
        (0 when it was given; the estimate when the speed was imposed).
    v, v_error : float
        The configuration's dimensionless speed (docs/model.md, "Steady flow";
        the surface speed on the incline) and its absolute error (0 when imposed).
    threshold, threshold_error : float
        The flow threshold at this size (mu_wall at which v -> 0).
    flows : bool
        False below the threshold: then v = 0 and there is no profile.
    onset_slope, onset_slope_error : float
        dv/dmu_wall at the threshold (weakly nonlinear solvability condition).
    surface_speed, mean_speed, froude, flow_rate : float or None
        Incline: u(0), ubar = (1/H) int u dz, Fr = ubar / sqrt(H); chute: the
        flow rate 2 int_0^{W/2} u dy; None elsewhere.
    method, resolution : str, int
        ``newton`` (spectral elements) or ``none`` (no flow); unknowns of the solve.
    distance, g, shear_rate, velocity : ndarray
        The profile on the solve's nodes (distance from the moving wall, the
        wall, or the free surface; velocity in the units of v times the size);
        ``velocity_ratio`` = velocity / its value at the reference wall.
    """

    configuration: Configuration
    size: float
    walls: Walls
    material: Material
    mu_wall: float
    mu_wall_error: float
    v: float
    v_error: float
    threshold: float
    threshold_error: float
    flows: bool
    onset_slope: float
    onset_slope_error: float
    method: str
    resolution: int | None
    extras: dict = field(default_factory=dict)
    distance: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    g: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    shear_rate: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    velocity: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    reference_speed: float = 0.0
    imposed: str = "mu_wall"
    warnings: tuple[str, ...] = ()

    COLUMNS = ("configuration", "size_symbol", "size", "bc", "surface", "outer_radius", "depth", *MATERIAL_KEYS,
               "imposed", "mu_wall", "mu_wall_error", "theta_deg", "v", "v_error", "threshold", "threshold_error",
               "flows", "onset_slope", "onset_slope_error", *FLOW_EXTRAS, "method", "resolution", "status", "warning")
    PROFILE_COLUMNS = ("distance", "g", "shear_rate", "velocity", "velocity_ratio")

    @property
    def velocity_ratio(self) -> np.ndarray:
        return self.velocity / self.reference_speed if self.reference_speed else np.zeros_like(self.velocity)

    def to_dict(self, profile: bool = False) -> dict[str, Any]:
        c = self.configuration
        d = {"configuration": c.name, "size_symbol": c.size_symbol, "size": self.size, **_walls(c, self.walls),
             **_material(self.material), "imposed": self.imposed, "mu_wall": self.mu_wall,
             "mu_wall_error": self.mu_wall_error, "theta_deg": _angle(self.mu_wall) if c.angle else None,
             "v": self.v, "v_error": self.v_error, "threshold": self.threshold,
             "threshold_error": self.threshold_error, "flows": self.flows, "onset_slope": self.onset_slope,
             "onset_slope_error": self.onset_slope_error, **{k: self.extras.get(k) for k in FLOW_EXTRAS},
             "method": self.method, "resolution": self.resolution, "status": "ok" if self.flows else "no flow",
             "warnings": list(self.warnings)}
        if profile:
            d["profile"] = {k: v.tolist() for k, v in zip(self.PROFILE_COLUMNS, self.profile_arrays(), strict=True)}
        return d

    def row(self) -> list:
        d = self.to_dict()
        d["warning"] = "; ".join(self.warnings) or None
        return [d[k] for k in self.COLUMNS]

    def profile_arrays(self) -> tuple[np.ndarray, ...]:
        """The profile ordered by distance, element end nodes once."""
        x = np.ravel(self.distance)
        keep = np.concatenate([[True], np.diff(x) > 0]) if x.size else np.zeros(0, bool)
        return tuple(np.ravel(a)[keep] for a in (self.distance, self.g, self.shear_rate, self.velocity,
                                                  self.velocity_ratio))

    def profile_rows(self) -> list[list]:
        return [list(map(float, r)) for r in zip(*self.profile_arrays(), strict=True)]

    def profile_csv(self, path) -> None:
        """The profile, one row per node (atomically; ``-`` for stdout)."""
        from .export import write_csv

        write_csv(path, self.PROFILE_COLUMNS, self.profile_rows())


@dataclass(frozen=True)
class FlowPoint:
    """One point of a flow curve: its FlowResult (no profile), or why it failed."""

    size: float
    control: float
    result: FlowResult | None
    status: str = "ok"


@dataclass(frozen=True)
class FlowCurve:
    """Steady flows of one configuration: mu_wall against v at one or more sizes
    (or, on the incline, against the depth at one angle).  ``points`` in order;
    ``thresholds`` maps each size to its threshold (the plateau)."""

    configuration: Configuration
    walls: Walls
    material: Material
    imposed: str
    points: tuple[FlowPoint, ...]
    thresholds: dict
    critical_size: float | None = None
    """With one mu_wall and several sizes: the size below which it does not flow
    (H_stop on the incline), when it lies in the allowed range."""

    COLUMNS = FlowResult.COLUMNS

    def rows(self) -> list[list]:
        out = []
        c = self.configuration
        for p in self.points:
            if p.result is not None:
                out.append(p.result.row())
                continue
            blank: dict[str, Any] = {k: None for k in self.COLUMNS}
            blank.update({"configuration": c.name, "size_symbol": c.size_symbol, "size": p.size,
                          **_walls(c, self.walls), **_material(self.material), "imposed": self.imposed,
                          self.imposed: p.control, "status": p.status})
            out.append([blank[k] for k in self.COLUMNS])
        return out

    def to_records(self) -> list[dict[str, Any]]:
        return [dict(zip(self.COLUMNS, r, strict=True)) for r in self.rows()]

    def to_dict(self) -> dict[str, Any]:
        thresholds = [{"size": s, "threshold": t[0], "threshold_error": t[1]} for s, t in self.thresholds.items()]
        return {"configuration": self.configuration.name, "imposed": self.imposed,
                "critical_size": self.critical_size, "thresholds": thresholds, "points": self.to_records()}

    def to_csv(self, path) -> None:
        from .export import write_csv

        write_csv(path, self.COLUMNS, self.rows())

    @property
    def failed(self) -> tuple[FlowPoint, ...]:
        return tuple(p for p in self.points if p.result is None)

    def series(self, size: float) -> tuple[np.ndarray, np.ndarray]:
        """(v, mu_wall) of the computed points at one size, in order."""
        pts = [p.result for p in self.points if p.result is not None and p.size == size]
        return np.array([r.v for r in pts]), np.array([r.mu_wall for r in pts])


@dataclass(frozen=True)
class PlateauLocus:
    """A threshold locus beside mu_wall at one imposed speed ``v`` at every size:
    the plateau a DEM run at that wall speed reads.  Rows are the locus' columns
    followed by ``v``, ``mu_wall_at_v``, ``mu_wall_at_v_error`` and ``flow_status``."""

    locus: Locus
    curve: FlowCurve
    v: float

    COLUMNS = (*Locus.COLUMNS, "v", "mu_wall_at_v", "mu_wall_at_v_error", "flow_status")

    @property
    def configuration(self) -> Configuration:
        return self.locus.configuration

    @property
    def mu_wall_at_v(self) -> np.ndarray:
        return np.array([p.result.mu_wall if p.result is not None else math.nan for p in self.curve.points])

    @property
    def failed(self) -> tuple:
        return (*self.locus.failed, *self.curve.failed)

    def rows(self) -> list[list]:
        out = []
        for row, p in zip(self.locus.rows(), self.curve.points, strict=True):
            r = p.result
            out.append([*row, self.v, None if r is None else r.mu_wall, None if r is None else r.mu_wall_error,
                        p.status])
        return out

    def to_records(self) -> list[dict[str, Any]]:
        return [dict(zip(self.COLUMNS, r, strict=True)) for r in self.rows()]

    def to_dict(self) -> dict[str, Any]:
        return {**self.locus.to_dict(), "v": self.v, "points": self.to_records()}
