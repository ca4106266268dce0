"""Scaling laws, limits and monotonicity (independent of the reference table)."""

import math

import numpy as np
import pytest

import flowthreshold as ft
from flowthreshold.special import AIRY_AI_ZERO1, AIRY_AIP_ZERO1

CONFIGS = ("incline", "shear-gravity", "annular", "chute")


@pytest.mark.parametrize("config", CONFIGS)
@pytest.mark.parametrize("size", [3.0, 40.0, 700.0])
def test_threshold_depends_on_size_over_A_only(config, size):
    a = ft.threshold(config, size, ft.DISKS)
    for k in (0.25, 3.0):
        m = ft.DISKS.with_overrides(A=ft.DISKS.A * k)
        b = ft.threshold(config, size * k, m)
        assert abs(a.excess - b.excess) <= 2e-12 * a.excess + a.error_estimate + b.error_estimate


@pytest.mark.parametrize("config", CONFIGS)
def test_monotone_decreasing_towards_mu_s(config):
    L = ft.locus(config, np.geomspace(1, 1000, 25))
    assert np.all(np.diff(L.excess) < 0)
    assert np.all(L.excess > 0)
    assert L.excess[-1] < 0.02 and L.thresholds[0] > 0.5


@pytest.mark.parametrize("config,power", [("incline", -2.0), ("shear-gravity", -2 / 3), ("annular", -2 / 3),
                                          ("chute", -2 / 3)])
@pytest.mark.parametrize("bc", ["neumann", "dirichlet"])
def test_large_size_power_law_and_airy_constant(config, power, bc):
    if config == "incline" and bc == "neumann":
        bc = "dirichlet"  # Neumann base has no size effect (tested below)
    cfg = ft.CONFIGURATIONS[config]
    sizes = np.array([1e3, 4e3])
    e = np.array([ft.threshold(config, s, bc=bc).excess for s in sizes])
    slope = math.log(e[1] / e[0]) / math.log(sizes[1] / sizes[0])
    assert slope == pytest.approx(power, abs=0.02)
    # the leading term (with |a'_1| = 1.01879 or |a_1| = 2.33811) is approached
    # with relative corrections O(size^-2/3): ~1 % at 4e3
    ratio = e[1] / cfg.asymptotic(sizes[1], ft.DISKS, bc)
    assert ratio == pytest.approx(1.0, abs=0.03)
    assert ratio != 1.0 or config == "incline"


def test_airy_zeros_constants():
    from scipy.special import ai_zeros

    a, ap, _, _ = ai_zeros(1)
    assert abs(a[0]) == pytest.approx(AIRY_AI_ZERO1, rel=1e-15)
    assert abs(ap[0]) == pytest.approx(AIRY_AIP_ZERO1, rel=1e-15)


def test_incline_closed_form_values():
    r = ft.threshold("incline", 10.0)
    assert r.excess == pytest.approx((math.pi / 2 * 0.9 / 10) ** 2, rel=1e-15)
    assert r.theta_deg == pytest.approx(math.degrees(math.atan(r.threshold)), rel=1e-15)
    both = ft.threshold("incline", 10.0, surface="dirichlet")
    assert both.excess == pytest.approx(4 * r.excess, rel=1e-15)
    none = ft.threshold("incline", 10.0, bc="neumann")
    assert none.excess == 0.0 and none.threshold == ft.DISKS.mu_s


def test_incline_jop_law_inverts_thesis_formula():
    gb = ft.GLASS_BEADS
    r = ft.threshold("incline", 10.0, gb)
    t = r.threshold
    H = math.pi / 2 * gb.A * math.sqrt((gb.mu_2 - t) / (gb.dmu * (t - gb.mu_s)))
    assert H == pytest.approx(10.0, rel=1e-13)
    assert r.threshold < gb.mu_2
    assert ft.threshold("incline", 1e-3, gb).threshold < gb.mu_2


@pytest.mark.parametrize("config", CONFIGS)
def test_critical_size_inverts_threshold(config):
    for mu in (0.30, 0.35, 0.45):
        c = ft.critical_size(config, mu)
        r = ft.threshold(config, c.size)
        assert r.threshold == pytest.approx(mu, abs=1e-12)
        assert c.error_estimate < 1e-9 * c.size


def test_critical_size_incline_angle_and_no_size_effect():
    c = ft.critical_size("incline", angle_deg=20.0)
    assert c.mu_wall == pytest.approx(math.tan(math.radians(20.0)), rel=1e-15)
    assert c.size == pytest.approx(math.pi / 2 * 0.9 / math.sqrt(c.mu_wall - 0.272), rel=1e-14)
    n = ft.critical_size("incline", 0.3, bc="neumann")
    assert n.size == 0.0 and n.warnings


def test_disks_warning_above_validated_range():
    r = ft.threshold("annular", 1.0)
    assert r.threshold > 0.5 and r.warnings and "0.5" in r.warnings[0]
    assert not ft.threshold("annular", 50.0).warnings


@pytest.mark.parametrize("bad", [0.0, -1.0, math.nan, math.inf, "x"])
def test_bad_sizes_raise_input_error(bad):
    with pytest.raises(ft.InputError, match="size"):
        ft.threshold("chute", bad)


def test_bad_names_list_allowed_values():
    with pytest.raises(ft.InputError, match="allowed: incline, shear-gravity, annular, chute"):
        ft.threshold("annulus", 3)
    with pytest.raises(ft.InputError, match="allowed: neumann, dirichlet"):
        ft.threshold("chute", 3, bc="robin")
    with pytest.raises(ft.InputError, match="mu_s"):
        ft.DISKS.with_overrides(mu_s=-0.1)
    with pytest.raises(ft.InputError, match="mu_wall"):
        ft.critical_size("annular", 0.2)
    with pytest.raises(ft.InputError, match="mu_wall=0.7 .*0.3819 < mu_wall < 0.6435"):
        ft.critical_size("incline", 0.7, ft.GLASS_BEADS)


def test_result_records_are_immutable():
    r = ft.threshold("chute", 20)
    with pytest.raises(AttributeError):
        r.threshold = 1.0  # type: ignore[misc]
    with pytest.raises(ValueError):
        ft.locus("chute", [10, 20]).thresholds[0] = 1.0
