"""Loci by Chebyshev interpolation in log(size) (loci._interpolated) against the
reference tables: a 200-point (and a 10,000-point) locus over each table's size
range, with the table's sizes among its points, meets the tolerance and the
margin at every reference size, whatever route the locus took."""

from collections import defaultdict

import numpy as np
import pytest
from conftest import EXTREME, THRESHOLDS, Check, material_of, walls_of

import flowthreshold as ft
from flowthreshold.numerics import chebfit

LOCUS_CONFIGS = ("annular", "shear-gravity", "chute", "incline")


def _groups(rows):
    out = defaultdict(list)
    for r in rows:
        if r["configuration"] in LOCUS_CONFIGS:
            out[(r["configuration"], r["bc"], r["mu_s"], r["A"], r.get("mu_2", ""))].append(r)
    return out


GROUPS = {**{("table",) + k: v for k, v in _groups(THRESHOLDS).items() if len(v) >= 5},
          **{("extreme",) + k: v for k, v in _groups(EXTREME).items()}}


def _check(rows, points, check):
    sizes = np.array([float(r["size"]) for r in rows])
    grid = np.unique(np.concatenate([np.geomspace(sizes.min(), sizes.max(), points), sizes]))
    bc, surface = walls_of(rows[0])
    L = ft.locus(rows[0]["configuration"], grid, material_of(rows[0]), bc=bc, surface=surface)
    at = {float(s): k for k, s in enumerate(L.sizes)}
    for r in rows:
        k = at[float(r["size"])]
        check(f"{r['configuration']} {r['bc']} mu_s={r['mu_s']} A={r['A']} size={r['size']} ({L.route})",
              float(L.excess[k]), float(L.error_estimates[k]), float(r["excess"]))
    return L.route


@pytest.mark.parametrize("key", sorted(k for k in GROUPS if k[0] == "table"), ids="-".join)
def test_a_200_point_locus_meets_the_table(key):
    check = Check(1e-12)
    route = _check(GROUPS[key], 200, check)
    check.done()
    if key[1] in ("annular", "shear-gravity"):
        assert "chebyshev interpolation" in route  # the test exercises the interpolation


def test_extreme_ranges_200_points():
    check = Check(1e-12)
    routes = [_check(rows, 200, check) for key, rows in sorted(GROUPS.items()) if key[0] == "extreme"]
    check.done()
    assert sum("chebyshev" in r for r in routes) >= 10


@pytest.mark.parametrize("config", ["annular", "shear-gravity", "chute"])
def test_a_10000_point_locus_meets_the_table(config):
    check = Check(1e-12)
    for bc in ("neumann", "dirichlet"):
        route = _check(GROUPS[("table", config, bc, "0.272", "0.9", "")], 10_000, check)
        assert "chebyshev interpolation" in route
    check.done()


@pytest.mark.parametrize("bc", ["neumann", "dirichlet"])
@pytest.mark.parametrize("lo,hi", [(5.0, 500.0), (1.0, 100.0), (10.0, 1000.0)])
def test_a_shear_gravity_locus_over_a_factor_100_takes_21_nodes_and_meets_the_table(bc, lo, hi):
    """ShearGravity.node_start: 21 nodes for ranges up to e^5 (the bench's 5..500)."""
    rows = [r for r in GROUPS[("table", "shear-gravity", bc, "0.272", "0.9", "")] if lo <= float(r["size"]) <= hi]
    check = Check(1e-12)
    route = _check(rows, 200, check)
    check.done()
    assert len(rows) >= 8 and route == "chebyshev interpolation in log(size), 21 nodes"


@pytest.mark.parametrize("bc", ["neumann", "dirichlet"])
def test_a_wide_10000_point_chute_locus_is_interpolated_and_meets_the_table(bc):
    """Chute widths 0.01..1e6 (x A 1e-3, 0.9, 10 x mu_s 1e-3, 0.272, 1): the closed
    form cancels below W ~ 0.1 A and those nodes are solved in mpmath; the locus is
    still one interpolant (up to 513 nodes), not 10,000 solves (in mpmath below 0.1 A)."""
    check = Check(1e-12)
    counts = []
    for key, rows in sorted(GROUPS.items()):
        if key[:3] == ("extreme", "chute", bc):
            route = _check(rows, 10_000, check)
            assert "chebyshev interpolation" in route, (key, route)
            counts.append(int(route.split(",")[-1].split()[0]))
    check.done()
    assert len(counts) == 9 and max(counts) > 129  # the wide range needs the larger counts


