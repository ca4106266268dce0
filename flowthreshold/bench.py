"""Work-precision benchmark: relative error against wall time per threshold,
for every route of each configuration and for what a researcher would write
by hand (competitors), plus whole-locus timings.  No terminal code here.

Timing: one warm-up call (imports, caches), then repeats until 0.3 s are spent
(at most 25), the median reported.  A call is bounded by ``timeout`` seconds
(SIGALRM, so main thread only).
"""

from __future__ import annotations

import csv
import math
import platform
import signal
import statistics
import time
from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from importlib import resources
from typing import TypeVar

import numpy as np

from . import configurations
from .configurations.chute import Chute
from .errors import InputError
from .materials import DISKS, GLASS_BEADS, Material

T = TypeVar("T")
BENCH_SIZES = (1.0, 20.0, 200.0, 2000.0, 1e5)
LOCUS_GRID = (5.0, 500.0, 200)
WIDE_LOCUS = (1.0, 1e5, 200)
BIG_LOCUS = (1.0, 1e5, 10_000)
LAW_LOCUS = (1.0, 200.0, 200)
"""The glass-bead (Jop law) locus timed against the linear law's on the same sizes
(issue 10: within 10x)."""
PHASE_GRID = ((0.28, 0.5, 45), (5.0, 200.0, 40))
"""mu_wall and size axes of the timed phase grid (the CLI's default grid)."""
BUDGET = 0.3
MAX_REPEATS = 25


@dataclass(frozen=True)
class BenchRow:
    configuration: str
    bc: str
    size: float
    method: str
    relative_error: float | None  # None: failed or timed out
    seconds: float | None  # median warm wall time of one threshold
    repeats: int
    status: str  # "ok", "timeout > ...", or the error's first line


@dataclass(frozen=True)
class LocusTiming:
    configuration: str
    points: int
    seconds: float
    worst_relative_error: float
    route: str
    competitor_seconds: float | None  # the per-point competitor x points
    speedup: float | None


@dataclass(frozen=True)
class WorkTiming:
    """A whole computation timed warm: a phase grid or a locus on another grid."""

    configuration: str
    work: str
    seconds: float
    note: str  # the routes used


@dataclass(frozen=True)
class Bench:
    rows: tuple[BenchRow, ...]
    loci: tuple[LocusTiming, ...]
    machine: str
    work: tuple[WorkTiming, ...] = ()

    COLUMNS = ("configuration", "bc", "size", "method", "relative_error", "seconds", "repeats", "status")

    def rows_csv(self) -> list[list]:
        return [[r.configuration, r.bc, r.size, r.method, r.relative_error, r.seconds, r.repeats, r.status]
                for r in self.rows]

    def summary(self) -> dict[tuple[str, str], dict]:
        """Worst error, median time and failures per (configuration, method)."""
        out: dict[tuple[str, str], dict] = {}
        for r in self.rows:
            cur = out.setdefault((r.configuration, r.method), {"max_error": 0.0, "times": [], "failures": 0})
            if r.relative_error is None:
                cur["failures"] += 1
            else:
                cur["max_error"] = max(cur["max_error"], r.relative_error)
                cur["times"].append(r.seconds)
        for v in out.values():
            v["median_seconds"] = statistics.median(v.pop("times")) if v.get("times") else math.nan
        return out


def references() -> dict[tuple[str, float], float]:
    """The shipped 32-digit excesses (disks, default walls), made by
    tests/data/make_extreme_references.py --bench."""
    text = resources.files("flowthreshold").joinpath("data/bench_references.csv").read_text()
    return {(r["configuration"], float(r["size"])): float(r["excess"]) for r in csv.DictReader(text.splitlines())}


class _Timeout(TimeoutError):
    pass


def _with_timeout(fn: Callable[[], T], seconds: float) -> T:
    def handler(signum, frame):
        raise _Timeout

    old = signal.signal(signal.SIGALRM, handler)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        return fn()
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


