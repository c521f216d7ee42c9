"""Tests of the one Figure 8 plotter (``oscillator/report/figures.py``)."""

from __future__ import annotations

from types import SimpleNamespace as NS

import numpy as np
from matplotlib.figure import Figure

from oscillator.report.figures import REPORT_TITLE, curve_label, plot_figure8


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
