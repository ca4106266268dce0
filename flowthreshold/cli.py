"""Command-line interface: parsing and printing only; every number comes from
the library.  Heavy modules are imported inside the commands."""

from __future__ import annotations

import json
import sys
from enum import Enum
from typing import Annotated

import typer

app = typer.Typer(
    name="flowthreshold",
    help="Flow thresholds of dense granular flows under the nonlocal granular fluidity (NGF) model.",
    add_completion=False,
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,  # plain click help: typer's rich help costs ~0.27 s of imports per --help
)


class Config(str, Enum):
    incline = "incline"
    shear_gravity = "shear-gravity"
    annular = "annular"
    chute = "chute"


class BC(str, Enum):
    neumann = "neumann"
    dirichlet = "dirichlet"


class Method(str, Enum):
    auto = "auto"
    closed = "closed"
    spectral = "spectral"
    mpmath = "mpmath"
    eigen = "eigen"


MaterialOpt = Annotated[str, typer.Option("--material", "-m", help="Material preset (see `materials`).")]
MuSOpt = Annotated[float | None, typer.Option("--mu-s", help="Override mu_s of the preset (> 0).")]
AOpt = Annotated[float | None, typer.Option("--A", help="Override the nonlocal amplitude A (> 0).")]
BCOpt = Annotated[
    BC | None, typer.Option("--bc", help="Wall condition (default: dirichlet base for incline, neumann walls otherwise).")
]
SurfOpt = Annotated[BC | None, typer.Option("--surface", help="Incline only: free-surface condition (default neumann).")]
MethodOpt = Annotated[Method, typer.Option("--method", help="auto picks the fastest route meeting --rtol.")]
RtolOpt = Annotated[float | None, typer.Option(
    "--rtol", help="Relative tolerance on the excess mu_wall - mu_s [default: 1e-12; 1e-10 for eigen and at "
    "size/A < 1 or > 1e5].")]
QuietOpt = Annotated[bool, typer.Option("--quiet", "-q", help="No progress bar.")]
CsvOpt = Annotated[str | None, typer.Option("--csv", help="Write a CSV file (atomically); '-' for stdout.")]
PlotOpt = Annotated[str | None, typer.Option(
    "--plot", help="Write a picture (.png/.pdf/.svg; needs matplotlib: pip install 'flowthreshold[plot]').")]


def _material(name: str, mu_s: float | None, A: float | None):
    from .materials import get_material

    return get_material(name).with_overrides(mu_s=mu_s, A=A)


def _val(x):
    return None if x is None else x.value


def _warn(warnings) -> None:
    for w in warnings:
        print(f"warning: {w}", file=sys.stderr)


def _parse_sizes(text: str):
    out = []
    for part in text.split(","):
        part = part.strip()
        try:
            out.append(float(part))
        except ValueError:
            raise typer.BadParameter(f"size {part!r} is not a number; allowed: comma-separated numbers > 0") from None
    return out


def _sizes(sizes: str | None, min_size: float, max_size: float, points: int, log: bool):
    from .loci import size_grid

    if sizes is not None:
        return _parse_sizes(sizes)
    return size_grid(min_size, max_size, points, log)


class _Progress:
    """A rich progress bar on a terminal (stderr), nothing when piped or quiet."""

    def __init__(self, label: str, quiet: bool):
        self.bar = None
        self.label = label
        self.enabled = not quiet and sys.stderr.isatty()
        self.min_total = 20

    def __enter__(self):
        return self

    def __call__(self, done: int, total: int) -> None:
        if not self.enabled or total < self.min_total:
            return
        if self.bar is None:
            from rich.console import Console
            from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeRemainingColumn

            self.bar = Progress(
                "[progress.description]{task.description}", BarColumn(), MofNCompleteColumn(),
                TimeRemainingColumn(), console=Console(stderr=True), transient=True,
            )
            self.bar.start()
            self.task = self.bar.add_task(self.label, total=total)
        self.bar.update(self.task, completed=done)

    def __exit__(self, *exc):
        if self.bar is not None:
            self.bar.stop()


