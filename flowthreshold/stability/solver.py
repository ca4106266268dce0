"""The growth rate of a StabilityProblem: the largest eigenvalue lambda of
L = A^2 lap + S(mu(x)), with its eigenfunction (the ground state).

Symmetric spectral elements (numerics.sem) on a mesh designed from the field
(stability.mesh), adapted until the Legendre tails of the eigenfunction are
small, then checked by a second solve of higher degree on the same mesh: the
higher-degree value is returned, and its error estimate is

    SAFETY * (|lambda_N - lambda_{N+8}| + cut bound + rounding)      (numerics.errormodel)

A growth rate that cannot meet its tolerance raises ConvergenceError; it is
never returned as converged.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ..errors import ConvergenceError, InputError
from ..numerics import errormodel as em
from ..numerics.sem import (
    DIRICHLET,
    NATURAL,
    Eigen,
    End,
    Form,
    Mesh,
    ground,
    lowest,
    lowest_continued,
    shift_below,
)
from . import mesh as meshing
from .problem import StabilityProblem

ORDER = 16
"""Polynomial degree per element of the growth-rate solves."""
CHECK = 8
"""The check solve uses degree ORDER + CHECK on the same mesh."""
ROUNDS = 14
"""Adaptation rounds (redesigns and element splits) before giving up."""


@dataclass(frozen=True)
class EigenResult:
    """Outcome of a growth-rate solve (immutable).

    Attributes
    ----------
    growth_rate : float
        lambda, the largest eigenvalue of L [1/t0]; > 0 means g = 0 is unstable (flows).
    error_estimate : float
        Absolute, on ``growth_rate`` (numerics.errormodel).
    eigenvalues : tuple of float
        ``growth_rate`` and the next eigenvalues asked for (those are the
        eigensolver's Rayleigh quotients on the ground state's mesh, not error-controlled).
    x, eigenfunction : ndarray
        The ground state on the element nodes, max |g| = 1 (read-only).
    resolution : int
        Unknowns of the returned solve; ``order`` its degree per element, ``elements``.
    domain_used : (float, float)
        The meshed domain: the user's domain, with an infinite end replaced by
        the cut beyond which the mode is below exp(-40) of its peak.
    peak, extent : float, (float, float)
        Where |g| is largest, and where |g| >= 1e-6.
    gap : float
        lambda_1 - lambda_2 (inf if not computed); ``degenerate`` when it is below
        the tolerance (the eigenvalue is exact, the eigenfunction is not unique).
    bound : bool
        False when the top of the spectrum is the edge S(inf) of the continuous
        spectrum of an infinite domain (no bound state above it).
    converged : bool
        True: the estimate meets the tolerance asked (otherwise the solver raises).
    message : str
    """

    growth_rate: float
    error_estimate: float
    eigenvalues: tuple[float, ...]
    x: np.ndarray = field(repr=False)
    eigenfunction: np.ndarray = field(repr=False)
    resolution: int
    order: int
    elements: int
    domain_used: tuple[float, float]
    peak: float
    extent: tuple[float, float]
    gap: float
    degenerate: bool
    bound: bool
    converged: bool
    message: str

    @property
    def flows(self) -> bool:
        return self.growth_rate > 0

    def to_dict(self) -> dict:
        return {
            "growth_rate": self.growth_rate, "error_estimate": self.error_estimate, "flows": self.flows,
            "eigenvalues": list(self.eigenvalues), "resolution": self.resolution, "order": self.order,
            "elements": self.elements, "domain_used": list(self.domain_used), "peak": self.peak,
            "extent": list(self.extent), "gap": None if math.isinf(self.gap) else self.gap,
            "degenerate": self.degenerate, "bound": self.bound, "converged": self.converged, "message": self.message,
        }


def ends(problem: StabilityProblem, p_left: float, p_right: float, cut: bool) -> tuple[End, End]:
    """The sem ends of the growth-rate form: a(g,g) gains p(a) k_a g(a)^2 - p(b) k_b g(b)^2
    for Robin conditions g' = k g (derivative along +x at both ends)."""
    bl, br = problem.left, problem.right
    left = DIRICHLET if bl.kind == "dirichlet" else (End(robin=p_left * bl.k) if bl.kind == "robin" else NATURAL)
    if cut or br.kind in ("dirichlet", "decay"):
        right = DIRICHLET
    elif br.kind == "robin":
        right = End(robin=-p_right * br.k)
    else:
        right = NATURAL
    return left, right


