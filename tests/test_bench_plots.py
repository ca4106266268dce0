"""The work-precision bench, its shipped references, and the pictures."""

import csv
import sys
from importlib import resources
from pathlib import Path

import pytest
from conftest import REFERENCES

import flowthreshold as ft
from flowthreshold.bench import references, run_bench, summary
from flowthreshold.cli import main

PNG = b"\x89PNG\r\n\x1a\n"


def test_shipped_bench_references_agree_with_the_closed_form_table():
    """The bench references (Taylor shooting / closed forms at 50 digits) against
    the 35-digit closed-form table where both have the point: 1e-30."""
    refs = references()
    assert len(refs) == 20
    both = 0
    for (config, size), e in refs.items():
        bc = "dirichlet" if config == "incline" else "neumann"
        rows = [r for r in REFERENCES if r["configuration"] == config and r["bc"] == bc and r["mu_s"] == "0.272"
                and r["size"] == size]
        if rows:
            both += 1
            assert e == pytest.approx(rows[0]["excess"], rel=1e-15)
    assert both == 12  # sizes 1, 20, 200 of the four configurations


def test_bench_rows_and_accuracy(tmp_path):
    B = run_bench(["chute", "incline"], sizes=[20.0], timeout=20.0, loci=False)
    methods = {r.method for r in B.rows if r.configuration == "chute"}
    assert {"auto", "mpmath 15 digits", "mpmath 30 digits", "eigen n=32", "eigen adaptive",
            "baseline mpmath findroot"} <= methods
    best = summary(B)
    assert best[("chute", "auto")]["max_error"] <= 1e-12
    assert best[("chute", "mpmath 30 digits")]["max_error"] <= 1e-15
    assert best[("chute", "eigen adaptive")]["max_error"] <= 1e-10
    assert best[("incline", "auto")]["max_error"] <= 1e-15
    # error falls with resolution in the generic solver (geometric convergence)
    e = {r.method: r.relative_error for r in B.rows if r.configuration == "chute" and r.method.startswith("eigen n=")}
    assert e["eigen n=12"] > e["eigen n=24"] and e["eigen n=24"] < 1e-9
    assert all(r.seconds > 0 for r in B.rows if r.status == "ok")
    path = tmp_path / "bench.csv"
    B.to_csv(path)
    with path.open() as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == len(B.rows) and rows[0]["configuration"] == "chute"


def test_bench_runs_the_mpmath_routes_of_the_semi_infinite_configurations():
    B = run_bench(["annular"], sizes=[20.0], timeout=20.0, loci=False)
    rows = {r.method: r for r in B.rows}
    assert rows["mpmath 30 digits"].status == "ok" and rows["mpmath 30 digits"].relative_error <= 1e-15
    assert rows["auto"].relative_error <= 1e-12


def test_bench_command_with_plot(capsys, tmp_path):
    png = tmp_path / "wp.png"
    rc = main(["bench", "incline", "--sizes", "20", "--no-loci", "--plot", str(png), "-q"])
    out, err = capsys.readouterr()
    assert rc == 0 and "error against run time" in out and "machine:" in out
    assert png.read_bytes()[:8] == PNG
    rc = main(["bench", "chute", "--sizes", "33", "--no-loci"])
    _, err = capsys.readouterr()
    assert rc == 2 and "no shipped reference" in err


@pytest.mark.parametrize("args", [
    ["locus", "annular", "--points", "30"],
    ["compare", "--points", "20"],
    ["phase", "chute", "--mu-wall", "0.28:0.5:8", "--size", "5:100:6"],
])
def test_plots_are_written(capsys, tmp_path, args):
    png = tmp_path / "fig.png"
    rc = main([*args, "--plot", str(png), "--quiet"])
    assert rc == 0 and png.read_bytes()[:8] == PNG and png.stat().st_size > 10000
    assert not list(tmp_path.glob(".fig.png.*"))  # no temporary file left behind


def test_plot_errors(capsys, tmp_path, monkeypatch):
    rc = main(["locus", "chute", "--points", "5", "--plot", str(tmp_path / "fig.jpg")])
    _, err = capsys.readouterr()
    assert rc == 2 and "allowed: .png, .pdf, .svg" in err and err.count("\n") == 1
    monkeypatch.setitem(sys.modules, "matplotlib", None)  # as if it were not installed
    rc = main(["locus", "chute", "--points", "5", "--plot", str(tmp_path / "fig.png")])
    _, err = capsys.readouterr()
    assert rc == 2 and "pip install 'flowthreshold[plot]'" in err and err.count("\n") == 1
    assert not (tmp_path / "fig.png").exists()


def test_package_ships_the_references():
    assert resources.files("flowthreshold").joinpath("data/bench_references.csv").is_file()
    assert Path(ft.__file__).parent.joinpath("data").is_dir()
