"""Generic solver: convergence order, fields from text (expression parser, CSV
profiles), thresholds along a parameter, exact answers derived here, and the
`eigen` / `phase` commands."""

import csv
import json
import math

import numpy as np
import pytest
from scipy.optimize import brentq

import flowthreshold as ft
from flowthreshold.cli import main
from flowthreshold.stability.collocation import pick
from flowthreshold.stability.fields import parse_expression, read_profile
from flowthreshold.stability.problem import StabilityProblem
from flowthreshold.stability.solver import _Disc, _persistent_top, growth_rate
from flowthreshold.stability.study import eigen_study
from flowthreshold.stability.threshold import parameter_threshold

MU_S, A2 = 0.272, 0.81


def _lam(p, n):
    d = _Disc(p, p.domain[1]).solve(n)
    return d.values[pick(d.values, "largest")].real


CHUTE = lambda x: 0.35 * np.abs(x) / 10.0  # noqa: E731  chute field of W = 20 at mu_w = 0.35


def _chute_ref():
    return _lam(StabilityProblem(CHUTE, (0.0, 10.0), ft.DISKS), 48)


# ---------------------------------------------------------------- convergence order

def test_smooth_field_converges_geometrically():
    """Analytic coefficients: error ~ rho^-n.  Measured on the half chute: the
    error falls by >= 10x every 2 points from n = 6 to 14 (a geometric rate)."""
    ref = _chute_ref()
    p = StabilityProblem(CHUTE, (0.0, 10.0), ft.DISKS)
    errs = [abs(_lam(p, n) - ref) for n in (6, 8, 10, 12, 14)]
    assert errs[0] > 1e-5 and errs[-1] < 1e-10
    assert all(b < 0.1 * a for a, b in zip(errs, errs[1:], strict=False))


def test_kink_converges_like_n_to_minus_2_without_breakpoint_spectrally_with_it():
    """mu ~ |x| across the full chute: on one grid the kink limits the growth
    rate to algebraic convergence, slope -2 in log-log (measured -1.8, -1.9
    between n = 128, 256, 512); with the breakpoint at 0 (found automatically
    for abs()) two elements converge like the smooth half-domain problem."""
    ref = _chute_ref()
    one = StabilityProblem(CHUTE, (-10.0, 10.0), ft.DISKS)
    ns = np.array([128, 256, 512])
    errs = np.array([abs(_lam(one, n) - ref) for n in ns])
    slope = np.polyfit(np.log(ns), np.log(errs), 1)[0]
    assert -2.4 < slope < -1.6
    assert errs[-1] > 1e-9  # far from 1e-10 even at n = 512
    r = eigen_study(field="0.35*abs(x)/10", domain=(-10.0, 10.0))
    assert abs(r.growth_rate - ref) <= r.error_estimate <= 1e-12 and r.resolution <= 48


def test_jump_in_the_field_exact_answer():
    """Piecewise-constant source, S = s1 on [0, a), -s2 on (a, L], g'(0) = 0, g(L) = 0
    (derived here): g = cos(kx) and sinh(q(L - x)) with A^2 k^2 = s1 - lambda,
    A^2 q^2 = lambda + s2, matched in g'/g at a: k tan(ka) = q coth(q(L - a))."""
    s1, s2, a, L = 0.1, 0.2, 5.0, 12.0

    def F(lam):
        k, q = math.sqrt((s1 - lam) / A2), math.sqrt((lam + s2) / A2)
        return k * math.tan(k * a) - q / math.tanh(q * (L - a))

    lo = s1 - A2 * (math.pi / (2 * a)) ** 2
    exact = brentq(F, lo + 1e-12, s1 - 1e-12, xtol=1e-16, rtol=1e-15)
    field = lambda x: np.where(x < a, MU_S + s1, MU_S - s2)  # noqa: E731
    p = StabilityProblem(field, (0.0, L), ft.DISKS, bc_right="dirichlet", breakpoints=(a,))
    r = growth_rate(p, rtol=1e-12)
    assert abs(r.growth_rate - exact) <= r.error_estimate <= 1e-12
    assert np.all(r.eigenfunction > -1e-12)


