"""Pictures (the optional ``plot`` extra: matplotlib), drawn as the thesis draws
them: size on the vertical axis, mu_wall (tan(theta) on the incline) on the
horizontal; the flow / no-flow labels are placed from the data."""

from __future__ import annotations

import numpy as np

from .errors import InputError
from .export import Output

INSTALL = "python -m pip install 'flowthreshold[plot]'  (or: python -m pip install matplotlib)"
FORMATS = (".png", ".pdf", ".svg")
PROFILE_FLOOR = 1e-12
"""Profiles are drawn down to this fraction of their reference value (below it: rounding)."""


def require():
    """matplotlib.pyplot on the Agg backend, or an InputError saying how to install it."""
    try:
        import matplotlib
    except ImportError:
        raise InputError(f"pictures need matplotlib, which is not installed; install it with: {INSTALL}") from None
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def output(path: str) -> Output:
    """The picture's Output, checked (suffix, folder, matplotlib) before any work."""
    out = Output(path, "plot", FORMATS)
    require()
    out.claim()
    return out


def _xlabel(cfg) -> str:
    return r"$\tan\theta$" if cfg.angle else r"$\mu_w$"


def _label_regions(ax, x_curve: np.ndarray, y: np.ndarray, xlim: tuple[float, float], log: bool) -> None:
    """'no flow' left of the curve and 'flow' right of it, each at a height where
    its region is wide (the middle, in the axis' own scale, of the sizes where it
    spans at least a third of the axis), half-way across the region there."""
    ok = np.isfinite(x_curve) & np.isfinite(y)
    if not ok.any():
        return
    xs, ys = x_curve[ok], y[ok]
    lo, hi = xlim
    for text, width, side in (("no flow", xs - lo, -1), ("flow", hi - xs, 1)):
        wide = width >= (hi - lo) / 3
        if not wide.any():
            continue
        yy = ys[wide]
        ymid = float(np.sqrt(yy.min() * yy.max())) if log else 0.5 * float(yy.min() + yy.max())
        order = np.argsort(ys)
        xc = float(np.interp(ymid, ys[order], xs[order]))
        xt = 0.5 * (lo + xc) if side < 0 else 0.5 * (xc + hi)
        ax.text(xt, ymid, text, ha="center", va="center", fontsize=10)


def _log_ticks(axis, lo: float, hi: float) -> None:
    """A logarithmic axis over [lo, hi] labelled in plain numbers: the decades, and 2
    and 5 between them when it spans up to 2.5 decades (matplotlib's own minor
    labels, 3 x 10^1 and 4 x 10^1, ran into each other on short axes)."""
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

    plain = FuncFormatter(lambda v, _: f"{v:g}")
    axis.set_major_formatter(plain)
    axis.set_minor_locator(LogLocator(subs=(2.0, 5.0)))
    axis.set_minor_formatter(plain if hi <= 10.0 ** 2.5 * lo else NullFormatter())


def _xlim(values: np.ndarray, mu_s: float) -> tuple[float, float]:
    top = float(np.nanmax(values))
    top = min(top, 0.5) if top > 0.5 and mu_s < 0.45 else top
    span = max(top - mu_s, 1e-12)
    return mu_s - 0.03 * span, top + 0.25 * span


def locus(L, path: str, log: bool = False, out: Output | None = None) -> None:
    """One threshold locus (thesis Figs. 3.3c, 3.4c, 3.5b), written to ``path``."""
    _save(locus_figure(L, log), out or output(path))


def locus_figure(L, log: bool = False):
    plt = require()
    fig, ax = plt.subplots(figsize=(5, 5))
    cfg, m = L.configuration, L.material
    ax.plot(L.thresholds, L.sizes, "k-", lw=2, label="threshold")
    ax.axvline(m.mu_s, color="0.5", ls=":", lw=1)
    if log:
        ax.set_yscale("log")
    xlim = _xlim(L.thresholds, m.mu_s)
    ax.set_xlim(*xlim)
    ax.set_ylim(float(np.nanmin(L.sizes)), float(np.nanmax(L.sizes)))
    if log:
        _log_ticks(ax.yaxis, *ax.get_ylim())
    _label_regions(ax, L.thresholds, L.sizes, xlim, log)
    ax.set_xlabel(_xlabel(cfg))
    ax.set_ylabel(f"{cfg.size_symbol}/d")
    ax.set_title(f"{cfg.title} ({cfg.describe_walls(L.walls)}; {m.name}: $\\mu_s$={m.mu_s:g}, A={m.A:g})", fontsize=9)
    fig.tight_layout()
    return fig


