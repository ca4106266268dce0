"""Command line: parsing and printing only.  Every number comes from the
library and every layout from its records (to_dict, rows) and from report.py.

Exit codes: 0 success; 1 a computation could not meet its tolerance, there is
no threshold, an output could not be written, or an internal error; 2 bad
input (one line naming the value and the allowed range); 130 interrupted.
"""

from __future__ import annotations

import os
import sys
from enum import Enum
from typing import Annotated, Any

# One BLAS thread unless the user set otherwise, before numpy loads: every problem here
# is a small dense or banded one, and with two threads on a 2-core machine dense
# solves of n >= 64 were measured 2-40x slower at random (README, "Speed").
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import typer  # noqa: E402

from . import __version__  # noqa: E402
from .configurations import METHODS, REGISTRY  # noqa: E402

app = typer.Typer(
    name="flowthreshold",
    help="Flow thresholds of dense granular flows under the nonlocal granular fluidity (NGF) model.",
    add_completion=False,
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,  # plain click help: typer's rich help costs ~0.3 s of imports per --help
    context_settings={"help_option_names": ["-h", "--help"]},
)

ConfigName = Enum("ConfigName", {n: n for n in REGISTRY}, type=str)  # type: ignore[misc]
Method = Enum("Method", {m: m for m in METHODS}, type=str)  # type: ignore[misc]


class Wall(str, Enum):
    neumann = "neumann"
    dirichlet = "dirichlet"


class Geometry(str, Enum):
    cartesian = "cartesian"
    cylindrical = "cylindrical"
    spherical = "spherical"


def _methods_help() -> str:
    per = "; ".join(f"{c.name}: {', '.join(c.methods())}" for c in REGISTRY.values())
    return f"auto tries the routes in order. Routes per configuration: {per}."


_OUTER = ("The finite DEM cells: --outer-radius (annular) or --depth (shear-gravity) put a far wall there with the "
          "same condition --bc as the near wall; solved by the generic solver.")
_DEBUG = {"on": bool(os.environ.get("FLOWTHRESHOLD_DEBUG"))}

MaterialOpt = Annotated[str, typer.Option("--material", "-m", help="Material preset (see `materials`).")]
MuSOpt = Annotated[float | None, typer.Option("--mu-s", help="Override mu_s of the preset (1e-4..10).")]
AOpt = Annotated[float | None, typer.Option("--A", help="Override the nonlocal amplitude A (1e-6..1e3).")]
BOpt = Annotated[float | None, typer.Option("--b", help="Override the rate coefficient b of the linear law (> 0).")]
BCOpt = Annotated[Wall | None, typer.Option(
    "--bc", help="Wall condition on g: neumann (g'=0) or dirichlet (g=0) [default: dirichlet base on the incline, "
    "neumann walls otherwise].")]
SurfOpt = Annotated[Wall | None, typer.Option("--surface", help="Incline only: free-surface condition [neumann].")]
MethodOpt = Annotated[Method, typer.Option("--method", help=_methods_help())]  # type: ignore[valid-type]
RtolOpt = Annotated[float | None, typer.Option(
    "--rtol", help="Relative tolerance on the excess mu_wall - mu_s, 1e-15..1e-2 [1e-12; 1e-10 when the generic "
    "solver does the work].")]
OuterROpt = Annotated[float | None, typer.Option("--outer-radius", help="Annular: outer wall R_o/d > R/d. " + _OUTER)]
DepthOpt = Annotated[float | None, typer.Option("--depth", help="Shear-gravity: bottom wall at this depth/d. " + _OUTER)]
QuietOpt = Annotated[bool, typer.Option("--quiet", "-q", help="No progress bar, no 'wrote' notes.")]
CsvOpt = Annotated[str | None, typer.Option("--csv", help="Write a CSV file (atomically); '-' for stdout.")]
JsonOpt = Annotated[bool, typer.Option("--json", help="Print one JSON object (fixed keys; see the README).")]
PlotOpt = Annotated[str | None, typer.Option(
    "--plot", help="Write a picture (.png/.pdf/.svg; needs matplotlib: pip install 'flowthreshold[plot]').")]


def _version(value: bool) -> None:
    if value:
        print(f"flowthreshold {__version__}")
        raise typer.Exit(0)


