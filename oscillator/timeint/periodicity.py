"""The periodicity criterion and the post-processing of a periodic run (one place for all).

Used by the single-contact integrator (:mod:`oscillator.timeint.single`), the
many-contact integrator (:mod:`oscillator.timeint.contacts`) and the FMU
co-simulation master (:mod:`oscillator.cosim.master`).

Periodicity (Poincare criterion)
--------------------------------
At the end of period ``p`` the *Poincare residual* ``r_p`` is the largest
change of the nodal state over that period, each part relative to its own
scale (:func:`scaled_change`): displacements over the largest displacement
of the period, forces over the slip limit, and so on.  The convergence to
the periodic state is geometric, ``r_p ~ rho^p``; with
``rho = r_p / r_{p-1}`` the remaining distance to the periodic state is
estimated by the geometric tail ``r_p rho / (1 - rho)`` (``rho >= 1``: the
residual is at round-off level and no longer contracts, the estimate is
``r_p``).  The run is periodic when ``p >= min_periods`` and both ``r_p``
and the estimate are below ``tol`` (:func:`poincare_update`).

The kernels are Numba functions, called from the integrator kernels and,
once per period, from Python (the co-simulation master).

Post-processing
---------------
:func:`fundamental_fields`: the fundamental harmonic ``X, Y`` of the contact
displacement over the last period, its ellipse (:func:`decompose_ellipse`)
and the half peak-to-peak excursions; :func:`periodicity_fields`: the period
count, residuals and message.  Both return the keyword arguments they fill of
:class:`PeriodicResponse`, the fields every time integration reports (its
subclasses :class:`oscillator.timeint.TimeIntResult`,
:class:`oscillator.timeint.ContactsTimeIntResult`).
"""

from __future__ import annotations

import math
from typing import Optional

import numpy as np

from contact._jit import kernel

from ..model.ellipse import decompose_ellipse
from ..model.records import record

__all__ = ["PeriodicResponse", "scaled_change", "poincare_update", "fundamental_fields", "periodicity_fields",
           "periodicity_message"]


@record(kw_only=True)
class PeriodicResponse:
    """The steady periodic response of a time integration: its last period and how periodic it is.

    The fields every integrator reports (keyword-only); its result adds its
    own.  Arrays are left out of the repr (:func:`oscillator.model.records.record`).

    Attributes
    ----------
    freq_hz : float
        Excitation frequency [Hz].
    X, Y : complex
        Fundamental harmonic of (contact 0's) ``x(t)``, ``y(t)`` over the last
        period [m]: ``x ~ Re(X exp(i omega t))`` with ``t = 0`` at a period
        start of the excitation ``Q cos(omega t + alpha)``.
    amp_x, amp_y : float
        ``|X|``, ``|Y|`` [m] (the fundamental's amplitude).
    amp_x_p2p, amp_y_p2p : float
        Half the peak-to-peak excursion of ``x``, ``y`` over the last period [m].
    cycles : int
        Periods integrated (this call).
    periodicity_residual : float
        Poincare residual of the last period (relative, see module doc).
    residual_estimate : float
        Estimated remaining distance to the periodic state (relative).
    success : bool
        ``True`` if the periodicity criterion was met within ``max_periods``.
    message : str
    residual_history : ndarray, shape (cycles,)
        Poincare residual of each period.
    t : ndarray, shape (M,)
        Node times of the last period [s] (``M = steps_per_period``).
    q : ndarray, shape (M, N)
        Modal displacements over the last period [m].
    f : ndarray
        Contact forces on the ground over the last period [N] (shape: the result's).
    state : ndarray
        Final integrator state (pass as ``initial`` to continue).
    elapsed : float
        Wall time of the integration [s].
    """

    freq_hz: float
    X: complex
    Y: complex
    amp_x: float
    amp_y: float
    amp_x_p2p: float
    amp_y_p2p: float
    cycles: int = 0
    periodicity_residual: float = math.nan
    residual_estimate: float = math.nan
    success: bool = False
    message: str = ""
    residual_history: Optional[np.ndarray] = None
    t: np.ndarray
    q: np.ndarray
    f: np.ndarray
    state: Optional[np.ndarray] = None
    elapsed: float = 0.0