def timed(fn: Callable[[], T], timeout: float = 30.0) -> tuple[T, float, int]:
    """(value, median warm seconds, repeats): a warm-up call first, always."""
    value = _with_timeout(fn, timeout)  # warm-up: imports, caches
    times: list[float] = []
    while len(times) < MAX_REPEATS and sum(times) < BUDGET:
        t0 = time.perf_counter()
        value = _with_timeout(fn, timeout)
        times.append(time.perf_counter() - t0)
    return value, statistics.median(times), len(times)


def cheb_competitor(name: str, size: float, material: Material = DISKS, n: int = 40) -> float:
    """What a researcher writes: Chebyshev collocation (Trefethen's cheb) of
    A^2 lap g + (mu_w f(x) - mu_s) g = 0 with n points on the configuration's
    domain (an infinite end cut at 15 Airy lengths of the wall layer), the
    pencil in mu_w solved by scipy.linalg.eig, the smallest real eigenvalue above
    mu_s taken.  Returns the excess.  Not used by the tool."""
    import scipy.linalg as sla

    cfg = configurations.get(name)
    walls = cfg.walls()
    prob = cfg.problem(1.0, size, material, walls)  # mu = mu_w f(x): its field at mu_w = 1 is f
    a, b = prob.domain
    if math.isinf(b):  # 15 Airy lengths of the wall layer, and at least 10 A
        b = a + max(15.0 * (material.A**2 * size / material.mu_s) ** (1.0 / 3.0), 10.0 * material.A)
    j = np.arange(n + 1)
    t = np.cos(np.pi * j / n)
    c = np.ones(n + 1)
    c[0] = c[-1] = 2.0
    c *= (-1.0) ** j
    D = np.outer(c, 1.0 / c) / (t[:, None] - t[None, :] + np.eye(n + 1))
    D -= np.diag(D.sum(axis=1))
    x = a + (b - a) * (1 - t) / 2
    Dx = -2.0 / (b - a) * D
    L = material.A**2 * (Dx @ Dx + (np.diag(prob.m / (prob.origin + x)) @ Dx if prob.m else 0))
    L = L - material.mu_s * np.eye(n + 1)
    F = np.diag(np.asarray(prob.field(x), float))
    for row, bc in ((0, prob.left), (n, prob.right)):  # x[0] = a, x[n] = b
        L[row] = Dx[row] if bc.kind == "neumann" else np.eye(n + 1)[row]
        F[row] = 0.0
    vals = sla.eig(L, -F, right=False)
    ok = np.isfinite(vals) & (np.abs(vals.imag) < 1e-8 * np.abs(vals.real)) & (vals.real > material.mu_s)
    return float(np.min(vals.real[ok])) - material.mu_s


def airy_competitor(size: float, material: Material = DISKS) -> float:
    """The chute by hand: eq. 3.19 with scipy's (unscaled) Airy functions and
    scipy.optimize.brentq on the first sign change of a scan of mu_w.  Returns
    the excess.  Not used by the tool."""
    from scipy.optimize import brentq
    from scipy.special import airy

    mu_s, s = material.mu_s, size / material.A

    def F(mw):
        cc = (2 * mw / s) ** (2 / 3)
        _, a0, _, b0 = airy(mu_s / cc)
        _, a1, _, b1 = airy((mu_s - mw) / cc)
        return a0 * b1 - b0 * a1

    grid = mu_s * (1 + np.geomspace(1e-9, 10.0, 400))
    vals = np.array([F(g) for g in grid])
    k = np.nonzero(np.sign(vals[:-1]) != np.sign(vals[1:]))[0]
    if k.size == 0 or not np.all(np.isfinite(vals[: k[0] + 2])):
        raise ValueError("no sign change (the unscaled Airy functions overflow)")
    return brentq(F, grid[k[0]], grid[k[0] + 1], xtol=1e-16, rtol=8.9e-16) - mu_s


