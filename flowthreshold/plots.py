"""Pictures (the optional ``plot`` extra, matplotlib): loci and phase diagrams as
the thesis draws them (size on the vertical axis, mu_wall or tan(theta) on the
horizontal), and the four loci together (thesis Fig. 3.6)."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from .errors import InputError
from .export import ordinary_mode

INSTALL = "python -m pip install 'flowthreshold[plot]'  (or: python -m pip install matplotlib)"
FORMATS = (".png", ".pdf", ".svg")


def check_plot_path(path: str) -> None:
    """Fail before any work: bad suffix, missing folder, or no matplotlib."""
    p = Path(path)
    if p.suffix.lower() not in FORMATS:
        raise InputError(f"plot path {path!r} has suffix {p.suffix!r}; allowed: {', '.join(FORMATS)}")
    parent = p.parent if str(p.parent) else Path(".")
    if not parent.is_dir():
        raise InputError(f"plot path {path!r}: folder {str(parent)!r} does not exist")
    require_matplotlib()


def require_matplotlib():
    try:
        import matplotlib
    except ImportError:
        raise InputError(f"--plot needs matplotlib, which is not installed; install it with: {INSTALL}") from None
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save(fig, path: str) -> None:
    """Write the figure atomically (temporary file in the folder, then rename)."""
    import matplotlib.pyplot as plt

    p = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", suffix=p.suffix, dir=p.parent if str(p.parent) else ".")
    os.close(fd)
    try:
        fig.savefig(tmp, dpi=150)
        ordinary_mode(tmp)
        os.replace(tmp, p)
    except OSError as exc:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise InputError(f"plot path {str(p)!r} could not be written: {exc.strerror}") from None
    finally:
        plt.close(fig)


def _axis_label(configuration: str) -> tuple[str, str]:
    from .api import get_configuration

    cfg = get_configuration(configuration)
    x = r"$\tan\theta$" if configuration == "incline" else r"$\mu_w$"
    return x, f"{cfg.size_symbol}/d"


def plot_locus(L, path: str) -> None:
    plt = require_matplotlib()
    fig, ax = plt.subplots(figsize=(5, 5))
    ax.plot(L.thresholds, L.sizes, "k-", lw=2)
    ax.axvline(L.material.mu_s, color="0.5", ls=":", lw=1)
    xl, yl = _axis_label(L.configuration)
    _regions(ax, L.thresholds, L.sizes, L.material.mu_s)
    ax.set_xlabel(xl)
    ax.set_ylabel(yl)
    ax.set_title(f"{L.configuration} (bc {L.bc}; {L.material.name}: $\\mu_s$={L.material.mu_s:g}, A={L.material.A:g})",
                 fontsize=9)
    fig.tight_layout()
    save(fig, path)


def _regions(ax, thresholds, sizes, mu_s) -> None:
    """Axes as the thesis draws them, and the two regions labelled: no flow in
    the lower left (small and weakly driven), flow in the upper right."""
    import numpy as np

    top = float(np.max(thresholds))
    xmax = 0.5 if top > 0.5 else top
    xmax = mu_s + 1.08 * (xmax - mu_s)
    ax.set_xlim(mu_s - 0.02 * (xmax - mu_s), xmax)
    ax.set_ylim(float(np.min(sizes)), float(np.max(sizes)))
    ax.text(0.95, 0.92, "flow", transform=ax.transAxes, ha="right", va="top", fontsize=11)
    ax.text(0.05, 0.06, "no flow", transform=ax.transAxes, ha="left", va="bottom", fontsize=11)


def plot_compare(loci: dict, path: str) -> None:
    """All four loci on one chart (thesis Fig. 3.6)."""
    plt = require_matplotlib()
    fig, ax = plt.subplots(figsize=(5.5, 5))
    styles = {"incline": "k-", "shear-gravity": "C0--", "annular": "C1-.", "chute": "C2:"}
    mat = next(iter(loci.values())).material
    for name, L in loci.items():
        ax.plot(L.thresholds, L.sizes, styles.get(name, "-"), lw=2, label=f"{name} ({L.bc})")
    ax.axvline(mat.mu_s, color="0.5", ls=":", lw=1)
    ax.set_xlim(mat.mu_s - 0.005, 0.5)
    sizes = next(iter(loci.values())).sizes
    ax.set_ylim(float(sizes.min()), float(sizes.max()))
    ax.set_xlabel(r"$\mu_w$ (incline: $\tan\theta$)")
    ax.set_ylabel("size / d  (H, l, R, W)")
    ax.legend(fontsize=8, loc="upper right", title="flow right of each curve,\nno flow left of it",
              title_fontsize=8)
    ax.set_title(f"flow thresholds ({mat.name}: $\\mu_s$={mat.mu_s:g}, A={mat.A:g})", fontsize=9)
    fig.tight_layout()
    save(fig, path)


def plot_phase(P, path: str) -> None:
    """Growth-rate grid: colour = sign and size of lambda, the lambda = 0 contour,
    and the closed-form threshold over it."""
    import numpy as np

    plt = require_matplotlib()
    fig, ax = plt.subplots(figsize=(5.5, 5))
    lam = P.growth_rate
    vmax = float(np.max(np.abs(lam))) or 1.0
    from matplotlib.colors import SymLogNorm

    norm = SymLogNorm(linthresh=vmax * 1e-3, vmin=-vmax, vmax=vmax)
    mesh = ax.pcolormesh(P.mu_walls, P.sizes, lam, cmap="RdBu_r", norm=norm, shading="nearest")
    fig.colorbar(mesh, ax=ax, label=r"growth rate $\lambda$ [1/t$_0$]")
    if lam.min() < 0 < lam.max() and min(lam.shape) > 1:
        ax.contour(P.mu_walls, P.sizes, lam, levels=[0.0], colors="k", linewidths=1.5)
    ax.plot(P.thresholds, P.sizes, "w--", lw=1, label="threshold (default route)")
    xl, yl = _axis_label(P.configuration)
    ax.set_xlabel(xl)
    ax.set_ylabel(yl)
    ax.set_xlim(float(P.mu_walls.min()), float(P.mu_walls.max()))
    ax.set_ylim(float(P.sizes.min()), float(P.sizes.max()))
    ax.text(0.95, 0.9, "flow", transform=ax.transAxes, ha="right", fontsize=11, color="k")
    ax.text(0.05, 0.1, "no flow", transform=ax.transAxes, ha="left", fontsize=11, color="k")
    ax.legend(fontsize=8, loc="upper center")
    ax.set_title(f"{P.configuration} (bc {P.bc}): phase diagram", fontsize=9)
    fig.tight_layout()
    save(fig, path)
