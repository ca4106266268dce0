"""The generic solver on ordinary fields a user will try, against references made
by another method (tests/data/generic.csv: Taylor-series shooting in mpmath,
make_generic_references.py), and against answers derived here."""

import math

import numpy as np
import pytest
from conftest import GENERIC, Check
from scipy.optimize import brentq
from scipy.special import jn_zeros

import flowthreshold as ft
from flowthreshold.errors import ConvergenceError, InputError, NoThresholdError
from flowthreshold.stability.fields import parse_expression
from flowthreshold.stability.problem import BC, StabilityProblem
from flowthreshold.stability.study import eigen_study
from flowthreshold.stability.threshold import Family, parameter_threshold

MU_S, A2 = 0.272, 0.81
G = lambda x, c, w, p=2: np.exp(-(((x - c) / w) ** p))  # noqa: E731
INF = math.inf

# case: (field, domain, keyword arguments of StabilityProblem)
CASES = {
    "gauss-w0.5": (lambda x: 0.2 + 1.0 * G(x, 50, 0.5), (0.0, 100.0), {}),
    "gauss-w0.2-dd": (lambda x: 0.2 + 2 * G(x, 50, 0.2), (0.0, 100.0), {"bc_left": "dirichlet", "bc_right": "dirichlet"}),
    "supergauss": (lambda x: 0.26 + 0.0120001 * G(x, 5, 0.05, 4), (0.0, 10.0),
                   {"bc_left": "dirichlet", "bc_right": "dirichlet"}),
    "gauss-w0.01": (lambda x: 0.2 + 0.0721 * G(x, 5, 0.01), (0.0, 10.0), {}),
    "robin-surface": (lambda x: 0.3 - 0.01 * x, (0.0, 10.0), {"bc_left": "robin:-50", "bc_right": "robin:-50"}),
    "far-feature": (lambda x: 0.2 + 0.2 * G(x, 1000, 3), (0.0, INF), {}),
    "weak-bound": (lambda x: 0.2 + 0.01 * G(x, 0, 1), (0.0, INF), {}),
    "bound-0.012": (lambda x: 0.2 + 0.012 * G(x, 0, 3), (0.0, INF), {}),
    "wall-exp": (lambda x: 0.2 + 0.1 * np.exp(-(1000 - x) / 2), (0.0, 1000.0), {"bc_right": "dirichlet"}),
    "two-wells": (lambda x: 0.2 + 0.1 * G(x, 25, 2) + 0.1 * G(x, 55, 2), (0.0, 80.0), {}),
    "two-wells-1e-2": (lambda x: 0.2 + 0.11 * G(x, 25, 2) + 0.1 * G(x, 55, 2), (0.0, 80.0), {}),
    "two-wells-A0.3": (lambda x: 0.2 + 0.1 * G(x, 25, 2) + 0.1 * G(x, 55, 2), (0.0, 80.0),
                       {"material": ft.DISKS.with_overrides(A=0.3)}),
    "two-wells-A0.1": (lambda x: 0.2 + 0.1 * G(x, 25, 2) + 0.1 * G(x, 55, 2), (0.0, 80.0),
                       {"material": ft.DISKS.with_overrides(A=0.1)}),
    "off-centre-bump": (lambda x: 0.2 + 0.1 * G(x, 30, 3), (0.0, 100.0), {}),
    "tanh-front": (lambda x: 0.3 + 0.05 * np.tanh((x - 5) / 0.01), (0.0, 10.0), {}),
    "pole-outside": (lambda x: 0.25 + 0.01 / x, (0.01, 20.0), {}),
    "coulomb-tail": (lambda x: 0.262 + 0.05 / (1 + x), (0.0, INF), {}),
    "spherical-gauss": (lambda r: 0.4 * G(r, 0, 7), (0.0, INF), {"geometry": "spherical"}),
    "end-sqrt": (lambda x: 0.3 - 0.05 * np.sqrt(x), (0.0, 10.0), {}),
}
EXPRESSIONS = {  # the same fields as text, through the command line's parser (kinks found by it)
    "sqrt-kink": ("0.35-0.02*sqrt((x-3)^2)", (0.0, 10.0)),
}


def test_reference_table_is_complete():
    assert set(CASES) | set(EXPRESSIONS) <= set(GENERIC)


@pytest.mark.parametrize("case", sorted(CASES))
def test_generic_field_against_shooting(case):
    """The growth rate within 1e-10 of the shooting reference (relative to the
    operator's scale), the estimate above 3x the actual error."""
    field, domain, kw = CASES[case]
    r = ft.growth_rate(StabilityProblem(field, domain, **kw), rtol=1e-10)
    ref = float(GENERIC[case]["value"])
    err = abs(r.growth_rate - ref)
    assert err <= 1e-10 * max(abs(ref), 0.072), (case, r.growth_rate, ref)
    assert err * 3 <= r.error_estimate, (case, err, r.error_estimate)
    assert r.converged and r.bound


@pytest.mark.parametrize("case", sorted(EXPRESSIONS))
def test_generic_expression_against_shooting(case):
    text, domain = EXPRESSIONS[case]
    st = eigen_study(field=text, domain=domain)
    ref = float(GENERIC[case]["value"])
    chk = Check(1e-10)
    chk(case, st.result.growth_rate, st.result.error_estimate, ref)
    chk.done()
    assert st.inputs["field"] == text