@app.callback()
def _root(
    version: Annotated[bool, typer.Option("--version", callback=_version, is_eager=True,
                                          help="Print the version and exit.")] = False,
    debug: Annotated[bool, typer.Option("--debug", help="Show the traceback of an internal error "
                                                        "(or set FLOWTHRESHOLD_DEBUG=1).")] = False,
) -> None:
    """Flow thresholds of dense granular flows under the nonlocal granular fluidity (NGF) model."""
    if debug:
        _DEBUG["on"] = True


def _material(name: str, mu_s: float | None, A: float | None, b: float | None = None):
    from .materials import get_material

    return get_material(name).with_overrides(mu_s=mu_s, A=A, b=b)


def _v(x):
    return None if x is None else x.value


def _warn(warnings) -> None:
    for w in warnings:
        print(f"warning: {w}", file=sys.stderr)


def _floats(text: str, what: str) -> list[float]:
    from .checks import number

    out = []
    for part in text.split(","):
        if not part.strip():
            continue
        out.append(number(what, part.strip()))
    if not out:
        raise typer.BadParameter(f"{text!r} holds no number", param_hint=what)
    return out


def _grid(text: str, what: str):
    """a:b:n -> n evenly spaced values (a:b:n:log geometric); or a comma-separated list."""
    import numpy as np

    from .checks import number, points

    if ":" in text:
        parts = text.split(":")
        if len(parts) not in (3, 4) or (len(parts) == 4 and parts[3] != "log"):
            raise typer.BadParameter(f"{text!r} is not of the form a:b:n (or a:b:n:log) or a list", param_hint=what)
        a, b = number(f"{what} start", parts[0]), number(f"{what} end", parts[1])
        n = points(f"{what} points", parts[2], 2, 2000)
        if not a < b:
            raise typer.BadParameter(f"{text!r} is empty; allowed: a < b", param_hint=what)
        return np.geomspace(a, b, n) if len(parts) == 4 else np.linspace(a, b, n)
    return np.array(_floats(text, what))


class _Progress:
    """A rich progress bar on a terminal (stderr); nothing when piped or quiet."""

    def __init__(self, label: str, quiet: bool, min_total: int = 20):
        self.bar: Any = None
        self.label = label
        self.enabled = not quiet and sys.stderr.isatty()
        self.min_total = min_total

    def __enter__(self):
        return self

    def __call__(self, done: int, total: int) -> None:
        if not self.enabled or total < self.min_total:
            return
        if self.bar is None:
            from rich.console import Console
            from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeRemainingColumn

            self.bar = Progress("[progress.description]{task.description}", BarColumn(), MofNCompleteColumn(),
                                TimeRemainingColumn(), console=Console(stderr=True), transient=True)
            self.bar.start()
            self.task = self.bar.add_task(self.label, total=total)
        self.bar.update(self.task, completed=done)

    def __exit__(self, *exc):
        if self.bar is not None:
            self.bar.stop()


def _print_table(table) -> None:
    """A report table on stdout: rich on a terminal, aligned plain text when piped."""
    if sys.stdout.isatty():
        from rich.console import Console

        Console().print(table.rich())
    else:
        sys.stdout.write(table.plain())


def _print_json(obj) -> None:
    from .export import json_text

    sys.stdout.write(json_text(obj))


def _wrote(path: str | None, quiet: bool, what: str = "") -> None:
    if path and path != "-" and not quiet:
        print(f"wrote {what}{path}", file=sys.stderr)


def _outputs(csv: str | None, plot: str | None):
    from .export import Output
    from .plots import output

    return Output(csv, "csv"), (output(plot) if plot is not None else Output(None))


def _exit_on_failures(statuses: list[str], total: int) -> None:
    """The one-line summary of the points that could not be computed, and exit 1."""
    if statuses:
        from .report import failure_summary

        print(f"error: {failure_summary(len(statuses), total, statuses[0])}", file=sys.stderr)
        raise typer.Exit(1)


def _locus_failures(loci) -> None:
    _exit_on_failures([p.status for L in loci for p in L.failed], sum(len(L.points) for L in loci))


def _warn_points(loci) -> None:
    flagged = [r for L in loci for r in L.results if r.warnings]
    if flagged:
        r = flagged[0]
        print(f"warning: {len(flagged)} point(s) carry a remark (first at {r.configuration.size_symbol}/d = "
              f"{r.size:g}: {r.warnings[0]}); see the CSV 'warning' column", file=sys.stderr)


