"""Figure 8 of the paper: the x-amplitude frequency responses, with the points that check them.

:func:`plot_figure8` is the one Figure 8 plotter: the report (``figure8.png``, with time
integration and co-simulation points from the validation sweep) and ``frictionfmu frf --plot``
(with the ``--validate`` points and the refined peaks) both draw with it.  It returns a bare
:class:`matplotlib.figure.Figure` (no pyplot, no global state); matplotlib is imported only when
it is called.

Every series stays distinguishable (issue 19): one colour per curve, none grey (the fully stuck
curve is the only black one, thin and dashed over the others, which show through its gaps);
the markers are drawn above every line, the co-simulation crosses above the time-integration
circles.  Below the full band, a panel zoomed on the band where the curves of the higher loads
leave the fully stuck one (around its peaks, :func:`zoom_band`) and a panel of the deviation of
the harmonic balance from each marker, ``100 (HB / point - 1)`` [%] (:func:`hb_deviation`, the
``rel_dev`` of :mod:`oscillator.report.compare` in percent), where curves that coincide on the
full band, and the expected disagreements, separate.
"""

from __future__ import annotations

from typing import Any, Optional, Sequence, Tuple, Union

import numpy as np

__all__ = ["plot_figure8", "curve_label", "hb_deviation", "zoom_band", "REPORT_TITLE"]

#: Title of the report's Figure 8.
REPORT_TITLE = ("Figure 8: resonant response of the Table 1 oscillator\n"
                "lines: single-term harmonic balance; o: time integration; x: FMU co-simulation")

#: ``(freq_hz [Hz], amp_x [m])`` of the markers of one curve.
Points = Tuple[Sequence[float], Sequence[float]]

#: Colours of the curves other than the fully stuck one (black): matplotlib's ``tab10`` and then
#: ``tab20``'s light tones, without their greys.
_COLOURS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown", "tab:pink",
            "tab:olive", "tab:cyan", "#aec7e8", "#ffbb78", "#98df8a", "#ff9896", "#c5b0d5", "#c49c94",
            "#f7b6d2", "#dbdb8d", "#9edae5")
#: Drawing order: curves, the fully stuck curve over them, then the circles and the crosses.
Z_LINE, Z_STUCK, Z_TI, Z_COSIM, Z_PEAK = 2.0, 2.5, 3.0, 4.0, 5.0


def curve_label(normal_load: Any) -> str:
    """Legend entry of a curve: ``"fully stuck"``, ``"n = 5 N"``, or ``"n = 2, 1 N"`` for a set of
    contacts (multi-harmonic balance with a model file)."""
    if isinstance(normal_load, str) and normal_load == "stuck":
        return "fully stuck"
    if isinstance(normal_load, (list, tuple, np.ndarray)):
        return "n = " + ", ".join(str(x) if isinstance(x, str) else f"{float(x):g}" for x in normal_load) + " N"
    return f"n = {float(normal_load):g} N"


def _palette(curves) -> list:
    """One colour per curve, no two alike: black for the fully stuck curve, the others from
    :data:`_COLOURS` (qualitative, without greys, so no curve can be mistaken for the stuck one)."""
    out, k = [], 0
    for r in curves:
        if _is_stuck(r.normal_load):
            out.append("black")
        else:
            out.append(_COLOURS[k % len(_COLOURS)])
            k += 1
    return out


def _is_stuck(n: Any) -> bool:
    return isinstance(n, str) and n == "stuck"


def hb_deviation(curve, points: Points) -> Tuple[np.ndarray, np.ndarray]:
    """``(freq_hz, 100 (HB / point - 1))`` [Hz, %] of the markers ``points`` of one curve.

    The harmonic-balance amplitude at a marker's frequency is interpolated along the curve in
    branch order (exact on the curve's grid); on a folded part, of the several branches the
    one nearest the marker (the choice of :func:`oscillator.report.compare.compare_frf_ti`).
    Markers outside the curve, or with a zero amplitude, are left out.
    """
    f0 = np.asarray(curve.freq_hz, dtype=float)
    a0 = np.asarray(curve.amp_x, dtype=float)
    pf = np.asarray(points[0], dtype=float)
    pa = np.asarray(points[1], dtype=float)
    fs, ds = [], []
    if f0.size == 0:
        return np.array(fs), np.array(ds)
    lo, hi = f0[:-1], f0[1:]
    for f, a in zip(pf, pa):
        cand = a0[np.abs(f0 - f) <= 1e-9 * max(1.0, abs(f))]
        seg = np.flatnonzero((lo - f) * (hi - f) < 0.0)
        t = (f - lo[seg]) / (hi[seg] - lo[seg])
        cand = np.concatenate([cand, a0[seg] + t * (a0[seg + 1] - a0[seg])])
        cand = cand[np.isfinite(cand)]
        if cand.size and np.isfinite(a) and a != 0.0:
            fs.append(f)
            ds.append(100.0 * (cand[np.argmin(np.abs(cand - a))] / a - 1.0))
    return np.array(fs), np.array(ds)


