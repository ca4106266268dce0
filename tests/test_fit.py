"""Calibration (flowthreshold.calibration): exact recovery from the tool's own forward
model, coverage of the 95% intervals over seeded noisy data sets, the empirical
h_stop law of glass beads, and bad data files."""

import json
import math

import numpy as np
import pytest

import flowthreshold as ft
from flowthreshold.calibration import fit, read_rows, rows_from_records
from flowthreshold.cli import main
from flowthreshold.errors import InputError

TRUE = ft.DISKS.with_overrides(A=0.8, mu_s=0.28)


def _rows(material, plan, sigma=None, rng=None):
    out = []
    for cfg, sizes in plan:
        for s in sizes:
            y = ft.threshold(cfg, s, material).threshold
            if rng is not None:
                y += rng.normal(0.0, sigma)
            row = {"configuration": cfg, "size": s, "threshold": y}
            if sigma is not None:
                row["sigma"] = sigma
            out.append(row)
    return out


def test_exact_recovery_of_A_and_mu_s_from_four_configurations():
    plan = [("incline", (5, 10, 20, 40)), ("annular", (11, 26, 51)), ("shear-gravity", (11.75, 23.5, 47)),
            ("chute", (10, 20, 40))]
    F = fit(_rows(TRUE, plan), ("A", "mu_s"))  # started from the disks preset, A = 0.9, mu_s = 0.272
    assert F.parameters["A"].value == pytest.approx(0.8, rel=1e-8)
    assert F.parameters["mu_s"].value == pytest.approx(0.28, rel=1e-8)
    assert np.max(np.abs(F.residuals)) < 1e-10 and F.trend is None


def test_exact_recovery_of_b_from_finite_speed_plateaus():
    """b enters through rows with a wall speed v: the model value there is mu_wall
    of the steady flow, not the threshold."""
    mat = ft.DISKS.with_overrides(b=1.4)
    rows = [{"configuration": "shear-gravity", "size": s, "v": v,
             "threshold": ft.flow("shear-gravity", s, v=v, material=mat).mu_wall}
            for s, v in ((11.75, 1e-3), (23.5, 1e-2), (47, 3e-2))]
    F = fit(rows, ("b",))
    assert F.parameters["b"].value == pytest.approx(1.4, rel=1e-8)
    with pytest.raises(InputError, match="b enters only through flow rows"):
        fit(_rows(TRUE, [("incline", (5, 10))]), ("b",))


@pytest.mark.parametrize("A,material", [(1.5, ft.DISKS), (3.0, ft.DISKS), (20.0, ft.DISKS),
                                        (1.2, ft.GLASS_BEADS)], ids=["1.5", "3", "20", "beads-1.2"])
def test_A_above_one_is_recovered(A, material):
    """From the presets' A (< 1) the optimiser's first step in log A lands on 0 (A = 1),
    where a finite-difference step relative to the parameter vanished and every such fit
    ended "not determined"; the Jacobian's steps are absolute now (calibration.STEP)."""
    truth = material.with_overrides(A=A)
    plan = [("annular", (5, 10, 20, 40))]
    assert fit(_rows(truth, plan), ("A",), material).parameters["A"].value == pytest.approx(A, rel=1e-8)
    # with noise (seeded, sigma 1e-3): the estimate within 4 standard errors, the profile interval about it
    p = fit(_rows(truth, plan, 1e-3, np.random.default_rng(7)), ("A",), material).parameters["A"]
    assert abs(p.value - A) <= 4 * p.stderr and p.stderr < 0.2 * A
    assert p.profile_ci95 is not None and p.profile_ci95[0] < p.value < p.profile_ci95[1]


@pytest.mark.parametrize("A,mu_s", [(0.1, 0.272), (0.01, 0.322)])
def test_a_fit_of_A_and_mu_s_does_not_stop_in_a_local_minimum(A, mu_s):
    """Chutes of W/A = 40..800 from the disks preset (A = 0.9, mu_s = 0.272): the
    joint fit alone went down a valley and stopped at A = 0.75, mu_s = 0.187 (chi^2
    1.4e-3 where the truth has 0), reported without a warning; the second start, A
    fitted alone first, finds the truth."""
    truth = ft.DISKS.with_overrides(A=A, mu_s=mu_s)
    F = fit(_rows(truth, [("chute", tuple(s * max(A, 0.2) for s in (10, 20, 40, 80)))]), ("A", "mu_s"))
    assert F.parameters["A"].value == pytest.approx(A, rel=1e-8)
    assert F.parameters["mu_s"].value == pytest.approx(mu_s, rel=1e-9)
    assert F.chi2 < 1e-24