@kernel
def scaled_change(new, old, start, stop, scale, d):
    """``max(d, max_i |new[i] - old[i]| / scale)`` over ``start <= i < stop``.

    A NaN change propagates (a non-finite state is never periodic).

    Parameters
    ----------
    new, old : (M,) float
        The state at the end and at the start of the period.
    start, stop : int
        The part of the state compared.
    scale : float
        Its scale (``> 0``).
    d : float
        Residual of the parts compared so far.
    """
    for i in range(start, stop):
        x = abs(new[i] - old[i]) / scale
        if x > d or x != x:
            d = x
    return d


@kernel
def poincare_update(hist, p, res, min_periods, tol):
    """Record the residual of period ``p`` and test for periodicity.

    Parameters
    ----------
    hist : (max_periods,) float, in/out
        Residuals of the periods so far; ``hist[p - 1] = res`` on return.
    p : int
        The period just finished (``1, 2, ...``).
    res : float
        Its Poincare residual ``r_p``.
    min_periods : int
    tol : float

    Returns
    -------
    (rho, estimate, periodic)
        ``rho = r_p / r_{p-1}`` (NaN for the first period or after a zero
        residual), the estimated distance to the periodic state, and
        ``p >= min_periods and r_p < tol and estimate < tol``.
    """
    hist[p - 1] = res
    r_prev = hist[p - 2] if p >= 2 else -1.0
    if r_prev > 0.0:
        rho = res / r_prev
        est = res * rho / (1.0 - rho) if rho < 1.0 else res
    else:
        rho = math.nan
        est = math.inf if res > 0.0 else 0.0
    return rho, est, p >= min_periods and res < tol and est < tol


def fundamental_fields(x: np.ndarray, y: np.ndarray, omega: float, h: float) -> dict:
    """Fundamental harmonic and ellipse of the contact motion over one period.

    Parameters
    ----------
    x, y : (M,) float
        Contact displacement [m] at ``t_j = j h``, ``j = 0 .. M - 1``, one
        excitation period (``M h = 2 pi / omega``).
    omega : float
        Excitation frequency [rad/s].
    h : float
        Step [s].

    Returns
    -------
    dict
        ``X, Y`` (complex [m], ``x ~ Re(X exp(i omega t))``: the rectangle
        rule, exact for the sampled fundamental), ``amp_x = |X|``,
        ``amp_y = |Y|``, ``amp_x_p2p, amp_y_p2p`` (half the peak-to-peak
        excursions [m]) and the ellipse's ``a, b`` [m] and ``aspect_ratio``.
    """
    n = x.shape[0]
    ph = np.exp(-1j * omega * (np.arange(n) * h))
    X = complex(2.0 / n * np.dot(x, ph))
    Y = complex(2.0 / n * np.dot(y, ph))
    el = decompose_ellipse(np.array([X, Y]))
    return dict(X=X, Y=Y, amp_x=abs(X), amp_y=abs(Y),
                amp_x_p2p=0.5 * float(x.max() - x.min()), amp_y_p2p=0.5 * float(y.max() - y.min()),
                a=float(el.a), b=float(el.b), aspect_ratio=float(el.aspect_ratio))


def periodicity_message(periodic: bool, periods: int, residual: float, estimate: float,
                        tol: float) -> str:
    """``"periodic after P periods (residual R)"`` or why not."""
    if periodic:
        return f"periodic after {periods} periods (residual {residual:.2e})"
    return (f"not periodic after {periods} periods: residual {residual:.2e}, "
            f"estimate {estimate:.2e} > tol {tol:.1e}")


def periodicity_fields(periodic: bool, periods: int, residual: float, estimate: float, tol: float,
                       hist: np.ndarray) -> dict:
    """``cycles, periodicity_residual, residual_estimate, success, message, residual_history``."""
    return dict(cycles=int(periods), periodicity_residual=float(residual),
                residual_estimate=float(estimate), success=bool(periodic),
                message=periodicity_message(periodic, periods, residual, estimate, tol),
                residual_history=hist[:periods].copy())