def form(problem: StabilityProblem, mesh: Mesh, q: np.ndarray | None = None, r: np.ndarray | None = None) -> Form:
    """The weak form on ``mesh``: p = A^2 x^m, q = -x^m S (or ``q``), r = x^m (or ``r``)."""
    x = mesh.element_nodes()
    rho = problem.weight(x)
    A2 = problem.material.A ** 2
    p = A2 * rho
    if q is None:
        q = -rho * problem.source(mesh.field_nodes())
    if r is None:
        r = rho
    cut = problem.infinite
    left, right = ends(problem, float(p[0, 0]), float(p[-1, -1]), cut)
    return Form(mesh, p, q, r, left, right)


def derivative(problem: StabilityProblem, frm: Form, g: np.ndarray, dmu: Callable[[np.ndarray], np.ndarray]) -> float:
    """d lambda / d p by Hellmann-Feynman: int x^m S'(mu) (dmu/dp) g^2 / int x^m g^2."""
    x = frm.mesh.field_nodes()
    rho = problem.weight(frm.mesh.element_nodes())
    ge = g[frm.idx]
    dS = problem.dsource(x) * np.asarray(dmu(x), float)
    return float(np.sum(frm.wq * rho * dS * ge * ge) / np.sum(frm.wq * rho * ge * ge))


def _tolerance(rtol: float, atol: float | None, lam: float, scale: float) -> float:
    return atol if atol is not None else rtol * max(abs(lam), scale)


def growth_rate(problem: StabilityProblem, rtol: float = 1e-10, atol: float | None = None,
                n_eigs: int = 1) -> EigenResult:
    """Largest eigenvalue of L with its eigenfunction (see the module docstring).

    ``rtol`` is relative to max(|lambda|, the size of S where the mode lives);
    ``atol`` (absolute, on lambda) replaces it when given.

    >>> import numpy as np, flowthreshold as ft
    >>> p = ft.StabilityProblem(lambda x: 0.35 * np.abs(x) / 10, (-10.0, 10.0), breakpoints=(0.0,))
    >>> r = ft.growth_rate(p)
    >>> round(r.growth_rate, 10), r.flows
    (-0.023305999, False)
    """
    return solve(problem, rtol, atol, n_eigs)[0]


