"""The one exception family of flowthreshold.

The library raises these; only the command line prints them (one line on
stderr) and maps them to an exit code.  Errors carry data as attributes, never
as text a caller would have to parse.
"""

from __future__ import annotations


class FlowThresholdError(Exception):
    """Base class of every error flowthreshold raises on purpose."""

    exit_code = 1


class InputError(FlowThresholdError, ValueError):
    """A parameter is outside its allowed range, or input text is malformed.

    The message names the value and the allowed range (command line: exit 2).
    """

    exit_code = 2


class ConvergenceError(FlowThresholdError, ArithmeticError):
    """A computation could not meet its tolerance; no number is returned.

    ``attained`` is the best relative error estimate reached, if any.
    """

    exit_code = 1

    def __init__(self, message: str, attained: float | None = None):
        super().__init__(message)
        self.attained = attained


class UnresolvedError(ConvergenceError):
    """The threshold, if there is one, lies above ``where``: in the end of the range
    (next to a law's pole at mu_max) where the growth rate cannot be resolved to the
    tolerance.  ``where`` is the parameter value at which the growth rate was shown
    negative (so a smaller, more stable system's threshold lies above it too)."""

    def __init__(self, message: str, where: float):
        super().__init__(message)
        self.where = where


class NoThresholdError(FlowThresholdError):
    """There is no flow threshold in the range asked.

    ``reason`` is one of ``"flows"`` (the system flows at the lower end already),
    ``"never"`` (the growth rate stays negative up to the upper end),
    ``"no-size-effect"``; ``growth_rate`` is the growth rate at the end that
    decides it, when one was computed, and ``where`` the parameter value there.
    """

    exit_code = 1

    def __init__(self, message: str, reason: str, growth_rate: float | None = None, where: float | None = None):
        super().__init__(message)
        self.reason = reason
        self.growth_rate = growth_rate
        self.where = where


class NoFlowError(FlowThresholdError):
    """A requested steady state does not exist (below the threshold, or a wall
    speed no admissible mu_wall reaches).  ``reached`` is the largest speed
    found in the allowed range, when known."""

    exit_code = 1

    def __init__(self, message: str, reached: float | None = None):
        super().__init__(message)
        self.reached = reached
