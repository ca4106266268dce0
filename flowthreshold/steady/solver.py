r"""Steady flow of the NGF equation above its threshold, for any family of fields.

The steady fluidity g >= 0 solves (thesis 3.3; 2.5 for the Jop law)

.. math:: A^2 \nabla^2 g + S(\mu)\, g - c\, g^2 = 0, \qquad c = b \mu / \sqrt{p},

with the walls of the linear-stability problem; ``p`` is the pressure over its
reference.  In weak form on the symmetric spectral elements of numerics.sem,

.. math:: F(g) = K g - \mathrm{diag}(w \rho S)\, g + \mathrm{diag}(w \rho c)\, g^2 = 0,

(K the stiffness of A^2 rho g' v', rho the geometry weight, w the quadrature
weights), a residual whose Jacobian J = K - diag(w rho S) + 2 diag(w rho c g) is
symmetric, and positive definite at the positive solution (there g is the
ground state, eigenvalue 0, of K - w rho S + w rho c g, and J adds w rho c g > 0).

* Start: the weakly nonlinear solution eps phi, phi the ground state of the
  linear problem at the same field and eps = lambda <phi, phi> / <c phi, phi^2>
  (the solvability condition); if Newton does not converge from it, the
  super-solution g = max(S / c) (Newton's iterates then decrease monotonically
  to the solution: F is convex in g).
* Newton on the residual with a backtracking line search; the flow quantities
  are linear functionals of the shear rate mu g (``kernel``).
* Resolution: the mesh of the linear problem at lambda = 0 (stability.mesh),
  split where the Legendre tails of g are large, and the solve repeated at
  degree ORDER + CHECK on the same mesh: the finer value is returned with the
  error model's estimate SAFETY * (|difference| + rounding), the rounding part
  amplified near the threshold by (dv/dp) / (d lambda/dp).
* A pressure that vanishes linearly at the left end (a free surface, p ~ x - a)
  makes c singular there, g ~ g0 + k (x - a)^{3/2}: the problem is then posed
  in s = sqrt(x - a), where g is smooth, with dg/ds = 0 at s = 0 imposed on the
  basis (so the stiffness weight A^2 / (2 s) is integrated exactly).

Imposed speed: Newton on the family's parameter p for v(p) = v_target, with
dv/dp from the linearised problem (J dg/dp = -dF/dp) and the bracket
[threshold, p_hi] as a safeguard.  Knows nothing of the flow configurations.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ..errors import ConvergenceError, InputError
from ..numerics import errormodel as em
from ..numerics.sem import DENSE_MAX, Form, Mesh, lowest, lowest_near, rule
from ..stability import mesh as meshing
from ..stability.problem import StabilityProblem
from ..stability.solver import ends
from ..stability.threshold import Family

ORDER = 16
"""Polynomial degree per element of the steady solves."""
CHECK = 8
"""The check solve uses degree ORDER + CHECK on the same mesh."""
ROUNDS = 8
"""Element splits before giving up."""
NEWTON_MAX = 80
TAIL_TOL = 1e-9
"""Legendre tail (relative to max g) above which an element is split."""


@dataclass(frozen=True)
class FlowFamily:
    """A family of fields mu(x; p) (:class:`Family`: domain, geometry, walls,
    material) with the pressure p(x) / P_ref (``pressure``, default 1) and the
    kernel k(x) of the speed v = int k mu g dx (``kernel``, default 1).
    ``surface``: the pressure vanishes linearly at the left end (a free surface;
    the problem is solved in s = sqrt(x - a))."""

    family: Family
    pressure: Callable[[np.ndarray], np.ndarray] | None = None
    kernel: Callable[[np.ndarray], np.ndarray] | None = None
    surface: bool = False

    def __post_init__(self) -> None:
        fam = self.family
        if self.surface:
            a, b = fam.domain
            if fam.geometry != "cartesian" or math.isinf(b):
                raise InputError("a free surface needs a finite cartesian layer")
            if str(fam.bc_left) not in ("neumann", "dirichlet") and getattr(fam.bc_left, "kind", "") not in (
                    "neumann", "dirichlet"):
                raise InputError("the condition at a free surface must be neumann or dirichlet")


@dataclass(frozen=True)
class SteadyState:
    """One steady solution (immutable).  ``parameter`` is p; ``speed`` the
    functional v = int k mu g dx and ``speed_error`` its estimate; for an imposed
    speed ``parameter_error`` is the estimate on p (else 0); ``slope`` = dv/dp;
    ``x``, ``g``, ``shear_rate`` on the element nodes (physical x, ascending);
    ``mesh`` (in the solve coordinate t: x, or s for a free surface) with
    ``jacobian`` dx/dt on its nodes; ``resolution`` unknowns; ``iterations``
    Newton steps of the returned solve."""

    parameter: float
    parameter_error: float
    speed: float
    speed_error: float
    slope: float
    x: np.ndarray = field(repr=False)
    g: np.ndarray = field(repr=False)
    shear_rate: np.ndarray = field(repr=False)
    mesh: Mesh = field(repr=False)
    jacobian: np.ndarray = field(repr=False)
    resolution: int
    elements: int
    iterations: int
    domain_used: tuple[float, float]
    tangent: np.ndarray | None = field(default=None, repr=False)
    """dg/dp as a full nodal vector on ``mesh`` (the continuation's predictor)."""

    def integral(self, f: np.ndarray) -> float:
        """int f dx for f on the element nodes (E, N+1)."""
        return self.mesh.integral(f * self.jacobian)

    def cumulative(self, f: np.ndarray, from_right: bool = False) -> np.ndarray:
        """int_a^x f (or int_x^b f with ``from_right``) at the element nodes."""
        c = self.mesh.cumulative(f * self.jacobian)
        return (c[-1, -1] - c) if from_right else c


# ------------------------------------------------------------------ discretisation

class _System:
    """The discrete steady problem of a FlowFamily on a mesh (in t = x or s)."""

    def __init__(self, ff: FlowFamily, mesh: Mesh, cut: bool):
        self.ff, self.mesh = ff, mesh
        fam = ff.family
        a = fam.domain[0]
        t, tf = mesh.element_nodes(), mesh.field_nodes()
        if ff.surface:
            self.x, self.xf, self.jac, jf = a + t * t, a + tf * tf, 2.0 * t, 2.0 * tf
        else:
            self.x, self.xf, self.jac, jf = t, tf, np.ones_like(t), np.ones_like(tf)
        self.jac_f = jf
        probe_problem = fam.problem(0.0)  # the weight and the walls do not depend on the parameter
        rho = probe_problem.weight(self.x)
        A2 = fam.material.A ** 2
        with np.errstate(divide="ignore"):
            ptil = A2 * rho / self.jac
        if ff.surface:
            ptil[0, 0] = 0.0  # the integrand A^2 g_s v_s / (2 s) vanishes at s = 0 on the basis
        left, right = ends(probe_problem, float(ptil[0, 0]), float(ptil[-1, -1]), cut)
        self.form = Form(mesh, ptil, 0.0, rho * self.jac, left, right)
        self.rho_w = self.form.wq * probe_problem.weight(self.xf) * jf  # quadrature x weight x dx/dt
        self.free = self.form.free
        self.n = mesh.size
        self.dense = self.form.unknowns <= DENSE_MAX
        self.slave = None
        if ff.surface:
            R = rule(mesh.order)
            d0 = R.D[0]
            tvec = -d0 / d0[1]
            tvec[1] = 0.0
            pos = {int(k): i for i, k in enumerate(self.free)}
            self.slave = pos[1]
            self.block = np.array([pos[k] for k in range(mesh.order + 1) if k in pos])
            self.tblock = np.array([tvec[k] for k in range(mesh.order + 1) if k in pos])
        self._assemble_idx = self.form.idx.ravel()

    def problem(self, p: float) -> StabilityProblem:
        return self.ff.family.problem(p)

    def assemble(self, values: np.ndarray) -> np.ndarray:
        return np.bincount(self._assemble_idx, weights=values.ravel(), minlength=self.n)

    # coefficients at parameter p: assembled diagonals of the source and g^2 terms and their p-derivatives
    def _static(self):
        """What does not depend on the parameter, evaluated once: the pressure root,
        the speed kernel's weights, and for a family affine in p (mu - mu_s =
        e0 + p f1) its two parts at the nodes."""
        st = getattr(self, "_st", None)
        if st is None:
            press = np.ones_like(self.xf) if self.ff.pressure is None else np.asarray(self.ff.pressure(self.xf), float)
            if not np.all(press > 0) or not np.all(np.isfinite(press)):
                raise InputError("the pressure must be positive and finite inside the domain")
            kern = np.ones_like(self.xf) if self.ff.kernel is None else np.asarray(self.ff.kernel(self.xf), float)
            fam = self.ff.family
            parts = None
            if fam.affine is not None:
                e0 = np.asarray(fam.affine[0](self.xf), float) * np.ones_like(self.xf)
                f1 = np.asarray(fam.affine[1](self.xf), float) * np.ones_like(self.xf)
                parts = (e0, f1)
            st = self._st = (np.sqrt(press), self.form.wq * kern * self.jac_f, parts)
        return st

    def coefficients(self, p: float):
        fam = self.ff.family
        law = fam.material.law
        root, wk, parts = self._static()
        if parts is not None:
            e0, f1 = parts
            ex = e0 + p * f1
            top = law.mu_max - law.mu_s
            if not np.all(np.isfinite(ex)) or np.any(ex >= top):
                raise InputError(f"the field leaves the {law.name} law's range (mu < {law.mu_max:g}) at this parameter")
            gap = None
            if math.isfinite(top):  # mu_max - mu = (top - p) + (mu_s + p)(1 - f1), 1 - f1 = -e0/mu_s: no cancellation
                gap = (top - p) + (law.mu_s + p) * (-e0 / law.mu_s)
            S = np.asarray(law.source_excess(ex, gap), float)
            mu = law.mu_s + ex
            dmu = f1
            dS = np.asarray(law.dsource_excess(ex, gap), float) * dmu
        else:
            prob = self.problem(p)
            S = prob.source(self.xf)
            mu = prob.mu(self.xf)
            dmu = np.asarray(fam.dmu(p)(self.xf), float) * np.ones_like(self.xf)
            dS = prob.dsource(self.xf) * dmu
        b = law.b
        rw = self.rho_w
        qd = self.assemble(-rw * S)
        cd = self.assemble(rw * b * mu / root)
        dqd = self.assemble(-rw * dS)
        dcd = self.assemble(rw * b * dmu / root)
        kw = self.assemble(wk * mu)
        dkw = self.assemble(wk * dmu)
        smax = float(np.max(np.abs(S)))
        return Coefficients(p, qd, cd, dqd, dcd, kw, dkw, mu, S, smax)

    # residual and Jacobian on the free unknowns (the slave unknown of a free surface: 0 / identity)
    def full(self, gf: np.ndarray) -> np.ndarray:
        g = np.zeros(self.n)
        g[self.free] = gf
        if self.slave is not None:
            g[self.free[self.slave]] = float(self.tblock @ gf[self.block])
        return g

    def residual(self, g: np.ndarray, co) -> np.ndarray:
        """F(g) on the free unknowns, with its component along g itself,
        g.F = int A^2 rho g'^2 - int rho S g^2 + int rho c g^3 + boundary terms,
        summed from its (squared) terms instead of from K g: near the threshold the
        Jacobian is nearly singular along the ground state ~ g, and the rounding of
        K g there (eps times the stiffness terms, far above the residual) would be
        amplified by 1/lambda.  Across g the rounding of K g is harmless."""
        frm = self.form
        ge = g[frm.idx]
        Kg = self.assemble(np.einsum("eij,ej->ei", frm.Ke, ge))
        g2 = g * g
        F = Kg + (frm.bd + co.qd) * g + co.cd * g2
        dg = (ge @ frm.rule.D.T) / frm.h[:, None]
        kin = float(np.sum(frm.wq * frm.p * dg * dg))
        along = kin + float((frm.bd + co.qd) @ g2) + float(co.cd @ (g2 * g))
        F = F[self.free]
        gf = g[self.free]
        nn = float(gf @ gf)
        if nn > 0:
            F = F + gf * ((along - float(gf @ F)) / nn)
        return self._project(F)

    def _project(self, F: np.ndarray) -> np.ndarray:
        if self.slave is None:
            return F
        out = F.copy()
        s = self.slave
        out[self.block] += self.tblock * F[s]
        out[s] = 0.0
        return out

    def jacobian(self, g: np.ndarray, co):
        shift = co.qd + 2.0 * co.cd * g
        if self.dense:
            J = self.form.dense(0.0, weight_shift=shift)
            if self.slave is not None:
                J = self._constrain_dense(J)
            return J
        ab = self.form.banded(0.0, weight_shift=shift)
        if self.slave is not None:
            ab = self._constrain_banded(ab)
        return ab

    def _constrain_dense(self, J: np.ndarray) -> np.ndarray:
        blk, t, s = self.block, self.tblock, self.slave
        B = J[np.ix_(blk, blk)]
        J[np.ix_(blk, blk)] = self._constrain_block(B, t, int(np.nonzero(blk == s)[0][0]))
        return J

    def _constrain_banded(self, ab: np.ndarray) -> np.ndarray:
        blk, t, s = self.block, self.tblock, self.slave
        m = blk.size  # the block is the first m unknowns
        B = np.zeros((m, m))
        for i in range(m):
            for j in range(i + 1):
                B[i, j] = B[j, i] = ab[i - j, j]
        B = self._constrain_block(B, t, int(np.nonzero(blk == s)[0][0]))
        for i in range(m):
            for j in range(i + 1):
                ab[i - j, j] = B[i, j]
        return ab

    @staticmethod
    def _constrain_block(B: np.ndarray, t: np.ndarray, s: int) -> np.ndarray:
        T = np.eye(B.shape[0])
        T[s, :] = t
        out = T.T @ B @ T
        out[s, :] = 0.0
        out[:, s] = 0.0
        out[s, s] = 1.0
        return out

    def factor(self, J) -> Callable[[np.ndarray], np.ndarray]:
        """A solver for J x = rhs: Cholesky (J is positive definite near the
        solution), else a symmetric-indefinite / banded LU factorisation."""
        import scipy.linalg as sla
        from scipy.linalg import lapack

        if self.dense:
            c, info = lapack.dpotrf(J, lower=1)
            if info == 0:
                return lambda rhs: lapack.dpotrs(c, rhs, lower=1)[0]
            lu = sla.lu_factor(J, check_finite=False)
            return lambda rhs: sla.lu_solve(lu, rhs, check_finite=False)
        try:
            cb = sla.cholesky_banded(J, lower=True, check_finite=False)
            return lambda rhs: sla.cho_solve_banded((cb, True), rhs, check_finite=False)
        except np.linalg.LinAlgError:
            N = J.shape[0] - 1
            n = J.shape[1]
            full = np.zeros((2 * N + 1, n))  # general banded storage: ab[N + i - j, j] = A[i, j]
            for d in range(N + 1):
                full[N + d, : n - d] = J[d, : n - d]
                full[N - d, d:] = J[d, : n - d]
            return lambda rhs: sla.solve_banded((N, N), full, rhs, check_finite=False)

    def solve(self, J, rhs: np.ndarray) -> np.ndarray:
        return self.factor(J)(rhs)

    def ground_state(self, co, near: float | None = None, start: np.ndarray | None = None
                     ) -> tuple[float, np.ndarray]:
        """(lambda, phi >= 0 with max 1) of the linear problem on this discretisation;
        ``near`` (a close estimate of lambda, within 1e-9 of the operator's scale) and
        ``start`` (a close vector, full nodal) allow a few steps of inverse iteration
        instead of the eigensolver."""
        if self.slave is None:
            frm = Form(self.mesh, self.form.p, 0.0, self.form.r, self.form.left, self.form.right)
            frm.qd = co.qd.copy()
            frm.qabs = np.abs(co.qd)
            if near is None:
                eig = lowest(frm, k=1)
            else:
                sv = None if start is None else start[frm.free]
                eig = lowest_near(frm, -near, sv, steps=4, delta=1e-8 * max(co.smax, 1e-300))
            phi = eig.vector
            return -eig.value, phi * np.sign(phi[np.argmax(np.abs(phi))])
        import scipy.linalg as sla

        Afree = self.form.dense(0.0, weight_shift=co.qd)
        Mfree = np.diag(self.form.rd[self.free])
        keep = np.arange(Afree.shape[0]) != self.slave  # the slave unknown is not a degree of freedom
        A = self._constrain_dense(Afree)[np.ix_(keep, keep)]
        M = self._constrain_dense(Mfree)[np.ix_(keep, keep)]
        vals, vecs = sla.eigh(A, M, subset_by_index=[0, 0], check_finite=False)
        v = np.zeros(keep.size)
        v[keep] = vecs[:, 0]
        g = self.full(v)
        g = g / g[np.argmax(np.abs(g))]
        return -float(vals[0]), g


@dataclass(frozen=True)
class Coefficients:
    p: float
    qd: np.ndarray
    cd: np.ndarray
    dqd: np.ndarray
    dcd: np.ndarray
    kw: np.ndarray
    dkw: np.ndarray
    mu: np.ndarray
    S: np.ndarray
    smax: float


@dataclass
class _Solution:
    g: np.ndarray  # full nodal vector
    speed: float
    slope: float  # dv/dp
    dlam: float  # d lambda/dp (Hellmann-Feynman on g: the rounding amplification)
    scale: float  # size of the quotient terms of g
    iterations: int
    noise: float  # Newton's rounding floor: what its last steps changed the speed by, relative to it
    dg: np.ndarray | None = None  # dg/dp, full nodal


def newton(sys_: _System, co: Coefficients, g0: np.ndarray, maxit: int = NEWTON_MAX) -> tuple[np.ndarray, int, float]:
    """Damped Newton from the full nodal vector g0; returns (g, steps, noise):
    ``noise`` is what the last steps changed the speed by, relative to it, once they
    stop contracting (the rounding floor: near the threshold the Jacobian is nearly
    singular, and the residual's rounding, eps times the stiffness terms, is
    amplified by 1/lambda; in a wall layer graded for the Jop law near mu_2 the steps
    carry that rounding as oscillations of ~1e-9 of g that the speed, an integral,
    does not see).  The steps themselves, relative to max g, decide when to stop."""
    gf = g0[sys_.free].copy()
    if sys_.slave is not None:
        gf[sys_.slave] = 0.0
    g = sys_.full(gf)
    F = sys_.residual(g, co)
    prev = prev2 = math.inf  # the last two steps taken
    dv_prev = math.inf  # what the last step changed the speed by
    for it in range(1, maxit + 1):
        solve = sys_.factor(sys_.jacobian(g, co))
        d = solve(F)
        if not np.all(np.isfinite(d)):
            raise ConvergenceError("the steady-flow Newton step is not finite")
        top = float(np.max(np.abs(g)))
        step = float(np.max(np.abs(d)))
        v = abs(float(co.kw @ g))
        dv = abs(float(co.kw @ sys_.full(d))) / v if v > 0 else step / top
        if step <= 1e-15 * top:
            return g, it, dv
        # settled at the rounding floor: a step hardly contracted the next, nor the one
        # before it (where the iteration converges only linearly, a wall layer of the Jop
        # law near mu_2, steps contract by ~1/2 each, 1/4 over two: not a floor)
        if it >= 3 and step > 0.25 * prev and step > 0.5 * prev2 and step <= 1e-6 * top:
            return g, it, max(dv, dv_prev)
        # damping by the natural monotonicity test (Deuflhard): the simplified Newton
        # correction J(g)^-1 F(g - t d) must shrink.  Affine invariant, so it is not
        # misled by the residual's rounding where the terms are large (a wall layer)
        t = 1.0
        while True:
            gn_f = gf - t * d
            gn = sys_.full(gn_f)
            Fn = sys_.residual(gn, co)
            if step <= 1e-6 * top or t < 1e-3:
                break
            bar = float(np.max(np.abs(solve(Fn))))
            if bar <= (1.0 - 0.25 * t) * step:
                break
            t *= 0.5
        prev2, prev, dv_prev = prev, t * step, t * dv
        gf, g, F = gn_f, gn, Fn
    raise ConvergenceError(f"the steady-flow Newton iteration did not converge in {maxit} steps")


def _start(sys_: _System, co: Coefficients):
    """Starting vectors, cheapest first: the local solution S/c where it is positive
    (floored at 1e-3 of its maximum: a super-solution in the bulk), then eps phi
    (the weakly nonlinear solution, phi the ground state: the start near the
    threshold), then the constant super-solution max(S/c)."""
    S_nodes = -co.qd
    ok = co.cd > 0
    local = np.where(ok, S_nodes / np.where(ok, co.cd, 1.0), 0.0)
    top = float(np.max(local))
    if top > 0:
        yield np.maximum(local, 1e-3 * top)
    lam, phi = sys_.ground_state(co)
    if not lam > 0:
        raise DoesNotFlow(f"the discretised problem does not flow at this parameter (growth rate {lam:.3g} <= 0)")
    cubic = float(co.cd @ (phi**3))
    if cubic > 0:
        yield (lam * float(sys_.form.rd @ (phi * phi)) / cubic) * phi
    if top > 0:
        yield np.full(sys_.n, top)


def solve_state(sys_: _System, co: Coefficients, start: np.ndarray | None = None) -> _Solution:
    """The positive steady solution on one discretisation (raises ConvergenceError)."""
    last: Exception | None = None

    def starts():
        if start is not None:
            yield start
        yield from _start(sys_, co)

    for g0 in starts():
        try:
            g, its, noise = newton(sys_, co, g0)
        except ConvergenceError as exc:
            last = exc
            continue
        top = float(np.max(g))
        if not top > 0 or float(np.min(g)) < -1e-8 * top:
            last = ConvergenceError("the steady-flow iteration converged to a solution that is not positive")
            continue
        return _finish(sys_, co, g, its, noise)
    raise last or DoesNotFlow("no start for the steady-flow iteration (the problem does not flow)")


def _finish(sys_: _System, co: Coefficients, g: np.ndarray, its: int, noise: float) -> _Solution:
    speed = float(co.kw @ g)
    # dg/dp from J dg/dp = -dF/dp
    J = sys_.jacobian(g, co)
    Fp = sys_._project((co.dqd * g + co.dcd * g * g)[sys_.free])
    dg = sys_.full(-sys_.solve(J, Fp))
    slope = float(co.kw @ dg + co.dkw @ g)
    g2 = g * g
    wt = float(sys_.form.rd @ g2)
    dlam = float(-co.dqd @ g2) / wt if wt > 0 else math.inf
    frm = sys_.form
    ge = g[frm.idx]
    dgx = (ge @ frm.rule.D.T) / frm.h[:, None]
    kin = float(np.sum(frm.wq * frm.p * dgx * dgx))
    scale = (kin + float(np.abs(co.qd) @ g2)) / wt if wt > 0 else 0.0
    return _Solution(g, speed, slope, dlam, scale, its, noise, dg)


def interpolate(mesh_from: Mesh, values: np.ndarray, mesh_to: Mesh) -> np.ndarray:
    """Full nodal values on ``mesh_to`` (same edges, other degree) of the piecewise
    polynomial with full nodal ``values`` on ``mesh_from``."""
    from ..numerics.sem import _legendre

    R = rule(mesh_from.order)
    c = values[mesh_from.index()] @ R.to_legendre.T  # (E, N+1) Legendre coefficients
    P = _legendre(mesh_from.order, rule(mesh_to.order).x)  # (N+1, M+1)
    out = np.empty(mesh_to.size)
    out[mesh_to.index()] = c @ P
    return out


def tails(mesh: Mesh, g: np.ndarray) -> np.ndarray:
    R = rule(mesh.order)
    c = g[mesh.index()] @ R.to_legendre.T
    top = float(np.max(np.abs(g))) or 1.0
    return np.max(np.abs(c[:, -2:]), axis=1) / top


# ------------------------------------------------------------------ meshes

def design_mesh(ff: FlowFamily, p: float) -> tuple[Mesh, bool, tuple[float, float]]:
    """The mesh (in the solve coordinate), whether its right end is a cut, and the
    physical domain it covers: the linear problem's mesh at lambda = 0 for the
    field at ``p`` (its core is where S >= 0, where the flow lives)."""
    prob = ff.family.problem(p)
    pr = meshing.probe(prob)
    d = meshing.design_flow(prob, pr, ORDER, 1e-12)
    edges = d.mesh.edges
    a = prob.domain[0]
    if ff.surface:
        edges = np.sqrt(np.maximum(edges - a, 0.0))
        edges[0] = 0.0
    mesh = Mesh(edges, ORDER)
    end = float(d.cut) if d.cut is not None else prob.domain[1]
    return mesh, d.cut is not None, (a, end)


@dataclass
class Resolved:
    """A mesh for a FlowFamily and its two discretisations (degrees ORDER and
    ORDER + CHECK), built once and reused for nearby parameters."""

    ff: FlowFamily
    mesh: Mesh
    cut: bool
    domain_used: tuple[float, float]
    designed_for: float
    """The parameter whose field the mesh was designed for."""
    _systems: tuple[_System, _System] | None = None

    @classmethod
    def design(cls, ff: FlowFamily, p: float) -> Resolved:
        mesh, cut, dom = design_mesh(ff, p)
        return cls(ff, mesh, cut, dom, p)

    def systems(self) -> tuple[_System, _System]:
        if self._systems is None:
            self._systems = (_System(self.ff, self.mesh.with_order(ORDER), self.cut),
                             _System(self.ff, self.mesh.with_order(ORDER + CHECK), self.cut))
        return self._systems

    def split(self, which) -> Resolved:
        mesh = self.mesh.split(which)
        if mesh.elements > meshing.MAX_ELEMENTS:
            raise ConvergenceError(f"the steady flow needs more than {meshing.MAX_ELEMENTS} elements")
        return Resolved(self.ff, mesh, self.cut, self.domain_used, self.designed_for)


def steady(ff: FlowFamily, p: float, rtol: float = 1e-10, resolved: Resolved | None = None,
           start: SteadyState | None = None) -> tuple[SteadyState, Resolved]:
    """The steady state at parameter ``p`` (above the threshold): see the module
    docstring.  Returns the state and the mesh it was resolved on (pass it back
    with ``resolved`` to solve nearby parameters on it)."""
    if resolved is None:
        resolved = Resolved.design(ff, p)
    best = (math.inf, 0)  # the smallest relative estimate of the rounds, and its elements
    rises = 0
    for _round in range(ROUNDS):
        coarse_sys, fine_sys = resolved.systems()
        co_c = coarse_sys.coefficients(p)
        g_start = None
        if start is not None and np.array_equal(start.mesh.edges, resolved.mesh.edges):
            g_pred = _solve_values(start)
            if start.tangent is not None:  # the tangent predictor, kept positive
                g_pred = np.maximum(g_pred + (p - start.parameter) * start.tangent, 0.5 * g_pred)
            g_start = interpolate(start.mesh, g_pred, coarse_sys.mesh)
        sc = solve_state(coarse_sys, co_c, g_start)
        bad = np.nonzero(tails(coarse_sys.mesh, sc.g) > TAIL_TOL)[0]
        if bad.size and _round < ROUNDS - 1:
            resolved = resolved.split(bad)
            start = None
            continue
        co_f = fine_sys.coefficients(p)
        sf = solve_state(fine_sys, co_f, interpolate(coarse_sys.mesh, sc.g, fine_sys.mesh))
        state = _state(fine_sys, co_f, sf, abs(sf.speed - sc.speed), resolved)
        floor = em.estimate(0.0, _rounding(fine_sys, sf))
        if not em.meets(floor, state.speed, rtol):
            raise ConvergenceError(
                f"the steady flow cannot reach rtol={rtol:.1e}: so close to the threshold v is ill-conditioned "
                f"(rounding alone gives a relative error of {floor / max(abs(state.speed), 1e-300):.1e}, growing like "
                "1/(distance to the threshold)); ask for a looser rtol, or impose v instead",
                floor / max(abs(state.speed), 1e-300))
        rel = state.speed_error / max(abs(state.speed), 1e-300)
        # two refinements in a row that left the estimate above twice the best are at the
        # wall layer's rounding floor (its stiffness grows with the splits): stop, and say
        # what the best mesh attained
        rises = rises + 1 if rel > 2.0 * best[0] else 0
        worse = rises >= 2
        if em.meets(state.speed_error, state.speed, rtol) or _round == ROUNDS - 1 or worse:
            if not em.meets(state.speed_error, state.speed, rtol):
                lo, where = min(best, (rel, resolved.mesh.elements))
                why = "; refining raises the rounding floor of the wall layer): ask for a looser rtol" if worse else ")"
                raise ConvergenceError(f"the steady flow did not reach rtol={rtol:.1e} (estimated relative error "
                                       f"{lo:.1e} at best, on {where} elements{why}", lo)
            return state, resolved
        best = min(best, (rel, resolved.mesh.elements))
        worst = np.argsort(tails(fine_sys.mesh, sf.g))[-max(1, resolved.mesh.elements // 4):]
        resolved = resolved.split(worst)
        start = None
    raise ConvergenceError("the steady flow could not be resolved")


def _solve_values(state: SteadyState) -> np.ndarray:
    out = np.empty(state.mesh.size)
    out[state.mesh.index()] = state.g
    return out


def _rounding(sys_: _System, sol: _Solution) -> float:
    """The rounding part of the speed's error: the quotient's rounding amplified by
    the conditioning near the threshold (dv/dp over dlambda/dp), plus the speed's
    own.  Refining the mesh does not lower it."""
    n = sys_.form.unknowns
    round_lam = em.rounding_quotient(sol.scale, n, 1.0)
    amplified = abs(sol.slope) * round_lam / abs(sol.dlam) if sol.dlam else math.inf
    return amplified + em.rounding_quotient(abs(sol.speed), n)


def _state(sys_: _System, co: Coefficients, sol: _Solution, difference: float, res: Resolved,
           parameter_error: float = 0.0) -> SteadyState:
    n = sys_.form.unknowns
    noise = sol.noise * abs(sol.speed)
    err = em.estimate(difference + noise, _rounding(sys_, sol))
    g = sol.g[sys_.mesh.index()]
    return SteadyState(co.p, parameter_error, sol.speed, err, sol.slope, sys_.x.copy(), g, co.mu * g, sys_.mesh,
                       sys_.jac.copy(), n, sys_.mesh.elements, sol.iterations, res.domain_used, sol.dg)


def onset(ff: FlowFamily, p_c: float, resolved: Resolved | None = None) -> tuple[float, float]:
    """The weakly nonlinear onset slope dv/dp at the threshold p_c and its error
    (two degrees): v ~ (p - p_c) lambda'(p_c) <phi, phi> / <c phi, phi^2> int k mu phi."""
    if resolved is None:
        resolved = Resolved.design(ff, p_c)
    vals = []
    phi: np.ndarray | None = None
    prev_mesh: Mesh | None = None
    for sys_ in resolved.systems():
        co = sys_.coefficients(p_c)
        start = None if phi is None or prev_mesh is None else interpolate(prev_mesh, phi, sys_.mesh)
        _, phi = sys_.ground_state(co, near=0.0, start=start)  # lambda = 0 at the threshold
        prev_mesh = sys_.mesh
        p2 = phi * phi
        dlam = float(-co.dqd @ p2) / float(sys_.form.rd @ p2)
        vals.append(dlam * float(sys_.form.rd @ p2) / float(co.cd @ (p2 * phi)) * float(co.kw @ phi))
    return vals[1], em.estimate(abs(vals[1] - vals[0]), em.rounding_quotient(vals[1], resolved.mesh.size))


def bordered(sys_: _System, target: float, g0: np.ndarray, p0: float, p_lo: float, p_hi: float,
             maxit: int = 60) -> tuple[np.ndarray, float, int, float]:
    """Newton on (g, p) together for F(g, p) = 0, v(g, p) = target (the bordered
    system, by its Schur complement: J a = F, J b = dF/dp, then the step in p
    from the speed equation); p kept inside (p_lo, p_hi).  Returns (g, p,
    steps, noise): ``noise`` is the size of the last steps in p, relative to p, once
    they stop contracting (as :func:`newton`'s in the speed: g's own steps, which
    decide when to stop, carry oscillations the speed's integral does not see)."""
    gf = g0[sys_.free].copy()
    if sys_.slave is not None:
        gf[sys_.slave] = 0.0
    g, p = sys_.full(gf), p0
    prev = prev2 = math.inf  # the last two steps taken
    stalls, worst, worst_p = 0, 0.0, 0.0
    dp_prev = math.inf  # the last step in p, relative to p
    for it in range(1, maxit + 1):
        co = sys_.coefficients(p)
        F = sys_.residual(g, co)
        Fp = sys_._project((co.dqd * g + co.dcd * g * g)[sys_.free])
        kwf = sys_._project(co.kw[sys_.free])
        V = float(co.kw @ g) - target
        Vp = float(co.dkw @ g)
        solve = sys_.factor(sys_.jacobian(g, co))
        a = solve(F)
        b = solve(Fp)
        den = Vp - float(kwf @ b)
        if not (np.isfinite(den) and den != 0 and np.all(np.isfinite(a))):
            raise ConvergenceError("the imposed-speed Newton iteration broke down")
        dp = -(V - float(kwf @ a)) / den
        d = a + b * dp  # the step is -d in g, +dp in p
        t = 1.0
        while not p_lo < p + t * dp <= p_hi and t > 1e-6:
            t *= 0.5
        # towards a singular end of the law (Jop: S ~ 1/(mu_2 - mu)) close the gap to p_hi by at most
        # a factor 10 a step, and keep the fluidity where it is large from dropping below a tenth of itself
        if dp > 0 and p + t * dp > p_hi - 0.1 * (p_hi - p):
            t = min(t, 0.9 * (p_hi - p) / dp)
        top = float(np.max(np.abs(g)))
        big = (gf > 1e-6 * top) & (d > 0)
        if big.any():
            t = min(t, float(np.min(0.9 * gf[big] / d[big])))
        pstep = abs(t * dp) / max(abs(p), 1e-300)
        step = max(t * float(np.max(np.abs(d))) / top, pstep)
        gf = gf - t * d
        p = p + t * dp
        g = sys_.full(gf)
        if step <= 1e-15:
            return g, p, it, pstep
        # as in :func:`newton`: a floor is where steps hardly contract the next, nor the one before
        # (the iteration converges linearly, by ~1/2 a step, in a wall layer of the Jop law near mu_2)
        flat = step > 0.25 * prev and step > 0.5 * prev2
        if it >= 3 and flat and step <= 1e-7:
            return g, p, it, max(pstep, dp_prev)
        # steps that no longer contract, several times over, are the rounding floor (a wall layer of the
        # Jop law near mu_2 amplifies it): stop there and report it as the noise, which the estimate carries
        stalls = stalls + 1 if flat and t == 1.0 else 0
        worst = max(worst, step) if stalls else 0.0
        worst_p = max(worst_p, pstep, dp_prev) if stalls else 0.0
        if stalls >= 4 and worst <= 1e-4:
            return g, p, it, worst_p
        prev2, prev, dp_prev = prev, step, pstep
    raise ConvergenceError(f"the imposed-speed Newton iteration did not converge in {maxit} steps")


REDESIGN = 0.1
""":func:`at_speed` designs the mesh again for the parameter it found when the one it
used was made for a parameter further from it than this fraction of its distance to
the threshold or to the largest parameter (a law's pole: the wall grading follows
the distance to it)."""


def _made_elsewhere(resolved: Resolved, q: float, p_c: float, p_max: float) -> bool:
    """Whether the mesh was made for a field other than q's (p_max, or twice a guess):
    one graded for a law's pole at mu_max carries its stiffness, and its rounding
    (measured: residuals 1e-5, steps of 1e-6 of g at random, glass beads), into
    states far from there; one made for q does not."""
    return abs(resolved.designed_for - q) > REDESIGN * min(q - p_c, p_max - q)


class DoesNotFlow(ConvergenceError):
    """The discretised problem has no positive steady state at this parameter
    (its growth rate is not positive: at or below the threshold)."""


class _Redesign(ConvergenceError):
    """The mesh does not carry the state at ``p`` (it was made for another parameter)."""

    def __init__(self, p: float):
        super().__init__(f"the steady state at parameter {p:.6g} is not resolved on this mesh")
        self.p = p


def _approach(sys_: _System, target: float, p: float, p_lo: float, p_hi: float,
              close: float = 1e-2) -> tuple[np.ndarray, float]:
    """Safeguarded Newton on p with full steady solves (robust from afar), until
    the speed is within ``close`` of ``target``: (g, p) to start :func:`bordered`."""
    from ..errors import NoFlowError

    lo, hi = p_lo, p_hi
    g = None
    reached_top = False
    for _ in range(200):
        try:
            sol = solve_state(sys_, sys_.coefficients(p), g)
        except ConvergenceError as exc:
            raise _Redesign(p) from exc  # a mesh made for another parameter: the caller makes one for p
        g = sol.g
        if abs(sol.speed - target) <= close * target:
            return g, p
        if sol.speed > target:
            hi = p
        else:
            lo = p
            if p >= p_hi:
                reached_top = True
                break
        new = p + (target - sol.speed) / sol.slope if sol.slope > 0 else math.nan
        if not lo < new < hi:
            new = 0.5 * (lo + hi) if hi < p_hi or sol.speed > target else min(p_hi, lo + 2 * (lo - p_lo))
        p = new
    if reached_top:
        raise NoFlowError(f"the speed {target:g} is not reached below the largest allowed parameter ({p_hi:.6g}, "
                          f"where the speed is {sol.speed:.6g})", sol.speed)
    raise ConvergenceError("the imposed-speed iteration did not approach its target")


def _approach_here(sys_: _System, target: float, p: float, p_lo: float, p_hi: float, close: float, last: bool
                   ) -> tuple[tuple[np.ndarray, float] | None, float]:
    """(:func:`_approach`'s (g, p), nan), or (None, the parameter to make a mesh for) where
    this mesh does not carry the state; on the ``last`` round that is a ConvergenceError."""
    try:
        return _approach(sys_, target, p, p_lo, p_hi, close), math.nan
    except _Redesign as exc:
        if last:
            raise ConvergenceError(str(exc)) from None
        return None, exc.p


def at_speed(ff: FlowFamily, target: float, p_c: float, p_max: float, rtol: float = 1e-10,
             resolved: Resolved | None = None, start: SteadyState | None = None,
             p_guess: float | None = None) -> tuple[SteadyState, Resolved]:
    """The steady state whose speed is ``target``, p in (p_c, p_max]: bordered
    Newton at degree ORDER from ``start`` (a nearby state on the same mesh) or
    from the state at ``p_guess``, then at ORDER + CHECK from there; the
    estimate on p is SAFETY * (|p_fine - p_coarse| + rounding)."""
    from ..errors import NoFlowError

    if resolved is None:
        resolved = Resolved.design(ff, p_max if p_guess is None else min(p_max, p_c + 2 * (p_guess - p_c)))
    floor = p_c + 1e-15 * max(abs(p_c), 1.0)
    redesigned = False

    def made_for(q: float) -> tuple[Resolved, None, float]:  # (resolved, start, p_guess) of a fresh mesh for q
        return Resolved.design(ff, q), None, q

    for _round in range(ROUNDS):
        coarse, fine = resolved.systems()
        same = start is not None and np.array_equal(start.mesh.edges, resolved.mesh.edges)
        if same:
            assert start is not None
            p0 = start.parameter + (target - start.speed) / start.slope if start.slope > 0 else start.parameter
            p0 = min(max(p0, 0.5 * (floor + start.parameter)), p_max)
            g_pred = _solve_values(start)
            if start.tangent is not None:  # the tangent predictor, kept positive
                g_pred = np.maximum(g_pred + (p0 - start.parameter) * start.tangent, 0.5 * g_pred)
            g0 = interpolate(start.mesh, g_pred, coarse.mesh)
        else:
            p0 = min(max(p_guess if p_guess is not None else p_c + 0.01 * (p_max - p_c), floor), p_max)
            got, elsewhere = _approach_here(coarse, target, p0, p_c, p_max, 1e-2, _round == ROUNDS - 1)
            if got is None:
                resolved, start, p_guess = made_for(elsewhere)
                continue
            g0, p0 = got

        may_redesign = not redesigned and _round < ROUNDS - 1
        try:
            g, p, its, noise = bordered(coarse, target, g0, p0, p_c, p_max)
        except ConvergenceError:
            if may_redesign and _made_elsewhere(resolved, p0, p_c, p_max):
                (resolved, start, p_guess), redesigned = made_for(p0), True
                continue
            got, elsewhere = _approach_here(coarse, target, p0, p_c, p_max, 1e-6, _round == ROUNDS - 1)
            if got is None:
                resolved, start, p_guess = made_for(elsewhere)
                continue
            g0, p0 = got
            g, p, its, noise = bordered(coarse, target, g0, p0, p_c, p_max)
        if p >= p_max * (1 - 1e-12) and float(coarse.coefficients(p_max).kw @ g) < target * (1 - 1e-9):
            reached = float(coarse.coefficients(p_max).kw @ g)
            raise NoFlowError(f"the speed {target:g} is not reached below the largest allowed parameter "
                              f"({p_max:.6g}, where the speed is {reached:.6g})", reached)
        noisy = not em.meets(em.estimate(noise * abs(p), 0.0), p, rtol)
        if may_redesign and noisy and _made_elsewhere(resolved, p, p_c, p_max):
            (resolved, start, p_guess), redesigned = made_for(p), True
            continue
        bad = np.nonzero(tails(coarse.mesh, g) > TAIL_TOL)[0]
        if bad.size and _round < ROUNDS - 1:
            resolved, start = resolved.split(bad), None
            p_guess = p
            continue
        gF, pF, itsF, noiseF = bordered(fine, target, interpolate(coarse.mesh, g, fine.mesh), p, p_c, p_max)
        co = fine.coefficients(pF)
        sol = _finish(fine, co, gF, itsF, noiseF)
        n = fine.form.unknowns
        round_p = em.rounding_quotient(sol.scale, n, 1.0) / abs(sol.dlam) if sol.dlam else math.inf
        err_p = em.estimate(abs(pF - p) + noiseF * abs(pF), round_p)
        state = _state(fine, co, sol, 0.0, resolved, err_p)
        state = SteadyState(state.parameter, err_p, target, 0.0, state.slope, state.x, state.g, state.shear_rate,
                            state.mesh, state.jacobian, state.resolution, state.elements, its + itsF,
                            state.domain_used, state.tangent)
        if em.meets(err_p, pF, rtol) or _round == ROUNDS - 1:
            if not em.meets(err_p, pF, rtol):
                raise ConvergenceError(f"the imposed speed's parameter did not reach rtol={rtol:.1e} (estimated "
                                       f"relative error {err_p / max(abs(pF), 1e-300):.1e})", err_p / max(abs(pF), 1e-300))
            return state, resolved
        if may_redesign and _made_elsewhere(resolved, pF, p_c, p_max):  # its rounding, not its resolution
            (resolved, start, p_guess), redesigned = made_for(pF), True
            continue
        worst = np.argsort(tails(fine.mesh, gF))[-max(1, resolved.mesh.elements // 4):]
        resolved, start, p_guess = resolved.split(worst), None, pF
    raise ConvergenceError("the imposed-speed steady flow could not be resolved")
