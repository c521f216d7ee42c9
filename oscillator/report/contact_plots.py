"""The drawings of Figures 3-6 in the report (:mod:`oscillator.report.contact_figures` computes).

Each function returns a bare :class:`matplotlib.figure.Figure` (no pyplot, no global state),
sized for the report page: shown at most :data:`oscillator.report.html.FIGURE_WIDTH_PX` wide, a
figure of ``w`` inches saved at ``dpi`` is scaled by ``min(1, FIGURE_WIDTH_PX / (w dpi))``, so
the figures are a little wider than the page at most, and legends, labels and annotations use
the axis-label size (:data:`TEXT_PT`), never less.

* :func:`plot_transient` (Figure 3): the force from zero to the steady state, every transition
  of the table marked and labelled with its number; transitions at the same point of the circle
  share one label (``theta_4, theta_8``).
* :func:`plot_trajectories` (Figure 4): :func:`contact.plots.plot_trajectory` of each case, with
  its legend below the panel at the axis-label size.
* :func:`plot_diagram` (Figure 5): :func:`contact.plots.plot_stick_slip_diagram` with the axes
  ending where the computed regions end.
* :func:`plot_surface_maps` (Figure 6): for each describing function, the 3D surface over the
  triangle ``0 <= b <= a <= amax`` only (no box panes or grid over the empty half ``b > a``),
  its three axes labelled, and beside it a contour map (labelled contours, a labelled colour
  bar) with the regime boundaries; each contour label is placed on its contour where it is
  farthest from the boundaries drawn on the map (:func:`contour_label_positions`), so none sits
  on the dashed ``a = 1`` line.
"""

from __future__ import annotations

import math
from typing import Callable, List, Mapping, Optional, Sequence, Tuple

import numpy as np

from contact import plots
from contact.closed_forms import closed_form_1d, closed_form_circle

__all__ = ["plot_transient", "plot_trajectories", "plot_diagram", "plot_surface_maps", "label_groups",
           "contour_label_positions", "TEXT_PT"]

#: Size of every text of the report's contact figures [pt]: matplotlib's axis-label size.
TEXT_PT = 10.0

#: The symbol of each describing function (z axis of the 3D views, colour bars).
_SYMBOLS = {"fs_u": "$\\bar f_s^{u}$", "fc_u": "$\\bar f_c^{u}$", "fs_v": "$\\bar f_s^{v}$",
            "fc_v": "$\\bar f_c^{v}$"}
_TITLES = {"fs_u": "(a) spring resistance " + _SYMBOLS["fs_u"], "fc_u": "(b) friction damping " + _SYMBOLS["fc_u"],
           "fs_v": "(c) spring resistance " + _SYMBOLS["fs_v"], "fc_v": "(d) friction damping " + _SYMBOLS["fc_v"]}


def _figure(figsize):
    from matplotlib.figure import Figure as MplFigure  # lazy: matplotlib only when drawing
    return MplFigure(figsize=figsize)


# --------------------------------------------------------------- Figure 3
def label_groups(points: np.ndarray, tol: float = 0.1) -> List[List[int]]:
    """Indices of ``points`` (shape (m, 2)) grouped by position: each point joins the first group
    whose first point is closer than ``tol``; groups and members in order of first index."""
    pts = np.asarray(points, dtype=float)
    groups: List[List[int]] = []
    for k, p in enumerate(pts):
        for g in groups:
            if math.hypot(*(pts[g[0]] - p)) < tol:
                g.append(k)
                break
        else:
            groups.append([k])
    return groups


