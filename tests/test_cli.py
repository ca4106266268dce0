"""The command line: one fixed schema per command, one-line errors with the right
exit code, outputs written whole or not at all, and every defect of the 0.1
review (issue 8, section 2), each with the check that failed before the fix."""

import csv
import errno
import json
import os
from pathlib import Path

import pytest

import flowthreshold as ft
from flowthreshold import cli
from flowthreshold.cli import main


def run(capsys, *args):
    rc = main(list(args))
    out, err = capsys.readouterr()
    return rc, out, err


def one_line(err):
    return err.count("\n") == 1 and "Traceback" not in err


# ---------------------------------------------------------------- basics

def test_version_and_short_help(capsys):
    rc, out, _ = run(capsys, "--version")
    assert rc == 0 and out.strip() == f"flowthreshold {ft.__version__}"
    rc, out, _ = run(capsys, "-h")
    assert rc == 0 and "threshold" in out and "locus" in out
    rc, out, _ = run(capsys, "threshold", "-h")
    assert rc == 0 and "--outer-radius" in out and "shear-gravity: spectral, mpmath, eigen" in " ".join(out.split())
    assert "same condition --bc" in " ".join(out.split())


def test_threshold_text_and_json(capsys):
    rc, out, _ = run(capsys, "threshold", "annular", "--size", "26")
    assert rc == 0 and "mu_wall threshold = 0.3511707816220" in out and "spectral" in out
    rc, out, _ = run(capsys, "threshold", "incline", "--size", "10", "--material", "glass-beads", "--json")
    d = json.loads(out)
    assert d["threshold"] == pytest.approx(0.387463979956532, rel=1e-14) and d["law"] == "jop"


def test_json_schema_is_fixed_across_cases(capsys):
    keys = None
    for args in (["threshold", "incline", "--size", "10"], ["threshold", "annular", "--size", "26"],
                 ["threshold", "annular", "--size", "26", "--outer-radius", "52"],
                 ["threshold", "shear-gravity", "--size", "47", "--depth", "60"],
                 ["threshold", "incline", "--size", "10", "--material", "glass-beads"]):
        rc, out, _ = run(capsys, *args, "--json")
        d = json.loads(out)
        assert rc == 0
        keys = keys or list(d)
        assert list(d) == keys, args
    assert {"outer_radius", "depth", "mu_2", "surface", "theta_deg"} <= set(keys) and "outer" not in keys
    rc, out, _ = run(capsys, "threshold", "annular", "--size", "26", "--outer-radius", "52", "--json")
    d = json.loads(out)
    assert d["outer_radius"] == 52.0 and d["depth"] is None and d["mu_2"] is None and d["surface"] is None


def test_locus_csv_header_and_pandas_records(tmp_path, capsys):
    path = tmp_path / "l.csv"
    rc, _, err = run(capsys, "locus", "chute", "--sizes", "10,20", "--csv", str(path))
    assert rc == 0 and "wrote 2 rows" in err
    rows = list(csv.DictReader(path.read_text().splitlines()))
    assert list(rows[0]) == list(ft.Locus.COLUMNS) and rows[0]["status"] == "ok"
    recs = ft.locus("chute", [10, 20]).to_records()
    assert list(recs[0]) == list(ft.Locus.COLUMNS) and recs[1]["size"] == 20.0


def test_materials_phase_compare_eigen_json(capsys):
    rc, out, _ = run(capsys, "materials", "--json")
    assert rc == 0 and {m["name"] for m in json.loads(out)} == {"disks", "glass-beads"}
    rc, out, _ = run(capsys, "phase", "chute", "--mu-wall", "0.3,0.45", "--size", "10,40", "--json")
    d = json.loads(out)
    assert rc == 0 and len(d["points"]) == 4 and {"growth_rate", "flows", "status"} <= set(d["points"][0])
    rc, out, _ = run(capsys, "compare", "--sizes", "10,50", "--bc", "dirichlet", "--json")
    d = json.loads(out)
    assert rc == 0 and all(p["bc"] == "dirichlet" for L in d.values() for p in L["points"])
    rc, out, _ = run(capsys, "eigen", "--field", "mu_w/(1 + x/23.5)", "--domain", "0:60", "--threshold-in", "mu_w",
                     "--json")
    d = json.loads(out)
    assert rc == 0 and d["kind"] == "threshold" and "threshold" in d and "value" not in d
    assert d["inputs"]["field"] == "mu_w/(1 + x/23.5)" and d["inputs"]["domain"] == [0.0, 60.0]