def _mp(cfg, size: float, walls, dps: int) -> Callable[[], float]:
    return lambda: cfg.mpmath(size, DISKS, walls, 1e-12, dps=dps).excess


def _route(route, size: float, walls, rtol: float) -> Callable[[], float]:
    return lambda: route.solve(size, DISKS, walls, rtol).excess


def _methods(name: str, size: float) -> list[tuple[str, Callable[[], float]]]:
    from .thresholds import threshold

    cfg = configurations.get(name)
    walls = cfg.walls()
    out: list[tuple[str, Callable[[], float]]] = [("auto", lambda: threshold(cfg, size).excess)]
    for route in cfg.routes(DISKS, walls):
        if route.method == "mpmath":
            for dps in (15, 30):
                out.append((f"mpmath {dps} digits", _mp(cfg, size, walls, dps)))
        else:
            out.append((route.method, _route(route, size, walls, 1e-10 if route.method == "eigen" else 1e-12)))
    out.append(("competitor: Chebyshev N=40 + eig", lambda: cheb_competitor(name, size)))
    if isinstance(cfg, Chute):  # the chute's closed form by hand
        out.append(("competitor: airye + brentq", lambda: airy_competitor(size)))
    return out


def run_bench(names=None, sizes=BENCH_SIZES, timeout: float = 30.0, loci: bool = True,
              progress: Callable[[int, int], None] | None = None) -> Bench:
    """Time every route at every size against the shipped references."""
    from .checks import in_range
    from .loci import locus

    timeout = in_range("timeout", timeout, 0.1, 3600.0)
    refs = references()
    shipped = list(dict.fromkeys(name for name, _ in refs))  # the configurations with shipped references
    names = list(names or shipped)
    for n in names:
        if n not in shipped:
            raise InputError(f"configuration={n!r} has no shipped bench references; allowed: {', '.join(shipped)}")
    for s in sizes:
        if not all((n, float(s)) in refs for n in names):
            raise InputError(f"size={s:g} has no shipped reference; allowed: {', '.join(f'{v:g}' for v in BENCH_SIZES)}")
    jobs = [(n, float(s), label, fn) for n in names for s in sizes for label, fn in _methods(n, float(s))]
    total = len(jobs) + (len(names) if loci else 0)
    rows = []
    for k, (name, size, label, fn) in enumerate(jobs):
        bc = configurations.get(name).walls().bc
        ref = refs[(name, size)]
        try:
            value, sec, rep = timed(fn, timeout)
            rows.append(BenchRow(name, bc, size, label, abs(value - ref) / ref, sec, rep, "ok"))
        except _Timeout:
            rows.append(BenchRow(name, bc, size, label, None, None, 0, f"timeout > {timeout:g} s"))
        except Exception as e:  # noqa: BLE001 - a failing method is a result of the benchmark
            msg = (str(e).splitlines() or [type(e).__name__])[0][:80]
            rows.append(BenchRow(name, bc, size, label, None, None, 0, f"{type(e).__name__}: {msg}"))
        if progress:
            progress(k + 1, total)
    timings = []
    work: list[WorkTiming] = []
    if loci:
        grid = np.geomspace(*LOCUS_GRID)
        for j, name in enumerate(names):
            L, sec, _ = timed(partial(locus, name, grid), timeout * 10)
            worst = float(np.nanmax(np.where(L.excess > 0, L.error_estimates / L.excess, 0.0)))
            comp = [r.seconds for r in rows if r.configuration == name and r.method.startswith("competitor: Cheb")
                    and r.seconds is not None and LOCUS_GRID[0] <= r.size <= LOCUS_GRID[1]]
            csec = statistics.median(comp) * grid.size if comp else None
            timings.append(LocusTiming(name, grid.size, sec, worst, L.route, csec, csec / sec if csec else None))
            work.extend(_work(name, timeout * 10))
            if progress:
                progress(len(jobs) + j + 1, total)
        work.extend(_cold())
    return Bench(tuple(rows), tuple(timings), machine(), tuple(work))


