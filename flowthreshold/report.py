"""Text layouts of the results: lines and tables (a rich table on a terminal,
aligned plain text when piped).  The command line only prints what these return."""

from __future__ import annotations

import math

import numpy as np

from .materials import MATERIALS


def pm(x: float, err: float) -> str:
    return f"{x:.15g} ± {err:.1e}"


def _material_text(m) -> str:
    return f"({m.describe()})"


def threshold_lines(r) -> list[str]:
    c = r.configuration
    lines = [f"{c.name}  {c.size_symbol}/d = {r.size:g}  {c.describe_walls(r.walls)}  {_material_text(r.material)}",
             f"  {c.wall_symbol} threshold = {pm(r.threshold, r.error_estimate)}",
             f"  excess over mu_s   = {pm(r.excess, r.error_estimate)}"]
    if r.theta_deg is not None:
        lines.append(f"  theta_stop         = {r.theta_deg:.12g} deg ± {r.theta_deg_error:.1e}")
    res = "" if r.resolution is None else (f" ({r.resolution} digits)" if r.method == "mpmath"
                                           else f" ({r.resolution} unknowns)")
    lines.append(f"  method             = {r.method}{res}")
    return lines


def critical_lines(r) -> list[str]:
    c = r.configuration
    angle = f" (theta = {math.degrees(math.atan(r.mu_wall)):.6g} deg)" if c.angle else ""
    return [f"{c.name}  {c.wall_symbol} = {r.mu_wall:.12g}{angle}  {c.describe_walls(r.walls)}  "
            f"{_material_text(r.material)}",
            f"  critical {c.size_label} = {pm(r.size, r.error_estimate)}   (method {r.method})"]


class Table:
    """A titled table of text cells, rendered by rich on a terminal (:meth:`rich`)
    or as aligned plain text (:meth:`plain`: no rich import, ~100x faster for long
    tables, and what a pipe into grep or awk wants)."""

    def __init__(self, title: str):
        self.title = title
        self.columns: list[tuple[str, str, bool]] = []
        self.rows: list[tuple[str, ...]] = []

    def add_column(self, name: str, justify: str = "left", no_wrap: bool = False) -> None:
        self.columns.append((name, justify, no_wrap))

    def add_row(self, *cells: str) -> None:
        if len(cells) != len(self.columns):
            raise ValueError(f"a row of {len(cells)} cells in a table of {len(self.columns)} columns")
        self.rows.append(tuple(cells))

    def plain(self) -> str:
        """Title, header, a rule, the rows; columns two spaces apart."""
        widths = [max([len(name)] + [len(r[i]) for r in self.rows]) for i, (name, _, _) in enumerate(self.columns)]

        def line(cells) -> str:
            return "  ".join(c.rjust(w) if j == "right" else c.ljust(w)
                             for c, w, (_, j, _) in zip(cells, widths, self.columns, strict=True)).rstrip()

        out = [self.title, line([c[0] for c in self.columns]), "  ".join("-" * w for w in widths)]
        out += [line(r) for r in self.rows]
        return "\n".join(out) + "\n"

    def rich(self):
        """The same table as a rich Table."""
        from rich.table import Table as RichTable

        t = RichTable(title=self.title)
        for name, justify, no_wrap in self.columns:
            t.add_column(name, justify=justify, no_wrap=no_wrap)  # type: ignore[arg-type]
        for r in self.rows:
            t.add_row(*r)
        return t


def locus_table(L):
    c = L.configuration
    t = Table(f"{c.title} ({c.describe_walls(L.walls)}; {L.material.describe()})")
    t.add_column(f"{c.size_symbol}/d", justify="right")
    t.add_column(c.wall_symbol, justify="right")
    if c.angle:
        t.add_column("theta_deg", justify="right")
    t.add_column("excess", justify="right")
    t.add_column("error", justify="right")
    t.add_column("status")
    for p in L.points:
        r = p.result
        if r is None:
            t.add_row(f"{p.size:.6g}", "", *([""] if c.angle else []), "", "", p.status[:60])
            continue
        row = [f"{r.size:.6g}", f"{r.threshold:.12f}"]
        if c.angle:
            row.append(f"{r.theta_deg:.9f}")
        row += [f"{r.excess:.10e}", f"{r.error_estimate:.1e}", "ok"]
        t.add_row(*row)
    return t


