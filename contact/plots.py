"""Figures of Yang & Menq (1998), Sections 3-4 (used by the ``frictionfmu`` CLI).

* :func:`plot_trajectory` -- steady-state force path in the unit circle
  (Figures 3-4).
* :func:`plot_stick_slip_diagram` -- the (a, b) plane split into fully stuck,
  stick-slip and full-slip regions (Figure 5).
* :func:`plot_surfaces` -- the four describing functions
  ``fs_u, fc_u, fs_v, fc_v`` over ``0 <= b <= a <= amax`` (Figure 6), with the
  closed-form one-dimensional (``b = 0``, eqs. 28-29) and circular (``b = a``,
  eqs. 22-23) boundary curves; :func:`surface_grid` computes its data.

Every function returns the :class:`matplotlib.figure.Figure` it drew on.
matplotlib is imported inside the functions, so ``import contact`` does not
import it; the backend is left to the caller (the CLI selects ``Agg``).
All quantities are dimensionless: ``u_bar = k u / (mu n)``, ``f_bar = f / (mu n)``.
"""

from __future__ import annotations

from typing import Any, Mapping

import numpy as np

from . import ellipse
from .validation import FrictionInputError, check_scalar
from .closed_forms import closed_form_1d, closed_form_circle

__all__ = ["plot_trajectory", "plot_stick_slip_diagram", "plot_surfaces", "surface_grid"]

_STICK = dict(color="tab:blue", lw=1.0)
_SLIP = dict(color="tab:red", lw=3.0)


def _figure_and_axes(ax, figsize=(5.5, 5.5), **subplot_kw):
    import matplotlib.pyplot as plt
    if ax is None:
        fig, ax = plt.subplots(figsize=figsize, subplot_kw=subplot_kw or None)
    else:
        fig = ax.figure
    return fig, ax


def _runs(mask: np.ndarray):
    """``(start, stop, value)`` of the maximal runs of equal values in ``mask``."""
    mask = np.asarray(mask, dtype=bool)
    if mask.size == 0:
        return []
    edges = np.flatnonzero(mask[1:] != mask[:-1]) + 1
    starts = np.concatenate(([0], edges))
    stops = np.concatenate((edges, [mask.size]))
    return [(int(s), int(e), bool(mask[s])) for s, e in zip(starts, stops)]


