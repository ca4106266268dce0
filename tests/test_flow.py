"""Steady flow above the threshold (flowthreshold.flow): against references made
by other methods (tests/data/flows.csv: Taylor-series shooting in mpmath,
make_flow_references.py; an exact first-integral quadrature for planar shear,
computed here in mpmath), and against limits: the local rheology at large
sizes, the weakly nonlinear onset slope, continuity at the threshold."""

import csv
import math

import mpmath as mp
import numpy as np
import pytest
from conftest import DATA, Check

import flowthreshold as ft
from flowthreshold.errors import ConvergenceError, InputError, NoFlowError
from flowthreshold.flows import flow, flow_curve, local_flow_curve

MU_S, B, A = 0.272, 1.168, 0.9
RTOL = 1e-9
"""The default tolerance of flow(): v given mu_wall, mu_wall - mu_s given v."""

with (DATA / "flows.csv").open() as fh:
    FLOWS = {r["case"]: r for r in csv.DictReader(fh)}


def _call(row):
    """The package's call for a reference row (the reference's own geometry)."""
    mat = ft.GLASS_BEADS if row["material"] == "glass-beads" else ft.DISKS
    cfg, size, ext = row["configuration"], float(row["size"]), row["extent"]
    kw = {"bc": row["bc"]}
    if cfg == "shear-gravity" and ext != "inf":
        kw["depth"] = float(ext)
    if cfg == "annular" and ext != "inf":
        kw["outer_radius"] = size + float(ext)
    return cfg, size, float(row["mu_wall"]), mat, kw


@pytest.mark.parametrize("case", sorted(FLOWS))
def test_flow_against_shooting(case):
    """v at the reference's mu_wall within 1e-9, the estimate at least MARGIN
    times the actual error; then the reverse: mu_wall at the reference's v."""
    row = FLOWS[case]
    cfg, size, mu_w, mat, kw = _call(row)
    ref_v = float(row["v"])
    chk = Check(RTOL)
    r = flow(cfg, size, mu_w, mat, **kw)
    assert r.flows and r.v > 0
    chk(f"{case} v", r.v, r.v_error, ref_v)
    if row["mean_speed"]:
        assert r.extras["mean_speed"] == pytest.approx(float(row["mean_speed"]), rel=1e-9)
        assert r.extras["froude"] == pytest.approx(float(row["mean_speed"]) / math.sqrt(size), rel=1e-9)
    back = flow(cfg, size, None, mat, v=ref_v, **kw)
    chk(f"{case} mu_wall - mu_s", back.mu_wall - mat.mu_s, back.mu_wall_error, mu_w - mat.mu_s)
    chk.done()


def test_reference_table_covers_every_configuration():
    assert {r["configuration"] for r in FLOWS.values()} >= {"shear-gravity", "annular", "chute", "incline"}
    assert any(r["bc"] == "dirichlet" for r in FLOWS.values())


# ---------------------------------------------------------------- planar shear: exact


def _planar_dirichlet(H, mu, jop=False, dps=30):
    """Planar shear between Dirichlet walls (p = 1): the first integral
    A^2 g'^2 / 2 + U(g) = U(g_m), U = S g^2/2 - b mu g^3/3, S = mu - mu_s, with
    g = g_m (1 - t^2) gives H/2 = int_0^1 2 A g_m / sqrt(2 D(t)) dt and
    v = (2 mu / H) int_0^1 g_m (1 - t^2) 2 A g_m / sqrt(2 D(t)) dt, where
    D = S g_m^2 (2 - t^2)/2 - (b mu/3) g_m^3 (3 - 3t^2 + t^4): smooth integrands.
    g_m from H by bisection (H grows with g_m from the threshold's pi A/sqrt(S)).
    The same holds for the Jop law (uniform mu: S and c are constants)."""
    with mp.workdps(dps):
        mu_ = mp.mpf(mu)
        # the material's parameters as the doubles the package holds (near mu_2 the decimal 0.6435 and
        # its double differ by 2e-13 of the gap mu_2 - mu at 1e-4 below it, and S with them)
        if jop:  # glass beads: S = dmu (mu - mu_s)/(mu_2 - mu), b = dmu/I0, A = 0.48
            mu_s, mu_2, I0 = mp.mpf(0.3819), mp.mpf(0.6435), mp.mpf(0.279)
            S, A_, b_ = (mu_2 - mu_s) * (mu_ - mu_s) / (mu_2 - mu_), mp.mpf(0.48), (mu_2 - mu_s) / I0
        else:
            S, A_, b_ = mu_ - mp.mpf(0.272), mp.mpf(0.9), mp.mpf(1.168)

        def D(gm, t):
            return S * gm**2 * (2 - t**2) / 2 - b_ * mu_ / 3 * gm**3 * (3 - 3 * t**2 + t**4)

        def half(gm):
            return mp.quad(lambda t: 2 * A_ * gm / mp.sqrt(2 * D(gm, t)), [0, 1])

        lo, hi = mp.mpf(0), S / (b_ * mu_)
        target = mp.mpf(H) / 2
        for _ in range(110):
            mid = (lo + hi) / 2
            lo, hi = (mid, hi) if half(mid) < target else (lo, mid)
        gm = (lo + hi) / 2
        v = 2 * mu_ / mp.mpf(H) * mp.quad(lambda t: gm * (1 - t**2) * 2 * A_ * gm / mp.sqrt(2 * D(gm, t)), [0, 1])
        return float(v)


