"""Phase grids: the configurations' own row routes (a pencil in the natural
coordinate, one mesh per size row) against growth rates made by another method
(tests/data/growth.csv: the thesis' closed forms with mu_s shifted by lambda, in
mpmath; make_growth_references.py) and against the generic solver."""

import functools
import math

import numpy as np
import pytest
from conftest import DATA, Check

import flowthreshold as ft
from flowthreshold import configurations
from flowthreshold.materials import DISKS
from flowthreshold.numerics.pencil import family_row, stack_row
from flowthreshold.numerics.sem import DIRICHLET, NATURAL, Form, FormFamily, FormStack, Mesh, element_nodes
from flowthreshold.stability.solver import growth_rates


def _growth_rows():
    import csv

    with (DATA / "growth.csv").open() as fh:
        return list(csv.DictReader(fh))


GROWTH = _growth_rows()


@pytest.mark.parametrize("config", ["annular", "shear-gravity", "chute"])
@pytest.mark.parametrize("bc", ["neumann", "dirichlet"])
def test_phase_rows_match_the_closed_form_growth_rates(config, bc):
    rows = [r for r in GROWTH if r["configuration"] == config and r["bc"] == bc]
    sizes = sorted({float(r["size"]) for r in rows})
    assert len(rows) >= 10 and sizes[0] <= 20 and sizes[-1] >= 1000  # see the script for what it leaves out
    mat = DISKS.with_overrides(mu_s=float(rows[0]["mu_s"]), A=float(rows[0]["A"]))
    chk = Check(1e-12)
    pencil = 0
    for size in sizes:
        sub = [r for r in rows if float(r["size"]) == size]
        mus = [float(r["mu_wall"]) for r in sub]
        P = ft.phase(config, mus, [size], mat, bc=bc)
        for j, r in enumerate(sub):
            ref = float(r["growth_rate"])
            chk((config, bc, size, mus[j], P.method[0][j]), float(P.growth_rate[0, j]),
                float(P.growth_rate_error[0, j]), ref)
            pencil += P.method[0][j] == "pencil"
            assert bool(P.flows[0, j]) == (ref > 0)
    worst, ratio = chk.done()
    assert worst <= 1e-12 and ratio <= 1 / 3
    assert pencil >= 0.75 * len(rows)  # the row route carries the grid; the rest is the generic solver's


@pytest.mark.parametrize("config", ["annular", "shear-gravity", "chute"])
@pytest.mark.parametrize("bc", ["neumann", "dirichlet"])
@pytest.mark.parametrize("size", [1.0, 3.0, 1e4, 1e5])
def test_pencil_rows_agree_with_the_generic_solver(config, bc, size):
    """At sizes and stress ratios beyond the reference table (mu_w from below mu_s to
    3 mu_s): the two routes share no mesh, coordinate or cut.  At R = 1 the annular
    modes of the small mu_w are weakly bound (mu_s + lambda ~ 1e-4): the row route
    leaves them to the generic solver."""
    cfg = configurations.get(config)
    walls = cfg.walls(bc, None, None, size)
    mus = np.array([0.1, 0.27, 0.2721, 0.3, 0.45, 0.8])
    own = cfg.growth_rates(mus, size, DISKS, walls, 1e-8)
    assert own is not None
    lam, err, n = own
    assert n > 0 and np.sum(np.isfinite(lam)) >= (2 if size < 3 else 6)
    ref = growth_rates([cfg.problem(float(m), size, DISKS, walls) for m in mus], 1e-11)
    _agree(mus, lam, err, ref, DISKS.mu_s)


def _agree(mus, lam, err, ref, mu_s):
    """Every point the row route answered agrees with the generic solver within
    estimate/3 + the generic estimate, and its estimate meets 1e-8."""
    for j, r in enumerate(ref):
        if not np.isfinite(lam[j]):
            continue
        assert not isinstance(r, Exception), (mus[j], r)
        d = abs(lam[j] - r.growth_rate)
        assert d <= err[j] / 3 + r.error_estimate, (mus[j], lam[j], r.growth_rate, err[j])
        assert err[j] <= 1e-8 * max(abs(lam[j]), mu_s)