def compare_table(loci: dict):
    first = next(iter(loci.values()))
    t = Table(f"flow thresholds ({first.material.describe()})")
    t.add_column("size/d", justify="right")
    for L in loci.values():
        t.add_column(f"{L.configuration.name} {L.configuration.size_symbol} ({L.walls.bc})", justify="right")
    for i, s in enumerate(first.sizes):
        t.add_row(f"{s:.6g}", *["" if math.isnan(L.thresholds[i]) else f"{L.thresholds[i]:.10f}" for L in loci.values()])
    return t


def phase_table(P):
    c = P.configuration
    t = Table(f"{c.title} ({c.describe_walls(P.walls)}; {P.material.describe()}): flows where lambda > 0 ('#'), "
               "no flow '.', failed '?'")
    t.add_column(f"{c.size_symbol}/d", justify="right")
    t.add_column("threshold", justify="right")
    t.add_column(f"{c.wall_symbol} {P.mu_walls[0]:g} .. {P.mu_walls[-1]:g}")
    for i, s in enumerate(P.sizes):
        marks = "".join("?" if math.isnan(v) else ("#" if v > 0 else ".") for v in P.growth_rate[i])
        t.add_row(f"{s:.6g}", "" if math.isnan(P.thresholds[i]) else f"{P.thresholds[i]:.6f}", marks)
    return t


def materials_table():
    t = Table("material presets (override with --mu-s, --A, --b)")
    for col in ("name", "law", "mu_s", "A", "b", "mu_2", "I0", "validated mu <"):
        t.add_column(col, no_wrap=True)
    for m in MATERIALS.values():
        d = m.to_dict()
        t.add_row(*[("" if d[k] is None else f"{d[k]:g}" if isinstance(d[k], float) else str(d[k]))
                    for k in ("name", "law", "mu_s", "A", "b", "mu_2", "I0", "mu_valid_max")])
    return t


def materials_json() -> list[dict]:
    return [m.to_dict() for m in MATERIALS.values()]


def eigen_lines(study) -> list[str]:
    from .stability.solver import EigenResult

    r = study.result
    if isinstance(r, EigenResult):
        lines = [f"growth rate lambda = {pm(r.growth_rate, r.error_estimate)}   ({'flows' if r.flows else 'no flow'})"]
        if len(r.eigenvalues) > 1:
            lines.append("  eigenvalues = " + ", ".join(f"{v:.12g}" for v in r.eigenvalues)
                         + "  (after the first: not error-controlled)")
        if r.bound:
            lines.append(f"  mode peak at x = {r.peak:.6g}, |g| >= 1e-6 on {r.extent[0]:.6g}:{r.extent[1]:.6g}; "
                         f"meshed {r.domain_used[0]:g}:{r.domain_used[1]:.6g}")
    else:
        lines = [f"threshold {r.parameter} = {pm(r.threshold, r.error_estimate)}   (method {r.method})"]
        if len(r.roots) > 1:
            lines.append("  all roots in the bracket: " + ", ".join(f"{v:.12g}" for v in r.roots)
                         + " (the threshold is the first)")
    lines.append(f"  {r.message}")
    return lines


def failure_summary(n_failed: int, n_total: int, first_status: str) -> str:
    return (f"{n_failed} of {n_total} point(s) could not be computed (status column); first: {first_status[:160]}")


def flow_lines(r) -> list[str]:
    """One steady flow: the state, its speed, its threshold, the profile's size."""
    c = r.configuration
    head = f"{c.name}  {c.size_symbol}/d = {r.size:g}  {c.describe_walls(r.walls)}  {_material_text(r.material)}"
    angle = f"   (theta = {math.degrees(math.atan(r.mu_wall)):.10g} deg)" if c.angle else ""
    lines = [head, f"  {c.wall_symbol:<18} = {pm(r.mu_wall, r.mu_wall_error)}{angle}"]
    if not r.flows:
        why = f" ({r.warnings[0]})" if r.warnings else ""
        # no number: no threshold below mu_max, or one not resolved (the reason says which)
        lines.append(f"  no flow{why}; v = 0" if math.isnan(r.threshold) else
                     f"  no flow: below the threshold {r.threshold:.12g}{why}; v = 0")
        return lines
    lines.append(f"  {'v':<18} = {pm(r.v, r.v_error)}")
    lines.append(f"  {'threshold':<18} = {pm(r.threshold, r.threshold_error)}")
    lines.append(f"  {'above threshold':<18} = {r.mu_wall - r.threshold:.6e}")
    lines.append(f"  {'dv/dmu at onset':<18} = {pm(r.onset_slope, r.onset_slope_error)}")
    for k, v in r.extras.items():
        if v is not None and k != "surface_speed":
            lines.append(f"  {k:<18} = {v:.15g}")
    lines.append(f"  {'v means':<18} : {c.speed_text}")
    lines.append(f"  {'method':<18} = {r.method} ({r.resolution} unknowns)")
    return lines