def plot_trajectory(steady_state, ax=None):
    """Steady-state friction force path in the unit circle (Figures 3-4).

    Parameters
    ----------
    steady_state : contact.SteadyState
        Result of :func:`contact.steady_state`; uses its ``theta`` (n,),
        ``f`` (n, 2) dimensionless force on the ground in the principal
        ``(u, v)`` axes, ``sticking`` (n,), ``transitions``,
        ``transition_kinds``, ``a``, ``b``, ``regime`` and ``energy``.
    ax : matplotlib.axes.Axes, optional
        Axes to draw on (default: a new figure).

    Returns
    -------
    matplotlib.figure.Figure

    Notes
    -----
    Stick arcs are thin blue lines inside the circle, slip arcs thick red
    lines on it.  Transitions are marked (circle: stick-to-slip, square:
    slip-to-stick) and labelled ``theta_1, theta_2, ...`` in the order of
    increasing ``theta``; the legend gives their angles.
    """
    fig, ax = _figure_and_axes(ax, figsize=(8.0, 5.5))
    th = np.asarray(steady_state.theta, dtype=float)
    f = np.asarray(steady_state.f, dtype=float)
    stick = np.asarray(steady_state.sticking, dtype=bool)

    phi = np.linspace(0.0, 2.0 * np.pi, 361)
    ax.plot(np.cos(phi), np.sin(phi), color="0.6", lw=0.8, ls="--", zorder=1)
    ax.axhline(0.0, color="0.85", lw=0.6, zorder=0)
    ax.axvline(0.0, color="0.85", lw=0.6, zorder=0)

    labelled = {True: False, False: False}
    for s, e, is_stick in _runs(stick):
        stop = min(e + 1, len(th))  # include the next sample: no gaps
        style = _STICK if is_stick else _SLIP
        label = None
        if not labelled[is_stick]:
            label = "stick" if is_stick else "slip ($|\\bar f| = 1$)"
            labelled[is_stick] = True
        ax.plot(f[s:stop, 0], f[s:stop, 1], zorder=3 if not is_stick else 2,
                label=label, solid_capstyle="butt", **style)
    if len(th) > 1:  # direction of travel, at theta = 0
        ax.annotate("", xy=(f[1, 0], f[1, 1]), xytext=(f[0, 0], f[0, 1]),
                    arrowprops=dict(arrowstyle="-|>", color="k", lw=1.0, mutation_scale=14),
                    zorder=5)
        ax.plot(*f[0], "k.", ms=5, zorder=5)
        ax.annotate("$\\theta=0$", f[0], xytext=(6, -12), textcoords="offset points", fontsize=8)

    trans = np.asarray(steady_state.transitions, dtype=float).ravel()
    kinds = tuple(steady_state.transition_kinds)
    for i, t in enumerate(trans):
        p = np.array([np.interp(t, th, f[:, 0]), np.interp(t, th, f[:, 1])])
        kind = kinds[i] if i < len(kinds) else ""
        marker = "o" if kind == "stick-to-slip" else "s"
        ax.plot(*p, marker=marker, ms=7, mfc="white", mec="k", mew=1.3, ls="none", zorder=6,
                label=f"$\\theta_{{{i + 1}}}$ = {np.degrees(t):.1f}$^\\circ$ ({kind})")
        r = np.hypot(*p)
        q = p / r * 1.14 if r > 0 else p
        ax.annotate(f"$\\theta_{{{i + 1}}}$", q, ha="center", va="center", fontsize=11, zorder=6)

    a, b = float(steady_state.a), float(steady_state.b)
    ax.set_title(f"a = {a:.4g}, b = {b:.4g}: {steady_state.regime}, "
                 f"$\\bar W$ = {float(steady_state.energy):.4g}", fontsize=10)
    ax.set_xlabel("$\\bar f^{u}$")
    ax.set_ylabel("$\\bar f^{v}$")
    ax.set_xlim(-1.3, 1.3)
    ax.set_ylim(-1.3, 1.3)
    ax.set_aspect("equal")
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8, borderaxespad=0.0)
    return fig