@pytest.mark.parametrize("config", ["annular", "shear-gravity", "chute"])
@pytest.mark.parametrize("bc", ["neumann", "dirichlet"])
@pytest.mark.parametrize("size", [1.0, 4.0, 60.0, 1e4])
def test_jop_law_rows_agree_with_the_generic_solver(config, bc, size):
    """Glass beads (the source not affine in mu): the row route continues the
    eigenpair along mu_w with the potential formed afresh per point; against the
    generic solver from below mu_s to within 1e-3 of mu_2 (whose pole sits just
    beyond the wall there)."""
    from flowthreshold import GLASS_BEADS

    cfg = configurations.get(config)
    walls = cfg.walls(bc, None, None, size)
    mus = np.array([0.2, 0.3819, 0.4, 0.5, 0.6, 0.643])
    own = cfg.growth_rates(mus, size, GLASS_BEADS, walls, 1e-8)
    ref = growth_rates([cfg.problem(float(m), size, GLASS_BEADS, walls) for m in mus], 1e-11)
    if own is None:  # only where every mode hugs the continuum edge S(0) (annulus, Dirichlet, R = 1)
        s_far = GLASS_BEADS.law.source(0.0)
        got = [r.growth_rate for r in ref if not isinstance(r, Exception)]
        assert (config, bc, size) == ("annular", "dirichlet", 1.0) and len(got) >= 4
        assert all(0 <= g - s_far < 1e-3 * abs(s_far) for g in got)
        return
    lam, err, n = own
    assert n > 0 and np.sum(np.isfinite(lam)) >= 4
    _agree(mus, lam, err, ref, GLASS_BEADS.mu_s)


@pytest.mark.parametrize("config", ["annular", "shear-gravity"])
def test_the_row_cut_is_where_the_wkb_exponent_reaches_its_target(config):
    """cut_from inverts the WKB decay integral in closed form; here the integral is
    done by quadrature instead."""
    from scipy.integrate import quad

    from flowthreshold.configurations.semi_infinite import CUT_DECAY

    cfg = configurations.get(config)
    for size in (0.5, 5.0, 200.0, 1e5):
        P = size / DISKS.A
        for a, mw in ((0.272, 0.3), (0.001, 0.5), (0.2, 0.21), (0.27, 0.5)):
            U = float(cfg.cut_from(size, DISKS, a, mw))
            if config == "annular":  # -g'' + P^2 (a e^{2u} - mu_w) g = 0
                ut = 0.5 * math.log(mw / a)
                def k(u, P=P, a=a, mw=mw):
                    return P * math.sqrt(max(a * math.exp(2 * u) - mw, 0.0))
            else:  # -(e^{-u} g')' + L^2 (a e^u - mu_w) g = 0
                ut = math.log(mw / a)
                def k(u, P=P, a=a, mw=mw):
                    return P * math.sqrt(max(a * math.exp(u) - mw, 0.0) * math.exp(u))
            assert U > ut
            assert quad(k, ut, U, limit=200)[0] == pytest.approx(CUT_DECAY, rel=1e-9)
    # sizes, a and mu_w broadcast together (the size family's cuts in one call)
    sizes, a, mw = np.array([0.5, 5.0, 200.0, 1e5]), np.array([0.272, 0.001, 0.2, 0.27]), np.array([0.3, 0.5, 0.21, 0.5])
    one = [float(cfg.cut_from(float(s), DISKS, float(x), float(m))) for s, x, m in zip(sizes, a, mw, strict=True)]
    assert np.allclose(cfg.cut_from(sizes, DISKS, a, mw), one, rtol=1e-12, atol=0)


def test_a_weakly_bound_point_is_left_to_the_generic_solver_and_says_so():
    """Annular, Dirichlet, R = 1: at mu_w = 0.28 lambda sits 3e-5 above the continuum
    edge -mu_s (its mode reaches far out); the row route leaves it."""
    P = ft.phase("annular", [0.28, 0.5], [1.0], bc="dirichlet")
    assert P.method[0] == ("eigen", "pencil")
    assert -DISKS.mu_s < P.growth_rate[0, 0] < -DISKS.mu_s + 1e-3
    rec = P.to_records()
    assert [r["method"] for r in rec] == ["eigen", "pencil"]