def solve(problem: StabilityProblem, rtol: float = 1e-10, atol: float | None = None,
          n_eigs: int = 1) -> tuple[EigenResult, Form | None]:
    """(EigenResult, the form of the returned solve, None at a continuum edge) --
    see :func:`growth_rate`."""
    from .. import checks

    rtol = checks.rtol(rtol)
    if atol is not None:
        atol = checks.positive("atol", atol)
    n_eigs = checks.points("n_eigs", n_eigs, 1, 50)
    pr = meshing.probe(problem)
    a, b = problem.domain
    s_far = float(pr.S[-1]) if problem.infinite else -math.inf
    if problem.infinite and int(np.argmax(pr.S)) >= pr.x.size - max(2, pr.x.size // 100):
        raise InputError(f"the source S(mu) of the field still rises at x = {pr.x[-1]:.3g} (S = {s_far:.6g}); allowed: "
                         "fields whose source falls below its maximum far out (a bound ground state)")
    lam_ref = meshing.upper_bound(problem, pr)
    tau_g = max(math.sqrt(0.01 * rtol), 1e-8)
    wtol = max(1e-2 * rtol, 64 * em.EPS)
    k = max(2, n_eigs)
    design = meshing.design(problem, pr, lam_ref, ORDER, wtol)
    mesh = design.mesh
    redesigned = False
    attained = None
    for _round in range(ROUNDS):
        frm = form(problem, mesh)
        eig = lowest(frm, k=k)
        lam = -eig.value
        near_edge = lam <= s_far + _tolerance(rtol, atol, lam, eig.scale)
        if problem.infinite and (lam <= s_far or (redesigned and near_edge)):
            edge, found = _continuum(problem, pr, rtol, atol, lam, design, eig.scale)
            if edge is not None:
                return edge, None
            # a bound state above the edge was found further out: design for it
            lam_ref = found
            design = meshing.design(problem, pr, lam_ref, ORDER, wtol)
            mesh, redesigned = design.mesh, True
            continue
        if not redesigned or abs(lam - lam_ref) > 0.05 * max(abs(lam_ref - float(np.min(pr.S))), 1e-300):
            lam_ref, redesigned = lam, True
            design = meshing.design(problem, pr, lam_ref, ORDER, wtol)
            mesh = design.mesh
            continue
        bad = np.nonzero(frm.tails(eig.vector) > tau_g)[0]
        if bad.size:
            if mesh.elements + bad.size > meshing.MAX_ELEMENTS:
                break
            mesh = mesh.split(bad)
            continue
        result, info, fine_form = _checked(problem, eig, mesh, design, pr, rtol, atol, n_eigs)
        if result is not None:
            return result, fine_form
        attained, floor = info
        if floor:
            break
        live = np.nonzero((mesh.edges[1:] > design.live[0]) & (mesh.edges[:-1] < design.live[1]))[0]
        if mesh.elements + live.size > meshing.MAX_ELEMENTS:
            break
        mesh = mesh.split(live)  # the check solve disagreed: refine where the mode lives
    raise ConvergenceError(f"the growth rate did not reach its tolerance (rtol={rtol:.1e}) with "
                           f"{mesh.elements} elements of degree {ORDER}"
                           + (f"; estimated relative error {attained:.1e}" if attained else ""), attained)


def _checked(problem, eig, mesh, design, pr, rtol, atol, n_eigs):
    """Solve again at degree ORDER + CHECK on the same mesh: (the result if the
    estimate meets the tolerance, else None; the relative error attained)."""
    fine_form = form(problem, mesh.with_order(ORDER + CHECK))
    fine = lowest(fine_form, k=max(2, n_eigs))
    lam, lam_c = -fine.value, -eig.value
    scale = fine.scale  # the size of the terms of the mode's own quotient
    cut_bound = math.exp(-2.0 * design.cut_decay) * scale if design.cut is not None else 0.0
    rounding = em.rounding_quotient(fine.scale, fine.unknowns, design.over_resolution(mesh))
    err = em.estimate(abs(lam - lam_c) + cut_bound, rounding)
    tol = _tolerance(rtol, atol, lam, scale)
    attained = err / max(abs(lam), scale)
    if not err <= tol:
        # refining further cannot help once the difference is at the rounding floor
        return None, (attained, abs(lam - lam_c) <= rounding), None
    g = fine.vector
    gap = fine.gap
    degenerate = gap <= max(tol, err)
    if not (degenerate or ground(fine_form, fine, max(tol, err))):
        raise ConvergenceError("the computed top eigenvector has an interior zero (not the ground state); "
                               "the discretisation is not trustworthy for this field")
    x = fine_form.mesh.nodes()
    x.setflags(write=False)
    g = g.copy()
    g.setflags(write=False)
    big = np.nonzero(np.abs(g) >= 1e-6)[0]
    extent = (float(x[big[0]]), float(x[big[-1]]))
    dom = (problem.domain[0], design.cut if design.cut is not None else problem.domain[1])
    others = tuple(-v for v in fine.others)[: n_eigs - 1]
    msg = f"converged: {mesh.elements} elements of degree {ORDER + CHECK}, {fine.unknowns} unknowns"
    if design.cut is not None:
        msg += f"; infinite end meshed to x = {design.cut:.6g}, where the mode has decayed by exp(-{design.cut_decay:.0f})"
    if degenerate:
        msg += f"; the next eigenvalue is within {gap:.1e}: near-degenerate, the eigenfunction is not unique"
    return EigenResult(lam, err, (lam, *others), x, g, fine.unknowns, ORDER + CHECK, mesh.elements, dom,
                       float(x[int(np.argmax(np.abs(g)))]), extent, gap, degenerate, True, True, msg), None, fine_form


def _continuum(problem, pr, rtol, atol, lam, design, scale):
    """The top of the spectrum near the edge S(inf) of an infinite domain: the
    cut is moved out (x8 each time) until either a bound state rises above the
    edge (returns (None, its growth rate)) or no bound state
    with a binding above the tolerance can exist (its decay length A/sqrt(binding)
    would fit inside the meshed domain): then the edge is the answer."""
    s_far = float(pr.S[-1])
    A = problem.material.A
    a = problem.domain[0]
    cut = design.cut if design.cut is not None else a + pr.span
    core_end = design.core[1]
    lam_x = lam
    for _ in range(40):
        tol = _tolerance(rtol, atol, s_far, scale)
        binding = (6.0 * A / max(cut - core_end, 1e-300)) ** 2  # a bound state this weak would fit: 6 decay lengths
        if binding <= tol:
            break
        cut = min(core_end + 8.0 * (cut - core_end), float(pr.x[-1]))
        d = meshing.design(problem, pr, max(lam_x, s_far - tol), ORDER, max(1e-2 * rtol, 64 * em.EPS), cut=cut)
        eig = lowest(form(problem, d.mesh), k=2)
        lam_x, scale = -eig.value, eig.scale
        if lam_x > s_far + 64 * em.EPS * scale:  # above the edge: a bound state (the truncated value is below it)
            return None, lam_x
        if cut >= float(pr.x[-1]):
            break
    err = em.estimate(binding + abs(s_far - float(np.interp(0.1 * (pr.x[-1] - a) + a, pr.x, pr.S))),
                      em.rounding_formula(s_far))
    x = np.array([a, cut])
    g = np.zeros(2)
    for arr in (x, g):
        arr.setflags(write=False)
    msg = (f"no bound state: the top of the spectrum is the edge of the continuous spectrum, S(inf) = {s_far:.6g} "
           f"(a bound state would have a binding below {binding:.1e}; the truncated problem on {a:g}:{cut:.6g} "
           f"gave {lam_x:.6g})")
    return EigenResult(s_far, err, (s_far,), x, g, 0, ORDER, 0, (a, cut), math.inf, (a, math.inf), math.inf,
                       False, False, True, msg), None


def growth_rates(problems: list[StabilityProblem], rtol: float = 1e-8) -> list[EigenResult | Exception]:
    """Growth rates of problems that differ only in their field's strength (a row
    of a phase grid): one mesh, the union of the adaptive meshes of the first and
    the last problem, serves all; each problem is solved on it at two degrees
    (its own estimate), and a problem whose estimate misses the tolerance is
    solved alone.  An item that cannot be computed is the exception it raised."""
    from ..errors import FlowThresholdError

    out: list[EigenResult | Exception | None] = [None] * len(problems)
    meshes = []
    for i in {0, len(problems) - 1}:
        try:
            first, frm = solve(problems[i], rtol)
            out[i] = first
            if frm is not None:
                meshes.append(frm.mesh.edges)
        except FlowThresholdError as exc:
            out[i] = exc
    if not meshes:
        shared = None
    else:
        edges = np.unique(np.concatenate(meshes))
        keep = np.concatenate([[True], np.diff(edges) > 1e-12 * (edges[-1] - edges[0])])
        shared = Mesh(edges[keep], ORDER)
    near = None
    trail: list[float] = []
    for i, p in enumerate(problems):
        if out[i] is not None:
            continue
        try:
            on = None
            if shared is not None:
                on, c, f = _on_mesh_pair(p, shared, rtol, near=near)
                if c is not None and f is not None:  # the next problem starts from this one's vectors
                    trail = [*trail[-1:], c.value]
                    below = shift_below(trail[-1], trail[0] if len(trail) > 1 else None, c.scale)
                    near = (below, c.vector, f.vector)
            out[i] = on if on is not None else solve(p, rtol)[0]
        except FlowThresholdError as exc:
            out[i] = exc
    return [o for o in out if o is not None]


def _on_mesh(problem: StabilityProblem, mesh: Mesh, rtol: float, over: float = 1.0) -> EigenResult | None:
    return _on_mesh_pair(problem, mesh, rtol, over)[0]


def _on_mesh_pair(problem: StabilityProblem, mesh: Mesh, rtol: float, over: float = 1.0,
                  near: tuple[float, np.ndarray, np.ndarray] | None = None
                  ) -> tuple[EigenResult | None, Eigen | None, Eigen | None]:
    """Growth rate on a given mesh at two degrees, or None if its estimate misses
    rtol (or, on an infinite end, the mode has not decayed to 1e-13 of its peak
    in the last element before the mesh's end); with the coarse and fine Eigen.
    ``near`` = (a shift below the lowest eigenvalue, coarse and fine vectors of a
    neighbouring problem on this mesh): inverse iteration from them instead of the
    eigensolver (a phase-grid row; the gap to the next eigenvalue is then not
    computed)."""
    c = f = None
    fc, ff = form(problem, mesh), form(problem, mesh.with_order(ORDER + CHECK))
    if near is not None:
        below, vc, vf = near
        c = lowest_continued(fc, below, vc[fc.free])
        if c is not None:
            f = lowest_continued(ff, c.value - max(1e-6 * abs(c.value), 64 * em.EPS * c.scale), vf[ff.free])
    if c is None or f is None:
        c = lowest(fc, k=1, polish=False)
        f = lowest(ff, k=2, polish=False)
    lam = -f.value
    x = mesh.element_nodes()
    scale = max(float(np.max(np.abs(problem.source(x)))), f.scale)
    err = em.estimate(abs(f.value - c.value), em.rounding_quotient(f.scale, f.unknowns, over))
    if not err <= rtol * max(abs(lam), scale) or not ground(ff, f, err):
        return None, c, f
    if problem.infinite and float(np.max(np.abs(f.vector[-(ORDER + CHECK) - 1:]))) > 1e-13:
        return None, c, f
    nodes = mesh.with_order(ORDER + CHECK).nodes()
    g = f.vector.copy()
    for arr in (nodes, g):
        arr.setflags(write=False)
    big = np.nonzero(np.abs(g) >= 1e-6)[0]
    dom = (problem.domain[0], float(mesh.edges[-1])) if problem.infinite else problem.domain
    gap_text = "" if f.others else "; the gap to the next eigenvalue was not computed"
    return EigenResult(lam, err, (lam,), nodes, g, f.unknowns, ORDER + CHECK, mesh.elements, dom,
                       float(nodes[int(np.argmax(np.abs(g)))]), (float(nodes[big[0]]), float(nodes[big[-1]])),
                       f.gap, f.gap <= err, True, True,
                       f"converged on a shared mesh: {mesh.elements} elements{gap_text}"), c, f
