"""Figure 8 of the paper: the x-amplitude frequency responses, with the points that check them.

:func:`plot_figure8` is the one Figure 8 plotter: the report (``figure8.png``, with time
integration and co-simulation points from the validation sweep) and ``frictionfmu frf --plot``
(with the ``--validate`` points and the refined peaks) both draw with it.  It returns a bare
:class:`matplotlib.figure.Figure` (no pyplot, no global state); matplotlib is imported only when
it is called.
"""

from __future__ import annotations

from typing import Any, Optional, Sequence, Tuple

import numpy as np

__all__ = ["plot_figure8", "curve_label", "REPORT_TITLE"]

#: Title of the report's Figure 8.
REPORT_TITLE = ("Figure 8: resonant response of the Table 1 oscillator\n"
                "lines: single-term harmonic balance; o: time integration; x: FMU co-simulation")

#: ``(freq_hz [Hz], amp_x [m])`` of the markers of one curve.
Points = Tuple[Sequence[float], Sequence[float]]


def curve_label(normal_load: Any) -> str:
    """Legend entry of a curve: ``"fully stuck"``, ``"n = 5 N"``, or ``"n = 2, 1 N"`` for a set of
    contacts (multi-harmonic balance with a model file)."""
    if isinstance(normal_load, str) and normal_load == "stuck":
        return "fully stuck"
    if isinstance(normal_load, (list, tuple, np.ndarray)):
        return "n = " + ", ".join(str(x) if isinstance(x, str) else f"{float(x):g}" for x in normal_load) + " N"
    return f"n = {float(normal_load):g} N"


def plot_figure8(curves: Sequence, *, ti: Optional[Sequence[Optional[Points]]] = None,
                 cosim: Optional[Sequence[Optional[Points]]] = None, peaks: bool = False,
                 title: str = REPORT_TITLE, xlim: Optional[Tuple[float, float]] = None):
    """Draw the x-amplitude frequency responses (Figure 8).

    Parameters
    ----------
    curves : sequence of FRFResult or MHBResult
        One per normal load (``freq_hz``, ``amp_x`` [m], ``normal_load``, ``peaks``), drawn as
        lines in branch order; the fully stuck one black and dashed.
    ti, cosim : sequence, optional
        Per curve ``(freq_hz, amp_x)`` or ``None``: time-integration points (circles) and
        co-simulation points (crosses) in the colour of their curve.
    peaks : bool
        Mark the refined peaks with black dots.
    title : str
    xlim : (float, float), optional
        Frequency range [Hz] of the axes.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib import colormaps
    from matplotlib.figure import Figure

    fig = Figure(figsize=(9.0, 6.0))
    ax = fig.add_subplot(1, 1, 1)
    cmap = colormaps["tab10"]
    for i, r in enumerate(curves):
        n = r.normal_load
        stuck = isinstance(n, str) and n == "stuck"
        col = "black" if stuck else cmap(i % 10)
        ax.plot(r.freq_hz, r.amp_x, lw=1.2, label=curve_label(n), color=col, ls="--" if stuck else "-")
        p = ti[i] if ti else None
        if p is not None:
            ax.plot(p[0], p[1], ls="none", marker="o", ms=4, mfc="none", mec=col)
        p = cosim[i] if cosim else None
        if p is not None:
            ax.plot(p[0], p[1], ls="none", marker="x", ms=6, color=col)
        if peaks:
            for pk in r.peaks:
                ax.plot([pk.freq_hz], [pk.amp_x], "k.", ms=3)
    if ti:
        ax.plot([], [], "ko", mfc="none", ms=4, label="time integration")
    if cosim:
        ax.plot([], [], "kx", ms=6, label="FMU co-simulation")
    ax.set_xlabel("excitation frequency [Hz]")
    ax.set_ylabel("x amplitude (fundamental) [m]")
    ax.set_title(title)
    if xlim is not None:
        ax.set_xlim(*xlim)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, ncol=2)
    return fig
