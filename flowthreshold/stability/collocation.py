"""Chebyshev collocation for 1D second-order eigenvalue problems.

The operator is written in a computational variable ``u`` on a finite interval
``[u0, u1]``:

    (a2(u) g'' + a1(u) g' + a0(u) g) = sigma * w(u) g,

with a homogeneous condition ``alpha g + beta g' = 0`` at each end.  The
boundary values are eliminated exactly (they are solved for from the two
boundary rows), so the discrete problem has the size of the interior grid and
carries no spurious infinite eigenvalues.  Both the plain and the weighted
(``w``) problems reduce to a standard dense eigenproblem of the row-scaled
matrix, solved by LAPACK through :func:`scipy.linalg.eig`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

ArrayFn = Callable[[np.ndarray], np.ndarray]


@lru_cache(maxsize=64)
def cheb(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Chebyshev-Gauss-Lobatto points t_j = cos(pi j / n) and the first and
    second differentiation matrices (Trefethen, Spectral Methods in MATLAB,
    with the negative-sum trick for the diagonal)."""
    j = np.arange(n + 1)
    t = np.cos(np.pi * j / n)
    c = np.ones(n + 1)
    c[0] = c[-1] = 2.0
    c *= (-1.0) ** j
    dt = t[:, None] - t[None, :]
    D = np.outer(c, 1.0 / c) / (dt + np.eye(n + 1))
    D -= np.diag(D.sum(axis=1))
    D2 = D @ D
    D2 -= np.diag(D2.sum(axis=1))
    for a in (t, D, D2):
        a.setflags(write=False)
    return t, D, D2


@dataclass(frozen=True)
class Discrete:
    """Eigenvalues and interior/boundary bookkeeping of one discretisation."""

    u: np.ndarray  # grid in u, ascending
    values: np.ndarray  # eigenvalues (complex), unsorted
    vectors: np.ndarray  # eigenvectors on the full grid (boundary values restored)


def _element(n: int, u0: float, u1: float):
    """Ascending Chebyshev nodes on [u0, u1] and the derivative matrices there."""
    t, D, D2 = cheb(n)
    half = 0.5 * (u1 - u0)
    return u0 + half * (t[::-1] + 1.0), D[::-1, ::-1] / half, D2[::-1, ::-1] / half**2


def solve(
    n: int,
    u0: float,
    u1: float,
    coeff_fn: Callable[[np.ndarray], tuple],
    bc0: tuple[float, float],
    bc1: tuple[float, float],
    vectors: bool = True,
    breaks: tuple[float, ...] = (),
) -> Discrete:
    """Discretise on ``n + 1`` points per element and return all eigenvalues.

    ``coeff_fn(u) -> (a2, a1, a0, w)`` is evaluated on the ascending grid; each
    may be a scalar or an array, ``w`` may be ``None`` (unweighted problem).
    ``bc0``/``bc1`` are (alpha, beta) of alpha g + beta g' = 0 at u0/u1.
    ``breaks`` (ascending, inside (u0, u1)) split the interval into elements,
    each with its own Chebyshev grid, joined by continuity of g and g': a
    field with kinks at the breaks keeps spectral convergence in each element.
    """
    import scipy.linalg as sla

    edges = (u0, *breaks, u1)
    K = len(edges) - 1
    m = n + 1
    N = K * m
    parts = [_element(n, edges[k], edges[k + 1]) for k in range(K)]
    u = np.concatenate([p[0] for p in parts])
    a2, a1, a0, weight = coeff_fn(u)
    a2 = np.broadcast_to(np.asarray(a2, float), u.shape)
    a1 = np.broadcast_to(np.asarray(a1, float), u.shape)
    a0 = np.broadcast_to(np.asarray(a0, float), u.shape)
    L = np.zeros((N, N))
    Dg = np.zeros((N, N))  # block-diagonal first derivative, for the joining rows
    for k, (_, Du, D2u) in enumerate(parts):
        s = slice(k * m, (k + 1) * m)
        L[s, s] = a2[s, None] * D2u + a1[s, None] * Du
        Dg[s, s] = Du
    L[np.arange(N), np.arange(N)] += a0
    # rows eliminated: a condition at each outer end, continuity of g and g' at each join
    bnd = np.array([i for k in range(K) for i in (k * m, k * m + n)])
    B = np.zeros((2 * K, N))
    B[0] = bc0[1] * Dg[0]
    B[0, 0] += bc0[0]
    for k in range(1, K):
        r, q = k * m - 1, k * m  # right end of element k-1, left end of element k
        B[2 * k - 1, r], B[2 * k - 1, q] = 1.0, -1.0
        B[2 * k] = Dg[r] - Dg[q]
    B[-1] = bc1[1] * Dg[N - 1]
    B[-1, N - 1] += bc1[0]
    inner = np.setdiff1d(np.arange(N), bnd)
    T = -np.linalg.solve(B[:, bnd], B[:, inner])  # boundary values = T @ interior
    M = L[np.ix_(inner, inner)] + L[np.ix_(inner, bnd)] @ T
    if weight is not None:
        # M g = sigma w g  <=>  (M^{-1} W) g = (1/sigma) g: M^{-1} W is a smoothing
        # (compact) operator, well conditioned even where the weight vanishes.
        w = np.broadcast_to(np.asarray(weight, float), u.shape)[inner]
        M = np.linalg.solve(M, np.diag(w))
    if vectors:
        vals, vecs = sla.eig(M, check_finite=False, overwrite_a=True)
        full = np.empty((N, vecs.shape[1]), dtype=vecs.dtype)
        full[inner] = vecs
        full[bnd] = T @ vecs
    else:
        vals = sla.eigvals(M, check_finite=False, overwrite_a=True)
        full = np.empty((N, 0))
    if weight is not None:
        with np.errstate(divide="ignore", invalid="ignore"):
            vals = np.where(vals != 0, 1.0 / vals, np.inf)
    if K > 1:  # drop the duplicated join nodes from what is returned
        keep = np.ones(N, bool)
        keep[[k * m for k in range(1, K)]] = False
        u, full = u[keep], full[keep]
    return Discrete(u=u, values=vals, vectors=full)