@app.command()
def threshold(
    configuration: Annotated[ConfigName, typer.Argument(help="Flow configuration.")],  # type: ignore[valid-type]
    size: Annotated[float, typer.Option("--size", "-s", help="System size over d: H, l, R, W (size/A 1e-4..1e15).")],
    bc: BCOpt = None, surface: SurfOpt = None, material: MaterialOpt = "disks", mu_s: MuSOpt = None, A: AOpt = None,
    method: MethodOpt = Method.auto,  # type: ignore[attr-defined]
    rtol: RtolOpt = None, outer_radius: OuterROpt = None, depth: DepthOpt = None, as_json: JsonOpt = False,
) -> None:
    """Flow threshold mu_wall (tan(theta_stop) on the incline) at one size."""
    from .report import threshold_lines
    from .thresholds import threshold as _threshold

    r = _threshold(configuration.value, size, _material(material, mu_s, A), bc=_v(bc), surface=_v(surface),
                   outer_radius=outer_radius, depth=depth, method=method.value, rtol=rtol)
    _warn(r.warnings)
    if as_json:
        _print_json(r.to_dict())
    else:
        print("\n".join(threshold_lines(r)))


@app.command("critical-size")
def critical_size(
    configuration: Annotated[ConfigName, typer.Argument(help="Flow configuration.")],  # type: ignore[valid-type]
    mu_wall: Annotated[float | None, typer.Option("--mu-wall", help="mu_wall (tan(theta) on the incline).")] = None,
    angle: Annotated[float | None, typer.Option("--angle", help="Incline only: the angle in degrees (0..90).")] = None,
    bc: BCOpt = None, surface: SurfOpt = None, material: MaterialOpt = "disks", mu_s: MuSOpt = None, A: AOpt = None,
    method: MethodOpt = Method.auto,  # type: ignore[attr-defined]
    rtol: RtolOpt = None, outer_radius: OuterROpt = None, depth: DepthOpt = None, as_json: JsonOpt = False,
) -> None:
    """The inverse question: the size below which mu_wall cannot make it flow."""
    from .report import critical_lines
    from .thresholds import critical_size as _critical

    r = _critical(configuration.value, mu_wall, _material(material, mu_s, A), angle_deg=angle, bc=_v(bc),
                  surface=_v(surface), outer_radius=outer_radius, depth=depth, method=method.value, rtol=rtol)
    _warn(r.warnings)
    if as_json:
        _print_json(r.to_dict())
    else:
        print("\n".join(critical_lines(r)))


def _size_grid(sizes: str | None, min_size: float, max_size: float, points: int, log: bool):
    from .loci import size_grid

    return _floats(sizes, "--sizes") if sizes is not None else size_grid(min_size, max_size, points, log)


SizesOpt = Annotated[str | None, typer.Option("--sizes", help="Comma-separated sizes, e.g. 10,20,30.")]
MinOpt = Annotated[float, typer.Option("--min", help="Smallest size.")]
MaxOpt = Annotated[float, typer.Option("--max", help="Largest size.")]
PointsOpt = Annotated[int, typer.Option("--points", help="Number of sizes (2..100000).")]
LogOpt = Annotated[bool, typer.Option("--log", help="Geometric spacing, and a logarithmic size axis in --plot.")]