def plot_transient(theta: np.ndarray, f: np.ndarray, slipping: np.ndarray,
                   transitions: Sequence[Tuple[float, str]], dev: np.ndarray, a: float, b: float,
                   ncyc: int):
    """Figure 3: (a) the force path from zero force, (b) its distance from the steady state.

    Parameters
    ----------
    theta : ndarray, shape (m,)
        Phase of each sample [rad].
    f : ndarray, shape (m, 2)
        Dimensionless force.
    slipping : ndarray of bool, shape (m,)
        Slip state of each sample.
    transitions : sequence of (float, str)
        ``(theta [rad], kind)`` of the transitions to mark and label, numbered 1, 2, ... as in
        the report's table (``kind``: ``"stick-to-slip"`` or ``"slip-to-stick"``).
    dev : ndarray, shape (m,)
        ``|f - f_steady|``.
    a, b : float
        The ellipse [-].
    ncyc : int
        Cycles drawn.
    """
    fig = _figure((13.0, 5.8))
    ax = fig.add_subplot(1, 2, 1)
    phi = np.linspace(0.0, 2.0 * np.pi, 361)
    ax.plot(np.cos(phi), np.sin(phi), color="0.6", lw=0.8, ls="--")
    ax.axhline(0.0, color="0.85", lw=0.6, zorder=0)
    ax.axvline(0.0, color="0.85", lw=0.6, zorder=0)
    first = {True: True, False: True}
    edges = np.flatnonzero(slipping[1:] != slipping[:-1]) + 1
    e = np.concatenate(([0], edges, [len(theta)]))
    for s, t in zip(e[:-1], e[1:]):
        sl = bool(slipping[s])
        seg = f[max(s - 1, 0):t]
        ax.plot(seg[:, 0], seg[:, 1], color="tab:red" if sl else "tab:blue", lw=3.0 if sl else 1.0,
                label=("slip" if sl else "stick") if first[sl] else None, zorder=3 if sl else 2)
        first[sl] = False
    ax.plot(0.0, 0.0, "ko", ms=5, zorder=5, label="start: stuck, $\\bar f = 0$")
    pts = np.array([[np.interp(t, theta, f[:, 0]), np.interp(t, theta, f[:, 1])] for t, _ in transitions])
    for p, (_, kind) in zip(pts, transitions):
        ax.plot(*p, marker="o" if kind == "stick-to-slip" else "s", ms=6, mfc="white", mec="k",
                ls="none", zorder=6)
    for g in label_groups(pts.reshape(-1, 2)):
        p = pts[g].mean(axis=0)
        r = math.hypot(*p)
        q = p / r * 1.1 if r > 0 else p
        ha = "left" if q[0] > 0.3 else "right" if q[0] < -0.3 else "center"
        ax.annotate(", ".join(f"$\\theta_{{{k + 1}}}$" for k in g), q, ha=ha, va="center",
                    fontsize=TEXT_PT + 1, zorder=6)
    ax.plot([], [], marker="o", mfc="white", mec="k", ls="none", label="stick-to-slip")
    ax.plot([], [], marker="s", mfc="white", mec="k", ls="none", label="slip-to-stick")
    ax.set_xlim(-1.55, 1.55)
    ax.set_ylim(-1.35, 1.35)
    ax.set_aspect("equal")
    ax.set_xlabel("$\\bar f^{u}$")
    ax.set_ylabel("$\\bar f^{v}$")
    ax.set_title(f"(a) force from zero, a = {a:g}, b = {b:g}, {ncyc} cycles;\n"
                 f"$\\theta_k$: transition k of the table", fontsize=TEXT_PT)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=3, fontsize=TEXT_PT)
    ax2 = fig.add_subplot(1, 2, 2)
    ax2.semilogy(theta / (2.0 * np.pi), np.maximum(dev, 1e-16), color="tab:purple", lw=1.0)
    ax2.set_xlabel("cycles $\\theta / 2\\pi$")
    ax2.set_ylabel("$|\\bar f(\\theta) - \\bar f_{steady}(\\theta)|$")
    ax2.set_title("(b) distance from the steady state\n(fixed point of the half-cycle map)",
                  fontsize=TEXT_PT)
    ax2.grid(True, which="both", alpha=0.3)
    fig.suptitle("Figure 3: friction force by state-by-state simulation")
    return fig


# --------------------------------------------------------------- Figure 4
def plot_trajectories(states: Sequence[Tuple[str, object]]):
    """Figure 4: :func:`contact.plots.plot_trajectory` of each ``(label, steady_state)``, one panel
    each, the legend below the panel and every text at :data:`TEXT_PT` or larger."""
    fig = _figure((12.5, 4.9))
    for i, (label, ss) in enumerate(states):
        ax = fig.add_subplot(1, len(states), i + 1)
        plots.plot_trajectory(ss, ax=ax)
        leg = ax.get_legend()
        if leg is not None:  # below the axes, so the panels do not overlap
            leg.remove()
            ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.17), fontsize=TEXT_PT, ncol=1)
        for t in ax.texts:  # the "theta = 0" annotation is drawn at 8 pt, beside theta_1
            if t.get_text() == "$\\theta=0$":
                t.xyann = (-6.0, -16.0)
                t.set_horizontalalignment("right")
            t.set_fontsize(max(t.get_fontsize(), TEXT_PT))
        ax.set_title(f"{label}\n{ax.get_title()}", fontsize=TEXT_PT)
    fig.suptitle("Figure 4: three types of steady-state friction force trajectory")
    fig.subplots_adjust(top=0.83, wspace=0.3)
    return fig