def plot_stick_slip_diagram(a_grid, b_crit, ax=None):
    """Stick-slip diagram of elliptical motion (Figure 5).

    Parameters
    ----------
    a_grid : array_like, shape (m,)
        Major semi-axes ``a > 1`` [1], increasing.
    b_crit : array_like, shape (m,)
        Full-slip boundary :func:`contact.full_slip_boundary` at ``a_grid`` [1].
    ax : matplotlib.axes.Axes, optional

    Returns
    -------
    matplotlib.figure.Figure

    Notes
    -----
    Regions: fully stuck ``a < 1``; stick-slip ``a > 1, b < b_crit(a)``; full
    slip ``b_crit(a) < b <= a``.  ``b > a`` is the same motion with the axes
    swapped (shaded).
    """
    a_grid = np.asarray(a_grid, dtype=float).ravel()
    b_crit = np.asarray(b_crit, dtype=float).ravel()
    if a_grid.shape != b_crit.shape or a_grid.size < 2:
        raise FrictionInputError(
            f"`a_grid` and `b_crit` must have the same shape (m,), m >= 2, got {a_grid.shape} and {b_crit.shape}")
    fig, ax = _figure_and_axes(ax)
    amax = float(a_grid[-1])
    top = amax * 1.05

    ax.fill([0.0, 1.0, 1.0], [0.0, 0.0, 1.0], color="tab:blue", alpha=0.25, lw=0, label="fully stuck")
    ax.fill_between(a_grid, 0.0, b_crit, color="tab:orange", alpha=0.3, lw=0, label="stick-slip")
    ax.fill_between(a_grid, b_crit, a_grid, color="tab:red", alpha=0.3, lw=0, label="full slip")
    ax.fill([0.0, top, top, 0.0], [0.0, top, top, top], facecolor="0.92", edgecolor="0.7",
            hatch="//", lw=0, label="$b > a$ (swap axes)")
    ax.plot([0.0, top], [0.0, top], "k-", lw=1.2)
    ax.plot([1.0, 1.0], [0.0, 1.0], "k--", lw=1.0)
    ax.plot(a_grid, b_crit, "k-", lw=2.0, label="$b_{crit}(a)$")

    ax.text(0.68, 0.25, "fully\nstuck", ha="center", fontsize=9)
    i = len(a_grid) * 2 // 3
    ax.text(a_grid[i], 0.35 * b_crit[i], "stick-slip", ha="center", fontsize=9)
    ax.text(a_grid[i], 0.5 * (b_crit[i] + a_grid[i]), "full slip", ha="center", va="center", fontsize=9)
    ax.text(0.55 * top, 0.55 * top + 0.03 * top, "$b = a$", rotation=45, ha="center",
            va="bottom", fontsize=9, rotation_mode="anchor")

    ax.set_xlim(0.0, top)
    ax.set_ylim(0.0, top)
    ax.set_aspect("equal")
    ax.set_xlabel("major semi-axis $a$   ($\\bar u = (a \\cos\\theta,\\ b \\sin\\theta)$)")
    ax.set_ylabel("minor semi-axis $b$")
    ax.set_title("Stick-slip diagram of elliptical motion")
    ax.legend(loc="upper left", fontsize=8, framealpha=0.95)
    return fig


# ------------------------------------------------------------------ Figure 6
_FIELDS = ("fs_u", "fc_u", "fs_v", "fc_v")


