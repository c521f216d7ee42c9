"""Tests of the one Figure 8 plotter (``oscillator/report/figures.py``)."""

from __future__ import annotations

from types import SimpleNamespace as NS

import numpy as np
from matplotlib.figure import Figure

import pytest

from oscillator.report.figures import REPORT_TITLE, curve_label, hb_deviation, plot_figure8, zoom_band


def curve(n, k):
    f = np.linspace(0.8, 1.7, 11)
    return NS(normal_load=n, freq_hz=f, amp_x=k / (1.0 + (f - 1.2) ** 2),
              peaks=[NS(freq_hz=1.2, amp_x=float(k))])


def test_curve_labels():
    assert curve_label("stuck") == "fully stuck"
    assert curve_label(0.0) == "n = 0 N" and curve_label(0.5) == "n = 0.5 N"
    assert curve_label([2.0, 1.0]) == "n = 2, 1 N"              # a model file with two contacts
    assert curve_label(["stuck", 5.0]) == "n = stuck, 5 N"


def test_report_figure_lines_and_markers(tmp_path):
    curves = [curve(0.5, 1.0), curve(5.0, 2.0), curve("stuck", 3.0)]
    ti = [(c.freq_hz[::2], c.amp_x[::2]) for c in curves]
    co = [None, (curves[1].freq_hz[:2], curves[1].amp_x[:2]), None]
    fig = plot_figure8(curves, ti=ti, cosim=co, xlim=(0.8, 1.7))
    assert isinstance(fig, Figure)
    ax = fig.axes[0]
    assert ax.get_title() == REPORT_TITLE and ax.get_xlim() == (0.8, 1.7)
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert labels == ["n = 0.5 N", "n = 5 N", "fully stuck", "time integration", "FMU co-simulation"]
    lines = ax.get_lines()
    # per curve: the line and its TI markers (+ co-simulation markers for n = 5); two legend proxies
    assert len(lines) == 3 + 3 + 1 + 2
    stuck = [ln for ln in lines if ln.get_label() == "fully stuck"][0]
    assert stuck.get_color() == "black" and stuck.get_linestyle() == "--"
    np.testing.assert_array_equal(stuck.get_xdata(), curves[2].freq_hz)
    fig.savefig(tmp_path / "f8.png", dpi=50)
    assert (tmp_path / "f8.png").read_bytes()[:4] == b"\x89PNG"


def test_cli_figure_peaks_without_points():
    fig = plot_figure8([curve(2.0, 1.0)], peaks=True, title="t")
    ax = fig.axes[0]
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["n = 2 N"]
    dots = [ln for ln in ax.get_lines() if ln.get_marker() == "."]
    assert len(dots) == 1 and dots[0].get_xdata()[0] == 1.2


def _report_figure():
    """Nine curves as in the report (0 ... 20 N and stuck), TI points on every curve, co-simulation
    points on two; the stuck curve has two peaks (the zoomed band)."""
    loads = [0.0, 0.5, 1.0, 2.0, 5.0, 10.0, 15.0, 20.0, "stuck"]
    curves = [curve(n, 1.0 + 0.1 * i) for i, n in enumerate(loads)]
    curves[-1].peaks = [NS(freq_hz=1.35, amp_x=1.8), NS(freq_hz=1.5, amp_x=1.7)]
    ti = [(c.freq_hz[::2], c.amp_x[::2] * 1.01) for c in curves]      # HB / TI - 1 = 1/1.01 - 1
    co = [None] * len(curves)
    co[3] = (curves[3].freq_hz[1:3], curves[3].amp_x[1:3] * 0.98)
    co[7] = (curves[7].freq_hz[1:3], curves[7].amp_x[1:3])
    return curves, ti, co, plot_figure8(curves, ti=ti, cosim=co, xlim=(0.8, 1.7))


