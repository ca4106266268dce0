"""Every configuration and wall condition against the >= 35-digit mpmath table
(tests/data/make_references.py, an independent implementation)."""

import pytest
from conftest import REFERENCES, check_table, material_of

import flowthreshold as ft

CONFIGS = ("incline", "shear-gravity", "annular", "chute")


def _bc_surface(row):
    if row["configuration"] == "incline":
        return ("dirichlet", "dirichlet") if row["bc"] == "dirichlet-both" else ("dirichlet", None)
    return row["bc"], None


def _default(row):
    bc, surface = _bc_surface(row)
    r = ft.threshold(row["configuration"], row["size"], material_of(row), bc=bc, surface=surface)
    return r.excess, r.error_estimate


@pytest.mark.parametrize("config", CONFIGS)
def test_default_method_meets_1e12(config):
    rows = [r for r in REFERENCES if r["configuration"] == config]
    assert len(rows) >= 40
    check_table(_default, rows, rtol=1e-12)


def test_reference_table_covers_sizes_1_to_1000_and_dem_sizes():
    for config in ("shear-gravity", "annular", "chute"):
        for bc in ("neumann", "dirichlet"):
            sizes = {r["size"] for r in REFERENCES if r["configuration"] == config and r["bc"] == bc}
            assert {1.0, 1000.0, 11.75, 23.5, 47.0, 93.5, 11.0, 26.0, 51.0, 101.0, 10.0, 20.0, 30.0, 40.0, 60.0} <= sizes


def test_chute_spectral_route_agrees_with_table():
    # second, independent double-precision route for the chute (collocation
    # instead of Airy functions); 1e-10 because round-off in D^2 limits the
    # smallest widths (W/d = 1: domain 0.55 A) to ~5e-11.
    rows = [r for r in REFERENCES if r["configuration"] == "chute"]

    def spectral(row):
        r = ft.threshold("chute", row["size"], material_of(row), bc=row["bc"], method="spectral", rtol=1e-10)
        return r.excess, r.error_estimate

    check_table(spectral, rows, rtol=1e-10)


@pytest.mark.parametrize("config", ("shear-gravity", "annular", "chute"))
@pytest.mark.parametrize("bc", ("neumann", "dirichlet"))
def test_mpmath_closed_form_route(config, bc):
    rows = [r for r in REFERENCES if r["configuration"] == config and r["bc"] == bc
            and r["size"] in (1.0, 26.0, 200.0) and not r["mu_2"] and r["mu_s"] == "0.272"]
    assert len(rows) == 3

    def mp(row):
        r = ft.threshold(config, row["size"], bc=bc, method="mpmath")
        assert r.method == "mpmath"
        return r.excess, r.error_estimate

    check_table(mp, rows, rtol=4.5e-16)  # two roundings to double (table, result)


@pytest.mark.slow
@pytest.mark.parametrize("config", ("shear-gravity", "annular"))
def test_mpmath_route_full_table(config):
    rows = [r for r in REFERENCES if r["configuration"] == config]

    def mp(row):
        r = ft.threshold(config, row["size"], material_of(row), bc=row["bc"], method="mpmath")
        return r.excess, r.error_estimate

    check_table(mp, rows, rtol=4.5e-16)  # two roundings to double (table, result)