def _console():
    """rich Console on stdout; wide enough for the tables when piped."""
    from rich.console import Console

    return Console() if sys.stdout.isatty() else Console(width=160)


def _prepare(material, mu_s, A, size_args, csv, plot):
    """Material, size grid, and the output paths checked before any work."""
    mat = _material(material, mu_s, A)
    grid = _sizes(*size_args)
    _check_outputs(csv, plot)
    return mat, grid


def _check_outputs(csv: str | None, plot: str | None = None) -> None:
    """Fail on an unwritable CSV or picture path before any work."""
    if csv is not None:
        from .export import check_writable

        check_writable(csv)
    if plot is not None:
        from .plots import check_plot_path

        check_plot_path(plot)


def _wrote(path: str, quiet: bool) -> None:
    if not quiet:
        print(f"wrote {path}", file=sys.stderr)


def _fmt(x: float, err: float) -> str:
    return f"{x:.15g} ± {err:.1e}"


@app.command()
def threshold(
    configuration: Annotated[Config, typer.Argument(help="Flow configuration.")],
    size: Annotated[float, typer.Option("--size", "-s", help="System size over d: H, l, R or W.")],
    bc: BCOpt = None,
    surface: SurfOpt = None,
    material: MaterialOpt = "disks",
    mu_s: MuSOpt = None,
    A: AOpt = None,
    method: MethodOpt = Method.auto,
    rtol: RtolOpt = None,
    outer_radius: Annotated[float | None, typer.Option(
        "--outer-radius", help="Annular only: outer wall radius R_o/d (finite DEM cell; generic solver).")] = None,
    depth: Annotated[float | None, typer.Option(
        "--depth", help="Shear-gravity only: layer depth/d to a bottom wall (finite DEM cell; generic solver).")] = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
) -> None:
    """Flow threshold mu_wall (tan(theta_stop) for the incline) at one size."""
    from .api import threshold as _threshold

    if outer_radius is not None and configuration is not Config.annular:
        raise typer.BadParameter("--outer-radius applies to annular only", param_hint="--outer-radius")
    if depth is not None and configuration is not Config.shear_gravity:
        raise typer.BadParameter("--depth applies to shear-gravity only", param_hint="--depth")
    mat = _material(material, mu_s, A)
    outer = outer_radius if outer_radius is not None else depth
    r = _threshold(configuration.value, size, mat, _val(bc), method.value, _val(surface), rtol, outer=outer)
    _warn(r.warnings)
    if as_json:
        print(json.dumps(r.to_dict()))
        return
    from .api import get_configuration

    cfg = get_configuration(r.configuration)
    head = f"{r.configuration}  {cfg.size_symbol}/d = {r.size:g}  bc = {r.bc}"
    if r.surface:
        head += f"  surface = {r.surface}"
    if r.outer is not None:
        head += f"  {'R_o' if r.configuration == 'annular' else 'depth'}/d = {r.outer:g}"
    print(f"{head}  ({mat.name}, {mat.law} law: mu_s = {mat.mu_s:g}, A = {mat.A:g})")
    print(f"  {cfg.wall_symbol} threshold = {_fmt(r.threshold, r.error_estimate)}")
    print(f"  excess over mu_s   = {_fmt(r.excess, r.error_estimate)}")
    if r.theta_deg is not None:
        print(f"  theta_stop         = {r.theta_deg:.12g} deg ± {r.theta_deg_error:.1e}")
    res = f" (n = {r.resolution})" if r.method in ("spectral", "eigen") else (
        f" ({r.resolution} digits)" if r.method == "mpmath" else "")
    print(f"  method             = {r.method}{res}")