def test_critical_size_with_a_finite_cell(capsys):
    rc, out, _ = run(capsys, "critical-size", "annular", "--mu-wall", "0.35", "--outer-radius", "200", "--json")
    d = json.loads(out)
    assert rc == 0 and d["outer_radius"] == 200.0 and d["size"] == pytest.approx(26.538326683929, rel=1e-6)
    rc, out, _ = run(capsys, "critical-size", "shear-gravity", "--mu-wall", "0.33", "--depth", "60", "--json")
    assert rc == 0 and json.loads(out)["depth"] == 60.0


# ---------------------------------------------------------------- defects of 0.1

@pytest.mark.parametrize("command", [
    ["locus", "chute", "--sizes", "10,20,30"],
    ["phase", "chute", "--mu-wall", "0.3,0.4", "--size", "10,20"],
    ["compare", "--sizes", "10,20"],
])
def test_ctrl_c_exits_130_in_one_line_and_leaves_no_file(tmp_path, capsys, monkeypatch, command):
    path = tmp_path / "out.csv"

    def interrupted(*a, **k):
        raise KeyboardInterrupt

    for name in ("locus", "phase", "compare"):
        monkeypatch.setattr(f"flowthreshold.loci.{name}", interrupted)
    rc, out, err = run(capsys, *command, "--csv", str(path))
    assert rc == 130 and one_line(err) and "interrupted" in err
    assert list(tmp_path.iterdir()) == []