def _cold_commands() -> tuple[tuple[str, ...], ...]:
    """Timed each in a new process: start-up, imports, the work and the output
    (piped); the locus is issue 10's cold-start goal (annular shear, A = 0.9)."""
    from .configurations.annular import CONFIGURATION as annular

    return (("import flowthreshold",), ("threshold", annular.name, "--size", "26"),
            ("locus", annular.name, "--A", "0.9", "--quiet"))


def _cold(repeats: int = 3) -> list[WorkTiming]:
    """The wall time of each of :func:`_cold_commands` in a new interpreter (median of
    ``repeats``; the first run is a warm-up of the file cache)."""
    import subprocess
    import sys
    import time

    out = []
    for cmd in _cold_commands():
        argv = [sys.executable, "-c", cmd[0]] if cmd[0].startswith("import ") else [sys.executable, "-m",
                                                                                     "flowthreshold", *cmd]
        times = []
        for _ in range(repeats + 1):
            t0 = time.perf_counter()
            subprocess.run(argv, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=True)
            times.append(time.perf_counter() - t0)
        label = cmd[0] if cmd[0].startswith("import ") else "flowthreshold " + " ".join(cmd)
        out.append(WorkTiming("cli", f"cold `{label}`", statistics.median(times[1:]), "new process, piped"))
    return out


def _work(name: str, timeout: float) -> list[WorkTiming]:
    """A phase grid (PHASE_GRID) and loci on WIDE_LOCUS and BIG_LOCUS, timed warm."""
    from collections import Counter

    from .loci import locus, phase

    (m0, m1, nm), (s0, s1, ns) = PHASE_GRID
    mus, sizes = np.linspace(m0, m1, nm), np.linspace(s0, s1, ns)
    P, sec, _ = timed(partial(phase, name, mus, sizes), timeout)
    routes = ", ".join(f"{k} {v}" for k, v in Counter(m for row in P.method for m in row).items())
    out = [WorkTiming(name, f"phase {nm} x {ns}", sec, routes)]
    for lo, hi, n in (WIDE_LOCUS, BIG_LOCUS):
        L, sec, _ = timed(partial(locus, name, np.geomspace(lo, hi, n)), timeout)
        out.append(WorkTiming(name, f"locus, {n} sizes {lo:g}..{hi:g}", sec, L.route))
    lo, hi, n = LAW_LOCUS
    grid = np.geomspace(lo, hi, n)
    _, linear, _ = timed(partial(locus, name, grid), timeout)
    L, sec, _ = timed(partial(locus, name, grid, GLASS_BEADS), timeout)
    out.append(WorkTiming(name, f"glass-bead locus, {n} sizes {lo:g}..{hi:g}", sec,
                          f"{sec / linear:.1f}x the linear law's ({_ms(linear)}); {L.route}"))
    return out


def machine() -> str:
    import os

    import mpmath
    import scipy

    cpus = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    return (f"{platform.machine()}, {cpus} cores, Python {platform.python_version()}, numpy {np.__version__}, "
            f"scipy {scipy.__version__}, mpmath {mpmath.__version__}")


def _ms(sec: float) -> str:
    return f"{sec * 1e3:.3g} ms" if sec >= 1e-3 else f"{sec * 1e6:.3g} us"


