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
RtolOpt = Annotated[float, typer.Option("--rtol", help="Relative tolerance on the excess mu_wall - mu_s.")]
QuietOpt = Annotated[bool, typer.Option("--quiet", "-q", help="No progress bar.")]
CsvOpt = Annotated[str | None, typer.Option("--csv", help="Write a CSV file (atomically); '-' for stdout.")]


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

    def __enter__(self):
        return self

    def __call__(self, done: int, total: int) -> None:
        if not self.enabled or total < 20:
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
    rtol: RtolOpt = 1e-12,
    as_json: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
) -> None:
    """Flow threshold mu_wall (tan(theta_stop) for the incline) at one size."""
    from .api import threshold as _threshold

    mat = _material(material, mu_s, A)
    r = _threshold(configuration.value, size, mat, _val(bc), method.value, _val(surface), rtol)
    _warn(r.warnings)
    if as_json:
        print(json.dumps(r.to_dict()))
        return
    from .api import get_configuration

    cfg = get_configuration(r.configuration)
    head = f"{r.configuration}  {cfg.size_symbol}/d = {r.size:g}  bc = {r.bc}"
    if r.surface:
        head += f"  surface = {r.surface}"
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
    rtol: RtolOpt = 1e-12,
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
    rtol: RtolOpt = 1e-12,
    csv: CsvOpt = None,
    quiet: QuietOpt = False,
) -> None:
    """Threshold against size (a phase-diagram boundary); table or CSV."""
    from .export import check_writable
    from .loci import locus as _locus

    mat = _material(material, mu_s, A)
    grid = _sizes(sizes, min_size, max_size, points, log)
    if csv is not None:
        check_writable(csv)
    with _Progress(f"{configuration.value} locus", quiet) as prog:
        L = _locus(configuration.value, grid, mat, _val(bc), method.value, _val(surface), rtol, progress=prog)
    _warn_locus(L.results)
    if csv is not None:
        L.to_csv(csv)
        if csv != "-" and not quiet:
            print(f"wrote {len(L.results)} rows to {csv}", file=sys.stderr)
    else:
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
    rtol: RtolOpt = 1e-12,
    csv: CsvOpt = None,
    quiet: QuietOpt = False,
) -> None:
    """All four loci on one size grid, default wall conditions (thesis Fig. 3.6)."""
    from .export import check_writable, write_csv
    from .loci import CSV_COLUMNS
    from .loci import compare as _compare

    mat = _material(material, mu_s, A)
    grid = _sizes(sizes, min_size, max_size, points, log)
    if csv is not None:
        check_writable(csv)
    with _Progress("compare", quiet) as prog:
        loci = _compare(grid, mat, rtol, progress=prog)
    _warn_locus([r for L in loci.values() for r in L.results])
    if csv is not None:
        write_csv(csv, CSV_COLUMNS, [row for L in loci.values() for row in L.rows()])
        if csv != "-" and not quiet:
            print(f"wrote {sum(len(L.results) for L in loci.values())} rows to {csv}", file=sys.stderr)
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
    except BrokenPipeError:
        return 0
    return 0


def run() -> None:  # console-script entry point
    sys.exit(main())


if __name__ == "__main__":
    run()
