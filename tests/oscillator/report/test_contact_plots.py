"""Tests of the report's drawings of Figures 3-6 (``oscillator/report/contact_plots.py``).

What a reader of the report tripped over (issue 12, item 6), checked on the figures themselves:

* Figure 3(a) labels every transition it is given, numbered 1..m as the table numbers them;
* legends are readable where the page shows the figure: the page scales a PNG wider than
  ``FIGURE_WIDTH_PX`` down to it (``img { max-width: 100% }``), and every legend text must then
  be at least the axis-label size and at least 11 CSS px (the axis labels at 10 pt, 120 dpi:
  16.7 px before scaling);
* Figure 5's axes end where the computed regions end;
* Figure 6 draws nothing over ``b > a`` and has a labelled contour map with a colour bar beside
  each 3D view.
"""

from __future__ import annotations

import io
import re

import numpy as np
import pytest
from PIL import Image

import contact
from contact import plots
from oscillator.report.contact_plots import (TEXT_PT, contour_label_positions, label_groups, plot_diagram,
                                             plot_surface_maps, plot_trajectories, plot_transient)
from oscillator.report.html import FIGURE_WIDTH_PX
from oscillator.report.paper import FIGURE4_CASES

DPI = 120          # the report's (contact_figures._DPI)
MIN_PX = 11.0      # smallest legend text on the page [CSS px]


def _png_width(fig) -> int:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=DPI, bbox_inches="tight")
    return Image.open(io.BytesIO(buf.getvalue())).size[0]


def _legend_texts(fig):
    return [t for ax in fig.axes if ax.get_legend() for t in ax.get_legend().get_texts()]


def _check_legible(fig):
    scale = min(1.0, FIGURE_WIDTH_PX / _png_width(fig))
    texts = _legend_texts(fig)
    assert texts
    for t in texts:
        px = t.get_fontsize() * DPI / 72.0 * scale
        assert t.get_fontsize() >= TEXT_PT - 1 and px >= MIN_PX, (t.get_text(), t.get_fontsize(), scale)
    for ax in fig.axes:
        if ax.get_xlabel():
            assert ax.xaxis.label.get_fontsize() * DPI / 72.0 * scale >= MIN_PX
    return scale


@pytest.fixture(scope="module")
def transient():
    """The Figure 3 transient (a = 2, b = 0.5, 3 cycles at 360 samples): its path and transitions."""
    a, b, m, ncyc = 2.0, 0.5, 360, 3
    th = np.linspace(0.0, 2.0 * np.pi * ncyc, ncyc * m + 1)
    u = np.column_stack([a * np.cos(th), b * np.sin(th)])
    res = contact.Contact2D(k=1.0, mu=1.0, normal_load=1.0).simulate_path(u, f0=[0.0, 0.0])
    sl = res.slipping.copy()
    sl[0] = False
    edges = np.flatnonzero(sl[1:] != sl[:-1]) + 1
    trans = [(0.5 * (th[i - 1] + th[i]), "stick-to-slip" if sl[i] else "slip-to-stick") for i in edges]
    return th, res.f, sl, trans[:8], np.ones_like(th), a, b, ncyc


def test_label_groups():
    pts = np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 0.05], [0.0, 1.2], [0.99, 0.0]])
    assert label_groups(pts) == [[0, 2, 4], [1], [3]]
    assert label_groups(np.empty((0, 2))) == []


def test_figure3_labels_every_transition_of_the_table(transient):
    """Issue 12: theta_1..theta_4 were labelled while the table listed 8.  Every number 1..8
    appears in exactly one label, and labels join only transitions at one point of the circle."""
    th, f, sl, trans, dev, a, b, ncyc = transient
    assert len(trans) == 8
    fig = plot_transient(th, f, sl, trans, dev, a, b, ncyc)
    ax = fig.axes[0]
    labels = [t.get_text() for t in ax.texts]
    numbers = [int(k) for s in labels for k in re.findall(r"\\theta_\{(\d+)\}", s)]
    assert sorted(numbers) == list(range(1, 9))
    markers = [ln for ln in ax.lines if ln.get_marker() in ("o", "s") and len(ln.get_xdata()) == 1
               and ln.get_markerfacecolor() == "white"]
    assert len(markers) == 8
    # joined labels: transitions of one label lie within 0.1 of each other (steady-state repeats)
    pos = {k + 1: np.array([np.interp(t, th, f[:, 0]), np.interp(t, th, f[:, 1])])
           for k, (t, _) in enumerate(trans)}
    for s in labels:
        ks = [int(k) for k in re.findall(r"\\theta_\{(\d+)\}", s)]
        assert all(np.hypot(*(pos[k] - pos[ks[0]])) < 0.1 for k in ks)
    _check_legible(fig)


def test_figure4_legends_readable_at_page_width():
    """Issue 12: the legends were 8 pt in a 1918 px PNG shown 1086 px wide (7.5 px on the page)."""
    fig = plot_trajectories([(label, contact.steady_state(a, b)) for label, a, b in FIGURE4_CASES])
    assert len(_legend_texts(fig)) == 1 + 6 + 1         # stick | slip, stick, 4 transitions | slip
    assert _check_legible(fig) > 0.8