@app.command()
def locus(
    configuration: Annotated[ConfigName, typer.Argument(help="Flow configuration.")],  # type: ignore[valid-type]
    sizes: SizesOpt = None, min_size: MinOpt = 1.0, max_size: MaxOpt = 200.0, points: PointsOpt = 200,
    log: LogOpt = False, bc: BCOpt = None, surface: SurfOpt = None, material: MaterialOpt = "disks",
    mu_s: MuSOpt = None, A: AOpt = None, method: MethodOpt = Method.auto,  # type: ignore[attr-defined]
    rtol: RtolOpt = None, outer_radius: OuterROpt = None, depth: DepthOpt = None, csv: CsvOpt = None,
    as_json: JsonOpt = False, plot: PlotOpt = None, quiet: QuietOpt = False,
    at_v: Annotated[float | None, typer.Option(
        "--at-v", help="Also mu_wall of the steady flow at this imposed speed v at each size (1e-12..1e3): the "
        "plateau a DEM run at that wall speed reads.")] = None,
    b: BOpt = None,
) -> None:
    """Threshold against size (a phase-diagram boundary): table, CSV, JSON or picture.

    A size that cannot be computed is a row with its reason in the status
    column; the run then ends with a one-line summary and exit code 1."""
    from .loci import locus as _locus
    from .plots import locus as plot_locus
    from .report import locus_table

    if at_v is not None:
        return _plateau(configuration.value, _size_grid(sizes, min_size, max_size, points, log), at_v,
                        _material(material, mu_s, A, b), _v(bc), _v(surface), outer_radius, depth, log, csv,
                        as_json, plot, quiet)
    if b is not None:
        raise typer.BadParameter("applies only with --at-v (thresholds do not depend on b)", param_hint="--b")
    mat = _material(material, mu_s, A)
    grid = _size_grid(sizes, min_size, max_size, points, log)
    out_csv, out_plot = _outputs(csv, plot)
    with out_csv, out_plot, _Progress(f"{configuration.value} locus", quiet) as prog:
        L = _locus(configuration.value, grid, mat, bc=_v(bc), surface=_v(surface), outer_radius=outer_radius,
                   depth=depth, method=method.value, rtol=rtol, progress=prog)
        if plot is not None and L.results:
            plot_locus(L, plot, log=log, out=out_plot)
        if csv is not None:
            from .export import csv_text

            out_csv.write_text(csv_text(L.COLUMNS, L.rows()))
    _warn_points([L])
    _wrote(plot if L.results else None, quiet)
    _wrote(csv, quiet, f"{len(L.points)} rows to ")
    if as_json:
        _print_json(L.to_dict())
    elif csv is None and plot is None:
        _print_table(locus_table(L))
    _locus_failures([L])


def _plateau(name, grid, v, mat, bc, surface, outer_radius, depth, log, csv, as_json, plot, quiet) -> None:
    from .checks import in_range
    from .loci import plateau
    from .plots import plateau as plot_plateau
    from .report import plateau_table

    v = in_range("--at-v", v, 1e-12, 1e3)
    out_csv, out_plot = _outputs(csv, plot)
    with out_csv, out_plot, _Progress(f"{name} locus at v = {v:g}", quiet, min_total=5) as prog:
        P = plateau(name, grid, v, mat, bc=bc, surface=surface, outer_radius=outer_radius, depth=depth,
                    progress=prog)
        if plot is not None and P.locus.results:
            plot_plateau(P, plot, log=log, out=out_plot)
        if csv is not None:
            from .export import csv_text

            out_csv.write_text(csv_text(P.COLUMNS, P.rows()))
    _wrote(plot if P.locus.results else None, quiet)
    _wrote(csv, quiet, f"{len(P.locus.points)} rows to ")
    if as_json:
        _print_json(P.to_dict())
    elif csv is None and plot is None:
        _print_table(plateau_table(P))
    _exit_on_failures([p.status for p in P.failed], 2 * len(P.locus.points))


@app.command()
def compare(
    sizes: SizesOpt = None, min_size: MinOpt = 1.0, max_size: MaxOpt = 200.0, points: PointsOpt = 200,
    log: LogOpt = False, bc: BCOpt = None, material: MaterialOpt = "disks", mu_s: MuSOpt = None, A: AOpt = None,
    rtol: RtolOpt = None, csv: CsvOpt = None, as_json: JsonOpt = False, plot: PlotOpt = None, quiet: QuietOpt = False,
) -> None:
    """The four loci of the thesis (its figure 3.6) on one size grid (default walls, or --bc at every wall)."""
    from .loci import compare as _compare
    from .plots import compare as plot_compare
    from .report import compare_table

    mat = _material(material, mu_s, A)
    grid = _size_grid(sizes, min_size, max_size, points, log)
    out_csv, out_plot = _outputs(csv, plot)
    with out_csv, out_plot, _Progress("compare", quiet) as prog:
        loci = _compare(grid, mat, bc=_v(bc), rtol=rtol, progress=prog)
        if plot is not None:
            plot_compare(loci, plot, log=log, out=out_plot)
        if csv is not None:
            from .export import csv_text

            first = next(iter(loci.values()))
            out_csv.write_text(csv_text(first.COLUMNS, [row for L in loci.values() for row in L.rows()]))
    _warn_points(loci.values())
    _wrote(plot, quiet)
    _wrote(csv, quiet, f"{sum(len(L.points) for L in loci.values())} rows to ")
    if as_json:
        _print_json({name: L.to_dict() for name, L in loci.items()})
    elif csv is None and plot is None:
        _print_table(compare_table(loci))
    _locus_failures(loci.values())