@app.command("critical-size")
def critical_size(
    configuration: Annotated[Config, typer.Argument(help="Flow configuration.")],
    mu_wall: Annotated[float | None, typer.Option("--mu-wall", help="mu_wall (tan(theta) for the incline).")] = None,
    angle: Annotated[float | None, typer.Option("--angle", help="Incline only: angle in degrees.")] = None,
    bc: BCOpt = None,
    surface: SurfOpt = None,
    material: MaterialOpt = "disks",
    mu_s: MuSOpt = None,
    A: AOpt = None,
    method: MethodOpt = Method.auto,
    rtol: RtolOpt = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
) -> None:
    """The inverse question: the size below which mu_wall cannot make it flow."""
    from .api import critical_size as _critical
    from .api import get_configuration

    mat = _material(material, mu_s, A)
    r = _critical(configuration.value, mu_wall, mat, _val(bc), method.value, _val(surface), angle, rtol)
    _warn(r.warnings)
    if as_json:
        print(json.dumps(r.to_dict()))
        return
    cfg = get_configuration(r.configuration)
    print(f"{r.configuration}  {cfg.wall_symbol} = {r.mu_wall:.12g}  bc = {r.bc}  "
          f"({mat.name}: mu_s = {mat.mu_s:g}, A = {mat.A:g})")
    print(f"  critical {cfg.size_label} = {_fmt(r.size, r.error_estimate)}   (method {r.method})")


def _print_locus(L) -> None:
    from rich.table import Table

    from .api import get_configuration

    cfg = get_configuration(L.configuration)
    m = L.material
    t = Table(title=f"{L.configuration} (bc {L.bc}; {m.name}: mu_s={m.mu_s:g}, A={m.A:g})")
    t.add_column(f"{cfg.size_symbol}/d", justify="right")
    t.add_column(cfg.wall_symbol, justify="right")
    if L.configuration == "incline":
        t.add_column("theta_deg", justify="right")
    t.add_column("excess", justify="right")
    t.add_column("error", justify="right")
    for r in L.results:
        row = [f"{r.size:.6g}", f"{r.threshold:.12f}"]
        if r.theta_deg is not None:
            row.append(f"{r.theta_deg:.9f}")
        row += [f"{r.excess:.10e}", f"{r.error_estimate:.1e}"]
        t.add_row(*row)
    _console().print(t)


def _warn_locus(results) -> None:
    flagged = [r for r in results if r.warnings]
    if flagged:
        r = flagged[0]
        print(f"warning: {len(flagged)} point(s) above mu_wall = {r.material.mu_valid_max:g}, the validated range of the "
              f"{r.material.name} local law (first at size {r.size:g}); computed anyway, "
              "flagged in the CSV 'warning' column",
              file=sys.stderr)


@app.command()
def locus(
    configuration: Annotated[Config, typer.Argument(help="Flow configuration.")],
    sizes: Annotated[str | None, typer.Option("--sizes", help="Comma-separated sizes, e.g. 10,20,30.")] = None,
    min_size: Annotated[float, typer.Option("--min", help="Smallest size.")] = 1.0,
    max_size: Annotated[float, typer.Option("--max", help="Largest size.")] = 200.0,
    points: Annotated[int, typer.Option("--points", help="Number of sizes.")] = 200,
    log: Annotated[bool, typer.Option("--log", help="Geometric spacing.")] = False,
    bc: BCOpt = None,
    surface: SurfOpt = None,
    material: MaterialOpt = "disks",
    mu_s: MuSOpt = None,
    A: AOpt = None,
    method: MethodOpt = Method.auto,
    rtol: RtolOpt = None,
    csv: CsvOpt = None,
    plot: PlotOpt = None,
    quiet: QuietOpt = False,
) -> None:
    """Threshold against size (a phase-diagram boundary); table, CSV or picture."""
    from .loci import locus as _locus

    mat, grid = _prepare(material, mu_s, A, (sizes, min_size, max_size, points, log), csv, plot)
    with _Progress(f"{configuration.value} locus", quiet) as prog:
        L = _locus(configuration.value, grid, mat, _val(bc), method.value, _val(surface), rtol, progress=prog)
    _warn_locus(L.results)
    if plot is not None:
        from .plots import plot_locus

        plot_locus(L, plot)
        _wrote(plot, quiet)
    if csv is not None:
        L.to_csv(csv)
        if csv != "-" and not quiet:
            print(f"wrote {len(L.results)} rows to {csv}", file=sys.stderr)
    elif plot is None:
        _print_locus(L)