def test_ctrl_c_in_bench(capsys, monkeypatch, tmp_path):
    def interrupted(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr("flowthreshold.bench.run_bench", interrupted)
    rc, _, err = run(capsys, "bench", "--csv", str(tmp_path / "b.csv"))
    assert rc == 130 and one_line(err) and list(tmp_path.iterdir()) == []


def test_mpmath_failure_is_one_line_and_a_convergence_error(capsys):
    for args in (["threshold", "annular", "--size", "1e5", "--method", "mpmath"],
                 ["locus", "shear-gravity", "--sizes", "1e5", "--method", "mpmath"]):
        rc, out, err = run(capsys, *args)
        assert rc == 1 and one_line(err), args
    with pytest.raises(ft.ConvergenceError):
        ft.threshold("annular", 1e5, method="mpmath")


def test_jop_small_sizes_answer_consistently_and_never_blame_the_input(capsys):
    got = []
    for rtol in ("1e-4", "1e-10"):
        rc, out, err = run(capsys, "threshold", "annular", "--size", "2", "--material", "glass-beads", "--rtol", rtol,
                           "--json")
        assert rc == 0, err
        got.append(json.loads(out))
    best = got[-1]
    assert best["threshold"] == pytest.approx(0.6126, abs=1e-4)
    for d in got:
        assert abs(d["threshold"] - best["threshold"]) <= d["error_estimate"] + best["error_estimate"]
    for size in ("1.5",):
        rc, out, err = run(capsys, "threshold", "annular", "--size", size, "--material", "glass-beads")
        assert rc in (0, 1) and "bracket" not in err and (rc == 0 or one_line(err))


def test_a_locus_completes_every_point_it_can(tmp_path, capsys):
    """Dirichlet walls, Jop law: the small sizes have no threshold below mu_2."""
    path = tmp_path / "l.csv"
    rc, _, err = run(capsys, "locus", "chute", "--sizes", "2,5,50", "--material", "glass-beads", "--bc", "dirichlet",
                     "--csv", str(path))
    rows = list(csv.DictReader(path.read_text().splitlines()))
    assert rc == 1 and len(rows) == 3 and err.strip().splitlines()[-1].startswith("error: 2 of 3 point(s)")
    assert rows[0]["threshold"] == "" and "no threshold" in rows[0]["status"] and rows[2]["status"] == "ok"


def test_eigen_tight_tolerance_is_met_or_refused_and_the_domain_is_kept(capsys):
    rc, out, err = run(capsys, "eigen", "--field", "0.2+1.0*exp(-((x-50)/0.5)^2)", "--domain", "0:100",
                       "--bc-right", "dirichlet", "--rtol", "1e-12", "--json")
    if rc == 0:
        d = json.loads(out)
        assert d["converged"] and d["error_estimate"] <= 1e-12 * max(abs(d["growth_rate"]), 0.072)
        assert d["domain_used"] == [0.0, 100.0]
    else:
        assert rc == 1 and one_line(err)


def test_bench_times_warm_calls():
    import time

    from flowthreshold.bench import timed

    calls = []

    def slow_first():
        calls.append(1)
        if len(calls) == 1:
            time.sleep(0.4)
        return 1.0

    _, sec, rep = timed(slow_first)
    assert sec < 0.05 and rep >= 2


@pytest.mark.parametrize("flag,suffix", [("--csv", ".csv"), ("--plot", ".png")])
def test_unwritable_output_paths_are_one_line(capsys, flag, suffix):
    rc, out, err = run(capsys, "locus", "chute", "--sizes", "10", flag, "/proc/x" + suffix)
    assert rc == 2 and one_line(err) and "/proc/x" in err


def test_a_full_disk_is_not_bad_input(tmp_path, capsys, monkeypatch):
    path = tmp_path / "l.csv"
    real_open = open

    def full(file, mode="r", *a, **k):
        if "w" in mode and str(file).startswith(str(tmp_path)):
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real_open(file, mode, *a, **k)

    monkeypatch.setattr("builtins.open", full)
    rc, _, err = run(capsys, "locus", "chute", "--sizes", "10", "--csv", str(path))
    assert rc == 1 and one_line(err) and "No space left" in err
    assert list(tmp_path.iterdir()) == []


def test_tables_keep_their_width_when_piped(capsys):
    rc, out, _ = run(capsys, "locus", "chute", "--sizes", "10,20")
    assert rc == 0 and "…" not in out and "0.450733677345" in out


def test_messages_name_values_as_users_write_them(capsys):
    rc, _, err = run(capsys, "threshold", "chute", "--size", "-5")
    assert rc == 2 and one_line(err) and "W=-5" in err and "np." not in err
    rc, _, err = run(capsys, "threshold", "chute", "--size", "10", "--A", "0")
    assert rc == 2 and "1e-06 <= A <= 1000" in err
    rc, _, err = run(capsys, "threshold", "chute", "--size", "10", "--rtol", "1")
    assert rc == 2 and "1e-15 <= rtol <= 0.01" in err
    rc, out, err = run(capsys, "threshold", "annular", "--size", "1e14", "--method", "eigen", "--rtol", "1e-8")
    assert "domain end" not in err and (rc == 0 or one_line(err))


def test_library_errors_do_not_speak_in_command_line_flags():
    msgs = []
    for call in (lambda: ft.threshold("annular", 26, ft.GLASS_BEADS, method="mpmath"),
                 lambda: ft.parameter_threshold(ft.Family(lambda x, p: p * p + 0 * x, (0.0, 1.0), "p")),
                 lambda: ft.threshold("chute", 10, outer_radius=5)):
        with pytest.raises(ft.FlowThresholdError) as exc:
            call()
        msgs.append(str(exc.value))
    assert not any("--" in m for m in msgs), msgs


def test_internal_errors_say_so_and_how_to_see_the_traceback(capsys, monkeypatch):
    def broken(*a, **k):
        raise RuntimeError("boom")

    monkeypatch.setattr("flowthreshold.thresholds.threshold", broken)
    rc, _, err = run(capsys, "threshold", "chute", "--size", "10")
    assert rc == 1 and one_line(err) and "internal error" in err and "--debug" in err
    monkeypatch.setitem(cli._DEBUG, "on", False)
    rc, _, err = run(capsys, "--debug", "threshold", "chute", "--size", "10")
    assert rc == 1 and "Traceback" in err


def test_bad_choices_list_what_is_allowed(capsys):
    rc, _, err = run(capsys, "threshold", "annulus", "--size", "3")
    assert rc == 2 and one_line(err)
    rc, _, err = run(capsys, "threshold", "chute", "--size", "3", "--method", "closed", "--material", "glass-beads")
    assert rc == 2 and one_line(err) and "allowed: auto, spectral, eigen" in err
    rc, _, err = run(capsys, "threshold", "chute", "--size", "3", "--surface", "dirichlet")
    assert rc == 2 and "incline only" in err


def test_outputs_are_written_whole(tmp_path, capsys):
    path = tmp_path / "p.png"
    rc, _, err = run(capsys, "locus", "annular", "--min", "20", "--max", "500", "--points", "20", "--log", "--plot",
                     str(path), "--quiet")
    assert rc == 0 and err == "" and path.stat().st_size > 10_000
    assert [p.name for p in tmp_path.iterdir()] == ["p.png"]
    assert oct(path.stat().st_mode & 0o777) != "0o600"


def test_readme_commands_are_the_ones_ci_runs():
    root = Path(__file__).parent.parent
    readme = (root / "README.md").read_text()
    ci = (root / ".ci" / "run").read_text()
    test_cmd = next(line.strip() for line in readme.splitlines() if "pip install" in line and "[test]" in line)
    assert test_cmd in ci
    assert "../shared" not in readme and (root / "docs" / "model.md").exists()


# ---------------------------------------------------------------- steady flow

def test_flow_text_json_and_profile_csv(tmp_path, capsys):
    rc, out, _ = run(capsys, "flow", "shear-gravity", "--size", "23.5", "--mu-wall", "0.33")
    assert rc == 0 and "v                  = 0.0026681968558" in out and "threshold" in out
    rc, out, _ = run(capsys, "flow", "annular", "--size", "26", "--v", "1e-4", "--json")
    d = json.loads(out)
    assert rc == 0 and d["imposed"] == "v" and d["v"] == 1e-4 and d["flows"] is True
    assert 0 < d["mu_wall"] - d["threshold"] < 1e-3 and len(d["profile"]["velocity"]) > 10
    path = tmp_path / "p.csv"
    rc, _, err = run(capsys, "flow", "chute", "--size", "20", "--mu-wall", "0.4", "--csv", str(path))
    rows = list(csv.DictReader(path.read_text().splitlines()))
    assert rc == 0 and "wrote the profile" in err and float(rows[0]["velocity"]) == 0.0
    assert float(rows[-1]["velocity_ratio"]) == pytest.approx(1.0)


def test_flow_json_keys_are_fixed(capsys):
    keys = None
    for args in (["shear-gravity", "--size", "23.5", "--mu-wall", "0.33"], ["incline", "--size", "20", "--angle", "24"],
                 ["chute", "--size", "20", "--mu-wall", "0.4"], ["annular", "--size", "26", "--mu-wall", "0.3"]):
        rc, out, _ = run(capsys, "flow", *args, "--json")
        d = json.loads(out)
        d.pop("profile")
        keys = keys or list(d)
        assert rc == 0 and list(d) == keys, args
    assert d["flows"] is False and d["v"] == 0.0  # annular R = 26 at 0.3 is below its threshold 0.3512


@pytest.mark.parametrize("args,match", [
    (["--mu-wall", "-1"], "mu_wall=-1 is out of range"),
    (["--v", "0"], "v=0 is out of range"),
    (["--mu-wall", "0.4", "--v", "1e-3"], "not both"),
    (["--angle", "20"], "incline only"),
])
def test_flow_bad_input_is_one_line_exit_2(capsys, args, match):
    rc, _, err = run(capsys, "flow", "annular", "--size", "26", *args)
    assert rc == 2 and one_line(err) and match in err


def test_flow_that_cannot_be_reached_is_exit_1(capsys):
    rc, _, err = run(capsys, "flow", "planar-shear", "--size", "20", "--v", "100")
    assert rc == 1 and one_line(err)
    rc, _, err = run(capsys, "flow", "shear-gravity", "--size", "23.5", "--mu-wall", "0.320210670808", "--rtol", "1e-12")
    assert rc == 1 and one_line(err) and "ill-conditioned" in err


def test_flow_curve_csv_and_failure_rows(tmp_path, capsys):
    path = tmp_path / "fc.csv"
    rc, _, err = run(capsys, "flow-curve", "shear-gravity", "--sizes", "11.75,23.5", "--v", "1e-5:1e-2:4:log",
                     "--csv", str(path))
    rows = list(csv.DictReader(path.read_text().splitlines()))
    assert rc == 0 and len(rows) == 8 and all(r["status"] == "ok" for r in rows)
    assert float(rows[0]["mu_wall"]) > float(rows[0]["threshold"])
    path2 = tmp_path / "fc2.csv"
    rc, _, err = run(capsys, "flow-curve", "planar-shear", "--sizes", "20", "--v", "1,100", "--csv", str(path2))
    rows = list(csv.DictReader(path2.read_text().splitlines()))
    last = err.strip().splitlines()[-1]
    assert rc == 1 and "Traceback" not in err and last.startswith("error: 1 of 2")
    assert [r["status"] == "ok" for r in rows] == [True, False] and "not reached by any mu_wall" in rows[1]["status"]


def test_ctrl_c_in_flow_curve_leaves_no_file(tmp_path, capsys, monkeypatch):
    def interrupted(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr("flowthreshold.flows.flow_curve", interrupted)
    rc, _, err = run(capsys, "flow-curve", "annular", "--sizes", "26", "--v", "1e-3", "--csv", str(tmp_path / "x.csv"))
    assert rc == 130 and one_line(err) and list(tmp_path.iterdir()) == []


def test_locus_at_v_puts_the_plateau_beside_the_threshold(tmp_path, capsys):
    path = tmp_path / "plateau.csv"
    rc, _, err = run(capsys, "locus", "shear-gravity", "--sizes", "11.75,93.5", "--at-v", "1e-3", "--csv", str(path))
    rows = list(csv.DictReader(path.read_text().splitlines()))
    assert rc == 0 and len(rows) == 2 and rows[0]["flow_status"] == "ok"
    above = [float(r["mu_wall_at_v"]) - float(r["threshold"]) for r in rows]
    assert 0.002 < above[0] < above[1] < 0.009  # the DEM plateaus at v = 1e-3
    rc, _, err = run(capsys, "locus", "annular", "--sizes", "26", "--b", "1.0")
    assert rc == 2 and one_line(err) and "--at-v" in err


def test_the_command_line_pins_blas_to_one_thread_unless_told_otherwise():
    import os
    import subprocess
    import sys

    code = "import flowthreshold.cli, os; print(os.environ['OPENBLAS_NUM_THREADS'], os.environ['OMP_NUM_THREADS'])"
    env = {k: v for k, v in os.environ.items() if not k.endswith("_NUM_THREADS")}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True).stdout
    assert out.split() == ["1", "1"]
    env["OPENBLAS_NUM_THREADS"] = "2"
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True).stdout
    assert out.split() == ["2", "1"]