def test_uniform_layers_say_closed_and_configurations_without_a_row_route_say_eigen():
    assert set(ft.phase("incline", [0.3, 0.5], [5.0, 50.0]).method[0]) == {"closed"}
    P = ft.phase("annular", [0.3, 0.5], [20.0], outer_radius=40.0)
    assert P.method == (("eigen", "eigen"),)


def test_family_quotients_are_the_member_forms_quotients():
    m = Mesh(np.array([0.0, 0.4, 1.3, 3.0]), 9)
    x = m.element_nodes()
    base = Form(m, 1.0 + x, 0.3 * x * x, np.exp(-x), NATURAL, NATURAL)
    fam = FormFamily(base, 1.0 / (1.0 + x))
    t = np.array([-0.5, 0.0, 0.7])
    rng = np.random.default_rng(1)
    X = rng.standard_normal((3, fam.unknowns))
    vals, scales = fam.quotients(t, X)
    for k in range(3):
        v, s = fam.member(float(t[k])).quotient(base.full(X[k]))
        assert vals[k] == pytest.approx(v, rel=1e-14)
        assert scales[k] == pytest.approx(s, rel=1e-14)


def test_family_row_is_the_lowest_eigenvalue_of_each_member():
    """Against dense generalized eigensolves of every member (scipy.linalg.eigh)."""
    import scipy.linalg as sla

    m = Mesh(np.array([0.0, 0.5, 1.5, 4.0]), 10)

    def make(mesh):
        x = mesh.element_nodes()
        return Form(mesh, 1.0, x * x, 1.0 + 0.1 * x, NATURAL, NATURAL), np.exp(-x)

    t = np.linspace(-1.0, 3.0, 9)[::-1]  # any order
    row = family_row(make, m, 10, 16, t)
    for k, tk in enumerate(t):
        frm, b = make(m.with_order(16))
        member = FormFamily(frm, b).member(float(tk))
        ref = sla.eigh(member.dense(), np.diag(member.mass()), eigvals_only=True)[0]
        assert row.value[k] == pytest.approx(ref, abs=1e-12 * row.scale[k])
        assert row.error[k] < 1e-10


def _stack(p_const: bool):
    """Three members of one structure (4 elements, degree 9), each its own mesh."""
    edges = np.array([[0.0, 0.3, 1.0, 2.2, 4.0], [0.0, 0.1, 0.5, 1.5, 3.0], [0.0, 0.5, 1.2, 2.0, 5.0]])
    x = element_nodes(edges, 9)
    size = np.array([1.0, 2.0, 3.5])[:, None, None]
    p = 1.7 if p_const else 1.0 + 0.2 * x
    return edges, x, FormStack(edges, 9, p, size * x * x, np.exp(-0.3 * x), NATURAL, DIRICHLET), p, size


@pytest.mark.parametrize("p_const", [True, False])
def test_stack_members_are_the_forms_on_their_own_meshes(p_const):
    """Each member's banded matrix, weight, quotients and coarsening are those of the
    Form built alone on its mesh (the stack assembles all at once)."""
    edges, x, st, p, size = _stack(p_const)
    rng = np.random.default_rng(3)
    X = rng.standard_normal((3, st.unknowns))
    vals, scales = st.quotients(np.arange(3), X)
    coarse = st.coarsened(X, 5)
    for j in range(3):
        alone = Form(Mesh(edges[j], 9), p if p_const else p[j], (size * x * x)[j], np.exp(-0.3 * x[j]), NATURAL,
                     DIRICHLET)
        ab = st.banded_at(j)
        assert np.max(np.abs(ab - alone.banded())) <= 1e-14 * np.max(np.abs(ab))
        assert np.max(np.abs(st.mass_at(j) - alone.mass())) <= 1e-15 * np.max(alone.mass())
        v, sc = alone.quotient(alone.full(X[j]))
        assert vals[j] == pytest.approx(v, rel=1e-13) and scales[j] == pytest.approx(sc, rel=1e-13)
        assert np.max(np.abs(coarse[j] - alone.coarsened(X[j], 5))) < 1e-13
        assert st.grading(np.array([j]))[0] == pytest.approx(alone.mesh.grading(), rel=1e-15)