def tables(bench: Bench) -> list:
    """The report's rich tables: every row, the summary per method, the loci."""
    from .report import Table

    t = Table(title="error against run time (relative error of mu_wall - mu_s; median warm time per threshold)")
    for col in ("configuration", "size", "method", "rel. error", "time", "status"):
        t.add_column(col, justify="right" if col in ("size", "rel. error", "time") else "left", no_wrap=True)
    for r in bench.rows:
        t.add_row(r.configuration, f"{r.size:g}", r.method, "" if r.relative_error is None else f"{r.relative_error:.1e}",
                  "" if r.seconds is None else _ms(r.seconds), r.status)
    s = Table(title="summary per method over the sizes (worst relative error, median time, failures)")
    for col in ("configuration", "method", "worst error", "median time", "failed"):
        s.add_column(col, no_wrap=True)
    for (name, m), v in bench.summary().items():
        s.add_row(name, m, f"{v['max_error']:.1e}", "" if math.isnan(v["median_seconds"]) else _ms(v["median_seconds"]),
                  str(v["failures"]) if v["failures"] else "")
    out = [t, s]
    if bench.loci:
        lt = Table(title=f"{LOCUS_GRID[2]}-point locus, sizes geomspace({LOCUS_GRID[0]:g}, {LOCUS_GRID[1]:g}), auto "
                         "(warm, in-process)")
        for col in ("configuration", "locus time", "per point", "worst est. rel. error", "route",
                    "competitor x points", "speed-up"):
            lt.add_column(col, no_wrap=True)
        for L in bench.loci:
            lt.add_row(L.configuration, _ms(L.seconds), _ms(L.seconds / L.points), f"{L.worst_relative_error:.1e}",
                       L.route, "" if L.competitor_seconds is None else _ms(L.competitor_seconds),
                       "" if L.speedup is None else f"{L.speedup:,.0f}x")
        out.append(lt)
    if bench.work:
        wt = Table(title="whole computations (warm, in-process; default walls, disks)")
        for col in ("configuration", "work", "time", "routes"):
            wt.add_column(col, no_wrap=col != "routes")
        for w in bench.work:
            wt.add_row(w.configuration, w.work, _ms(w.seconds), w.note)
        out.append(wt)
    return out


def plot(bench: Bench, path: str, out=None) -> None:
    """Error against time, log-log, one marker per method, one panel per configuration."""
    from .plots import _save, output, require

    plt = require()
    names = list(dict.fromkeys(r.configuration for r in bench.rows))
    methods = list(dict.fromkeys(r.method for r in bench.rows))
    markers = "osD^v<>ph*XP"
    ncol = min(2, len(names))
    nrow = -(-len(names) // ncol)
    fig, axes = plt.subplots(nrow, ncol, figsize=(5.4 * ncol, 4.2 * nrow), sharey=True, squeeze=False)
    flat = list(axes.flat)
    for ax in flat[len(names):]:
        ax.set_visible(False)
    for ax, name in zip(flat, names, strict=False):
        for k, m in enumerate(methods):
            pts = [(r.seconds, max(r.relative_error, 1e-17)) for r in bench.rows
                   if r.configuration == name and r.method == m and r.seconds is not None
                   and r.relative_error is not None]
            if pts:
                tt, ee = zip(*pts, strict=True)
                ax.loglog(tt, ee, markers[k % len(markers)], color=f"C{k % 10}", label=m, alpha=0.8)
        ax.set_title(name)
        ax.set_xlabel("wall time per threshold [s]")
        ax.grid(True, which="major", alpha=0.3)
    for row in axes:
        row[0].set_ylabel("relative error of the excess\n(exact agreement drawn at 1e-17)")
    handles, labels = [], []
    for ax in flat[: len(names)]:
        for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
            if lab not in labels:
                handles.append(h)
                labels.append(lab)
    fig.legend(handles, labels, loc="lower center", ncol=3, fontsize=8, frameon=False)
    sizes = ", ".join(f"{s:g}" for s in sorted({r.size for r in bench.rows}))
    fig.suptitle(f"error against run time, sizes {sizes} (disks, default walls)\n{bench.machine}", fontsize=9)
    fig.tight_layout(rect=(0, 0.1, 1, 1))
    _save(fig, out or output(path))
