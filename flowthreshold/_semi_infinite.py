"""Shared driver for the two configurations on a semi-infinite domain (annular
and shear-gravity): a Schroedinger-type threshold pencil

    -g'' + a0(u) g = e w(u) g   on u in [0, U],  wall condition at 0, g(U) = 0,

in the log-mapped wall distance u, cut where the WKB decay has reached
exp(-22), re-cut until the cut is consistent with the excess found.  One size
at a time (``spectral_threshold``: full dense eigenvalue solves), or a whole
locus at once (``spectral_many``: shifted inverse iteration on stacked
matrices)."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from ._base import Solve
from .errors import ConvergenceError
from .special import EPS


@dataclass(frozen=True)
class PencilSpec:
    """``potential(u) -> (a0, w)``; ``cut(e) -> U``, where the WKB decay
    exponent ``decay(U, e)`` reaches DECAY_EXPONENT; ``wall`` = (alpha, beta) of
    alpha g + beta g' = 0 at u = 0; ``guess`` an excess at or above the root."""

    guess: float
    cut: Callable[[float], float]
    potential: Callable
    wall: tuple[float, float]
    decay: Callable[[float, float], float]
    # round-off floor eps n^2 e times this: 1 was measured to bound the error for
    # size/(A d) >= 1; below, the actual error reached 3.8x eps n^2 e (tests/data/extreme.csv),
    # so there the factor is 8 and the floor is added to the resolution difference
    floor_factor: float = 1.0


def spectral_threshold(name: str, size: float, rtol: float, spec: PencilSpec) -> Solve:
    """Smallest positive eigenvalue of the pencil, adaptive in resolution.  The
    cut is chosen for an excess at least as large as the one found, so the decay
    exponent actually reached is >= 22."""
    from .stability.collocation import adaptive
    from .stability.collocation import solve as csolve

    def coeffs(u):
        a0, w = spec.potential(u)
        return -1.0, 0.0, a0, w

    guess = spec.guess
    for _ in range(8):
        U = spec.cut(guess)

        def build(n, U=U):
            return csolve(n, 0.0, U, coeffs, spec.wall, (1.0, 0.0), vectors=False)

        r = adaptive(build, "smallest_positive", rtol, what=f"{name} threshold",
                     floor=lambda n, v: spec.floor_factor * EPS * n * n * abs(v), additive=spec.floor_factor > 1)
        if r.value <= guess * (1.0 + 1e-6):
            return Solve(r.value, r.error, "spectral", r.n)
        guess = r.value * 1.05
    raise ConvergenceError(f"{name}: the domain cut did not settle for size {size:g}")


def routes(name: str, pencil: Callable, charfun: Callable):
    """The routes of a semi-infinite configuration from its pencil and its mpmath
    characteristic function: (spectral, locus_many, mp_closed, solve)."""

    def spectral(size: float, material, bc: str, rtol: float) -> Solve:
        return spectral_threshold(name, size, rtol, pencil(size, material, bc))

    def locus_many(sizes, material, bc: str) -> list:
        return spectral_many(sizes, lambda s: pencil(s, material, bc), lambda s: spectral(s, material, bc, 1e-12))

    def mp_closed(size: float, material, bc: str, dps: int = 30) -> Solve:
        """The thesis' closed form (``charfun``) with mpmath at ``dps`` digits,
        rooted next to the spectral root.  Error estimate: bracket + 10^(4-dps)
        relative."""
        import mpmath as mp

        from .special import mp_threshold

        start = spectral(size, material, bc, 1e-7)  # a start only: the bracket is 100x its error
        with mp.workdps(dps):
            F = charfun(size, material, bc)
        return mp_threshold(F, start, dps)

    def solve(size: float, material, bc: str, method: str, rtol: float, surface=None) -> Solve:
        from .errors import InputError

        if method == "eigen" or (method == "auto" and material.law == "jop"):
            from .stability.configs import solve_configuration

            return solve_configuration(name, size, material, bc, rtol)
        if material.law != "linear":
            raise InputError(f"method={method!r}: the {name} closed form holds for the linear law only; "
                             "use --method eigen")
        if method in ("auto", "spectral"):
            return spectral(size, material, bc, rtol)
        if method == "mpmath":
            return mp_closed(size, material, bc)
        raise InputError(f"method={method!r} is not available for {name}; allowed: auto, spectral, mpmath, eigen")

    return spectral, locus_many, mp_closed, solve


LOCUS_PAIR = (32, 48)


