"""Stiff and extreme cases: sizes 1e-2 to 1e6, A 1e-3 to 10, mu_s 1e-3 to 1, for
every configuration and wall condition, against 32-digit references made by
Taylor-series shooting and mpmath closed forms (tests/data/extreme.csv, made by
tests/data/make_extreme_references.py); the large-size laws; and mu_wall a hair
above mu_s."""

import csv
import math
import warnings
from pathlib import Path

import pytest

import flowthreshold as ft
from flowthreshold.api import get_configuration

with (Path(__file__).parent / "data" / "extreme.csv").open() as _fh:
    ROWS = list(csv.DictReader(_fh))


def _material(row):
    return ft.DISKS.with_overrides(mu_s=float(row["mu_s"]), A=float(row["A"]))


def _walls(row):
    return ("dirichlet", "dirichlet") if row["bc"] == "dirichlet-both" else (row["bc"], None)


def test_table_covers_the_matrix():
    assert len(ROWS) == 360
    assert {float(r["size"]) for r in ROWS} == {1e-2, 1.0, 1e2, 1e4, 1e6}
    assert {float(r["A"]) for r in ROWS} == {1e-3, 0.9, 10.0}
    assert {float(r["mu_s"]) for r in ROWS} == {1e-3, 0.272, 1.0}
    assert {(r["configuration"], r["bc"]) for r in ROWS} == {
        ("incline", "dirichlet"), ("incline", "dirichlet-both"), ("chute", "neumann"), ("chute", "dirichlet"),
        ("annular", "neumann"), ("annular", "dirichlet"), ("shear-gravity", "neumann"),
        ("shear-gravity", "dirichlet")}


def _check(rows):
    """Default route and default tolerance at every point: finite, relative error
    <= 1e-10 against the reference, error estimate >= the actual error, no
    warning other than the validated-range remark."""
    bad = []
    worst = (0.0, None)
    for row in rows:
        bc, surface = _walls(row)
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            r = ft.threshold(row["configuration"], float(row["size"]), _material(row), bc=bc, surface=surface)
        ref = float(row["excess"])
        err = abs(r.excess - ref) / ref
        if err > worst[0]:
            worst = (err, (row["configuration"], row["bc"], row["size"], row["A"], row["mu_s"], r.method))
        if not (math.isfinite(r.threshold) and err <= 1e-10 and abs(r.excess - ref) <= r.error_estimate
                and r.error_estimate <= 1e-10 * r.excess):
            bad.append((row["configuration"], row["bc"], row["size"], row["A"], row["mu_s"], r.method, err,
                        r.error_estimate / r.excess))
        if r.threshold > 0.5:
            assert r.warnings and "0.5" in r.warnings[0]
    assert not bad, f"{len(bad)} failures, first {bad[:4]}"
    return worst


@pytest.mark.parametrize("config", ["incline", "chute", "annular", "shear-gravity"])
def test_extreme_matrix(config):
    """All 90 points per configuration (both walls): ~5 s for the whole matrix."""
    _check([r for r in ROWS if r["configuration"] == config])


@pytest.mark.parametrize("config,bc", [("chute", "neumann"), ("annular", "neumann"), ("shear-gravity", "dirichlet"),
                                       ("annular", "dirichlet")])
def test_large_size_law_and_its_correction(config, bc):
    """excess = leading law x (1 + c s^-2/3 + ...), s = size/A: the relative
    deviation from the leading term falls by 100^(2/3) = 21.5 per factor 100 in
    size (checked on the references at s = 1e7 and 1e9, to 3 %)."""
    cfg = get_configuration(config)
    dev = []
    for size in ("1e4", "1e6"):
        row = next(r for r in ROWS if r["configuration"] == config and r["bc"] == bc and r["size"] == size
                   and r["A"] == "1e-3" and r["mu_s"] == "0.272")
        m = _material(row)
        dev.append(float(row["excess"]) / cfg.asymptotic(float(size), m, bc, None) - 1.0)
    assert dev[0] / dev[1] == pytest.approx(100 ** (2 / 3), rel=0.03)
    assert abs(dev[1]) < 1e-5


def test_chute_fixed_point_form_is_exact_at_large_width():
    """Where Ai'(s0)/Bi'(s0) ~ exp(-(4/3) s0^1.5) underflows, eq. 3.19 reduces to
    Ai'(-e/c) = 0: e = |a'_1| (2 A (mu_s + e)/W)^(2/3), whose expansion
    e = e0 (1 + (2/3) e0/mu_s + ...) is the first correction to the leading law."""
    from flowthreshold.special import AIRY_AIP_ZERO1

    row = next(r for r in ROWS if r["configuration"] == "chute" and r["bc"] == "neumann" and r["size"] == "1e6"
               and r["A"] == "1e-3" and r["mu_s"] == "0.272")
    A, W, mu_s, ref = float(row["A"]), 1e6, 0.272, float(row["excess"])
    e = 0.0
    for _ in range(30):
        e = AIRY_AIP_ZERO1 * (2 * A * (mu_s + e) / W) ** (2 / 3)
    assert e == pytest.approx(ref, rel=1e-14)
    e0 = AIRY_AIP_ZERO1 * (2 * A * mu_s / W) ** (2 / 3)
    assert ref / e0 - 1 == pytest.approx((2 / 3) * e0 / mu_s, rel=1e-5)


