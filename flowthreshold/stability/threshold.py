"""Thresholds along a parameter p of a family of fields mu(x; p): where the
growth rate lambda(p) crosses zero.

* ``pencil``: mu = f0 + p f1 with f1 >= 0 and a law affine in mu.  lambda = 0 is
  then the symmetric-definite pencil
  -A^2 lap g - (f0 - mu_s) g = p f1 g, solved for p directly on a mesh designed
  for the mode at lambda = 0 (redesigned at the p found until it settles).
* ``scan``: any family.  lambda is sampled across the bracket, every sign change
  is refined by Newton's method safeguarded by its bracket, with the slope
  d lambda/d p from Hellmann-Feynman (int S'(mu) dmu/dp g^2 / int g^2);
  a sampled interval whose Hermite interpolant (values and slopes) rises above
  zero between two negative ends is sampled again, so a narrow positive
  excursion is not missed.  All roots are reported; the threshold is the first.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from .. import checks
from ..errors import ConvergenceError, InputError, NoThresholdError, UnresolvedError
from ..materials import DISKS, Material
from ..numerics import errormodel as em
from ..numerics import roots
from ..numerics.sem import ground, lowest
from . import mesh as meshing
from .problem import BC, StabilityProblem
from .solver import CHECK, ORDER, derivative, form, solve

SCAN_SAMPLES = 17
HERMITE_DEPTH = 5


@dataclass(frozen=True)
class Family:
    """mu(x; p), a one-parameter family of fields on one domain, with the other
    StabilityProblem arguments.  ``excess(x, p)`` gives mu - mu_s without
    cancellation (optional); ``affine`` = (e0, f1) declares mu - mu_s = e0 + p f1;
    ``derivative`` gives dmu/dp(x, p) (else a central difference)."""

    field: Callable[[np.ndarray, float], np.ndarray]
    domain: tuple[float, float]
    name: str = "p"
    material: Material = DISKS
    geometry: str = "cartesian"
    bc_left: BC | str = "neumann"
    bc_right: BC | str | None = None
    breakpoints: tuple[float, ...] = ()
    singular_point: float | None = None
    affine: tuple[Callable[[np.ndarray], np.ndarray], Callable[[np.ndarray], np.ndarray]] | None = None
    derivative: Callable[[np.ndarray, float], np.ndarray] | None = None
    excess: Callable[[np.ndarray, float], np.ndarray] | None = None
    origin: float = 0.0
    gap: Callable[[np.ndarray, float], np.ndarray] | None = None
    """mu_max - mu(x; p) without cancellation (see StabilityProblem.gap), optional."""

    def problem(self, p: float) -> StabilityProblem:
        ex = None if self.excess is None else (lambda x: self.excess(x, p))  # type: ignore[misc]
        gap = None if self.gap is None else (lambda x: self.gap(x, p))  # type: ignore[misc]
        return StabilityProblem(lambda x: self.field(x, p), self.domain, self.material, self.geometry, self.bc_left,
                                self.bc_right, self.breakpoints, self.singular_point, ex, self.origin, gap)

    def dmu(self, p: float) -> Callable[[np.ndarray], np.ndarray]:
        if self.derivative is not None:
            return lambda x: self.derivative(x, p)  # type: ignore[misc]
        if self.affine is not None:
            return self.affine[1]
        h = 1e-6 * max(abs(p), 1e-3)
        return lambda x: (np.asarray(self.field(x, p + h), float) - np.asarray(self.field(x, p - h), float)) / (2 * h)


@dataclass(frozen=True)
class ParameterThreshold:
    """Where the growth rate crosses zero along a parameter (immutable).

    ``threshold`` is the parameter value there (the first root in the bracket),
    ``error_estimate`` its absolute error; ``roots`` every root found (ascending);
    ``slope`` d lambda/d p at the threshold; ``method`` is ``pencil`` or ``scan``;
    ``x``/``eigenfunction`` the marginal mode (max |g| = 1); ``resolution`` the
    unknowns of the last solve; ``domain_used`` the meshed domain."""

    parameter: str
    threshold: float
    error_estimate: float
    roots: tuple[float, ...]
    slope: float
    method: str
    resolution: int
    x: np.ndarray = field(repr=False)
    eigenfunction: np.ndarray = field(repr=False)
    domain_used: tuple[float, float]
    converged: bool
    message: str

    def to_dict(self) -> dict:
        return {"parameter": self.parameter, "threshold": self.threshold, "error_estimate": self.error_estimate,
                "roots": list(self.roots), "slope": self.slope, "method": self.method, "resolution": self.resolution,
                "domain_used": list(self.domain_used), "converged": self.converged, "message": self.message}


def detect_affine(family: Family, x: np.ndarray):
    """(f0, f1) when p -> mu(x; p) is affine on the samples ``x`` (checked at p = 0..3), else None."""
    try:
        with np.errstate(all="ignore"):
            f = [np.asarray(family.field(x, p), float) * np.ones_like(x) for p in (0.0, 1.0, 2.0, 3.0)]
    except (ArithmeticError, ValueError):
        return None
    if not all(np.all(np.isfinite(v)) for v in f):
        return None
    scale = max(float(np.max(np.abs(v))) for v in f) or 1.0
    d1, d2, d3 = f[1] - f[0], f[2] - f[1], f[3] - f[2]
    if np.max(np.abs(d2 - d1)) > 1e-12 * scale or np.max(np.abs(d3 - d1)) > 1e-12 * scale:
        return None
    fld, mu_s = family.field, family.material.mu_s
    return (lambda y: (np.asarray(fld(y, 0.0), float) - mu_s) * np.ones_like(np.asarray(y, float)),
            lambda y: (np.asarray(fld(y, 1.0), float) - np.asarray(fld(y, 0.0), float)) * np.ones_like(np.asarray(y, float)))


def parameter_threshold(family: Family, bracket: tuple[float, float] | None = None, rtol: float = 1e-10,
                        guess: float | None = None) -> ParameterThreshold:
    """The threshold in the family's parameter.

    Without a bracket the family must be affine in p with dmu/dp >= 0 and the
    law affine (the pencil route); with a bracket lo:hi lambda is scanned there
    (any family).

    >>> import numpy as np
    >>> fam = Family(lambda x, mu_w: mu_w + 0 * x, (0.0, 10.0), "mu_w", bc_right="dirichlet")
    >>> r = parameter_threshold(fam)
    >>> round(r.threshold, 12) == round(0.272 + 0.81 * (np.pi / 20) ** 2, 12)
    True
    """
    rtol = checks.rtol(rtol)
    if bracket is None:
        base = family.problem(0.0 if guess is None else guess)
        aff = family.affine or detect_affine(family, meshing.probe(base).x)
        if aff is None or not family.material.law.affine:
            why = "the law is not affine in mu" if aff is not None else f"mu is not affine in {family.name}"
            raise InputError(f"{why}: give a bracket lo:hi for {family.name} (root finding)")
        return pencil_threshold(Family(**{**family.__dict__, "affine": aff}), rtol, guess)
    lo, hi = (checks.number("bracket end", v) for v in bracket)
    if not lo < hi:
        raise InputError(f"bracket {checks.fmt(lo)}:{checks.fmt(hi)} is empty; allowed: lo < hi")
    return scan_threshold(family, (lo, hi), rtol)


def pencil_threshold(family: Family, rtol: float = 1e-10, guess: float | None = None) -> ParameterThreshold:
    """The pencil route (module docstring).  ``guess`` is where the mesh is first
    designed (>= the threshold is best)."""
    e0, f1 = family.affine  # type: ignore[misc]
    probe0 = meshing.probe(family.problem(0.0))
    w1 = np.asarray(f1(probe0.x), float) * np.ones_like(probe0.x)
    w0 = np.asarray(e0(probe0.x), float) * np.ones_like(probe0.x)
    if np.any(w1 < -1e-14 * np.max(np.abs(w1))) or not np.any(w1 > 0):
        raise InputError(f"d mu/d {family.name} must be >= 0 and not zero on the domain for the pencil route; "
                         "give a bracket lo:hi to root-find instead")
    pos = w1 > 0
    with np.errstate(over="ignore"):  # d mu/d p underflowing far out (mu_w exp(-x)): S < 0 there at any p, inf
        p_min = float(np.min(-w0[pos] / w1[pos]))  # below it S < 0 everywhere: no flow
    base = max(p_min, 0.0)
    p_g = guess if guess is not None else base + max(1e-2 * abs(p_min), 1e-3)
    tau_g = max(math.sqrt(0.01 * rtol), 1e-8)
    last = None
    for _ in range(10):
        prob, pr, d = _design_near(family, p_g, base, rtol)
        m = d.mesh
        for _split in range(12):
            frm = _pencil_form(family, prob, m)
            eig = _pencil_solve(family, frm)
            bad = np.nonzero(frm.tails(eig.vector) > tau_g)[0]
            if bad.size == 0 or m.elements + bad.size > meshing.MAX_ELEMENTS:
                break
            m = m.split(bad)
        p1 = eig.value
        if p1 <= 0:
            _no_threshold_at_zero(family)
        settled = abs(p1 - p_g) <= 0.02 * abs(p1) or (last is not None and abs(p1 - last) <= 1e-3 * abs(p1))
        last = p1
        if settled:
            break
        p_g = p1
    fine_form = _pencil_form(family, prob, m.with_order(ORDER + CHECK))
    fine = _pencil_solve(family, fine_form)
    diff = abs(fine.value - eig.value)
    cut_bound = math.exp(-2.0 * d.cut_decay) * fine.scale if d.cut is not None else 0.0
    err = em.estimate(diff + cut_bound, em.rounding_quotient(fine.scale, fine.unknowns, d.over_resolution(m)))
    value = fine.value
    if fine.gap > err and not ground(fine_form, fine, err):
        raise ConvergenceError("the marginal mode has an interior zero (not the ground state)")
    x = m.with_order(ORDER + CHECK).nodes()
    g = fine.vector.copy()
    for arr in (x, g):
        arr.setflags(write=False)
    ok = err <= max(rtol * abs(value), 64 * em.EPS * abs(value))
    if not ok:
        raise ConvergenceError(f"threshold in {family.name} did not reach rtol={rtol:.1e} (estimated relative error "
                               f"{err / abs(value):.1e} with {m.elements} elements)", err / abs(value))
    dom = (family.domain[0], d.cut if d.cut is not None else family.domain[1])
    msg = f"pencil converged: {m.elements} elements of degree {ORDER + CHECK}, {fine.unknowns} unknowns"
    if d.cut is not None:
        msg += f"; infinite end meshed to x = {d.cut:.6g} (decay exp(-{d.cut_decay:.0f}))"
    slope = _slope_at(family, value, m.with_order(ORDER + CHECK), g)
    return ParameterThreshold(family.name, value, err, (value,), slope, "pencil", fine.unknowns, x, g, dom, True, msg)


def _design_near(family: Family, p_g: float, base: float, rtol: float):
    """The mesh for the marginal mode at parameter ``p_g``; a trial value far above
    the threshold can make the core (S >= 0) too wide to mesh (a huge domain):
    then the trial moves towards ``base``, where S first touches 0."""
    for _ in range(40):
        prob = family.problem(p_g)
        pr = meshing.probe(prob)
        try:
            return prob, pr, meshing.design(prob, pr, 0.0, ORDER, max(1e-2 * rtol, 64 * em.EPS))
        except InputError:
            if p_g - base <= 1e-12 * max(abs(base), 1e-300):
                raise
            p_g = base + 0.1 * (p_g - base)
    raise ConvergenceError("could not mesh the marginal mode near the threshold")


def _pencil_form(family: Family, prob: StabilityProblem, m):
    e0, f1 = family.affine  # type: ignore[misc]
    x = m.field_nodes()
    rho = prob.weight(m.element_nodes())
    q = -rho * np.asarray(e0(x), float) * np.ones_like(x)  # the law is affine: S = e0 + p f1
    r = rho * np.asarray(f1(x), float) * np.ones_like(x)
    return form(prob, m, q=q, r=r)


def _pencil_solve(family: Family, frm):
    try:
        return lowest(frm, k=2)
    except ConvergenceError:
        _no_threshold_at_zero(family)
        raise


def _no_threshold_at_zero(family: Family) -> None:
    """Raise NoThresholdError if the family flows at p = 0 already (lambda(0) >= 0)."""
    r = solve(family.problem(0.0), rtol=1e-8)[0]
    if r.growth_rate >= 0:
        raise NoThresholdError(f"the growth rate at {family.name}=0 is {r.growth_rate:.3g} >= 0: the field flows "
                               f"already; no positive threshold in {family.name}", "flows", r.growth_rate, 0.0)


def _slope_at(family: Family, p: float, m, g) -> float:
    prob = family.problem(p)
    return derivative(prob, form(prob, m), g, family.dmu(p))


def _lam(family: Family, p: float, rtol: float, atol: float | None = None):
    """(lambda, its error, d lambda/dp, the EigenResult) at p."""
    prob = family.problem(p)
    r, frm = solve(prob, rtol=rtol, atol=atol)
    if frm is None:  # the continuum edge of an infinite domain: lambda does not depend on the bound state
        return r.growth_rate, r.error_estimate, 0.0, r
    return r.growth_rate, r.error_estimate, derivative(prob, frm, r.eigenfunction, family.dmu(p)), r


def scan_threshold(family: Family, bracket: tuple[float, float], rtol: float = 1e-10,
                   samples: int = SCAN_SAMPLES) -> ParameterThreshold:
    """The scan route (module docstring)."""
    lo, hi = bracket
    logscale = lo > 0 and hi / lo > 50
    ps = list(np.geomspace(lo, hi, samples) if logscale else np.linspace(lo, hi, samples))
    vals: dict[float, tuple[float, float, float]] = {}

    def at(p):
        if p not in vals:
            lam, err, slope, _ = _lam(family, p, min(1e-6, 100 * rtol))
            vals[p] = (lam, err, slope)
        return vals[p]

    for p in ps:
        at(p)
    # look between negative samples for a positive excursion (cubic Hermite in p)
    for _ in range(HERMITE_DEPTH):
        pts = sorted(vals)
        extra = []
        for p0, p1 in zip(pts[:-1], pts[1:], strict=True):
            (l0, _, s0), (l1, _, s1) = vals[p0], vals[p1]
            if l0 < 0 and l1 < 0 and _hermite_max(p0, p1, l0, l1, s0, s1) > 0.25 * max(l0, l1):
                extra.append(0.5 * (p0 + p1))
        if not extra:
            break
        for p in extra:
            at(p)
    pts = sorted(vals)
    lams = np.array([vals[p][0] for p in pts])
    changes = roots.sign_changes(lams)
    if changes.size == 0:
        sign = "negative (no flow)" if lams[0] < 0 else "positive (flows)"
        where = pts[int(np.argmax(lams))] if lams[0] < 0 else pts[int(np.argmin(lams))]
        raise NoThresholdError(
            f"the growth rate is {sign} at every one of {len(pts)} points of {family.name} in "
            f"[{checks.fmt(lo)}, {checks.fmt(hi)}] (largest {lams.max():.4g} at {family.name}={where:.6g}): "
            "no threshold there",
            "never" if lams[0] < 0 else "flows", float(lams.max() if lams[0] < 0 else lams.min()), float(where))
    found = []
    for k in changes:
        found.append(_refine(family, pts[k], pts[k + 1], vals[pts[k]][0], vals[pts[k + 1]][0], rtol))
    first = found[0]
    value, err, slope, res = first
    msg = (f"scan over {len(pts)} points, {len(found)} root(s) in [{checks.fmt(lo)}, {checks.fmt(hi)}]; "
           f"the threshold is the first; {res.message}")
    return ParameterThreshold(family.name, value, err, tuple(f[0] for f in found), slope, "scan", res.resolution,
                              res.x, res.eigenfunction, res.domain_used, True, msg)


def _hermite_max(p0, p1, l0, l1, s0, s1) -> float:
    t = np.linspace(0.0, 1.0, 33)
    h = p1 - p0
    h00, h10, h01, h11 = 2 * t**3 - 3 * t**2 + 1, t**3 - 2 * t**2 + t, -2 * t**3 + 3 * t**2, t**3 - t**2
    return float(np.max(h00 * l0 + h10 * h * s0 + h01 * l1 + h11 * h * s1))


def _refine(family: Family, lo: float, hi: float, flo: float, fhi: float, rtol: float):
    """A root of lambda(p) in [lo, hi]: bracketed Newton on coarse growth rates,
    then Newton steps on growth rates at the accuracy the root needs
    (|lambda| error <= 0.1 rtol |p| |d lambda/dp|) until the step is below
    0.01 rtol |p|.  Returns (root, error, slope, result)."""
    scale = max(abs(lo), abs(hi))
    coarse = min(1e-6, 100 * rtol)

    def f(p):
        lam, _, slope, _ = _lam(family, p, coarse)
        return lam, slope

    x0 = lo + (hi - lo) * flo / (flo - fhi)
    p, _, _ = roots.newton_bracketed(f, lo, hi, flo, fhi, x0, xtol=max(0.01 * rtol, 1e-7) * scale)
    lam, err, slope, res = _lam(family, p, rtol)
    step = math.inf
    for _ in range(6):
        if slope == 0 or not math.isfinite(slope):
            raise ConvergenceError(f"the growth rate is flat in {family.name} at {p:.6g}: the threshold is ill-defined")
        lam, err, slope, res = _lam(family, p, rtol, atol=max(0.1 * rtol * abs(p) * abs(slope), 1e-300))
        p_new = min(max(p - lam / slope, lo), hi)
        step = abs(p_new - p)
        if step <= 0.01 * rtol * abs(p):
            break
        p = p_new
    p_star = p_new
    # lambda's error through the slope, the last Newton correction (it bounds what the
    # linearisation leaves), and the rounding of p itself
    error = err / abs(slope) + em.estimate(step, em.rounding_formula(p_star))
    if not error <= max(rtol * abs(p_star), 64 * em.EPS * abs(p_star)):
        raise ConvergenceError(f"the threshold in {family.name} did not reach rtol={rtol:.1e} (estimated relative "
                               f"error {error / abs(p_star):.1e})", error / abs(p_star))
    return float(p_star), float(error), float(slope), res


PROBE_RTOL = 1e-3
""":func:`monotone_threshold` evaluates the growth rate at the far end of its bracket to
this tolerance (a sign: measured on the glass-bead annulus at R = 0.3 d, 0.4 s against
7.6 s and no convergence at 1e-6)."""


def monotone_threshold(family: Family, bracket: tuple[float, float], start: float,
                       rtol: float = 1e-10, resolvable: float | None = None) -> ParameterThreshold:
    """The threshold of a family whose growth rate increases with p, from a
    start: steps out from ``start`` (Newton steps, at least doubling the
    distance) until lambda changes sign, then Newton in the bracket.  Raises
    NoThresholdError when lambda keeps its sign up to an end of ``bracket``;
    UnresolvedError when it is negative at ``resolvable`` but not shown so at the
    upper end (the growth rate above ``resolvable`` is too stiff to resolve: a law's
    pole, where the steps towards the end measured seconds each and then failed)."""
    lo, hi = bracket
    coarse = min(1e-6, 100 * rtol)

    def lam_at(q):
        try:
            return _lam(family, q, coarse)
        except InputError as exc:  # the field near an end of the bracket is beyond the mesh's reach
            raise ConvergenceError(f"the growth rate at {family.name}={q:.6g} could not be resolved ({exc})") from None

    def probe(q: float) -> tuple[float, float]:  # lambda and its error to PROBE_RTOL (NaN if unresolved)
        try:
            lam, err, _, _ = _lam(family, q, PROBE_RTOL)
        except (ConvergenceError, InputError):
            return math.nan, math.nan
        return lam, err

    def never(lam_hi: float) -> NoThresholdError:  # the growth rate is negative at hi
        return NoThresholdError(f"the growth rate stays negative up to {family.name}={hi:.6g} "
                                f"(lambda = {lam_hi:.4g} there): no threshold in the law's range", "never", lam_hi, hi)

    p = min(max(start, lo + 1e-3 * (hi - lo)), hi)
    lam, _, slope, _ = lam_at(p)
    a, fa, b, fb = None, None, None, None
    if lam < 0:
        a, fa = p, lam
        # the far end first, for its sign only (PROBE_RTOL: a field stiff near hi, a Jop
        # source near mu_2, costs seconds at 1e-6): negative there, lambda is negative
        # on the whole bracket (it increases)
        lq, lerr = probe(hi)
        if lq + lerr < 0:
            raise never(lq)
        if resolvable is not None and p < resolvable < hi:
            lr, lrerr = probe(resolvable)
            if lr + lrerr < 0:
                raise UnresolvedError(f"the growth rate is still negative at {family.name}={resolvable:.10g} "
                                      f"(lambda = {lr:.4g}): the threshold, if any, lies above it, where the growth "
                                      "rate cannot be resolved", resolvable)
        # up towards hi, the remaining distance shrinking tenfold a step (the field may be stiff
        # near hi: a Jop source near mu_2), until the growth rate turns positive or hi is reached
        q = p
        for _ in range(40):
            d = hi - q  # a Newton step, but at least half and at most 90 % of what is left
            q = q + min(max(2.0 * abs(fa / slope) if slope > 0 else d, 0.5 * d), 0.9 * d)
            if hi - q <= 1e-9 * (hi - lo):
                q = hi
            lq, _, sq, _ = lam_at(q)
            if lq >= 0:
                b, fb = q, lq
                break
            a, fa, slope = q, lq, sq
            if q >= hi:
                raise never(lq)
    else:
        b, fb = p, lam
    step = abs(lam / slope) if slope > 0 else 0.1 * (hi - lo)
    for _ in range(60):
        if a is not None and b is not None:
            break
        assert b is not None  # flows at the start: go down
        q = max(b - max(2.0 * step, 0.05 * (b - lo)), lo)
        lq, _, sq, _ = lam_at(q)
        if lq < 0:
            a, fa = q, lq
        elif q <= lo:
            raise NoThresholdError(f"the growth rate is already >= 0 at {family.name}={q:.6g}: no threshold",
                                   "flows", lq, q)
        else:
            b, fb = q, lq
            step = max(2.0 * step, abs(lq / sq) if sq > 0 else step)
    if a is None or b is None or fa is None or fb is None:
        raise ConvergenceError(f"could not bracket the threshold in {family.name}")
    value, err, slope, res = _refine(family, a, b, fa, fb, rtol)
    msg = f"Newton on the growth rate from {start:.6g}; {res.message}"
    return ParameterThreshold(family.name, value, err, (value,), slope, "newton", res.resolution, res.x,
                              res.eigenfunction, res.domain_used, True, msg)