def zoom_band(curves: Sequence) -> Optional[Tuple[float, float]]:
    """Frequency band [Hz] of the zoomed panel: around the refined peaks of the fully stuck curve,
    where the curves of the higher loads leave it (Table 1: 1.28-1.57 Hz), extended on each
    side by half the span of the peaks (by 5 % of the frequency with one peak); ``None``
    without a fully stuck curve with peaks."""
    for r in curves:
        if _is_stuck(r.normal_load) and r.peaks:
            pf = [float(p.freq_hz) for p in r.peaks]
            lo, hi = min(pf), max(pf)
            d = 0.5 * (hi - lo) if hi > lo else 0.05 * hi
            return lo - d, hi + d
    return None


def _widths(curves) -> list:
    """Line width [pt] of each curve: the k-th of the list (the fully stuck one left out)
    ``1.2 + 0.65 k``, and it lies above the curves after it, so curves that coincide (the higher
    loads, stuck over part of the band) show as nested stripes."""
    loaded = [i for i, r in enumerate(curves) if not _is_stuck(r.normal_load)]
    w = [1.1] * len(curves)
    for k, i in enumerate(loaded):
        w[i] = 1.2 + 0.65 * k
    return w


def _draw(ax, curves, cols, ti, cosim, peaks: bool, legend: bool) -> None:
    """The curves and their markers of Figure 8 on ``ax``."""
    widths = _widths(curves)
    for i, r in enumerate(curves):
        n = r.normal_load
        stuck = _is_stuck(n)
        col = cols[i]
        if stuck:
            ax.plot(r.freq_hz, r.amp_x, lw=1.1, color=col, ls=(0, (3.0, 3.0)), zorder=Z_STUCK,
                    label=curve_label(n) if legend else None)
        else:
            st = getattr(r, "stable", None)
            f, a = r.freq_hz, r.amp_x
            if st is not None and not st.all():
                unst = ~st[:-1] & ~st[1:]  # a segment between two unstable points: dashed
                f, a = _runs(r.freq_hz, r.amp_x, ~unst)
                fu, au = _runs(r.freq_hz, r.amp_x, unst)
                ax.plot(fu, au, lw=widths[i], color=col, ls=(0, (4.0, 2.0)), zorder=Z_LINE - 0.01 * i)
            ax.plot(f, a, lw=widths[i], color=col, zorder=Z_LINE - 0.01 * i,
                    label=curve_label(n) if legend else None)
        p = ti[i] if ti else None
        if p is not None:
            ax.plot(p[0], p[1], ls="none", marker="o", ms=5, mew=1.2, mfc="none", mec=col, zorder=Z_TI)
        p = cosim[i] if cosim else None
        if p is not None:
            ax.plot(p[0], p[1], ls="none", marker="x", ms=8, mew=1.6, color=col, zorder=Z_COSIM)
        if peaks:
            for pk in r.peaks:
                ax.plot([pk.freq_hz], [pk.amp_x], "k.", ms=3, zorder=Z_PEAK)
    ax.grid(alpha=0.3)


def _runs(f, a, seg):
    """The segments ``i -> i + 1`` with ``seg[i]`` as one polyline, runs separated by NaN."""
    xs, ys = [], []
    i, n = 0, len(seg)
    while i < n:
        if not seg[i]:
            i += 1
            continue
        j = i
        while j < n and seg[j]:
            j += 1
        xs += list(f[i:j + 1]) + [np.nan]
        ys += list(a[i:j + 1]) + [np.nan]
        i = j
    return np.array(xs, dtype=float), np.array(ys, dtype=float)


def _zoom_ylim(curves, ti, cosim, band) -> Optional[Tuple[float, float]]:
    vals = []
    for i, r in enumerate(curves):
        series = [(r.freq_hz, r.amp_x)] + [s[i] for s in (ti, cosim) if s and s[i] is not None]
        for f, a in series:
            f, a = np.asarray(f, dtype=float), np.asarray(a, dtype=float)
            sel = (f >= band[0]) & (f <= band[1]) & np.isfinite(a)
            vals.extend(a[sel].tolist())
    if not vals:
        return None
    lo, hi = min(vals), max(vals)
    pad = 0.05 * (hi - lo) if hi > lo else 0.05 * abs(hi) + 1e-12
    return lo - pad, hi + pad