def nearly_real(values: np.ndarray, imag_tol: float = 1e-8) -> np.ndarray:
    """Finite eigenvalues with |Im| <= imag_tol * max(1, |Re|) (QZ may return
    infinite ones for a singular weight)."""
    with np.errstate(invalid="ignore"):
        return np.isfinite(values) & (np.abs(values.imag) <= imag_tol * np.maximum(1.0, np.abs(values.real)))


def pick(values: np.ndarray, rule: str, imag_tol: float = 1e-8) -> int:
    """Index of the physical ground-state eigenvalue.

    ``largest``: the real eigenvalue with the largest real part (growth rate).
    ``smallest_positive``: the smallest real positive eigenvalue (threshold
    pencils, whose exact spectrum is real and positive).
    Nearly-real means |Im| <= imag_tol * max(1, |Re|).
    """
    real = nearly_real(values, imag_tol)
    re = np.where(real, values.real, 0.0)
    if rule == "largest":
        cand = np.where(real)[0]
        if cand.size == 0:
            return -1
        return int(cand[np.argmax(re[cand])])
    if rule == "smallest_positive":
        cand = np.where(real & (re > 0))[0]
        if cand.size == 0:
            return -1
        return int(cand[np.argmin(re[cand])])
    raise ValueError(rule)


EPS = float(np.finfo(float).eps)
SCHEDULE = (32, 48, 64, 96, 128, 192)


@dataclass(frozen=True)
class Adaptive:
    value: float
    error: float
    n: int
    disc: Discrete
    index: int


def adaptive(
    build: Callable[[int], Discrete],
    rule: str,
    rtol: float,
    schedule: tuple[int, ...] = SCHEDULE,
    what: str = "eigenvalue",
    floor: Callable[[int, float], float] | None = None,
    additive: bool = False,
) -> Adaptive:
    """Solve at increasing resolutions until two successive ones agree.

    The value returned is the coarser solve of the first pair that agrees, its
    error estimate ``max(2 |v_coarse - v_fine|, eps n_coarse^2 |v_coarse|)`` (or
    their sum with ``additive``):
    the finer solve validates the coarser one (the difference bounds the
    coarser truncation error under spectral convergence); the second term is
    the round-off floor of collocation with a second-derivative matrix,
    measured on this machine to bound the observed error for n <= 128, or
    ``floor(n, v)`` when given.  A mode that does not
    persist from one resolution to the next (a spurious mode) shows up as a
    large difference and forces a further refinement.
    """
    prev = None
    last = None
    for n in schedule:
        d = build(n)
        i = pick(d.values, rule)
        if i < 0:
            prev = None
            continue
        v = float(d.values[i].real)
        if prev is not None:
            pv, pn, pd, pi = prev
            # the difference bounds the coarse truncation error; with ``additive`` the
            # round-off floor is added rather than maxed (needed where round-off
            # dominates both solves: measured for size/A < 1)
            fl = floor(pn, pv) if floor else EPS * pn * pn * abs(pv)
            err = 2.0 * abs(v - pv) + fl if additive else max(2.0 * abs(v - pv), fl)
            last = (pv, err, pn)
            if err <= rtol * abs(pv):
                return Adaptive(pv, err, pn, pd, pi)
        prev = (v, n, d, i)
    from ..errors import ConvergenceError

    if last is None:
        raise ConvergenceError(f"no admissible {what} found at resolutions {schedule[0]}..{schedule[-1]}")
    v, err, n = last
    raise ConvergenceError(
        f"{what} did not reach rtol={rtol:.1e} by resolution n={n} "
        f"(best {v:.16g}, estimated relative error {err / abs(v):.1e})"
    )