def test_near_degenerate_wells_are_flagged():
    """Mirror-symmetric wells: the gap to the second eigenvalue is reported (1.4e-11
    at A = 0.3, above the tolerance 7e-12, so not flagged); at A = 0.1 it is far
    below the tolerance: the eigenvalue is still exact and the result says the
    eigenfunction is not unique."""
    field, domain, kw = CASES["two-wells-A0.3"]
    r = ft.growth_rate(StabilityProblem(field, domain, **kw), rtol=1e-10)
    assert 1e-12 < r.gap < 1e-10 and not r.degenerate
    field, domain, kw = CASES["two-wells-A0.1"]
    r = ft.growth_rate(StabilityProblem(field, domain, **kw), rtol=1e-10)
    assert r.degenerate and "near-degenerate" in r.message
    field, domain, kw = CASES["two-wells-1e-2"]
    assert not ft.growth_rate(StabilityProblem(field, domain, **kw)).degenerate


def test_the_whole_user_domain_is_meshed():
    field, domain, kw = CASES["wall-exp"]
    r = ft.growth_rate(StabilityProblem(field, domain, **kw))
    assert r.domain_used == (0.0, 1000.0) and r.extent[0] == 0.0  # the mode spans the whole layer
    field, domain, kw = CASES["far-feature"]
    r = ft.growth_rate(StabilityProblem(field, domain, **kw))
    assert abs(r.peak - 1000.0) < 3 and r.domain_used[1] > 1000.0


@pytest.mark.parametrize("depth", [0.15, 0.4])
def test_no_bound_state_is_the_continuum_edge(depth):
    """A well too weak (or too close to a Dirichlet wall) to bind on a semi-infinite
    domain: the top of the spectrum is S(inf), said so.  That there is no bound
    state is proved here, not assumed: with V = -(mu - mu(inf)) and a Dirichlet
    wall, Bargmann's bound says the number of bound states is below
    int x |V| dx / A^2, which is < 1 for both wells (0.13 and 0.35 / 0.81)."""
    from scipy.integrate import quad

    bargmann = quad(lambda x: x * depth * G(x, 1, 0.5), 0, 20, epsabs=1e-14)[0] / A2
    assert bargmann < 1
    p = StabilityProblem(lambda x: 0.2 + depth * G(x, 1, 0.5), (0.0, INF), bc_left="dirichlet")
    r = ft.growth_rate(p, rtol=1e-10)
    assert r.growth_rate == pytest.approx(0.2 - MU_S, abs=1e-15) and not r.bound
    assert "continuous spectrum" in r.message and r.error_estimate < 1e-10


# ---------------------------------------------------------------- answers derived here

@pytest.mark.parametrize("geometry,k", [("cartesian", math.pi / 2), ("cylindrical", None), ("spherical", math.pi)])
def test_uniform_field_exact(geometry, k):
    """mu const on [0, R], regular centre, g(R) = 0: lambda = (mu - mu_s) - A^2 k^2/R^2,
    k = pi/2 (slab), j_{0,1} (disk), pi (ball: g = sin(pi r/R)/r)."""
    R, mu = 7.0, 0.4
    k = jn_zeros(0, 1)[0] if k is None else k
    r = ft.growth_rate(StabilityProblem(lambda x: mu + 0 * x, (0.0, R), ft.DISKS, geometry, "neumann", "dirichlet"))
    exact = (mu - MU_S) - A2 * k**2 / R**2
    assert abs(r.growth_rate - exact) * 3 <= r.error_estimate <= 1e-13
    assert np.all(r.eigenfunction > -1e-12)


def test_robin_end_exact():
    """g' = k g at x = L with k = -q tan(q L), Neumann at 0: g = cos(q x), lambda = S - A^2 q^2."""
    q, L, mu = 0.3, 4.0, 0.35
    p = StabilityProblem(lambda x: mu + 0 * x, (0.0, L), bc_right=BC("robin", -q * math.tan(q * L)))
    r = ft.growth_rate(p)
    assert abs(r.growth_rate - ((mu - MU_S) - A2 * q * q)) * 3 <= r.error_estimate


def test_robin_text_form_is_accepted_by_the_library():
    p = StabilityProblem(lambda x: 0.3 - 0.01 * x, (0.0, 10.0), bc_left="robin:-50", bc_right="robin:-50")
    assert p.bc_left == BC("robin", -50.0)
    with pytest.raises(InputError, match="allowed: robin:k"):
        BC.parse("robin")


def test_jump_in_the_field_exact():
    """S = s1 on [0, a), -s2 on (a, L], g'(0) = 0, g(L) = 0 (derived here): cos(kx)
    and sinh(q(L - x)), A^2 k^2 = s1 - lambda, A^2 q^2 = lambda + s2, matched in
    g'/g at a: k tan(k a) = q coth(q (L - a))."""
    s1, s2, a, L = 0.1, 0.2, 5.0, 12.0

    def F(lam):
        k, q = math.sqrt((s1 - lam) / A2), math.sqrt((lam + s2) / A2)
        return k * math.tan(k * a) - q / math.tanh(q * (L - a))

    lo = s1 - A2 * (math.pi / (2 * a)) ** 2
    exact = brentq(F, lo + 1e-12, s1 - 1e-12, xtol=1e-17, rtol=1e-15)
    p = StabilityProblem(lambda x: np.where(x < a, MU_S + s1, MU_S - s2), (0.0, L), bc_right="dirichlet",
                         breakpoints=(a,))
    r = ft.growth_rate(p, rtol=1e-12)
    assert abs(r.growth_rate - exact) * 3 <= r.error_estimate <= 1e-12