@app.command()
def phase(
    configuration: Annotated[ConfigName, typer.Argument(help="Flow configuration.")],  # type: ignore[valid-type]
    mu_wall: Annotated[str, typer.Option(
        "--mu-wall", help="mu_wall (tan(theta) on the incline) values: a:b:n or a list.")] = "0.28:0.5:45",
    size: Annotated[str, typer.Option("--size", help="Sizes: a:b:n, a:b:n:log or a list.")] = "5:200:40",
    bc: BCOpt = None, surface: SurfOpt = None, material: MaterialOpt = "disks", mu_s: MuSOpt = None, A: AOpt = None,
    outer_radius: OuterROpt = None, depth: DepthOpt = None,
    rtol: Annotated[float, typer.Option("--rtol", help="Tolerance on the growth rate (relative to the operator).")] = 1e-8,
    csv: CsvOpt = None, as_json: JsonOpt = False, plot: PlotOpt = None, quiet: QuietOpt = False,
) -> None:
    """Phase diagram as a growth-rate grid: flow / no flow at each (size, mu_wall)."""
    from .loci import phase as _phase
    from .plots import phase as plot_phase
    from .report import phase_table

    mat = _material(material, mu_s, A)
    mws, sizes = _grid(mu_wall, "--mu-wall"), _grid(size, "--size")
    out_csv, out_plot = _outputs(csv, plot)
    with out_csv, out_plot, _Progress(f"{configuration.value} phase grid", quiet) as prog:
        P = _phase(configuration.value, mws, sizes, mat, bc=_v(bc), surface=_v(surface), outer_radius=outer_radius,
                   depth=depth, rtol=rtol, progress=prog)
        if plot is not None:
            plot_phase(P, plot, out=out_plot)
        if csv is not None:
            from .export import csv_text

            out_csv.write_text(csv_text(P.COLUMNS, P.rows()))
    _wrote(plot, quiet)
    _wrote(csv, quiet, f"{P.growth_rate.size} rows to ")
    if as_json:
        _print_json(P.to_dict())
    elif csv is None and plot is None:
        _print_table(phase_table(P))
    _exit_on_failures([s for row in P.status for s in row if s != "ok"], P.growth_rate.size)


@app.command()
def eigen(
    field: Annotated[str | None, typer.Option("--field", help="mu(x) expression, e.g. 'mu_w/(1 + x/23.5)'.")] = None,
    field_csv: Annotated[str | None, typer.Option("--field-csv", help="CSV profile with columns x, mu.")] = None,
    domain: Annotated[str | None, typer.Option(
        "--domain", help="a:b in grain diameters; b may be inf (default for a CSV: its x range).")] = None,
    geometry: Annotated[Geometry, typer.Option("--geometry", help="Laplacian g'' + (m/x) g', m = 0, 1, 2.")] =
    Geometry.cartesian,
    bc_left: Annotated[str, typer.Option(
        "--bc-left", help="neumann, dirichlet or robin:k. Robin means g' = k g with g' along +x at both ends: at the "
        "left end k < 0 pumps, k > 0 damps.")] = "neumann",
    bc_right: Annotated[str | None, typer.Option(
        "--bc-right", help="neumann, dirichlet, robin:k (g' = k g along +x: k > 0 pumps at the right end), or decay "
        "(an infinite end; its default).")] = None,
    param: Annotated[list[str] | None, typer.Option("--param", help="A parameter value name=value (repeatable).")] = None,
    threshold_in: Annotated[str | None, typer.Option(
        "--threshold-in", help="Find the value of this parameter where the growth rate is 0.")] = None,
    bracket: Annotated[str | None, typer.Option(
        "--bracket", help="lo:hi for --threshold-in: scanned for every sign change (needed unless mu is affine and "
        "increasing in the parameter).")] = None,
    breakpoints: Annotated[str | None, typer.Option(
        "--breakpoints", help="Extra kinks of the field, comma-separated (kinks of abs/min/max/sqrt are found).")] = None,
    singular_point: Annotated[float | None, typer.Option(
        "--singular-point", help="A singularity x0 <= a of the field: the mesh is graded towards it.")] = None,
    material: MaterialOpt = "disks", mu_s: MuSOpt = None, A: AOpt = None,
    rtol: Annotated[float, typer.Option("--rtol", help="Relative tolerance (1e-15..1e-2).")] = 1e-10,
    eigs: Annotated[int, typer.Option("--eigs", help="How many leading eigenvalues to report (1..50).")] = 1,
    csv: Annotated[str | None, typer.Option("--csv", help="Write the eigenfunction (x, g) as CSV; '-' stdout.")] = None,
    as_json: JsonOpt = False,
) -> None:
    """Linear stability of any mu-field: growth rate, eigenfunction, threshold along a parameter."""
    from .export import Output, csv_text
    from .report import eigen_lines
    from .stability.study import eigen_study, parse_params, parse_range

    mat = _material(material, mu_s, A)
    with Output(csv, "csv") as out:
        st = eigen_study(
            field=field, field_csv=field_csv, domain=None if domain is None else parse_range(domain),
            geometry=geometry.value, bc_left=bc_left, bc_right=bc_right, params=parse_params(param or []),
            threshold_in=threshold_in, bracket=None if bracket is None else parse_range(bracket, "bracket"),
            breakpoints=() if breakpoints is None else _floats(breakpoints, "--breakpoints"),
            singular_point=singular_point, material=mat, rtol=rtol, n_eigs=eigs)
        if csv is not None:
            out.write_text(csv_text(("x", "g"), zip(st.result.x.tolist(), st.result.eigenfunction.tolist(),
                                                    strict=True)))
    if csv == "-":
        return
    if as_json:
        _print_json(st.to_dict())
    else:
        print("\n".join(eigen_lines(st)))


