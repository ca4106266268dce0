"""The linear-stability problem, defined and validated apart from its solver."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError
from ..materials import DISKS, Material

GEOMETRIES = {"cartesian": 0, "cylindrical": 1, "spherical": 2}
BC_KINDS = ("neumann", "dirichlet", "robin", "decay")


@dataclass(frozen=True)
class BC:
    """Homogeneous condition at one end: ``neumann`` g' = 0, ``dirichlet`` g = 0,
    ``robin`` g' = k g (outward derivative along +x), ``decay`` g -> 0 at an
    infinite end."""

    kind: str
    k: float = 0.0

    def __post_init__(self):
        if self.kind not in BC_KINDS:
            raise InputError(f"bc={self.kind!r} is not known; allowed: {', '.join(BC_KINDS)}")
        if not math.isfinite(self.k):
            raise InputError(f"robin coefficient k={self.k!r} is out of range; allowed: a finite number")


def as_bc(bc: BC | str) -> BC:
    return bc if isinstance(bc, BC) else BC(bc)


@dataclass(frozen=True)
class StabilityProblem:
    """L g = A^2 lap(g) + S(mu(x)) g on ``domain`` with a condition at each end.

    Parameters
    ----------
    field : callable
        Vectorised mu(x) [-] (x in grain diameters).
    domain : (a, b)
        ``a < b``; ``b`` may be ``math.inf`` (then ``bc_right`` is ``decay``).
    material : Material
        mu_s and A, and the law that gives S (linear: mu - mu_s; Jop:
        dmu (mu - mu_s)/(mu_2 - mu)).
    geometry : {"cartesian", "cylindrical", "spherical"}
        Laplacian g'' + (m/x) g' with m = 0, 1, 2.
    bc_left, bc_right : BC or str
        Default Neumann; ``bc_right`` defaults to ``decay`` at an infinite end.
    breakpoints : tuple of float, optional
        Points inside the domain where the field has a kink or a jump in a
        derivative (e.g. 0 for mu ~ |x|); the solver then joins one Chebyshev
        element per piece (continuity of g and g'), which keeps spectral
        convergence.  Without them a kink converges like n^-2.
    singular_point : float, optional
        Location x0 < a of a singularity of the field just outside the domain
        (e.g. -l for mu_w/(1 + x/l)); the solver then uses the map
        x = x0 + (a - x0) e^u, which moves it to u = -infinity.  Radial
        geometries with a > 0 use x0 = 0 automatically.
    """

    field: Callable[[np.ndarray], np.ndarray]
    domain: tuple[float, float]
    material: Material = DISKS
    geometry: str = "cartesian"
    bc_left: BC | str = "neumann"
    bc_right: BC | str | None = None
    singular_point: float | None = None
    breakpoints: tuple[float, ...] = ()
    m: int = field(init=False)

    def __post_init__(self):
        a, b = (float(v) for v in self.domain)
        if not math.isfinite(a):
            raise InputError(f"domain start a={a!r} is out of range; allowed: a finite number")
        if not (a < b) or math.isnan(b):
            raise InputError(f"domain {a:g}:{b:g} is empty; allowed: a < b (b may be inf)")
        for end in (a, b):
            if math.isfinite(end) and abs(end) > 1e12:
                raise InputError(f"domain end {end:g} is out of range; allowed: |x| <= 1e12 grain diameters "
                                 "(b may be inf)")
        object.__setattr__(self, "domain", (a, b))
        if self.geometry not in GEOMETRIES:
            raise InputError(f"geometry={self.geometry!r} is not known; allowed: {', '.join(GEOMETRIES)}")
        object.__setattr__(self, "m", GEOMETRIES[self.geometry])
        if self.m and a < 0:
            raise InputError(f"domain start a={a:g} is out of range for {self.geometry} geometry; allowed: a >= 0")
        left = as_bc(self.bc_left)
        right = as_bc(self.bc_right if self.bc_right is not None else ("decay" if math.isinf(b) else "neumann"))
        if left.kind == "decay":
            raise InputError("bc_left=decay needs an infinite left end; allowed: neumann, dirichlet, robin")
        if math.isinf(b) and right.kind != "decay":
            raise InputError(f"bc_right={right.kind} does not fit the infinite end b=inf; allowed: decay")
        if not math.isinf(b) and right.kind == "decay":
            raise InputError(f"bc_right=decay does not fit the finite end b={b:g}; allowed: neumann, dirichlet, robin")
        if self.m and a == 0 and left.kind != "neumann":
            raise InputError(f"bc_left={left.kind} at r=0 in {self.geometry} geometry; allowed: neumann (regularity)")
        if self.singular_point is not None and not self.singular_point < a:
            raise InputError(f"singular_point={self.singular_point!r} is out of range; allowed: < a={a:g}")
        bps = tuple(sorted({float(x) for x in self.breakpoints}))
        for x in bps:
            if not a < x < b:
                raise InputError(f"breakpoint {x:g} is out of range; allowed: inside the domain {a:g}:{b:g}")
        object.__setattr__(self, "breakpoints", bps)
        object.__setattr__(self, "bc_left", left)
        object.__setattr__(self, "bc_right", right)
        if not callable(self.field):
            raise InputError("field must be a callable mu(x)")

    def source(self, x: np.ndarray) -> np.ndarray:
        mu = np.asarray(self.field(x), float)
        if mu.shape != np.shape(x):
            mu = np.broadcast_to(mu, np.shape(x)).astype(float)
        bad = ~np.isfinite(mu)
        if np.any(bad):
            k = int(np.argmax(bad))
            raise InputError(f"the field mu(x) is not finite at x={np.ravel(x)[k]:.6g} (value {np.ravel(mu)[k]}); "
                             "allowed: a finite field on the whole domain")
        if self.material.law == "jop" and np.any(mu >= self.material.mu_2):
            raise InputError(f"the field reaches mu_2={self.material.mu_2:g}, where the Jop law is undefined")
        return self.material.source(mu)