@pytest.mark.parametrize("H,mu,jop", [(10.0, 0.4, False), (4.0, 0.9, False), (60.0, 0.28, False),
                                      (10.0, 0.45, True), (3.0, 0.62, True), (0.2, 0.6434, True)])
def test_planar_shear_dirichlet_exact(H, mu, jop):
    """Both laws (the Jop law up to 1e-4 below mu_2), v and the inverse.  The
    quadrature needs g_m resolved from S/c, which lies exp(-H/l) below it (l the
    wall layer A/sqrt(S)): the cases keep H/l <= 11, within its 30 digits."""
    mat = ft.GLASS_BEADS if jop else ft.DISKS
    ref = _planar_dirichlet(H, mu, jop)
    chk = Check(RTOL)
    r = flow("planar-shear", H, mu, mat, bc="dirichlet")
    chk("v", r.v, r.v_error, ref)
    back = flow("planar-shear", H, v=ref, material=mat, bc="dirichlet")
    chk("mu_wall - mu_s", back.mu_wall - mat.mu_s, back.mu_wall_error, mu - mat.mu_s)
    chk.done()


@pytest.mark.parametrize("mu", [0.2721, 0.3, 0.5, 2.0])
def test_planar_shear_neumann_is_the_local_law_at_every_size(mu):
    """Neumann walls: g = S/(b mu) uniform, v = (mu - mu_s)/b exactly; and the
    imposed speed gives mu_wall back."""
    exact = (mu - MU_S) / B
    chk = Check(1e-12)
    for H in (0.5, 20.0, 1e4):
        r = flow("planar-shear", H, mu)
        chk(f"H={H}", r.v, r.v_error, exact)
        assert np.allclose(r.g, (mu - MU_S) / (B * mu), rtol=1e-12, atol=0)
    chk("local", float(local_flow_curve("planar-shear", np.array([mu]))[0]), 1e-300, exact)
    back = flow("planar-shear", 20.0, v=exact)
    assert back.mu_wall == pytest.approx(mu, rel=1e-12)
    chk.done()


@pytest.mark.parametrize("mu", [0.5127, 0.61734, 0.6432384])
def test_planar_shear_neumann_jop_law_both_ways(mu):
    """Glass beads, Neumann walls: g = S/(b mu) uniform, v = I = I0 (mu - mu_s)/(mu_2 - mu)
    exactly, at every size; and the imposed speed gives mu_wall back.  The imposed
    speed failed at most of these (the parameter's estimate 1e-8..1e-5, or Newton did
    not settle): its mesh was made for mu_2 - 1e-9 (mu_2 - mu_s), whose wall grading
    left residuals of 1e-5 and steps of 1e-6 of g at random; and the steps' size in g,
    not in p, was taken as p's rounding floor."""
    law = ft.GLASS_BEADS.law
    with mp.workdps(40):  # from the package's doubles, exactly (mu_2 - mu amplifies their rounding)
        exact = float(mp.mpf(law.I0) * (mp.mpf(mu) - mp.mpf(law.mu_s)) / (mp.mpf(law.mu_2) - mp.mpf(mu)))
    chk = Check(RTOL)
    for H in (0.5, 3.0, 30.0, 1e3):
        r = flow("planar-shear", H, mu, ft.GLASS_BEADS)
        chk(f"H={H} v", r.v, r.v_error, exact)
        back = flow("planar-shear", H, v=exact, material=ft.GLASS_BEADS)
        chk(f"H={H} mu_wall - mu_s", back.mu_wall - law.mu_s, back.mu_wall_error, mu - law.mu_s)
    chk.done()