def _deviation(ax, curves, cols, ti, cosim) -> None:
    """Panel: ``100 (HB / point - 1)`` of every marker."""
    ax.axhline(0.0, color="0.5", lw=0.8, zorder=1)
    for i, r in enumerate(curves):
        for pts, marker, ms, mew, z, fill in ((ti[i] if ti else None, "o", 5, 1.2, Z_TI, "none"),
                                               (cosim[i] if cosim else None, "x", 8, 1.6, Z_COSIM, None)):
            if pts is None:
                continue
            f, d = hb_deviation(r, pts)
            kw = {"mfc": fill} if fill else {}
            ax.plot(f, d, ls="-" if marker == "o" else "none", lw=0.8, marker=marker, ms=ms, mew=mew,
                    color=cols[i], mec=cols[i], zorder=z, **kw)
    ax.set_xlabel("excitation frequency [Hz]")
    ax.set_ylabel("HB / point - 1 [%]")
    ax.set_title("(c) harmonic balance against the points", fontsize=10)
    ax.grid(alpha=0.3)


def plot_figure8(curves: Sequence, *, ti: Optional[Sequence[Optional[Points]]] = None,
                 cosim: Optional[Sequence[Optional[Points]]] = None, peaks: bool = False,
                 title: str = REPORT_TITLE, xlim: Optional[Tuple[float, float]] = None,
                 zoom: Union[str, None, Tuple[float, float]] = "auto"):
    """Draw the x-amplitude frequency responses (Figure 8).

    Parameters
    ----------
    curves : sequence of FRFResult or MHBResult
        One per normal load (``freq_hz``, ``amp_x`` [m], ``normal_load``, ``peaks``), drawn as
        lines in branch order, each in its own colour; the fully stuck one black, thin and
        dashed, over the others.  A curve with Hill stability (``MHBResult.stable``) has its
        unstable segments (between two unstable points) dashed.
    ti, cosim : sequence, optional
        Per curve ``(freq_hz, amp_x)`` or ``None``: time-integration points (circles) and
        co-simulation points (crosses) in the colour of their curve, above the lines.  With
        either, a panel (c) shows each point's ``100 (HB / point - 1)`` [%].
    peaks : bool
        Mark the refined peaks with black dots.
    title : str
        Title of the full-band panel (the first axes).
    xlim : (float, float), optional
        Frequency range [Hz] of the full-band panel.
    zoom : "auto", (float, float) or None
        Frequency band [Hz] of the zoomed panel (b): ``"auto"`` is :func:`zoom_band` (no panel
        without a fully stuck curve with peaks), ``None`` draws no zoomed panel.

    Returns
    -------
    matplotlib.figure.Figure
        Axes in order: the full band, then the zoomed panel and the deviation panel when drawn.
    """
    from matplotlib.figure import Figure

    band = zoom_band(curves) if isinstance(zoom, str) and zoom == "auto" else zoom
    with_dev = bool(ti and any(p is not None for p in ti)) or bool(cosim and any(p is not None for p in cosim))
    cols = _palette(curves)
    below = int(band is not None) + int(with_dev)
    fig = Figure(figsize=(9.0, 9.5 if below else 6.0))
    if below:
        gs = fig.add_gridspec(2, below, height_ratios=[1.7, 1.0], hspace=0.32, wspace=0.25)
        ax = fig.add_subplot(gs[0, :])
    else:
        ax = fig.add_subplot(1, 1, 1)
    _draw(ax, curves, cols, ti, cosim, peaks, legend=True)
    if ti:
        ax.plot([], [], "ko", mfc="none", ms=5, label="time integration")
    if cosim:
        ax.plot([], [], "kx", ms=8, mew=1.6, label="FMU co-simulation")
    if any(getattr(r, "stable", None) is not None and not r.stable.all() for r in curves):
        ax.plot([], [], color="k", ls=(0, (4.0, 2.0)), label="unstable (Hill)")
    ax.set_xlabel("excitation frequency [Hz]")
    ax.set_ylabel("x amplitude (fundamental) [m]")
    ax.set_title(title)
    if xlim is not None:
        ax.set_xlim(*xlim)
    ax.legend(fontsize=8, ncol=2)
    col = 0
    if band is not None:
        zx = fig.add_subplot(gs[1, col])
        col += 1
        _draw(zx, curves, cols, ti, cosim, peaks, legend=False)
        zx.set_xlim(*band)
        ylim = _zoom_ylim(curves, ti, cosim, band)
        if ylim is not None:
            zx.set_ylim(*ylim)
        zx.set_xlabel("excitation frequency [Hz]")
        zx.set_ylabel("x amplitude [m]")
        zx.set_title(f"(b) zoom: {band[0]:.3g}-{band[1]:.3g} Hz", fontsize=10)
    if with_dev:
        _deviation(fig.add_subplot(gs[1, col]), curves, cols, ti, cosim)
    return fig