def test_a_fit_that_does_not_converge_says_so(monkeypatch, tmp_path, capsys):
    import flowthreshold.calibration as cal

    monkeypatch.setattr(cal, "MAX_EVALUATIONS", 2)
    rows = _rows(TRUE, [("annular", (5, 10, 20, 40))])
    with pytest.raises(ft.ConvergenceError, match="did not converge in 2 evaluations"):
        fit(rows, ("A",))
    path = tmp_path / "d.csv"
    path.write_text("configuration,size,threshold\n" + "".join(f"annular,{r['size']},{r['threshold']!r}\n" for r in rows))
    assert main(["fit", str(path), "-q"]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "did not converge" in err and "Traceback" not in err


def test_an_exact_fit_has_correlations_but_no_errors(tmp_path, capsys):
    """As many rows as parameters (no sigma): no residual variance, so no standard errors
    or intervals ("n/a", JSON null), but the correlations, which do not depend on it; the
    profile interval is not sought (it used to end in an internal error)."""
    truth = ft.DISKS.with_overrides(A=1.8, mu_s=0.01)
    rows = _rows(truth, [("annular", (5, 10))])
    F = fit(rows, ("A", "mu_s"))
    assert F.parameters["A"].value == pytest.approx(1.8, rel=1e-7)
    assert F.parameters["mu_s"].value == pytest.approx(0.01, rel=1e-6)
    assert math.isnan(F.parameters["A"].stderr) and F.parameters["A"].profile_ci95 is None
    assert 0.5 < abs(F.correlation[0, 1]) <= 1.0
    assert any("as many parameters as rows" in w for w in F.warnings)
    path = tmp_path / "d.csv"
    path.write_text("configuration,size,threshold\n" + "".join(f"annular,{r['size']},{r['threshold']!r}\n" for r in rows))
    assert main(["fit", str(path), "--fit", "A,mu_s", "-q"]) == 0
    out = capsys.readouterr().out
    assert "n/a" in out and "nan" not in out
    assert main(["fit", str(path), "--fit", "A,mu_s", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["parameters"]["A"]["stderr"] is None and abs(d["correlation"][0][1]) > 0.5


@pytest.mark.slow
def test_intervals_cover_the_truth_at_their_level():
    """200 seeded data sets (incline and Dirichlet planar shear, closed forms, sigma
    = 0.002): the 95% intervals of A contain the truth in 90-98% of them, Wald and
    profile alike; the reduced chi^2 averages 1."""
    rng = np.random.default_rng(20261214)
    plan = [("incline", (3, 5, 8, 12, 20, 30)), ("planar-shear", (4, 6, 9, 14))]
    mat = TRUE
    wald = prof = 0
    chis = []
    for _ in range(200):
        data = _rows(mat, [(c, s) for c, s in plan[:1]], 0.002, rng)
        data += [{"configuration": "planar-shear", "size": s, "bc": "dirichlet", "sigma": 0.002,
                  "threshold": ft.threshold("planar-shear", s, mat, bc="dirichlet").threshold + rng.normal(0, 0.002)}
                 for s in plan[1][1]]
        F = fit(data, ("A", "mu_s"))
        lo, hi = F.parameters["A"].ci95
        wald += lo <= 0.8 <= hi
        plo, phi = F.parameters["A"].profile_ci95
        prof += plo <= 0.8 <= phi
        chis.append(F.chi2_reduced)
    assert 180 <= wald <= 196 and 180 <= prof <= 196, (wald, prof)
    assert 0.85 < float(np.mean(chis)) < 1.15


def test_the_empirical_hstop_law_of_glass_beads_is_fitted_with_its_trend():
    """Pouliquen's h_stop law (Gray and Edwards 2014) at 21.5 to 30 deg: NGF's
    H_stop ~ (tan theta - mu_s)^(-1/2) cannot follow its (tan theta - tan theta_1)^(-1),
    and the fit says so."""
    t1, t2 = math.tan(math.radians(20.90)), math.tan(math.radians(32.76))
    recs = []
    for ang in np.linspace(21.5, 30.0, 18):
        t = math.tan(math.radians(float(ang)))
        recs.append({"angle_deg": float(ang), "H": 1.65 * ((t2 - t1) / (t - t1) - 1)})
    F = fit(rows_from_records(recs, "incline"), ("A",), ft.GLASS_BEADS)
    assert 0.45 < F.parameters["A"].value < 0.65
    assert F.trend is not None and "does not fit the whole range" in F.trend
    lo, hi = F.parameters["A"].profile_ci95
    assert lo < F.parameters["A"].value < hi


@pytest.mark.parametrize("text,match", [
    ("configuration,size,threshold\nannulus,26,0.35\n", "row 2: .*annulus"),
    ("configuration,size\nannular,26\n", "row 2: no 'threshold'"),
    ("configuration,size,threshold\nannular,twenty,0.35\n", "row 2: size='twenty' is not a number"),
    ("configuration,size,threshold\nannular,26,0.36\nannular,-3,0.35\n", "row 3: size=-3 is out of range"),
    ("configuration,size,threshold\nannular,26,0.25\n", "row 2: threshold=0.25 is below mu_s=0.272"),
    ("configuration,size,threshold,sigma\nannular,26,0.36,0.01\nannular,11,0.42,\n", "sigma on every row"),
    ("size,threshold\n26,0.36\n", "no configuration"),
])
def test_bad_data_files_are_one_line_exit_2(tmp_path, capsys, text, match):
    path = tmp_path / "d.csv"
    path.write_text(text)
    rc = main(["fit", str(path), "--fit", "A"])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1 and "Traceback" not in err
    assert __import__("re").search(match, err), err
    with pytest.raises(InputError):
        fit(read_rows(path), ("A",))


def test_fit_json_schema_and_residual_csv(tmp_path, capsys):
    path = tmp_path / "d.csv"
    rows = _rows(TRUE, [("incline", (5, 10, 20, 40)), ("chute", (10, 20, 40))])
    path.write_text("configuration,size,threshold\n" + "".join(f"{r['configuration']},{r['size']},{r['threshold']!r}\n"
                                                             for r in rows))
    out = tmp_path / "res.csv"
    rc = main(["fit", str(path), "--fit", "A,mu_s", "--json", "--csv", str(out)])
    d = json.loads(capsys.readouterr().out)
    assert rc == 0 and set(d["parameters"]) == {"A", "mu_s"}
    assert set(d["parameters"]["A"]) == {"value", "stderr", "ci95", "profile_ci95"}
    assert set(d["parameters"]["mu_s"]) == {"value", "stderr", "ci95"}
    assert d["chi2_reduced"] is None and d["trend"] is None and len(d["residuals"]) == 7
    assert d["parameters"]["A"]["value"] == pytest.approx(0.8, rel=1e-8)
    assert len(out.read_text().splitlines()) == 8


def test_residuals_at_the_models_rounding_carry_no_trend():
    from flowthreshold.calibration import TREND_FLOOR, FitRow, _trend

    cfg = ft.configurations.get("annular")
    rows = [FitRow(cfg, s, 0.3) for s in (2.0, 4.0, 8.0, 16.0, 32.0, 64.0, 128.0, 256.0)]
    ranked = np.linspace(1.0, -1.0, len(rows))  # perfectly ranked with size: rho = -1
    assert _trend(rows, 0.3 * TREND_FLOOR * ranked) is None  # at the rounding floor: no trend read
    line = _trend(rows, 1e-3 * ranked)
    assert line is not None and "rho = -1.00" in line and "above the model at small sizes" in line


def test_a_profile_interval_that_reaches_the_search_bound_says_so():
    """Thresholds that rise with size (no size effect of this sign exists in the
    model): the best A is small and the profile interval runs into A's lower search
    bound, 1e-6, which is then no end of an interval: a warning says A is not bounded
    below."""
    rows = [{"configuration": "annular", "size": s, "threshold": t} for s, t in ((5, 0.30), (10, 0.33), (20, 0.36))]
    F = fit(rows, ("A",))
    assert F.parameters["A"].profile_ci95[0] == pytest.approx(1e-6, rel=1e-12)
    assert any("do not bound A below" in w for w in F.warnings)
    assert not any("bound A above" in w for w in F.warnings)


def test_fit_reports_its_three_stages():
    """The progress callback (the command line's bar): the fit, the second start, the
    profile interval."""
    calls = []
    fit(_rows(TRUE, [("annular", (5, 10, 20, 40))], 1e-3, np.random.default_rng(1)), ("A", "mu_s"),
        progress=lambda done, total: calls.append((done, total)))
    assert calls == [(1, 3), (2, 3), (3, 3)]
