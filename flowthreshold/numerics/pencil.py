"""Threshold pencils on a fixed mesh at two polynomial degrees: the value of the
finer, and the error model's estimate from their difference (for the symmetric
pencils of the linear law without a second solve: :func:`coarse_difference`)."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from ..errors import ConvergenceError
from . import errormodel as em
from .sem import (
    SETTLE_ULPS,
    Eigen,
    FamilyMembers,
    Form,
    FormFamily,
    FormStack,
    Mesh,
    inverse_iteration,
    lowest_bracketed,
    lowest_continued,
    lowest_inverse,
    lowest_near,
    lowest_polished,
    polished,
    shift_below,
)

Members = FamilyMembers | FormStack
"""Lowest-eigenpair problems indexed 0..n-1, each factored alone (:func:`members_row`)."""


@dataclass(frozen=True)
class PencilValue:
    value: float
    error: float
    unknowns: int
    eigen: Eigen


def two_orders(make: Callable[[Mesh], Form], mesh: Mesh, coarse: int, fine: int, truncation: float = 0.0,
               upper: float | None = None) -> PencilValue:
    """The lowest eigenvalue of ``make(mesh)`` at degree ``fine``, its error from the
    degree ``coarse`` (:func:`coarse_difference`): SAFETY * (difference + truncation +
    rounding).  The solve is shifted inverse iteration from a bracket (``upper``: an
    estimate above the eigenvalue) or a symmetric eigensolve."""
    f = make(mesh.with_order(fine))
    e = lowest_inverse(f, upper) if upper is not None else lowest_polished(f)
    diff = coarse_difference(f, e.vector, e.value, coarse)
    err = em.estimate(diff + truncation, em.rounding_quotient(e.scale, e.unknowns, mesh.grading()))
    return PencilValue(e.value, err, e.unknowns, e)


def coarse_difference(form: Form, g: np.ndarray, value: float, coarse: int) -> float:
    """The error model's difference between degrees for the lowest eigenpair
    (``value``, full vector ``g``) of ``form``: the Rayleigh quotient of g's interpolant
    at degree ``coarse`` (:meth:`~.sem.Form.coarsened`) minus ``value``.  By the min-max
    principle that quotient is at least the lowest eigenvalue of the degree-``coarse``
    space, so the difference is at least the one a second solve at that degree would
    give, without the solve."""
    q, _ = form.quotient(form.coarsened(g, coarse))
    return abs(q - value)


@dataclass(frozen=True)
class RowValues:
    """Lowest eigenvalues along a family (see :func:`family_row`); NaN where a solve failed."""

    value: np.ndarray
    error: np.ndarray
    scale: np.ndarray
    unknowns: int
    vectors: np.ndarray | None = None  # the eigenvectors' free unknowns, rows (members_row)


def family_row(make: Callable[[Mesh], tuple[Form, np.ndarray]], mesh: Mesh, coarse: int, fine: int,
               t: np.ndarray, truncation: float = 0.0, first_upper: float | None = None) -> RowValues:
    """The lowest eigenvalue sigma_j of a(g, g) - t_j b(g, g) = sigma m(g, g) for every
    t_j at degree ``fine`` on one mesh; error SAFETY * (difference + truncation * scale
    + rounding), the difference to degree ``coarse`` as in :func:`coarse_difference`.
    ``make(mesh)`` gives the form of a and m and b's coefficient on the element nodes.
    The members are continued along ascending t (:func:`members_row`)."""
    t = np.asarray(t, float)
    order = np.argsort(t)
    fam = FormFamily(*make(mesh.with_order(fine)))
    row = members_row(fam.along(t[order]), t[order], coarse, truncation, first_upper=first_upper)
    value, error, scales = (np.empty(t.size) for _ in range(3))
    value[order], error[order], scales[order] = row.value, row.error, row.scale
    return RowValues(value, error, scales, row.unknowns)


def stack_row(stack: FormStack, sizes: np.ndarray, coarse: int, power: float, truncation: float = 0.0,
              first_upper: float | None = None, start: Start | None = None) -> RowValues:
    """The lowest eigenvalue of every member of ``stack`` (one problem at monotone
    ``sizes``, each on its own mesh of one structure, the eigenvalue about sizes^``power``),
    continued along the sizes in log-log (:func:`members_row`), error as :func:`family_row`."""
    return members_row(stack, np.asarray(sizes, float), coarse, truncation, power, first_upper, start)


def start_from(stack: FormStack, row: RowValues, ts: np.ndarray, then: FormStack) -> Start | None:
    """Where a sweep of ``then`` picks up from one of ``stack`` (solved at monotone ``ts``
    as ``row``) backwards from its first member: that member's vector carried to the
    nodes of ``then``'s first member (:meth:`~.sem.FormStack.carried`), the first two
    eigenvalues in reverse; None when those two are not both solved."""
    if ts.size < 2 or row.vectors is None or not np.all(np.isfinite(row.value[:2])):
        return None
    return Start(stack.carried(0, row.vectors[0], then, 0), (float(ts[1]), float(ts[0])),
                 (float(row.value[1]), float(row.value[0])), float(row.scale[0]))


def members_row(members: Members, ts: np.ndarray, coarse: int, truncation: float = 0.0, power: float | None = None,
                first_upper: float | None = None, start: Start | None = None) -> RowValues:
    """The lowest eigenvalues of ``members`` 0..len(ts)-1 (at monotone parameters ``ts``).

    Each eigenpair is continued from the previous member's: inverse iteration from its
    vector with a shift below the extrapolated eigenvalue (the Cholesky factor exists
    only below the lowest eigenvalue, so a factor that exists proves the iteration
    converges to the lowest pair), until the Wielandt estimate settles.  A symmetric
    eigensolve, polished (:func:`~.sem.lowest_polished`), takes over where a factor
    fails.  The values returned are the vectors' Rayleigh quotients, summed for the
    whole row at once; the errors SAFETY * (the difference to degree ``coarse``, as
    in :func:`coarse_difference` + truncation * scale + rounding).  ``first_upper``: a
    value above the first member's lowest eigenvalue of a positive definite row (that
    pair is then bracketed by Cholesky factors, :func:`~.sem.lowest_inverse`, instead
    of an eigensolve).  ``power``: the eigenvalues follow about this power of ts (the
    extrapolation is in log-log, from the local power after the second member).
    ``start``: the first member is continued from members solved before (:class:`Start`)."""
    X, below = _sweep(members, ts, power=power, first_upper=first_upper, start=start)
    ok = np.isfinite(X).all(axis=1)
    v, sv, vc = (np.full(ts.size, np.nan) for _ in range(3))
    rows = np.nonzero(ok)[0]
    v[ok], sv[ok] = members.quotients(rows, X[ok])
    for k in np.nonzero(ok & ~(v >= below))[0]:  # cannot happen with a factor: recompute
        member = members.member_at(int(k))
        try:
            eig = lowest_polished(member)
        except ConvergenceError:
            ok[k] = False
            continue
        X[k], v[k], sv[k] = eig.vector[member.free], eig.value, eig.scale
    rows = np.nonzero(ok)[0]
    vc[ok], _ = members.quotients(rows, members.coarsened(X[ok], coarse))  # coarse_difference, all at once
    v[~ok] = np.nan
    grading = np.ones(ts.size)
    grading[ok] = members.grading(rows)
    rounding = np.array([em.rounding_quotient(x, members.unknowns, g) for x, g in zip(sv, grading, strict=True)])
    err = np.array([em.estimate(d, r) for d, r in zip(np.abs(vc - v) + truncation * sv, rounding, strict=True)])
    return RowValues(v, err, sv, members.unknowns, X)


ROW_ORDERS = ((10, 16), (16, 24))
"""Degree pairs tried in turn by :func:`family_row_within` (the second for the points
the first leaves above the tolerance)."""


def family_row_within(make: Callable[[Mesh], tuple[Form, np.ndarray]], edges: np.ndarray, t: np.ndarray,
                      rtol: float, truncation: float = 0.0) -> RowValues:
    """:func:`family_row` on the mesh with ``edges``, at the degree pairs of ROW_ORDERS
    in turn for the points whose estimate is above rtol * max(|sigma|, scale); NaN
    where none meets it."""
    t = np.asarray(t, float)
    value, error, scale = (np.full(t.size, np.nan) for _ in range(3))
    todo = np.arange(t.size)
    unknowns = 0
    for coarse, fine in ROW_ORDERS:
        row = family_row(make, Mesh(edges, coarse), coarse, fine, t[todo], truncation)
        unknowns = row.unknowns
        ok = np.isfinite(row.value) & (row.error <= rtol * np.maximum(np.abs(row.value), row.scale))
        value[todo[ok]], error[todo[ok]], scale[todo[ok]] = row.value[ok], row.error[ok], row.scale[ok]
        todo = todo[~ok]
        if todo.size == 0:
            break
    return RowValues(value, error, scale, unknowns)


LOGLOG_MARGINS = (0.05, 1.0)
"""Shifts tried in turn below an eigenvalue extrapolated in log-log from the two
before (:func:`_sweep` with a power), as fractions of its predicted change from the
last: measured on 48 annular / shear-gravity size rows (both walls; mu_s 1e-3..1,
A 1e-2..10; sizes 1e-2..1e6) the extrapolation lay between 0.057 of the change below
the eigenvalue and 0.001 above it."""


@dataclass(frozen=True)
class Start:
    """Where a sweep (:func:`_sweep`) picks up from members solved before it: the last
    vector carried over to the first member's unknowns, the last (up to two)
    parameters and eigenvalues in the sweep's direction, and the size of the
    quotient's terms at the last."""

    vector: np.ndarray
    ts: tuple[float, ...]
    values: tuple[float, ...]
    scale: float