def test_pchip_profile_converges_like_h4_and_is_exact_for_linear_data(tmp_path):
    """CSV profiles are PCHIP-interpolated and solved element by element, so the
    only error left is the interpolation's: for a smooth field sampled at
    spacing h the growth rate converges like h^4 (measured slope 3.97)."""
    exact = eigen_study(field="0.4*exp(-x/4)", domain=(0.0, 10.0), bc_right="dirichlet").growth_rate
    errs, hs = [], []
    for n in (21, 41, 81):
        xs = np.linspace(0.0, 10.0, n)
        path = tmp_path / f"p{n}.csv"
        path.write_text("x,mu\n" + "".join(f"{x!r},{0.4 * math.exp(-x / 4)!r}\n" for x in xs.tolist()))
        r = eigen_study(field_csv=str(path), bc_right="dirichlet")
        errs.append(abs(r.growth_rate - exact))
        hs.append(xs[1] - xs[0])
    slope = np.polyfit(np.log(hs), np.log(errs), 1)[0]
    assert 3.5 < slope < 4.5
    lin = tmp_path / "lin.csv"
    lin.write_text("# a comment line\nz,mu,extra\n0,0.40,a\n3,0.37,b\n10,0.30,c\n")
    r = eigen_study(field_csv=str(lin), bc_right="dirichlet")
    e = eigen_study(field="0.4 - 0.01*x", domain=(0.0, 10.0), bc_right="dirichlet")
    assert abs(r.growth_rate - e.growth_rate) <= 1e-12


def test_spurious_mode_rejected_by_two_resolutions():
    coarse = np.array([5.0, 0.1, -1.0, -3.0 + 2j])  # 5.0 has no partner at the finer resolution
    fine = np.array([0.1 + 1e-12, -1.0, -7.0, 4.0])
    assert _persistent_top(coarse, fine, 1.0) == (1, 0)
    assert _persistent_top(np.array([5.0]), np.array([4.0]), 1.0) == (-1, -1)


# ---------------------------------------------------------------- thresholds along a parameter

def test_generalized_eigenproblem_matches_root_finding():
    """mu = mu_w/(1 + x/23.5) on 0:60 (affine in mu_w): the pencil and Brent on
    lambda(mu_w) = 0 are two routes to one number."""
    f = lambda x, mu_w: mu_w / (1 + x / 23.5)  # noqa: E731
    direct = parameter_threshold(f, (0.0, 60.0), "mu_w")
    brent = parameter_threshold(f, (0.0, 60.0), "mu_w", bracket=(0.28, 0.6))
    assert direct.method == "generalized eigenproblem" and brent.method == "brentq"
    assert abs(direct.value - brent.value) <= direct.error_estimate + brent.error_estimate <= 1e-10
    # at the threshold the growth rate vanishes and the mode is the ground state
    r = growth_rate(StabilityProblem(lambda x: f(x, direct.value), (0.0, 60.0)))
    assert abs(r.growth_rate) < 1e-11
    assert np.all(direct.eigenfunction > -1e-10)


def test_uniform_layer_threshold_exact():
    # mu = mu_w on [0, H], g'(0) = 0, g(H) = 0: mu_w = mu_s + A^2 (pi/2H)^2
    r = parameter_threshold(lambda x, m: m + 0 * x, (0.0, 7.0), "mu_w", bc_right="dirichlet")
    exact = MU_S + A2 * (math.pi / 14.0) ** 2
    assert abs(r.value - exact) <= r.error_estimate <= 1e-12


def test_non_affine_parameter_needs_and_uses_a_bracket():
    # threshold in the loading length l of the shear field at mu_w = 0.33: between the DEM sizes
    f = lambda x, ell: 0.33 / (1 + x / ell)  # noqa: E731
    with pytest.raises(ft.InputError, match="bracket"):
        parameter_threshold(f, (0.0, math.inf), "l")
    r = parameter_threshold(f, (0.0, math.inf), "l", bracket=(5.0, 100.0))
    assert ft.threshold("shear-gravity", r.value).threshold == pytest.approx(0.33, abs=1e-10)


def test_no_threshold_is_reported():
    with pytest.raises(ft.NoThresholdError, match="flows already"):  # lambda(0) > 0
        parameter_threshold(lambda x, p: 0.5 + p * x, (0.0, 10.0), "p")
    with pytest.raises(ft.NoThresholdError, match="negative"):  # lambda < 0 across the bracket
        parameter_threshold(lambda x, ell: 0.2 / (1 + x / ell), (0.0, 50.0), "l", bracket=(1.0, 10.0))
    with pytest.raises(ft.InputError, match="must be >= 0"):  # mu does not depend on p
        parameter_threshold(lambda x, p: 0.2 + 0 * x * p, (0.0, 10.0), "p")