def test_chute_field_with_a_kink_at_the_centre():
    """The full chute |x| on [-W/2, W/2] (kink found by the parser) equals the half
    chute with a symmetry wall: one number by two problems."""
    full = eigen_study(field="0.35*abs(x)/10", domain=(-10.0, 10.0)).result
    half = ft.growth_rate(StabilityProblem(lambda x: 0.35 * x / 10, (0.0, 10.0)))
    assert abs(full.growth_rate - half.growth_rate) <= full.error_estimate + half.error_estimate


def test_kinks_the_parser_finds():
    assert parse_expression("0.35-0.02*sqrt((x-3)^2)").kinks((0.0, 10.0), {}) == pytest.approx((3.0,), abs=1e-12)
    assert parse_expression("0.3+0.05*abs(x-2)").kinks((0.0, 10.0), {}) == pytest.approx((2.0,), abs=1e-12)
    assert parse_expression("min(0.3, 0.4-0.01*x)").kinks((0.0, 20.0), {}) == pytest.approx((10.0,), abs=1e-12)


def test_convergence_is_spectral_in_the_degree():
    """The half chute: the error of a fixed mesh falls by >= 100x per 2 degrees
    (analytic coefficients: geometric convergence) down to ~1e-15 at degree 12."""
    from flowthreshold.numerics.sem import Mesh, lowest
    from flowthreshold.stability.solver import form

    p = StabilityProblem(lambda x: 0.35 * x / 10, (0.0, 10.0))
    ref = ft.growth_rate(p, rtol=1e-13).growth_rate
    errs = [abs(-lowest(form(p, Mesh(np.array([0.0, 10.0]), n))).value - ref) for n in (4, 6, 8, 10)]
    assert errs[0] > 1e-5 and errs[-1] < 1e-11
    assert all(b < 0.01 * a for a, b in zip(errs, errs[1:], strict=False))


def test_end_singularity_is_graded_towards():
    field, domain, kw = CASES["end-sqrt"]
    r = ft.growth_rate(StabilityProblem(field, domain, **kw))
    assert r.x[1] - r.x[0] < 1e-5  # elements graded into the sqrt(x) end


def test_cost_is_bounded_before_the_solve(tmp_path):
    """A 2000-row profile (the documented maximum) solves on the banded path; a
    field that needs more than the element cap is refused in one line."""
    x = np.linspace(0.0, 100.0, 2000).tolist()
    path = tmp_path / "p.csv"
    path.write_text("x,mu\n" + "".join(f"{a!r},{0.2 + 0.1 * math.exp(-((a - 40) / 5) ** 2)!r}\n" for a in x))
    r = eigen_study(field_csv=str(path)).result
    assert r.elements >= 1999 and r.converged
    with pytest.raises(InputError, match="at most 4000 elements"):
        ft.growth_rate(StabilityProblem(lambda x: 0.3 + 0.05 * np.abs(np.sin(50 * x)), (0.0, 300.0),
                                        breakpoints=tuple(np.arange(1, 4700) * math.pi / 50)))


def test_pchip_profile_converges_like_h4_and_is_exact_for_linear_data(tmp_path):
    exact = eigen_study(field="0.4*exp(-x/4)", domain=(0.0, 10.0), bc_right="dirichlet").result.growth_rate
    errs, hs = [], []
    for n in (21, 41, 81):
        xs = np.linspace(0.0, 10.0, n)
        path = tmp_path / f"p{n}.csv"
        path.write_text("x,mu\n" + "".join(f"{a!r},{0.4 * math.exp(-a / 4)!r}\n" for a in xs.tolist()))
        errs.append(abs(eigen_study(field_csv=str(path), bc_right="dirichlet").result.growth_rate - exact))
        hs.append(xs[1] - xs[0])
    assert 3.5 < np.polyfit(np.log(hs), np.log(errs), 1)[0] < 4.5
    lin = tmp_path / "lin.csv"
    lin.write_text("# a comment line\nz,mu,extra\n0,0.40,a\n3,0.37,b\n10,0.30,c\n")
    r = eigen_study(field_csv=str(lin), bc_right="dirichlet").result
    e = eigen_study(field="0.4 - 0.01*x", domain=(0.0, 10.0), bc_right="dirichlet").result
    assert abs(r.growth_rate - e.growth_rate) <= r.error_estimate + e.error_estimate


# ---------------------------------------------------------------- thresholds along a parameter

def test_pencil_and_scan_are_one_number():
    fam = Family(lambda x, mu_w: mu_w / (1 + x / 23.5), (0.0, 60.0), "mu_w")
    a = parameter_threshold(fam)
    b = parameter_threshold(fam, (0.28, 0.6))
    assert a.method == "pencil" and b.method == "scan"
    assert abs(a.threshold - b.threshold) <= a.error_estimate + b.error_estimate


def test_bracket_scan_finds_every_root_inside():
    """lambda(c) for a bump centred at c between two Dirichlet walls: negative at
    both ends of the bracket, positive in the middle; both roots are found, the
    first is the threshold, and they are mirror images (c <-> 20 - c)."""
    fam = Family(lambda x, c: 0.2 + 0.25 * np.exp(-((x - c) / 2) ** 2), (0.0, 20.0), "c", bc_left="dirichlet",
                 bc_right="dirichlet")
    r = parameter_threshold(fam, (0.0, 20.0))
    assert len(r.roots) == 2 and r.threshold == r.roots[0]
    assert r.roots[0] + r.roots[1] == pytest.approx(20.0, abs=2 * r.error_estimate + 1e-12)
    lam = ft.growth_rate(fam.problem(10.0)).growth_rate
    assert lam > 0.02  # what a scan that looked at the ends only would call "no flow"


