"""The generic solver: exact answers derived here, and the closed forms (through
the reference table) checked by a second, independent method."""

import math

import numpy as np
import pytest
from conftest import REFERENCES, check_table
from scipy.special import jn_zeros

import flowthreshold as ft
from flowthreshold.stability.configs import problem_for
from flowthreshold.stability.problem import BC, StabilityProblem
from flowthreshold.stability.solver import growth_rate


@pytest.mark.parametrize("geometry,k", [("cartesian", math.pi / 2), ("cylindrical", None), ("spherical", math.pi)])
def test_uniform_field_exact_growth_rate(geometry, k):
    # mu = const on [0, R], regular centre, g(R) = 0: lambda = (mu - mu_s) - A^2 k^2 / R^2 with
    # k = pi/2 (slab, Neumann centre), j_{0,1} (disk), pi (ball: g = sin(pi r/R)/r)
    R, mu = 7.0, 0.4
    if k is None:
        k = jn_zeros(0, 1)[0]
    p = StabilityProblem(lambda x: np.full_like(x, mu), (0.0, R), ft.DISKS, geometry, "neumann", "dirichlet")
    r = growth_rate(p)
    exact = (mu - 0.272) - 0.81 * k**2 / R**2
    assert abs(r.growth_rate - exact) <= r.error_estimate <= 1e-11
    assert np.all(r.eigenfunction > -1e-12)  # ground state: no interior zero


def test_robin_condition_exact():
    # g' = k g at x = L with k = -q tan(q L), Neumann at 0: g = cos(q x), lambda = S - A^2 q^2
    q, L, mu = 0.3, 4.0, 0.35
    kk = -q * math.tan(q * L)
    p = StabilityProblem(lambda x: np.full_like(x, mu), (0.0, L), ft.DISKS, "cartesian", "neumann", BC("robin", kk))
    r = growth_rate(p)
    assert r.growth_rate == pytest.approx((mu - 0.272) - 0.81 * q * q, abs=1e-12)


@pytest.mark.parametrize("config,bc", [
    ("annular", "neumann"), ("annular", "dirichlet"), ("shear-gravity", "neumann"), ("shear-gravity", "dirichlet"),
    ("chute", "neumann"), ("chute", "dirichlet"), ("incline", "dirichlet"), ("incline", "dirichlet-both"),
])
def test_eigen_route_reproduces_closed_forms(config, bc):
    """Every size of the table (1 to 1000 and the DEM sizes, 21 per case) through the
    generic solver: relative error <= 1e-10 on the excess, estimate bounds the error."""
    rows = [r for r in REFERENCES if r["configuration"] == config and r["bc"] == bc and r["mu_s"] == "0.272"]
    assert len(rows) == 21 and min(r["size"] for r in rows) == 1.0 and max(r["size"] for r in rows) == 1000.0
    wall, surface = ("dirichlet", "dirichlet") if bc == "dirichlet-both" else (bc, None)

    def eig(row):
        r = ft.threshold(config, row["size"], bc=wall, surface=surface, method="eigen", rtol=1e-10)
        assert r.method == "eigen"
        return r.excess, r.error_estimate

    check_table(eig, rows, rtol=1e-10)


def test_eigen_route_jop_law_incline():
    """Jop law (not affine in mu_wall): Brent on lambda = 0, against the table."""
    rows = [r for r in REFERENCES if r["configuration"] == "incline" and r["mu_2"] and r["bc"] == "dirichlet"
            and r["size"] in (1.0, 10.0, 100.0, 1000.0)]
    assert len(rows) == 4

    def eig(row):
        r = ft.threshold("incline", row["size"], ft.GLASS_BEADS, bc="dirichlet", method="eigen", rtol=1e-10)
        return r.excess, r.error_estimate

    check_table(eig, rows, rtol=1e-10)


def test_incline_neumann_base_has_no_size_effect():
    # Neumann at both ends: g = const is the ground state, lambda = mu - mu_s exactly
    for H in (1.0, 100.0):
        r = growth_rate(problem_for("incline", H, 0.272 + 1e-3, ft.DISKS, "neumann"))
        assert abs(r.growth_rate - 1e-3) <= r.error_estimate <= 1e-11


@pytest.mark.parametrize("config,size", [("annular", 26.0), ("shear-gravity", 23.5), ("chute", 20.0)])
def test_threshold_root_is_ground_state(config, size):
    """At the closed-form threshold the generic solver's largest growth rate is 0
    and its eigenfunction has no interior zero: the root is the ground state."""
    t = ft.threshold(config, size)
    r = growth_rate(problem_for(config, size, t.threshold, ft.DISKS, t.bc))
    assert abs(r.growth_rate) < 1e-10
    assert np.all(r.eigenfunction > -1e-10)
    below = growth_rate(problem_for(config, size, t.threshold - 1e-3, ft.DISKS, t.bc))
    assert below.growth_rate < 0


def test_problem_validation():
    f = lambda x: 0.3 + 0 * x  # noqa: E731
    with pytest.raises(ft.InputError, match="a < b"):
        StabilityProblem(f, (2.0, 1.0))
    with pytest.raises(ft.InputError, match="decay"):
        StabilityProblem(f, (0.0, 5.0), bc_right="decay")
    with pytest.raises(ft.InputError, match="allowed: decay"):
        StabilityProblem(f, (0.0, math.inf), bc_right="neumann")
    with pytest.raises(ft.InputError, match="bc="):
        StabilityProblem(f, (0.0, 1.0), bc_left="wall")
