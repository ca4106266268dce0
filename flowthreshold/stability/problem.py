"""The linear-stability problem, defined and validated apart from its solver."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from dataclasses import field as dc_field

import numpy as np

from .. import checks
from ..errors import InputError
from ..materials import DISKS, Material

GEOMETRIES = {"cartesian": 0, "cylindrical": 1, "spherical": 2}
BC_KINDS = ("neumann", "dirichlet", "robin", "decay")


@dataclass(frozen=True)
class BC:
    """Homogeneous condition on g at one end of the domain.

    ``neumann``: g' = 0.  ``dirichlet``: g = 0.  ``decay``: g -> 0 at an
    infinite end.  ``robin``: g' = k g, with g' the derivative along +x at
    *both* ends (so at the left end k < 0 pumps and k > 0 damps; at the right
    end k > 0 pumps and k < 0 damps).  Text form: ``neumann``, ``dirichlet``,
    ``decay``, ``robin:K`` (:meth:`parse`).
    """

    kind: str
    k: float = 0.0

    def __post_init__(self) -> None:
        checks.choice("bc", self.kind, BC_KINDS)
        object.__setattr__(self, "k", checks.number("robin coefficient k", self.k))
        if self.kind != "robin" and self.k != 0.0:
            raise InputError(f"bc={self.kind!r} takes no coefficient; allowed: robin:k")

    @classmethod
    def parse(cls, text: BC | str) -> BC:
        """``neumann``, ``dirichlet``, ``decay`` or ``robin:k``."""
        if isinstance(text, BC):
            return text
        if not isinstance(text, str):
            raise InputError(f"bc={text!r} is not known; allowed: neumann, dirichlet, decay, robin:k")
        kind, sep, k = text.strip().lower().partition(":")
        if kind == "robin":
            if not k:
                raise InputError(f"bc {text!r} needs a coefficient; allowed: robin:k, e.g. robin:-0.5")
            return cls("robin", checks.number("robin coefficient k", k))
        if sep or kind not in BC_KINDS:
            raise InputError(f"bc {text!r} is not known; allowed: neumann, dirichlet, decay, robin:k")
        return cls(kind)

    def text(self) -> str:
        return f"robin:{self.k:g}" if self.kind == "robin" else self.kind


@dataclass(frozen=True)
class StabilityProblem:
    """L g = A^2 lap(g) + S(mu(x)) g on ``domain``, a condition at each end.

    Parameters
    ----------
    field : callable
        Vectorised mu(x) [-], x in grain diameters.
    domain : (a, b)
        ``a < b``, finite ``a``; ``b`` may be ``math.inf`` (then ``bc_right`` is
        ``decay``).  |a|, |b| <= 1e12 at finite ends.
    material : Material
        A and the law giving S(mu) (linear: mu - mu_s; Jop: dmu (mu - mu_s)/(mu_2 - mu)).
    geometry : {"cartesian", "cylindrical", "spherical"}
        lap g = g'' + (m/x) g', m = 0, 1, 2.
    bc_left, bc_right : BC or str
        Default Neumann; ``bc_right`` defaults to ``decay`` at an infinite end.
    breakpoints : tuple of float
        Points inside the domain where the field has a kink or a jump; the
        solver puts an element boundary there.
    singular_point : float, optional
        A singularity x0 <= a of the field just outside (or at) the left end:
        the solver grades its elements towards it.  Radial geometries grade
        towards x = 0 by themselves.
    excess : callable, optional
        mu(x) - mu_s computed without cancellation (where mu is close to mu_s
        forming it from ``field`` loses digits: 1e-7 relative at an excess of
        1e-9).  The source S is taken from it when given.
    gap : callable, optional
        mu_max - mu(x) computed without cancellation, for a law singular at
        mu_max (Jop: S ~ 1/(mu_2 - mu)); forming it from the excess leaves
        rounding noise of relative size eps mu_2/(mu_2 - mu), which no mesh resolves.
    origin : float
        Where x = 0 lies in the geometry's radius: the Laplacian's weight is
        (origin + x)^m.  A problem far from the origin (an annulus of inner
        radius 1e12) is posed in the distance from its wall, x = r - R, so that
        double precision resolves the wall layer.  Default 0.
    """

    field: Callable[[np.ndarray], np.ndarray]
    domain: tuple[float, float]
    material: Material = DISKS
    geometry: str = "cartesian"
    bc_left: BC | str = "neumann"
    bc_right: BC | str | None = None
    breakpoints: tuple[float, ...] = ()
    singular_point: float | None = None
    excess: Callable[[np.ndarray], np.ndarray] | None = None
    origin: float = 0.0
    gap: Callable[[np.ndarray], np.ndarray] | None = None
    m: int = dc_field(init=False)

    def __post_init__(self) -> None:
        if not callable(self.field):
            raise InputError("field must be a callable mu(x)")
        try:
            a, b = (float(v) for v in self.domain)
        except (TypeError, ValueError):
            raise InputError(f"domain={self.domain!r} is not a pair a, b; allowed: finite a < b (b may be inf)") from None
        if not math.isfinite(a):
            raise InputError(f"domain start a={checks.fmt(a)} is out of range; allowed: a finite number")
        if math.isnan(b) or not a < b or b == -math.inf:
            raise InputError(f"domain {checks.fmt(a)}:{checks.fmt(b)} is empty; allowed: a < b (b may be inf)")
        for name, end in (("start", a), ("end", b)):
            if math.isfinite(end) and abs(end) > checks.DOMAIN_LIMIT:
                raise InputError(f"domain {name} {checks.fmt(end)} is out of range; allowed: |x| <= "
                                 f"{checks.DOMAIN_LIMIT:g} grain diameters at a finite end (b may be inf)")
        object.__setattr__(self, "domain", (a, b))
        checks.choice("geometry", self.geometry, GEOMETRIES)
        object.__setattr__(self, "m", GEOMETRIES[self.geometry])
        object.__setattr__(self, "origin", checks.number("origin", self.origin))
        if self.m and self.origin + a < 0:
            raise InputError(f"domain start a={checks.fmt(a)} is out of range for {self.geometry} geometry; "
                             "allowed: a >= 0")
        left = BC.parse(self.bc_left)
        right = BC.parse(self.bc_right if self.bc_right is not None else ("decay" if math.isinf(b) else "neumann"))
        if left.kind == "decay":
            raise InputError("bc_left=decay needs an infinite left end; allowed: neumann, dirichlet, robin:k")
        if math.isinf(b) and right.kind != "decay":
            raise InputError(f"bc_right={right.text()} does not fit the infinite end b=inf; allowed: decay")
        if not math.isinf(b) and right.kind == "decay":
            raise InputError(f"bc_right=decay does not fit the finite end b={checks.fmt(b)}; "
                             "allowed: neumann, dirichlet, robin:k")
        if self.m and self.origin + a == 0 and left.kind != "neumann":
            raise InputError(f"bc_left={left.text()} at r=0 in {self.geometry} geometry; allowed: neumann (regularity)")
        object.__setattr__(self, "bc_left", left)
        object.__setattr__(self, "bc_right", right)
        if self.singular_point is not None:
            x0 = checks.number("singular_point", self.singular_point)
            if not x0 <= a:
                raise InputError(f"singular_point={checks.fmt(x0)} is out of range; allowed: <= a={checks.fmt(a)}")
            object.__setattr__(self, "singular_point", x0)
        bps = []
        for v in self.breakpoints:
            x = checks.number("breakpoint", v)
            if not a < x < b:
                raise InputError(f"breakpoint {checks.fmt(x)} is out of range; allowed: inside the domain "
                                 f"{checks.fmt(a)}:{checks.fmt(b)}")
            bps.append(x)
        object.__setattr__(self, "breakpoints", tuple(sorted(set(bps))))

    @property
    def left(self) -> BC:
        """The condition at the left end (validated: always a BC)."""
        return self.bc_left  # type: ignore[return-value]

    @property
    def right(self) -> BC:
        """The condition at the right end (validated: always a BC)."""
        return self.bc_right  # type: ignore[return-value]

    @property
    def infinite(self) -> bool:
        return math.isinf(self.domain[1])

    @property
    def singular(self) -> float | None:
        """The point the mesh is graded towards: the given singular point, or x = 0
        for a radial geometry with a > 0."""
        if self.singular_point is not None:
            return self.singular_point
        if self.m and self.origin + self.domain[0] > 0:
            return -self.origin
        return None

    def mu_excess(self, x: np.ndarray) -> np.ndarray:
        """mu(x) - mu_s (from ``excess`` when given), checked finite and inside the law's range."""
        x = np.asarray(x, float)
        law = self.material.law
        with np.errstate(all="ignore"):
            e = np.asarray(self.excess(x) if self.excess is not None else np.asarray(self.field(x), float) - law.mu_s,
                           float)
        if e.shape != x.shape:
            e = np.broadcast_to(e, x.shape).astype(float)
        bad = ~np.isfinite(e)
        if np.any(bad):
            k = int(np.argmax(bad))
            raise InputError(f"the field mu(x) is not finite at x={x.ravel()[k]:.6g} (value {e.ravel()[k] + law.mu_s}); "
                             "allowed: a finite field on the whole domain")
        top = law.mu_max - law.mu_s
        if np.any(e >= top):
            k = int(np.argmax(e >= top))
            raise InputError(f"the field reaches mu={e.ravel()[k] + law.mu_s:.6g} at x={x.ravel()[k]:.6g}; allowed: "
                             f"mu < mu_2={law.mu_max:g} (the {law.name} law's range)")
        return e

    def mu(self, x: np.ndarray) -> np.ndarray:
        """mu(x), checked finite and inside the law's range."""
        return self.material.law.mu_s + self.mu_excess(x)

    def _gap(self, x: np.ndarray) -> np.ndarray | None:
        if self.gap is None or not math.isfinite(self.material.law.mu_max):
            return None
        return np.broadcast_to(np.asarray(self.gap(np.asarray(x, float)), float), np.shape(x))

    def source(self, x: np.ndarray) -> np.ndarray:
        """S(mu(x)), from the excess (and the gap to mu_max when given): no cancellation."""
        return np.asarray(self.material.law.source_excess(self.mu_excess(x), self._gap(x)), float)

    def dsource(self, x: np.ndarray) -> np.ndarray:
        """dS/dmu at mu(x)."""
        return np.asarray(self.material.law.dsource_excess(self.mu_excess(x), self._gap(x)), float)

    def weight(self, x: np.ndarray) -> np.ndarray:
        """The geometry weight (origin + x)^m of the Laplacian's self-adjoint form."""
        x = np.asarray(x, float)
        return (self.origin + x) ** self.m if self.m else np.ones_like(x)