@pytest.mark.parametrize("field,domain,name,bracket", [
    (lambda x, w: 0.4 * np.exp(-(x / w) ** 2), (0.0, INF), "w", (0.5, 50.0)),
    (lambda x, a: 0.2 + a * a * np.exp(-x**2), (0.0, INF), "a", (0.1, 3.0)),
])
def test_thresholds_with_hard_bracket_ends(field, domain, name, bracket):
    """The root is easy though the ends are not (a thin field, an unbound state at
    one end): lambda at the root is 0 within its estimate."""
    fam = Family(field, domain, name)
    r = parameter_threshold(fam, bracket)
    at = ft.growth_rate(fam.problem(r.threshold), rtol=1e-12)
    assert abs(at.growth_rate) <= abs(r.slope) * r.error_estimate + at.error_estimate


def test_pencil_threshold_of_a_field_whose_slope_underflows():
    """mu = mu_w exp(-x) on [0, inf): d mu / d mu_w underflows far out, where the
    bound below which S < 0 is +inf; the division overflowed with a RuntimeWarning
    (an error in this test run). The pencil route then agrees with the bracket scan."""
    pencil = eigen_study(field="mu_w*exp(-x)", domain=(0.0, INF), threshold_in="mu_w", rtol=1e-10)
    scan = eigen_study(field="mu_w*exp(-x)", domain=(0.0, INF), threshold_in="mu_w", bracket=(0.3, 5.0), rtol=1e-10)
    assert pencil.result.method == "pencil" and scan.result.method == "scan"
    assert abs(pencil.result.threshold - scan.result.threshold) <= pencil.result.error_estimate + scan.result.error_estimate


def test_non_affine_threshold_uniform_field_exact():
    """mu = a^2 between two Dirichlet walls (quadratic in a, so the scan route):
    the threshold is a^2 = mu_s + (pi A / L)^2 exactly."""
    L = 15.0
    fam = Family(lambda x, a: a * a + 0 * x, (0.0, L), "a", bc_left="dirichlet", bc_right="dirichlet")
    r = parameter_threshold(fam, (0.1, 1.0))
    exact = math.sqrt(MU_S + A2 * (math.pi / L) ** 2)
    assert r.method == "scan"
    assert abs(r.threshold - exact) * 3 <= r.error_estimate <= 1e-9 * exact


def test_non_affine_threshold_step_height_exact():
    """S = h^3 on [0, a), -s2 on (a, L], g'(0) = 0, g(L) = 0 (derived here): at
    lambda = 0, k tan(k a) = q coth(q (L - a)) with A^2 k^2 = h^3, A^2 q^2 = s2."""
    s2, a, L = 0.2, 5.0, 12.0
    q = math.sqrt(s2 / A2)
    k = brentq(lambda k: k * math.tan(k * a) - q / math.tanh(q * (L - a)), 1e-9, math.pi / (2 * a) - 1e-12,
               xtol=1e-17, rtol=1e-15)
    exact = (A2 * k * k) ** (1 / 3)
    fam = Family(lambda x, h: np.where(x < a, MU_S + h**3, MU_S - s2), (0.0, L), "h", bc_right="dirichlet",
                 breakpoints=(a,))
    r = parameter_threshold(fam, (0.05, 0.6))
    assert abs(r.threshold - exact) * 3 <= r.error_estimate <= 1e-9 * exact


def test_no_threshold_is_reported_with_its_reason():
    fam = Family(lambda x, c: 0.2 + 0.01 * np.exp(-((x - c) / 2) ** 2), (0.0, 20.0), "c")
    with pytest.raises(NoThresholdError) as exc:
        parameter_threshold(fam, (0.0, 20.0))
    assert exc.value.reason == "never" and exc.value.growth_rate < 0
    flows = Family(lambda x, mu_w: 0.5 + mu_w + 0 * x, (0.0, 10.0), "mu_w")
    with pytest.raises(NoThresholdError) as exc:
        parameter_threshold(flows)
    assert exc.value.reason == "flows"


def test_huge_user_domain_threshold():
    """mu_w/(1 + x/1e9) on [0, 1e12]: the shear-gravity field at l = 1e9, with a far
    Neumann wall that the mode never sees (decayed by ~exp(-1e6)): the threshold is
    the closed form's."""
    st = eigen_study(field="mu_w/(1+x/1e9)", domain=(0.0, 1e12), threshold_in="mu_w", rtol=1e-10)
    ref = ft.threshold("shear-gravity", 1e9)
    assert abs(st.result.threshold - ref.threshold) <= st.result.error_estimate + ref.error_estimate
    assert st.to_dict()["threshold"] == st.result.threshold


@pytest.mark.parametrize("config,size,limit", [("chute", 5.0, -0.1628), ("annular", 2.0, -0.1524),
                                               ("shear-gravity", 2.0, -0.1062)])
def test_jop_law_with_a_dirichlet_wall_has_no_threshold_at_small_sizes(config, size, limit):
    """At a Dirichlet wall the mode vanishes where the Jop source diverges as
    mu_w -> mu_2, so the growth rate stays bounded, and at small sizes negative: no
    threshold, exit 1 -- not bad input.  The limits agree with an independent
    finite-difference solve of the review (-0.163, -0.152, -0.106)."""
    with pytest.raises(NoThresholdError) as exc:
        ft.threshold(config, size, ft.GLASS_BEADS, bc="dirichlet")
    assert exc.value.reason == "never" and exc.value.growth_rate == pytest.approx(limit, abs=1e-4)


