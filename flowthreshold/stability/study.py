"""Text-level entry to the generic solver (what the ``eigen`` command calls):
parse a domain, boundary conditions and parameters, build the problem from a
field expression or a CSV profile, and solve for the growth rate or for a
threshold along a parameter."""

from __future__ import annotations

import math
from collections.abc import Sequence

from ..errors import InputError
from ..materials import DISKS, Material
from .fields import parse_expression, read_profile
from .problem import BC, BC_KINDS, StabilityProblem


def _number(text: str, what: str) -> float:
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
    return _number(parts[0], f"{what} start"), _number(parts[1], f"{what} end")


def parse_bc(text: str) -> BC:
    """``neumann``, ``dirichlet``, ``decay`` or ``robin:k`` (g' = k g)."""
    kind, _, k = text.strip().lower().partition(":")
    if kind == "robin":
        if not k:
            raise InputError(f"bc {text!r} needs a coefficient; allowed: robin:k, e.g. robin:-0.5")
        return BC("robin", _number(k, "robin coefficient"))
    if k or kind not in BC_KINDS:
        raise InputError(f"bc {text!r} is not known; allowed: neumann, dirichlet, decay, robin:k")
    return BC(kind)


def parse_params(items: Sequence[str]) -> dict[str, float]:
    """``name=value`` items."""
    out = {}
    for item in items:
        name, eq, value = item.partition("=")
        name = name.strip()
        if not eq or not name:
            raise InputError(f"parameter {item!r} is not of the form name=value")
        v = _number(value, f"parameter {name}")
        if not math.isfinite(v):
            raise InputError(f"parameter {name}={value} is out of range; allowed: a finite number")
        out[name] = v
    return out


def eigen_study(
    *,
    field: str | None = None,
    field_csv: str | None = None,
    domain: tuple[float, float] | None = None,
    geometry: str = "cartesian",
    bc_left: BC | str = "neumann",
    bc_right: BC | str | None = None,
    params: dict[str, float] | None = None,
    threshold_in: str | None = None,
    bracket: tuple[float, float] | None = None,
    breakpoints: Sequence[float] = (),
    singular_point: float | None = None,
    material: Material = DISKS,
    rtol: float = 1e-10,
    n_eigs: int = 1,
):
    """Growth rate (an ``EigenResult``) of the field, or with ``threshold_in``
    the parameter value at which it crosses zero (a ``ParameterThreshold``).

    ``field`` is an expression (see :mod:`flowthreshold.stability.fields`);
    ``field_csv`` a profile file with columns x, mu.  Exactly one is given.
    """
    from .solver import growth_rate
    from .threshold import parameter_threshold

    params = dict(params or {})
    if domain is not None:
        a, b = domain
        if not (math.isfinite(a) and a < b):
            raise InputError(f"domain {a:g}:{b:g} is not valid; allowed: finite a < b (b may be inf)")
    if (field is None) == (field_csv is None):
        raise InputError("give exactly one of a field expression and a field CSV")
    if not (0 < rtol < 1e-2 and rtol >= 1e-14):
        raise InputError(f"rtol={rtol!r} is out of range; allowed: 1e-14 <= rtol < 1e-2")
    if field_csv is not None:
        if threshold_in is not None:
            raise InputError("threshold_in needs a field expression with that parameter, not a CSV profile")
        if params:
            raise InputError(f"parameter {next(iter(params))!r} is not used by a CSV profile")
        prof = read_profile(field_csv)
        lo, hi = prof.domain
        domain = domain or (lo, hi)
        if not (lo <= domain[0] and domain[1] <= hi):
            raise InputError(f"domain {domain[0]:g}:{domain[1]:g} is out of range for {field_csv!r}; allowed: inside "
                             f"the sampled x range {lo:g}:{hi:g} (no extrapolation)")
        fn, kinks = prof, prof.breakpoints(domain)
    else:
        if domain is None:
            raise InputError("a field expression needs a domain a:b")
        expr = parse_expression(field)
        for name in params:
            if name not in expr.parameters:
                raise InputError(f"parameter {name!r} is not in the expression; its parameters: "
                                 f"{', '.join(expr.parameters) or 'none'}")
        if threshold_in is not None and threshold_in not in expr.parameters:
            raise InputError(f"parameter {threshold_in!r} is not in the expression; its parameters: "
                             f"{', '.join(expr.parameters) or 'none'}")
        if threshold_in is not None and threshold_in in params:
            raise InputError(f"parameter {threshold_in!r} is the one solved for; do not give it a value")
        missing = [p for p in expr.parameters if p not in params and p != threshold_in]
        if missing:
            raise InputError(f"parameter {missing[0]!r} of the field has no value; give --param {missing[0]}=VALUE")
    common = dict(material=material, geometry=geometry, bc_left=bc_left, bc_right=bc_right,
                  singular_point=singular_point)
    if threshold_in is None:
        if field_csv is None:
            fn = lambda x: expr(x, **params)  # noqa: E731
            kinks = expr.kinks(domain, params)
        bps = tuple(sorted(set(kinks) | set(breakpoints)))
        p = StabilityProblem(fn, domain, breakpoints=bps, **common)
        return growth_rate(p, rtol=rtol, n_eigs=n_eigs)
    fam = lambda x, v: expr(x, **params, **{threshold_in: v})  # noqa: E731
    probe = 1.0 if bracket is None else 0.5 * (bracket[0] + bracket[1])
    kinks = expr.kinks(domain, {**params, threshold_in: probe})
    bps = tuple(sorted(set(kinks) | set(breakpoints)))
    return parameter_threshold(fam, domain, threshold_in, bracket, rtol, breakpoints=bps, **common)
