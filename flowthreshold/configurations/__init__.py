"""The flow configurations: a read-only registry, the only lookup by name.

A new configuration is one module with a :class:`~.base.Configuration`
subclass and one line below.
"""

from __future__ import annotations

from types import MappingProxyType

from ..errors import InputError
from .annular import CONFIGURATION as _annular
from .base import METHODS, Configuration, Route, Solve, Walls
from .chute import CONFIGURATION as _chute
from .incline import CONFIGURATION as _incline
from .planar_shear import CONFIGURATION as _planar_shear
from .shear_gravity import CONFIGURATION as _shear_gravity

REGISTRY = MappingProxyType({c.name: c for c in (
    _incline,
    _shear_gravity,
    _annular,
    _chute,
    _planar_shear,
)})
"""name -> Configuration, read-only."""


def get(name: str | Configuration) -> Configuration:
    """The configuration called ``name`` (a Configuration is passed through)."""
    if isinstance(name, Configuration):
        return name
    try:
        return REGISTRY[name]
    except (KeyError, TypeError):
        raise InputError(f"configuration={name!r} is not known; allowed: {', '.join(REGISTRY)}") from None


def names() -> tuple[str, ...]:
    return tuple(REGISTRY)


__all__ = ["METHODS", "REGISTRY", "Configuration", "Route", "Solve", "Walls", "get", "names"]
