"""Closed-form describing functions of Yang & Menq (1998) and the rigid-Coulomb limit.

The one place these formulas are written; :mod:`contact.ellipse` (exact
solver shortcuts), :mod:`contact.table` (stuck region, far field),
:mod:`contact.plots` (Figure 6 edges) and the report use them.

Dimensionless elliptical motion ``u_bar = (a cos th, b sin th)``,
``a >= b >= 0`` (Section 3); describing functions as in eq. (15):
``f_bar_u ~ fs_u cos th - fc_u sin th``, ``f_bar_v ~ fs_v sin th + fc_v cos th``,
energy per cycle ``W_bar = pi (a fc_u + b fc_v)``.

Stuck, ``a <= 1``
    ``f_bar = u_bar``: ``fs_u = a``, ``fs_v = b``, ``fc_u = fc_v = 0``.
Circle, ``b = a > 1`` (eqs. 22-23)
    Full slip with the force on the unit circle, lagging the motion:
    ``fs = 1/a``, ``fc = sqrt(1 - 1/a^2)`` in both directions.
One-dimensional, ``b = 0``, ``a > 1`` (eqs. 26-29)
    Stick-slip with ``theta_1 = arccos(1 - 2/a)`` (eq. 27):
    ``fs_u = (a/pi) (theta_1 - sin(2 theta_1)/2)`` (eq. 28),
    ``fc_u = (4/pi) (1 - 1/a)`` (eq. 29), ``fs_v = fc_v = 0``.
Rigid Coulomb, ``a -> inf`` at fixed ``lam = b/a``
    The force is along the velocity, ``f_bar = v/|v|``: ``fs_u = fs_v = 0`` and

    .. math::

        \\bar f_c^u = \\frac1\\pi\\oint \\frac{\\sin^2\\theta}{\\sqrt{\\sin^2\\theta
        + \\lambda^2\\cos^2\\theta}}d\\theta = \\frac4\\pi (K - P),\\quad
        \\bar f_c^v = \\frac1\\pi\\oint \\frac{\\lambda\\cos^2\\theta}{\\sqrt{\\sin^2
        \\theta + \\lambda^2\\cos^2\\theta}}d\\theta = \\frac4\\pi \\lambda P,

    ``P = (K - E)/m``, ``K``, ``E`` the complete elliptic integrals of
    parameter ``m = 1 - lam^2`` (:func:`rigid_coulomb_kernel`).
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import kernel
from .validation import check_nonneg_array

__all__ = [
    "closed_form",
    "closed_form_1d",
    "closed_form_circle",
    "closed_form_stuck",
    "rigid_coulomb_df",
    "rigid_coulomb_kernel",
]

_TWOPI = 2.0 * math.pi


def closed_form_stuck(a, b) -> tuple:
    """Describing functions of a stuck motion, ``a <= 1``: ``(a, 0, b, 0)``.

    Returns ``(fs_u, fc_u, fs_v, fc_v)`` [-] (``f_bar = u_bar``, no dissipation).
    """
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    zero = np.zeros(np.broadcast(a, b).shape)
    return a + zero, zero, b + zero, zero.copy()


#: The numpydoc both one-parameter closed forms share (their parameters and the stuck case).
_ONE_PARAMETER_DOCS = {
    "parameters": """Parameters
    ----------
    a : array_like
        Amplitude of the dimensionless motion [-] (the radius of a circle), ``>= 0``.""",
    "stuck": "Stuck (``fs = a``, ``fc = 0``) for ``a <= 1``, else",
}


def _stuck_or_slipping(a, slipping) -> tuple[np.ndarray, np.ndarray]:
    """``(fs, fc)`` of a one-parameter motion: ``(a, 0)`` where ``a <= 1`` (stuck), else ``slipping(a)``.

    ``slipping`` (the slip formulas, any ``a > 1``) is evaluated at ``a = 2`` where the motion is
    stuck, so that it never sees a value outside its range.
    """
    a = np.asarray(a, dtype=float)
    slip = a > 1.0
    fs, fc = slipping(np.where(slip, a, 2.0))
    return np.where(slip, fs, a), np.where(slip, fc, 0.0)


def closed_form_circle(a) -> tuple[np.ndarray, np.ndarray]:
    """Describing functions of circular motion ``b = a`` (eqs. 22-23).

    %(parameters)s

    Returns
    -------
    fs, fc : ndarray
        ``fs_u = fs_v = fs`` and ``fc_u = fc_v = fc`` [-].  %(stuck)s

        .. math:: \\bar f_s = 1/a, \\qquad \\bar f_c = \\sqrt{1 - (1/a)^2}.
    """
    def slipping(big):
        fs = 1.0 / big
        return fs, np.sqrt(1.0 - fs * fs)
    return _stuck_or_slipping(a, slipping)


def closed_form_1d(a) -> tuple[np.ndarray, np.ndarray]:
    """Describing functions of one-dimensional motion ``b = 0`` (eqs. 26-29).

    %(parameters)s

    Returns
    -------
    fs_u, fc_u : ndarray
        ``fs = fs_u``, ``fc = fc_u`` [-]; ``fs_v = fc_v = 0``.  %(stuck)s, with
        ``theta_1 = arccos(1 - 2/a)`` (eq. 27),

        .. math::

            \\bar f_s^u = \\frac a\\pi\\left[\\theta_1 - \\tfrac12\\sin 2\\theta_1\\right],
            \\qquad \\bar f_c^u = \\frac4\\pi\\left[1 - \\frac1a\\right].
    """
    def slipping(big):
        th1 = np.arccos(1.0 - 2.0 / big)
        return big / math.pi * (th1 - 0.5 * np.sin(2.0 * th1)), 4.0 / math.pi * (1.0 - 1.0 / big)
    return _stuck_or_slipping(a, slipping)


for _f in (closed_form_circle, closed_form_1d):
    if _f.__doc__:   # None under python -OO
        _f.__doc__ = _f.__doc__ % _ONE_PARAMETER_DOCS
del _f


def closed_form(a: float, b: float):
    """The closed form that applies to ``(a, b)``, ``a >= b >= 0``, or ``None``.

    Returns ``(fs_u, fc_u, fs_v, fc_v, energy, regime)`` (floats and a str)
    for the stuck case ``a <= 1`` (regime ``"stuck"``), the circle ``b == a``
    (``"slip"``, eqs. 22-23) and one-dimensional motion ``b == 0``
    (``"stick-slip"``, eqs. 28-29); ``None`` otherwise.
    """
    if a <= 1.0:
        return a, 0.0, b, 0.0, 0.0, "stuck"
    if b == a:
        fs, fc = (float(x) for x in closed_form_circle(a))
        return fs, fc, fs, fc, _TWOPI * a * fc, "slip"
    if b == 0.0:
        fs, fc = (float(x) for x in closed_form_1d(a))
        return fs, fc, 0.0, 0.0, math.pi * a * fc, "stick-slip"
    return None


@kernel
def rigid_coulomb_kernel(lam, out):
    """Rigid-Coulomb limit ``(fc_u, fc_v)`` and ``d/dlam`` for ``0 < lam <= 1`` (Numba).

    With ``m = 1 - lam^2``, ``P = (K - E)/m``, ``Q = K - P`` (complete elliptic
    integrals of parameter ``m``): ``fc_u = (4/pi) Q``, ``fc_v = (4/pi) lam P``.
    Arithmetic-geometric mean for ``m >= 0.1``, power series below (no
    cancellation at ``lam -> 1``).  Writes ``out[0:4] = fc_u, fc_v, dfc_u,
    dfc_v``.
    """
    c4 = 4.0 / math.pi
    m = (1.0 - lam) * (1.0 + lam)
    if m < 0.1:
        # K = pi/2 sum c_n m^n, c_n = ((2n-1)!!/(2n)!!)^2;
        # P = pi/2 sum c_{n+1} (2n+2)/(2n+1) m^n, Q = pi/2 sum (c_n - p_n) m^n
        cn = 1.0
        P = 0.0
        Qv = 0.0
        dP = 0.0
        dQ = 0.0
        mp = 1.0  # m^n
        mpd = 0.0  # n m^(n-1)
        for n in range(40):
            cn1 = cn * ((2.0 * n + 1.0) / (2.0 * n + 2.0)) ** 2
            pn = cn1 * (2.0 * n + 2.0) / (2.0 * n + 1.0)
            qn = cn - pn
            P += pn * mp
            Qv += qn * mp
            dP += pn * mpd
            dQ += qn * mpd
            mpd = (n + 1.0) * mp
            mp *= m
            cn = cn1
            if mp < 1e-18 and mpd < 1e-18:
                break
        h = 0.5 * math.pi
        P *= h
        Qv *= h
        dP *= h
        dQ *= h
    else:
        a0 = 1.0
        g0 = lam
        s = 0.5 * m  # sum 2^(n-1) c_n^2 with c_0^2 = m
        p2 = 1.0
        for _ in range(60):
            a1 = 0.5 * (a0 + g0)
            g1 = math.sqrt(a0 * g0)
            c = 0.5 * (a0 - g0)
            s += p2 * c * c
            p2 *= 2.0
            a0 = a1
            g0 = g1
            if abs(c) < 1e-17 * a0:
                break
        K = 0.5 * math.pi / a0
        KmE = K * s
        E = K - KmE
        P = KmE / m
        Qv = K - P
        dQ = (P - 0.5 * K) / m
        out[0] = c4 * Qv
        out[1] = c4 * lam * P
        out[2] = c4 * dQ * (-2.0 * lam)
        # d(lam P)/dlam = P - 2 lam^2 dP/dm, dP/dm = (E/(2 lam^2) - P)/m
        out[3] = c4 * (P - (E - 2.0 * lam * lam * P) / m)
        return
    out[0] = c4 * Qv
    out[1] = c4 * lam * P
    out[2] = c4 * dQ * (-2.0 * lam)
    out[3] = c4 * (P - 2.0 * lam * lam * dP)


@kernel
def _rigid_coulomb_many(lam, fcu, fcv):
    """:func:`rigid_coulomb_df` on a flat array (any real ``lam``; see there)."""
    out = np.empty(4)
    for k in range(lam.shape[0]):
        x = abs(lam[k])
        if x > 1.0:  # swap the axes: fc_u(lam) = fc_v(1/lam), fc_v(lam) = fc_u(1/lam)
            rigid_coulomb_kernel(1.0 / x, out)
            u = out[1]
            v = out[0]
        elif x > 0.0:
            rigid_coulomb_kernel(x, out)
            u = out[0]
            v = out[1]
        elif x == 0.0:  # one-dimensional motion: f = sign(v), fc_u = 4/pi
            u = 4.0 / math.pi
            v = 0.0
        else:  # nan
            u = x
            v = x
        fcu[k] = u
        fcv[k] = v if lam[k] >= 0.0 else -v


def rigid_coulomb_df(lam) -> tuple:
    """Rigid-Coulomb limit (``a -> inf`` at fixed ``lam = b/a``): force along the velocity.

    Parameters
    ----------
    lam : array_like
        Aspect ratio ``b/a`` [-] of the semi-axes, finite and ``>= 0``
        (``lam > 1`` uses the swap ``fc_u(lam) = fc_v(1/lam)``,
        ``fc_v(lam) = fc_u(1/lam)``).

    Returns
    -------
    fc_u, fc_v : float or ndarray
        Friction damping [-] (``fs_u = fs_v = 0`` in this limit), see the
        module docstring; complete elliptic integrals by the arithmetic-
        geometric mean (exact to round-off).  Arrays of the shape of ``lam``
        for array input.

    Raises
    ------
    FrictionInputError
        If ``lam`` is not real, not finite or negative (NaN, ``None``, -1:
        the damping of a motion with semi-axes ``>= 0`` is ``>= 0``).
    """
    arr = check_nonneg_array("lam", lam)
    flat = np.ascontiguousarray(arr).reshape(-1)
    fcu = np.empty(flat.shape[0])
    fcv = np.empty(flat.shape[0])
    _rigid_coulomb_many(flat, fcu, fcv)
    if arr.ndim == 0:
        return np.float64(fcu[0]), np.float64(fcv[0])
    return fcu.reshape(arr.shape), fcv.reshape(arr.shape)
