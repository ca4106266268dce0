"""The any-law threshold (sigma(e) = 0 for a law not affine in mu) of many problems
at once: the members of one mesh structure stacked (:class:`~.sem.FormStack`),
Newton's method run for all of them in step (:func:`law_roots`).

It is :func:`~.pencil.coarse_root` followed by :func:`~.pencil.marginal_root`, the
same steps, tests and error model member by member (at the degrees
LAW_STACK_ORDERS, which meet a locus's node tolerance), with the numpy work of a step
(potentials, quotients, slopes, Newton updates, tails, estimates) done once for the
stack; only each member's banded Cholesky factor and solves are its own.  A member
that would take a path these do not (a start whose factor does not exist, an
iteration that does not settle, a fine step that needs evaluating again) is marked
failed, for the caller's one-problem route to solve."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from . import errormodel as em
from .pencil import COARSE_SETTLED, LAW_STACK_ORDERS, LAW_TOP, MARGINAL_FREE, START_NEAR_ZERO, Variable, newton_update
from .sem import NEAR_FIRST, SETTLE_ULPS, End, FormStack, element_nodes, polish_gap

Parts = Callable[[np.ndarray], tuple]
"""nodes (S, E, N+1) of all S members -> (p, w, f, c = 1 - f) on them, each
broadcastable to the nodes' shape: the form -(p g')' - w S(mu_w f) g = sigma w g of
every member."""

Source = Callable[[np.ndarray, np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]
"""(f, c, e) -> (S, dS/dmu) at mu = (mu_s + e) f, e broadcast against f (one row per member)."""

MAX_STEPS = 12
"""Newton steps on the coarse degree before a member is left to the one-problem route
(from a start within ~1e-3 of the root it takes 3)."""


@dataclass(frozen=True)
class StackRoots:
    """Per member: the root on the fine degree, its error estimate, the root on the
    coarse degree (NaN where the member failed), and the unknowns of the fine solve."""

    value: np.ndarray
    error: np.ndarray
    coarse: np.ndarray
    unknowns: int


class _Degree:
    """The stack of one degree: parts on its nodes, and the form at excesses e."""

    def __init__(self, edges: np.ndarray, order: int, parts: Parts, source: Source, left: End, right: End):
        self.nodes = element_nodes(edges, order)
        p, w, f, c = parts(self.nodes)
        shape = self.nodes.shape
        self.w, self.f, self.c = (np.broadcast_to(np.asarray(a, float), shape) for a in (w, f, c))
        self.source = source
        self.base = FormStack(edges, order, p, np.zeros(shape), self.w, left, right)

    def at(self, e: np.ndarray) -> tuple[FormStack, np.ndarray]:
        """The stack with the potential -w S at each member's excess, and d q/d e."""
        S, dS = self.source(self.f, self.c, e[:, None, None])
        return self.base.with_potential(-self.w * S), -self.w * dS * self.f

    @staticmethod
    def slopes(st: FormStack, dq: np.ndarray, rows: np.ndarray, X: np.ndarray) -> np.ndarray:
        """d sigma/d e = int (dq/de) g^2 / int w g^2 (Hellmann-Feynman) of members ``rows``."""
        g2 = st.full(X)[:, st.idx] ** 2
        wq = st.wq[rows]
        return (wq * dq[rows] * g2).sum(axis=(1, 2)) / (wq * st.r[rows] * g2).sum(axis=(1, 2))


