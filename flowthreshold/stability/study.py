"""Text-level entry to the generic solver (what the ``eigen`` command calls):
parse a domain, boundary conditions and parameters, build the problem from a
field expression or a CSV profile, and solve for the growth rate or for a
threshold along a parameter.  The result records its inputs."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from .. import checks
from ..errors import InputError
from ..materials import DISKS, Material
from .fields import parse_expression, read_profile
from .problem import BC, StabilityProblem
from .solver import EigenResult, growth_rate
from .threshold import Family, ParameterThreshold, parameter_threshold


def parse_number(text: str, what: str) -> float:
    t = text.strip().lower()
    if t in ("inf", "+inf", "infinity"):
        return math.inf
    try:
        v = float(t)
    except ValueError:
        raise InputError(f"{what} {text!r} is not a number") from None
    if math.isnan(v):
        raise InputError(f"{what} {text!r} is not a number")
    return v


def parse_range(text: str, what: str = "domain") -> tuple[float, float]:
    """``a:b`` (``b`` may be ``inf``)."""
    parts = text.split(":")
    if len(parts) != 2:
        raise InputError(f"{what} {text!r} is not of the form a:b; allowed: e.g. 0:60 or 26:inf")
    return parse_number(parts[0], f"{what} start"), parse_number(parts[1], f"{what} end")


def parse_params(items: Sequence[str]) -> dict[str, float]:
    """``name=value`` items."""
    out = {}
    for item in items:
        name, eq, value = item.partition("=")
        name = name.strip()
        if not eq or not name:
            raise InputError(f"parameter {item!r} is not of the form name=value")
        v = parse_number(value, f"parameter {name}")
        if not math.isfinite(v):
            raise InputError(f"parameter {name}={value} is out of range; allowed: a finite number")
        out[name] = v
    return out


@dataclass(frozen=True)
class EigenStudy:
    """An ``eigen`` run: its inputs (as given, for the JSON record) and its result
    (an EigenResult, or a ParameterThreshold with ``threshold_in``)."""

    inputs: dict[str, Any]
    result: EigenResult | ParameterThreshold

    def to_dict(self) -> dict[str, Any]:
        kind = "growth_rate" if isinstance(self.result, EigenResult) else "threshold"
        return {"kind": kind, "inputs": self.inputs, **self.result.to_dict()}


def eigen_study(*, field: str | None = None, field_csv: str | None = None, domain: tuple[float, float] | None = None,
                geometry: str = "cartesian", bc_left: BC | str = "neumann", bc_right: BC | str | None = None,
                params: dict[str, float] | None = None, threshold_in: str | None = None,
                bracket: tuple[float, float] | None = None, breakpoints: Sequence[float] = (),
                singular_point: float | None = None, material: Material = DISKS, rtol: float = 1e-10,
                n_eigs: int = 1) -> EigenStudy:
    """Growth rate of the field, or with ``threshold_in`` the parameter value at
    which it crosses zero.  ``field`` is an expression (stability.fields),
    ``field_csv`` a profile file with columns x, mu; exactly one is given."""
    params = dict(params or {})
    rtol = checks.rtol(rtol)
    left, right = BC.parse(bc_left), (None if bc_right is None else BC.parse(bc_right))
    inputs: dict[str, Any] = {"field": field, "field_csv": field_csv, "domain": None, "geometry": geometry,
                              "bc_left": left.text(), "bc_right": None if right is None else right.text(),
                              "params": params, "threshold_in": threshold_in,
                              "bracket": None if bracket is None else list(bracket),
                              "breakpoints": list(breakpoints), "singular_point": singular_point,
                              "material": material.to_dict(), "rtol": rtol}
    if (field is None) == (field_csv is None):
        raise InputError("give exactly one of a field expression and a field CSV")
    if field_csv is not None:
        if threshold_in is not None:
            raise InputError("threshold_in needs a field expression with that parameter, not a CSV profile")
        if params:
            raise InputError(f"parameter {next(iter(params))!r} is not used by a CSV profile")
        prof = read_profile(field_csv)
        lo, hi = prof.domain
        domain = domain or (lo, hi)
        if not (lo <= domain[0] and domain[1] <= hi):
            raise InputError(f"domain {checks.fmt(domain[0])}:{checks.fmt(domain[1])} is out of range for "
                             f"{field_csv!r}; allowed: inside the sampled x range {lo:g}:{hi:g} (no extrapolation)")
        inputs["domain"] = list(domain)
        bps = tuple(sorted(set(prof.breakpoints(domain)) | set(breakpoints)))
        p = StabilityProblem(prof, domain, material, geometry, left, right, bps, singular_point)
        return EigenStudy(inputs, growth_rate(p, rtol=rtol, n_eigs=n_eigs))
    if domain is None:
        raise InputError("a field expression needs a domain a:b")
    inputs["domain"] = list(domain)
    expr = parse_expression(field)  # type: ignore[arg-type]
    for name in params:
        if name not in expr.parameters:
            raise InputError(f"parameter {name!r} is not in the expression; its parameters: "
                             f"{', '.join(expr.parameters) or 'none'}")
    if threshold_in is not None and threshold_in not in expr.parameters:
        raise InputError(f"parameter {threshold_in!r} is not in the expression; its parameters: "
                         f"{', '.join(expr.parameters) or 'none'}")
    if threshold_in is not None and threshold_in in params:
        raise InputError(f"parameter {threshold_in!r} is the one solved for; do not give it a value")
    missing = [q for q in expr.parameters if q not in params and q != threshold_in]
    if missing:
        raise InputError(f"parameter {missing[0]!r} of the field has no value; give --param {missing[0]}=VALUE")
    if threshold_in is None:
        kinks = expr.kinks(domain, params)
        bps = tuple(sorted(set(kinks) | set(breakpoints)))
        p = StabilityProblem(lambda x: expr(x, **params), domain, material, geometry, left, right, bps,
                             singular_point)
        return EigenStudy(inputs, growth_rate(p, rtol=rtol, n_eigs=n_eigs))
    if bracket is not None:
        lo, hi = bracket
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise InputError(f"bracket {checks.fmt(lo)}:{checks.fmt(hi)} is not valid; allowed: finite lo < hi")
    probe = 1.0 if bracket is None else 0.5 * (bracket[0] + bracket[1])
    kinks = expr.kinks(domain, {**params, threshold_in: probe})
    bps = tuple(sorted(set(kinks) | set(breakpoints)))
    fam = Family(lambda x, v: expr(x, **params, **{threshold_in: v}), domain, threshold_in, material, geometry,
                 left, right, bps, singular_point)
    return EigenStudy(inputs, parameter_threshold(fam, bracket, rtol))
