"""Chebyshev interpolation on an interval: nodes, coefficients, evaluation, and
the tail of the coefficients as an error estimate (Trefethen, Approximation
Theory and Approximation Practice, ch. 3, 8)."""

from __future__ import annotations

import math

import numpy as np


def nodes(n: int, a: float, b: float) -> np.ndarray:
    """The n Chebyshev points of the second kind on [a, b], ascending (n >= 2;
    the points for 2n - 1 contain those for n)."""
    k = np.arange(n)
    x = -np.cos(np.pi * k / (n - 1))
    return 0.5 * (a + b) + 0.5 * (b - a) * x


def coefficients(values: np.ndarray) -> np.ndarray:
    """Chebyshev coefficients of the interpolant through values at :func:`nodes`
    (a DCT-I by the real FFT of the even extension)."""
    v = np.asarray(values, float)[::-1]  # ascending nodes are cos(pi k/(n-1)) reversed
    n = v.size
    ext = np.concatenate([v, v[-2:0:-1]])
    c = np.fft.rfft(ext).real / (n - 1)
    c[0] /= 2.0
    c[n - 1] /= 2.0
    return c[:n]


def evaluate(c: np.ndarray, t: np.ndarray, a: float, b: float) -> np.ndarray:
    """The Chebyshev series sum c_k T_k at t in [a, b] (Clenshaw's recurrence)."""
    x = (2.0 * np.asarray(t, float) - (a + b)) / (b - a)
    x2 = 2.0 * x
    b1 = np.zeros_like(x)
    b2 = np.zeros_like(x)
    for ck in c[:0:-1]:
        b1, b2 = x2 * b1 - b2 + ck, b1
    return x * b1 - b2 + c[0]


DECAY_MAX = 0.95
"""The slowest coefficient decay per degree that :func:`tail` credits (a plateau of
rounding-level coefficients fits a ratio near 1)."""


def decay(c: np.ndarray) -> float:
    """The ratio per degree at which the coefficients fall, from a least-squares line
    through log |c_k| over the last half (at most DECAY_MAX)."""
    k = np.arange(c.size // 2, c.size)
    y = np.log(np.abs(c[k]) + np.finfo(float).tiny)
    return min(math.exp(float(np.polyfit(k, y, 1)[0])), DECAY_MAX)


def tail(c: np.ndarray, k: int = 3) -> float:
    """The truncation error of the interpolant from its last ``k`` coefficients: for
    coefficients falling geometrically by r a degree the error is at most
    2 sum_{j >= n} |a_j| ~ 2 |c_n| r/(1 - r) (Trefethen, ATAP thm 8.2: the neglected
    terms and their aliases), which the sum of the last k exceeds only when the decay
    is fast; the sum is scaled up to that bound when it is not (r from
    :func:`decay`).  The caller checks it against direct solves between the nodes."""
    return _tail(c, decay(c), k)


def _tail(c: np.ndarray, r: float, k: int = 3) -> float:
    """:func:`tail` with the decay ``r`` given."""
    bound = 2.0 * r / (1.0 - r) / sum(r ** -j for j in range(k))  # the bound over the last-k sum
    return float(np.sum(np.abs(c[-k:]))) * max(1.0, bound)


def needed(c: np.ndarray, target: float) -> float:
    """How many coefficients it takes for :func:`tail` to reach ``target``, by
    extrapolating the geometric decay of the last half of ``c`` (a forecast, used
    only to choose the next node count; inf when they do not fall)."""
    r = decay(c)
    if not r < DECAY_MAX:
        return math.inf
    return float(c.size + max(0.0, (math.log(target) - math.log(_tail(c, r))) / math.log(r)))


def lebesgue(n: int) -> float:
    """A bound on the Lebesgue constant of n Chebyshev points: how much an error in
    the node values can grow between them."""
    return 1.0 + (2.0 / np.pi) * np.log(max(n, 2))
