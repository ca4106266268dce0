"""CLI: exit codes, one-line errors, JSON and CSV output (no pandas needed)."""

import csv
import io
import json
import os

import pytest

from flowthreshold.cli import main


def run(capsys, *args):
    code = main(list(args))
    out, err = capsys.readouterr()
    return code, out, err


def test_threshold_json(capsys):
    code, out, err = run(capsys, "threshold", "shear-gravity", "--size", "23.5", "--json")
    assert code == 0 and err == ""
    d = json.loads(out)
    assert d["threshold"] == pytest.approx(0.3202106708077296, abs=1e-13)
    assert 0 < d["error_estimate"] < 1e-12 and d["bc"] == "neumann"


def test_incline_glass_beads_reports_degrees(capsys):
    code, out, _ = run(capsys, "threshold", "incline", "--size", "10", "--material", "glass-beads", "--json")
    d = json.loads(out)
    assert code == 0 and d["law"] == "jop"
    assert d["theta_deg"] == pytest.approx(21.17955511670, abs=1e-9)
    code, out, _ = run(capsys, "threshold", "incline", "--size", "10", "--material", "glass-beads")
    assert "theta_stop" in out and "deg" in out


def test_critical_size_json(capsys):
    code, out, _ = run(capsys, "critical-size", "annular", "--mu-wall", "0.35", "--json")
    d = json.loads(out)
    assert code == 0 and d["size"] == pytest.approx(26.5383266839, rel=1e-10) and "error_estimate" in d


def test_locus_csv_rows_and_columns(tmp_path, capsys):
    p = tmp_path / "chute.csv"
    code, _, _ = run(capsys, "locus", "chute", "--sizes", "10,20,30,40,60", "--csv", str(p))
    assert code == 0
    rows = list(csv.DictReader(io.StringIO(p.read_text())))
    assert len(rows) == 5
    for col in ("configuration", "bc", "mu_s", "A", "size", "threshold", "error_estimate"):
        assert col in rows[0]
    assert float(rows[1]["threshold"]) == pytest.approx(0.3788922448422032, abs=1e-15)
    assert not [f for f in os.listdir(tmp_path) if f.endswith(".tmp")]


def test_locus_csv_stdout_and_log_grid(capsys):
    code, out, _ = run(capsys, "locus", "incline", "--min", "5", "--max", "500", "--points", "7", "--log",
                       "--csv", "-")
    rows = list(csv.DictReader(io.StringIO(out)))
    assert code == 0 and len(rows) == 7
    assert float(rows[-1]["size"]) == pytest.approx(500) and rows[0]["theta_deg"]


def test_compare_csv(tmp_path, capsys):
    p = tmp_path / "fig36.csv"
    code, _, _ = run(capsys, "compare", "--points", "5", "--csv", str(p), "--quiet")
    rows = list(csv.DictReader(io.StringIO(p.read_text())))
    assert code == 0 and len(rows) == 20
    assert {r["configuration"] for r in rows} == {"incline", "shear-gravity", "annular", "chute"}


@pytest.mark.parametrize(
    "args,needle",
    [
        (["threshold", "annular", "--size", "-1"], "size=-1.0"),
        (["threshold", "annular", "--size", "nan"], "size=nan"),
        (["threshold", "annular", "--size", "inf"], "size=inf"),
        (["threshold", "annular", "--size", "3", "--mu-s", "0"], "mu_s=0.0"),
        (["threshold", "annular", "--size", "3", "--A", "-2"], "A=-2.0"),
        (["threshold", "annulus", "--size", "3"], "annulus"),
        (["threshold", "chute", "--size", "3", "--bc", "robin"], "robin"),
        (["threshold", "chute", "--size", "3", "--surface", "neumann"], "incline only"),
        (["critical-size", "annular", "--mu-wall", "0.25"], "mu_wall=0.25"),
        (["locus", "chute", "--sizes", "10,x"], "'x'"),
        (["locus", "chute", "--min", "10", "--max", "5"], "10..5"),
        (["threshold", "chute", "--size", "3", "--material", "sand"], "sand"),
    ],
)
def test_bad_input_one_line_exit_2(capsys, args, needle):
    code, out, err = run(capsys, *args)
    assert code == 2
    assert out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and needle in lines[0]
    assert "Traceback" not in err


def test_unwritable_csv_writes_nothing(tmp_path, capsys):
    target = tmp_path / "missing" / "x.csv"
    code, _, err = run(capsys, "locus", "chute", "--sizes", "10", "--csv", str(target))
    assert code == 2 and "does not exist" in err and not target.exists()
    d = tmp_path / "ro"
    d.mkdir()
    os.chmod(d, 0o500)
    try:
        if os.access(d, os.W_OK):  # root ignores permissions: check the directory case instead
            code, _, err = run(capsys, "locus", "chute", "--sizes", "10", "--csv", str(tmp_path))
            assert code == 2 and "directory" in err
        else:
            code, _, err = run(capsys, "locus", "chute", "--sizes", "10", "--csv", str(d / "x.csv"))
            assert code == 2 and "not writable" in err
    finally:
        os.chmod(d, 0o700)
    assert list(d.iterdir()) == []


def test_existing_csv_is_replaced_atomically(tmp_path, capsys):
    p = tmp_path / "a.csv"
    p.write_text("old\n")
    code, _, _ = run(capsys, "locus", "incline", "--sizes", "1,2", "--csv", str(p))
    assert code == 0 and p.read_text().startswith("configuration,")


def test_materials_and_help(capsys):
    code, out, _ = run(capsys, "materials")
    assert code == 0 and "glass-beads" in out and "0.3819" in out
    code, out, _ = run(capsys, "--help")
    assert code == 0 and "locus" in out


def test_locus_table_and_no_progress_when_piped(capsys):
    code, out, err = run(capsys, "locus", "annular", "--points", "30", "--min", "10")
    assert code == 0 and "annular" in out and err == ""
    code, out, err = run(capsys, "locus", "annular", "--points", "30")
    assert code == 0 and err.startswith("warning: 1 point(s) above mu_wall = 0.5")