FlowRtolOpt = Annotated[float | None, typer.Option(
    "--rtol", help="Relative tolerance on v (given mu_wall) or on mu_wall - mu_s (given v), 1e-15..1e-2 [1e-9].")]


@app.command()
def flow(
    configuration: Annotated[ConfigName, typer.Argument(help="Flow configuration.")],  # type: ignore[valid-type]
    size: Annotated[float, typer.Option("--size", "-s", help="System size over d: H, l, R, W (size/A 1e-4..1e15).")],
    mu_wall: Annotated[float | None, typer.Option("--mu-wall", help="Wall stress ratio (tan(theta) on the incline).")]
    = None,
    v: Annotated[float | None, typer.Option("--v", help="Impose the speed instead (1e-12..1e3; see docs/model.md).")]
    = None,
    angle: Annotated[float | None, typer.Option("--angle", help="Incline only: the angle in degrees (0..90).")] = None,
    bc: BCOpt = None, surface: SurfOpt = None, material: MaterialOpt = "disks", mu_s: MuSOpt = None, A: AOpt = None,
    b: BOpt = None, rtol: FlowRtolOpt = None, outer_radius: OuterROpt = None, depth: DepthOpt = None,
    csv: Annotated[str | None, typer.Option("--csv", help="Write the velocity profile as CSV; '-' for stdout.")] = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print one JSON object with the profile.")] = False,
    plot: PlotOpt = None, quiet: QuietOpt = False,
) -> None:
    """Steady flow above the threshold: v at mu_wall (or mu_wall at v), with its velocity profile."""
    from .flows import flow as _flow
    from .plots import profile as plot_profile
    from .report import flow_lines

    out_csv, out_plot = _outputs(csv, plot)
    with out_csv, out_plot:
        r = _flow(configuration.value, size, mu_wall, _material(material, mu_s, A, b), v=v, angle_deg=angle,
                  bc=_v(bc), surface=_v(surface), outer_radius=outer_radius, depth=depth, rtol=rtol)
        if r.flows and csv is not None:
            from .export import csv_text

            out_csv.write_text(csv_text(r.PROFILE_COLUMNS, r.profile_rows()))
        if r.flows and plot is not None:
            plot_profile(r, plot, out=out_plot)
    _warn(r.warnings)
    if r.flows:
        _wrote(csv, quiet, "the profile to ")
        _wrote(plot, quiet)
    if csv == "-":
        return
    if as_json:
        _print_json(r.to_dict(profile=True))
    else:
        print("\n".join(flow_lines(r)))


