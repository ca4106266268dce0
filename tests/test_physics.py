"""Scaling laws, limits, monotonicity and exact formulas (independent of the
reference tables), and the planar-shear configuration added in 0.2."""

import math

import numpy as np
import pytest

import flowthreshold as ft
from flowthreshold import configurations
from flowthreshold.numerics.special import AIRY_AI_ZERO1, AIRY_AIP_ZERO1

CONFIGS = ("incline", "shear-gravity", "annular", "chute")


@pytest.mark.parametrize("config", CONFIGS)
@pytest.mark.parametrize("size", [3.0, 40.0, 700.0])
def test_threshold_depends_on_size_over_A_only(config, size):
    a = ft.threshold(config, size)
    for k in (0.25, 3.0):
        b = ft.threshold(config, size * k, ft.DISKS.with_overrides(A=ft.DISKS.A * k))
        assert abs(a.excess - b.excess) <= a.error_estimate + b.error_estimate


@pytest.mark.parametrize("config", CONFIGS)
def test_monotone_decreasing_towards_mu_s(config):
    L = ft.locus(config, np.geomspace(1, 1000, 25))
    assert np.all(np.diff(L.excess) < 0) and np.all(L.excess > 0)
    assert L.excess[-1] < 0.02 and L.thresholds[0] > 0.5


@pytest.mark.parametrize("config,power", [("incline", -2.0), ("shear-gravity", -2 / 3), ("annular", -2 / 3),
                                          ("chute", -2 / 3)])
@pytest.mark.parametrize("bc", ["neumann", "dirichlet"])
def test_large_size_power_law_and_airy_constant(config, power, bc):
    if config == "incline":
        bc = "dirichlet"  # a Neumann base has no size effect (below)
    cfg = configurations.get(config)
    sizes = np.array([1e3, 4e3])
    e = np.array([ft.threshold(config, s, bc=bc).excess for s in sizes])
    assert math.log(e[1] / e[0]) / math.log(sizes[1] / sizes[0]) == pytest.approx(power, abs=0.02)
    ratio = e[1] / cfg.asymptotic(sizes[1], ft.DISKS, cfg.walls(bc))
    assert ratio == pytest.approx(1.0, abs=0.03)  # corrections O(size^-2/3): ~1 % at 4e3


def test_airy_zeros():
    from scipy.special import ai_zeros

    a, ap, _, _ = ai_zeros(1)
    assert abs(a[0]) == pytest.approx(AIRY_AI_ZERO1, rel=1e-15)
    assert abs(ap[0]) == pytest.approx(AIRY_AIP_ZERO1, rel=1e-15)


def test_incline_closed_form():
    r = ft.threshold("incline", 10.0)
    assert r.excess == pytest.approx((math.pi / 2 * 0.9 / 10) ** 2, rel=1e-15)
    assert r.theta_deg == pytest.approx(math.degrees(math.atan(r.threshold)), rel=1e-15)
    assert ft.threshold("incline", 10.0, surface="dirichlet").excess == pytest.approx(4 * r.excess, rel=1e-15)
    none = ft.threshold("incline", 10.0, bc="neumann")
    assert none.excess == 0.0 and none.threshold == ft.DISKS.mu_s and "no size effect" in none.warnings[-1]


def test_incline_jop_law_inverts_the_thesis_formula():
    gb = ft.GLASS_BEADS
    for H in (10.0, 1e3, 1e5):
        e = ft.threshold("incline", H, gb).excess  # tan(theta) - mu_s, to full precision
        dmu = gb.law.dmu
        assert math.pi / 2 * gb.A * math.sqrt((dmu - e) / (dmu * e)) == pytest.approx(H, rel=1e-14)
    assert ft.threshold("incline", 1e-3, gb).threshold < gb.law.mu_2


@pytest.mark.parametrize("H", [1e3, 1e4, 1e5])
def test_generic_solver_jop_incline_beyond_1e3(H):
    """The Jop law through the generic solver at large depths, where mu_s + e formed
    in double would lose digits (it is carried as the excess)."""
    a = ft.threshold("incline", H, ft.GLASS_BEADS)
    b = ft.threshold("incline", H, ft.GLASS_BEADS, method="eigen")
    assert abs(a.excess - b.excess) * 3 <= b.error_estimate <= 1e-10 * b.excess


