"""Reference tables (tests/data, each made by the script beside it, which imports
nothing from the package) and the one check every accuracy test uses: the
actual error is within the tolerance and within estimate / MARGIN."""

import csv
from pathlib import Path

import pytest

from flowthreshold.numerics.errormodel import MARGIN

DATA = Path(__file__).parent / "data"


def _rows(name):
    with (DATA / name).open() as fh:
        return list(csv.DictReader(fh))


THRESHOLDS = _rows("thresholds.csv")
EXTREME = _rows("extreme.csv")
GENERIC = {r["case"]: r for r in _rows("generic.csv")} if (DATA / "generic.csv").exists() else {}


def material_of(row):
    from flowthreshold import DISKS, GLASS_BEADS

    if row.get("mu_2"):
        return GLASS_BEADS
    return DISKS.with_overrides(mu_s=float(row["mu_s"]), A=float(row["A"]))


def walls_of(row):
    """(bc, surface) of a table row; 'dirichlet-both' is the incline with a Dirichlet surface."""
    if row["bc"] == "dirichlet-both":
        return "dirichlet", "dirichlet"
    return row["bc"], None


class Check:
    """Collects (actual error, estimate) over many points and fails listing the
    worst: actual <= rtol * |reference| and actual <= estimate / MARGIN."""

    def __init__(self, rtol):
        self.rtol = rtol
        self.bad = []
        self.worst = (0.0, None)
        self.worst_ratio = (0.0, None)
        self.n = 0

    def __call__(self, label, value, estimate, reference):
        self.n += 1
        err = abs(value - reference)
        rel = err / abs(reference) if reference else err
        ratio = err / estimate if estimate > 0 else (0.0 if err == 0 else float("inf"))
        if rel > self.worst[0]:
            self.worst = (rel, label)
        if ratio > self.worst_ratio[0]:
            self.worst_ratio = (ratio, label)
        if not err <= self.rtol * abs(reference):
            self.bad.append(("tolerance", label, rel))
        elif not err * MARGIN <= estimate:
            self.bad.append(("estimate / actual below the margin", label, ratio))

    def done(self):
        assert self.n > 0
        assert not self.bad, (f"{len(self.bad)} of {self.n} points fail; first {self.bad[:4]}; worst relative "
                              f"error {self.worst}; worst actual/estimate {self.worst_ratio}")
        return self.worst[0], self.worst_ratio[0]


@pytest.fixture
def check():
    return Check