@app.command("flow-curve")
def flow_curve(
    configuration: Annotated[ConfigName, typer.Argument(help="Flow configuration.")],  # type: ignore[valid-type]
    sizes: Annotated[str, typer.Option("--sizes", "--depths", help="Sizes (depths H on the incline): a list, a:b:n "
                                       "or a:b:n:log.")],
    v: Annotated[str | None, typer.Option(
        "--v", help="Imposed speeds: a:b:n (geometric: speeds span decades) or a list.")] = None,
    mu_wall: Annotated[str | None, typer.Option(
        "--mu-wall", help="Wall stress ratios instead: a:b:n or a list (one value with several sizes: v against "
        "size).")] = None,
    angle: Annotated[float | None, typer.Option(
        "--angle", help="Incline only: one angle in degrees; with several --sizes, Pouliquen's Fr against H.")] = None,
    bc: BCOpt = None, surface: SurfOpt = None, material: MaterialOpt = "disks", mu_s: MuSOpt = None, A: AOpt = None,
    b: BOpt = None, rtol: FlowRtolOpt = None, outer_radius: OuterROpt = None, depth: DepthOpt = None,
    csv: CsvOpt = None, as_json: JsonOpt = False, plot: PlotOpt = None, quiet: QuietOpt = False,
) -> None:
    """Flow curves: mu_wall against v at each size (the plateau at v -> 0 is the threshold).

    A point that cannot be computed is a row with its reason in the status
    column; the run then ends with a one-line summary and exit code 1."""
    from .flows import flow_curve as _flow_curve
    from .plots import flow_curve as plot_flow_curve
    from .report import flow_curve_table

    mat = _material(material, mu_s, A, b)
    grid = _grid(sizes, "--sizes")
    speeds = None if v is None else _grid(v if v.count(":") != 2 else v + ":log", "--v")
    mus = None if mu_wall is None else _grid(mu_wall, "--mu-wall")
    out_csv, out_plot = _outputs(csv, plot)
    with out_csv, out_plot, _Progress(f"{configuration.value} flow curve", quiet, min_total=5) as prog:
        C = _flow_curve(configuration.value, grid, mat, v=speeds, mu_wall=mus, angle_deg=angle, bc=_v(bc),
                        surface=_v(surface), outer_radius=outer_radius, depth=depth, rtol=rtol, progress=prog)
        if plot is not None and len(C.failed) < len(C.points):
            plot_flow_curve(C, plot, out=out_plot)
        if csv is not None:
            from .export import csv_text

            out_csv.write_text(csv_text(C.COLUMNS, C.rows()))
    _wrote(plot if len(C.failed) < len(C.points) else None, quiet)
    _wrote(csv, quiet, f"{len(C.points)} rows to ")
    if as_json:
        _print_json(C.to_dict())
    elif csv is None and plot is None:
        _print_table(flow_curve_table(C))
    _exit_on_failures([p.status for p in C.failed], len(C.points))


@app.command("fit")
def fit_command(
    data: Annotated[str, typer.Argument(help="CSV with a header: configuration, size, threshold (or angle_deg, H on "
                                              "the incline), optional sigma, bc, depth, outer_radius, v.")],
    fit: Annotated[str, typer.Option("--fit", help="Parameters to fit, comma-separated: A, mu_s, b.")] = "A",
    configuration: Annotated[ConfigName | None, typer.Option(  # type: ignore[valid-type]
        "--configuration", help="The configuration of rows without a configuration column.")] = None,
    material: MaterialOpt = "disks", mu_s: MuSOpt = None, A: AOpt = None, b: BOpt = None,
    csv: Annotated[str | None, typer.Option("--csv", help="Write the per-row residuals as CSV; '-' for stdout.")]
    = None,
    as_json: JsonOpt = False, plot: PlotOpt = None, quiet: QuietOpt = False,
) -> None:
    """Calibrate A (and mu_s, b) from measured thresholds, h_stop curves or DEM plateaus."""
    from .calibration import fit as _fit
    from .calibration import read_rows
    from .plots import fit as plot_fit
    from .report import fit_lines, fit_table

    mat = _material(material, mu_s, A, b)
    rows = read_rows(data, None if configuration is None else configuration.value)
    out_csv, out_plot = _outputs(csv, plot)
    with out_csv, out_plot, _Progress("fit", quiet, min_total=2) as prog:
        F = _fit(rows, [p for p in fit.split(",") if p.strip()], mat, progress=prog)
        if csv is not None:
            from .export import csv_text

            out_csv.write_text(csv_text(F.COLUMNS, F.residual_rows()))
        if plot is not None:
            plot_fit(F, plot, out=out_plot)
    _warn(F.warnings)
    _wrote(csv, quiet, "the residuals to ")
    _wrote(plot, quiet)
    if csv == "-":
        return
    if as_json:
        _print_json(F.to_dict())
    else:
        _print_table(fit_table(F))
        print("\n".join(fit_lines(F)))


@app.command()
def materials(as_json: JsonOpt = False) -> None:
    """List the material presets."""
    from .report import materials_json, materials_table

    if as_json:
        _print_json(materials_json())
    else:
        _print_table(materials_table())