def _sweep(members: Members, ts: np.ndarray, maxit: int = 40, power: float | None = None,
           first_upper: float | None = None, start: Start | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Lowest eigenvectors of the members at monotone ``ts`` (see :func:`members_row`)
    and the shift each was iterated with (extrapolated from the previous two points,
    or with ``power`` from one; -inf after an eigensolve); NaN rows where an
    eigensolve failed."""
    n = ts.size
    est = np.empty(n)
    below = np.full(n, -np.inf)
    X = np.empty((n, members.unknowns))
    geometric = power is not None
    # the trail: the last (up to) two (t, eigenvalue) before member j; the terms' size
    # known at (ref_value, ref_scale), scaled with sigma on decades when geometric
    if start is not None:
        x: np.ndarray | None = start.vector
        tt, ee = list(start.ts), list(start.values)
        ref_value, ref_scale = ee[-1], start.scale
    else:
        x, tt, ee, ref_value, ref_scale = None, [], [], math.nan, None
    for j in range(n):
        here = ref_scale if not (geometric and ee and ref_scale is not None) else ref_scale * ee[-1] / ref_value
        shifts: tuple[float, ...] = ()
        if geometric and ee and all(e > 0 for e in ee):
            k = math.log(ee[-1] / ee[-2]) / math.log(tt[-1] / tt[-2]) if len(ee) >= 2 else power
            pred = ee[-1] * (ts[j] / tt[-1]) ** k
            step = abs(pred - ee[-1])
            shifts = tuple(pred - m * step - 1e-6 * abs(pred) for m in (LOGLOG_MARGINS if len(ee) >= 2 else (1.0,)))
        elif ee:
            shifts = (shift_below(ee[-1], ee[-2] if len(ee) >= 2 else None, here or abs(ee[-1])),)
        got = None
        if x is not None and here is not None:
            for shift in shifts:
                solve = members.factor_at(j, shift) if math.isfinite(shift) else None
                if solve is not None:
                    below[j] = shift
                    got = inverse_iteration(solve, members.mass_at(j), x, shift, SETTLE_ULPS * em.EPS * here, maxit)
                    break
        if got is not None:
            est[j], x = got
        else:  # the first point, or a failed factor: an eigensolve (polished)
            member = members.member_at(j)
            try:
                eig = lowest_inverse(member, first_upper) if j == 0 and first_upper is not None \
                    else lowest_polished(member)
            except ConvergenceError:
                est[j], X[j], below[j] = np.nan, np.nan, np.inf  # a NaN row: left to the caller's fallback
                x, tt, ee = None, [], []
                continue
            est[j], x, below[j] = eig.value, eig.vector[member.free], -np.inf
            if ref_scale is None:
                ref_value, ref_scale = eig.value, eig.scale
        X[j] = x
        tt, ee = [*tt[-1:], float(ts[j])], [*ee[-1:], float(est[j])]
    return X, below


LAW_ORDERS = (20, 28)
"""Degrees of the any-law threshold routes (coarse Newton, fine correction)."""
LAW_STACK_ORDERS = (14, 18)
"""Degrees of the any-law route at many sizes at once (numerics.lawroots, a locus's
nodes): over 216 glass-bead thresholds (annular, shear-gravity, chute; both walls;
A = 0.05, 0.48, 5; sizes 0.5..2e4 A) the estimates are at most 2.3e-12 relative
(median 2.8e-14; LAW_ORDERS: 9.4e-14 and 3.6e-14) and the roots agree with
LAW_ORDERS' within 0.014 of the two estimates; a locus's nodes need 1e-11 at the
default tolerance.  A size whose estimate misses its tolerance is solved again by the
one-size route (LAW_ORDERS).  The factorisations cost about a third as much as at
LAW_ORDERS, which is most of a stacked solve."""
LAW_TOP = 1e-6
"""The any-law routes leave thresholds within this fraction of (mu_max - mu_s) below
mu_max, and walls with no threshold below mu_max, to the generic solver."""
LAW_END = 1e-9
"""The generic solver's threshold bracket and the flows of a law with a pole end this
fraction of (mu_max - mu_s) below mu_max: "no threshold" means none below there."""


@dataclass(frozen=True)
class MarginalRoot:
    """Where the lowest eigenvalue sigma(e) of a family of forms crosses zero (see
    :func:`marginal_root`): the root on the fine degree, its error, the unknowns,
    the coarse eigenpair at the coarse root (to start a solve on another mesh)."""

    value: float
    error: float
    unknowns: int
    coarse: Eigen


MakeAt = Callable[[Mesh, float], tuple[Form, np.ndarray]]
"""(mesh, e) -> (the form whose lowest eigenvalue is sigma(e), d q/d e on the element nodes)."""


def law_row(make: MakeAt, mesh: Mesh, fine: int, ts: np.ndarray, truncation: float = 0.0) -> RowValues:
    """The lowest eigenvalue sigma_j of the form ``make(mesh, t_j)[0]`` for every t_j, at degree
    ``fine`` on the mesh (error as :func:`family_row`, the difference to the mesh's own degree
    by :func:`coarse_difference`), for forms that are not affine in t (a law not affine in
    mu).  Along ascending t each eigenpair is continued from the previous one: inverse
    iteration from its vector with a shift below the extrapolated eigenvalue (a Cholesky
    factor exists only below the lowest eigenvalue, so one that exists proves convergence
    to the lowest pair), until the Wielandt estimate settles to LOOSE, then polished
    (:func:`~.sem.polished`: the single degree's estimate does not see an eigensolve's
    own error, so the pair is made as accurate as the matrix allows); Cholesky
    bracketing where a factor fails.  NaN where a point fails."""
    t = np.asarray(ts, float)
    order = np.argsort(t)
    value, error, scales = (np.full(t.size, np.nan) for _ in range(3))
    fine_mesh = mesh.with_order(fine)
    prev: Eigen | None = None
    trail: list[float] = []
    unknowns = 0
    grading = mesh.grading()
    for j in order.tolist():
        ff = make(fine_mesh, float(t[j]))[0]
        eig = None
        if prev is not None:
            below = shift_below(trail[-1], trail[0] if len(trail) > 1 else None, prev.scale)
            eig = lowest_continued(ff, below, prev.vector[ff.free], scale=prev.scale, loose=True)
            eig = polished(ff, eig) if eig is not None else None
        if eig is None:
            try:
                eig = lowest_bracketed(ff)  # certified and polished
            except ConvergenceError:
                prev, trail = None, []
                continue
        prev = eig
        trail = [*trail[-1:], eig.value]
        unknowns = eig.unknowns
        value[j], scales[j] = eig.value, eig.scale
        diff = coarse_difference(ff, eig.vector, eig.value, mesh.order)
        error[j] = em.estimate(diff + truncation * eig.scale, em.rounding_quotient(eig.scale, eig.unknowns, grading))
    return RowValues(value, error, scales, unknowns)


START_NEAR_ZERO = 0.1
"""How close to 0, as a fraction of the quotient's terms, sigma is at a Newton start
extrapolated from the roots of neighbouring sizes (base.continued): the first
eigenpair is then tried by inverse iteration from that far below 0."""


def _sigma_at(make: MakeAt, mesh: Mesh, e: float, near: Eigen | None, root: Eigen | None,
              near_zero: float | None = None):
    """sigma(e), its slope d sigma/d e = int (dq/de) g^2 / int r g^2 (Hellmann-Feynman),
    and the form: continued from ``near`` (this mesh, a nearby e), shifted just below 0
    when e is a root found on another mesh (``root``), else Cholesky-bracketed
    (:func:`~.sem.lowest_bracketed`, tried first from ``near_zero`` below 0 if given)."""
    frm, dq = make(mesh, e)
    eig = None
    if near is not None:
        # far from the root a Newton step needs sigma only to ~1e-3 sigma_prev^2 / scale
        # (its own error is ~sigma_prev^2): settle to that, to eps as the root nears
        loose = 1e-3 * near.value ** 2 / (SETTLE_ULPS * em.EPS * near.scale)
        eig = lowest_continued(frm, -max(2.0 * abs(near.value), 1e-3 * near.scale), near.vector[frm.free],
                               scale=max(near.scale, loose))
    elif root is not None:
        eig = lowest_near(frm, 0.0, delta=max(1e-4 * root.scale, 4.0 * abs(root.value)))
    if eig is None:
        eig = lowest_bracketed(frm, near_zero=near_zero)
    g2 = eig.vector[frm.idx] ** 2
    slope = float((frm.wq * dq * g2).sum() / (frm.wq * frm.r * g2).sum())
    return eig, slope, frm


COARSE_SETTLED = 1e-8
""":func:`coarse_root` returns the Newton update without evaluating it once a step is
below this fraction of the root and below the square root of it times the step
before (quadratic convergence: the next step would be ~1e-16 of the root)."""


class Variable(Protocol):
    """What Newton's method steps in: t = source_excess(e), increasing, with its
    derivative and inverse (a law's source at the wall: sigma is close to linear in
    it, where it is far from linear in e near a pole of the law)."""

    def source_excess(self, e, gap=None): ...

    def dsource_excess(self, e, gap=None): ...

    def excess_for_source(self, E): ...


def newton_update(var: Variable | None, e, step):
    """The Newton update of e for the step ``step`` in e, taken in ``var`` (t + step
    dt/de, mapped back) where one is given: the same to first order, and it stays
    below a pole of the law."""
    if var is None:
        return e + step
    t = var.source_excess(e) + step * var.dsource_excess(e)
    return np.where(t > 0, var.excess_for_source(np.maximum(t, 0.0)), e + step)  # t <= 0: the bracket's


def coarse_root(make: MakeAt, mesh: Mesh, e: float, top: float, top_margin: float,
                root: Eigen | None = None, continued: bool = False, var: Variable | None = None
                ) -> tuple[float, Eigen]:
    """Newton's method for sigma(e) = 0 on ``mesh`` (sigma decreasing in e), kept in
    its bracket [0, top), stepping in ``var`` (:func:`newton_update`); ConvergenceError
    when it heads within ``top_margin`` of ``top`` (no root there, or one this mesh
    cannot resolve) or does not settle.  Returns (root, the eigenpair at it or at the
    last iterate, within COARSE_SETTLED of it).  ``continued``: e was extrapolated
    from the roots of neighbouring sizes (so sigma(e) is near 0, START_NEAR_ZERO)."""
    lo, hi = 0.0, top
    near = None
    last = math.inf
    for _ in range(60):
        eig, slope, _ = _sigma_at(make, mesh, e, near, root, START_NEAR_ZERO if continued and near is None else None)
        if eig.value > 0:
            lo = e
        else:
            hi = e
        if not slope < 0:
            raise ConvergenceError("the growth rate does not rise with mu_wall here")
        step = -eig.value / slope
        near = eig
        if abs(step) <= 4 * em.EPS * e:
            return e, eig
        new = float(newton_update(var, e, step))
        if abs(step) <= COARSE_SETTLED * e and abs(step) <= COARSE_SETTLED ** 0.5 * last and lo < new < hi:
            return new, eig  # converging quadratically: the step after this one is ~1e-16 e
        last = abs(step)
        if not lo < new < hi:
            new = 0.5 * (lo + hi) if math.isfinite(hi) else 2.0 * e
        if math.isfinite(top) and new > (1.0 - top_margin) * top:
            raise ConvergenceError(f"the threshold is within {top_margin:g} (mu_max - mu_s) of mu_max (or there is "
                                   "none below it)")
        e = new
    raise ConvergenceError("Newton's method on the growth rate did not settle")


MARGINAL_FREE = 1e-13
""":func:`marginal_root` applies its fine Newton update unevaluated; its error is taken
as errormodel.NEWTON_MODEL_SAFETY times the quadratic model step^2 / min(e, mu_max -
mu_s - e) (sigma's slope varies on the scale of the excess, and of the gap to a law's
pole: S''/S' = 2/gap for the Jop law).  Where that is above MARGINAL_FREE of the root
(the coarse root is off by more than ~3e-8), the update is evaluated and stepped
again."""


def marginal_root(make: MakeAt, mesh: Mesh, fine: int, e_c: float, near: Eigen, top: float, truncation: float = 0.0
                  ) -> MarginalRoot:
    """From the coarse root ``e_c`` (eigenpair ``near``) on ``mesh``: a Newton step on
    degree ``fine``, evaluated and repeated (up to three more) while its remainder is
    not negligible (MARGINAL_FREE);
    error SAFETY * (|fine - coarse root| + the remainder of the unevaluated step +
    truncation (relative to the terms' size) + rounding, over the slope).  The coarse
    degree is a second solve (its own quadrature too), so the difference sees both the
    space's and the quadrature's error.  ConvergenceError when the fine mode is not
    resolved (Legendre tails above 1e-8)."""
    m = mesh.with_order(fine)
    at = e_c
    f, s, frm = _sigma_at(make, m, at, None, near)
    e_f = at - f.value / s
    for _ in range(3):
        step = e_f - at
        remainder = em.NEWTON_MODEL_SAFETY * step * step / min(e_f, top - e_f)
        if remainder <= MARGINAL_FREE * e_f:
            break
        at = e_f
        f, s, frm = _sigma_at(make, m, at, f, None)
        e_f = at - f.value / s
    else:
        raise ConvergenceError("Newton's method on the fine degree did not settle")
    if np.max(frm.tails(f.vector)) > 1e-8:
        raise ConvergenceError("the marginal mode is not resolved on the mesh")
    trunc = abs(e_f - e_c) + remainder + truncation * f.scale / abs(s)
    err = em.estimate(trunc, em.rounding_quotient(f.scale, f.unknowns, mesh.grading()) / abs(s))
    return MarginalRoot(e_f, err, f.unknowns, near)