@pytest.mark.slow
@pytest.mark.parametrize("config,size,limit", [("chute", 2.0, -0.653), ("annular", 5.0, -0.0988)])
def test_jop_law_dirichlet_no_threshold_more_sizes(config, size, limit):
    with pytest.raises(NoThresholdError) as exc:
        ft.threshold(config, size, ft.GLASS_BEADS, bc="dirichlet")
    assert exc.value.growth_rate == pytest.approx(limit, abs=1e-3)


def test_jop_law_small_sizes_do_not_depend_on_the_tolerance():
    """A Neumann wall feels the Jop source's divergence at mu_2: a threshold always
    exists, found the same at every tolerance."""
    for size, value in ((2.0, 0.6126002910908763), (1.0, 0.6414560489699397)):
        values = [ft.threshold("annular", size, ft.GLASS_BEADS, rtol=t) for t in (1e-4, 1e-10)]
        for v in values:
            assert abs(v.threshold - value) <= v.error_estimate + 1e-15


def test_hostile_expressions_are_refused():
    for text in ("__import__('os')", "x.__class__", "exp(x)**", "lambda: 1", "open('f')", "x;1", "((((x", "1e999**x",
                 "x" * 2000, "(" * 100 + "x" + ")" * 100):
        with pytest.raises(InputError):
            parse_expression(text)


def test_expression_nesting_limit_counts_parentheses():
    """MAX_DEPTH (60) levels: the whole and 59 nested parentheses parse (a parenthesis
    counted twice refused 30 as "at most 60 levels"); 60 are refused, saying so."""
    from flowthreshold.stability.fields import MAX_DEPTH

    x = np.linspace(0.0, 1.0, 3)
    deep = parse_expression("(" * (MAX_DEPTH - 1) + "x" + ")" * (MAX_DEPTH - 1) + "*0.1 + 0.3")
    assert deep(x) == pytest.approx(0.3 + 0.1 * x, rel=1e-15)
    with pytest.raises(InputError, match=f"at most {MAX_DEPTH} levels"):
        parse_expression("(" * MAX_DEPTH + "x" + ")" * MAX_DEPTH)


def test_expression_parameters():
    e = parse_expression("mu_w/(1 + x/23.5)")
    assert e.parameters == ("mu_w",) and float(e(0.0, mu_w=0.4)) == 0.4
    with pytest.raises(InputError, match="no value"):
        eigen_study(field="mu_w/(1+x)", domain=(0.0, 5.0))


def test_a_mode_at_the_edge_of_the_continuum_is_answered():
    """Annular shear at R = 0.18 d (R/A = 0.2), far below its threshold (9.5): the
    lowest eigenvalues cluster at the continuum's edge -mu_s, where the banded block
    inverse iteration did not settle (mu_wall 0.37..0.57 failed); the dense eigensolve
    takes over.  Each answer is the edge itself (no bound state) or a state bound by
    less than the next one's, rising with mu_wall, within 1e-6 of the edge."""
    cfg = ft.configurations.get("annular")
    mu_s = ft.DISKS.mu_s
    got = [ft.growth_rate(cfg.problem(mw, 0.18329807108324356, ft.DISKS, cfg.walls()), rtol=1e-8)
           for mw in (0.3734, 0.5709, 0.6038)]
    lam = [r.growth_rate for r in got]
    assert "no bound state" in got[0].message and lam[0] == pytest.approx(-mu_s, abs=got[0].error_estimate)
    assert all(r.converged for r in got[1:]) and lam[0] < lam[1] < lam[2] < -mu_s + 1e-6


def test_a_weakly_bound_mode_whose_tail_rounding_crosses_zero_is_answered():
    """Shear with gravity, Dirichlet wall, l = 0.01 d: a state bound by ~3e-6 below
    a continuum edge whose next eigenvalue is 3e-6 further down.  Its eigenvector's
    long tail carries rounding of ~1e-6 of its peak (the error grows as 1/gap), which
    crossed the ground-state test's 1e-6 at mu_wall 0.3434 and 0.3947: those failed
    as "interior zero".  The Cholesky factor just below the eigenvalue now certifies
    it the lowest.  Each is answered, bound, and the rates rise with mu_wall (S rises
    with it at every depth), the certified ones between their neighbours."""
    cfg = ft.configurations.get("shear-gravity")
    walls = cfg.walls("dirichlet")
    mus = (0.3263157894736842, 0.34342105263157896, 0.3605263157894737, 0.37763157894736843, 0.39473684210526316,
           0.4118421052631579)
    got = [ft.growth_rate(cfg.problem(mw, 0.01, ft.DISKS, walls), rtol=1e-8) for mw in mus]
    lam = np.array([r.growth_rate for r in got])
    err = np.array([r.error_estimate for r in got])
    assert all(r.converged for r in got)
    assert np.all(np.diff(lam) > err[1:] + err[:-1])
    assert np.all(lam > -ft.DISKS.mu_s) and np.all(lam < -ft.DISKS.mu_s + 1e-5)
    row = ft.phase("shear-gravity", mus, [0.01], bc="dirichlet")
    assert row.status == (("ok",) * len(mus),)
    assert np.allclose(row.growth_rate[0], lam, rtol=0, atol=1e-9)


