"""The 3D contact over one cycle of harmonic motion: its periodic state and its figure (``trajectory3d``).

:func:`cycle3d` drives the 3D contact (:class:`contact.law3d.Contact3D`) along a tangential
ellipse with a harmonic normal motion, to its periodic state; :func:`plot_cycle3d` draws the
force path and the normal load over the cycle with the stick, slip and open phases marked.
matplotlib is imported only inside :func:`plot_cycle3d` (the backend is left to the caller).

Dimensionless form (the 2D trajectory's ``u_bar = k u / (mu n)``, with the preload ``n0`` as the
load scale): with ``u_bar_t = kt u_t / (mu n0)``, ``z_bar = kn u_z / n0``, ``f_bar = f / (mu n0)`` and
``n_bar = n / n0``, the element of ``docs/contact3d.md`` (isotropic ``kt``) reads

.. math::

    \\bar n = \\max(0,\\ 1 + \\bar z), \\qquad \\bar{\\mathbf f} = \\bar{\\mathbf u}_t - \\bar{\\mathbf w},
    \\qquad |\\bar{\\mathbf f}| \\le \\bar n ,

i.e. :class:`Contact3D` with ``kt = kn = mu = n0 = 1``; the energy is in units of
``(mu n0)^2 / kt``.  The motion, ``theta = omega t``:

.. math::

    \\bar u_x = a \\cos\\theta, \\qquad \\bar u_y = b \\sin\\theta, \\qquad
    \\bar z = c \\cos(\\theta + \\psi),

so ``c`` is the amplitude of the normal load variation relative to the preload (the contact
opens during part of the cycle for ``c > 1``) and ``psi`` the phase of ``u_z`` ahead of
``u_x`` (``Z = c e^{i psi}`` against ``X = a``, ``x(t) = Re(X e^{i theta})``, as the harmonic
balance).  ``c = 0`` is the 2D trajectory of Figures 3-4 (:func:`contact.steady_state`).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from .validation import FrictionInputError, check_int, check_scalar
from .law3d import PHASES, Contact3D

__all__ = ["Cycle3D", "cycle3d", "plot_cycle3d", "SAMPLES_MAX"]

#: Largest number of samples per cycle of :func:`cycle3d`.
SAMPLES_MAX = 1_000_000
_COLORS = {"stick": "tab:blue", "slip": "tab:red", "open": "0.55"}
#: Marker of each kind of transition on the force path (legend order).
_MARKS = {"into slip": "o", "into stick": "s", "opening": "^", "closing": "D"}


def _mark(kind: str) -> str:
    """The :data:`_MARKS` entry of a transition ``"<from>-to-<to>"``."""
    src, dst = kind.split("-to-")
    return "closing" if src == "open" else "opening" if dst == "open" else f"into {dst}"


class Cycle3D(NamedTuple):
    """The periodic cycle of :func:`cycle3d` (dimensionless, module docstring).

    Attributes
    ----------
    a, b, c, phase_deg : float
        The motion: tangential semi-axes, normal amplitude, phase of ``u_z`` [deg].
    theta : ndarray, shape (M + 1,)
        ``0 .. 2 pi`` [rad], ``M`` samples per cycle.
    u : ndarray, shape (M + 1, 3)
        ``(u_x, u_y, z)`` at ``theta``.
    f : ndarray, shape (M + 1, 3)
        ``(f_x, f_y, n)`` on the ground at ``theta`` over the periodic cycle.
    phase : ndarray of str, shape (M + 1,)
        ``"stick"``, ``"slip"`` or ``"open"`` of the segment ending at each sample (sample 0:
        the cycle's last segment).
    fractions : dict
        Fraction of the cycle in each phase [1] (segments counted).
    transitions : ndarray, shape (K,)
        Angles where the phase changes [rad], located to one sample (``2 pi / M``).
    transition_kinds : tuple of str
        ``"<from>-to-<to>"`` (``"stick-to-slip"``, ``"slip-to-open"``, ``"open-to-stick"``, ...).
    energy : float
        Dissipated energy per cycle [``(mu n0)^2 / kt``].
    regime : str
        The phases present: ``"stuck"``, ``"slip"``, ``"stick-slip"``, and with openings
        ``"stick-open"``, ``"slip-open"``, ``"stick-slip-open"`` or ``"open"``.
    cycles : int
        Cycles run until the force at the cycle start repeated.
    success : bool
    message : str
    """

    a: float
    b: float
    c: float
    phase_deg: float
    theta: np.ndarray
    u: np.ndarray
    f: np.ndarray
    phase: np.ndarray
    fractions: dict
    transitions: np.ndarray
    transition_kinds: tuple
    energy: float
    regime: str
    cycles: int
    success: bool
    message: str


def _regime(present: set) -> str:
    """``"stuck"``, ``"slip"``, ``"stick-slip"``; with openings ``"stick-open"``, ``"slip-open"``,
    ``"stick-slip-open"`` or ``"open"``."""
    closed = "-".join(p for p in ("stick", "slip") if p in present)
    if "open" in present:
        return f"{closed}-open" if closed else "open"
    return "stuck" if closed == "stick" else closed


def cycle3d(a: float, b: float, c: float = 0.0, phase_deg: float = 0.0, *, samples: int = 3600,
            tol: float = 1e-12, max_cycles: int = 2000) -> Cycle3D:
    """Periodic state of the 3D contact under elliptical tangential and harmonic normal motion.

    Parameters
    ----------
    a, b : float
        Tangential semi-axes ``kt u / (mu n0)`` [1], ``>= 0``.
    c : float
        Normal amplitude ``kn |u_z| / n0`` [1], ``>= 0`` (``c > 1``: the contact opens).
    phase_deg : float
        Phase ``psi`` of ``u_z`` ahead of ``u_x`` [deg].
    samples : int
        Samples per cycle ``M`` in ``[16, SAMPLES_MAX]``; straight segments in between (the law is
        exact on each; the polygon differs from the ellipse by ``O(M^-2)``).
    tol : float
        Periodicity: the tangential force at the cycle start repeats to ``tol`` [``mu n0``].
    max_cycles : int
        Most cycles simulated: plain iteration (each cycle from the last one's end), and, if that
        has not converged, the last ``min(60, max_cycles // 2)`` of them on Newton's method on the
        cycle map (:func:`_cycle_fixed_point`).

    Returns
    -------
    Cycle3D
        ``success`` False if the force did not repeat within ``max_cycles``.

    Notes
    -----
    The first cycle starts at ``theta = 0`` with the mean-free force ``(a, 0)`` clipped onto the
    slip disk (the convention of the 2D steady state and of the AFT): a cycle without slip or
    opening keeps it (stick is linear), a cycle that slips or opens forgets its start.
    """
    a = check_scalar("a", a)
    b = check_scalar("b", b)
    c = check_scalar("c", c)
    psi_deg = check_scalar("phase_deg", phase_deg, minimum=None)
    M = check_int("samples", samples, 16)
    if M > SAMPLES_MAX:
        raise FrictionInputError(f"`samples` must be <= {SAMPLES_MAX}, got {M!r}")
    tol = check_scalar("tol", tol, strict=True)
    max_cycles = check_int("max_cycles", max_cycles, 2)
    th = 2.0 * math.pi * np.arange(M + 1) / M
    u = np.column_stack([a * np.cos(th), b * np.sin(th), c * np.cos(th + math.radians(psi_deg))])
    law = Contact3D(1.0, 1.0, 1.0, 1.0)
    r0 = max(0.0, 1.0 + u[0, 2])
    f0 = np.array([min(a, r0), 0.0])
    state = law.initial_state(u[0], f0)
    ok = False
    reserve = min(_NEWTON_CYCLES, max_cycles // 2)
    for cycles in range(1, max_cycles - reserve + 1):
        res = law.simulate_path(u[1:], state)
        prev, state = state, res.state
        if float(np.max(np.abs(state.f - prev.f))) <= tol:
            ok = True
            break
    if not ok and reserve >= 3:
        prev, state, res, extra, ok = _cycle_fixed_point(law, u, state, tol, reserve)
        cycles += extra
    code = np.concatenate([res.phase_code[-1:], res.phase_code])
    f = np.vstack([np.append(state.f, max(0.0, 1.0 + u[0, 2])), res.f])
    seg = res.phase_code
    fractions = {p: float(np.mean(seg == i)) for i, p in enumerate(PHASES)}
    # transitions: the phase of segment j (theta_{j-1} .. theta_j) differs from segment j-1's
    prev_code = np.roll(seg, 1)
    idx = np.flatnonzero(seg != prev_code)
    trans = th[idx]
    kinds = tuple(f"{PHASES[prev_code[j]]}-to-{PHASES[seg[j]]}" for j in idx)
    msg = (f"periodic after {cycles} cycles" if ok else
           f"the force at the cycle start did not repeat to {tol:g} within {max_cycles} cycles")
    return Cycle3D(a, b, c, psi_deg, th, u, f, np.array(PHASES)[code], fractions, trans, kinds,
                   float(res.energy[-1] - prev.energy),
                   _regime({p for p, v in fractions.items() if v > 0}), cycles, ok, msg)


#: Most cycles of :func:`cycle3d` on Newton's method (a step costs three).
_NEWTON_CYCLES = 60


def _cycle_fixed_point(law: Contact3D, u: np.ndarray, state, tol: float, budget: int) -> tuple:
    """Newton's method on the cycle map ``P``: the tangential force at the cycle start -> the one a
    cycle later, from ``state`` where plain iteration stopped.

    Plain iteration contracts slowly where the cycle barely slips (``(a, b, c) = (1, 0.5, 0.5)``:
    not within 2000 cycles of ``tol = 1e-12``; ``a = 0.999``: 1369).  ``P`` is piecewise smooth, so
    Newton on ``P(f) - f = 0`` converges in a few steps there.  The Jacobian by forward differences
    (step ``1e-7`` times the slip limit, towards the disk's centre, so the perturbed start is
    admissible); each iterate is clipped onto the slip disk ``|f| <= mu n(u_0)``.  At most
    ``budget >= 1`` cycles (three per step, one to check the last).  Returns ``(start state, end
    state, last cycle, cycles, converged)``: the last cycle is from the start state, and converged
    means its end force repeats the start's to ``tol``.
    """
    R = float(law.slip_limit(u[0, 2]))

    def clip(f):
        r = float(np.hypot(f[0], f[1]))
        return f if r <= R else f * (R / r)

    def cycle(f):
        s0 = law.initial_state(u[0], clip(f))
        return s0, law.simulate_path(u[1:], s0)

    f = clip(np.array(state.f, dtype=float))
    n = 0
    while True:
        s0, res = cycle(f)
        n += 1
        g = res.state.f - s0.f
        if float(np.max(np.abs(g))) <= tol:
            return s0, res.state, res, n, True
        if n + 3 > budget:
            break
        h = 1e-7 * max(R, 1e-300)
        J = np.empty((2, 2))
        for k in range(2):
            e = np.zeros(2)
            e[k] = -h if s0.f[k] > 0 else h          # towards the centre: inside the disk
            s1, r1 = cycle(s0.f + e)
            n += 1
            J[:, k] = ((r1.state.f - s1.f) - g) / (s1.f[k] - s0.f[k])
        try:
            step = np.linalg.solve(J, -g)
        except np.linalg.LinAlgError:
            break
        if not np.all(np.isfinite(step)):
            break
        f = clip(s0.f + step)
    return s0, res.state, res, n, False


def plot_cycle3d(cyc: Cycle3D):
    """Force path and normal load over the cycle, stick/slip/open marked.

    Left: the tangential force ``(f_x, f_y)`` (stick thin blue, slip thick red on the moving limit
    ``|f| = n``, open at the origin in grey), with the limit circles of the smallest and largest
    normal load and the preload's (dashed); transitions marked (circle: into slip, square: into
    stick, triangle: opening, diamond: closing).  Right: ``n`` and ``|f_t|`` against ``theta``
    over shaded phases.  Each panel's legend (the phases, the transition markers, the shaded
    bands) lies below it, outside the data.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib.pyplot as plt  # lazy: matplotlib only when plotting

    fig, (ax, bx) = plt.subplots(1, 2, figsize=(12.5, 5.2), gridspec_kw={"width_ratios": [1.0, 1.35]})
    th, f, ph = cyc.theta, cyc.f, cyc.phase
    phi = np.linspace(0.0, 2.0 * np.pi, 361)
    n = f[:, 2]
    for rad, style in {(1.0, "--"), (float(n.max()), ":"), (float(n.min()), ":")}:
        if rad > 0:
            ax.plot(rad * np.cos(phi), rad * np.sin(phi), color="0.6", lw=0.8, ls=style, zorder=1)
    labelled = set()
    edges = np.flatnonzero(ph[1:] != ph[:-1]) + 1
    for s, e in zip(np.concatenate(([0], edges)), np.concatenate((edges, [ph.size]))):
        p = str(ph[s])
        lo = max(s - 1, 0)  # the segments ending at samples s..e-1 start at sample s-1
        lab = None if p in labelled else {"stick": "stick", "slip": "slip ($|\\bar f| = \\bar n$)",
                                          "open": "open ($\\bar f = 0$)"}[p]
        labelled.add(p)
        if p == "open":
            ax.plot([0.0], [0.0], "o", color=_COLORS[p], ms=9, zorder=4, label=lab)
        else:
            ax.plot(f[lo:e, 0], f[lo:e, 1], color=_COLORS[p], lw=3.0 if p == "slip" else 1.0, zorder=3,
                    label=lab, solid_capstyle="butt")
        bx.axvspan(np.degrees(th[lo]), np.degrees(th[e - 1]), color=_COLORS[p], alpha=0.15, lw=0)
    if float(np.hypot(*(f[1, :2] - f[0, :2]))) > 0:  # direction of travel, at theta = 0
        ax.annotate("", xy=tuple(f[1, :2]), xytext=tuple(f[0, :2]), zorder=5,
                    arrowprops=dict(arrowstyle="-|>", color="k", lw=1.0, mutation_scale=14))
    ax.plot(*f[0, :2], "k.", ms=5, zorder=5)
    ax.annotate("$\\theta=0$", tuple(f[0, :2]), xytext=(6, -12), textcoords="offset points", fontsize=8)
    for t, k in zip(cyc.transitions, cyc.transition_kinds):
        j = int(round(t / (2 * np.pi) * (th.size - 1)))
        ax.plot(f[j, 0], f[j, 1], _MARKS[_mark(k)], ms=7, mfc="white", mec="k", mew=1.2, zorder=6)
        bx.axvline(np.degrees(t), color="k", lw=0.6, ls=":")
    kinds = {_mark(k) for k in cyc.transition_kinds}
    for lab in (m for m in _MARKS if m in kinds):  # what the transition markers mean
        ax.plot([], [], _MARKS[lab], ms=7, mfc="white", mec="k", mew=1.2, ls="none", label=lab)
    ax.set_aspect("equal")
    lim = 1.15 * max(1.0, float(n.max()))
    ax.set_xlim(-lim, lim)
    ax.set_ylim(-lim, lim)
    ax.set_xlabel("$\\bar f_x = f_x / (\\mu n_0)$")
    ax.set_ylabel("$\\bar f_y$")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.13), fontsize=9, ncol=2, frameon=False)
    ax.set_title(f"a = {cyc.a:.4g}, b = {cyc.b:.4g}, c = {cyc.c:.4g}, $\\psi$ = {cyc.phase_deg:.4g}$^\\circ$",
                 fontsize=10)
    deg = np.degrees(th)
    bx.plot(deg, n, color="k", lw=1.4, label="normal load $\\bar n = n / n_0$")
    bx.plot(deg, np.hypot(f[:, 0], f[:, 1]), color="tab:purple", lw=1.2, label="$|\\bar f_t|$")
    bx.set_xlim(0.0, 360.0)
    bx.set_xticks(np.arange(0, 361, 45))
    bx.set_xlabel("$\\theta = \\omega t$ [deg]")
    bx.set_ylabel("dimensionless force")
    fr = cyc.fractions
    bx.set_title(f"{cyc.regime}: stick {100 * fr['stick']:.1f} %, slip {100 * fr['slip']:.1f} %, open "
                 f"{100 * fr['open']:.1f} %; $\\bar W$ = {cyc.energy:.4g}", fontsize=10)
    bx.grid(alpha=0.3)
    for p in PHASES:  # the shaded bands, in the legend beside the curves
        if p in labelled:
            bx.fill_between([], [], color=_COLORS[p], alpha=0.15, lw=0, label=f"{p} (shaded)")
    if len(cyc.transitions):
        bx.plot([], [], color="k", lw=0.6, ls=":", label="transition")
    bx.legend(loc="upper center", bbox_to_anchor=(0.5, -0.13), fontsize=9, ncol=3, frameon=False)
    fig.tight_layout()
    return fig