# ---------------------------------------------------------------- limits


@pytest.mark.parametrize("config,mu", [("shear-gravity", 0.33), ("annular", 0.36)])
def test_large_sizes_approach_the_local_rheology(config, mu):
    """v(mu_wall) tends to the local law's closed form as the size grows, the gap
    shrinking at least like 1/size (nonlocal boundary layers of width ~A)."""
    local = float(local_flow_curve(config, np.array([mu]))[0])
    gaps = [abs(flow(config, L, mu).v - local) / local for L in (200.0, 800.0, 3200.0)]
    assert gaps[-1] < 0.02
    assert gaps[1] < 0.5 * gaps[0] and gaps[2] < 0.5 * gaps[1]


@pytest.mark.parametrize("config,size,kw", [("shear-gravity", 23.5, {}), ("annular", 26.0, {}),
                                            ("chute", 20.0, {}), ("planar-shear", 10.0, {"bc": "dirichlet"})])
def test_onset_slope_is_the_limit_of_v_over_the_excess(config, size, kw):
    """dv/dmu_wall at the threshold (the weakly nonlinear solvability condition)
    against finite differences of the full nonlinear solve: v(mu_c + d)/d = slope
    + O(d)."""
    r0 = flow(config, size, 0.4 if config != "shear-gravity" else 0.33, **kw)
    mu_c, slope = r0.threshold, r0.onset_slope
    q = [flow(config, size, mu_c + d, rtol=1e-8, **kw).v / d for d in (1e-4, 5e-5)]
    extrap = 2 * q[1] - q[0]  # Richardson: removes the O(d) term
    assert abs(q[1] - slope) / slope < 1e-2
    assert abs(extrap - slope) / slope < 1e-5
    assert r0.onset_slope_error < 1e-8 * slope


def test_speed_vanishes_continuously_and_there_is_no_flow_below():
    mu_c = ft.threshold("shear-gravity", 23.5).threshold
    below = flow("shear-gravity", 23.5, mu_c - 1e-6)
    assert not below.flows and below.v == 0.0 and below.g.size == 0
    vs = [flow("shear-gravity", 23.5, mu_c * (1 + d), rtol=1e-6).v for d in (1e-3, 1e-5, 1e-7)]
    assert vs[0] > vs[1] > vs[2] > 0
    assert vs[2] / vs[1] == pytest.approx(1e-2, rel=1e-3)  # linear in the excess over the threshold
    with pytest.raises(ConvergenceError, match="ill-conditioned"):  # 1e-9 is below the rounding floor there
        flow("shear-gravity", 23.5, mu_c * (1 + 1e-7))


@pytest.mark.parametrize("config,size,mu,kw", [("shear-gravity", 23.5, 0.33, {}), ("annular", 26.0, 0.36, {}),
                                               ("chute", 20.0, 0.4, {}), ("incline", 20.0, 0.42, {})])
def test_profile_is_positive_and_monotone(config, size, mu, kw):
    r = flow(config, size, mu, **kw)
    d, g, gamma, u, ratio = r.profile_arrays()
    assert np.all(g >= 0) and np.all(gamma >= 0)
    assert np.all(np.diff(d) > 0)
    du = np.diff(u)
    if config == "chute":  # at rest on the wall, fastest on the centre line
        assert np.all(du >= -1e-15) and ratio[-1] == pytest.approx(1.0)
    else:  # fastest at the moving wall (the free surface on the incline), decaying away from it
        assert np.all(du <= 1e-15) and ratio[0] == pytest.approx(1.0)
    # the reference speed is the speed functional's own scale: u(0) = l v, v_theta(R) = R v, u(W/2) = (W/2) v
    scale = {"shear-gravity": size, "annular": size, "chute": size / 2, "incline": 1.0}[config]
    assert r.reference_speed == pytest.approx(scale * r.v, rel=1e-10)


def test_jop_law_near_mu_2_and_its_limit():
    """Glass beads: the speed grows without bound as mu_wall -> mu_2; mu_wall >= mu_2
    is refused in one line naming the range."""
    mat = ft.GLASS_BEADS
    mu2 = mat.law.mu_max
    vs = [flow("annular", 26.0, mu2 - d, mat).v for d in (1e-2, 1e-3)]
    assert 0 < vs[0] < vs[1] and np.isfinite(vs[1])
    with pytest.raises(InputError, match="mu_2"):
        flow("annular", 26.0, mu2, mat)