@app.command()
def bench(
    configuration: Annotated[list[ConfigName] | None, typer.Argument(  # type: ignore[valid-type]
        help="Configurations (default: those with shipped references, the four of the thesis' figure 3.6).")] = None,
    sizes: Annotated[str, typer.Option("--sizes", help="Sizes with shipped references.")] = "1,20,200,2000,1e5",
    timeout: Annotated[float, typer.Option("--timeout", help="Seconds allowed per call (0.1..3600).")] = 30.0,
    no_loci: Annotated[bool, typer.Option("--no-loci", help="Skip the locus timings.")] = False,
    flow: Annotated[bool, typer.Option(
        "--flow", help="Benchmark the steady-flow solver instead (one state and a 40-point curve, against "
        "solve_bvp and explicit time stepping).")] = False,
    csv: CsvOpt = None, plot: PlotOpt = None, quiet: QuietOpt = False,
) -> None:
    """Work-precision report: relative error against wall time per threshold, every route."""
    from .bench import plot as plot_bench
    from .bench import run_bench, tables

    if flow:
        from .flowbench import run_flow_bench, table

        if plot is not None or configuration:
            raise typer.BadParameter("--flow runs its own cases; give neither configurations nor --plot",
                                     param_hint="--flow")
        out_csv = _outputs(csv, None)[0]
        with out_csv, _Progress("flow bench", quiet, min_total=1) as prog:
            FB = run_flow_bench(progress=prog)
            if csv is not None:
                from .export import csv_text

                out_csv.write_text(csv_text(FB.COLUMNS, FB.rows_csv()))
        _wrote(csv, quiet)
        if csv != "-":
            _print_table(table(FB))
            print(f"machine: {FB.machine}")
        return

    names = [c.value for c in configuration] if configuration else None
    out_csv, out_plot = _outputs(csv, plot)
    with out_csv, out_plot, _Progress("bench", quiet, min_total=1) as prog:
        B = run_bench(names, _floats(sizes, "--sizes"), timeout, loci=not no_loci, progress=prog)
        if csv is not None:
            from .export import csv_text

            out_csv.write_text(csv_text(B.COLUMNS, B.rows_csv()))
        if plot is not None:
            plot_bench(B, plot, out=out_plot)
    _wrote(csv, quiet)
    _wrote(plot, quiet)
    if csv == "-":
        return
    for t in tables(B):
        _print_table(t)
    print(f"machine: {B.machine}")


def main(argv: list[str] | None = None) -> int:
    """Entry point: one-line errors on stderr and exit codes (module docstring)."""
    try:  # typer >= 0.23 vendors click
        from typer._click import exceptions as cx
    except ImportError:  # pragma: no cover - older typer on click
        from click import exceptions as cx  # type: ignore[no-redef]

    from .errors import FlowThresholdError

    cmd = typer.main.get_command(app)
    args = sys.argv[1:] if argv is None else list(argv)
    try:
        # make_context + invoke, not cmd.main: typer's main turns Ctrl-C into a silent exit code
        with cmd.make_context("flowthreshold", args) as ctx:
            cmd.invoke(ctx)
    except typer.Exit as e:
        return e.exit_code
    except (KeyboardInterrupt, typer.Abort):
        print("error: interrupted; no output was written", file=sys.stderr)
        return 130
    except cx.ClickException as e:
        if isinstance(e, cx.NoArgsIsHelpError):
            print(e.ctx.get_help() if getattr(e, "ctx", None) else e.format_message(), file=sys.stderr)
            return 2
        msg = " ".join(e.format_message().replace("Value error, ", "").split())
        print(f"error: {msg}", file=sys.stderr)
        return 2
    except FlowThresholdError as e:
        print(f"error: {' '.join(str(e).split())}", file=sys.stderr)
        return e.exit_code
    except BrokenPipeError:
        return 0
    except Exception as e:  # an internal error: say so, never blame the input
        if _DEBUG["on"]:
            import traceback

            traceback.print_exc()
        else:
            msg = " ".join(str(e).split())[:200] or type(e).__name__
            print(f"internal error ({type(e).__name__}: {msg}); no output was written. This is a bug: rerun with "
                  "--debug (or FLOWTHRESHOLD_DEBUG=1) for the traceback", file=sys.stderr)
        return 1
    return 0


def run() -> None:  # console-script entry point
    sys.exit(main())


if __name__ == "__main__":
    run()