def surface_grid(amax: float = 4.0, n: int | None = None, method: str = "auto") -> dict:
    """Describing functions on a triangular grid ``0 <= b <= a <= amax``.

    Parameters
    ----------
    amax : float
        Largest major semi-axis [1], > 0.
    n : int, optional
        Number of ``a`` values (``n // 2 + 1`` values of ``lambda = b / a``
        with the exact method, ``n`` with the table).  Default 81 (table) or
        40 (exact).
    method : {"auto", "table", "exact"}
        ``"auto"`` uses ``ellipse.describing_function(..., method="table")``
        (vectorized) if it works, else the exact steady state point by point.

    Returns
    -------
    dict
        ``a, b, fs_u, fc_u, fs_v, fc_v``: arrays of shape ``(n_a, n_lambda)``
        on the grid ``a = linspace(0, amax)``, ``b = lambda * a``;
        ``method``: the method used.
    """
    amax = check_scalar("amax", amax, minimum=0.0, strict=True)
    if method not in ("auto", "table", "exact"):
        raise FrictionInputError(f"`method` must be 'auto', 'table' or 'exact', got {method!r}")
    if n is not None and (isinstance(n, bool) or int(n) != n or n < 2):
        raise FrictionInputError(f"`n` must be an integer >= 2, got {n!r}")

    def grid(na, nl):
        lam = np.linspace(0.0, 1.0, nl)
        a = np.linspace(0.0, amax, na)
        A = np.repeat(a[:, None], nl, axis=1)
        return A, A * lam[None, :]

    if method in ("auto", "table"):
        na = int(n) if n is not None else 81
        A, B = grid(na, na)
        try:
            r = ellipse.describing_function(A, B, method="table")
            out = {k: np.broadcast_to(np.asarray(getattr(r, k), dtype=float), A.shape).copy()
                   for k in _FIELDS}
            return dict(a=A, b=B, method="table", **out)
        except ImportError as exc:  # no table module in this installation
            if method == "table" or not (exc.name or "").startswith("contact"):
                raise
        except (NotImplementedError, OSError, LookupError, FrictionInputError):
            if method == "table":
                raise
    na = int(n) if n is not None else 40
    A, B = grid(na, na // 2 + 1)
    out = {k: np.empty(A.shape) for k in _FIELDS}
    for idx in np.ndindex(A.shape):
        r = ellipse.describing_function(float(A[idx]), float(B[idx]), method="exact")
        for k in _FIELDS:
            out[k][idx] = float(getattr(r, k))
    return dict(a=A, b=B, method="exact", **out)


def plot_surfaces(data: Mapping[str, Any] | Any, fig=None):
    """The four describing functions as 3D surfaces (Figure 6).

    Parameters
    ----------
    data : mapping or contact.DescribingFunction
        Arrays ``a, b, fs_u, fc_u, fs_v, fc_v`` of one 2D shape, e.g. from
        :func:`surface_grid` or a table-method ``describing_function`` on a
        meshgrid.
    fig : matplotlib.figure.Figure, optional

    Returns
    -------
    matplotlib.figure.Figure

    Notes
    -----
    Panels as in the paper: (a) spring resistance ``fs_u``, (b) friction
    damping ``fc_u``, (c) ``fs_v``, (d) ``fc_v``.  The black curve is the
    one-dimensional closed form at ``b = 0`` (eqs. 28-29; ``fs_v = fc_v = 0``),
    the red curve the circular closed form at ``b = a`` (eqs. 22-23); both
    are stuck (``fs = a`` resp. ``b``, ``fc = 0``) for ``a <= 1``.
    """
    import matplotlib.pyplot as plt

    if hasattr(data, "_asdict"):
        data = data._asdict()
    A = np.asarray(data["a"], dtype=float)
    B = np.asarray(data["b"], dtype=float)
    if A.ndim != 2 or B.shape != A.shape:
        raise FrictionInputError(f"`data['a']` and `data['b']` must be 2D of one shape, got {A.shape} and {B.shape}")
    if fig is None:
        fig = plt.figure(figsize=(11, 9))
    amax = float(np.nanmax(A))
    ac = np.linspace(0.0, amax, 201)
    fs1, fc1 = closed_form_1d(ac)
    fsc, fcc = closed_form_circle(ac)
    zero = np.zeros_like(ac)
    curves = {"fs_u": (fs1, fsc), "fc_u": (fc1, fcc), "fs_v": (zero, fsc), "fc_v": (zero, fcc)}
    titles = {"fs_u": "(a) spring resistance $\\bar f_s^{u}$",
              "fc_u": "(b) friction damping $\\bar f_c^{u}$",
              "fs_v": "(c) spring resistance $\\bar f_s^{v}$",
              "fc_v": "(d) friction damping $\\bar f_c^{v}$"}
    for i, key in enumerate(_FIELDS):
        ax = fig.add_subplot(2, 2, i + 1, projection="3d")
        Z = np.asarray(data[key], dtype=float)
        ax.plot_surface(A, B, np.ma.masked_invalid(Z), cmap="viridis", linewidth=0.2,
                        edgecolor="0.4", alpha=0.85, rstride=1, cstride=1, antialiased=True)
        one_d, circ = curves[key]
        ax.plot(ac, zero, one_d, color="k", lw=2.2, label="$b=0$ (eqs. 28-29)")
        ax.plot(ac, ac, circ, color="tab:red", lw=2.2, label="$b=a$ (eqs. 22-23)")
        ax.set_xlabel("$a$")
        ax.set_ylabel("$b$")
        ax.set_xlim(0.0, amax)
        ax.set_ylim(0.0, amax)
        ax.set_title(titles[key], fontsize=10)
        ax.view_init(elev=28, azim=-60)
        if i == 0:
            ax.legend(loc="upper left", fontsize=7)
    fig.suptitle("Dimensionless spring resistance and friction damping (Figure 6)")
    fig.tight_layout()
    return fig