def flow_curve_table(C):
    c = C.configuration
    t = Table(f"{c.title} steady flow ({c.describe_walls(C.walls)}; {C.material.describe()})")
    for name in (f"{c.size_symbol}/d", c.wall_symbol, "mu_wall error", "v", "v error", "threshold", "status"):
        t.add_column(name, justify="left" if name == "status" else "right")
    for p in C.points:
        r = p.result
        if r is None:
            ctrl = (f"{p.control:.12g}", "", "") if C.imposed == "mu_wall" else ("", "", f"{p.control:.6e}")
            t.add_row(f"{p.size:.6g}", ctrl[0], ctrl[1], ctrl[2], "", "", p.status[:60])
            continue
        t.add_row(f"{r.size:.6g}", f"{r.mu_wall:.12f}", f"{r.mu_wall_error:.1e}", f"{r.v:.10e}",
                  f"{r.v_error:.1e}", f"{r.threshold:.12f}", "ok" if r.flows else "no flow")
    return t


def plateau_table(P):
    """A locus with mu_wall at one imposed speed beside the threshold."""
    L = P.locus
    c = L.configuration
    t = Table(f"{c.title} ({c.describe_walls(L.walls)}; {L.material.describe()}): threshold and mu_wall at "
               f"v = {P.v:g}")
    for name in (f"{c.size_symbol}/d", "threshold", "error", f"{c.wall_symbol} at v", "error", "above", "status"):
        t.add_column(name, justify="left" if name == "status" else "right")
    for lp, fp in zip(L.points, P.curve.points, strict=True):
        r, f = lp.result, fp.result
        status = lp.status if r is None else fp.status
        t.add_row(f"{lp.size:.6g}", "" if r is None else f"{r.threshold:.12f}", "" if r is None else
                  f"{r.error_estimate:.1e}", "" if f is None else f"{f.mu_wall:.12f}", "" if f is None else
                  f"{f.mu_wall_error:.1e}", "" if (f is None or r is None) else f"{f.mu_wall - r.threshold:.4e}",
                  status[:60])
    return t


def fit_table(F):
    """The fitted parameters, their errors and intervals."""
    t = Table(f"fit of {', '.join(F.names)} to {len(F.rows)} rows ({F.material.describe()})")
    for name in ("parameter", "value", "stderr", "95% (Wald)", "95% (profile)"):
        t.add_column(name, justify="left" if name == "parameter" else "right")
    for nm in F.names:
        p = F.parameters[nm]
        prof = "" if p.profile_ci95 is None else f"[{p.profile_ci95[0]:.6g}, {p.profile_ci95[1]:.6g}]"
        known = math.isfinite(p.stderr)  # not for an exact fit without sigma (no residual variance)
        t.add_row(nm, f"{p.value:.8g}", f"{p.stderr:.2e}" if known else "n/a",
                  f"[{p.ci95[0]:.6g}, {p.ci95[1]:.6g}]" if known else "n/a", prof)
    return t


def fit_lines(F) -> list[str]:
    """What follows the table: chi^2, the correlations, the worst residual, the trend."""
    lines = []
    if F.chi2_reduced is not None:
        lines.append(f"chi2 = {F.chi2:.6g} on {F.dof} degrees of freedom (reduced {F.chi2_reduced:.4g})")
    else:
        lines.append(f"sum of squared residuals = {F.chi2:.6g} on {F.dof} degrees of freedom (no sigma: the errors "
                     "are scaled by the residual variance)")
    if len(F.names) > 1:
        pairs = [f"{a}-{b} {F.correlation[i, j]:+.3f}" for i, a in enumerate(F.names) for j, b in enumerate(F.names)
                 if j > i]
        lines.append("correlation: " + ", ".join(pairs))
    k = int(np.argmax(np.abs(F.residuals)))
    r = F.rows[k]
    lines.append(f"largest residual: {F.residuals[k]:+.3e} (row {r.line}: {r.configuration.name} size {r.size:g})")
    lines.append(F.trend or "no trend of the residuals with size")
    return lines
