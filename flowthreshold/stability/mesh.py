"""Where the elements go: a mesh designed from the field itself.

The ground state of A^2 lap g + S g = lambda g lives where S >= lambda (the
*core*; or at a Robin end that pumps) and decays outside it like
exp(-D(x)), D(x) = int sqrt(lambda - S)/A dx from the core (WKB).  The mesh:

1. samples S on a dense probe of the whole domain (an infinite end out to
   1e13 length scales), refined where S jumps between samples, so narrow
   features anywhere are seen (a feature narrower than the probe spacing, about
   span/10^4 on a finite domain, is not: give it as a breakpoint);
2. sizes the elements by the local length of the mode,
   l(x) = A / sqrt(|S - lambda| + (A/L)^2) (its oscillation or decay length),
   ELEMENT_LENGTHS of them per element where D <= LIVE_DECAY, unrestricted
   beyond (the mode is below exp(-LIVE_DECAY) there), with sizes growing at most
   GROWTH per unit length (so a turning point, where l is large, gets the
   sizes of its neighbours; the eigenfunction's Legendre tails refine the rest);
3. puts element boundaries at the breakpoints (kinks) and bisects every
   element in which the degree-N interpolant of S misses S, weighted by the
   mode's size there, until it is resolved or reaches H_MIN of the mode's local
   length (elements far smaller than the mode's own scale cost accuracy in the
   factorisations; errormodel.rounding_quotient);
4. on an infinite end, cuts the domain (Dirichlet) where D reaches
   CUT_DECAY beyond the last point of the core: the field's own samples out to
   the probe's end show S < lambda beyond, so the mode there is below
   exp(-CUT_DECAY) ~ 4e-18 of its peak and the eigenvalue moves by ~exp(-80).

The whole user domain is always meshed: a finite domain is never cut.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..numerics.errormodel import EPS
from ..numerics.sem import Mesh, _legendre, rule
from .problem import StabilityProblem

LIVE_DECAY = 40.0
CUT_DECAY = 40.0
ELEMENT_LENGTHS = 4.0
GROWTH = 0.5
H_MIN = 1e-7
MAX_ELEMENTS = 4000
PROBE_POINTS = 8193
PROBE_INFINITE = 40000
PROBE_DECADES = (-8.0, 13.0)
PROBE_REFINE_JUMP = 0.05
PROBE_MAX = 400_000


@dataclass(frozen=True)
class Probe:
    """Samples of the field: ascending ``x``, ``S`` there, and the span used for
    scales (finite length, or the length scale of an infinite end)."""

    x: np.ndarray
    S: np.ndarray
    span: float


def probe(problem: StabilityProblem) -> Probe:
    """Sample S densely over the whole domain (see the module docstring)."""
    a, b = problem.domain
    A = problem.material.A
    parts = []
    if problem.infinite:
        x0 = problem.singular
        s = max(abs(a - x0) if x0 is not None else 0.0, abs(a), A, 1.0)
        parts.append(a + s * np.concatenate([[0.0], np.geomspace(10 ** PROBE_DECADES[0], 10 ** PROBE_DECADES[1],
                                                                 PROBE_INFINITE)]))
        parts.append(a + s * np.linspace(0.0, 200.0, 4001))
        span = s
    else:
        L = b - a
        span = L
        g = np.geomspace(1e-9, 0.05, 240)
        parts += [np.linspace(a, b, PROBE_POINTS), a + L * g, b - L * g]
        for c in problem.breakpoints:
            parts += [c - L * g[:120], c + L * g[:120]]
    x0 = problem.singular
    if x0 is not None and math.isfinite(b):
        d = a - x0
        if d > 0:
            parts.append(a + d * np.geomspace(1e-6, min(1e3, (b - a) / d), 400))
    x = np.unique(np.concatenate(parts))
    x = x[(x >= a) & (x <= b)]
    S = problem.source(x)
    for _ in range(8):  # refine where S jumps between neighbouring samples
        rng = float(np.max(S) - np.min(S))
        if rng == 0:
            break
        jump = np.nonzero(np.abs(np.diff(S)) > PROBE_REFINE_JUMP * rng)[0]
        if jump.size == 0 or x.size + 9 * jump.size > PROBE_MAX:
            break
        t = np.linspace(0.0, 1.0, 11)[1:-1]
        new = (x[jump, None] + (x[jump + 1] - x[jump])[:, None] * t[None, :]).ravel()
        x = np.concatenate([x, new])
        S = np.concatenate([S, problem.source(new)])
        order = np.argsort(x, kind="stable")
        x, S = x[order], S[order]
        keep = np.concatenate([[True], np.diff(x) > 0])
        x, S = x[keep], S[keep]
    return Probe(x, S, span)


@dataclass(frozen=True)
class Design:
    """A mesh and what it rests on: ``cut`` (the end of the meshed domain on an
    infinite end, else None), ``cut_decay`` (D there), ``core`` (where
    S >= lambda_ref), ``live`` (where D <= LIVE_DECAY), and the mode's local
    length l(x) on the probe (``ell_x``, ``ell``)."""

    mesh: Mesh
    cut: float | None
    cut_decay: float
    core: tuple[float, float]
    live: tuple[float, float]
    ell_x: np.ndarray
    ell: np.ndarray

    def over_resolution(self, mesh: Mesh | None = None) -> float:
        """The largest ratio of the mode's local length to an element's width
        (what the rounding floor grows with; errormodel.rounding_quotient)."""
        m = mesh or self.mesh
        centres = m.edges[:-1] + m.half
        return float(np.max(np.interp(centres, self.ell_x, self.ell) / (2.0 * m.half)))


def pumping(problem: StabilityProblem) -> tuple[float, float]:
    """Robin coefficients that pump (g' = k g with k < 0 at the left end, k > 0 at the right), else 0."""
    left = -problem.left.k if problem.left.kind == "robin" and problem.left.k < 0 else 0.0
    right = problem.right.k if problem.right.kind == "robin" and problem.right.k > 0 else 0.0
    return left, right


def upper_bound(problem: StabilityProblem, pr: Probe) -> float:
    """max S plus the surface-state shift A^2 k^2 of a pumping Robin end: the
    growth rate lies below (the design starts from it)."""
    kl, kr = pumping(problem)
    A2 = problem.material.A ** 2
    return float(np.max(pr.S)) + A2 * max(kl, kr) ** 2


def decay_distance(pr: Probe, lam: float, A: float, core: np.ndarray) -> np.ndarray:
    """D(x): the WKB decay exponent from the nearest core sample (0 inside the core)."""
    q = np.sqrt(np.maximum(lam - pr.S, 0.0)) / A
    phi = np.concatenate([[0.0], np.cumsum(0.5 * (q[1:] + q[:-1]) * np.diff(pr.x))])
    idx = np.arange(pr.x.size)
    left = np.maximum.accumulate(np.where(core, idx, -1))
    right = np.minimum.accumulate(np.where(core, idx, pr.x.size)[::-1])[::-1]
    dl = np.where(left >= 0, phi - phi[np.maximum(left, 0)], np.inf)
    dr = np.where(right < pr.x.size, phi[np.minimum(right, pr.x.size - 1)] - phi, np.inf)
    return np.minimum(dl, dr)


def design(problem: StabilityProblem, pr: Probe, lam_ref: float, order: int, weight_tol: float,
           cut: float | None = None) -> Design:
    """The mesh for a mode near growth rate ``lam_ref`` at polynomial degree
    ``order``; ``weight_tol`` is the accepted interpolation error of S relative to
    its scale, weighted by the mode's size (see the module docstring).  On an
    infinite end ``cut`` forces where the domain ends; otherwise it ends where
    D reaches CUT_DECAY, or, if D does not get there in the probed range (a mode
    at the edge of the continuous spectrum), 100 core widths out, with
    ``cut_decay`` saying how far the decay got."""
    a, b = problem.domain
    A = problem.material.A
    x, S = pr.x, pr.S
    kl, kr = pumping(problem)
    core = S >= lam_ref
    if kl > 0:
        core[0] = True
    if kr > 0 and not problem.infinite:
        core[-1] = True
    if not core.any():
        core[int(np.argmax(S))] = True
    D = decay_distance(pr, lam_ref, A, core)
    ci = np.nonzero(core)[0]
    core_span = (float(x[ci[0]]), float(x[ci[-1]]))
    cut_decay = math.inf
    end = b
    if problem.infinite:
        if cut is None:
            beyond = np.nonzero((x > x[ci[-1]]) & (D >= CUT_DECAY))[0]
            if beyond.size:
                cut = float(x[int(beyond[0])])
            else:
                width = x[ci[-1]] - a + pr.span
                cut = float(min(x[-1], x[ci[-1]] + 100.0 * width))
        cut = float(min(max(cut, a + 1e-6 * pr.span), x[-1]))
        cut_decay = float(np.interp(cut, x, D))
        end = cut
    inside = x <= end
    xs, Ss, Ds = x[inside], S[inside], D[inside]
    length = end - a
    ell = A / np.sqrt(np.abs(Ss - lam_ref) + (A / length) ** 2)
    live = Ds <= LIVE_DECAY
    target = np.where(live, ELEMENT_LENGTHS * ell, np.inf)
    x0 = problem.singular
    if x0 is not None:
        target = np.minimum(target, np.maximum(0.5 * (xs - x0), H_MIN * length))
    target = np.minimum(target, length)
    env = _envelope(xs, target, GROWTH)
    li = np.nonzero(live)[0]
    live_span = (float(xs[li[0]]), float(xs[li[-1]])) if li.size else core_span
    edges = _walk(a, end, xs, env, problem.breakpoints, 1e-12 * length)
    mesh = _resolve_field(problem, Mesh(edges, order), xs, Ds, ell, lam_ref, weight_tol, Ss)
    return Design(mesh, cut, cut_decay, core_span, live_span, xs, ell)


def design_flow(problem: StabilityProblem, pr: Probe, order: int, weight_tol: float) -> Design:
    """The mesh for the steady flow above the threshold of ``problem``'s field.

    The flow lives where S >= 0 and follows the local solution there, which
    varies on the field's own scales; it departs from it in layers of the width
    l = A / sqrt(|S|) at the ends and around each point where S changes sign (the
    width there is the turning length (A^2 / |S'|)^(1/3)), and decays like the
    lambda = 0 mode where S < 0.  Elements: l at each end and each sign change,
    growing by GROWTH per unit length away from them, ELEMENT_LENGTHS local
    lengths in the decaying region, the field resolved as in :func:`design`, and
    an infinite end cut where the decay reaches CUT_DECAY."""
    a, b = problem.domain
    A = problem.material.A
    x, S = pr.x, pr.S
    core = S >= 0.0
    if not core.any():
        core[int(np.argmax(S))] = True
    D = decay_distance(pr, 0.0, A, core)
    ci = np.nonzero(core)[0]
    core_span = (float(x[ci[0]]), float(x[ci[-1]]))
    cut_decay, cut, end = math.inf, None, b
    if problem.infinite:
        beyond = np.nonzero((x > x[ci[-1]]) & (D >= CUT_DECAY))[0]
        cut = float(x[int(beyond[0])]) if beyond.size else float(x[-1])
        cut_decay = float(np.interp(cut, x, D))
        end = cut
    inside = x <= end
    xs, Ss, Ds = x[inside], S[inside], D[inside]
    length = end - a
    ell = A / np.sqrt(np.abs(Ss) + (A / length) ** 2)
    target = np.where(Ss < 0, np.where(Ds <= LIVE_DECAY, ELEMENT_LENGTHS * ell, np.inf), length)
    seeds = [(a, float(ell[0])), (end, float(ell[-1]))]
    flips = np.nonzero(np.signbit(Ss[:-1]) != np.signbit(Ss[1:]))[0]
    for k in flips[:200]:
        slope = abs(float(Ss[k + 1] - Ss[k])) / max(float(xs[k + 1] - xs[k]), 1e-300)
        turn = (A * A / max(slope, 1e-300)) ** (1.0 / 3.0)
        seeds.append((0.5 * float(xs[k] + xs[k + 1]), min(turn, length)))
    for xc, h0 in seeds:
        target = np.minimum(target, h0 + GROWTH * np.abs(xs - xc))
    x0 = problem.singular
    if x0 is not None:
        target = np.minimum(target, np.maximum(0.5 * (xs - x0), H_MIN * length))
    for pole, side in _gap_poles(problem, a, end):  # a law singular just beyond an end (Jop near mu_2)
        target = np.minimum(target, np.maximum(0.5 * side * (xs - pole), H_MIN * length))
    target = np.minimum(target, length)
    env = _envelope(xs, target, GROWTH)
    li = np.nonzero(Ds <= LIVE_DECAY)[0]
    live_span = (float(xs[li[0]]), float(xs[li[-1]])) if li.size else core_span
    edges = _walk(a, end, xs, env, problem.breakpoints, 1e-12 * length)
    mesh = _resolve_field(problem, Mesh(edges, order), xs, Ds, ell, 0.0, weight_tol, Ss)
    return Design(mesh, cut, cut_decay, core_span, live_span, xs, ell)


def _gap_poles(problem: StabilityProblem, a: float, b: float) -> list[tuple[float, int]]:
    """Where a law singular at mu_max (S ~ 1/(mu_max - mu)) would blow up just
    beyond an end: the gap mu_max - mu extrapolated linearly to zero from each
    end, kept when it lies within the domain's length of it.  Returns
    (pole, +1 left of the domain / -1 right of it)."""
    if problem.gap is None or not math.isfinite(problem.material.law.mu_max):
        return []
    out = []
    length = b - a
    h = 1e-6 * length
    for end, inward, side in ((a, 1.0, 1), (b, -1.0, -1)):
        g0, g1 = (float(np.asarray(problem.gap(np.array([end, end + inward * h])), float)[k]) for k in (0, 1))
        slope = (g1 - g0) / h  # growth of the gap going inward
        if g0 > 0 and slope > 0 and g0 / slope < length:
            out.append((end - inward * g0 / slope, side))
    return out


def _envelope(x: np.ndarray, h: np.ndarray, slope: float) -> np.ndarray:
    """The largest function <= h with |h'| <= slope: min_j h_j + slope |x - x_j|,
    as running minima of h - slope x (from the left) and h + slope x (from the right)."""
    h = np.asarray(h, float)
    fwd = slope * x + np.minimum.accumulate(h - slope * x)
    bwd = -slope * x + np.minimum.accumulate((h + slope * x)[::-1])[::-1]
    return np.minimum(np.minimum(fwd, bwd), h)


def _walk(a: float, end: float, x: np.ndarray, env: np.ndarray, breaks, hmin: float) -> np.ndarray:
    edges = [a]
    stops = [c for c in breaks if a < c < end] + [end]
    pos = a
    for stop in stops:
        while pos < stop:
            h = max(float(np.interp(pos, x, env)) / (1.0 + GROWTH), hmin)
            nxt = pos + h
            if nxt >= stop - 0.3 * h:
                nxt = stop
            edges.append(nxt)
            pos = nxt
            if len(edges) > MAX_ELEMENTS + 1:
                raise InputError(f"the field needs more than {MAX_ELEMENTS} elements on {a:g}:{end:g} (features "
                                 f"down to {hmin:.2g} wide); allowed: fields resolved by at most {MAX_ELEMENTS} "
                                 "elements (smooth the field, or narrow the domain)")
    return np.array(edges)


NOISE_ULPS = 16.0
""":func:`_resolve_field` leaves an element whose interpolation error of S is within
this many times S's own rounding (:func:`_source_rounding`)."""


def _source_rounding(problem: StabilityProblem, x: np.ndarray, S: np.ndarray) -> np.ndarray:
    """The rounding of S(mu(x)) as evaluated: eps |S| plus |dS/dmu| times the rounding
    of mu (of the excess when the problem gives it without cancellation) and, for a
    law with a pole at mu_max, of the gap mu_max - mu (formed from mu unless given)."""
    law = problem.material.law
    e, gap = problem.mu_excess(x), problem._gap(x)  # the field once (problem.dsource would evaluate it again)
    mu = law.mu_s + e
    d_mu = EPS * np.abs(e if problem.excess is not None else mu)
    if math.isfinite(law.mu_max):
        d_mu = np.maximum(d_mu, EPS * np.abs(gap if gap is not None else mu))
    return np.abs(np.asarray(law.dsource_excess(e, gap), float)) * d_mu + EPS * np.abs(S)


def _check_matrix(order: int) -> np.ndarray:
    """Interpolation from the LGL points of degree ``order`` to the midpoints between them."""
    r = rule(order)
    mid = 0.5 * (r.x[1:] + r.x[:-1])
    return _legendre(order, mid).T @ r.to_legendre


def _resolve_field(problem: StabilityProblem, mesh: Mesh, xs: np.ndarray, D: np.ndarray, ell: np.ndarray,
                   lam_ref: float, tol: float, probe_S: np.ndarray | None = None) -> Mesh:
    """Bisect elements until the degree-N interpolant of S is within ``tol`` of
    the scale of S -- at the midpoints between its nodes and at every probe
    sample inside it (a feature narrower than the node spacing is seen by the
    probe) -- weighted by exp(-2 D), or until an element is H_MIN of the mode's
    local length."""
    C = _check_matrix(mesh.order)
    r = rule(mesh.order)
    mid_ref = 0.5 * (r.x[1:] + r.x[:-1])
    for _ in range(80):
        nodes = mesh.field_nodes()
        Sn = problem.source(nodes)
        e0 = mesh.edges[:-1]
        half = mesh.half
        xm = e0[:, None] + half[:, None] * (mid_ref[None, :] + 1.0)
        Sm = problem.source(xm)
        err = np.max(np.abs(Sm - Sn @ C.T), axis=1)
        if probe_S is not None:  # the interpolant at the probe's own samples
            k = np.clip(np.searchsorted(mesh.edges, xs, side="right") - 1, 0, mesh.elements - 1)
            xi = (xs - e0[k]) / half[k] - 1.0
            coef = Sn @ r.to_legendre.T  # (E, N+1) Legendre coefficients per element
            P = _legendre(mesh.order, np.clip(xi, -1.0, 1.0))  # (N+1, m)
            interp = np.einsum("mk,km->m", coef[k], P)
            np.maximum.at(err, k, np.abs(interp - probe_S))
        scale = max(float(np.max(np.abs(Sn))), abs(lam_ref), problem.material.A ** 2 / (mesh.edges[-1] - mesh.edges[0]) ** 2)
        centres = e0 + half
        amp = np.exp(-2.0 * np.interp(centres, xs, D))
        lc = np.interp(centres, xs, ell)
        # the mode vanishes like the distance at a Dirichlet end: S matters there as g^2 does
        a0, b0 = problem.domain[0], mesh.edges[-1]
        if problem.left.kind == "dirichlet":
            amp = amp * np.minimum(1.0, ((e0 + 2 * half - a0) / lc) ** 2)
        if problem.right.kind in ("dirichlet", "decay"):
            amp = amp * np.minimum(1.0, ((b0 - e0) / lc) ** 2)
        hmin = H_MIN * lc
        # an interpolation error within S's own rounding is no feature to resolve: near a
        # law's pole S carries the rounding of mu_max - mu amplified by dS/dmu (a Jop field
        # 1e-4 below mu_2: 6e-13 of S, above the tolerance at rtol 1e-10, was bisected to
        # 3e-9 wide elements, whose stiffness then cost the eigenvalue 3e-5)
        noise = NOISE_ULPS * np.max(_source_rounding(problem, nodes, Sn), axis=1)
        bad = np.nonzero((err * amp > tol * scale) & (err > noise) & (half > hmin))[0]
        if bad.size == 0:
            return mesh
        if mesh.elements + bad.size > MAX_ELEMENTS:
            raise InputError(f"the field needs more than {MAX_ELEMENTS} elements to be resolved (it varies on scales "
                             f"below {float(np.min(2 * half[bad])):.2g}); allowed: fields resolved by at most "
                             f"{MAX_ELEMENTS} elements")
        mesh = mesh.split(bad)
    return mesh
