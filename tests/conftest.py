import csv
from pathlib import Path

import pytest

DATA = Path(__file__).parent / "data"


def load_references():
    with (DATA / "thresholds.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    for r in rows:
        r["size"] = float(r["size"])
        r["excess"] = float(r["excess"])
    return rows


REFERENCES = load_references()


def material_of(row):
    from flowthreshold import DISKS, GLASS_BEADS

    if row["mu_2"]:
        return GLASS_BEADS
    if row["mu_s"] == "0.272":
        return DISKS
    return DISKS.with_overrides(mu_s=float(row["mu_s"]), A=float(row["A"]))


def check_table(compute, rows, rtol, honest=True):
    """Compare compute(row) -> (excess, error_estimate) with the reference table.

    Fails listing the worst points; with ``honest`` the error estimate must also
    bound the actual error."""
    bad, worst = [], []
    for row in rows:
        e, est = compute(row)
        ref = row["excess"]
        err = abs(e - ref)
        worst.append((err / ref, row["configuration"], row["bc"], row["size"], est / ref))
        if not err <= rtol * ref:
            bad.append(("tolerance", worst[-1]))
        elif honest and not err <= est:
            bad.append(("estimate below actual error", worst[-1]))
    worst.sort(reverse=True)
    assert not bad, f"{len(bad)} failures, first: {bad[:5]}; worst: {worst[:3]}"
    return worst[0][0]


@pytest.fixture
def refs():
    return REFERENCES
