"""Every configuration and wall condition against the >= 35-digit table
(tests/data/thresholds.csv, made by make_references.py: the thesis' closed
forms in mpmath, independent of the package), by every route."""

import numpy as np
import pytest
from conftest import THRESHOLDS, Check, material_of, walls_of

import flowthreshold as ft

CONFIGS = ("incline", "shear-gravity", "annular", "chute")


def _run(rows, tol, **kw):
    chk = Check(tol)
    for row in rows:
        bc, surface = walls_of(row)
        r = ft.threshold(row["configuration"], float(row["size"]), material_of(row), bc=bc, surface=surface, **kw)
        chk((row["configuration"], row["bc"], row["size"], r.method), r.excess, r.error_estimate, float(row["excess"]))
    return chk.done()


@pytest.mark.parametrize("config", CONFIGS)
def test_default_route_meets_1e12_with_margin(config):
    rows = [r for r in THRESHOLDS if r["configuration"] == config]
    assert len(rows) >= 40
    worst, ratio = _run(rows, 1e-12)
    assert worst <= 1e-12 and ratio <= 1 / 3


def test_table_covers_sizes_1_to_1000_and_the_dem_sizes():
    for config in ("shear-gravity", "annular", "chute"):
        for bc in ("neumann", "dirichlet"):
            sizes = {float(r["size"]) for r in THRESHOLDS if r["configuration"] == config and r["bc"] == bc}
            assert {1.0, 1000.0, 11.75, 23.5, 47.0, 93.5, 11.0, 26.0, 51.0, 101.0, 10.0, 20.0, 30.0, 40.0, 60.0} <= sizes


@pytest.mark.parametrize("config,bc", [
    ("annular", "neumann"), ("annular", "dirichlet"), ("shear-gravity", "neumann"), ("shear-gravity", "dirichlet"),
    ("chute", "neumann"), ("chute", "dirichlet"), ("incline", "dirichlet"), ("incline", "dirichlet-both"),
])
def test_generic_solver_reproduces_the_closed_forms(config, bc):
    """The second, independent method: the generic solver on the configuration's own
    mu-field, all 21 sizes 1 to 1000 per case, relative error <= 1e-10, margin 3."""
    rows = [r for r in THRESHOLDS if r["configuration"] == config and r["bc"] == bc and r["mu_s"] == "0.272"]
    assert len(rows) == 21
    _run(rows, 1e-10, method="eigen", rtol=1e-10)


def test_generic_solver_jop_law_incline():
    """The Jop law is not affine in mu_wall: Newton on lambda(e) = 0 against the exact formula."""
    rows = [r for r in THRESHOLDS if r["configuration"] == "incline" and r["mu_2"] and r["bc"] == "dirichlet"
            and float(r["size"]) in (1.0, 10.0, 100.0, 1000.0)]
    assert len(rows) == 4
    _run(rows, 1e-10, method="eigen", rtol=1e-10)


@pytest.mark.parametrize("config", ("shear-gravity", "annular", "chute"))
@pytest.mark.parametrize("bc", ("neumann", "dirichlet"))
def test_mpmath_route(config, bc):
    rows = [r for r in THRESHOLDS if r["configuration"] == config and r["bc"] == bc
            and float(r["size"]) in (1.0, 26.0, 200.0) and not r["mu_2"] and r["mu_s"] == "0.272"]
    assert len(rows) == 3
    _run(rows, 4.5e-16, method="mpmath")  # two roundings to double: the table's and the result's


@pytest.mark.slow
@pytest.mark.parametrize("config", ("shear-gravity", "annular"))
def test_mpmath_route_whole_table(config):
    _run([r for r in THRESHOLDS if r["configuration"] == config], 4.5e-16, method="mpmath")


def test_spectral_route_is_named_and_used():
    r = ft.threshold("annular", 26)
    assert r.method == "spectral" and r.resolution and r.resolution < 200
    assert ft.threshold("chute", 20).method == "closed"
    assert ft.threshold("incline", 10).method == "closed"


@pytest.mark.parametrize("config", ["annular", "shear-gravity"])
@pytest.mark.parametrize("bc", ["neumann", "dirichlet"])
def test_a_locus_at_the_table_sizes_is_one_stacked_solve_and_meets_1e12(config, bc):
    """The table's 21 sizes (1 to 1000) at once: each on its own mesh, the meshes
    stacked and the pencil continued across the sizes (SemiInfinite.spectral_many),
    each size with its own estimate."""
    rows = [r for r in THRESHOLDS if r["configuration"] == config and r["bc"] == bc and r["mu_s"] == "0.272"]
    sizes = [float(r["size"]) for r in rows]
    L = ft.locus(config, sizes, material_of(rows[0]), bc=bc)
    assert L.route == "vectorised" and all(p.result.method == "spectral" for p in L.points)
    chk = Check(1e-12)
    for row, p in zip(rows, L.points, strict=True):
        chk((config, bc, row["size"]), p.result.excess, p.result.error_estimate, float(row["excess"]))
    worst, ratio = chk.done()
    assert ratio <= 1 / 3


@pytest.mark.parametrize("config", ["annular", "shear-gravity"])
@pytest.mark.parametrize("bc", ["neumann", "dirichlet"])
def test_the_spectral_route_meets_1e13_itself_from_tiny_to_large_sizes(config, bc):
    """No size from 1e-4 A (the smallest allowed) to 300 A, for mu_s 1e-4..10 and A
    1e-6..1e3, leaves the spectral route's own estimate above 1e-13 (relative): the
    threshold is never handed to a slower route for want of resolution (a 3-element
    mesh at the small sizes, whose mode fills the cut domain, left 1.7e-7, a fixed 4
    uniform elements 7e-10 at 1e-4 A)."""
    cfg = ft.configurations.get(config)
    walls = cfg.walls(bc=bc)
    for mu_s in (1e-4, 0.272, 10.0):
        for A in (1e-6, 1e3):
            mat = ft.DISKS.with_overrides(mu_s=mu_s, A=A)
            for size in np.geomspace(1e-4, 300.0, 15) * A:
                r = cfg.spectral(float(size), mat, walls, 1e-12)
                assert 0 < r.error <= 1e-13 * r.excess, (mat, size, r)