@app.command()
def compare(
    sizes: Annotated[str | None, typer.Option("--sizes", help="Comma-separated sizes.")] = None,
    min_size: Annotated[float, typer.Option("--min", help="Smallest size.")] = 1.0,
    max_size: Annotated[float, typer.Option("--max", help="Largest size.")] = 200.0,
    points: Annotated[int, typer.Option("--points", help="Number of sizes.")] = 200,
    log: Annotated[bool, typer.Option("--log", help="Geometric spacing.")] = False,
    material: MaterialOpt = "disks",
    mu_s: MuSOpt = None,
    A: AOpt = None,
    rtol: RtolOpt = None,
    csv: CsvOpt = None,
    plot: PlotOpt = None,
    quiet: QuietOpt = False,
) -> None:
    """All four loci on one size grid, default wall conditions (thesis Fig. 3.6)."""
    from .export import write_csv
    from .loci import CSV_COLUMNS
    from .loci import compare as _compare

    mat, grid = _prepare(material, mu_s, A, (sizes, min_size, max_size, points, log), csv, plot)
    with _Progress("compare", quiet) as prog:
        loci = _compare(grid, mat, rtol, progress=prog)
    _warn_locus([r for L in loci.values() for r in L.results])
    if plot is not None:
        from .plots import plot_compare

        plot_compare(loci, plot)
        _wrote(plot, quiet)
    if csv is not None:
        write_csv(csv, CSV_COLUMNS, [row for L in loci.values() for row in L.rows()])
        if csv != "-" and not quiet:
            print(f"wrote {sum(len(L.results) for L in loci.values())} rows to {csv}", file=sys.stderr)
        return
    if plot is not None:
        return
    from rich.table import Table

    names = list(loci)
    t = Table(title=f"flow thresholds, default walls ({mat.name}: mu_s={mat.mu_s:g}, A={mat.A:g})")
    t.add_column("size/d", justify="right")
    for n in names:
        t.add_column(f"{n} ({loci[n].bc})", justify="right")
    for i, s in enumerate(loci[names[0]].sizes):
        t.add_row(f"{s:.6g}", *[f"{loci[n].thresholds[i]:.10f}" for n in names])
    _console().print(t)


class Geometry(str, Enum):
    cartesian = "cartesian"
    cylindrical = "cylindrical"
    spherical = "spherical"


def _floats(text: str, what: str) -> list[float]:
    out = []
    for part in text.split(","):
        try:
            out.append(float(part))
        except ValueError:
            raise typer.BadParameter(f"{part.strip()!r} is not a number; allowed: comma-separated numbers",
                                     param_hint=what) from None
    return out