def spectral_many(sizes, spec_of: Callable[[float], PencilSpec], scalar: Callable[[float], Solve]) -> list:
    """The thresholds of a locus, all sizes at once.

    Anchor sizes (ratio <= 4) are solved one by one (``scalar``, dense
    eigenvalues).  Every other size gets a shift and a cut interpolated in
    log-log between its two anchors (the excess is a smooth power of size, so
    the shift is within a few per cent of the root, far nearer it than the
    second eigenvalue at >= 1.7x), and shifted inverse iteration with
    Rayleigh-quotient updates, run on the stacked matrices of all sizes at
    once, converges to the eigenvalue nearest the shift.  A result is accepted
    only if its eigenvector has no interior zero (then it is the ground state,
    by Sturm-Liouville theory), the iteration settled, and the WKB decay reached
    at the cut is >= 22; its error estimate is that of the scalar route: twice
    the difference between n = 32 and 48, floored at eps n^2.  Anything else is
    None, left to the scalar route."""
    import numpy as np

    from .special import DECAY_EXPONENT

    W = np.asarray(sizes, float)
    out: list = [None] * W.size
    if W.size < 8:
        return out
    lo, hi = float(W.min()), float(W.max())
    anchors = np.geomspace(lo, hi, max(3, math.ceil(math.log(hi / lo) / math.log(4.0)) + 1))
    try:
        solved = [scalar(float(a)) for a in anchors]
    except ConvergenceError:
        return out
    ea = np.array([r.excess for r in solved])
    Ua = np.array([spec_of(float(a)).cut(1.05 * e) for a, e in zip(anchors, ea, strict=True)])
    logW, loga = np.log(W), np.log(anchors)
    pred = np.exp(np.interp(logW, loga, np.log(ea)))
    U = 1.05 * np.exp(np.interp(logW, loga, np.log(Ua)))  # long enough is checked below
    specs = [spec_of(float(s)) for s in W]
    n0, n1 = LOCUS_PAIR
    s32, ok, g32 = _inverse_iteration(n0, U, specs, pred)
    # the finer solve starts from the coarse eigenpair (interpolated): one or two steps
    s48, ok48, _ = _inverse_iteration(n1, U, specs, s32, _interpolation(n0, n1) @ g32.T)
    ok &= ok48
    factor = np.array([sp.floor_factor for sp in specs])
    diff, fl = 2 * np.abs(s32 - s48), factor * EPS * LOCUS_PAIR[0] ** 2 * np.abs(s32)
    err = np.where(factor > 1, diff + fl, np.maximum(diff, fl))
    ok &= np.isfinite(s32) & (s32 > 0)
    for i in np.nonzero(ok)[0]:
        if specs[i].decay(float(U[i]), float(s32[i])) >= DECAY_EXPONENT:
            out[i] = Solve(float(s32[i]), float(err[i]), "spectral", LOCUS_PAIR[0])
    for a, r in zip(anchors, solved, strict=True):  # the end points are anchors: keep their full solves
        for i in np.nonzero(W == a)[0]:
            out[i] = r
    return out


def _interpolation(n0: int, n1: int):
    """Barycentric interpolation from the n0 + 1 to the n1 + 1 ascending
    Chebyshev-Lobatto points of the same interval: a (n1 + 1, n0 + 1) matrix."""
    import numpy as np

    from .stability.collocation import cheb

    t0, t1 = cheb(n0)[0][::-1], cheb(n1)[0][::-1]
    wts = (-1.0) ** np.arange(n0 + 1)
    wts[0] *= 0.5
    wts[-1] *= 0.5
    d = t1[:, None] - t0[None, :]
    exact = d == 0
    d[exact] = 1.0
    P = wts[None, :] / d
    P /= P.sum(axis=1, keepdims=True)
    rows = exact.any(axis=1)
    P[rows] = exact[rows].astype(float)
    return P


def _inverse_iteration(n: int, U, specs, shift, x0=None, iterations: int = 8):
    """Stacked shifted inverse iteration at resolution ``n`` for every size,
    from ``x0`` (full grid, one column per size) or ones; returns (eigenvalues,
    accepted flags, eigenvectors on the full grid)."""
    import numpy as np

    from .stability.collocation import cheb

    t, D, D2 = cheb(n)
    t, D, D2 = t[::-1], D[::-1, ::-1], D2[::-1, ::-1]
    inner = np.arange(1, n)
    N = len(specs)
    h = 0.5 * np.asarray(U)  # element half-width per size
    u = h[:, None] * (t[None, :] + 1.0)
    a0 = np.empty((N, n + 1))
    w = np.empty((N, n + 1))
    alpha = np.empty(N)
    beta = np.empty(N)
    for i, sp in enumerate(specs):
        a0[i], w[i] = sp.potential(u[i])
        alpha[i], beta[i] = sp.wall
    # wall row alpha g0 + (beta/h) D[0] g = 0 with g_n = 0 eliminates g0 = tvec . g_inner
    b = beta / h
    tvec = -(b[:, None] * D[0, inner][None, :]) / (alpha + b * D[0, 0])[:, None]
    M = -(D2[np.ix_(inner, inner)][None] + D2[inner, 0][None, :, None] * tvec[:, None, :]) / (h * h)[:, None, None]
    M[:, np.arange(n - 1), np.arange(n - 1)] += a0[:, inner]
    Wd = w[:, inner]
    sigma = np.array(shift, float)
    x = np.ones((N, n - 1)) if x0 is None else np.ascontiguousarray(x0[1:n].T)
    step = np.full(N, np.inf)
    active = np.arange(N)
    with np.errstate(all="ignore"):
        for _ in range(iterations):  # only the rows still moving
            A, wa, xa, sa = M[active], Wd[active], x[active], sigma[active]  # fancy indexing copies
            A[:, np.arange(n - 1), np.arange(n - 1)] -= sa[:, None] * wa
            try:
                y = np.linalg.solve(A, (wa * xa)[..., None])[..., 0]
            except np.linalg.LinAlgError:  # a shift hit an eigenvalue exactly: leave all to the scalar route
                return sigma, np.zeros(N, bool), np.zeros((N, n + 1))
            st = np.sum(xa * xa, axis=1) / np.sum(xa * y, axis=1)
            sigma[active] = sa + st
            step[active] = st
            x[active] = y / np.linalg.norm(y, axis=1)[:, None]
            active = active[np.abs(st) > 1e-13 * np.abs(sa + st)]  # settled (the next step is ~ its square)
            if active.size == 0:
                break
    nodeless = np.all(x > 0, axis=1) | np.all(x < 0, axis=1)
    settled = np.abs(step) <= 1e-13 * np.abs(sigma)
    full = np.zeros((N, n + 1))
    full[:, 1:n] = x
    full[:, 0] = np.sum(tvec * x, axis=1)
    return sigma, nodeless & settled & np.isfinite(sigma), full