def test_every_series_has_its_own_colour_and_markers_over_lines():
    """Issue 19: the 20 N curve was grey beside the black stuck curve, and the markers lay under
    the lines.  No two curves share a colour, none is grey but the stuck one is black; every
    marker series is drawn above every line, the crosses above the circles."""
    from matplotlib.colors import to_rgb

    curves, ti, co, fig = _report_figure()
    ax = fig.axes[0]
    lines = [ln for ln in ax.get_lines() if ln.get_linestyle() != "None" and len(ln.get_xdata())]
    assert len(lines) == len(curves)
    cols = [to_rgb(ln.get_color()) for ln in lines]
    assert len(set(cols)) == len(cols)
    for ln, c in zip(lines[:-1], cols[:-1]):
        assert max(c) - min(c) > 0.15, (ln.get_label(), c)            # not a grey
    assert cols[-1] == (0.0, 0.0, 0.0)
    circles = [ln for ln in ax.get_lines() if ln.get_marker() == "o" and len(ln.get_xdata())]
    crosses = [ln for ln in ax.get_lines() if ln.get_marker() == "x" and len(ln.get_xdata())]
    assert len(circles) == len(curves) and len(crosses) == 2
    top_line = max(ln.get_zorder() for ln in lines)
    assert min(ln.get_zorder() for ln in circles) > top_line
    assert min(ln.get_zorder() for ln in crosses) > max(ln.get_zorder() for ln in circles)
    # coinciding curves show as nested stripes: each loaded curve wider than, and below, the one before
    loaded = lines[:-1]
    assert all(b.get_linewidth() > a.get_linewidth() and b.get_zorder() < a.get_zorder()
               for a, b in zip(loaded, loaded[1:]))
    # the data are the caller's
    np.testing.assert_array_equal(circles[3].get_ydata(), ti[3][1])


def test_zoom_and_deviation_panels():
    """Issue 19: the curves of 5-20 N hid under the stuck curve and the HB-TI gap of n = 2 N could
    not be seen.  A panel zoomed around the stuck curve's peaks (1.35, 1.5 Hz: half their span
    on each side) and a panel of each point's 100 (HB / point - 1) [%]."""
    curves, ti, co, fig = _report_figure()
    assert len(fig.axes) == 3
    zoom, dev = fig.axes[1], fig.axes[2]
    assert zoom.get_xlim() == pytest.approx((1.275, 1.575), rel=1e-12)
    assert dev.get_ylabel() == "HB / point - 1 [%]"
    circles = [ln for ln in dev.get_lines() if ln.get_marker() == "o"]
    crosses = [ln for ln in dev.get_lines() if ln.get_marker() == "x"]
    assert len(circles) == len(curves) and len(crosses) == 2
    for ln, c in zip(circles, curves):                       # TI points are on the HB grid
        np.testing.assert_allclose(ln.get_xdata(), c.freq_hz[::2], rtol=0, atol=0)
        np.testing.assert_allclose(ln.get_ydata(), 100.0 * (1.0 / 1.01 - 1.0), rtol=1e-12)
    np.testing.assert_allclose(crosses[0].get_ydata(), 100.0 * (1.0 / 0.98 - 1.0), rtol=1e-12)
    np.testing.assert_allclose(crosses[1].get_ydata(), 0.0, atol=1e-12)


def test_hb_deviation_between_grid_points_and_on_a_fold():
    # between grid points: linear along the branch; on a fold the branch nearest the point
    c = NS(freq_hz=np.array([1.0, 2.0, 3.0, 2.0, 1.0]), amp_x=np.array([1.0, 2.0, 3.0, 4.0, 5.0]))
    f, d = hb_deviation(c, ([1.5, 2.0, 2.5, 9.0], [4.4, 2.0, 3.4, 1.0]))
    np.testing.assert_array_equal(f, [1.5, 2.0, 2.5])         # 9 Hz is off the curve
    np.testing.assert_allclose(d, [100.0 * (4.5 / 4.4 - 1.0), 0.0, 100.0 * (3.5 / 3.4 - 1.0)], atol=1e-12)


def test_no_zoom_without_stuck_peaks_and_zoom_none():
    fig = plot_figure8([curve(2.0, 1.0)], peaks=True, title="t")
    assert len(fig.axes) == 1
    curves, ti, co, _ = _report_figure()
    assert zoom_band(curves) == pytest.approx((1.275, 1.575))
    assert len(plot_figure8(curves, ti=ti, zoom=None).axes) == 2
    assert len(plot_figure8(curves, zoom=(1.2, 1.3)).axes) == 2
