"""Generic Chebyshev solver for the growth rate of a StabilityProblem and for a
threshold along a parameter."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from ..errors import ConvergenceError, InputError
from ..special import DECAY_EXPONENT as GAMMA
from .collocation import EPS, SCHEDULE, nearly_real
from .collocation import solve as csolve
from .problem import StabilityProblem


@dataclass(frozen=True)
class EigenResult:
    """Outcome of a growth-rate solve (immutable).

    ``growth_rate`` is the largest eigenvalue lambda of L (in units of 1/t0);
    ``error_estimate`` is absolute: twice the difference between the two
    agreeing resolutions, floored at eps n^2 max|L| (round-off), plus the
    measured change from moving a domain cut out (WKB decay exp(-22) to exp(-33)).
    ``eigenfunction`` is the ground state on ``x`` (max |g| = 1, positive).
    """

    growth_rate: float
    error_estimate: float
    eigenvalues: tuple[float, ...]
    x: np.ndarray
    eigenfunction: np.ndarray
    resolution: int
    domain_used: tuple[float, float]
    converged: bool
    message: str

    def to_dict(self) -> dict:
        return {
            "growth_rate": self.growth_rate, "error_estimate": self.error_estimate,
            "flows": self.growth_rate > 0, "eigenvalues": list(self.eigenvalues), "resolution": self.resolution,
            "domain_used": list(self.domain_used), "converged": self.converged, "message": self.message,
        }


class _Disc:
    """Map and coefficients of one problem on one (possibly truncated) domain.

    ``weight`` (a callable of x, or None) turns the problem into the pencil
    A^2 lap g + S g = sigma (-weight) g of a threshold along a parameter."""

    def __init__(self, p: StabilityProblem, X: float, weight: Callable | None = None, lo: float | None = None):
        self.p = p
        self.weight = weight
        a = p.domain[0]
        self.cut_left = lo is not None and lo > a  # a Dirichlet cut replaces the left end
        self.cut_right = X < p.domain[1]
        self.start = start = lo if self.cut_left else a
        x0 = p.singular_point
        if x0 is None and p.m and a > 0:
            x0 = 0.0
        self.x0 = x0
        if x0 is not None:  # x = x0 + (a - x0) e^u
            c = a - x0
            self.u0, self.u1 = math.log((start - x0) / c), math.log((X - x0) / c)
            self.x = lambda u: x0 + c * np.exp(u)
            self.dx = lambda u: c * np.exp(u)
            to_u = lambda x: math.log((x - x0) / c)  # noqa: E731
        else:
            self.u0, self.u1 = start, X
            self.x = lambda u: u
            self.dx = lambda u: np.ones_like(u)
            to_u = float
        self.breaks = tuple(to_u(x) for x in p.breakpoints if start < x < X)
        self.A2 = p.material.A ** 2

    def coeffs(self, u):
        x = self.x(u)
        J = self.dx(u)  # dx/du
        m = self.p.m
        with np.errstate(divide="ignore", invalid="ignore"):
            mx = np.where(x > 0, m / np.where(x > 0, x, 1.0), 0.0) if m else np.zeros_like(x)
        if self.x0 is not None:  # d/dx = (1/J) d/du, d2/dx2 = (1/J^2)(d2/du2 - d/du)
            a2 = self.A2 / J**2
            a1 = self.A2 * (-1.0 / J**2 + mx / J)
        else:
            a2 = np.full_like(u, self.A2)
            a1 = self.A2 * mx
        w = None if self.weight is None else -np.asarray(self.weight(x), float)
        return a2, a1, self.p.source(x), w

    def bc(self, bc, end):
        if (end == 0 and self.cut_left) or (end == 1 and self.cut_right):
            return (1.0, 0.0)  # a WKB cut: the mode has decayed by exp(-22) there
        if bc.kind == "neumann":
            return (0.0, 1.0)
        if bc.kind in ("dirichlet", "decay"):
            return (1.0, 0.0)
        u = self.u0 if end == 0 else self.u1
        J = float(self.dx(np.array([u]))[0])
        return (-bc.k * J, 1.0)  # g_x = k g  <=>  g_u - k J g = 0

    def solve(self, n, vectors=False):
        return csolve(n, self.u0, self.u1, self.coeffs, self.bc(self.p.bc_left, 0), self.bc(self.p.bc_right, 1),
                      vectors=vectors, breaks=self.breaks)

    def schedule(self):
        """Resolutions per element: fewer points each when there are many elements."""
        k = len(self.breaks) + 1
        if k <= 4:
            return SCHEDULE
        sched = tuple(n for n in (6, 8, 12, 16, 24, 32, 48, 64) if k * (n + 1) <= 1200)
        return sched if len(sched) >= 2 else (6, 8)


def s_infinity(p: StabilityProblem) -> float:
    """S far out on an infinite end (the top of the continuous spectrum)."""
    a = p.domain[0]
    far = a + max(abs(a), p.material.A, 1.0) * 1e8
    return float(p.source(np.array([far]))[0])


def _initial_cut(p: StabilityProblem, level: float = 0.0, gamma: float = GAMMA) -> float:
    """Truncation point of an infinite end: beyond the last x where S >= level
    (on a geometric probe grid), far enough that the WKB exponent
    int sqrt(level - S)/A dx reaches GAMMA."""
    a = p.domain[0]
    A = p.material.A
    scale = max(abs(a), A, 1.0)
    probe = a + scale * np.geomspace(1e-6, 1e8, 600)
    S = p.source(probe)
    if S[-1] >= 0:
        raise InputError("the field does not decay below mu_s at infinity: no decaying ground state; "
                         "allowed: fields with mu(x) < mu_s far out")
    pos = np.nonzero(S >= level)[0]
    start = probe[pos[-1]] if pos.size else a
    # integrate outward on a geometric grid from `start`
    grid = start + (max(start - a, 0) + scale) * (np.geomspace(1e-4, 1e7, 4000))
    q = np.sqrt(np.maximum(level - p.source(grid), 0.0)) / A
    expo = np.concatenate([[0.0], np.cumsum(0.5 * (q[1:] + q[:-1]) * np.diff(grid))])
    k = np.searchsorted(expo, gamma)
    if k >= grid.size:
        raise ConvergenceError("could not find a truncation point for the infinite end")
    return float(grid[k])


def window(p: StabilityProblem, gamma: float = GAMMA, level: float = 0.0) -> tuple[float, float]:
    """The part of the domain the ground state lives on: an infinite end is cut
    (``_initial_cut``); a finite end is cut where the WKB decay exponent
    int sqrt(level - S)/A dx from the region where S >= level (or, if S stays
    below, where it is largest) has reached ``gamma``, if the end lies beyond
    1.5 ``gamma`` (a thin layer in a wide domain, e.g. a wide chute or a tiny
    A).  ``level`` is 0 for thresholds, a lower estimate of lambda for a
    strongly growing mode.  The cut is Dirichlet; its effect is measured by the
    caller (cut at 1.5 gamma and compare)."""
    a, b = p.domain
    if math.isinf(b):
        return a, _initial_cut(p, level, gamma)
    A = p.material.A
    span = b - a
    g = np.geomspace(1e-12, 0.5, 1500)
    x = np.unique(np.concatenate([a + span * g, b - span * g, np.linspace(a, b, 2001)]))
    S = p.source(x)
    top = float(np.max(S))
    core = np.nonzero(S >= min(level, top))[0]
    q = np.sqrt(np.maximum(level - S, 0.0)) / A
    cum = np.concatenate([[0.0], np.cumsum(0.5 * (q[1:] + q[:-1]) * np.diff(x))])
    lo, hi = a, b
    left = cum[core[0]] - cum  # decay from the core's left edge towards a
    if left[0] > 1.5 * gamma:
        lo = float(x[np.nonzero(left <= gamma)[0][0]])
    right = cum - cum[core[-1]]
    if right[-1] > 1.5 * gamma:
        hi = float(x[np.nonzero(right <= gamma)[0][-1]])
    return lo, hi


def growth_rate(p: StabilityProblem, rtol: float = 1e-10, n_eigs: int = 1, atol: float | None = None) -> EigenResult:
    """Largest eigenvalue of L with its eigenfunction, at adaptive resolution.

    Converged means two successive resolutions (32, 48, 64, 96, 128, 192) agree
    to ``rtol`` relative to max(|lambda|, max |S|) (or to ``atol`` if given); for an infinite end the
    truncation is then moved out (WKB decay exp(-22) to exp(-33)) and the
    change is added to the error estimate; the same holds for a cut of a finite
    domain around a thin layer (``window``).  A mode that grows fast enough to
    be a layer narrower than the region where S > 0 is windowed again around
    S >= 0.9 lambda.  On an infinite end, a truncated eigenvalue at or below
    S(inf) means no bound state: lambda is then the continuum edge S(inf).  Spurious modes (not persisting between
    resolutions) are rejected by the same comparison.
    """
    a, b = p.domain
    level = 0.0
    lo, X = window(p)
    for attempt in range(5):
        try:
            res = _adaptive_growth(p, X, rtol, n_eigs, atol, lo)
            break
        except ConvergenceError:
            # a strongly growing mode is a layer much narrower than the region where
            # S >= level: window again around S >= 0.9 lambda, lambda from the
            # finest solve tried (the cut is checked below as always)
            d = _Disc(p, X, lo=lo).solve(SCHEDULE[-1])
            top = d.values[nearly_real(d.values)].real
            if attempt == 4 or top.size == 0 or not np.max(top) > level:
                raise
            level = 0.9 * float(np.max(top))
            lo, X = window(p, level=level)
    if (lo, X) != (a, b):
        lo2, X2 = window(p, 1.5 * GAMMA, level)
        res2 = _reference_solve(lambda t, a_: _adaptive_growth(p, X2, t, n_eigs, a_, lo2), rtol, atol)
        shift = abs(res2.growth_rate - res.growth_rate)
        # the solve with the farther cut is the reference (its own cut error is
        # ~exp(-66)): |lambda - truth| <= shift + its error, and >= our own estimate
        res = replace(res, error_estimate=max(res.error_estimate, shift + res2.error_estimate),
                      message=res.message + f"; truncation to {lo:.6g}:{X:.6g} changed lambda by {shift:.1e} "
                      "when moved out to decay exp(-33)")
    if math.isinf(b):
        edge = s_infinity(p)
        if res.growth_rate <= edge:  # no bound state above the continuous spectrum (-inf, S(inf)]
            res = EigenResult(edge, 0.0, (edge,), res.x, res.eigenfunction, res.resolution, res.domain_used, True,
                              f"no bound state: the top of the spectrum is the edge of the continuous spectrum, "
                              f"S(inf) = {edge:.6g} (the truncated problem gave {res.growth_rate:.6g})")
    return res


def _reference_solve(run, rtol, atol=None):
    """The solve with the farther cut, a decade tighter than the first (it is the
    reference the first is measured against); at the first's tolerance if the
    tighter one cannot be met."""
    try:
        return run(max(rtol / 10, 1e-13), None if atol is None else atol / 10)
    except ConvergenceError:
        return run(rtol, atol)


def _adaptive_growth(p: StabilityProblem, X: float, rtol: float, n_eigs: int, atol: float | None,
                     lo: float | None = None) -> EigenResult:
    disc = _Disc(p, X, lo=lo)
    probe = p.source(disc.x(np.linspace(disc.u0, disc.u1, 65)))
    # size of the operator's terms: the source and the diffusion over the domain
    span = X - (disc.start if disc.x0 is None else disc.x0)
    scale = max(float(np.max(np.abs(probe))), p.material.A ** 2 / span**2, 1e-300)
    prev = None
    for n in disc.schedule():
        d = disc.solve(n, vectors=True)
        if prev is not None:
            pn, pd = prev
            i, j = _persistent_top(pd.values, d.values, scale)
            if i >= 0:
                plam, lam = float(pd.values[i].real), float(d.values[j].real)
                floor = EPS * pn * pn * scale
                err = max(2 * abs(lam - plam), floor)
                # converged: within tolerance, or down to the round-off floor (the
                # error estimate then says what was attained)
                if err <= (atol if atol is not None else rtol * max(abs(plam), scale)) or err == floor:
                    return _result(pd, i, plam, err, pn, disc, (disc.start, X), n_eigs, d.values, scale)
        prev = (n, d)
    tol = f"atol={atol:.1e}" if atol is not None else f"rtol={rtol:.1e}"
    raise ConvergenceError(f"growth rate did not converge to {tol} by n={disc.schedule()[-1]} per element")


DRIFT = 1e-4  # relative (to the operator scale) change beyond which a mode counts as spurious


def _persistent_top(coarse: np.ndarray, fine: np.ndarray, scale: float) -> tuple[int, int]:
    """Largest real eigenvalue of the coarse solve that the fine solve repeats
    to within DRIFT * scale (eigentools' two-resolution test; a mode of the
    discretisation, not of the operator, moves between resolutions), and the
    index of its partner in the fine solve; (-1, -1) if none."""
    rc, rf = nearly_real(coarse), nearly_real(fine)
    if not rf.any():
        return -1, -1
    fv = fine.real.copy()
    fv[~rf] = np.nan
    for i in np.argsort(np.where(rc, -coarse.real, np.inf)):
        if not rc[i]:
            break
        j = int(np.nanargmin(np.abs(fv - coarse[i].real)))
        if abs(fv[j] - coarse[i].real) <= DRIFT * scale:
            return int(i), j
    return -1, -1


def mode(disc: _Disc, d, i: int) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvector ``i`` of the solve ``d`` on its x grid, max |g| = 1 (read-only arrays)."""
    g = d.vectors[:, i].real
    g = g / g[np.argmax(np.abs(g))]
    x = disc.x(d.u)
    for arr in (x, g):
        arr.setflags(write=False)
    return x, g


def _result(d, i, lam, err, n, disc, dom, n_eigs, fine, scale) -> EigenResult:
    x, g = mode(disc, d, i)
    v = d.values
    fv = fine.real[nearly_real(fine)]
    vals = np.sort([x.real for x in v[nearly_real(v)]
                    if x.real <= lam and np.min(np.abs(fv - x.real)) <= DRIFT * scale])[::-1]
    return EigenResult(lam, err, tuple(float(v) for v in vals[:n_eigs]), x, g, n, dom, True,
                       f"converged at n={n}")