@app.command()
def eigen(
    field: Annotated[str | None, typer.Option("--field", help="mu(x) expression, e.g. 'mu_w/(1 + x/23.5)'.")] = None,
    field_csv: Annotated[str | None, typer.Option("--field-csv", help="CSV profile with columns x, mu.")] = None,
    domain: Annotated[str | None, typer.Option(
        "--domain", help="a:b in grain diameters; b may be inf (default for a CSV: its x range).")] = None,
    geometry: Annotated[Geometry, typer.Option("--geometry", help="Laplacian: g'' (+ m g'/x).")] = Geometry.cartesian,
    bc_left: Annotated[str, typer.Option("--bc-left", help="neumann, dirichlet or robin:k (g' = k g).")] = "neumann",
    bc_right: Annotated[str | None, typer.Option(
        "--bc-right", help="neumann, dirichlet, robin:k, or decay (infinite end; the default there).")] = None,
    param: Annotated[list[str] | None, typer.Option("--param", help="Parameter value name=value (repeatable).")] = None,
    threshold_in: Annotated[str | None, typer.Option(
        "--threshold-in", help="Find the value of this parameter where the growth rate is 0.")] = None,
    bracket: Annotated[str | None, typer.Option(
        "--bracket", help="lo:hi for --threshold-in when mu is not affine in it (root finding).")] = None,
    breakpoints: Annotated[str | None, typer.Option(
        "--breakpoints", help="Extra kinks of the field, comma-separated (abs/min/max kinks are found).")] = None,
    singular_point: Annotated[float | None, typer.Option(
        "--singular-point", help="Singularity x0 < a of the field just outside the domain (log map).")] = None,
    material: MaterialOpt = "disks",
    mu_s: MuSOpt = None,
    A: AOpt = None,
    rtol: Annotated[float, typer.Option("--rtol", help="Relative tolerance.")] = 1e-10,
    eigs: Annotated[int, typer.Option("--eigs", min=1, max=50, help="How many leading eigenvalues to report.")] = 1,
    csv: Annotated[str | None, typer.Option("--csv", help="Write the eigenfunction (x, g) as CSV; '-' stdout.")] = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
) -> None:
    """Generic linear stability of any mu-field: growth rate, eigenfunction, threshold."""
    from .export import check_writable, write_csv
    from .stability.study import eigen_study, parse_bc, parse_params, parse_range

    mat = _material(material, mu_s, A)
    if csv is not None:
        check_writable(csv)
    r = eigen_study(
        field=field, field_csv=field_csv, domain=None if domain is None else parse_range(domain),
        geometry=geometry.value, bc_left=parse_bc(bc_left), bc_right=None if bc_right is None else parse_bc(bc_right),
        params=parse_params(param or []), threshold_in=threshold_in,
        bracket=None if bracket is None else parse_range(bracket, "bracket"),
        breakpoints=() if breakpoints is None else _floats(breakpoints, "--breakpoints"),
        singular_point=singular_point, material=mat, rtol=rtol, n_eigs=eigs,
    )
    if csv is not None:
        write_csv(csv, ("x", "g"), zip(r.x.tolist(), r.eigenfunction.tolist(), strict=True))
        if csv == "-":  # stdout carries the CSV alone
            return
    if as_json:
        print(json.dumps(r.to_dict()))
        return
    if threshold_in is not None:
        print(f"threshold {r.parameter} = {_fmt(r.value, r.error_estimate)}")
        print(f"  method = {r.method}, n = {r.resolution}, domain used {r.domain_used[0]:g}:{r.domain_used[1]:.6g}")
    else:
        print(f"growth rate lambda = {r.growth_rate:.15g} ± {r.error_estimate:.1e}   "
              f"({'flows' if r.growth_rate > 0 else 'no flow'})")
        if eigs > 1:
            print("  eigenvalues = " + ", ".join(f"{v:.12g}" for v in r.eigenvalues))
        print(f"  n = {r.resolution}, domain used {r.domain_used[0]:g}:{r.domain_used[1]:.6g}")
    print(f"  {r.message}")


def _grid(text: str, what: str):
    """a:b:n -> n evenly spaced values; or a comma-separated list."""
    import numpy as np

    if ":" in text:
        parts = text.split(":")
        if len(parts) != 3:
            raise typer.BadParameter(f"{text!r} is not of the form a:b:n or a list", param_hint=what)
        a, b = _floats(parts[0], what)[0], _floats(parts[1], what)[0]
        try:
            n = int(parts[2])
        except ValueError:
            raise typer.BadParameter(f"point count {parts[2]!r} is not an integer", param_hint=what) from None
        if not (2 <= n <= 2000 and a < b):
            raise typer.BadParameter(f"{text!r} is out of range; allowed: a < b and 2 <= n <= 2000", param_hint=what)
        return np.linspace(a, b, n)
    return np.array(_floats(text, what))