# ---------------------------------------------------------------- the expression parser

@pytest.mark.parametrize("text,x,expected", [
    ("-x^2", 3.0, -9.0),
    ("2^3^2", 0.0, 512.0),
    ("2**-1", 0.0, 0.5),
    ("max(x, 1, 2) + min(x, -1)", 3.0, 2.0),
    ("sqrt(abs(x)) * exp(log(2)) / tanh(1e3)", -4.0, 4.0),
    ("sin(pi/2) + cos(0) - 1.5e-1", 0.0, 1.85),
    ("mu_w*(26/r)^2", 52.0, 0.1),
])
def test_expression_values(text, x, expected):
    e = parse_expression(text)
    assert float(e(np.array([x]), **({"mu_w": 0.4} if "mu_w" in text else {}))[0]) == pytest.approx(expected, rel=1e-14)


@pytest.mark.parametrize("text", [
    "__import__('os').system('true')", "x.__class__", "lambda: 1", "eval(x)", "open('f')", "x; 1", "[x]",
    "x if x else 1", "'a'", "x @ x", "1 +", "(x", "x)", "", "sqrt(x, 2)", "min(x)", "x y", "2 ** ** 2",
    "(" * 100 + "x" + ")" * 100, "x" + "+x" * 600, "x and 1", "import os",
])
def test_hostile_or_broken_expressions_rejected(text):
    with pytest.raises(ft.InputError):
        parse_expression(text)


def test_kinks_are_found():
    e = parse_expression("abs(x - 1.25) + max(x, 3*x - 6)")
    assert e.kinks((0.0, 10.0), {}) == pytest.approx((1.25, 3.0), abs=1e-12)


def test_profile_validation(tmp_path):
    cases = {
        "x,mu\n0,0.3\n1,0.3\n": "at least 3|3 to",
        "x,mu\n0,0.3\n1,abc\n2,0.3\n": "'abc' is not a number",
        "x,mu\n0,0.3\n2,0.3\n1,0.3\n": "not strictly increasing",
        "x,mu\n0,0.3\n1,0.3\n1,0.3\n": "not strictly increasing",
        "x,m\n0,0.3\n1,0.3\n2,0.3\n": "lacks",
        "x,mu\n0,0.3\n1,nan\n2,0.3\n": "finite",
        "": "empty",
    }
    for k, (text, msg) in enumerate(cases.items()):
        path = tmp_path / f"c{k}.csv"
        path.write_text(text)
        with pytest.raises(ft.InputError, match=msg):
            read_profile(str(path))


# ---------------------------------------------------------------- commands

def _run(capsys, *args):
    rc = main(list(args))
    out, err = capsys.readouterr()
    return rc, out, err


def test_eigen_command_threshold_and_growth_rate(capsys, tmp_path):
    rc, out, _ = _run(capsys, "eigen", "--field", "mu_w*(26/r)^2", "--geometry", "cylindrical", "--domain", "26:inf",
                      "--bc-left", "neumann", "--threshold-in", "mu_w", "--json")
    assert rc == 0
    d = json.loads(out)
    closed = ft.threshold("annular", 26.0)
    assert abs(d["value"] - closed.threshold) <= d["error_estimate"] + closed.error_estimate <= 1e-10
    prof = tmp_path / "profile.csv"
    prof.write_text("x,mu\n" + "".join(f"{x},{0.40 - 0.002 * x}\n" for x in range(0, 61, 5)))
    mode = tmp_path / "mode.csv"
    rc, out, _ = _run(capsys, "eigen", "--field-csv", str(prof), "--bc-left", "neumann", "--bc-right", "neumann",
                      "--json", "--csv", str(mode))
    assert rc == 0
    d = json.loads(out)
    e = eigen_study(field="0.40 - 0.002*x", domain=(0.0, 60.0))
    assert abs(d["growth_rate"] - e.growth_rate) <= d["error_estimate"] + e.error_estimate <= 1e-10
    assert d["flows"] is True
    with mode.open() as fh:
        rows = list(csv.DictReader(fh))
    assert rows[0].keys() == {"x", "g"} and len(rows) > 20