def plateau(P, path: str, log: bool = False, out: Output | None = None) -> None:
    """A threshold locus with mu_wall at one imposed speed beside it, written to ``path``."""
    _save(plateau_figure(P, log), out or output(path))


def plateau_figure(P, log: bool = False):
    """The locus (solid) and mu_wall at the imposed speed (dashed, to its right:
    the steady flow sits above the threshold)."""
    fig = locus_figure(P.locus, log)
    ax = fig.axes[0]
    mu = P.mu_wall_at_v
    ok = np.isfinite(mu)
    ax.plot(mu[ok], P.locus.sizes[ok], "--", color="C3", lw=1.6, label=f"steady flow at $v$ = {P.v:g}")
    lo, hi = ax.get_xlim()
    if ok.any():
        ax.set_xlim(lo, max(hi, float(np.max(mu[ok])) + 0.05 * (hi - lo)))
    ax.legend(fontsize=8, frameon=False, loc="upper right")
    return fig


def compare(loci: dict, path: str, log: bool = False, out: Output | None = None) -> None:
    """Several loci on one chart (thesis Fig. 3.6), written to ``path``."""
    _save(compare_figure(loci, log), out or output(path))


def compare_figure(loci: dict, log: bool = False):
    plt = require()
    fig, ax = plt.subplots(figsize=(5.5, 5))
    styles = ("k-", "C0--", "C1-.", "C2:", "C3-")
    first = next(iter(loci.values()))
    m = first.material
    for k, (_, L) in enumerate(loci.items()):
        ax.plot(L.thresholds, L.sizes, styles[k % len(styles)], lw=2,
                label=f"{L.configuration.title}: {L.configuration.size_symbol}/d ({L.walls.bc})")
    ax.axvline(m.mu_s, color="0.5", ls=":", lw=1)
    allx = np.concatenate([L.thresholds for L in loci.values()])
    ax.set_xlim(*_xlim(allx, m.mu_s))
    if log:
        ax.set_yscale("log")
    ax.set_ylim(float(np.nanmin(first.sizes)), float(np.nanmax(first.sizes)))
    if log:
        _log_ticks(ax.yaxis, *ax.get_ylim())
    ax.set_xlabel(r"$\tan\theta$ or $\mu_w$")
    ax.set_ylabel("size / d")
    ax.legend(fontsize=8, loc="upper right", title="flow right of each curve, no flow left", title_fontsize=8)
    ax.set_title(f"flow thresholds ({m.name}: $\\mu_s$={m.mu_s:g}, A={m.A:g})", fontsize=9)
    fig.tight_layout()
    return fig


def phase(P, path: str, out: Output | None = None) -> None:
    """Growth-rate grid: colour = sign and size of lambda, the lambda = 0 contour,
    and the threshold locus over it; written to ``path``."""
    _save(phase_figure(P), out or output(path))


def phase_figure(P):
    plt = require()
    from matplotlib.colors import SymLogNorm

    fig, ax = plt.subplots(figsize=(5.8, 5))
    lam = np.ma.masked_invalid(P.growth_rate)
    vmax = float(np.nanmax(np.abs(P.growth_rate))) if np.isfinite(P.growth_rate).any() else 1.0
    norm = SymLogNorm(linthresh=max(vmax * 1e-3, 1e-300), vmin=-vmax, vmax=vmax)
    mesh = ax.pcolormesh(P.mu_walls, P.sizes, lam, cmap="RdBu_r", norm=norm, shading="nearest")
    fig.colorbar(mesh, ax=ax, label=r"growth rate $\lambda$ [1/t$_0$]")
    finite = np.isfinite(P.growth_rate)
    if finite.all() and P.growth_rate.min() < 0 < P.growth_rate.max() and min(P.growth_rate.shape) > 1:
        ax.contour(P.mu_walls, P.sizes, P.growth_rate, levels=[0.0], colors="k", linewidths=1.5)
    ax.plot(P.thresholds, P.sizes, "w--", lw=1.2, label="threshold locus")
    xx, yy = np.meshgrid(P.mu_walls, P.sizes)
    for mask, text in ((finite & (P.growth_rate > 0), "flow"), (finite & (P.growth_rate <= 0), "no flow")):
        if mask.sum() >= 2:
            ax.text(float(np.mean(xx[mask])), float(np.mean(yy[mask])), text, ha="center", va="center", fontsize=11,
                    bbox={"facecolor": "white", "alpha": 0.6, "edgecolor": "none"})
    ax.set_xlabel(_xlabel(P.configuration))
    ax.set_ylabel(f"{P.configuration.size_symbol}/d")
    ax.set_xlim(float(P.mu_walls.min()), float(P.mu_walls.max()))
    ax.set_ylim(float(P.sizes.min()), float(P.sizes.max()))
    ax.legend(fontsize=8, loc="upper right")
    ax.set_title(f"{P.configuration.title} ({P.configuration.describe_walls(P.walls)}; {P.material.name}): "
                 "growth rate of g = 0", fontsize=9)
    fig.tight_layout()
    return fig


