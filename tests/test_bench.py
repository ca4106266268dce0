"""The work-precision benchmark on one configuration and one size (timing itself
is not asserted: only that every route reports and the tool's own are exact)."""

import flowthreshold as ft
from flowthreshold.bench import cheb_competitor, references, run_bench, tables


def test_bench_one_size():
    B = run_bench(["chute"], [20.0], timeout=60, loci=False)
    by = {r.method: r for r in B.rows}
    assert {"auto", "closed", "mpmath 15 digits", "mpmath 30 digits", "eigen"} <= set(by)
    assert by["auto"].status == "ok" and by["auto"].relative_error <= 1e-14
    assert by["eigen"].relative_error <= 1e-10
    assert len(tables(B)) == 2 and B.rows_csv()[0][0] == "chute"


def test_competitor_is_what_it_claims():
    """The yardstick (Chebyshev N = 40 + eig) is right at moderate sizes, within 1e-6."""
    ref = references()[("annular", 20.0)]
    assert abs(cheb_competitor("annular", 20.0) - ref) / ref < 1e-6


def test_flow_bench_competitors_solve_the_same_problem():
    """The hand-written competitors of bench --flow answer the problem the package
    solves (their own accuracy: solve_bvp's tolerance, time stepping's O(dx^2))."""
    from flowthreshold import flowbench

    case = next(c for c in flowbench.CASES if c.configuration is ft.configurations.get("chute"))
    ours = ft.flow(case.configuration, case.size, case.mu_wall).v
    assert abs(flowbench.solve_bvp_competitor(case, 1e-10) - ours) < 1e-9 * ours
    assert abs(flowbench.time_stepping_competitor(case) - ours) < 2e-2 * ours
    refs = flowbench.references()
    assert {c.name for c in flowbench.CASES} <= set(refs)


def test_bench_times_the_phase_grid_the_wide_and_big_loci_and_the_glass_bead_locus():
    from flowthreshold.bench import BIG_LOCUS, _work

    work = _work("chute", 60.0)
    assert [w.work for w in work] == ["phase 45 x 40", "locus, 200 sizes 1..100000",
                                      f"locus, {BIG_LOCUS[2]} sizes 1..100000", "glass-bead locus, 200 sizes 1..200"]
    assert "pencil" in work[0].note and all(w.seconds > 0 for w in work)
    assert "chebyshev interpolation" in work[2].note
    assert "x the linear law's" in work[3].note and "chebyshev interpolation" in work[3].note


def test_bench_times_each_cold_command_in_a_new_process():
    from flowthreshold.bench import _cold, _cold_commands

    work = _cold(repeats=1)
    assert [w.work for w in work] == ["cold `import flowthreshold`", "cold `flowthreshold threshold annular --size 26`",
                                      "cold `flowthreshold locus annular --A 0.9 --quiet`"]
    assert len(work) == len(_cold_commands()) and all(w.seconds > 0 and w.configuration == "cli" for w in work)
