"""Work-precision benchmark: relative error against wall time per threshold, for
every route the tool has and for a plain mpmath baseline, plus the 200-point
locus timings.  No terminal code here (the CLI prints and plots)."""

from __future__ import annotations

import csv
import math
import signal
import statistics
import time
from collections.abc import Callable
from dataclasses import dataclass
from importlib import resources

from .materials import DISKS

BENCH_SIZES = (1.0, 20.0, 200.0, 2000.0, 1e5)
BENCH_CASES = {"incline": "dirichlet", "shear-gravity": "neumann", "annular": "neumann", "chute": "neumann"}
EIGEN_NS = (12, 16, 24, 32, 48)
LOCUS_SIZES = (5.0, 500.0, 200)  # geomspace(5, 500, 200)

COLUMNS = ("configuration", "bc", "size", "method", "relative_error", "seconds", "repeats", "status")


@dataclass(frozen=True)
class BenchRow:
    configuration: str
    bc: str
    size: float
    method: str
    relative_error: float | None  # None when the method failed or timed out
    seconds: float | None  # median wall time of one threshold (warm)
    repeats: int
    status: str  # "ok", "timeout", or the error's first line

    def row(self) -> list:
        return [self.configuration, self.bc, self.size, self.method, self.relative_error, self.seconds, self.repeats,
                self.status]


@dataclass(frozen=True)
class LocusTiming:
    configuration: str
    points: int
    seconds: float  # median of warm repeats, whole locus
    worst_relative_error: float  # largest error estimate / excess along the locus
    methods: str  # routes auto used
    baseline_seconds: float | None  # baseline per threshold (median over the bench sizes in the locus range
    # where it was right to 1e-10) x points; None if it was right at none of them
    speedup: float | None


@dataclass(frozen=True)
class Bench:
    rows: tuple[BenchRow, ...]
    loci: tuple[LocusTiming, ...]
    machine: str

    def to_csv(self, path) -> None:
        from .export import write_csv

        write_csv(path, COLUMNS, [r.row() for r in self.rows])


def references() -> dict[tuple[str, float], float]:
    """The shipped high-precision excesses (disks, default walls), made by
    tests/data/make_extreme_references.py --bench (Taylor shooting / closed forms
    in mpmath at 50 digits)."""
    text = resources.files("flowthreshold").joinpath("data/bench_references.csv").read_text()
    out = {}
    for r in csv.DictReader(text.splitlines()):
        out[(r["configuration"], float(r["size"]))] = float(r["excess"])
    return out


class _Timeout(Exception):
    pass


def _with_timeout(fn: Callable[[], float], seconds: float) -> float:
    def handler(signum, frame):
        raise _Timeout

    old = signal.signal(signal.SIGALRM, handler)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        return fn()
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


def _time(fn: Callable[[], float], timeout: float, budget: float = 0.3, max_repeats: int = 7):
    """(value, median seconds, repeats): one warm-up call, then repeats until
    ``budget`` seconds are spent (a single call when the warm-up was slow)."""
    t0 = time.perf_counter()
    value = _with_timeout(fn, timeout)
    first = time.perf_counter() - t0
    if first > budget:
        return value, first, 1
    times = []
    while len(times) < max_repeats and sum(times) < budget:
        t0 = time.perf_counter()
        value = fn()
        times.append(time.perf_counter() - t0)
    return value, statistics.median(times), len(times)


def _module(configuration: str):
    """The configuration's module (for its mpmath routes)."""
    import importlib

    return importlib.import_module(f".{configuration.replace('-', '_')}", __package__)


def baseline(configuration: str, size: float, material=DISKS, bc: str = "neumann") -> float:
    """What a researcher writes: mpmath ``findroot`` (secant, default settings and
    working precision) on the thesis' characteristic function, started at the
    large-size law.  Not used by the tool; the bench's yardstick."""
    import mpmath as mp

    from .api import get_configuration

    cfg = get_configuration(configuration)
    guess = cfg.asymptotic(size, material, bc, None)
    if configuration == "incline":
        k, A = mp.pi / 2, material.A
        return float(mp.findroot(lambda e: size - k * A / mp.sqrt(e), guess))
    F = _module(configuration).charfun(size, material, bc)
    return float(mp.findroot(F, mp.mpf(guess)))


def _methods(name: str, size: float, bc: str):
    from .api import default_rtol, get_configuration, solve
    from .stability.configs import eigen_at

    cfg = get_configuration(name)
    m = DISKS
    out = [("auto", lambda: solve(cfg, size, m, bc, "auto", default_rtol(size, m, "auto", cfg)).excess)]
    if "mpmath" in cfg.methods:
        mp_closed = _module(name).mp_closed
        out += [(f"mpmath {d} digits", lambda d=d: mp_closed(size, m, bc, dps=d).excess) for d in (15, 30)]
    out += [(f"eigen n={n}", lambda n=n: eigen_at(name, size, m, bc, n)) for n in EIGEN_NS]
    out.append(("eigen adaptive", lambda: solve(cfg, size, m, bc, "eigen", 1e-10).excess))
    out.append(("baseline mpmath findroot", lambda: baseline(name, size, m, bc)))
    return out


