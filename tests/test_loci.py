"""The vectorised locus routes agree with the one-size-at-a-time routes, and fall
back to them where they cannot meet the tolerance."""

import numpy as np
import pytest

import flowthreshold as ft
from flowthreshold import annular, chute, shear_gravity


@pytest.mark.parametrize("config", ["incline", "chute", "annular", "shear-gravity"])
@pytest.mark.parametrize("bc", ["neumann", "dirichlet"])
def test_locus_matches_pointwise_thresholds(config, bc):
    if config == "incline" and bc == "neumann":
        bc_, surface = "dirichlet", "dirichlet"
    else:
        bc_, surface = bc, None
    sizes = np.geomspace(5, 500, 40)
    L = ft.locus(config, sizes, bc=bc_, surface=surface)
    for r in L.results:
        p = ft.threshold(config, r.size, bc=bc_, surface=surface)
        assert abs(r.excess - p.excess) <= r.error_estimate + p.error_estimate
        assert r.error_estimate <= 1e-12 * r.excess


@pytest.mark.parametrize("mod", [annular, shear_gravity, chute])
def test_batch_route_is_the_scalar_route(mod):
    sizes = np.geomspace(2, 2000, 60)
    fast = mod.CONFIG.solve_many(sizes, ft.DISKS, "neumann")
    assert all(f is not None for f in fast)
    for s, f in zip(sizes, fast, strict=True):
        one = mod.CONFIG.solve(float(s), ft.DISKS, "neumann", mod.CONFIG.chain[0], 1e-10)
        assert abs(f.excess - one.excess) <= f.error + one.error


def test_locus_mixes_routes_where_needed():
    """Tiny sizes (size/A < 1) fail the double-precision tolerance; those points go
    through the per-point chain (mpmath), the rest keep the fast route."""
    sizes = np.array([0.01, 0.02, 0.05, *np.geomspace(1, 100, 20)])
    m = ft.DISKS.with_overrides(A=10.0)
    L = ft.locus("shear-gravity", sizes, m)
    methods = [r.method for r in L.results]
    assert "mpmath" in methods and "spectral" in methods
    assert np.all(np.diff(L.thresholds) < 0)
    assert np.all(L.error_estimates <= 1e-10 * L.excess)