def test_stack_row_is_the_lowest_eigenvalue_of_each_member():
    """Continued along the stack against a dense generalized eigensolve of each member."""
    import scipy.linalg as sla

    edges, x, st, p, size = _stack(False)
    row = stack_row(st, size.ravel(), 6, power=1.0)
    for j in range(3):
        member = st.member_at(j)
        ref = sla.eigh(member.dense(), np.diag(member.mass()), eigvals_only=True)[0]
        assert row.value[j] == pytest.approx(ref, abs=1e-12 * row.scale[j])
        assert 0 < row.error[j] < 1e-3 * abs(row.value[j])


def test_interpolant_at_reproduces_the_piecewise_polynomial_and_is_zero_beyond():
    from flowthreshold.numerics.sem import interpolant_at

    m = Mesh(np.array([0.0, 0.3, 1.1, 2.0]), 7)
    f = np.polynomial.Polynomial([0.2, -1.0, 0.4, 0.3, -0.05, 0.01, 0.002, -0.001])  # degree 7: exact per element
    g = f(m.nodes())
    x = np.array([0.0, 0.01, 0.3, 0.77, 1.5, 2.0, 2.5])
    got = interpolant_at(m.edges, 7, g, x)
    assert np.max(np.abs(got[:-1] - f(x[:-1]))) < 1e-13 and got[-1] == 0.0


def test_a_stack_continued_from_another_structure_gives_the_same_eigenvalues(monkeypatch):
    """The second stack's sweep started from the first's vector carried to its nodes
    (pencil.start_from), with no eigensolve, gives the values of a sweep started by a
    bracketed solve."""
    from flowthreshold.numerics import pencil
    from flowthreshold.numerics.pencil import start_from

    edges, x, st, p, size = _stack(False)
    row = stack_row(st, size.ravel(), 6, power=1.0)
    other_edges = np.array([[0.0, 0.2, 0.6, 1.0, 1.4, 3.0], [0.0, 0.25, 0.7, 1.2, 1.6, 3.2]])  # 5 elements
    xo = element_nodes(other_edges, 9)
    so = np.array([0.8, 0.6])[:, None, None]  # below the first stack's sizes: swept downwards
    other = FormStack(other_edges, 9, 1.0 + 0.2 * xo, so * xo * xo, np.exp(-0.3 * xo), NATURAL, DIRICHLET)
    start = start_from(st, row, size.ravel(), other)
    assert start is not None and start.vector.shape == (other.unknowns,)
    alone = stack_row(other, so.ravel(), 6, power=1.0, first_upper=10.0)

    def no_eigensolve(*args, **kwargs):
        raise AssertionError("the carried start was not continued")

    monkeypatch.setattr(pencil, "lowest_inverse", no_eigensolve)
    monkeypatch.setattr(pencil, "lowest_polished", no_eigensolve)
    carried = stack_row(other, so.ravel(), 6, power=1.0, start=start)
    assert np.max(np.abs(carried.value - alone.value) / carried.scale) < 1e-13


def test_coarsening_is_the_interpolant_at_the_coarse_degree():
    """A polynomial of the coarse degree is kept (to rounding); a higher one is replaced
    by its interpolant at the coarse LGL points (checked at those points); the
    element ends are kept exactly, so the vector stays continuous."""
    from flowthreshold.numerics.sem import coarsening, rule

    C = coarsening(16, 10)
    x16, x10 = rule(16).x, rule(10).x
    low = np.polynomial.legendre.Legendre([0.3, -1.0, 0.5, 0.0, 0.2, 0.0, 0.0, 0.1, 0.0, 0.0, 0.05])
    assert np.max(np.abs(C @ low(x16) - low(x16))) < 1e-13
    high = np.cos(3.0 * x16)
    back = np.polynomial.legendre.Legendre.fit(x16, C @ high, 10)  # the degree-10 polynomial C gives
    assert np.max(np.abs(back(x10) - np.cos(3.0 * x10))) < 1e-12
    assert np.max(np.abs(C @ high - high)) > 1e-9  # not the identity
    assert (C[0] == np.eye(17)[0]).all() and (C[-1] == np.eye(17)[-1]).all()


