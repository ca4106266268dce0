"""Pictures: drawn from the data (labels where the regions are, a log axis when
asked), written atomically, refused before any work without matplotlib."""

import numpy as np
import pytest

import flowthreshold as ft
from flowthreshold import plots


def _texts(fig):
    ax = fig.axes[0]
    return {t.get_text(): t.get_position() for t in ax.texts}, ax


@pytest.mark.parametrize("config", ["incline", "annular", "chute"])
def test_locus_labels_sit_in_their_regions(config):
    L = ft.locus(config, np.geomspace(5, 200, 30))
    fig = plots.locus_figure(L, log=True)
    texts, ax = _texts(fig)
    assert ax.get_yscale() == "log"
    (xn, yn), (xf, yf) = texts["no flow"], texts["flow"]
    assert xn < np.interp(yn, L.sizes, L.thresholds) and np.interp(yf, L.sizes, L.thresholds) < xf
    assert ax.get_xlim()[0] < xn and xf < ax.get_xlim()[1]
    lin = plots.locus_figure(L)
    assert lin.axes[0].get_yscale() == "linear"


def test_phase_labels_from_the_sign_of_the_growth_rate():
    P = ft.phase("chute", np.linspace(0.3, 0.5, 6), np.linspace(10, 100, 5))
    fig = plots.phase_figure(P)
    texts, ax = _texts(fig)
    for text, sign in (("flow", 1), ("no flow", -1)):
        x, y = texts[text]
        i, j = np.argmin(np.abs(P.sizes - y)), np.argmin(np.abs(P.mu_walls - x))
        assert np.sign(P.growth_rate[i, j]) == sign or abs(P.growth_rate[i, j]) < 0.05


def test_compare_picture_is_written(tmp_path):
    path = tmp_path / "c.svg"
    plots.compare(ft.compare(np.linspace(5, 200, 20)), str(path))
    assert path.read_text().startswith("<?xml") and [p.name for p in tmp_path.iterdir()] == ["c.svg"]


def test_bad_picture_path_is_refused_before_work(tmp_path):
    with pytest.raises(ft.InputError, match="suffix"):
        plots.output(str(tmp_path / "x.gif"))
    with pytest.raises(ft.InputError, match="does not exist"):
        plots.output(str(tmp_path / "no" / "x.png"))


def test_missing_matplotlib_says_how_to_install(monkeypatch):
    import builtins

    real = builtins.__import__

    def no_mpl(name, *a, **k):
        if name.startswith("matplotlib"):
            raise ImportError(name)
        return real(name, *a, **k)

    monkeypatch.setattr(builtins, "__import__", no_mpl)
    with pytest.raises(ft.InputError, match="pip install"):
        plots.require()


def test_flow_curve_picture_has_plateaus_and_the_local_law():
    from flowthreshold.flows import flow_curve

    C = flow_curve("annular", [11.0, 26.0], v=np.geomspace(1e-5, 1e-1, 8))
    fig = plots.flow_curve_figure(C)
    ax = fig.axes[0]
    assert ax.get_xscale() == "log"
    dashed = sorted(line.get_ydata()[0] for line in ax.lines if line.get_linestyle() == "--")
    assert dashed == pytest.approx(sorted(t for t, _ in C.thresholds.values()), rel=1e-12)
    assert any(line.get_label() == "local rheology" for line in ax.lines)


def test_profile_picture_axis_follows_the_configuration(tmp_path):
    from flowthreshold.flows import flow

    creeping = plots.profile_figure(flow("shear-gravity", 23.5, 0.33))
    assert creeping.axes[0].get_yscale() == "log" and creeping.axes[0].get_ylim()[0] == plots.PROFILE_FLOOR
    assert plots.profile_figure(flow("chute", 20, 0.45)).axes[0].get_yscale() == "linear"
    path = tmp_path / "p.png"
    plots.profile(flow("incline", 20, angle_deg=24), str(path))
    assert path.stat().st_size > 1000


def test_fit_picture_residuals_carry_the_error_bars_and_the_size_axis_plain_labels():
    from flowthreshold.calibration import fit

    truth = ft.DISKS.with_overrides(A=0.7)
    rows = [{"configuration": "annular", "size": s, "threshold": ft.threshold("annular", s, truth).threshold + d,
             "sigma": 1e-3} for s, d in zip((5, 8, 12, 20, 35, 60), (2e-4, -5e-4, 1e-4, 6e-4, -2e-4, 0.0), strict=True)]
    fig = plots.fit_figure(fit(rows, ("A",)))
    data, residuals = fig.axes
    assert len(residuals.containers) == 1  # the residuals' error bars: sigma of each row
    bars = residuals.containers[0].lines[2][0].get_segments()
    assert [seg[1][1] - seg[0][1] for seg in bars] == pytest.approx([2e-3] * 6, rel=1e-12)
    fig.canvas.draw()
    labels = [t.get_text() for t in residuals.xaxis.get_majorticklabels() + residuals.xaxis.get_minorticklabels()
              if t.get_text() and 4 <= t.get_position()[0] <= 80]
    assert labels == ["10", "5", "20", "50"]  # plain numbers, decades then 2 and 5 (not 3 x 10^1, 4 x 10^1)