def _inverse(st: FormStack, rows: np.ndarray, shifts: np.ndarray, X: np.ndarray, settle: np.ndarray | None,
             maxit: int) -> tuple[np.ndarray, np.ndarray]:
    """:func:`~.sem.inverse_iteration` for members ``rows`` in step, each from its row of
    ``X`` with its shift: (ok, the last vectors).  ``ok`` is False where the factor does
    not exist (the shift is not below the member's lowest eigenvalue), a step is not
    finite, or the Wielandt estimate shift + x.Mx / x.My does not settle to ``settle``
    (None: exactly ``maxit`` steps)."""
    solvers = [st.factor_at(int(j), float(s)) for j, s in zip(rows.tolist(), shifts.tolist(), strict=True)]
    live = np.array([sv is not None for sv in solvers], bool)
    ok = live.copy()
    M = st.mass[rows]
    X = np.array(X, float)
    Y = np.zeros_like(X)
    prev = np.full(rows.size, math.inf)
    for _ in range(maxit):
        go = np.nonzero(live)[0].tolist()
        if not go:
            break
        MX = M * X
        for k in go:
            Y[k] = solvers[k](MX[k])
        my = (MX * Y).sum(axis=1)
        good = live & (my > 0) & (my < math.inf)  # also not NaN
        ok &= good | ~live
        live &= good
        my = np.where(good, my, 1.0)
        if settle is not None:
            est = shifts + (MX * X).sum(axis=1) / my  # the Wielandt estimate
            live &= ~(np.abs(est - prev) <= settle)
            prev = est
        X[good] = Y[good] / np.sqrt(my[good])[:, None]
    if settle is not None:
        ok &= ~live  # the ones still live did not settle
    return ok, X