@pytest.mark.parametrize("bc", ["neumann", "dirichlet"])
def test_coarse_difference_bounds_the_coarse_space(bc):
    """The interpolant's quotient is at least the lowest eigenvalue of the coarse space
    under the fine quadrature (min-max: a Galerkin solve on the coarse Lagrange basis
    written on the fine nodes, scipy.linalg.eigh); the difference is of the size of a
    coarse solve's own (its own quadrature) and bounds the fine value's actual error
    (against a degree-30 solve)."""
    import scipy.linalg as sla

    from flowthreshold.numerics.pencil import coarse_difference
    from flowthreshold.numerics.sem import DIRICHLET, lowest_standard, rule

    end = NATURAL if bc == "neumann" else DIRICHLET
    edges = np.array([0.0, 0.7, 2.0, 5.0])

    def make(order):
        m = Mesh(edges, order)
        x = m.element_nodes()
        return Form(m, 1.0, 40.0 * np.expm1(0.5 * x), 1.0, end, DIRICHLET)

    f = make(12)
    fine = lowest_standard(f)
    exact = lowest_standard(make(30)).value
    for coarse in (6, 8, 10):
        # the coarse Lagrange basis on the fine nodes, element by element
        xc, xf = rule(coarse).x, rule(12).x
        lag = np.array([np.polynomial.Polynomial.fit(xc, np.eye(coarse + 1)[k], coarse)(xf)
                        for k in range(coarse + 1)]).T
        mc = Mesh(edges, coarse)
        B = np.zeros((f.mesh.size, mc.size))
        for e in range(3):
            B[f.idx[e][:, None], mc.index()[e][None, :]] = lag
        keep = np.ones(mc.size, bool)
        keep[-1] = False
        keep[0] = bc == "neumann"
        B = B[np.ix_(f.free, keep)]
        in_space = sla.eigh(B.T @ f.dense() @ B, B.T @ np.diag(f.mass()) @ B, eigvals_only=True)[0]
        diff = coarse_difference(f, fine.vector, fine.value, coarse)
        assert diff >= in_space - fine.value - 1e-12 * fine.scale
        assert in_space - fine.value > 0.0
        solved = abs(lowest_standard(make(coarse)).value - fine.value)
        assert solved / 30.0 < diff < 30.0 * solved
        assert abs(fine.value - exact) <= diff


def _graded_form(bc: str) -> Form:
    from flowthreshold.numerics import sem

    end = NATURAL if bc == "neumann" else sem.DIRICHLET
    m = Mesh(np.array([0.0, 0.01, 0.05, 0.3, 1.5, 6.0]), 12)
    x = m.element_nodes()
    return Form(m, 1.0 + 0.2 * x, 30.0 * np.expm1(0.4 * x), 2.0 + np.sin(x), end, sem.DIRICHLET)


@functools.cache
def _lowest_of_the_dense_pencil(bc: str) -> float:
    """The lowest eigenvalue of the discrete pencil (K, diag M) in mpmath at 30 digits
    (M^-1/2 K M^-1/2, mpmath.eigsy): scipy.linalg.eigh of this graded pencil is itself
    only good to ~2e-12 (measured: 1.8e-12 off, the symmetric scaled eigvalsh 3.3e-12)."""
    import mpmath as mp

    f = _graded_form(bc)
    K, M = f.dense(), f.mass()
    with mp.workdps(30):
        n = K.shape[0]
        root = [mp.sqrt(mp.mpf(float(v))) for v in M]
        S = mp.matrix(n)
        for i in range(n):
            for j in range(n):
                S[i, j] = mp.mpf(float(K[i, j])) / (root[i] * root[j])
        return float(min(mp.eigsy(S, eigvals_only=True)))


@pytest.mark.parametrize("fraction", [0.85, 1.5])  # 1.5: the first shift fails, bisection takes over
@pytest.mark.parametrize("bc", ["neumann", "dirichlet"])
def test_lowest_inverse_is_the_lowest_eigenvalue(bc, fraction, monkeypatch):
    """Against the dense pencil's lowest eigenvalue in mpmath, on a graded mesh."""
    from flowthreshold.numerics import sem

    monkeypatch.setattr(sem, "SHIFT_FRACTION", fraction)
    ref = _lowest_of_the_dense_pencil(bc)
    got = sem.lowest_inverse(_graded_form(bc), upper=10.0 * ref)
    assert got.value == pytest.approx(ref, rel=1e-12)
    assert sem.nodeless(got.vector)