def test_figure5_axes_end_with_the_regions():
    """Issue 12: the axes ran to 1.05 a_max, past the coloured regions (a white strip)."""
    a = 1.0 + 3.0 * (np.arange(1, 13) / 12) ** 2
    bc = np.array([contact.full_slip_boundary(x) for x in a])
    fig = plot_diagram(a, bc)
    ax = fig.axes[0]
    assert ax.get_xlim() == (0.0, a[-1]) and ax.get_ylim() == (0.0, a[-1])
    xmax = max(p.vertices[:, 0].max() for c in ax.collections for p in c.get_paths())
    assert xmax == pytest.approx(a[-1], rel=0, abs=1e-12)
    _check_legible(fig)


@pytest.fixture(scope="module")
def fig6():
    grid = plots.surface_grid(amax=4.0, n=21, method="auto")
    return grid, plot_surface_maps(grid, b_crit=contact.full_slip_boundary_table)


def test_figure6_draws_only_the_triangle(fig6):
    """Issue 12: every 3D box showed its empty half b > a.  No surface vertex, filled contour or
    pane lies over b > a: the panes are transparent, the box grid is off."""
    grid, fig = fig6
    three_d = [ax for ax in fig.axes if ax.name == "3d"]
    assert len(three_d) == 4
    for ax in three_d:
        for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
            assert axis.pane.get_facecolor()[3] == 0.0 and axis.pane.get_edgecolor()[3] == 0.0
        assert ax.lines
        for ln in ax.lines:                              # curves and the floor's triangle
            x, y, _ = ln.get_data_3d()
            assert np.all(np.asarray(y) <= np.asarray(x) + 1e-9)
    maps = [ax for ax in fig.axes if ax.name != "3d" and ax.get_label() != "<colorbar>"]
    assert len(maps) == 4
    for ax in maps:
        filled = [c for c in ax.collections if getattr(c, "filled", False)]
        assert filled
        for c in filled:
            for p in c.get_paths():
                if len(p.vertices):
                    assert np.all(p.vertices[:, 1] <= p.vertices[:, 0] + 1e-9)
        assert len(ax.texts) >= 4                        # contour labels (+ the b > a note)


def test_figure6_has_a_colorbar_per_map_and_readable_legend(fig6):
    grid, fig = fig6
    bars = [ax for ax in fig.axes if ax.get_label() == "<colorbar>"]
    assert len(bars) == 4
    _check_legible(fig)


def _renderer(fig):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    return FigureCanvasAgg(fig).get_renderer()


def test_figure6_axes_colour_bars_labelled_and_3d_text_readable(fig6):
    """Issue 19: the 3D views had no z label and small text, the colour bars no label.  Every 3D
    view labels a, b and its function; every colour bar names its function; the 3D views' tick
    and axis labels are at least 14 CSS px where the page shows the figure (about the report's
    table text, 0.9 em of the 16 px body)."""
    grid, fig = fig6
    scale = min(1.0, FIGURE_WIDTH_PX / _png_width(fig))
    three_d = [ax for ax in fig.axes if ax.name == "3d"]
    bars = [ax for ax in fig.axes if ax.get_label() == "<colorbar>"]
    symbols = ["f_s^{u}", "f_c^{u}", "f_s^{v}", "f_c^{v}"]
    for ax, sym in zip(three_d, symbols):
        assert ax.get_xlabel() == "$a$" and ax.get_ylabel() == "$b$"
        assert sym in ax.get_zlabel() and "[-]" in ax.get_zlabel()
        texts = [ax.xaxis.label, ax.yaxis.label, ax.zaxis.label]
        texts += [t for axis in (ax.xaxis, ax.yaxis, ax.zaxis) for t in axis.get_ticklabels()]
        for t in texts:
            assert t.get_fontsize() * DPI / 72.0 * scale >= 14.0, (t.get_text(), t.get_fontsize(), scale)
    for bar, sym in zip(bars, symbols):
        lab = bar.get_ylabel()
        assert sym in lab and "[-]" in lab


def test_figure6_contour_labels_clear_of_the_a1_line(fig6):
    """Issue 19: contour labels sat over the dashed a = 1 line.  No label's box (as drawn)
    crosses that line, and each map still labels several of its contours."""
    grid, fig = fig6
    rend = _renderer(fig)
    maps = [ax for ax in fig.axes if ax.name != "3d" and ax.get_label() != "<colorbar>"]
    for ax in maps:
        dashed = [ln for ln in ax.lines if ln.get_label().startswith("$a = 1$")]
        assert len(dashed) == 1
        (x0, y0), (x1, y1) = ax.transData.transform(np.column_stack(dashed[0].get_data()))
        labels = [t for t in ax.texts if re.fullmatch(r"[0-9.e+-]+", t.get_text())]
        assert len(labels) >= 3
        for t in labels:
            bb = t.get_window_extent(rend)
            assert not (bb.x0 <= x0 <= bb.x1 and bb.y0 <= max(y0, y1) and bb.y1 >= min(y0, y1)), \
                (t.get_text(), t.get_position())


def test_contour_label_positions():
    # the vertex farthest from the lines; None when every vertex is too close
    line = np.array([[1.0, 0.0], [1.0, 1.0]])
    paths = [np.array([[0.9, 0.5], [1.0, 0.5], [2.0, 0.5]]), np.array([[1.01, 0.2], [0.99, 0.8]])]
    assert contour_label_positions(paths, [line], 0.5) == [(2.0, 0.5), None]
