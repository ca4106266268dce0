"""Immutable result records returned by the library."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from .materials import Material


def _head(r) -> dict:
    m = r.material
    d = {"configuration": r.configuration, "bc": r.bc, "material": m.name, "law": m.law, "mu_s": m.mu_s, "A": m.A}
    if m.law == "jop":
        d["mu_2"] = m.mu_2
    return d


@dataclass(frozen=True)
class ThresholdResult:
    """A flow threshold mu_wall (or tan(theta) on the incline) for one size.

    Attributes
    ----------
    configuration, bc : str
        Flow configuration and wall boundary condition used.
    surface : str or None
        Free-surface condition (incline only).
    material : Material
    size : float
        System size in grain diameters (H, l, R or W over d).
    threshold : float
        Flow threshold mu_wall [-] (tan(theta_stop) for the incline).
    excess : float
        ``threshold - mu_s``, carried with full relative precision (at large sizes
        ``threshold`` itself rounds towards mu_s; use ``excess``).
    error_estimate : float
        Estimated absolute error of ``threshold`` and of ``excess`` (the same
        number).  How it is obtained depends on ``method`` (see the method's
        docstring): a rounding bound for the exact incline formula, a
        root-bracket plus function-noise bound for closed-form roots, the
        difference of two resolutions plus a round-off floor for spectral
        solves, and the working precision for mpmath.
    method : str
        Route actually used (``closed``, ``spectral``, ``mpmath``, ``eigen``).
    resolution : int or None
        Collocation degree (spectral/eigen) or mpmath digits; None otherwise.
    warnings : tuple of str
        Non-fatal remarks (e.g. threshold outside the law's validated range).
    outer : float or None
        Annular: outer wall radius R_o/d; shear-gravity: layer depth/d (the
        finite DEM cell, generic solver); None for the unbounded closed form.
    """

    configuration: str
    bc: str
    material: Material
    size: float
    threshold: float
    excess: float
    error_estimate: float
    method: str
    resolution: int | None = None
    surface: str | None = None
    warnings: tuple[str, ...] = field(default=())
    outer: float | None = None

    @property
    def value(self) -> float:
        """Alias of ``threshold``."""
        return self.threshold

    @property
    def relative_error(self) -> float:
        """Estimated relative error of ``excess``."""
        return self.error_estimate / abs(self.excess) if self.excess else math.inf

    @property
    def theta_deg(self) -> float | None:
        """Incline only: theta_stop = atan(threshold) in degrees."""
        if self.configuration != "incline":
            return None
        return math.degrees(math.atan(self.threshold))

    @property
    def theta_deg_error(self) -> float | None:
        if self.configuration != "incline":
            return None
        return math.degrees(self.error_estimate / (1.0 + self.threshold**2))

    def to_dict(self) -> dict:
        d = _head(self)
        d.update(size=self.size, threshold=self.threshold, excess=self.excess, error_estimate=self.error_estimate,
                 method=self.method, resolution=self.resolution)
        if self.configuration == "incline":
            d.update(surface=self.surface, theta_deg=self.theta_deg, theta_deg_error=self.theta_deg_error)
        if self.outer is not None:
            d["outer"] = self.outer
        d["warnings"] = list(self.warnings)
        return d


@dataclass(frozen=True)
class CriticalSizeResult:
    """The smallest size that can flow at a given mu_wall (the inverse problem).

    ``size`` is 0.0 when the configuration has no size effect (incline with
    Neumann conditions at both ends), with a remark in ``warnings``.
    ``error_estimate`` is absolute, on ``size``: the threshold's error mapped
    through the local slope d(size)/d(mu_wall), plus the root bracket.
    """

    configuration: str
    bc: str
    material: Material
    mu_wall: float
    size: float
    error_estimate: float
    method: str
    surface: str | None = None
    warnings: tuple[str, ...] = field(default=())

    def to_dict(self) -> dict:
        d = _head(self)
        d.update(mu_wall=self.mu_wall, size=self.size, error_estimate=self.error_estimate, method=self.method)
        if self.configuration == "incline":
            d.update(surface=self.surface, theta_deg=math.degrees(math.atan(self.mu_wall)))
        d["warnings"] = list(self.warnings)
        return d