def test_polishing_repairs_an_eigensolver_pair_and_refuses_another():
    """A weakly confining potential on a graded mesh: the symmetric eigensolver's pair
    is off by ~1e-9 (relative, measured) and one step from just below repairs it
    (against certified inverse iteration); the second eigenpair is refused (no factor
    exists just below it)."""
    import scipy.linalg as sla

    from flowthreshold.numerics import sem

    m = Mesh(sem.geometric_edges(1e-2, 12.0), 28)
    x = m.element_nodes()
    f = Form(m, np.exp(-x), 1e-6 * np.expm1(x), 1e-6, NATURAL, sem.DIRICHLET)
    exact = sem.lowest_inverse(f, 1e9).value
    raw = sem.lowest_standard(f)
    pol = sem.polished(f, raw)
    assert abs(raw.value - exact) > 1e-12 * exact  # the failure polishing is for
    assert pol is not None and abs(pol.value - exact) <= 1e-14 * exact
    vals, vecs = sla.eigh(f.dense(), np.diag(f.mass()))
    second = sem.Eigen(float(vals[1]), raw.scale, f.full(vecs[:, 1]), (), f.unknowns)
    assert sem.polished(f, second) is None


@pytest.mark.parametrize("p_const", [True, False])
def test_banded_stiffness_is_the_dense_one(p_const):
    """The gathered banded storage against the dense assembly, for a constant p (the
    scaled unit block) and a variable one; and the two blocks agree where p is 1."""
    m = Mesh(np.array([0.0, 0.2, 0.9, 2.0]), 7)
    x = m.element_nodes()
    p = 1.0 if p_const else 1.0 + x * x
    f = Form(m, p, x, 1.0, NATURAL, NATURAL)
    A, ab = f.dense(), f.banded()
    n = A.shape[0]
    B = np.zeros_like(A)
    for d in range(ab.shape[0]):
        B[np.arange(d, n), np.arange(n - d)] = ab[d, : n - d]
    B = B + np.tril(B, -1).T
    assert np.max(np.abs(A - B)) <= 1e-14 * np.max(np.abs(A))
    if p_const:
        general = Form(m, np.ones_like(x), x, 1.0, NATURAL, NATURAL)
        assert np.max(np.abs(general.Ke - f.Ke)) <= 1e-13 * np.max(np.abs(f.Ke))


@pytest.mark.parametrize("near_zero", [None, 0.1, 1e-6])
@pytest.mark.parametrize("shift", [-5.0, 0.0, 3.0])
def test_lowest_bracketed_finds_the_lowest_eigenvalue_of_any_sign(shift, near_zero):
    """Cholesky bisection + inverse iteration against a dense generalized eigensolve;
    with a near_zero hint that is right (shift 0: the eigenvalue is near 0) or wrong
    (below the eigenvalue by far, or above it) the answer is the same."""
    import scipy.linalg as sla

    from flowthreshold.numerics.sem import DIRICHLET, lowest_bracketed

    m = Mesh(np.array([0.0, 0.3, 1.0, 2.5]), 12)
    x = m.element_nodes()
    frm = Form(m, 1.0 + 0.5 * x, shift + np.cos(3 * x), 1.0 + x, NATURAL, DIRICHLET)
    ref = sla.eigh(frm.dense(), np.diag(frm.mass()), eigvals_only=True)[0]
    eig = lowest_bracketed(frm, near_zero=near_zero)
    assert eig.value == pytest.approx(ref, abs=1e-12 * eig.scale)


def test_wkb_cuts_of_many_rates_at_once():
    """int_1^U sqrt(k (u - 1)) du = (2/3) sqrt(k) (U - 1)^(3/2) = 40, for k = 1, 4, 9."""
    from flowthreshold.numerics.roots import wkb_cut, wkb_cuts

    k = np.array([1.0, 4.0, 9.0])
    U = wkb_cuts(lambda u: np.sqrt(k[:, None] * np.maximum(u[None, :] - 1.0, 0.0)), 40.0)
    exact = 1.0 + (60.0 / np.sqrt(k)) ** (2.0 / 3.0)
    assert np.all(np.abs(U - exact) < 5e-3 * exact)
    assert wkb_cut(lambda u: np.sqrt(np.maximum(u - 1.0, 0.0)), 40.0) == U[0]