def test_a_jop_wall_layer_at_rtol_1e_10_is_not_bisected_into_its_rounding():
    """Glass beads, mu = 0.6434 (1 - x/20) on 0:20, 1e-4 below mu_2 at the wall: at
    rtol 1e-10 the mesh design bisected elements whose interpolation error of S was
    S's own rounding (mu_2 - mu amplifies that of mu to 6e-13 of S, above the design's
    tolerance) down to 3e-9 wide; their stiffness cost the eigenvalue 3e-5 and five
    refinements failed in 7.6 s.  Now within the DOP853 Riccati shooting reference
    (good to 5e-13) with its own estimate, on the mesh rtol 1e-8 uses."""
    ref = float(GENERIC["jop-near-mu2"]["value"])
    p = StabilityProblem(lambda x: 0.6434 * (1 - x / 20), (0.0, 20.0), material=ft.GLASS_BEADS)
    r, loose = ft.growth_rate(p, rtol=1e-10), ft.growth_rate(p, rtol=1e-8)
    assert r.converged and abs(r.growth_rate - ref) <= r.error_estimate + 5e-13 * ref
    assert r.error_estimate < 1e-12 * ref and r.elements == loose.elements


def test_convergence_failure_is_never_called_converged():
    """A tolerance below what double precision reaches says so, with what it attained."""
    with pytest.raises(ConvergenceError) as exc:
        ft.growth_rate(StabilityProblem(lambda x: 0.3 + 0.05 * np.tanh(x - 5), (0.0, 10.0)), rtol=1e-15)
    assert exc.value.attained is not None and 1e-15 < exc.value.attained < 1e-12


@pytest.mark.parametrize("config", ["annular", "shear-gravity", "chute"])
@pytest.mark.parametrize("bc,size", [("neumann", 1.0), ("neumann", 3.0), ("neumann", 30.0), ("neumann", 1e4),
                                     ("dirichlet", 10.0), ("dirichlet", 1e3)])
def test_jop_law_spectral_route_agrees_with_the_generic_solver(config, bc, size):
    """The Jop law's own route (Newton on the growth rate of the pencil in u, or in y
    for the chute, the mesh graded into the wall layer of the source's pole) against
    the generic solver in x (its own mesh design and cut): the difference within
    estimate / MARGIN plus the generic solver's own estimate."""
    from flowthreshold.numerics.errormodel import MARGIN

    own = ft.threshold(config, size, ft.GLASS_BEADS, bc=bc)
    gen = ft.threshold(config, size, ft.GLASS_BEADS, bc=bc, method="eigen")
    assert own.method == "spectral"
    assert abs(own.excess - gen.excess) <= own.error_estimate / MARGIN + gen.error_estimate
    assert own.relative_error <= 1e-10


def test_jop_law_without_a_threshold_is_left_to_the_generic_solver():
    """Dirichlet at l = 2: no threshold below mu_2; the own route steps aside and the
    generic solver says so (NoThresholdError, never a number)."""
    with pytest.raises(NoThresholdError):
        ft.threshold("shear-gravity", 2.0, ft.GLASS_BEADS, bc="dirichlet")


def test_a_jop_locus_with_no_threshold_at_small_sizes_keeps_every_point():
    """Dirichlet chute, glass beads: no threshold below W ~ 9.5 d.  The interpolation
    cannot span that, so the locus is made size by size (the route's continued
    solves), each small width with its reason, the others with their thresholds."""
    L = ft.locus("chute", np.geomspace(4.0, 400.0, 40), ft.GLASS_BEADS, bc="dirichlet")
    assert L.route == "vectorised"
    bad = [p for p in L.points if p.result is None]
    assert bad and all("no threshold" in p.status for p in bad) and 9.0 < max(p.size for p in bad) < 10.0
    assert all(p.result.method == "spectral" for p in L.points if p.result is not None and p.size > 10)