def _save(fig, out: Output) -> None:
    import matplotlib.pyplot as plt

    try:
        out.save_figure(fig)
    finally:
        plt.close(fig)


def flow_curve(C, path: str, out: Output | None = None) -> None:
    """A flow curve (thesis Figs. 3.3b, 3.4b), written to ``path``."""
    _save(flow_curve_figure(C), out or output(path))


def flow_curve_figure(C):
    """mu_wall against v on a log v axis, one curve per size, the threshold of
    each size dashed (the plateau v -> 0) and, where the configuration has one,
    the local rheology's size-independent curve dotted.  With one mu_wall and
    several sizes (the incline at one angle): v (Froude number on the incline)
    against the size."""
    plt = require()
    cfg = C.configuration
    fig, ax = plt.subplots(figsize=(5.6, 4.2))
    sizes = sorted({p.size for p in C.points})
    controls = sorted({p.control for p in C.points})
    if C.imposed == "mu_wall" and len(controls) == 1:
        pts = [p.result for p in C.points if p.result is not None]  # no flow: v = 0 (below the critical size)
        ys = [r.extras.get("froude") if cfg.angle else r.v for r in pts]
        hc = C.critical_size
        xs = [r.size / hc if hc else r.size for r in pts]
        ax.plot(xs, ys, "o-", ms=3)
        sym = cfg.size_symbol
        ax.set_xlabel(f"${sym}/{sym}_{{stop}}$" if hc and cfg.angle else (f"${sym}/{sym}_c$" if hc else f"${sym}/d$"))
        if hc:
            ax.axvline(1.0, color="0.5", ls=":", lw=1)
        ax.set_ylabel(r"$Fr = \bar u/\sqrt{\phi G H \cos\theta}$" if cfg.angle else "$v$")
        angle = f", theta = {np.degrees(np.arctan(controls[0])):.4g} deg" if cfg.angle else ""
        crit = f", {sym}_{'stop' if cfg.angle else 'c'}/d = {hc:.5g}" if hc else ""
        ax.set_title(f"{cfg.title} ({cfg.describe_walls(C.walls)})\n{cfg.wall_symbol} = {controls[0]:.6g}{angle}"
                     f"{crit}", fontsize=9)
        fig.tight_layout()
        return fig
    colours = plt.get_cmap("viridis")(np.linspace(0, 0.85, max(len(sizes), 1)))
    vmin, vmax = np.inf, 0.0
    for size, col in zip(sizes, colours, strict=True):
        v, mu = C.series(size)
        keep = v > 0
        if keep.any():
            ax.plot(v[keep], mu[keep], "-", color=col, lw=1.6, label=f"${cfg.size_symbol}/d = {size:g}$")
            vmin, vmax = min(vmin, float(v[keep].min())), max(vmax, float(v[keep].max()))
        if size in C.thresholds:
            ax.axhline(C.thresholds[size][0], color=col, ls="--", lw=0.8)
    if vmax > 0:
        computed = [p.result.mu_wall for p in C.points if p.result is not None]
        grid = np.linspace(C.material.mu_s, max(computed), 400)[1:]
        local = cfg.local_speed(grid, C.material.law)
        if local is not None:
            ok = (local >= vmin) & (local <= vmax)
            if ok.any():
                ax.plot(local[ok], grid[ok], ":", color="0.3", lw=1.2, label="local rheology")
        ax.set_xscale("log")
        ax.set_xlim(vmin / 1.5, vmax * 1.5)
        _log_ticks(ax.xaxis, vmin / 1.5, vmax * 1.5)
    ax.set_xlabel("$v$ (docs/model.md, Steady flow)")
    ax.set_ylabel(_xlabel(cfg))
    ax.set_title(f"{cfg.title} ({cfg.describe_walls(C.walls)}): dashed = threshold", fontsize=9)
    ax.legend(fontsize=8, frameon=False)
    fig.tight_layout()
    return fig


def profile(r, path: str, out: Output | None = None) -> None:
    """A velocity profile, written to ``path``."""
    _save(profile_figure(r), out or output(path))


