"""The distribution of actual error / error estimate over every reference point
(tests/data/*.csv): the numbers behind the error model's safety factor.

Run:  python tests/margins.py            (with the BLAS threads of the environment)
      OPENBLAS_NUM_THREADS=1 python tests/margins.py
Prints, per route, the number of points, the largest ratio actual/estimate and
how many exceed 1/10, 1/3 (the margin the estimates promise) and 1.
"""

from __future__ import annotations

import math
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(__file__))

from conftest import EXTREME, GENERIC, THRESHOLDS, material_of, walls_of  # noqa: E402

import flowthreshold as ft  # noqa: E402


def ratios(rows, **kw):
    out = []
    for row in rows:
        bc, surface = walls_of(row)
        r = ft.threshold(row["configuration"], float(row["size"]), material_of(row), bc=bc, surface=surface, **kw)
        err = abs(r.excess - float(row["excess"]))
        out.append((err / r.error_estimate if r.error_estimate > 0 else (0.0 if err == 0 else math.inf),
                    err / abs(float(row["excess"]))))
    return out


def generic_ratios():
    from test_generic import CASES  # the same problems the tests solve

    out = []
    for name, (field, domain, kw) in CASES.items():
        r = ft.growth_rate(ft.StabilityProblem(field, domain, **kw), rtol=1e-10)
        ref = float(GENERIC[name]["value"])
        err = abs(r.growth_rate - ref)
        out.append((err / r.error_estimate, err / max(abs(ref), 0.072)))
    return out


def flow_ratios():
    from test_flow import FLOWS, _call  # the same calls the tests make

    v_out, mu_out = [], []
    for row in FLOWS.values():
        cfg, size, mu_w, mat, kw = _call(row)
        r = ft.flow(cfg, size, mu_w, mat, **kw)
        err = abs(r.v - float(row["v"]))
        v_out.append((err / r.v_error, err / float(row["v"])))
        back = ft.flow(cfg, size, None, mat, v=float(row["v"]), **kw)
        err = abs((back.mu_wall - mat.mu_s) - (mu_w - mat.mu_s))
        mu_out.append((err / back.mu_wall_error, err / (mu_w - mat.mu_s)))
    return v_out, mu_out


def growth_ratios():
    from test_phase import GROWTH

    out = []
    groups = sorted({(r["configuration"], r["bc"], float(r["size"])) for r in GROWTH})
    for config, bc, size in groups:
        sub = [r for r in GROWTH if (r["configuration"], r["bc"], float(r["size"])) == (config, bc, size)]
        P = ft.phase(config, [float(r["mu_wall"]) for r in sub], [size], bc=bc)
        for j, r in enumerate(sub):
            ref = float(r["growth_rate"])
            err = abs(float(P.growth_rate[0, j]) - ref)
            out.append((err / float(P.growth_rate_error[0, j]), err / abs(ref)))
    return out


def locus_ratios(kind, points):
    """Interpolated (or vectorised) loci over each table's range, at its sizes."""
    from test_interpolation import GROUPS, _check

    out = []

    def collect(label, value, estimate, reference):
        err = abs(value - reference)
        out.append((err / estimate if estimate > 0 else (0.0 if err == 0 else math.inf), err / abs(reference)))

    for key, rows in sorted(GROUPS.items()):
        if key[0] == kind:
            _check(rows, points, collect)
    return out


def report(label, pairs):
    """pairs: (actual / estimate, relative error) per point."""
    a = np.array(pairs)
    v, rel = a[:, 0], a[:, 1]
    print(f"{label:40s} {v.size:4d} points  worst rel. error {rel.max():.1e}  actual/estimate: max {v.max():.3f}  "
          f"> 1/10: {int(np.sum(v > 0.1)):3d}  > 1/3: {int(np.sum(v > 1 / 3))}  > 1: {int(np.sum(v > 1))}")
    return [tuple(x) for x in a]


def main():
    threads = os.environ.get("OPENBLAS_NUM_THREADS", "default")
    print(f"BLAS threads: {threads}")
    t0 = time.perf_counter()
    allv = []
    allv += list(report("thresholds.csv, default route", ratios(THRESHOLDS)))
    allv += list(report("thresholds.csv, --method eigen (disks)",
                        ratios([r for r in THRESHOLDS if r["mu_s"] == "0.272" and not r["mu_2"]], method="eigen")))
    allv += list(report("extreme.csv, default route", ratios(EXTREME)))
    allv += list(report("generic.csv, growth rates", generic_ratios()))
    allv += list(report("growth.csv, phase-grid growth rates", growth_ratios()))
    allv += list(report("thresholds.csv, 200-point loci", locus_ratios("table", 200)))
    allv += list(report("thresholds.csv, 10,000-point loci", locus_ratios("table", 10_000)))
    allv += list(report("extreme.csv, 200-point loci", locus_ratios("extreme", 200)))
    v_r, mu_r = flow_ratios()
    allv += list(report("flows.csv, v at mu_wall", v_r))
    allv += list(report("flows.csv, mu_wall - mu_s at v", mu_r))
    report("all", allv)
    print(f"{time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
