"""Steady flow above the threshold: ``flow`` (one state, with its profile) and
``flow_curve`` (mu_wall against the speed v, or the incline's Froude number
against the depth).

A configuration name is resolved here, once; the configuration poses the
family of fields, the pressure and the speed functional (configurations/), the
generic steady solver (steady/) solves it, and the threshold comes from the
configuration's fast routes (thresholds).  Long curves report through an
optional ``progress(done, total)`` callback.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from . import checks, configurations
from .configurations.base import Configuration, Walls
from .errors import FlowThresholdError, InputError, NoFlowError, NoThresholdError, UnresolvedError
from .materials import DISKS, Material
from .numerics.pencil import LAW_END
from .results import FlowCurve, FlowPoint, FlowResult
from .thresholds import default_rtol, solve, walls_for

Progress = Callable[[int, int], None]

DEFAULT_RTOL = 1e-9
"""Default relative tolerance on v (given mu_wall) and on mu_wall - mu_s (given v)."""
SPEED_RANGE = (1e-12, 1e3)
"""Imposed speeds allowed."""
LINEAR_EXCESS_MAX = 100.0
"""The largest mu_wall - mu_s searched for an imposed speed under the linear law
(the Jop law stops below mu_2)."""


class _Setting:
    """One configuration at one size: its walls, threshold and steady family."""

    def __init__(self, cfg: Configuration, size: float, material: Material, walls: Walls):
        from .steady.solver import FlowFamily

        self.cfg, self.size, self.material, self.walls = cfg, size, material, walls
        self.ff = FlowFamily(cfg.family(size, material, walls), cfg.pressure(size), cfg.speed_kernel(size),
                             cfg.free_surface)
        self.never = None
        self.unresolved: UnresolvedError | None = None  # the threshold lies above .where, unresolved
        try:
            s = solve(cfg, size, material, walls, "auto", default_rtol(cfg, material, walls, "auto"))
            self.e_c, self.e_c_error = s.excess, s.error
        except UnresolvedError as exc:
            self.unresolved = exc
            self.e_c, self.e_c_error = math.inf, 0.0
        except NoThresholdError as exc:
            if exc.reason != "never":
                raise
            self.never = str(exc)
            self.e_c, self.e_c_error = math.inf, 0.0
        self.resolved: Any = None  # steady.solver.Resolved: the mesh of the last solve, reused
        self._onset: tuple[float, float] | None = None
        top = material.law.mu_max - material.mu_s
        self.e_max = top * (1.0 - LAW_END) if math.isfinite(top) else LINEAR_EXCESS_MAX

    @property
    def threshold(self) -> float:
        return math.nan if self.unresolved is not None else self.material.mu_s + self.e_c

    @property
    def known(self) -> bool:
        """Whether there is a threshold with a number (not none, not unresolved)."""
        return self.never is None and self.unresolved is None

    def onset(self) -> tuple[float, float]:
        from .steady.solver import onset

        if self._onset is None:
            if not self.known:
                self._onset = (0.0, 0.0)
            else:
                self._onset = onset(self.ff, self.e_c, self.resolved)
        return self._onset

    def result(self, state, imposed: str, profile: bool = True) -> FlowResult:
        cfg, size = self.cfg, self.size
        slope, slope_err = self.onset()
        mu_wall = self.material.mu_s + state.parameter
        extras = dict(cfg.extras(state, size))
        warn = self.material.warnings_for(mu_wall, cfg.wall_symbol)
        kw = {}
        if profile:
            dist, vel, ref = cfg.velocity(state, size)
            kw = {"distance": dist, "g": state.g, "shear_rate": state.shear_rate, "velocity": vel,
                  "reference_speed": ref}
        return FlowResult(cfg, size, self.walls, self.material, mu_wall, state.parameter_error, state.speed,
                          state.speed_error, self.threshold, self.e_c_error, True, slope, slope_err, "newton",
                          state.resolution, extras, imposed=imposed, warnings=warn, **kw)

    def no_flow(self, e: float, imposed: str, why: str = "") -> FlowResult:
        extras = {k: 0.0 for k in self.cfg.extra_keys}
        slope, slope_err = self.onset() if self.known else (0.0, 0.0)
        warn = (why,) if why else ()
        return FlowResult(self.cfg, self.size, self.walls, self.material, self.material.mu_s + e, 0.0, 0.0, 0.0,
                          self.threshold if self.known else math.nan, self.e_c_error, False, slope, slope_err,
                          "none", None, extras, imposed=imposed, warnings=warn)

    # one state at an excess e (mu_wall given)
    def at_excess(self, e: float, rtol: float, start=None, profile: bool = True) -> tuple[FlowResult, object]:
        from .steady.solver import DoesNotFlow, steady

        if self.never is not None:
            return self.no_flow(e, "mu_wall", self.never), None
        if self.unresolved is not None:
            if e <= self.unresolved.where:  # below every threshold it can be
                at = self.material.mu_s + self.unresolved.where
                return self.no_flow(e, "mu_wall", f"the threshold lies above {self.cfg.wall_symbol} = {at:.10g}, "
                                    "closer to the law's pole than it is resolved"), None
            raise self.unresolved
        if e <= self.e_c:
            return self.no_flow(e, "mu_wall"), None
        try:
            state, self.resolved = steady(self.ff, e, rtol, self.resolved, start)
        except DoesNotFlow:
            if e - self.e_c <= 4 * self.e_c_error:
                return self.no_flow(e, "mu_wall", "mu_wall is within the threshold's error of it"), None
            raise
        return self.result(state, "mu_wall", profile=profile), state

    # one state at an imposed speed
    def at_speed(self, v: float, rtol: float, start=None, profile: bool = True) -> tuple[FlowResult, object]:
        from .steady.solver import at_speed

        if self.never is not None:
            raise NoFlowError(f"no speed can be imposed: {self.never}")
        if self.unresolved is not None:  # every flowing state lies above .where
            raise UnresolvedError(f"no speed can be imposed: {self.unresolved}", self.unresolved.where)
        slope, _ = self.onset()
        guess = min(self.e_c + v / slope, self.e_max) if slope > 0 else None
        try:
            state, self.resolved = at_speed(self.ff, v, self.e_c, self.e_max, rtol, self.resolved, start, guess)
        except NoFlowError as exc:
            top = self.material.mu_s + self.e_max
            limit = "mu_2, the Jop law's limit" if math.isfinite(self.material.law.mu_max) else \
                f"mu_s + {LINEAR_EXCESS_MAX:g}, the range searched"
            there = "" if exc.reached is None else f"; v = {exc.reached:.6g} there"
            raise NoFlowError(f"v={checks.fmt(v)} is not reached by any {self.cfg.wall_symbol} below {top:.6g} "
                              f"({limit}{there})", exc.reached) from None
        return self.result(state, "v", profile=profile), state


def _setting(configuration, size, material, bc, surface, outer_radius, depth) -> _Setting:
    cfg = configurations.get(configuration)
    if not isinstance(material, Material):
        walls_for(cfg, material)
    size = checks.size(size, material.A, cfg.size_symbol)
    walls = walls_for(cfg, material, bc, surface, outer_radius, depth, size)
    return _Setting(cfg, size, material, walls)


def _excess(cfg: Configuration, material: Material, mu_wall, angle_deg) -> float:
    mu_wall = checks.number("mu_wall", checks.wall_stress(cfg, mu_wall, angle_deg))
    top = material.law.mu_max
    hi = top if math.isfinite(top) else material.mu_s + LINEAR_EXCESS_MAX
    if not 0 < mu_wall < hi:
        raise InputError(f"mu_wall={checks.fmt(mu_wall)} is out of range; allowed: 0 < mu_wall < {hi:g}"
                         + (" (mu_2, the Jop law's limit)" if math.isfinite(top) else ""))
    return mu_wall - material.mu_s


def _speed(v) -> float:
    return checks.in_range("v", v, *SPEED_RANGE)


def flow(configuration: str | Configuration, size: float, mu_wall: float | None = None, material: Material = DISKS,
         *, v: float | None = None, angle_deg: float | None = None, bc: str | None = None,
         surface: str | None = None, outer_radius: float | None = None, depth: float | None = None,
         rtol: float | None = None) -> FlowResult:
    """The steady flow at wall stress ratio ``mu_wall`` (``angle_deg`` on the
    incline), or at the imposed speed ``v``, with its velocity profile.

    Below the threshold the answer is "no flow" (``flows`` False, v = 0).  The
    speed's definition per configuration is in docs/model.md ("Steady flow");
    ``rtol`` (default 1e-9) is on v when mu_wall is given and on mu_wall - mu_s
    when v is imposed.  Raises NoFlowError when no mu_wall below the law's
    limit reaches ``v``, ConvergenceError when the tolerance cannot be met.

    >>> r = flow("planar-shear", 20, 0.3)
    >>> r.flows, round(r.v, 12)   # the local law: v = (mu_wall - mu_s) / b
    (True, 0.02397260274)
    """
    st = _setting(configuration, size, material, bc, surface, outer_radius, depth)
    rtol = checks.rtol(rtol) if rtol is not None else DEFAULT_RTOL
    if v is not None:
        if mu_wall is not None or angle_deg is not None:
            raise InputError("give mu_wall (or angle_deg) or v, not both")
        return st.at_speed(_speed(v), rtol)[0]
    if mu_wall is None and angle_deg is None:
        raise InputError("give mu_wall (angle_deg on the incline) or v")
    return st.at_excess(_excess(st.cfg, material, mu_wall, angle_deg), rtol)[0]


def flow_curve(configuration: str | Configuration, sizes: float | Sequence[float] | np.ndarray,
               material: Material = DISKS, *,
               v: Sequence[float] | np.ndarray | None = None, mu_wall: Sequence[float] | np.ndarray | float | None = None,
               angle_deg: float | None = None, bc: str | None = None, surface: str | None = None,
               outer_radius: float | None = None, depth: float | None = None, rtol: float | None = None,
               progress: Progress | None = None) -> FlowCurve:
    """Steady flows over a set of control values at each size: imposed speeds
    ``v`` (mu_wall against v, the thesis' Figs. 3.3b and 3.4b), or wall stress
    ratios ``mu_wall`` (an array; or one value, or ``angle_deg`` on the incline,
    with several sizes: Pouliquen's Froude number against H).  Every point that
    can be computed is; one that cannot is a point with ``result`` None and its
    reason in ``status``.  Each size's points are solved by continuation from
    the largest control value down, on one mesh."""
    cfg = configurations.get(configuration)
    size_list = [float(s) for s in np.atleast_1d(np.asarray(sizes, float))]
    rtol = checks.rtol(rtol) if rtol is not None else DEFAULT_RTOL
    if v is not None:
        if mu_wall is not None or angle_deg is not None:
            raise InputError("give v or mu_wall (angle_deg), not both")
        controls = [_speed(x) for x in np.atleast_1d(np.asarray(v, float))]
        imposed = "v"
    else:
        if mu_wall is None and angle_deg is None:
            raise InputError("give v, mu_wall or angle_deg")
        vals = [None] if mu_wall is None else list(np.atleast_1d(np.asarray(mu_wall, float)))
        controls = [material.mu_s + _excess(cfg, material, m, angle_deg) for m in vals]
        imposed = "mu_wall"
    total = len(size_list) * len(controls)
    points: list[FlowPoint] = []
    thresholds: dict = {}
    done = 0
    for size in size_list:
        try:
            st = _setting(cfg, size, material, bc, surface, outer_radius, depth)
        except InputError:
            raise
        except FlowThresholdError as exc:
            for c in controls:
                points.append(FlowPoint(size, c, None, " ".join(str(exc).split())))
            done += len(controls)
            if progress is not None:
                progress(done, total)
            continue
        thresholds[st.size] = (st.threshold, st.e_c_error)
        order = sorted(range(len(controls)), key=lambda k: -controls[k])
        got: dict[int, FlowPoint] = {}
        start = None
        for k in order:
            c = controls[k]
            try:
                if imposed == "v":
                    res, state = st.at_speed(c, rtol, start, profile=False)
                else:
                    res, state = st.at_excess(c - material.mu_s, rtol, start, profile=False)
                got[k] = FlowPoint(st.size, c, res)
                start = state if state is not None else start
            except InputError:
                raise
            except FlowThresholdError as exc:
                got[k] = FlowPoint(st.size, c, None, " ".join(str(exc).split()))
            done += 1
            if progress is not None:
                progress(done, total)
        points.extend(got[k] for k in range(len(controls)))
    walls = walls_for(cfg, material, bc, surface, outer_radius, depth, max(size_list))
    critical = None
    if imposed == "mu_wall" and len(controls) == 1 and len(size_list) > 1:
        from .thresholds import critical_size

        try:
            critical = critical_size(cfg, controls[0], material, bc=bc, surface=surface, outer_radius=outer_radius,
                                     depth=depth).size
        except FlowThresholdError:
            critical = None  # outside the allowed size range: the curve is drawn against the size itself
    return FlowCurve(cfg, walls, material, imposed, tuple(points), thresholds, critical)


def local_flow_curve(configuration: str | Configuration, mu_wall: np.ndarray, material: Material = DISKS):
    """The size-independent local limit v(mu_wall) of the local rheology, where
    the configuration has one in closed form (see docs/model.md), else None."""
    return configurations.get(configuration).local_speed(np.asarray(mu_wall, float), material.law)
