"""Material constants and local rheology laws of the NGF model.

A law is an object that gives the linear-stability source S(mu), its
derivative, the coefficient ``b`` of the g^2 term and the local fluidity; the
rest of the package asks the law and never compares its name.

* :class:`LinearLaw` (2D disks, thesis eq. 3.1/3.3): mu = mu_s + b I,
  S(mu) = mu - mu_s.
* :class:`JopLaw` (3D spheres, thesis eq. 2.1/2.5): mu = mu_s + dmu/(I0/I + 1),
  S(mu) = dmu (mu - mu_s)/(mu_2 - mu), b = dmu/I0, defined for mu < mu_2.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from . import checks
from .errors import InputError


class Law:
    """Interface of a local rheology law (see the module docstring)."""

    name: str = ""
    mu_s: float
    b: float

    @property
    def mu_max(self) -> float:
        """Upper end of the stress ratios the law is defined for."""
        return math.inf

    @property
    def affine(self) -> bool:
        """Whether S is affine in mu (then a threshold in mu_wall is a linear eigenproblem)."""
        return False

    def source(self, mu):
        """S(mu) (vectorised)."""
        raise NotImplementedError

    def source_excess(self, e, gap=None):
        """S(mu_s + e) computed without forming mu_s + e (full relative precision in e);
        ``gap`` = mu_max - mu, when the caller has it without cancellation (a law
        singular at mu_max uses it)."""
        raise NotImplementedError

    def dsource(self, mu):
        """dS/dmu."""
        raise NotImplementedError

    def dsource_excess(self, e, gap=None):
        """dS/dmu at mu = mu_s + e, without forming mu_s + e (``gap`` as in source_excess)."""
        raise NotImplementedError

    def source_pair(self, e, gap=None):
        """(source_excess, dsource_excess) at once (a law may share their work)."""
        return self.source_excess(e, gap), self.dsource_excess(e, gap)

    def excess_for_source(self, E):
        """The excess e > 0 with S(mu_s + e) = E (E >= 0; an array: each)."""
        raise NotImplementedError

    def local_fluidity(self, mu, p=1.0):
        """Steady homogeneous fluidity sqrt(p) S(mu)/(b mu) where S > 0, else 0."""
        mu = np.asarray(mu, float)
        S = self.source(mu)
        return np.where(S > 0, np.sqrt(p) * np.maximum(S, 0.0) / (self.b * mu), 0.0)

    def with_mu_s(self, mu_s: float) -> Law:
        raise NotImplementedError

    def with_b(self, b: float) -> Law:
        raise NotImplementedError

    def describe(self) -> str:
        raise NotImplementedError

    def parameters(self) -> dict[str, float | None]:
        """Fixed set of keys for every law: b, mu_2, I0 (None where not used)."""
        raise NotImplementedError


@dataclass(frozen=True)
class LinearLaw(Law):
    """mu = mu_s + b I: S(mu) = mu - mu_s (thesis eq. 3.1, 3.3)."""

    mu_s: float
    b: float = 1.0
    name: str = "linear"

    def __post_init__(self) -> None:
        object.__setattr__(self, "mu_s", checks.mu_s(self.mu_s))
        object.__setattr__(self, "b", checks.positive("b", self.b))

    @property
    def affine(self) -> bool:
        return True

    def source(self, mu):
        return np.asarray(mu, float) - self.mu_s

    def source_excess(self, e, gap=None):
        return np.asarray(e, float) * 1.0

    def dsource(self, mu):
        return np.ones_like(np.asarray(mu, float))

    def dsource_excess(self, e, gap=None):
        return np.ones_like(np.asarray(e, float))

    def excess_for_source(self, E):
        E = np.asarray(E, float)
        return float(E) if E.ndim == 0 else E * 1.0

    def with_mu_s(self, mu_s: float) -> LinearLaw:
        return replace(self, mu_s=mu_s)

    def with_b(self, b: float) -> LinearLaw:
        return replace(self, b=b)

    def describe(self) -> str:
        return f"linear law: mu_s = {self.mu_s:g}, b = {self.b:g}"

    def parameters(self) -> dict[str, float | None]:
        return {"b": self.b, "mu_2": None, "I0": None}


@dataclass(frozen=True)
class JopLaw(Law):
    """mu = mu_s + (mu_2 - mu_s)/(I0/I + 1): S = dmu (mu - mu_s)/(mu_2 - mu), b = dmu/I0
    (thesis eq. 2.1, 2.5), defined for mu < mu_2."""

    mu_s: float
    mu_2: float
    I0: float
    name: str = "jop"

    def __post_init__(self) -> None:
        object.__setattr__(self, "mu_s", checks.mu_s(self.mu_s))
        mu_2 = checks.number("mu_2", self.mu_2)
        if not mu_2 > self.mu_s:
            raise InputError(f"mu_2={mu_2:g} is out of range; allowed: mu_2 > mu_s={self.mu_s:g}")
        object.__setattr__(self, "mu_2", mu_2)
        object.__setattr__(self, "I0", checks.positive("I0", self.I0))

    @property
    def dmu(self) -> float:
        return self.mu_2 - self.mu_s

    @property
    def b(self) -> float:  # type: ignore[override]
        return self.dmu / self.I0

    @property
    def mu_max(self) -> float:
        return self.mu_2

    def source(self, mu):
        mu = np.asarray(mu, float)
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(mu < self.mu_2, self.dmu * (mu - self.mu_s) / (self.mu_2 - mu), np.inf)

    def source_excess(self, e, gap=None):
        return self.source_pair(e, gap)[0]

    def dsource(self, mu):
        mu = np.asarray(mu, float)
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(mu < self.mu_2, (self.dmu / (self.mu_2 - mu)) ** 2, np.inf)

    def source_pair(self, e, gap=None):
        # S and dS/dmu beyond mu_2 (gap <= 0) are infinite: the law is not defined there
        e = np.asarray(e, float)
        gap = self.dmu - e if gap is None else np.asarray(gap, float)
        inside = gap > 0
        if inside.all():  # the usual case, without the masking's cost
            return self.dmu * e / gap, (self.dmu / gap) ** 2
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(inside, self.dmu * e / gap, np.inf), np.where(inside, (self.dmu / gap) ** 2, np.inf)

    def dsource_excess(self, e, gap=None):
        return self.source_pair(e, gap)[1]

    def excess_for_source(self, E):
        E = np.asarray(E, float)
        e = E * self.dmu / (self.dmu + E)
        return float(e) if e.ndim == 0 else e

    def with_mu_s(self, mu_s: float) -> JopLaw:
        return replace(self, mu_s=mu_s)

    def with_b(self, b: float) -> JopLaw:
        # b = dmu / I0: a new b means a new I0 (mu_2 and mu_s stay)
        return replace(self, I0=self.dmu / checks.positive("b", b))

    def describe(self) -> str:
        return f"Jop law: mu_s = {self.mu_s:g}, mu_2 = {self.mu_2:g}, I0 = {self.I0:g}"

    def parameters(self) -> dict[str, float | None]:
        return {"b": self.b, "mu_2": self.mu_2, "I0": self.I0}


@dataclass(frozen=True)
class Material:
    """A frozen, validated set of NGF material constants (grain size d = 1).

    Parameters
    ----------
    name : str
        Label used in tables and output files.
    A : float
        Nonlocal amplitude [-], 1e-6 <= A <= 1e3.
    law : Law
        Local rheology (:class:`LinearLaw` or :class:`JopLaw`), which carries
        mu_s and the rate-dependence constants.
    mu_valid_max : float, optional
        Upper end of the stress ratios the local law was fitted on; results above
        it carry a warning (they are still computed).
    """

    name: str
    A: float
    law: Law
    mu_valid_max: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "A", checks.amplitude(self.A))
        if not isinstance(self.law, Law):
            raise InputError(f"law={self.law!r} is not a law; allowed: LinearLaw, JopLaw")
        if self.mu_valid_max is not None:
            object.__setattr__(self, "mu_valid_max", checks.positive("mu_valid_max", self.mu_valid_max))

    @property
    def mu_s(self) -> float:
        return self.law.mu_s

    @property
    def b(self) -> float:
        return self.law.b

    def with_overrides(self, mu_s: float | None = None, A: float | None = None, b: float | None = None) -> Material:
        """A copy with mu_s, A and/or b replaced (validated again)."""
        law = self.law
        if mu_s is not None:
            law = law.with_mu_s(mu_s)
        if b is not None:
            law = law.with_b(b)
        return replace(self, law=law, A=self.A if A is None else A)

    def warnings_for(self, mu_max: float, symbol: str = "mu_wall") -> tuple[str, ...]:
        """The validated-range remark when a stress ratio exceeds mu_valid_max."""
        if self.mu_valid_max is not None and mu_max > self.mu_valid_max:
            return (f"{symbol}={mu_max:.4g} is above {self.mu_valid_max:g}, the upper end of the range in which the "
                    f"{self.name} local law was fitted; computed anyway",)
        return ()

    def describe(self) -> str:
        return f"{self.name}, {self.law.describe()}, A = {self.A:g}"

    def to_dict(self) -> dict[str, Any]:
        """Fixed keys: name, law, mu_s, A, b, mu_2, I0, mu_valid_max (None where not used)."""
        return {"name": self.name, "law": self.law.name, "mu_s": self.mu_s, "A": self.A, **self.law.parameters(),
                "mu_valid_max": self.mu_valid_max}


DISKS = Material("disks", A=0.90, law=LinearLaw(mu_s=0.272, b=1.168), mu_valid_max=0.5)
"""2D disks, thesis chapter 3: mu_s = 0.272, b = 1.168 (linear law fitted for mu < 0.5), A = 0.9."""

GLASS_BEADS = Material("glass-beads", A=0.48, law=JopLaw(mu_s=0.3819, mu_2=0.6435, I0=0.279))
"""3D glass beads, thesis section 2.2 (Jop law): mu_s = 0.3819, mu_2 = 0.6435, I0 = 0.279, A = 0.48."""

MATERIALS: dict[str, Material] = {m.name: m for m in (DISKS, GLASS_BEADS)}


def get_material(name: str) -> Material:
    """The preset called ``name``."""
    try:
        return MATERIALS[name]
    except KeyError:
        raise InputError(f"material={name!r} is not known; allowed: {', '.join(MATERIALS)}") from None