def test_below_a_size_without_a_threshold_there_is_none():
    """The locus proves 'no threshold' once, at the largest such size, and gives the
    smaller sizes that verdict from the scaling argument (Configuration.
    stabler_when_smaller); here the generic solver proves it again at three of them."""
    L = ft.locus("shear-gravity", np.geomspace(1.0, 40.0, 30), ft.GLASS_BEADS, bc="dirichlet")
    bad = [p for p in L.points if p.result is None]
    proved = max(p.size for p in bad)
    inherited = [p for p in bad if p.size < proved]
    assert 3.0 < proved < 4.0 and len(inherited) == len(bad) - 1
    assert all(f"none at l/d = {proved:g}" in p.status for p in inherited)
    for p in inherited[:: max(1, len(inherited) // 3)][:3]:
        with pytest.raises(NoThresholdError):
            ft.threshold("shear-gravity", p.size, ft.GLASS_BEADS, bc="dirichlet")
    assert all(p.result.excess > 0 for p in L.points if p.size > proved)


@pytest.mark.parametrize("config,size", [("shear-gravity", 0.1)])
def test_a_jop_threshold_next_to_the_pole_is_reported_unresolved(config, size):
    """Neumann wall, glass beads, tiny sizes: the threshold creeps to within 1e-6
    (mu_2 - mu_s) of mu_2, where the own route steps aside and the generic solver's
    growth rate cannot be resolved (its steps towards mu_2 took seconds each, then
    failed).  It says so: UnresolvedError at the point it showed the growth rate
    negative (a probe at rtol 1e-3), checked here by a growth-rate solve at 1e-8
    there (no other method reaches it: the row pencils step aside there too); a
    larger size has its threshold below that point."""
    from flowthreshold.errors import UnresolvedError
    from flowthreshold.numerics.pencil import LAW_TOP

    mat = ft.GLASS_BEADS
    top = mat.law.mu_max - mat.mu_s
    with pytest.raises(UnresolvedError) as exc:
        ft.threshold(config, size, mat)
    assert exc.value.where == pytest.approx(top * (1.0 - LAW_TOP), rel=1e-15)
    cfg = ft.configurations.get(config)
    r = ft.growth_rate(cfg.problem(mat.mu_s + exc.value.where, size, mat, cfg.walls()), rtol=1e-8)
    assert r.growth_rate + r.error_estimate < 0
    bigger = ft.threshold(config, 4.0 * size, mat)
    assert 0 < bigger.excess < exc.value.where


def test_a_jop_growth_rate_negative_at_the_bracket_end_at_a_neumann_wall_is_unresolved():
    """Annular shear, Neumann wall, glass beads, R = 0.3 d: the growth rate at the
    bracket's end, 1e-9 (mu_2 - mu_s) below mu_2, is resolved (its mode's long tail
    once failed the ground-state test, and the point was reported unresolved at 1e-6)
    and negative.  That is not "no threshold": at a Neumann wall the pole's layer binds
    a mode as mu_wall -> mu_2, so the verdict is UnresolvedError there, the growth rate
    rising towards the pole (checked by solves at that point to 1e-5, a finer mesh
    than the verdict's probe, and at 1e-6 below mu_2 to 1e-8)."""
    from flowthreshold.errors import UnresolvedError
    from flowthreshold.numerics.pencil import LAW_END

    mat = ft.GLASS_BEADS
    top = mat.law.mu_max - mat.mu_s
    with pytest.raises(UnresolvedError) as exc:
        ft.threshold("annular", 0.3, mat)
    assert exc.value.where == pytest.approx(top * (1.0 - LAW_END), rel=1e-15)
    assert "0.6434999997, 1e-09 (mu_max - mu_s) below mu_max" in str(exc.value)
    cfg = ft.configurations.get("annular")
    end = ft.growth_rate(cfg.problem(mat.mu_s + exc.value.where, 0.3, mat, cfg.walls()), rtol=1e-5)
    inner = ft.growth_rate(cfg.problem(mat.mu_s + top * (1.0 - 1e-6), 0.3, mat, cfg.walls()), rtol=1e-8)
    assert end.growth_rate + end.error_estimate < 0
    assert inner.growth_rate + inner.error_estimate < end.growth_rate - end.error_estimate


def test_a_jop_locus_labels_the_sizes_below_an_unresolved_one():
    """A glass-bead shear-gravity locus down to l = 0.02: one size shows the growth
    rate negative next to mu_2 (UnresolvedError) and every smaller size inherits that
    (a smaller system is more stable), without a solve of its own; the others have
    thresholds, falling with the size."""
    L = ft.locus("shear-gravity", np.geomspace(0.02, 2.0, 24), ft.GLASS_BEADS)
    bad = [p for p in L.points if p.result is None]
    shown = max(p.size for p in bad)
    assert 0.05 < shown < 0.2 and "0.6434997384" in next(p.status for p in bad if p.size == shown)
    assert all(p.status.startswith(f"unresolved: at l/d = {shown:g}") for p in bad if p.size < shown)
    good = [p.result.excess for p in L.points if p.result is not None]
    assert len(good) == len(L.points) - len(bad) and all(p.size > shown for p in L.points if p.result is not None)
    assert np.all(np.diff(good) < 0)


@pytest.mark.parametrize("config", ["shear-gravity", "annular", "chute", "incline", "planar-shear"])
@pytest.mark.parametrize("material", [ft.DISKS, ft.GLASS_BEADS], ids=["disks", "glass-beads"])
def test_a_smaller_system_is_more_stable_at_every_mu_wall(config, material):
    """What stabler_when_smaller claims, computed: at fixed mu_wall the growth rate
    rises with the size (Dirichlet walls, where the size matters most)."""
    P = ft.phase(config, [0.40, 0.45, 0.55, 0.62], [2.0, 4.0, 8.0, 16.0, 64.0], material, bc="dirichlet")
    lam = np.asarray(P.growth_rate)
    assert np.all(np.isfinite(lam)) and np.all(np.diff(lam, axis=0) > 0)


@pytest.mark.parametrize("config", ["shear-gravity", "annular", "chute"])
def test_a_jop_locus_from_continued_solves_agrees_with_the_generic_solver(config):
    """A glass-bead locus: its nodes solved in a row, each Newton started from the
    roots before it (configurations.base.continued), those added when the node count
    doubles and the checks from the coarser interpolant (base.started), interpolated
    in log(size); against the generic solver at sizes between the nodes."""
    L = ft.locus(config, np.geomspace(1.0, 200.0, 200), ft.GLASS_BEADS)
    assert "chebyshev interpolation" in L.route
    for k in (7, 61, 130, 199):
        g = ft.threshold(config, float(L.sizes[k]), ft.GLASS_BEADS, method="eigen", rtol=1e-11)
        assert abs(L.excess[k] - g.excess) <= L.error_estimates[k] / 3 + g.error_estimate


@pytest.mark.parametrize("config", ["shear-gravity", "annular", "chute"])
def test_a_jop_solve_from_a_start_agrees_with_one_from_scratch(config):
    """The any-law route from a start excess (a locus's neighbours or interpolant):
    within 1e-8 (an interpolant), 3e-3 (an extrapolation) and 3e-2 above and below it
    (beyond the CUT_AHEAD the domain is cut for, so the root's own cut is taken), the
    same threshold as from the route's own guess, within the two estimates."""
    cfg = ft.configurations.get(config)
    walls = cfg.walls()
    for size in (1.0, 7.0, 60.0, 200.0):
        ref = cfg.spectral_law(size, ft.GLASS_BEADS, walls, 0.0)
        for rel in (-3e-2, -3e-3, -1e-8, 1e-8, 3e-3, 3e-2):
            got = cfg.spectral_law(size, ft.GLASS_BEADS, walls, 0.0, start=ref.excess * (1.0 + rel))
            assert abs(got.excess - ref.excess) <= got.error + ref.error
            assert 0.0 < got.error <= 1e-12 * got.excess


def test_no_threshold_is_proved_from_the_far_end_of_the_bracket(monkeypatch):
    """monotone_threshold: a growth rate negative at the start is evaluated at the far
    end next; negative there (with its error), it is negative on the whole bracket (it
    increases with the excess), so the proof takes two evaluations, not a walk up to
    mu_2 (10 for this case before)."""
    from flowthreshold.stability import threshold as th

    calls = []
    real = th._lam

    def counted(family, p, *args, **kwargs):
        calls.append(p)
        return real(family, p, *args, **kwargs)

    monkeypatch.setattr(th, "_lam", counted)
    with pytest.raises(NoThresholdError) as info:
        ft.threshold("shear-gravity", 2.0, ft.GLASS_BEADS, bc="dirichlet")
    top = ft.GLASS_BEADS.law.mu_2 - ft.GLASS_BEADS.mu_s
    assert len(calls) == 2 and calls[1] == pytest.approx(top * (1 - 1e-9), rel=1e-15)
    assert info.value.reason == "never"


def test_a_locus_proves_no_threshold_at_most_twice(monkeypatch):
    """A 200-point Dirichlet chute locus of glass beads, none below W ~ 9.5 d: the
    interpolation's nodes the route leaves are solved from the largest down, the first
    without a threshold is proved once and the sizes below it inherit the verdict;
    the per-point pass proves it once more at the largest such size of the grid (was
    one proof at the smallest node, useless to the others, plus one)."""
    from flowthreshold.configurations import base

    proofs = []
    real = base.eigen_solve

    def counted(cfg, size, material, walls, rtol):
        if not material.law.affine:
            proofs.append(size)
        return real(cfg, size, material, walls, rtol)

    monkeypatch.setattr(base, "eigen_solve", counted)
    L = ft.locus("chute", np.geomspace(4.0, 400.0, 200), ft.GLASS_BEADS, bc="dirichlet")
    bad = [p for p in L.points if p.result is None]
    edge = max(p.size for p in bad)
    assert len(proofs) <= 2 and max(proofs) == edge and 8.5 < edge < 10.0
    from flowthreshold.configurations.base import LAW_NODE_START
    from flowthreshold.numerics import chebfit

    first = np.exp(chebfit.nodes(LAW_NODE_START[0][1], np.log(4.0), np.log(400.0)))
    # the largest node without a threshold, not the smallest (4.0)
    assert min(proofs) == pytest.approx(max(first[first < edge]), rel=1e-12) and min(proofs) > 4.0
    assert all("no threshold" in p.status for p in bad)
    assert all(p.result is not None and p.result.excess > 0 for p in L.points if p.size > edge)



@pytest.mark.parametrize("config", ["shear-gravity", "annular", "chute"])
def test_the_fine_newton_step_is_evaluated_again_only_when_its_remainder_counts(config, monkeypatch):
    """pencil.marginal_root: from the coarse root, one fine Newton step, applied
    unevaluated when its quadratic remainder (NEWTON_MODEL_SAFETY step^2 / e) is below
    MARGINAL_FREE of the root; from coarse roots 1e-6 and 1e-4 off (as an
    under-resolved coarse degree would give), more steps to the same root (within its
    estimate and 1e-13), the estimate then at least the offset."""
    import importlib

    from flowthreshold.numerics import pencil

    seen, evaluations = [], []
    real, sigma = pencil.marginal_root, pencil._sigma_at

    def spy(make, mesh, fine, e_c, near, top, truncation=0.0):
        seen.append((make, mesh, fine, e_c, near, top, truncation))
        return real(make, mesh, fine, e_c, near, top, truncation)

    route = importlib.import_module("flowthreshold.configurations." + ("chute" if config == "chute" else "semi_infinite"))
    monkeypatch.setattr(route, "marginal_root", spy)
    monkeypatch.setattr(pencil, "_sigma_at", lambda *a, **k: evaluations.append(a[2]) or sigma(*a, **k))
    cfg = ft.configurations.get(config)
    for size in (1.0, 7.0, 60.0, 500.0):
        seen.clear()
        got = cfg.spectral_law(size, ft.GLASS_BEADS, cfg.walls(), 0.0)
        make, mesh, fine, e_c, near, top, truncation = seen[-1]
        evaluations.clear()
        assert real(make, mesh, fine, e_c, near, top, truncation).value == got.excess and len(evaluations) == 1
        for off in (1e-6, 1e-4):
            evaluations.clear()
            moved = real(make, mesh, fine, e_c * (1.0 + off), near, top, truncation)
            assert len(evaluations) >= 2
            assert abs(moved.value - got.excess) <= got.error + 1e-13 * got.excess
            assert moved.error >= off * e_c  # the estimate holds the difference to the (moved) coarse root