def run_bench(configurations=None, sizes=BENCH_SIZES, timeout: float = 30.0, loci: bool = True,
              progress: Callable[[int, int], None] | None = None) -> Bench:
    """Time every method at every size against the shipped references.

    ``timeout`` bounds one call (seconds; a SIGALRM, so main thread only)."""
    import platform

    import numpy as np

    from .errors import InputError
    from .loci import locus

    refs = references()
    names = list(configurations or BENCH_CASES)
    for n in names:
        if n not in BENCH_CASES:
            raise InputError(f"configuration={n!r} is not known; allowed: {', '.join(BENCH_CASES)}")
    for s in sizes:
        if not any((n, float(s)) in refs for n in names):
            raise InputError(f"size={s:g} has no shipped reference; allowed: {', '.join(f'{v:g}' for v in BENCH_SIZES)}")
    jobs = [(n, float(s), label, fn) for n in names for s in sizes for label, fn in _methods(n, float(s), BENCH_CASES[n])]
    total = len(jobs) + (len(names) if loci else 0)
    rows = []
    for k, (name, size, label, fn) in enumerate(jobs):
        ref = refs[(name, size)]
        try:
            value, sec, rep = _time(fn, timeout)
            err = abs(value - ref) / ref
            rows.append(BenchRow(name, BENCH_CASES[name], size, label, err, sec, rep, "ok"))
        except _Timeout:
            rows.append(BenchRow(name, BENCH_CASES[name], size, label, None, None, 0, f"timeout > {timeout:g} s"))
        except Exception as e:  # noqa: BLE001 - a failing method is a result of the benchmark
            msg = (str(e).splitlines() or [type(e).__name__])[0][:80]
            rows.append(BenchRow(name, BENCH_CASES[name], size, label, None, None, 0, f"{type(e).__name__}: {msg}"))
        if progress:
            progress(k + 1, total)
    timings = []
    if loci:
        grid = np.geomspace(*LOCUS_SIZES)
        for j, name in enumerate(names):
            locus(name, grid)  # warm
            times = []
            for _ in range(3):
                t0 = time.perf_counter()
                L = locus(name, grid)
                times.append(time.perf_counter() - t0)
            worst = float(np.max(L.error_estimates / L.excess))
            methods = ", ".join(sorted({r.method for r in L.results}))
            # the baseline's time where it got the right answer (equal accuracy: <= 1e-10)
            base = [r.seconds for r in rows if r.configuration == name and r.method.startswith("baseline")
                    and r.relative_error is not None and r.relative_error <= 1e-10
                    and LOCUS_SIZES[0] <= r.size <= LOCUS_SIZES[1]]
            bsec = statistics.median(base) * grid.size if base else None
            sec = statistics.median(times)
            timings.append(LocusTiming(name, grid.size, sec, worst, methods, bsec, bsec / sec if bsec else None))
            if progress:
                progress(len(jobs) + j + 1, total)
    machine = f"{platform.processor() or platform.machine()}, {_cpus()} cores, Python {platform.python_version()}, " \
              f"numpy {np.__version__}, {_versions()}"
    return Bench(tuple(rows), tuple(timings), machine)


def _cpus() -> int:
    import os

    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)


def _versions() -> str:
    import mpmath
    import scipy

    return f"scipy {scipy.__version__}, mpmath {mpmath.__version__}"


def plot(bench: Bench, path: str) -> None:
    """Error against time, log-log, one marker per method, one panel per
    configuration (matplotlib, the ``plot`` extra)."""
    from .plots import require_matplotlib

    plt = require_matplotlib()
    names = list(dict.fromkeys(r.configuration for r in bench.rows))
    methods = list(dict.fromkeys(r.method for r in bench.rows))
    markers = "osD^v<>ph*XP"
    ncol = min(2, len(names))
    nrow = -(-len(names) // ncol)
    fig, axes = plt.subplots(nrow, ncol, figsize=(5.2 * ncol, 4.0 * nrow), sharey=True, squeeze=False)
    flat = list(axes.flat)
    for ax in flat[len(names):]:
        ax.set_visible(False)
    for ax, name in zip(flat, names, strict=False):
        for k, m in enumerate(methods):
            pts = [(r.seconds, max(r.relative_error, 1e-17)) for r in bench.rows
                   if r.configuration == name and r.method == m and r.seconds is not None]
            if pts:
                t, e = zip(*pts, strict=True)
                ax.loglog(t, e, markers[k % len(markers)], label=m, alpha=0.8)
        ax.set_title(name)
        ax.set_xlabel("wall time per threshold [s]")
        ax.grid(True, which="major", alpha=0.3)
    for row in axes:
        row[0].set_ylabel("relative error of the excess\n(exact agreement drawn at 1e-17)")
    handles, labels = flat[0].get_legend_handles_labels()
    for ax in flat[1:len(names)]:
        for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
            if lab not in labels:
                handles.append(h)
                labels.append(lab)
    fig.legend(handles, labels, loc="lower center", ncol=5, fontsize=8, frameon=False)
    fig.suptitle(f"error against run time, sizes {', '.join(f'{s:g}' for s in sorted({r.size for r in bench.rows}))}"
                 f" (disks, default walls)\n{bench.machine}", fontsize=9)
    fig.tight_layout(rect=(0, 0.07, 1, 1))
    from .plots import save

    save(fig, path)


def summary(bench: Bench) -> dict:
    """Best error and time per (configuration, method) (for reports and tests)."""
    out = {}
    for r in bench.rows:
        key = (r.configuration, r.method)
        cur = out.setdefault(key, {"max_error": 0.0, "median_seconds": [], "failures": 0})
        if r.relative_error is None:
            cur["failures"] += 1
        else:
            cur["max_error"] = max(cur["max_error"], r.relative_error)
            cur["median_seconds"].append(r.seconds)
    for v in out.values():
        v["median_seconds"] = statistics.median(v["median_seconds"]) if v["median_seconds"] else math.nan
    return out
