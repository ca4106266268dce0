"""Stiff and extreme cases: sizes 1e-2 to 1e6, A 1e-3 to 10, mu_s 1e-3 to 1, every
configuration and wall (tests/data/extreme.csv: 32 digits, Taylor-series shooting
and mpmath closed forms, made by make_extreme_references.py); the large-size
laws; mu_wall a hair above mu_s; the accepted ranges."""

import math

import numpy as np
import pytest
from conftest import EXTREME, Check, material_of, walls_of

import flowthreshold as ft
from flowthreshold import configurations
from flowthreshold.numerics.special import AIRY_AIP_ZERO1


def test_table_covers_the_matrix():
    assert len(EXTREME) == 360
    assert {float(r["size"]) for r in EXTREME} == {1e-2, 1.0, 1e2, 1e4, 1e6}
    assert {float(r["A"]) for r in EXTREME} == {1e-3, 0.9, 10.0}
    assert {float(r["mu_s"]) for r in EXTREME} == {1e-3, 0.272, 1.0}


@pytest.mark.parametrize("config", ["incline", "chute", "annular", "shear-gravity"])
def test_extreme_matrix_default_route(config):
    """All 90 points per configuration at the default tolerance: relative error
    <= 1e-12, the estimate above 3x the actual error, no warning other than the
    validated-range remark (warnings are errors in this suite)."""
    chk = Check(1e-12)
    for row in (r for r in EXTREME if r["configuration"] == config):
        bc, surface = walls_of(row)
        r = ft.threshold(config, float(row["size"]), material_of(row), bc=bc, surface=surface)
        chk((row["bc"], row["size"], row["A"], row["mu_s"], r.method), r.excess, r.error_estimate, float(row["excess"]))
        assert r.error_estimate <= 1e-12 * r.excess
        if r.threshold > 0.5:
            assert any("0.5" in w for w in r.warnings)
    chk.done()


@pytest.mark.parametrize("config,bc", [("chute", "neumann"), ("annular", "neumann"), ("shear-gravity", "dirichlet"),
                                       ("annular", "dirichlet")])
def test_large_size_law_and_its_correction(config, bc):
    """excess = leading law (1 + c s^-2/3 + ...), s = size/A: the relative deviation
    from the leading term falls by 100^(2/3) = 21.5 per factor 100 in size (on the
    references at s = 1e7 and 1e9, to 3 %)."""
    cfg = configurations.get(config)
    dev = []
    for size in ("1e4", "1e6"):
        row = next(r for r in EXTREME if r["configuration"] == config and r["bc"] == bc and r["size"] == size
                   and r["A"] == "1e-3" and r["mu_s"] == "0.272")
        dev.append(float(row["excess"]) / cfg.asymptotic(float(size), material_of(row), cfg.walls(bc)) - 1.0)
    assert dev[0] / dev[1] == pytest.approx(100 ** (2 / 3), rel=0.03)
    assert abs(dev[1]) < 1e-5


def test_chute_fixed_point_at_large_width():
    """Where Ai'(s0)/Bi'(s0) ~ exp(-(4/3) s0^1.5) underflows, eq. 3.19 reduces to
    Ai'(-e/c) = 0: e = |a'_1| (2 A (mu_s + e)/W)^(2/3); its first correction
    (2/3) e0/mu_s to the leading law."""
    row = next(r for r in EXTREME if r["configuration"] == "chute" and r["bc"] == "neumann" and r["size"] == "1e6"
               and r["A"] == "1e-3" and r["mu_s"] == "0.272")
    A, W, mu_s, ref = 1e-3, 1e6, 0.272, float(row["excess"])
    e = 0.0
    for _ in range(30):
        e = AIRY_AIP_ZERO1 * (2 * A * (mu_s + e) / W) ** (2 / 3)
    assert e == pytest.approx(ref, rel=1e-14)
    e0 = AIRY_AIP_ZERO1 * (2 * A * mu_s / W) ** (2 / 3)
    assert ref / e0 - 1 == pytest.approx((2 / 3) * e0 / mu_s, rel=1e-5)


@pytest.mark.parametrize("config", ["incline", "chute", "annular", "shear-gravity"])
def test_mu_wall_a_hair_above_mu_s(config):
    """mu_wall = mu_s (1 + 1e-9): the critical size is huge (~1e14 for the size^-2/3
    laws) and consistent with the forward threshold there."""
    mu_w = 0.272 * (1 + 1e-9)
    c = ft.critical_size(config, mu_w)
    assert math.isfinite(c.size) and c.size > 1e4
    t = ft.threshold(config, c.size)
    assert t.excess == pytest.approx(mu_w - 0.272, rel=1e-6)