def _certified(st: FormStack, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The lowest eigenpairs of members ``rows`` without a start (:func:`~.sem.lowest_bracketed`
    near 0): inverse iteration from the constant vector at NEAR_FIRST x START_NEAR_ZERO of
    its quotient's terms below 0, then at START_NEAR_ZERO where that shift is not below
    the lowest eigenvalue; certified by one step from a factor just below the result
    (:func:`~.sem.polish_gap`).  (vectors, quotients, their terms' sizes, which succeeded)."""
    ones = np.ones((rows.size, st.unknowns))
    _, sc1 = st.quotients(rows, ones)
    X = ones.copy()
    got = np.zeros(rows.size, bool)
    for frac in (NEAR_FIRST * START_NEAR_ZERO, START_NEAR_ZERO):
        k = np.nonzero(~got)[0]
        if k.size == 0:
            break
        sh = -frac * sc1[k]
        ok, Xl = _inverse(st, rows[k], sh, ones[k], SETTLE_ULPS * em.EPS * sc1[k], 60)
        v, sc = st.quotients(rows[k], Xl)
        ok &= v >= sh
        k, v, sc, Xl = k[ok], v[ok], sc[ok], Xl[ok]
        ok, Xp = _inverse(st, rows[k], v - polish_gap(v, sc), Xl, None, 1)
        got[k[ok]] = True
        X[k[ok]] = Xp[ok]
    val, sc = st.quotients(rows, X)
    return X, val, sc, got


def law_roots(edges: np.ndarray, parts: Parts, source: Source, left: End, right: End, starts: np.ndarray,
              top: float, truncation: float = 0.0, top_margin: float = LAW_TOP,
              orders: tuple[int, int] = LAW_STACK_ORDERS, var: Variable | None = None) -> StackRoots:
    """For every member (meshes ``edges`` (S, E + 1), E >= 2, one structure) the excess
    e in (0, top) at which the lowest eigenvalue sigma of -(p g')' - w S(mu_w f) g =
    sigma w g crosses 0, from ``starts`` near it (an interpolant of roots at
    neighbouring sizes): Newton's method on the coarse degree, kept in its bracket
    [0, top), its first eigenpair certified (inverse iteration from NEAR_FIRST x
    START_NEAR_ZERO of the quotient's terms below 0, then START_NEAR_ZERO, and a
    factor just below the result), stepping in ``var`` (:func:`~.pencil.newton_update`),
    then a Newton step on the fine degree; error
    SAFETY x (|fine - coarse root| + the fine step's remainder + ``truncation`` x the
    terms' size + rounding, over the slope), as :func:`~.pencil.marginal_root`.  NaN
    marks a member left to the one-problem route."""
    edges = np.asarray(edges, float)
    S = edges.shape[0]
    e = np.array(starts, float)
    value = np.full(S, math.nan)
    error = np.full(S, math.nan)
    coarse_root = np.full(S, math.nan)
    alive = (e > 0) & (e < top)
    lo, hi = np.zeros(S), np.full(S, float(top))
    last = np.full(S, math.inf)
    sigma = np.full(S, math.nan)  # the last evaluated coarse eigenvalue and its terms' size
    scale = np.full(S, math.nan)
    coarse = _Degree(edges, orders[0], parts, source, left, right)
    X = np.ones((S, coarse.base.unknowns))
    first = True
    todo = np.nonzero(alive)[0]
    for _ in range(MAX_STEPS):
        if todo.size == 0:
            break
        st, dq = coarse.at(np.where(alive, e, 0.5 * top))
        if first:
            Xr, val, sc, ok = _certified(st, todo)
            first = False
        else:  # continued from the last vector, as pencil._sigma_at
            loose = 1e-3 * sigma[todo] ** 2 / (SETTLE_ULPS * em.EPS * scale[todo])
            sh = -np.maximum(2.0 * np.abs(sigma[todo]), 1e-3 * scale[todo])
            ok, Xr = _inverse(st, todo, sh, X[todo], SETTLE_ULPS * em.EPS * np.maximum(scale[todo], loose), 40)
            val, sc = st.quotients(todo, Xr)
            ok &= val >= sh
        alive[todo[~ok]] = False
        todo, Xr, val, sc = todo[ok], Xr[ok], val[ok], sc[ok]
        if todo.size == 0:
            break
        slope = coarse.slopes(st, dq, todo, Xr)
        X[todo], sigma[todo], scale[todo] = Xr, val, sc
        et = e[todo]
        pos = val > 0
        lo[todo] = np.where(pos, et, lo[todo])
        hi[todo] = np.where(pos, hi[todo], et)
        falls = slope < 0
        with np.errstate(all="ignore"):
            step = -val / slope
        new = newton_update(var, et, step)
        exact = falls & (np.abs(step) <= 4 * em.EPS * et)
        quad = falls & ~exact & (np.abs(step) <= COARSE_SETTLED * et) & (
            np.abs(step) <= COARSE_SETTLED ** 0.5 * last[todo]) & (lo[todo] < new) & (new < hi[todo])
        coarse_root[todo[exact]] = et[exact]
        coarse_root[todo[quad]] = new[quad]
        last[todo] = np.abs(step)
        inside = (lo[todo] < new) & (new < hi[todo])
        new = np.where(inside, new, np.where(np.isfinite(hi[todo]), 0.5 * (lo[todo] + hi[todo]), 2.0 * et))
        fail = ~falls | (~(exact | quad) & (new > (1.0 - top_margin) * top))  # False for an infinite top
        alive[todo[fail]] = False
        go = ~(exact | quad | fail)
        e[todo[go]] = new[go]
        todo = todo[go]
    done = np.nonzero(np.isfinite(coarse_root))[0]
    if done.size == 0:
        return StackRoots(value, error, coarse_root, 0)
    # the fine degree: one Newton step from the coarse root
    fine = _Degree(edges, orders[1], parts, source, left, right)
    ec = coarse_root[done]
    st, dq = fine.at(np.where(np.isfinite(coarse_root), coarse_root, 0.5 * top))
    delta = np.maximum(1e-4 * scale[done], 4.0 * np.abs(sigma[done]))
    n = fine.base.unknowns
    ok, Xf = _inverse(st, done, -delta, np.ones((done.size, n)), None, 4)  # as sem.lowest_near
    val, sc = st.quotients(done, Xf)
    slope = fine.slopes(st, dq, done, Xf)
    with np.errstate(all="ignore"):
        ef = ec - val / slope
        step = ef - ec
        remainder = em.NEWTON_MODEL_SAFETY * step * step / np.minimum(ef, top - ef)
        ok &= (val >= -delta) & (slope < 0) & (ef > 0) & (ef < top) & (remainder <= MARGINAL_FREE * ef)
    ok &= st.tails(Xf) <= 1e-8
    grading = st.grading(done)
    for i in np.nonzero(ok)[0].tolist():
        j = int(done[i])
        s = abs(float(slope[i]))
        trunc = abs(float(step[i])) + float(remainder[i]) + truncation * float(sc[i]) / s
        value[j] = float(ef[i])
        error[j] = em.estimate(trunc, em.rounding_quotient(float(sc[i]), n, float(grading[i])) / s)
    coarse_root[done[~ok]] = math.nan
    return StackRoots(value, error, coarse_root, n)