def test_a_one_locus_command_imports_nothing_it_does_not_use():
    """The default locus path (issue 10, cold start): LAPACK without the scipy.linalg
    package, no rich when piped, no scipy.optimize, no pydantic (typer >= 0.29)."""
    import subprocess
    import sys

    code = ("import sys, io, contextlib\nfrom flowthreshold.cli import main\n"
            "with contextlib.redirect_stdout(io.StringIO()) as out, contextlib.redirect_stderr(io.StringIO()):\n"
            "    rc = main(['locus', 'annular', '--A', '0.9', '--quiet'])\n"
            "heavy = ('scipy.linalg', 'scipy.optimize', 'scipy.special', 'rich', 'pydantic', 'mpmath', 'matplotlib')\n"
            "print(rc, len(out.getvalue().splitlines()), *sorted(m for m in heavy if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    assert out[0] == "0" and int(out[1]) == 203 and out[2:] == []  # title, header, rule, 200 rows


def test_piped_tables_are_aligned_plain_text(capsys):
    rc, out, _ = run(capsys, "locus", "annular", "--sizes", "26,1000")
    lines = out.splitlines()
    assert rc == 0 and lines[0].startswith("annular shear") and lines[1].split() == ["R/d", "mu_wall", "excess", "error",
                                                                                       "status"]
    assert set(lines[2]) == {"-", " "} and len(lines) == 5
    end = len(lines[2]) - len("------  ")  # the right-justified error column ends where its rule does
    assert all(line[end - 1] != " " and line[end] == " " for line in lines[1:])
    assert [line.split()[0] for line in lines[3:]] == ["26", "1000"] and lines[4].split()[-1] == "ok"