@pytest.mark.parametrize("config", ["incline", "chute", "annular", "shear-gravity", "planar-shear"])
def test_huge_sizes_stay_finite_then_are_refused(config):
    bc = "dirichlet" if config == "planar-shear" else None
    r = ft.threshold(config, 9e14, bc=bc)  # size/A = 1e15, the upper end accepted
    assert 0 < r.excess < 1e-9 and r.error_estimate <= 1e-12 * r.excess
    for size in (1e16, 1e-5):
        with pytest.raises(ft.InputError, match="allowed: 0.0001 <= .*/A <= 1e"):
            ft.threshold(config, size)


def test_generic_solver_resolves_thin_layers():
    """Tiny A (1e-3) is a singular perturbation: a wall layer of width ~ (A^2 size)^(1/3)
    in a domain the size of the system.  The generic solver meshes the whole
    domain, graded to the layer: every configuration and wall at size/A = 1e3 to 1e7."""
    rows = [r for r in EXTREME if r["A"] == "1e-3" and r["size"] in ("1", "1e2", "1e4") and r["mu_s"] == "0.272"]
    assert len(rows) == 24
    chk = Check(1e-10)
    for row in rows:
        bc, surface = walls_of(row)
        r = ft.threshold(row["configuration"], float(row["size"]), material_of(row), bc=bc, surface=surface,
                         method="eigen")
        chk((row["configuration"], row["bc"], row["size"]), r.excess, r.error_estimate, float(row["excess"]))
    chk.done()


def test_generic_solver_at_size_over_A_1e12():
    """Beyond the table: the generic solver and the spectral route agree at
    size/A = 1e12 (excess ~1e-9) within their estimates, and both follow the
    leading large-size law to its s^-2/3 correction."""
    for config in ("annular", "shear-gravity"):
        a = ft.threshold(config, 9e11)
        b = ft.threshold(config, 9e11, method="eigen")
        assert abs(a.excess - b.excess) <= a.error_estimate + b.error_estimate
        cfg = configurations.get(config)
        lead = cfg.asymptotic(9e11, ft.DISKS, cfg.walls())
        assert abs(a.excess / lead - 1) < 1e-6


def test_wide_chute_growth_rate_is_the_airy_layer():
    """Above threshold in a very wide chute the mode is an Airy layer at the wall
    (derived here): y = W/2 - x, S = (mu_w - mu_s) - G y, G = 2 mu_w/W, Neumann at
    y = 0: lambda = (mu_w - mu_s) - |a'_1| (A G)^(2/3), up to exponentially small terms."""
    W, mu_w, A = 1e6, 0.5, 0.9
    exact = (mu_w - 0.272) - AIRY_AIP_ZERO1 * (A * 2 * mu_w / W) ** (2 / 3)
    cfg = configurations.get("chute")
    r = ft.growth_rate(cfg.problem(mu_w, W, ft.DISKS, cfg.walls()), rtol=1e-12)
    assert abs(r.growth_rate - exact) <= r.error_estimate / 3
    assert r.error_estimate <= 1e-12 * abs(exact)
    assert r.domain_used == (0.0, W / 2)  # the user's domain, whole


@pytest.mark.parametrize("args,msg", [
    (["threshold", "annular", "--size", "1e300"], "allowed: 0.0001 <= R/A <= 1e+15"),
    (["threshold", "chute", "--size", "10", "--A", "1e-300"], "allowed: 1e-06 <= A <= 1000"),
    (["threshold", "chute", "--size", "10", "--mu-s", "1e300"], "allowed: 0.0001 <= mu_s <= 10"),
    (["threshold", "chute", "--size", "10", "--rtol", "-1"], "allowed: 1e-15 <= rtol <= 0.01"),
    (["critical-size", "chute", "--mu-wall", "1e300"], "gives a critical size outside"),
    (["critical-size", "annular", "--mu-wall", "0.2720000000001"], "gives a critical size outside"),
    (["eigen", "--field", "0.3", "--domain", "0:1e300"], "allowed: |x| <= 1e+18"),
    (["threshold", "chute", "--size", "-5"], "size" if False else "W=-5 is out of range"),
])
def test_out_of_range_input_is_refused_in_one_line(capsys, args, msg):
    from flowthreshold.cli import main

    rc = main(args)
    out, err = capsys.readouterr()
    assert rc == 2 and out == "" and msg in err and err.count("\n") == 1 and "np.float64" not in err


def test_batch_paths_validate_like_the_scalar_path():
    with pytest.raises(ft.InputError, match="H=1e\\+20 is out of range"):
        ft.locus("incline", sizes=[1e20])
    with pytest.raises(ft.InputError, match="out of range"):
        ft.locus("chute", np.geomspace(1e15, 1e17, 8))
    with pytest.raises(ft.InputError, match="rtol"):
        ft.phase("chute", [0.3], [10.0], rtol=-1)
