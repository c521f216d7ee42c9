"""Elliptical motion: steady states, stick-slip diagram and describing functions.

Dimensionless and isotropic throughout (Sections 3-4 of Yang & Menq 1998):
the relative motion is ``u_bar = k u / (mu n) = (a cos th, b sin th)`` in its
principal axes (``a >= b >= 0``, counter-clockwise), the force
``f_bar = f / (mu n)`` lies in the unit disk, and energies are in units of
``(mu n)^2 / k``.

Method (exact up to the integration tolerance, no "run a few cycles"):

* ``a <= 1``: fully stuck, ``f_bar = u_bar`` (the centred steady state).
* The steady state has the half-period symmetry ``f(th + pi) = -f(th)``.
* Stick-slip: a stick phase can only start (c = 0 in eq. 14) with ``f`` the
  outward unit normal of the ellipse, and only where the ellipse's radius of
  curvature is <= 1.  The half-cycle map from that slip-to-stick angle
  ``th_2`` -- exact stick (eq. 2), exit by the deflated quartic of Section
  2.2.1, slip by eq. (13) until c = 0 -- is a scalar map; its fixed point
  ``th_2' = th_2 + pi`` is found by Brent's method, so convergence does not
  depend on how slowly plain cycling would settle (near ``a = 1``).
* Full slip: the fixed point of the half-cycle map of the slip angle
  (``f(pi) = -f(0)``) by Newton's method, with the exact derivative
  ``exp(-int c dth) - 1`` of the variational equation; it is the steady
  state when ``c > 0`` all along it.
* Slip phases: RK4 on eq. (13) with a step ``<= min(pi/1024, 0.25/a)``;
  Fourier integrals (eq. 15) are quadratures carried by the integrator, stick
  phases are integrated in closed form.  Measured accuracy: see the tests
  (``tests/contact/test_ellipse.py``) -- about 1e-10 on the describing functions.
* Near ``a = b = 1`` (the corner of Figure 5) the deciding quantities (the
  lag of the force behind the phase, the slip rate, the stick-exit function)
  are of order ``a - 1`` and are formed from ``a - 1``, ``b - 1`` only, in the
  rotating frame of ``contact._ellipse_rel_kernels``: damping and energy keep
  their relative precision down to ``a = 1 + 2.2e-16`` (a negative value of
  round-off size, below 1e-13, is returned as 0).
* Large ``a`` (``> LARGE_A``, where the cost of the fixed-step RK4 grows like
  ``a``): the describing functions and ``b_crit`` are the large-``a``
  asymptotics of :mod:`contact.table` (rigid Coulomb plus its ``a^-1/2``
  correction; 2e-5 absolute, 1e-6 relative on ``b_crit``), the steady state
  the slaved solution plus an inner window (``contact._ellipse_far_kernels``).
  Every finite input up to :data:`MAX_AXIS` answers in bounded time (at most
  a few tens of ms; ``benchmarks/bench_limits.py``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
from scipy.optimize import brentq

from . import _ellipse_far_kernels as _far
from . import _ellipse_kernels as _cart
from . import _ellipse_orbit_kernels as _orb
from . import _ellipse_rel_kernels as _rel
from .validation import FrictionInputError, check_scalar
from .closed_forms import closed_form, rigid_coulomb_df
from .table import df_table_fields, full_slip_boundary_table

__all__ = [
    "DescribingFunction",
    "LARGE_A",
    "MAX_AXIS",
    "SteadyState",
    "describing_function",
    "df_table_namedtuple",
    "full_slip_boundary",
    "rigid_coulomb_df",
    "steady_state",
]

_TWOPI = 2.0 * math.pi
#: Major semi-axis above which :func:`describing_function` and
#: :func:`full_slip_boundary` give the large-``a`` asymptotics of
#: :mod:`contact.table` (its ``A``): the exact solver's cost grows like ``a``
#: (its RK4 step is ``0.25/a``), about 5 ms at ``a = 1000``.
LARGE_A = 1000.0
#: Largest semi-axis accepted: the energy per cycle (about ``4 (a + b)``) and
#: the squares of the large-``a`` window stay finite.
MAX_AXIS = 1e300


_hmax = _orb.hmax  # RK4 step of the slip ODE, min(pi/1024, 0.25/a)
_wrap_half = _orb.wrap_half  # an angle modulo pi, in (-pi/2, pi/2]
# Within ~1e-9 of b_crit the stick phases are so short that the stick-slip
# fixed point cannot be isolated (its slip phases graze c = 0); there the
# full-slip orbit, whose slip rate dips below zero by less than this, is used:
# the describing functions are C1 across the boundary, so the error is of the
# order of the (vanishing) stick phase.
_C_GRAZE = 1e-5
_ROUNDOFF = 1e-13  # largest negative damping/energy taken for round-off of zero (then 0)


@dataclass
class SteadyState:
    """Periodic steady state of the force for elliptical motion.

    Attributes
    ----------
    a, b : float
        Semi-axes of the dimensionless motion, as given.
    regime : str
        ``"stuck"`` (a <= 1), ``"stick-slip"`` or ``"slip"`` (full slip).
    theta : ndarray, shape (M,)
        Phase angles over one period, ``[0, 2 pi]`` [rad].
    f : ndarray, shape (M, 2)
        Dimensionless force ``f / (mu n)`` on the ground, (u, v) components.
    sticking : ndarray of bool, shape (M,)
        True where the contact sticks.
    transitions : ndarray, shape (K,)
        Transition angles in ``[0, 2 pi)``, sorted [rad].
    transition_kinds : tuple of str
        ``"stick-to-slip"`` or ``"slip-to-stick"`` for each transition.
    energy : float
        Dissipated energy per cycle, in units of ``(mu n)^2 / k``.
    swapped : bool
        True if ``b > a`` was given: the axes were swapped (u is then the
        given v axis and v the given -u axis, see :func:`describing_function`).
    success : bool
    message : str
    residual : float
        Fixed-point residual of the half-cycle map [rad].
    iterations : int
        Half-cycle map evaluations used.
    """

    a: float
    b: float
    regime: str
    theta: np.ndarray
    f: np.ndarray
    sticking: np.ndarray
    transitions: np.ndarray
    transition_kinds: tuple
    energy: float
    swapped: bool = False
    success: bool = True
    message: str = ""
    residual: float = 0.0
    iterations: int = 0
    _integrals: np.ndarray = field(default=None, repr=False)


class DescribingFunction(NamedTuple):
    """Non-linear spring resistance and friction damping (eq. 15).

    ``f_u ~ fs_u cos th - fc_u sin th``, ``f_v ~ fs_v sin th + fc_v cos th``
    for ``u_bar = (a cos th, b sin th)``; all dimensionless (force / mu n),
    ``energy`` per cycle in units of ``(mu n)^2 / k``; it equals
    ``pi (a fc_u + b fc_v)``.
    """

    a: float
    b: float
    fs_u: float
    fc_u: float
    fs_v: float
    fc_v: float
    energy: float
    regime: str
    swapped: bool


# --------------------------------------------------------------- validation
def _check_ab(a, b) -> tuple[float, float, bool]:
    a = check_scalar("a", a, maximum=MAX_AXIS)
    b = check_scalar("b", b, maximum=MAX_AXIS)
    if b > a:
        return b, a, True
    return a, b, False


# ------------------------------------------------------------ full slip
def _full_slip_orbit(a: float, b: float):
    """Fixed point of the full-slip half-cycle map; returns (phi0, out, it, res).

    See ``contact._ellipse_orbit_kernels.full_slip_orbit`` (Newton's method;
    rotating frame near ``a = b = 1``; ``out`` is the record of the orbit).
    """
    out = np.empty(11)
    phi, it, res = _orb.full_slip_orbit(a, b, out)
    return phi, out, it, res


def _full_slip_orbit_robust(a: float, b: float):
    """:func:`_full_slip_orbit`, with a bracketing fallback where Newton fails.

    See ``contact._ellipse_orbit_kernels.full_slip_orbit_robust`` (scan of the
    slip angle and bisection); returns (phi0, out, it, res).
    """
    out = np.empty(11)
    phi, it, res = _orb.full_slip_orbit_robust(a, b, out)
    return phi, out, it, res


def _full_slip_cmin(a: float, b: float) -> float:
    """Minimum slip rate c (eq. 14) on the full-slip orbit; -1 if none is found.

    Without a periodic full-slip orbit (the half-cycle map of the slip angle
    has no fixed point: seen for a close to 1 and b well below a) the
    steady state cannot be full slip.  Newton's method only (no bracketing
    fallback): near b_crit it agrees with the fallback on the sign of the
    minimum (checked on 600 random points within 1e-9..1e-1 of b_crit).
    """
    _, out, _, res = _full_slip_orbit(a, b)
    if not abs(res) < 1e-10:
        return -1.0
    return out[8]


# ------------------------------------------------------------ stick-slip
_corner = _orb.corner  # near a = b = 1: the rotating-frame kernels


def _stick_slip_orbit(a: float, b: float):
    """Fixed point of the stick-slip half-cycle map, or None.

    See ``contact._ellipse_orbit_kernels.stick_slip_orbit`` (accelerated plain
    iteration of the map that cycling is).  Returns (th2, out, evaluations,
    residual) or None if the iteration runs into full slip (no stick within
    four cycles) or does not converge.
    """
    out = np.empty(13)
    found, count, res = _orb.stick_slip_orbit(a, b, _corner(a, b), out)
    if not found:
        return None
    return out[11], out, count, res


# --------------------------------------------------------------- solvers
def _solve(a: float, b: float):
    """Regime and orbit data for a >= b >= 0 (validated).

    ``b^2 > a`` means a curvature radius > 1 everywhere on the ellipse, so no
    stick phase can start (a stick can begin only where c = 0 and the
    radius of curvature is <= 1): full slip.  Otherwise the stick-slip
    iteration either converges or runs into full slip.
    """
    if a <= 1.0:
        return "stuck", None
    if b * b <= a:
        ss = _stick_slip_orbit(a, b)
        if ss is not None:
            return "stick-slip", ss
    return "slip", _full_slip_orbit_robust(a, b)


def _check_solution(regime: str, data) -> tuple[bool, str]:
    if regime == "stuck":
        return True, "fully stuck (a <= 1)"
    res = data[3]
    if not abs(res) < 1e-9:
        return False, f"fixed-point residual {res:.3g} rad above 1e-9"
    # c dips below zero by less than _C_GRAZE of its mean (of order a - 1 near a = b = 1)
    if regime == "slip" and data[1][8] < -_C_GRAZE * min(1.0, data[1][7] / math.pi):
        return False, f"full-slip orbit has c < 0 (min {data[1][8]:.3g}): no valid steady state found"
    return True, f"converged ({regime}, residual {res:.2g} rad)"


def _df_from(a: float, b: float, regime: str, data) -> tuple:
    if regime == "stuck":
        return a, 0.0, b, 0.0, 0.0
    out = data[1]  # stick-slip and full slip both store I_uc..I_vc, I_c at 3..7
    I = out[3:7].copy()
    W = 2.0 * out[7]
    if regime == "stick-slip":
        # the half cycle [th2, th2'] closes to the fixed-point residual, not
        # exactly to pi: extend the integrals by the gap with the end force (the
        # gap times an O(1) integrand matters where the functions deviate from
        # the stuck ones by less, near a = b = 1)
        t1, g1 = out[2], out[0]
        dt = (out[11] + math.pi) - t1
        cg, sg, ct, st = math.cos(g1), math.sin(g1), math.cos(t1), math.sin(t1)
        I += dt * np.array([cg * ct, cg * st, sg * st, sg * ct])
    # full-cycle integrals are twice the half-cycle ones (f(th+pi) = -f(th))
    fs_u = 2.0 * I[0] / math.pi
    fc_u = -2.0 * I[1] / math.pi
    fs_v = 2.0 * I[2] / math.pi
    fc_v = 2.0 * I[3] / math.pi
    # damping and energy are >= 0; a negative value here is round-off of a
    # vanishing one (|value| < 1e-30 near a = 1 + 1e-16, b << 1): clip it
    return fs_u, _nonneg(fc_u), fs_v, _nonneg(fc_v), _nonneg(W)


def _nonneg(x: float) -> float:
    return 0.0 if -_ROUNDOFF <= x < 0.0 else x


def df_table_namedtuple(a, b, *, table=None) -> DescribingFunction:
    """Tabulated describing functions (:func:`contact.table.df_table_fields`) as a NamedTuple.

    Fields are arrays of the broadcast shape for array input (floats, a
    ``str`` regime and a ``bool`` for scalar input); ``table`` a
    :class:`contact.table.DFTable` (default: the shipped one).  Used by
    ``describing_function(a, b, method="table")``.
    """
    return DescribingFunction(**df_table_fields(a, b, table=table))


def describing_function(a, b, method: str = "exact", *, closed_forms: bool = True, large_a: bool = True):
    """Describing functions of the contact for elliptical motion (eq. 15).

    Parameters
    ----------
    a, b : float (array_like with ``method="table"``)
        Semi-axes of the dimensionless motion ``u_bar = k u / (mu n) =
        (a cos th, b sin th)`` [1], ``>= 0``.  ``b > a`` is accepted: the
        axes are swapped (the major axis becomes u), which swaps the (u) and
        (v) pairs of functions; ``swapped`` says so.
        Finite and ``<= MAX_AXIS`` (the energy ``~4 (a + b)`` must be finite).
    method : {"exact", "table"}
        ``"exact"``: steady state by the fixed-point solvers of this module
        (~1e-10) for ``max(a, b) <= LARGE_A``, beyond the large-``a``
        asymptotics of :mod:`contact.table` (rigid-Coulomb limit plus its
        ``a^-1/2`` correction, continued from the table at ``a = 1000``):
        absolute error below 2e-5 (measured against the exact solver at
        ``a = 1e3 .. 3e4``: at most 9e-6, at ``b ~ 3 sqrt(a)``); the exact
        solver's cost grows like
        ``a`` (5 ms at ``a = 1000``, 30 ms at ``1e4``).  ``"table"``: C1
        interpolation in the shipped table (vectorized, abs. error <= 1e-4, see
        :mod:`contact.table`).
    closed_forms : bool
        Use the exact closed forms where they apply (``a <= 1`` stuck; circle
        ``b == a``, eqs. 22-23; 1D ``b == 0``, eqs. 28-29).  ``False`` forces
        the general path (used by the tests to check one against the other;
        for ``a > LARGE_A`` that is the asymptotics).
    large_a : bool
        Use the large-``a`` asymptotics beyond ``LARGE_A`` (default).  ``False`` runs the exact
        fixed-point solvers at any ``a`` (their cost grows like ``a``; the reference of the
        asymptotics in ``benchmarks/bench_limits.py``).

    Returns
    -------
    DescribingFunction
        ``fs_u, fc_u, fs_v, fc_v`` [1], ``energy`` per cycle [(mu n)^2/k] and
        the regime (``"stuck"``, ``"stick-slip"``, ``"slip"``).

    Notes
    -----
    .. math::

        \\bar f_s^u = \\frac1\\pi\\oint \\bar f^u\\cos\\theta\\,d\\theta,\\quad
        \\bar f_c^u = -\\frac1\\pi\\oint \\bar f^u\\sin\\theta\\,d\\theta,\\quad
        \\bar f_s^v = \\frac1\\pi\\oint \\bar f^v\\sin\\theta\\,d\\theta,\\quad
        \\bar f_c^v = \\frac1\\pi\\oint \\bar f^v\\cos\\theta\\,d\\theta,

    and the dissipated energy is ``W = pi (a fc_u + b fc_v)``.  Damping and
    energy are ``>= 0``.  Time: bounded for every finite input (at most a few
    tens of ms, see ``benchmarks/bench_limits.py``).

    Raises
    ------
    FrictionInputError
        ``a`` or ``b`` not real, not finite, negative or above ``MAX_AXIS``;
        an unknown ``method``.
    RuntimeError
        If the fixed-point solvers do not converge (not seen on random
        samples of ``0 <= b <= a <= LARGE_A``, including ``a - 1`` down to
        2.2e-16); the CLI reports it with exit code 1.
    """
    if method == "table":
        return df_table_namedtuple(a, b)
    if method != "exact":
        raise FrictionInputError(f"`method` must be 'exact' or 'table', got {method!r}")
    a, b, swapped = _check_ab(a, b)
    cf = closed_form(a, b) if closed_forms else None
    if cf is None and a <= 1.0:
        cf = closed_form(a, b)
    if cf is not None:
        fs_u, fc_u, fs_v, fc_v, W, regime = cf
    elif a > LARGE_A and large_a:  # large-a asymptotics (rigid Coulomb + a^-1/2 correction)
        t = df_table_fields(a, b)
        fs_u, fc_u, fs_v, fc_v, W, regime = (t[k] for k in ("fs_u", "fc_u", "fs_v", "fc_v", "energy", "regime"))
    else:
        regime, data = _solve(a, b)
        ok, msg = _check_solution(regime, data)
        if not ok:  # pragma: no cover - not seen on 0 <= b <= a <= 1000
            raise RuntimeError(f"describing_function({a!r}, {b!r}): {msg}")
        fs_u, fc_u, fs_v, fc_v, W = _df_from(a, b, regime, data)
    if swapped:
        fs_u, fc_u, fs_v, fc_v = fs_v, fc_v, fs_u, fc_u
        a, b = b, a
    return DescribingFunction(float(a), float(b), float(fs_u), float(fc_u), float(fs_v),
                              float(fc_v), float(W), regime, swapped)


def _orbit_samples(a: float, b: float, regime: str, data, theta: np.ndarray):
    """Force and stick flags at ``theta`` on the orbit ``data`` of :func:`_solve`; transition pairs."""
    h = _hmax(a)
    f = np.empty((theta.size, 2))
    sticking = np.zeros(theta.size, dtype=bool)
    if regime == "stick-slip":
        th2, out, it, res = data
        t_exit, t_end = out[1], out[2]
        start = th2
        # the stick-start force (cos beta, sin beta) = f_exit - (u(exit) - u(th2))
        ex, ey, psi = out[9], out[10], out[12]  # psi: rotating frame only
        d = (ex - a * math.cos(t_exit), ey - b * math.sin(t_exit))
    else:
        phi0, out, it, res = data
        start = t_exit = 0.0
        t_end = math.pi
        d = (0.0, 0.0)
        ex, ey, psi = math.cos(phi0), math.sin(phi0), phi0
    # map every sample to the half cycle [start, start + pi)
    rel = (theta - start) % _TWOPI
    sign = np.where(rel >= math.pi, -1.0, 1.0)
    rel = np.where(rel >= math.pi, rel - math.pi, rel)
    tq = start + rel
    buf = np.empty(11)
    cur_t, cx, cy = t_exit, ex, ey
    cart = not _corner(a, b)
    for idx in np.argsort(tq):
        t = tq[idx]
        if t <= t_exit and regime == "stick-slip":
            fx = a * math.cos(t) + d[0]
            fy = b * math.sin(t) + d[1]
            sticking[idx] = True
        else:
            if t > cur_t and cart:  # slip on, in the frame the orbit was found in
                _cart.ell_slip(a, b, cur_t, cx, cy, t, h, False, buf)
                cur_t, cx, cy = t, buf[1], buf[2]
            elif t > cur_t:  # rotating frame, lag psi = phi - th
                _rel.rel_slip(a, b, cur_t, psi, t, h, False, buf)
                cur_t, cx, cy, psi = t, buf[1], buf[2], psi + buf[10]
            fx, fy = cx, cy
        f[idx] = sign[idx] * fx, sign[idx] * fy
    pairs = []
    if regime == "stick-slip":
        pairs = [(t_exit, "stick-to-slip"), (t_end, "slip-to-stick"),
                 (t_exit + math.pi, "stick-to-slip"), (t_end + math.pi, "slip-to-stick")]
    return f, sticking, pairs


def _far_samples(a: float, b: float, theta: np.ndarray):
    """:func:`_orbit_samples` for ``a > LARGE_A`` (``contact._ellipse_far_kernels``); + regime, steps."""
    W = _far.far_window(a, b)[0]
    # half cycle [-W, pi - W), the window around th = 0 first (W may be far
    # below the resolution of pi: reduce modulo pi first, then shift)
    k = np.floor(theta / math.pi)
    rel = theta - k * math.pi
    sign = np.where(k % 2 == 0, 1.0, -1.0)
    late = rel >= math.pi - W
    tq = np.where(late, rel - math.pi, rel)
    sign = np.where(late, -sign, sign)
    order = np.argsort(tq)
    fs = np.empty((theta.size, 2))
    st = np.zeros(theta.size, dtype=bool)
    tr = np.empty(2)
    steps = _far.far_sample(a, b, np.ascontiguousarray(tq[order]), fs, st, tr)
    f = np.empty_like(fs)
    sticking = np.empty_like(st)
    f[order] = fs * sign[order, None]
    sticking[order] = st
    pairs = []
    if not math.isnan(tr[0]):
        pairs = [(tr[0], "stick-to-slip"), (tr[1], "slip-to-stick"),
                 (tr[0] + math.pi, "stick-to-slip"), (tr[1] + math.pi, "slip-to-stick")]
    return f, sticking, pairs, ("stick-slip" if pairs else "slip"), steps


def steady_state(a, b, n_points: int = 721) -> SteadyState:
    """Periodic steady-state force for the elliptical motion (Figures 3-4).

    Parameters
    ----------
    a, b : float
        Semi-axes of the dimensionless motion [1], finite, ``>= 0`` and
        ``<= MAX_AXIS`` (``b > a`` swaps the axes).
    n_points : int
        Number of samples of the period ``[0, 2 pi]``, ``2 <= n_points <= 10**7``.

    Returns
    -------
    SteadyState

    Notes
    -----
    For ``max(a, b) <= LARGE_A`` the orbit of :func:`describing_function`'s
    solver (force to ~1e-10).  Beyond, the slip ODE is stiff (the force
    follows the velocity within ``dth ~ 1/a``): the force is the slaved
    (quasi-static) solution except in a window of width ``~ 2 sqrt(2000/a)``
    around the reversals, where the full stick-slip problem is integrated
    from the slaved force (``contact._ellipse_far_kernels``), in bounded time
    (about 1-2 ms for any ``a``); measured against the exact solver at
    ``a = 1.5e3 .. 2e4``: force within 6e-10.  The ``energy`` is then the one
    of :func:`describing_function` (its large-``a`` asymptotics, 2e-5
    absolute on the describing functions), ``residual`` 0 and ``iterations``
    the RK4 steps taken.
    """
    a, b, swapped = _check_ab(a, b)
    if (isinstance(n_points, bool) or not isinstance(n_points, (int, np.integer))
            or not 2 <= n_points <= 10 ** 7):
        raise FrictionInputError(f"`n_points` must be an integer in [2, 10**7], got {n_points!r}")
    theta_given = np.linspace(0.0, _TWOPI, int(n_points))
    # swapped: internal axes (p, q) = (v, -u) and theta_int = theta - pi/2
    theta = theta_given - 0.5 * math.pi if swapped else theta_given
    pairs: list = []
    if a <= 1.0:
        regime, res, it, energy = "stuck", 0.0, 0, 0.0
        f = np.column_stack([a * np.cos(theta), b * np.sin(theta)])
        sticking = np.ones(theta.size, dtype=bool)
        success, msg = True, "fully stuck (a <= 1)"
    elif a > LARGE_A:
        f, sticking, pairs, regime, it = _far_samples(a, b, theta)
        energy = float(df_table_fields(a, b)["energy"])
        res, success, msg = 0.0, True, "large a: slaved force with an inner window at the reversals"
    else:
        regime, data = _solve(a, b)
        f, sticking, pairs = _orbit_samples(a, b, regime, data, theta)
        res, it, energy = data[3], data[2], _df_from(a, b, regime, data)[4]
        success, msg = _check_solution(regime, data)
    if swapped:
        # back to the caller's axes: u = -q, v = p, theta = theta_int + pi/2
        f = np.column_stack([-f[:, 1], f[:, 0]])
        pairs = [(t + 0.5 * math.pi, k) for t, k in pairs]
        a, b = b, a
    pairs = sorted(((t % _TWOPI, k) for t, k in pairs))
    trans = np.array([t for t, _ in pairs], dtype=float)
    kinds = tuple(k for _, k in pairs)
    return SteadyState(a=a, b=b, regime=regime, theta=theta_given, f=f, sticking=sticking,
                       transitions=trans, transition_kinds=kinds, energy=float(energy),
                       swapped=swapped, success=success, message=msg, residual=float(res),
                       iterations=int(it))


def full_slip_boundary(a, tol: float = 1e-10) -> float:
    """Critical minor semi-axis above which the steady state slips throughout.

    The boundary of Figure 5: for ``b > b_crit(a)`` the slip rate ``c``
    (eq. 14) of the full-slip periodic solution stays positive; at
    ``b = b_crit`` its minimum touches zero.

    Parameters
    ----------
    a : float
        Major semi-axis [1], ``> 1`` and finite (for ``a <= 1`` the contact is
        stuck for every ``b <= a``).
    tol : float
        Absolute tolerance of the root finding [1], finite and ``> 0``.

    Returns
    -------
    float
        ``b_crit``, with ``0 < b_crit < min(a, sqrt(a))``: above ``sqrt(a)``
        the ellipse's radius of curvature exceeds 1 everywhere and no stick
        phase can start.

    Notes
    -----
    Three ranges (time bounded for every finite ``a``: about 1-15 ms):

    * ``1 + 1e-5 < a <= 1000``: Brent's method on the minimum of ``c`` (Hermite
      refined) to ``tol`` plus 1e-15 relative, bracketed around the tabulated
      boundary; good to about 1e-9 with the default ``tol``.
    * ``1 < a <= 1 + 1e-5``: the expansion ``b_crit = 1/a + (15/8) e^2 - 7.3 e^3``,
      ``e = a - 1``, fitted to this solver (``e = 3e-6 .. 1e-2``); error below
      ``1e-15`` there (the root finding could not resolve more near ``b = 1``).
    * ``a > 1000``: the large-``a`` form of the table,
      ``sqrt(a) (c0 + c1 rho + c2 rho^2)``, ``rho = sqrt(1000/a)``, through
      exact values at ``a = 1e3, 1e4, 1e5``: relative error below 1e-6
      (``b_crit / sqrt(a) -> 0.47657`` as ``a -> inf``).
    """
    a = check_scalar("a", a)
    if not a > 1.0:
        raise FrictionInputError(
            f"`a` must be > 1 (for a <= 1 the contact is stuck for every b <= a), got {a!r}")
    tol = check_scalar("tol", tol, minimum=0.0, strict=True)
    e = a - 1.0
    if a > LARGE_A:
        return float(full_slip_boundary_table(a))
    if e <= 1e-5:
        return 1.0 / a + e * e * (1.875 - 7.3 * e)

    memo: dict = {}

    def cmin(b: float) -> float:
        if b not in memo:  # b = 0: 1D motion, never full slip
            memo[b] = -1.0 if b <= 0.0 else _full_slip_cmin(a, b)
        return memo[b]

    top = min(a, math.sqrt(a))
    guess = 1.0 / a + 1.875 * e * e if e < 1e-2 else float(full_slip_boundary_table(a))
    lo, hi, flo, fhi = 0.0, top, -1.0, None
    for w in (1e-6, 1e-4, 1e-2):  # bracket around the tabulated value (error < 3e-7) or e^2 form
        lo_w, hi_w = max(0.0, guess - w * guess), min(top, guess + w * guess)
        f1, f2 = cmin(lo_w), cmin(hi_w)
        if f1 <= 0.0 < f2:
            lo, hi, flo, fhi = lo_w, hi_w, f1, f2
            break
    if fhi is None and not cmin(top) > 0.0:  # pragma: no cover - not seen
        top = hi = a
    if flo == 0.0:
        return lo
    return float(brentq(cmin, lo, hi, xtol=tol, rtol=1e-15, maxiter=200))
