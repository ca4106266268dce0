"""The one exception family of flowthreshold.  Only the CLI prints them."""

from __future__ import annotations


class FlowThresholdError(Exception):
    """Base class of every error flowthreshold raises on purpose."""

    exit_code = 1


class InputError(FlowThresholdError, ValueError):
    """A parameter is outside its allowed range (CLI exit code 2)."""

    exit_code = 2


class ConvergenceError(FlowThresholdError, ArithmeticError):
    """A computation could not meet its tolerance; no number is returned."""

    exit_code = 1


class NoThresholdError(FlowThresholdError):
    """The problem has no flow threshold in the range asked (e.g. the field never
    exceeds mu_s, or the growth rate keeps one sign across the bracket)."""

    exit_code = 1


def check_positive(name: str, value: float, *, allow_zero: bool = False) -> float:
    """Return ``value`` as a float, or raise InputError naming it and its range."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{name}={value!r} is not a number; allowed: a finite number > 0") from None
    ok = v >= 0 if allow_zero else v > 0
    if not (v == v and abs(v) != float("inf") and ok):
        rng = ">= 0" if allow_zero else "> 0"
        raise InputError(f"{name}={value!r} is out of range; allowed: a finite number {rng}")
    return v