def test_planar_shear():
    """Planar shear (thesis section 3.2.2): Neumann walls give the ground state
    g = const and no size effect; Dirichlet walls give g = sin(pi z/H) and
    mu_w - mu_s = (pi A/H)^2 (derived here), checked by the generic solver."""
    for H in (1.0, 10.0, 1e3):
        n = ft.threshold("planar-shear", H)
        assert n.excess == 0.0 and n.threshold == ft.DISKS.mu_s
        d = ft.threshold("planar-shear", H, bc="dirichlet")
        assert d.excess == pytest.approx((math.pi * 0.9 / H) ** 2, rel=1e-15)
        e = ft.threshold("planar-shear", H, bc="dirichlet", method="eigen")
        assert abs(e.excess - d.excess) * 3 <= e.error_estimate
        assert ft.threshold("planar-shear", H, bc="neumann", method="eigen").excess == 0.0
    j = ft.threshold("planar-shear", 10.0, ft.GLASS_BEADS, bc="dirichlet")
    E = (math.pi * ft.GLASS_BEADS.A / 10.0) ** 2
    assert float(ft.GLASS_BEADS.law.source_excess(j.excess)) == pytest.approx(E, rel=1e-14)
    c = ft.critical_size("planar-shear", 0.3, bc="dirichlet")
    assert c.size == pytest.approx(math.pi * 0.9 / math.sqrt(0.3 - 0.272), rel=1e-14)


@pytest.mark.parametrize("config", [*CONFIGS, "planar-shear"])
def test_critical_size_inverts_threshold(config):
    bc = "dirichlet" if config == "planar-shear" else None
    for mu in (0.30, 0.35, 0.45):
        c = ft.critical_size(config, mu, bc=bc)
        r = ft.threshold(config, c.size, bc=bc)
        assert r.threshold == pytest.approx(mu, abs=1e-12)
        assert c.error_estimate < 1e-9 * c.size


@pytest.mark.parametrize("config,mu,bc", [("annular", 0.6434, "neumann"), ("annular", 0.6, "dirichlet"),
                                           ("chute", 0.643, "dirichlet")])
def test_jop_critical_size_next_to_mu_2(config, mu, bc):
    """Glass beads, mu_wall near mu_2: the search for the critical size passes sizes
    with no threshold below mu_2 (Dirichlet) or one too close to it to resolve
    (Neumann), which ended it with that size's error; such a size is below the
    critical one (its threshold, if any, is above mu_wall).  The size found has
    mu_wall as its threshold, and a size 1 % smaller a higher one (or none)."""
    mat = ft.GLASS_BEADS
    c = ft.critical_size(config, mu, mat, bc=bc)
    r = ft.threshold(config, c.size, mat, bc=bc)
    assert r.threshold == pytest.approx(mu, abs=1e-12) and c.error_estimate < 1e-9 * c.size
    try:
        assert ft.threshold(config, 0.99 * c.size, mat, bc=bc).threshold > mu + 1e-6
    except ft.FlowThresholdError as exc:  # no threshold below mu_2 (never), or unresolved next to it
        assert getattr(exc, "where", 0.0) > mu - mat.mu_s


def test_critical_size_incline_angle_and_no_size_effect():
    c = ft.critical_size("incline", angle_deg=20.0)
    assert c.mu_wall == pytest.approx(math.tan(math.radians(20.0)), rel=1e-15)
    assert c.size == pytest.approx(math.pi / 2 * 0.9 / math.sqrt(c.mu_wall - 0.272), rel=1e-14)
    n = ft.critical_size("incline", 0.3, bc="neumann")
    assert n.size == 0.0 and n.warnings


def test_finite_cells_are_close_to_the_unbounded_ones():
    """The DEM cells: R_o = 2R moves the annular threshold by ~3e-9 at R = 26, a
    depth of 60 moves shear-gravity by < 1e-12 at l = 47; the far wall only adds
    strength (Neumann: it can only lower lambda, i.e. raise the threshold)."""
    a = ft.threshold("annular", 26.0)
    b = ft.threshold("annular", 26.0, outer_radius=52.0)
    assert 0 < a.excess - b.excess < 1e-8 or 0 < b.excess - a.excess < 1e-8
    c = ft.threshold("shear-gravity", 47.0)
    d = ft.threshold("shear-gravity", 47.0, depth=60.0)
    assert abs(c.excess - d.excess) < 1e-12 + c.error_estimate + d.error_estimate


def test_disks_warning_above_the_validated_range():
    r = ft.threshold("annular", 1.0)
    assert r.threshold > 0.5 and r.warnings and "0.5" in r.warnings[0]
    assert not ft.threshold("annular", 50.0).warnings


@pytest.mark.parametrize("bad", [0.0, -1.0, math.nan, math.inf, "x", True])
def test_bad_sizes_raise_input_error(bad):
    with pytest.raises(ft.InputError, match="W"):
        ft.threshold("chute", bad)


