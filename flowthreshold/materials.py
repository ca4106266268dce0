"""Material parameters of the NGF model (model.md section 1)."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from .errors import InputError, check_positive

MU_S_RANGE = (1e-4, 10.0)
"""mu_s accepted: the references cover 1e-3 to 1; a decade beyond each end is
accepted (the tests check finite, consistent answers there)."""
A_RANGE = (1e-6, 1e3)
"""A accepted; what matters is size/(A d), checked against SCALED_SIZE_RANGE."""


@dataclass(frozen=True)
class Material:
    """A frozen, validated set of NGF material constants (grain size d = 1).

    Parameters
    ----------
    name : str
        Label used in tables and CSV files.
    mu_s : float
        Static yield stress ratio [-], > 0.
    A : float
        Nonlocal amplitude [-], > 0.
    law : {"linear", "jop"}
        Local rheology: ``mu = mu_s + b I`` (linear) or the Jop law
        ``mu = mu_s + (mu_2 - mu_s) / (I0/I + 1)``.
    b : float, optional
        Slope of the linear law [-].  Plays no part in a flow threshold.
    mu_2, I0 : float, optional
        Jop-law constants (required for ``law="jop"``), ``mu_2 > mu_s``.
    mu_valid_max : float, optional
        Upper end of the stress-ratio range in which the local law was fitted;
        thresholds above it carry a warning (the value is still returned).
    """

    name: str
    mu_s: float
    A: float
    law: str = "linear"
    b: float | None = None
    mu_2: float | None = None
    I0: float | None = None
    mu_valid_max: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "mu_s", check_positive("mu_s", self.mu_s))
        object.__setattr__(self, "A", check_positive("A", self.A))
        if not MU_S_RANGE[0] <= self.mu_s <= MU_S_RANGE[1]:
            raise InputError(f"mu_s={self.mu_s:g} is out of range; allowed: {MU_S_RANGE[0]:g} <= mu_s <= "
                             f"{MU_S_RANGE[1]:g} (the range the tool is tested on)")
        if not A_RANGE[0] <= self.A <= A_RANGE[1]:
            raise InputError(f"A={self.A:g} is out of range; allowed: {A_RANGE[0]:g} <= A <= {A_RANGE[1]:g}")
        if self.law not in ("linear", "jop"):
            raise InputError(f"law={self.law!r} is not known; allowed: linear, jop")
        for key in ("b", "I0", "mu_valid_max"):
            v = getattr(self, key)
            if v is not None:
                object.__setattr__(self, key, check_positive(key, v))
        if self.law == "jop":
            if self.mu_2 is None:
                raise InputError("the Jop law needs mu_2; allowed: mu_2 > mu_s")
            mu_2 = float(self.mu_2)
            if not (math.isfinite(mu_2) and mu_2 > self.mu_s):
                raise InputError(f"mu_2={self.mu_2!r} is out of range; allowed: mu_s={self.mu_s:g} < mu_2 < inf")
            object.__setattr__(self, "mu_2", mu_2)

    @property
    def dmu(self) -> float:
        """mu_2 - mu_s (Jop law only)."""
        if self.law != "jop":
            raise InputError(f"material {self.name!r} follows the linear law; dmu is defined for the Jop law only")
        return self.mu_2 - self.mu_s  # type: ignore[operator]

    def with_overrides(self, mu_s: float | None = None, A: float | None = None) -> Material:
        """A copy with ``mu_s`` and/or ``A`` replaced (validated again)."""
        if mu_s is None and A is None:
            return self
        changes = {}
        if mu_s is not None:
            changes["mu_s"] = mu_s
        if A is not None:
            changes["A"] = A
        return replace(self, **changes)

    def source(self, mu):
        """The linear-stability source term S(mu): ``mu - mu_s`` (linear law) or
        ``dmu (mu - mu_s) / (mu_2 - mu)`` (Jop law, defined for mu < mu_2)."""
        if self.law == "linear":
            return mu - self.mu_s
        return self.dmu * (mu - self.mu_s) / (self.mu_2 - mu)

    def to_dict(self) -> dict:
        return {k: getattr(self, k) for k in ("name", "law", "mu_s", "A", "b", "mu_2", "I0", "mu_valid_max")}


DISKS = Material("disks", mu_s=0.272, A=0.90, law="linear", b=1.168, mu_valid_max=0.5)
"""2D disks, thesis chapter 3 (linear law fitted for mu < 0.5)."""

GLASS_BEADS = Material(
    "glass-beads", mu_s=0.3819, A=0.48, law="jop", b=(0.6435 - 0.3819) / 0.279, mu_2=0.6435, I0=0.279
)
"""3D glass beads, thesis section 2.2 (Jop law)."""

MATERIALS: dict[str, Material] = {m.name: m for m in (DISKS, GLASS_BEADS)}


def get_material(name: str) -> Material:
    try:
        return MATERIALS[name]
    except KeyError:
        raise InputError(f"material={name!r} is not known; allowed: {', '.join(MATERIALS)}") from None