@pytest.mark.parametrize("a", [1.1, 1.03, 1.01, 1.003])
@pytest.mark.parametrize("n", [17, 33, 65])
def test_the_tail_bounds_the_interpolation_error_at_slow_decay(a, n):
    """1/(a - x) on [-1, 1]: coefficients fall by r = 1/(a + sqrt(a^2 - 1)) = 0.64..0.93
    a degree.  The tail bounds the interpolant's error on a fine grid (measured
    error/tail <= 0.40); the plain sum of the last three coefficients does not when the
    decay is slow (a randomized sweep found a chute locus at 0.44 of its estimate so)."""
    from flowthreshold.numerics import chebfit

    c = chebfit.coefficients(1.0 / (a - chebfit.nodes(n, -1.0, 1.0)))
    x = np.linspace(-1.0, 1.0, 20001)
    err = float(np.max(np.abs(chebfit.evaluate(c, x, -1.0, 1.0) - 1.0 / (a - x))))
    assert err <= 0.5 * chebfit.tail(c)
    if a <= 1.01 and n == 65:
        assert err > float(np.sum(np.abs(c[-3:])))


def test_the_coefficient_forecast_of_a_geometric_decay():
    """1/(2 - x) has Chebyshev coefficients 2 rho^k / sqrt(3), rho = 2 - sqrt(3):
    the forecast from 17 of them is the count that reaches the target."""
    x = -np.cos(np.pi * np.arange(17) / 16)
    c = chebfit.coefficients(1.0 / (2.0 - x[::1]))
    rho = 2.0 - np.sqrt(3.0)
    want = chebfit.needed(c, 1e-14)
    # the tail of the last 3 of n coefficients is ~ (2/sqrt 3) rho^(n-3) (1 + rho + rho^2)
    exact = 3 + np.log(1e-14 / ((2 / np.sqrt(3)) * (1 + rho + rho ** 2))) / np.log(rho)
    assert abs(want - exact) < 1.0
    assert chebfit.needed(np.ones(9), 1e-14) == np.inf


@pytest.mark.parametrize("config, nodes", [("annular", 49), ("chute", 49), ("shear-gravity", 25)])
def test_a_jop_locus_takes_the_cheapest_node_count_that_suffices(config, nodes, monkeypatch):
    """Glass-bead loci over 1..200 at the default 1e-10: nested counts from 7 (7, 13,
    25, 49: each count's nodes among the next's; those the last count's coefficients
    forecast to fall short skipped), the annulus and the chute going on to 49,
    shear-gravity stopping at 25; the first 7 solved one by one, every later node and
    the four checks at once from the interpolant (a mesh of its own excepted, which
    costs less solved alone than padded into a stack: base.structures); each node
    solved once, the checks with the count the last one forecast to suffice (the
    annulus's forecast from 7 nodes, 25, falls short: its checks are solved again at
    49), and the checks agree with the interpolant."""
    cfg = ft.configurations.get(config)
    calls, stacked = [], []
    real, at_once = type(cfg).spectral_law, type(cfg).spectral_law_started

    def counted(self, size, material, walls, rtol, start=None):
        calls.append(size)
        return real(self, size, material, walls, rtol, start=start)

    def counted_many(self, sizes, starts, material, walls, spread=0.0):
        stacked.extend(np.asarray(sizes).tolist())
        return at_once(self, sizes, starts, material, walls, spread)

    monkeypatch.setattr(type(cfg), "spectral_law", counted)
    monkeypatch.setattr(type(cfg), "spectral_law_started", counted_many)
    L = ft.locus(config, np.geomspace(1.0, 200.0, 200), ft.GLASS_BEADS)
    assert L.route == f"chebyshev interpolation in log(size), {nodes} nodes"
    alone = len(calls) - 7  # after the first count: sizes whose mesh is solved alone, from their start
    checks = {"annular": 8, "chute": 4, "shear-gravity": 4}[config]
    assert 0 <= alone <= 2 and len(stacked) == nodes - 7 + checks
    assert len(set(calls + stacked)) == len(calls + stacked) - alone == nodes + checks
    rel = L.error_estimates / L.excess
    assert np.all(rel <= 0.5e-10) and np.all(rel > 0)