def test_bad_names_list_the_allowed_values():
    with pytest.raises(ft.InputError, match="allowed: neumann, dirichlet"):
        ft.threshold("chute", 3, bc="robin")
    with pytest.raises(ft.InputError, match="mu_s"):
        ft.DISKS.with_overrides(mu_s=-0.1)
    with pytest.raises(ft.InputError, match="mu_wall"):
        ft.critical_size("annular", 0.2)
    with pytest.raises(ft.InputError, match="mu_wall=0.7 .*0.3819 < mu_wall < 0.6435"):
        ft.critical_size("incline", 0.7, ft.GLASS_BEADS)
    with pytest.raises(ft.InputError, match="outer_radius applies to annular only"):
        ft.threshold("chute", 10, outer_radius=20)
    with pytest.raises(ft.InputError, match="outer_radius=5 is out of range"):
        ft.threshold("annular", 10, outer_radius=5)


def test_results_are_immutable():
    r = ft.threshold("chute", 20)
    with pytest.raises(AttributeError):
        r.threshold = 1.0  # type: ignore[misc]
    with pytest.raises(ValueError):
        ft.locus("chute", [10, 20]).thresholds[0] = 1.0


def test_laws_are_objects():
    lin, jop = ft.DISKS.law, ft.GLASS_BEADS.law
    assert lin.affine and not jop.affine
    e = np.array([1e-12, 0.1])
    assert np.allclose(jop.source_excess(e), jop.source(jop.mu_s + e), rtol=1e-3)
    assert jop.source_excess(1e-12) == pytest.approx(1e-12 * jop.dmu / (jop.dmu - 1e-12), rel=1e-15)
    assert jop.excess_for_source(float(jop.source_excess(0.05))) == pytest.approx(0.05, rel=1e-14)
    assert float(lin.local_fluidity(0.4)) == pytest.approx((0.4 - 0.272) / (1.168 * 0.4), rel=1e-15)


@pytest.mark.parametrize("config,kw", [("incline", {}), ("incline", {"surface": "dirichlet"}),
                                       ("planar-shear", {"bc": "dirichlet"}), ("planar-shear", {})])
def test_phase_rows_of_a_uniform_layer_are_the_closed_form(config, kw):
    """lambda = S(mu_w) - (k A/H)^2 on a uniform layer: the phase grid's rows against
    the generic solver at every point, within its estimate, for both laws."""
    import numpy as np

    from flowthreshold.stability.solver import growth_rate

    for mat, mus in ((ft.DISKS, np.linspace(0.28, 0.5, 5)), (ft.GLASS_BEADS, np.linspace(0.39, 0.6, 4))):
        P = ft.phase(config, mus, np.array([3.0, 20.0, 150.0]), mat, **kw)
        cfg = ft.configurations.get(config)
        for i, s in enumerate(P.sizes):
            w = cfg.walls(P.walls.bc, P.walls.surface, P.walls.outer, float(s))
            for j, mw in enumerate(P.mu_walls):
                r = growth_rate(cfg.problem(float(mw), float(s), mat, w), rtol=1e-12)
                assert abs(P.growth_rate[i, j] - r.growth_rate) <= P.growth_rate_error[i, j] + r.error_estimate
                assert P.resolution[i, j] == 0 and P.status[i][j] == "ok"


def test_airy_prime_ratio_within_its_bound():
    """Ai'(x)/Bi'(x) and its derivative x/(pi Bi'^2) on x >= 0 (cephes, the Taylor window
    about 1.55, the asymptotic series beyond 10) against mpmath at 30 digits: the ratio
    within its own error bound on 0 < x < 64 (it underflows beyond ~65), that bound
    AIRY_RATIO_ULPS + 3 zeta ulp up to 10 and below 1e-9 beyond, the derivative within
    3x it (it enters only the slope)."""
    import mpmath as mp

    from flowthreshold.numerics import errormodel as em
    from flowthreshold.numerics.special import airy_prime_ratio

    x = np.concatenate([np.linspace(1e-4, 3.0, 151), np.linspace(3.0, 12.0, 91), np.linspace(12.0, 64.0, 53)])
    r, q, rel = airy_prime_ratio(x)
    with mp.workdps(30):
        ref = [(mp.airyai(v, 1) / mp.airybi(v, 1), v / (mp.pi * mp.airybi(v, 1) ** 2)) for v in map(mp.mpf, x)]
    er = np.array([float(abs(a / b - 1)) for a, (b, _) in zip(r, ref, strict=True)])
    eq = np.array([float(abs(a / b - 1)) for a, (_, b) in zip(q, ref, strict=True)])
    assert np.all(er <= rel)
    assert np.all(eq <= 3.0 * rel)
    zeta = (2.0 / 3.0) * x ** 1.5
    assert np.all(rel[x <= 10] <= em.EPS * (em.AIRY_RATIO_ULPS + 3.0 * zeta[x <= 10]) * (1 + 1e-12))
    assert np.all(rel[x > 10] <= 1e-9) and np.all(r[x > 10] < 0)
    # a mixed array takes both branches elementwise, as each alone does
    mixed = airy_prime_ratio(np.array([0.5, 1.5, 11.0, 400.0]))
    alone = [airy_prime_ratio(np.array([v])) for v in (0.5, 1.5, 11.0, 400.0)]
    for k in range(3):
        assert np.array_equal(mixed[k], np.concatenate([a[k] for a in alone]))
    assert mixed[0][3] == 0.0 and mixed[1][3] == 0.0  # underflows to 0, not to NaN