@app.command()
def phase(
    configuration: Annotated[Config, typer.Argument(help="Flow configuration.")],
    mu_wall: Annotated[str, typer.Option(
        "--mu-wall", help="mu_wall (tan(theta) on the incline) values: a:b:n or a list.")] = "0.28:0.5:45",
    size: Annotated[str, typer.Option("--size", help="Sizes: a:b:n or a list.")] = "5:200:40",
    bc: BCOpt = None,
    surface: SurfOpt = None,
    material: MaterialOpt = "disks",
    mu_s: MuSOpt = None,
    A: AOpt = None,
    rtol: Annotated[float, typer.Option("--rtol", help="Tolerance on the growth rate.")] = 1e-8,
    csv: CsvOpt = None,
    plot: PlotOpt = None,
    quiet: QuietOpt = False,
) -> None:
    """Phase diagram as a growth-rate grid: flow / no flow at each (size, mu_wall)."""
    from .loci import phase as _phase

    mat = _material(material, mu_s, A)
    mws, sizes = _grid(mu_wall, "--mu-wall"), _grid(size, "--size")
    _check_outputs(csv, plot)
    with _Progress(f"{configuration.value} phase grid", quiet) as prog:
        P = _phase(configuration.value, mws, sizes, mat, _val(bc), _val(surface), rtol, progress=prog)
    if plot is not None:
        from .plots import plot_phase

        plot_phase(P, plot)
        _wrote(plot, quiet)
    if csv is not None:
        P.to_csv(csv)
        if csv != "-" and not quiet:
            print(f"wrote {P.growth_rate.size} rows to {csv}", file=sys.stderr)
        return
    if plot is not None:
        return
    from rich.table import Table

    t = Table(title=f"{P.configuration} (bc {P.bc}): flows where lambda > 0 ('#'), no flow '.'")
    t.add_column("size/d", justify="right")
    t.add_column("threshold", justify="right")
    t.add_column(f"mu_wall {mws[0]:g} .. {mws[-1]:g}")
    for i, s in enumerate(P.sizes):
        t.add_row(f"{s:.6g}", f"{P.thresholds[i]:.6f}", "".join("#" if f else "." for f in P.flows[i]))
    _console().print(t)


@app.command()
def bench(
    configuration: Annotated[list[Config] | None, typer.Argument(help="Configurations (default: all four).")] = None,
    sizes: Annotated[str, typer.Option("--sizes", help="Sizes with shipped references.")] = "1,20,200,2000,1e5",
    timeout: Annotated[float, typer.Option("--timeout", min=0.1, help="Seconds allowed per call.")] = 30.0,
    no_loci: Annotated[bool, typer.Option("--no-loci", help="Skip the 200-point locus timings.")] = False,
    csv: CsvOpt = None,
    plot: PlotOpt = None,
    quiet: QuietOpt = False,
) -> None:
    """Work-precision report: relative error against wall time per threshold, every method."""
    from .bench import run_bench

    _check_outputs(csv, plot)
    names = [c.value for c in configuration] if configuration else None
    with _Progress("bench", quiet) as prog:
        prog.min_total = 1
        B = run_bench(names, _parse_sizes(sizes), timeout, loci=not no_loci, progress=prog)
    if csv is not None:
        B.to_csv(csv)
        _wrote(csv, quiet or csv == "-")
    if plot is not None:
        from .bench import plot as _plot

        _plot(B, plot)
        _wrote(plot, quiet)
    if csv == "-":
        return
    from rich.table import Table

    t = Table(title="error against run time (relative error of mu_wall - mu_s; median warm wall time per threshold)")
    for col in ("configuration", "size", "method", "rel. error", "time", "status"):
        t.add_column(col, justify="right" if col in ("size", "rel. error", "time") else "left", no_wrap=True)
    for r in B.rows:
        t.add_row(r.configuration, f"{r.size:g}", r.method, "" if r.relative_error is None else f"{r.relative_error:.1e}",
                  "" if r.seconds is None else _ms(r.seconds), r.status)
    con = _console()
    con.print(t)
    from .bench import summary

    t = Table(title="summary per method over the sizes (worst relative error, median time, failures)")
    for col in ("configuration", "method", "worst error", "median time", "failed"):
        t.add_column(col, no_wrap=True)
    for (name, m), v in summary(B).items():
        t.add_row(name, m, f"{v['max_error']:.1e}", "" if v["median_seconds"] != v["median_seconds"] else
                  _ms(v["median_seconds"]), str(v["failures"]) if v["failures"] else "")
    con.print(t)
    if B.loci:
        t = Table(title="200-point locus, sizes geomspace(5, 500), --method auto (warm, in-process)")
        for col in ("configuration", "locus time", "per point", "worst est. rel. error", "routes",
                    "baseline x200 (est.)", "speed-up", "<= 50 ms"):
            t.add_column(col, no_wrap=True)
        for L in B.loci:
            t.add_row(L.configuration, _ms(L.seconds), _ms(L.seconds / L.points), f"{L.worst_relative_error:.1e}",
                      L.methods, "" if L.baseline_seconds is None else f"{L.baseline_seconds:.3g} s",
                      "baseline never right" if L.speedup is None else f"{L.speedup:,.0f}x",
                      "yes" if L.seconds <= 0.05 else
                      f"no ({L.seconds / 0.05:.1f}x over)")
        con.print(t)
        short = [f"{L.configuration} {1000 / L.speedup:.1f}x" for L in B.loci if L.speedup and L.speedup < 1000]
        if short:
            con.print("short of 1000x the baseline: " + ", ".join(short) + ". Where the baseline is right (small "
                      "sizes) mpmath's series converge fast, while each point here costs dense LAPACK solves and "
                      "Python-level result objects (~8 us); beyond, the baseline fails or finds a wrong root.")
    con.print(f"machine: {B.machine}")