def profile_figure(r):
    """velocity and fluidity, each over its value at the reference wall (or surface),
    against the distance.  Where the flow decays over decades into a creeping
    region (the nonlocal creep is exponential) on a log axis down to 1e-12, below
    which the values are rounding; otherwise on a linear one."""
    plt = require()
    cfg = r.configuration
    d, g, _, _, ratio = r.profile_arrays()
    fig, ax = plt.subplots(figsize=(5.6, 4.2))
    g_ref = g[np.argmin(np.abs(ratio - 1.0))]
    log = cfg.creeps
    for y, style, label in ((ratio, "-", "velocity / " + cfg.reference_text),
                            (g / g_ref if g_ref > 0 else g, "--", "fluidity g / its value there")):
        if log:
            keep = y > PROFILE_FLOOR
            ax.semilogy(d[keep], y[keep], style, lw=1.6, label=label)
        else:
            ax.plot(d, y, style, lw=1.6, label=label)
    if log:
        ax.set_ylim(PROFILE_FLOOR, 3.0)
    else:
        ax.set_ylim(0.0, None)
    ax.set_xlabel("distance / d (" + cfg.distance_text + ")")
    ax.set_ylabel("ratio")
    ax.legend(fontsize=8, frameon=False)
    ax.set_title(f"{cfg.title}, {cfg.size_symbol}/d = {r.size:g} ({cfg.describe_walls(r.walls)})\n"
                 f"{cfg.wall_symbol} = {r.mu_wall:.6g}: v = {r.v:.4g}", fontsize=9)
    fig.tight_layout()
    return fig


def fit(F, path: str, out: Output | None = None) -> None:
    """Data and fitted model, residuals below, written to ``path``."""
    _save(fit_figure(F), out or output(path))


def fit_figure(F):
    """Per configuration: the data (with error bars when sigma is given) against
    size and the fitted threshold locus (dashed where rows carry a wall speed v:
    the model value there is the finite-speed plateau, drawn as points); the
    residuals against size below."""
    from .thresholds import threshold

    plt = require()
    fig, (ax, axr) = plt.subplots(2, 1, figsize=(5.8, 6.0), sharex=True, gridspec_kw={"height_ratios": [3, 1.3]})
    cfgs = list(dict.fromkeys(r.configuration for r in F.rows))
    for k, cfg in enumerate(cfgs):
        col = f"C{k}"
        idx = [i for i, r in enumerate(F.rows) if r.configuration is cfg]
        sz = np.array([F.rows[i].size for i in idx])
        y = np.array([F.rows[i].value for i in idx])
        err = None if F.rows[idx[0]].sigma is None else np.array([F.rows[i].sigma for i in idx])
        ax.errorbar(sz, y, yerr=err, fmt="o", ms=4, color=col, label=f"{cfg.name} data", capsize=2)
        grid = np.geomspace(sz.min() / 1.3, sz.max() * 1.3, 60)
        walls = {"bc": F.rows[idx[0]].bc, "depth": F.rows[idx[0]].depth, "outer_radius": F.rows[idx[0]].outer_radius}
        loc = []
        for s in grid:
            try:
                loc.append(threshold(cfg, float(s), F.material, **walls).threshold)
            except Exception:  # noqa: BLE001 - a size the model cannot evaluate is left out of the line
                loc.append(np.nan)
        ax.plot(grid, loc, "-", color=col, lw=1.4, label=f"{cfg.name} fitted threshold")
        flows = [i for i in idx if F.rows[i].v is not None]
        if flows:
            ax.plot([F.rows[i].size for i in flows], [F.model[i] for i in flows], "x", color=col, ms=6,
                    label=f"{cfg.name} model at the rows' v")
        axr.errorbar(sz, F.residuals[idx], yerr=err, fmt="o", ms=4, color=col, capsize=2)
    axr.axhline(0.0, color="0.4", lw=0.8)
    ax.set_xscale("log")
    _log_ticks(axr.xaxis, *ax.get_xlim())
    ax.set_ylabel(r"threshold ($\mu_w$ or $\tan\theta$)")
    axr.set_ylabel("data - model")
    axr.set_xlabel(f"{cfgs[0].size_symbol}/d" if len(cfgs) == 1 else "size / d")
    fitted = ", ".join(f"{n} = {F.parameters[n].value:.4g}"
                       + (f" ± {F.parameters[n].stderr:.1g}" if np.isfinite(F.parameters[n].stderr) else "")
                       for n in F.names)
    ax.set_title(f"fit: {fitted}", fontsize=9)
    ax.legend(fontsize=7, frameon=False)
    fig.tight_layout()
    return fig