def test_below_an_unresolved_jop_threshold_there_is_no_flow():
    """Shear with gravity, glass beads, l = 0.05 d (Neumann): the threshold lies above
    (1 - 1e-9)(mu_2 - mu_s), unresolved (UnresolvedError).  A flow at a mu_wall below
    that point is no flow, saying where the threshold lies (it was exit 1: the
    threshold's error); above it, and at an imposed speed (every flowing state lies
    above it), the computation says it cannot be done (UnresolvedError, exit 1)."""
    from flowthreshold.errors import UnresolvedError

    mat = ft.GLASS_BEADS
    r = flow("shear-gravity", 0.05, 0.5, mat)
    assert not r.flows and r.v == 0.0 and math.isnan(r.threshold)
    assert "the threshold lies above mu_wall = 0.6434999997" in r.warnings[0]
    with pytest.raises(UnresolvedError):
        flow("shear-gravity", 0.05, mat.law.mu_max - 1e-11, mat)
    with pytest.raises(UnresolvedError, match="no speed can be imposed"):
        flow("shear-gravity", 0.05, v=1e-3, material=mat)
    C = flow_curve("shear-gravity", [0.05, 0.5], mat, mu_wall=[0.5, 0.6])
    assert not C.failed and not any(p.result.flows for p in C.points)
    assert math.isnan(C.thresholds[0.05][0]) and 0.6 < C.thresholds[0.5][0] < mat.law.mu_max


def test_a_wall_layer_at_its_rounding_floor_says_what_it_attained():
    """Glass beads, shear with gravity at l = 0.5 d, mu_wall 1.5e-4 below mu_2: the
    wall layer's rounding floor sits at ~2e-9 of v, and splitting elements raises it
    (the stiffness grows).  At rtol 1e-9 the solve stops after two such rises and
    reports the best estimate and its mesh (it refined 8 rounds, then reported the
    worst, 1.9e-7); at 1e-8 it returns, and imposing that speed gives mu_wall back."""
    mat, mu = ft.GLASS_BEADS, 0.6433473300586803
    with pytest.raises(ConvergenceError, match="at best, on") as exc:
        flow("shear-gravity", 0.5, mu, mat)
    assert exc.value.attained is not None and 1e-9 < exc.value.attained < 1e-8
    r = flow("shear-gravity", 0.5, mu, mat, rtol=1e-8)
    assert r.flows and r.v_error < 1e-8 * r.v
    back = flow("shear-gravity", 0.5, None, mat, v=r.v, rtol=1e-8)
    assert abs(back.mu_wall - mu) <= back.mu_wall_error + r.v_error / r.onset_slope


def test_a_speed_no_wall_stress_reaches_is_no_flow_error():
    with pytest.raises(NoFlowError):
        flow("planar-shear", 20.0, v=100.0)  # above (mu_s + 10 - mu_s)/b: the searched range
    with pytest.raises(InputError, match="v="):
        flow("planar-shear", 20.0, v=0.0)


# ---------------------------------------------------------------- curves


def test_flow_curve_matches_single_flows_and_reports_failures():
    C = flow_curve("shear-gravity", [11.75, 23.5], v=np.geomspace(1e-5, 1e-2, 6))
    assert len(C.points) == 12 and not C.failed
    for p in C.points[::5]:
        single = flow("shear-gravity", p.size, v=p.control)
        assert p.result.mu_wall == pytest.approx(single.mu_wall, abs=1e-12)
    v, mu = C.series(23.5)
    assert np.all(np.diff(mu) > 0)  # mu_wall rises with v
    assert mu[0] - C.thresholds[23.5][0] < 1e-4  # the plateau at v -> 0 is the threshold
    assert len(C.rows()) == 12 and C.to_dict()["imposed"] == "v"


def test_incline_froude_against_depth():
    """One angle, several depths: the Froude number is zero below H_stop and rises
    with H above it (Pouliquen's flow rule, qualitatively)."""
    C = flow_curve("incline", [2.0, 10.0, 20.0, 40.0], angle_deg=23.0)
    fr = [p.result.extras["froude"] for p in C.points]
    assert all(b > a for a, b in zip(fr, fr[1:], strict=False))