def _ms(sec: float) -> str:
    return f"{sec * 1e3:.3g} ms" if sec >= 1e-3 else f"{sec * 1e6:.3g} us"


@app.command()
def materials() -> None:
    """List the material presets."""
    from rich.table import Table

    from .materials import MATERIALS

    t = Table(title="material presets (override with --mu-s, --A)")
    for col in ("name", "law", "mu_s", "A", "b", "mu_2", "I0", "validated mu <"):
        t.add_column(col, no_wrap=True)
    for m in MATERIALS.values():
        t.add_row(*[("" if v is None else f"{v:g}" if isinstance(v, float) else str(v)) for v in
                    (m.name, m.law, m.mu_s, m.A, m.b, m.mu_2, m.I0, m.mu_valid_max)])
    _console().print(t)


def main(argv: list[str] | None = None) -> int:
    """Entry point: one-line errors on stderr, exit 2 for bad input, no traceback."""
    try:  # typer >= 0.23 vendors click
        from typer._click import exceptions as cx
    except ImportError:  # pragma: no cover - older typer on click
        from click import exceptions as cx

    from .errors import FlowThresholdError

    cmd = typer.main.get_command(app)
    try:
        cmd.main(args=argv, prog_name="flowthreshold", standalone_mode=False)
    except typer.Exit as e:
        return e.exit_code
    except typer.Abort:
        print("error: aborted", file=sys.stderr)
        return 1
    except cx.ClickException as e:
        if type(e).__name__ == "NoArgsIsHelpError":
            print(e.format_message() if not getattr(e, "ctx", None) else e.ctx.get_help(), file=sys.stderr)
            return 2
        msg = " ".join(e.format_message().replace("Value error, ", "").split())
        print(f"error: {msg}", file=sys.stderr)
        return 2
    except FlowThresholdError as e:
        print(f"error: {e}", file=sys.stderr)
        return e.exit_code
    except (ArithmeticError, ValueError) as e:  # last resort: a numerical failure no check foresaw
        msg = " ".join(str(e).split()) or type(e).__name__
        print(f"error: the computation failed ({type(e).__name__}: {msg}); no result was written", file=sys.stderr)
        return 1
    except BrokenPipeError:
        return 0
    return 0


def run() -> None:  # console-script entry point
    sys.exit(main())


if __name__ == "__main__":
    run()