@pytest.mark.parametrize("config", ["incline", "chute", "annular", "shear-gravity"])
def test_mu_wall_a_hair_above_mu_s(config):
    """mu_wall = mu_s (1 + 1e-9): the critical size is huge (~1e14 for the
    size^-2/3 laws) and still found, consistently with the forward threshold."""
    mu_w = 0.272 * (1 + 1e-9)
    c = ft.critical_size(config, mu_w)
    assert math.isfinite(c.size) and c.size > 1e4
    t = ft.threshold(config, c.size)
    assert t.excess == pytest.approx(mu_w - 0.272, rel=1e-7)


def test_huge_sizes_beyond_the_matrix_stay_finite_then_are_refused():
    for config in ("incline", "chute", "annular", "shear-gravity"):
        r = ft.threshold(config, 9e14)  # size/A = 1e15, the upper end accepted
        assert 0 < r.excess < 1e-9 and r.error_estimate <= 1e-10 * r.excess
        for size in (1e16, 1e-5):
            with pytest.raises(ft.InputError, match="allowed: 0.0001 <= size/A <= 1e"):
                ft.threshold(config, size)


def test_generic_solver_resolves_thin_layers():
    """Tiny A (1e-3) is a singular perturbation: the mode is a layer of width
    ~ (A^2 size)^(1/3) at the wall.  The generic solver cuts the domain where
    the WKB decay from the layer reaches exp(-22) (and measures the cut by moving
    it to exp(-33)), so the layer is resolved: every configuration and wall at
    size/A = 1e3 to 1e7, against the references, <= 1e-10 with honest estimates."""
    rows = [r for r in ROWS if r["A"] == "1e-3" and r["size"] in ("1", "1e2", "1e4") and r["mu_s"] == "0.272"]
    assert len(rows) == 24
    for row in rows:
        bc, surface = _walls(row)
        r = ft.threshold(row["configuration"], float(row["size"]), _material(row), bc=bc, surface=surface,
                         method="eigen")
        ref = float(row["excess"])
        assert abs(r.excess - ref) <= min(r.error_estimate, 1e-10 * ref), row


def test_growth_rate_of_a_wide_chute_is_the_airy_layer():
    """Above threshold in a very wide chute the mode is an Airy layer at the wall
    (derived here): with y = W/2 - x, S = (mu_w - mu_s) - G y, G = 2 mu_w/W, and
    Neumann at y = 0, lambda = (mu_w - mu_s) - |a'_1| (A G)^(2/3) up to
    exponentially small terms.  The generic solver re-windows the domain around
    S >= 0.9 lambda to resolve the layer (width ~ (A^2/G)^(1/3) = 100 in 5e5)."""
    from flowthreshold.special import AIRY_AIP_ZERO1
    from flowthreshold.stability.configs import problem_for
    from flowthreshold.stability.solver import growth_rate

    W, mu_w, A = 1e6, 0.5, 0.9
    exact = (mu_w - 0.272) - AIRY_AIP_ZERO1 * (A * 2 * mu_w / W) ** (2 / 3)
    r = growth_rate(problem_for("chute", W, mu_w, ft.DISKS, "neumann"), rtol=1e-10)
    assert abs(r.growth_rate - exact) <= max(r.error_estimate, 1e-12) <= 1e-10


def test_no_bound_state_gives_the_continuum_edge():
    """A field too weak to hold a mode on a semi-infinite domain: the top of the
    spectrum is S(inf) = -mu_s, the edge of the continuous spectrum."""
    from flowthreshold.stability.configs import problem_for
    from flowthreshold.stability.solver import growth_rate

    r = growth_rate(problem_for("annular", 1e-3, 0.3, ft.DISKS, "neumann"))
    assert r.growth_rate == -0.272 and "continuous spectrum" in r.message


@pytest.mark.parametrize("args,msg", [
    (["threshold", "annular", "--size", "1e300"], "allowed: 0.0001 <= size/A <= 1e+15"),
    (["threshold", "chute", "--size", "10", "--A", "1e-300"], "allowed: 1e-06 <= A <= 1000"),
    (["threshold", "chute", "--size", "10", "--mu-s", "1e300"], "allowed: 0.0001 <= mu_s <= 10"),
    (["critical-size", "chute", "--mu-wall", "1e300"], "gives a critical size outside"),
    (["critical-size", "annular", "--mu-wall", "0.2720000000001"], "gives a critical size outside"),
    (["eigen", "--field", "0.3", "--domain", "0:1e300"], "allowed: |x| <= 1e12"),
])
def test_out_of_range_input_is_refused(capsys, args, msg):
    from flowthreshold.cli import main

    rc = main(args)
    out, err = capsys.readouterr()
    assert rc == 2 and out == "" and msg in err and err.count("\n") == 1