# --------------------------------------------------------------- Figure 5
def plot_diagram(a_grid: np.ndarray, b_crit: np.ndarray):
    """Figure 5: the stick-slip diagram on ``0 <= a, b <= a_grid[-1]``: the axes end where the
    computed regions end (no strip beyond the last ``a``)."""
    fig = _figure((6.0, 6.0))
    ax = fig.add_subplot(1, 1, 1)
    plots.plot_stick_slip_diagram(a_grid, b_crit, ax=ax)
    amax = float(a_grid[-1])
    ax.set_xlim(0.0, amax)
    ax.set_ylim(0.0, amax)
    leg = ax.get_legend()
    if leg is not None:
        leg.remove()
        ax.legend(loc="upper left", fontsize=TEXT_PT, framealpha=0.95)
    ax.set_title("Figure 5: stick-slip diagram of elliptical motion")
    return fig


# --------------------------------------------------------------- Figure 6
def _closed_curves(key: str, ac: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """The closed forms on ``b = 0`` (eqs. 28-29) and ``b = a`` (eqs. 22-23) of field ``key``."""
    fs1, fc1 = closed_form_1d(ac)
    fsc, fcc = closed_form_circle(ac)
    zero = np.zeros_like(ac)
    return {"fs_u": (fs1, fsc), "fc_u": (fc1, fcc), "fs_v": (zero, fsc), "fc_v": (zero, fcc)}[key]


def _surface(ax, A, B, Z, key: str, amax: float, ac: np.ndarray) -> None:
    """The 3D view of one function over the triangle ``0 <= b <= a`` only."""
    from matplotlib.ticker import MaxNLocator  # lazy: matplotlib only when drawing

    ax.plot_surface(A, B, np.ma.masked_invalid(Z), cmap="viridis", linewidth=0.15, edgecolor="0.4",
                    alpha=0.9, rstride=2, cstride=2, antialiased=True)
    one_d, circ = _closed_curves(key, ac)
    ax.plot(ac, np.zeros_like(ac), one_d, color="k", lw=2.0)
    ax.plot(ac, ac, circ, color="tab:red", lw=2.0)
    z0 = 0.0
    for x in np.arange(0.0, amax + 1e-9, 1.0):  # the floor: the triangle and its grid lines
        ax.plot([x, x], [0.0, x], [z0, z0], color="0.75", lw=0.6)
        ax.plot([x, amax], [x, x], [z0, z0], color="0.75", lw=0.6)
    ax.plot([0.0, amax, amax, 0.0], [0.0, 0.0, amax, 0.0], [z0] * 4, color="0.3", lw=1.0)
    for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
        axis.set_pane_color((1.0, 1.0, 1.0, 0.0))
    ax.grid(False)
    ax.set_xlim(0.0, amax)
    ax.set_ylim(0.0, amax)
    ax.set_xlabel("$a$", fontsize=TEXT_PT + 2)
    ax.set_ylabel("$b$", fontsize=TEXT_PT + 2)
    ax.set_zlabel(_SYMBOLS[key] + " [-]", fontsize=TEXT_PT + 2, labelpad=8)
    ticks = np.arange(0.0, amax + 1e-9, 1.0)
    ax.set_xticks(ticks)
    ax.set_yticks(ticks)
    ax.zaxis.set_major_locator(MaxNLocator(nbins=5))
    ax.tick_params(labelsize=TEXT_PT)
    ax.set_title(_TITLES[key] + ": 3D view", fontsize=TEXT_PT + 1)
    ax.view_init(elev=28, azim=-60)


def _distance(p: np.ndarray, line: np.ndarray) -> np.ndarray:
    """Distance of each point ``p`` (shape (m, 2)) from the polyline ``line`` (shape (k, 2))."""
    a, b = line[:-1], line[1:]
    d = b - a
    L2 = np.maximum(np.einsum("ij,ij->i", d, d), 1e-300)
    t = np.clip(np.einsum("mij,ij->mi", p[:, None, :] - a[None], d) / L2, 0.0, 1.0)
    q = a[None] + t[..., None] * d[None]
    return np.sqrt(((p[:, None, :] - q) ** 2).sum(axis=2)).min(axis=1)


def contour_label_positions(paths: Sequence[np.ndarray], avoid: Sequence[np.ndarray],
                            clearance: float) -> List[Optional[Tuple[float, float]]]:
    """Where to label each contour level: the vertex of its path farthest from every polyline
    of ``avoid`` (the lines drawn on the map), or ``None`` when no vertex is ``clearance`` away.

    Parameters
    ----------
    paths : sequence of ndarray, shape (m, 2)
        The vertices of each level's contour (all its pieces) [data units].
    avoid : sequence of ndarray, shape (k, 2)
        Polylines a label must not cover [data units].
    clearance : float
        Smallest distance of a label's centre from ``avoid`` [data units].
    """
    out: List[Optional[Tuple[float, float]]] = []
    for v in paths:
        v = np.asarray(v, dtype=float).reshape(-1, 2)
        if v.size == 0:
            out.append(None)
            continue
        d = np.min([_distance(v, np.asarray(ln, dtype=float)) for ln in avoid], axis=0)
        k = int(np.argmax(d))
        out.append((float(v[k, 0]), float(v[k, 1])) if d[k] >= clearance else None)
    return out


def _contour_map(fig, ax, A, B, Z, key: str, amax: float, ac: np.ndarray,
                 b_crit: Optional[Callable[[np.ndarray], np.ndarray]]) -> None:
    """Filled, labelled contours of one function on ``0 <= b <= a``, with its colour bar."""
    from matplotlib.ticker import MaxNLocator  # lazy: matplotlib only when drawing

    finite = Z[np.isfinite(Z)]
    levels = MaxNLocator(nbins=10).tick_values(float(finite.min()), float(finite.max()))
    cf = ax.contourf(A, B, Z, levels=levels, cmap="viridis")
    cs = ax.contour(A, B, Z, levels=levels[1:-1], colors="k", linewidths=0.6)
    a1 = ac[ac > 1.0]
    avoid = [np.array([[1.0, 0.0], [1.0, 1.0]]), np.array([[0.0, 0.0], [amax, 0.0], [amax, amax], [0.0, 0.0]])]
    if b_crit is not None:
        avoid.append(np.column_stack([a1, b_crit(a1)]))
    pos = contour_label_positions([p.vertices for p in cs.get_paths()], avoid, 0.05 * amax)
    manual = [p for p in pos if p is not None]
    if manual:
        ax.clabel(cs, fmt="%.2g", fontsize=TEXT_PT - 1, inline=True, manual=manual)
    ax.plot([0.0, amax], [0.0, 0.0], color="k", lw=2.0, label="$b=0$ (eqs. 28-29)")
    ax.plot([0.0, amax], [0.0, amax], color="tab:red", lw=2.0, label="$b=a$ (eqs. 22-23)")
    ax.plot([1.0, 1.0], [0.0, 1.0], color="w", lw=1.2, ls="--", label="$a = 1$: stuck for $a < 1$")
    if b_crit is not None:
        ax.plot(a1, b_crit(a1), color="w", lw=1.2, ls=":", label="$b_{crit}(a)$ (Figure 5)")
    ax.text(0.22 * amax, 0.6 * amax, "$b > a$: the same\nmotion, axes\nswapped", ha="center",
            va="center", fontsize=TEXT_PT, color="0.45")
    ax.set_xlim(0.0, amax)
    ax.set_ylim(0.0, amax)
    ax.set_aspect("equal")
    ax.set_xlabel("$a$")
    ax.set_ylabel("$b$")
    ax.set_title(_TITLES[key] + ": contour map", fontsize=TEXT_PT)
    bar = fig.colorbar(cf, ax=ax, shrink=0.9, pad=0.03)
    bar.set_label(_SYMBOLS[key] + " [-]", fontsize=TEXT_PT + 1)
    if key == "fs_u":
        ax.legend(loc="upper left", fontsize=TEXT_PT - 1, framealpha=0.9, facecolor="0.6")


def plot_surface_maps(grid: Mapping[str, np.ndarray], b_crit: Optional[Callable] = None):
    """Figure 6: each describing function as a 3D surface on ``0 <= b <= a`` and a contour map.

    Parameters
    ----------
    grid : mapping
        ``a, b, fs_u, fc_u, fs_v, fc_v`` on the triangular grid of
        :func:`contact.plots.surface_grid` (``b = lambda a``, ``0 <= lambda <= 1``).
    b_crit : callable, optional
        ``b_crit(a)`` for ``a > 1`` (the full-slip boundary of Figure 5), drawn on the maps.

    Returns
    -------
    matplotlib.figure.Figure
        Four rows (``fs_u, fc_u, fs_v, fc_v``), the 3D view left, the contour map right.
    """
    A = np.asarray(grid["a"], dtype=float)
    B = np.asarray(grid["b"], dtype=float)
    amax = float(np.nanmax(A))
    ac = np.linspace(0.0, amax, 201)
    fig = _figure((10.5, 17.5))
    for i, key in enumerate(("fs_u", "fc_u", "fs_v", "fc_v")):
        Z = np.asarray(grid[key], dtype=float)
        _surface(fig.add_subplot(4, 2, 2 * i + 1, projection="3d"), A, B, Z, key, amax, ac)
        _contour_map(fig, fig.add_subplot(4, 2, 2 * i + 2), A, B, Z, key, amax, ac, b_crit)
    fig.suptitle("Figure 6: dimensionless spring resistance and friction damping on $0 \\leq b \\leq a$",
                 y=0.995)
    fig.subplots_adjust(left=0.03, right=0.97, top=0.965, bottom=0.03, wspace=0.12, hspace=0.22)
    return fig