@pytest.mark.parametrize("neumann", [True, False])
def test_chute_characteristic_slope_is_the_derivative(neumann):
    """The chute's Newton iteration and error estimate use d/de of eq. 3.19 in closed
    form (Airy equation and Wronskian); against a central difference of the function."""
    from flowthreshold.configurations.chute import _G, _G_slope

    s = np.array([0.01, 1.2, 30.0, 4e3, 1e6])
    e = np.array([0.25, 0.2, 0.03, 1e-3, 2e-5])
    F, noise, dF = _G_slope(e, s, 0.272, neumann)
    h = 1e-5 * e
    fd = (_G(e + h, s, 0.272, neumann)[0] - _G(e - h, s, 0.272, neumann)[0]) / (2 * h)
    assert np.allclose(F, _G(e, s, 0.272, neumann)[0], rtol=0, atol=0)
    assert np.allclose(noise, _G(e, s, 0.272, neumann)[1], rtol=0, atol=0)
    assert np.all(np.abs(dF / fd - 1) < 1e-7)


@pytest.mark.parametrize("bc", ["neumann", "dirichlet"])
def test_chute_root_log_slope_is_the_derivative_of_the_threshold(bc):
    """The vectorised chute locus starts Newton's method from a cubic Hermite
    interpolant of its anchors' roots with their slopes d log e/d log W, by implicit
    differentiation of eq. 3.19; against a central difference of closed-form roots."""
    from flowthreshold.configurations.chute import _hermite, _log_slope

    cfg = ft.configurations.get("chute")
    walls = cfg.walls(bc=bc)
    W = np.array([0.7, 5.0, 60.0, 900.0, 2e4])
    h = 1e-5
    e, ep, em_ = (np.array([cfg.closed(float(w), ft.DISKS, walls, 1e-13).excess for w in W * f])
                  for f in (1.0, 1.0 + h, 1.0 - h))
    fd = (np.log(ep) - np.log(em_)) / (np.log1p(h) - np.log1p(-h))
    slope = _log_slope(e, W / ft.DISKS.A, ft.DISKS.mu_s, bc == "neumann")
    assert np.all(np.abs(slope / fd - 1) < 1e-7)
    # the interpolant reproduces a cubic and its slopes exactly
    X = np.array([0.0, 0.7, 1.5, 2.0])
    p = np.polynomial.Polynomial([0.3, -1.0, 0.25, 0.4])
    x = np.linspace(0.0, 2.0, 41)
    assert np.max(np.abs(_hermite(x, X, p(X), p.deriv()(X)) - p(x))) < 1e-14


@pytest.mark.parametrize("bc", ["neumann", "dirichlet"])
def test_chute_vectorised_roots_agree_with_the_scalar_closed_form(bc):
    """closed_many (anchors, Hermite start, Newton's method for all widths at once,
    updates below 1e-10 kept with their modelled error) against the scalar route's
    Brent root of the same function, width by width, over 0.1..1e6 A."""
    cfg = ft.configurations.get("chute")
    walls = cfg.walls(bc=bc)
    rng = np.random.default_rng(11)
    for mu_s, A in ((1e-3, 5.0), (0.272, 0.9), (1.0, 2e-3)):
        mat = ft.DISKS.with_overrides(mu_s=mu_s, A=A)
        W = np.sort(A * 10 ** rng.uniform(-1, 6, 30))
        many = cfg.closed_many(W, mat, walls)
        for w, r in zip(W, many, strict=True):
            assert r is not None, (mat, w)
            c = cfg.closed(float(w), mat, walls, 1e-13)
            assert abs(r.excess - c.excess) <= r.error / 3 + c.error, (mat, w, r, c)