def test_eigen_command_robin_and_text(capsys):
    q, L = 0.3, 4.0
    k = -q * math.tan(q * L)
    rc, out, _ = _run(capsys, "eigen", "--field", "0.35", "--domain", f"0:{L}", "--bc-right", f"robin:{k!r}", "--json")
    assert rc == 0 and json.loads(out)["growth_rate"] == pytest.approx((0.35 - MU_S) - A2 * q * q, abs=1e-12)
    rc, out, _ = _run(capsys, "eigen", "--field", "mu_w/(1 + x/23.5)", "--domain", "0:60", "--threshold-in", "mu_w")
    assert rc == 0 and out.startswith("threshold mu_w = 0.3202106708")


@pytest.mark.parametrize("args,msg", [
    (["--field", "x.__class__", "--domain", "0:1"], "unexpected '.'"),
    (["--field", "0.3*x", "--domain", "1:1"], "domain"),
    (["--field", "0.3*x", "--domain", "0:5", "--bc-right", "decay"], "decay"),
    (["--field", "0.3*x", "--domain", "0:inf", "--bc-right", "neumann"], "infinite end"),
    (["--field", "mu_w*x", "--domain", "0:1", "--threshold-in", "q"], "'q' is not in the expression"),
    (["--field", "mu_w*x", "--domain", "0:1"], "no value"),
    (["--field", "0.3*x", "--domain", "0:1", "--bc-left", "robin"], "robin:k"),
    (["--field", "0.3*x"], "domain"),
    (["--field-csv", "/nonexistent/p.csv"], "cannot be read"),
    (["--field", "0.3*x", "--domain", "0:1", "--param", "mu_w"], "name=value"),
    (["--field", "0.3", "--domain", "0:inf"], "does not decay"),
    (["--field", "0.3*x", "--domain", "0:1", "--csv", "/nonexistent/dir/m.csv"], "does not exist"),
])
def test_eigen_command_bad_input(capsys, args, msg):
    rc, out, err = _run(capsys, "eigen", *args)
    assert rc == 2 and out == ""
    assert err.count("\n") == 1 and err.startswith("error: ") and msg in err and "Traceback" not in err


def test_phase_command_grid_csv(capsys, tmp_path):
    path = tmp_path / "phase.csv"
    rc, _, _ = _run(capsys, "phase", "chute", "--mu-wall", "0.28:0.5:12", "--size", "5:200:6", "--csv", str(path))
    assert rc == 0
    with path.open() as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 72
    assert {"configuration", "size", "mu_wall", "growth_rate", "flows"} <= rows[0].keys()
    for r in rows:  # the sign of lambda agrees with the closed-form threshold at every point
        assert (r["flows"] == "True") == (float(r["mu_wall"]) > float(r["threshold"]))
        assert (r["flows"] == "True") == (float(r["growth_rate"]) > 0)
    rc, _, err = _run(capsys, "phase", "chute", "--mu-wall", "0.5:0.28:12", "--csv", str(tmp_path / "x.csv"))
    assert rc == 2 and "a < b" in err and not (tmp_path / "x.csv").exists()


def test_threshold_dem_cells(capsys):
    rc, out, _ = _run(capsys, "threshold", "annular", "--size", "26", "--method", "eigen", "--outer-radius", "52",
                      "--json")
    d = json.loads(out)
    assert rc == 0 and d["outer"] == 52.0 and d["method"] == "eigen"
    # the outer wall at 2R barely matters (the mode has decayed by exp(-9) there): same to 1e-8
    assert d["threshold"] == pytest.approx(ft.threshold("annular", 26.0).threshold, abs=1e-8)
    near = ft.threshold("annular", 26.0, outer=30.0)  # a close outer wall confines: threshold rises (Neumann)
    assert near.threshold != pytest.approx(d["threshold"], abs=1e-6)
    rc, out, _ = _run(capsys, "threshold", "shear-gravity", "--size", "47", "--method", "eigen", "--depth", "60",
                      "--json")
    assert rc == 0 and json.loads(out)["outer"] == 60.0
    for args, msg in ((["annular", "--size", "26", "--depth", "60"], "shear-gravity only"),
                      (["chute", "--size", "26", "--outer-radius", "60"], "annular only"),
                      (["annular", "--size", "26", "--outer-radius", "20"], "out of range"),
                      (["annular", "--size", "26", "--outer-radius", "52", "--method", "mpmath"], "auto, eigen")):
        rc, out, err = _run(capsys, "threshold", *args)
        assert rc == 2 and msg in err and err.count("\n") == 1
