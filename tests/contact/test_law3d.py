"""Tests of the 3D contact :class:`contact.law3d.Contact3D` (issue 14, the element): its own physics.

The invariants it shares with :class:`contact.Contact2D` (force within the limit, energy,
subdivision, bad input), its reduction to ``Contact2D``, state carry, rotation and the energy
balance by quadrature are in ``tests/contact/test_law.py`` (section "both dimensions"), with
the references below.

Reference values and their sources
----------------------------------
* ``u_z = 0`` (any ``kn``) or shape (N, 2): :class:`contact.Contact2D` with
  normal load ``n0`` (Yang & Menq 1998, eqs. 1-9), itself tested in
  ``tests/contact/test_law.py``.
* Closed forms of the model: pure normal unloading at fixed ``u_t`` gives
  ``|f| = mu n`` along the stuck direction once ``mu n < |f0|`` and releases
  ``(|f0|^2 - (mu n_min)^2) / (2 k)``; opening gives ``f = 0`` and ``w = u_t``;
  closing restarts from zero force (stick ``f = k (u_t - u_t(s_c))`` if
  ``k |du| <= mu kn du_z``, else slip along ``du`` with ``|f| = mu n``).
* An independent ODE integration of the law (``ode_reference``): stick is
  ``f = f_0 + k (u_t - u_t0)`` with the stick-to-slip point found by
  ``brentq`` on ``|f| - mu n``; slip integrates ``f' = k (du - lambda e)``,
  ``lambda = du.e - R_1/k`` (the consistency condition ``d|f|/ds = dR/ds``)
  with SciPy DOP853 (rtol 1e-12) and a terminal event at ``lambda = 0``,
  energy ``E' = R lambda``.  It shares no code or formula with the kernel's
  closed form (no angle, no ``tan(phi/2)``, no series).
* 10^5 backward-Euler substeps of the return mapping of ``Contact2D``
  (through the anisotropic kernel with a ``1e-9`` anisotropy): first order,
  error ``~C |k du| / 10^5``.
* The energy integral ``G`` against mpmath quadrature (30 digits).
* Invariants (|f_t| <= mu n, n >= 0, dissipated energy never decreasing,
  subdivision, state carry, rotation) follow from the model.

Default parameters: ``kt = 10 N/m``, ``kn = 20 N/m``, ``mu = 0.5``,
``n0 = 2 N``: ``mu n0 = 1 N``, stick length ``mu n0 / kt = 0.1 m``, opening at
``u_z = -n0 / kn = -0.1 m``.  ``ROUND = 1e-12`` relative to the largest slip
limit on the path: every segment is a few dozen floating-point operations
with relative error ~1e-16 on forces bounded by ``mu n``; paths have at most
a few hundred segments.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from contact import FrictionInputError
from contact import _law3d_kernels as k3
from contact.law3d import Contact3D, ContactState3D, PathResult3D

KT = 10.0          # [N/m]
KN = 20.0          # [N/m]
MU = 0.5           # [1]
N0 = 2.0           # [N]
ELL = MU * N0 / KT  # stick length scale [m]
ZL = N0 / KN       # normal displacement that opens the contact [m]
ROUND = 1e-12
KANISO = np.array([[20.0, 5.0], [5.0, 10.0]])


# --------------------------------------------------------------------------- helpers
def rmax(u, mu=MU, n0=N0, kn=KN):
    """Largest slip limit on the path [N] (the force scale of the tolerances)."""
    return max(mu * max(0.0, n0 + kn * float(np.max(u[:, 2]))), 1e-300)


def ode_reference(u, k, mu, n0, kn, f0=(0.0, 0.0)):
    """Event-driven integration of the law (see the module docstring); returns (f, energy, slip)."""
    u = np.asarray(u, float)
    f = np.array(f0, float)
    e = 0.0
    fs, es, ss = [np.r_[f, max(0.0, n0 + kn * u[0, 2])]], [0.0], [0.0]
    for i in range(1, len(u)):
        du = u[i, :2] - u[i - 1, :2]
        Na, Nb = n0 + kn * u[i - 1, 2], n0 + kn * u[i, 2]
        dl = math.hypot(*du)
        R1 = mu * (Nb - Na)

        def R(s):
            return mu * (Na + (Nb - Na) * s)
        sl = 0.0
        s, send = 0.0, 1.0
        if Na <= 0.0:
            if Nb <= 0.0:
                f = np.zeros(2)
                fs.append(np.r_[f, 0.0]), es.append(e), ss.append(dl)
                continue
            s = Na / (Na - Nb)
            sl += s * dl
            f = np.zeros(2)
        opens = Na > 0.0 >= Nb
        if opens:
            send = Na / (Na - Nb)
        while s < send * (1 - 1e-13):
            fn = math.hypot(*f)
            lam0 = (f @ du / fn if fn > 0 else dl) - R1 / k
            if fn >= R(s) * (1 - 1e-9) and lam0 > 0:   # slip (ODE)
                def rhs(ss_, y):
                    e_ = y[:2] / math.hypot(y[0], y[1])
                    lam = e_ @ du - R1 / k
                    return np.r_[k * (du - lam * e_), R(ss_) * lam, lam]

                def stop(ss_, y):
                    return y[:2] @ du / math.hypot(y[0], y[1]) - R1 / k
                stop.terminal, stop.direction = True, -1
                if fn == 0.0:
                    f = 1e-300 * du / dl
                end = send * (1 - 1e-9) if opens else send
                sol = solve_ivp(rhs, (s, end), np.r_[f, e, sl], method="DOP853", rtol=1e-12,
                                atol=1e-14 * max(1.0, R(s)), events=stop)
                f, e, sl, s = sol.y[:2, -1], sol.y[2, -1], sol.y[3, -1], sol.t[-1]
                f = f * R(s) / math.hypot(*f)
                if sol.status != 1:
                    if opens:  # the last 1e-9 before the opening, at the final slip rate
                        sl += (f @ du / math.hypot(*f) - R1 / k) * (send - s)
                    break
                s += 1e-12  # past the slip-to-stick point
            else:                                       # stick until |f| reaches R
                def h(x, f=f, s=s):
                    return math.hypot(*(f + k * du * (x - s))) - R(x)
                grid = np.linspace(s, send, 4001)[1:]
                pos = [x for x in grid if h(x) > 0]
                if not pos:
                    f = f + k * du * (send - s)
                    s = send
                    break
                hi = pos[0]
                lo = max(s, hi - (send - s) / 4000)
                sx = brentq(h, lo, hi, xtol=1e-15) if h(lo) < 0 else lo
                f = f + k * du * (sx - s)
                f = f * R(sx) / math.hypot(*f)
                s = sx
        if opens:
            f = np.zeros(2)
            sl += (1 - send) * dl
        fs.append(np.r_[f, max(0.0, Nb)]), es.append(e), ss.append(sl)
    return np.array(fs), np.array(es), np.array(ss)


# ======================================================================= closed forms
def test_pure_normal_unloading_and_reloading():
    """Fixed u_t, u_z down then up: |f| = mu n once mu n < |f0|, direction kept; then stuck."""
    f0 = np.array([0.48, -0.64])                 # |f0| = 0.8 mu n0
    uz = np.r_[np.linspace(0.0, -0.06, 13), np.linspace(-0.06, 0.04, 11)[1:]]
    u = np.c_[np.full(len(uz), 0.3), np.full(len(uz), -0.2), uz]
    res = Contact3D(KT, KN, MU, N0).simulate_path(u, f0=f0)
    R = MU * np.maximum(0.0, N0 + KN * uz)
    expect = np.minimum.accumulate(np.minimum(1.0, R / 0.8)) * 0.8   # |f| = min over history
    np.testing.assert_allclose(np.hypot(res.f[:, 0], res.f[:, 1]), expect, rtol=1e-14, atol=1e-15)
    np.testing.assert_allclose(res.f[:, :2] / expect[:, None], np.tile(f0 / 0.8, (len(u), 1)), rtol=1e-14)
    Rmin = MU * (N0 - KN * 0.06)
    np.testing.assert_allclose(res.energy[-1], (0.8 ** 2 - Rmin ** 2) / (2 * KT), rtol=1e-14)
    np.testing.assert_allclose(res.slip.sum(), (0.8 - Rmin) / KT, rtol=1e-14)
    # mu n = |f0| at sample 4 (u_z = -0.02): stuck until there, slipping down to u_z = -0.06, stuck after
    assert np.all(res.phase[:5] == "stick") and np.all(res.phase[5:13] == "slip")
    assert np.all(res.phase[13:] == "stick")


def test_opening_then_closing_sticks_from_zero():
    """Open: f = 0, w = u_t; at closing s_c the force restarts from 0 (slow tangential motion: stick)."""
    u = np.array([[0.0, 0.0, 0.0], [0.05, 0.02, 0.0], [0.08, 0.03, -0.2], [0.10, 0.0, -0.15],
                  [0.11, 0.01, 0.1]])
    c = Contact3D(KT, KN, MU, N0)
    res = c.simulate_path(u)
    assert list(res.phase) == ["stick", "stick", "open", "open", "stick"]
    np.testing.assert_array_equal(res.f[2:4, :2], 0.0)
    np.testing.assert_array_equal(res.w[2:4], u[2:4, :2])
    # closing: N = n0 + kn u_z = -1 -> 4 crosses 0 at s_c = 0.2; k |du| = 0.14 <= mu kn dz = 2.5
    sc = 0.2
    uc = u[3, :2] + sc * (u[4, :2] - u[3, :2])
    np.testing.assert_allclose(res.f[4, :2], KT * (u[4, :2] - uc), rtol=1e-14, atol=1e-16)
    np.testing.assert_allclose(res.slip[4], sc * math.hypot(*(u[4, :2] - u[3, :2])), rtol=1e-14)


def test_closing_with_fast_tangential_motion_slips_along_du():
    """k |du| > mu kn du_z at closing: f = R(s) du/|du| (phi = 0), energy ((v - R1)/k) R_b (1 - s_c)/2."""
    u = np.array([[0.0, 0.0, -0.2], [0.6, 0.8, 0.05]])
    res = Contact3D(KT, KN, MU, N0).simulate_path(u)
    Na, Nb = N0 - KN * 0.2, N0 + KN * 0.05
    sc = Na / (Na - Nb)
    v, R1, Rb = KT * 1.0, MU * (Nb - Na), MU * Nb
    assert v > R1 and res.phase[1] == "slip"
    np.testing.assert_allclose(res.f[1], [Rb * 0.6, Rb * 0.8, Nb], rtol=1e-14)
    np.testing.assert_allclose(res.energy[1], (v - R1) / KT * Rb * (1 - sc) / 2, rtol=1e-13)
    np.testing.assert_allclose(res.slip[1], sc + (v - R1) / KT * (1 - sc), rtol=1e-13)


def test_rising_load_turns_slip_into_stick():
    """Slipping, then a segment with k du.e < R_1 (load rising fast): stick, f = f + k du exactly."""
    u = np.array([[0.0, 0.0, 0.0], [0.5, 0.0, 0.0], [0.51, 0.0, 0.05]])
    res = Contact3D(KT, KN, MU, N0).simulate_path(u)
    assert list(res.phase) == ["stick", "slip", "stick"]
    np.testing.assert_allclose(res.f[2, :2], [MU * N0 + KT * 0.01, 0.0], rtol=1e-15)
    assert res.energy[2] == res.energy[1]


def test_load_drop_alone_forces_slip_with_tangential_motion():
    """A falling load slips a stuck contact even while du points into the disk (lambda = du.e - R1/k > 0)."""
    u = np.array([[0.0, 0.0, 0.0], [0.08, 0.0, 0.0], [0.075, 0.0, -0.05]])
    res = Contact3D(KT, KN, MU, N0).simulate_path(u)
    assert res.phase[2] == "slip"
    np.testing.assert_allclose(res.f[2, :2], [MU * (N0 - KN * 0.05), 0.0], rtol=1e-14)


def test_zero_friction_and_zero_preload():
    """mu = 0: no tangential force, the slip point follows u_t; n0 = 0, u_z <= 0: open."""
    u = np.array([[0.0, 0.0, 0.0], [0.1, 0.0, 0.01], [0.1, 0.0, -0.2], [0.2, 0.1, 0.0]])
    res = Contact3D(KT, KN, 0.0, N0).simulate_path(u)
    np.testing.assert_array_equal(res.f[:, :2], 0.0)
    assert list(res.phase) == ["stick", "slip", "open", "slip"]
    np.testing.assert_array_equal(res.energy, 0.0)
    np.testing.assert_array_equal(res.w, u[:, :2])
    c0 = Contact3D(KT, KN, 0.0, N0)
    a = c0.simulate_path(u[:2])
    b = c0.simulate_path(u[2:, :2], a.state)   # (N, 2) after (N, 3): u_z returns to 0
    np.testing.assert_array_equal(b.state.u, [0.2, 0.1, 0.0])
    assert list(b.phase) == ["stick", "slip"] and np.all(b.f[:, 2] == N0)
    with pytest.raises(FrictionInputError, match=r"`u` must be finite, got nan at index \(1, 0\)"):
        c0.simulate([[0.0, 0.0, 0.0], [np.nan, 0.0, 0.0]])
    res = Contact3D(KT, KN, MU, 0.0).simulate_path(u)
    assert list(res.phase[[0, 2, 3]]) == ["open", "open", "open"]
    np.testing.assert_array_equal(res.f[[0, 2, 3]], 0.0)


# ======================================================================= references
def _ode_cases():
    rng = np.random.default_rng(2024)
    for i in range(24):
        sc = [0.03, 0.3, 1.0, 3.0][i % 4] * ELL
        scz = [0.05, 0.3, 1.0][i % 3] * ZL
        yield np.cumsum(rng.normal(size=(7, 3)) * [sc, sc, scz], axis=0)


@pytest.mark.parametrize("u", list(_ode_cases()))
def test_against_ode_reference(u):
    """Force, energy and slip travel agree with the ODE integration of the law to 1e-9 (its rtol 1e-12)."""
    res = Contact3D(KT, KN, MU, N0).simulate_path(u)
    f, e, sl = ode_reference(u, KT, MU, N0, KN)
    scale = rmax(u)
    np.testing.assert_allclose(res.f, f, rtol=0, atol=1e-9 * scale)
    np.testing.assert_allclose(res.energy, e, rtol=1e-9, atol=1e-9 * scale ** 2 / KT)
    np.testing.assert_allclose(res.slip, sl, rtol=1e-9, atol=1e-9 * ELL)


def test_against_substepped_return_mapping():
    """10^5 backward-Euler substeps (first order) converge to the exact kernel: error 1e-5 mu n0.

    Ellipse ``u_t = (0.3 cos t, 0.15 sin t)`` m with ``u_z = 0.15 cos(t + 0.7)`` m
    (open 27 % of the cycle), 40 samples per cycle, 1.5 cycles.  The return
    mapping runs on ``kt (1, 1 + 1e-9)`` (anisotropic kernel); its error is
    ``C |k du| / 10^5`` with ``C ~ 0.25`` (see the next test) and
    ``|k du| <= 0.5 N``, i.e. ~1e-6 N; the 1e-9 anisotropy adds ~1e-9 N.
    """
    th = np.linspace(0.0, 3 * np.pi, 61)
    u = np.c_[0.3 * np.cos(th), 0.15 * np.sin(th), 0.15 * np.cos(th + 0.7)]
    exact = Contact3D(KT, KN, MU, N0).simulate_path(u)
    be = Contact3D(np.diag([KT, KT * (1 + 1e-9)]), KN, MU, N0, substeps=100_000).simulate_path(u)
    assert np.mean(exact.phase == "open") > 0.2
    np.testing.assert_allclose(be.f, exact.f, rtol=0, atol=1e-5 * MU * N0)
    np.testing.assert_allclose(be.energy, exact.energy, rtol=1e-4, atol=1e-6)


def _aniso_error(per_cycle, zamp, ref_substeps=2000):
    th = np.arange(2 * per_cycle + 1) * (2 * np.pi / per_cycle)
    u = np.c_[0.3 * np.cos(th), 0.15 * np.sin(th), zamp * np.cos(th + 0.7)]
    ref = Contact3D(KANISO, KN, MU, N0, substeps=ref_substeps).simulate(u)
    f = Contact3D(KANISO, KN, MU, N0).simulate(u)
    err = np.hypot(*(f - ref)[per_cycle:, :2].T).max()
    kdu = np.hypot(*(np.diff(u[:, :2], axis=0) @ KANISO.T).T).max()
    return err, kdu


@pytest.mark.parametrize("zamp", [0.0, 0.05, 0.15])
def test_anisotropic_first_order(zamp):
    """Return mapping with the varying limit converges at first order: error ``C |k du|``.

    Reference: the same kernel with 2000 substeps (its own error is 2000x
    smaller).  Ellipse ``(0.3 cos t, 0.15 sin t)`` m, ``u_z = zamp cos(t + 0.7)``
    (``n`` in ``[1, 3]`` N for 0.05, opening 27 % of the cycle for 0.15),
    ``k = [[20, 5], [5, 10]]`` N/m, second cycle.  Measured orders 0.89-0.99
    (N = 100 ... 1600 per cycle) and ``C = max|f - f_ref| / max|k du|`` =
    0.13-0.15 (``u_z = 0``, as Contact2D), 0.15-0.18 (0.05), 0.19-0.23 (0.15).
    """
    e1, kdu1 = _aniso_error(200, zamp)
    e2, kdu2 = _aniso_error(400, zamp)
    order = math.log2(e1 / e2)
    assert 0.85 < order < 1.15, order
    assert 0.1 < e2 / kdu2 < 0.3, e2 / kdu2


def test_nearly_isotropic_return_mapping_converges_to_exact():
    """kt (1, 1 + 1e-9) with substeps m: error ~ 1/m (first order) towards the exact kernel."""
    th = np.linspace(0.0, 3 * np.pi, 61)
    u = np.c_[0.3 * np.cos(th), 0.15 * np.sin(th), 0.08 * np.cos(th + 0.7)]
    exact = Contact3D(KT, KN, MU, N0).simulate(u)
    errs = []
    for m in (50, 100, 200):
        f = Contact3D(np.diag([KT, KT * (1 + 1e-9)]), KN, MU, N0, substeps=m).simulate(u)
        errs.append(np.abs(f - exact).max())
    assert 1.8 < errs[0] / errs[1] < 2.2 and 1.8 < errs[1] / errs[2] < 2.2, errs


G_CASES = [(1e-6, -1.0, 0.01), (0.01, 0.5, 0.3), (0.2, 1.2, 2.0), (0.24, -20.0, math.inf),
           (0.3, 0.0, 0.05), (0.5, -2.5, 15.0), (3.0, -1.0, math.inf), (100.0, -300.0, 0.2),
           (1e8, -2.5, 2.0), (1e15, -20.0, math.inf)]


@pytest.mark.parametrize("z0, beta, T", G_CASES)
def test_energy_integral_against_mpmath(z0, beta, T):
    """``G(b) = int_0^T exp(b t) z0 e^-2t / (1 + z0 e^-2t) dt`` for b = beta and beta/2.

    To 1e-14 relative or 1e-16 T absolute: the series stops at terms below
    1e-17 T, round-off of the energy scale ``R^2 T / k`` it enters.
    """
    mp = pytest.importorskip("mpmath")
    mp.mp.dps = 30

    def G(b):
        fun = lambda t: mp.e ** (b * t) * z0 * mp.e ** (-2 * t) / (1 + z0 * mp.e ** (-2 * t))  # noqa: E731
        pts = [0, 1, 5, 20, 60, mp.inf] if math.isinf(T) else list(mp.linspace(0, T, 12))
        return float(mp.quad(fun, pts))
    if math.isinf(T):
        E, omE, Xh, omXh, bT = 0.0, 1.0, 0.0, 1.0, -math.inf
    else:
        bT = beta * T
        E, omE, Xh, omXh = math.exp(-T), -math.expm1(-T), math.exp(bT / 2), -math.expm1(bT / 2)
    gb, gh = k3._g_pair(z0, beta, T, bT, E, omE, Xh, omXh)
    tol = 1e-16 * min(T, 10.0)
    assert gb == pytest.approx(G(beta), rel=1e-14, abs=tol)
    assert gh == pytest.approx(G(beta / 2), rel=1e-14, abs=tol)


# ======================================================================= API and validation
def test_api_shapes_and_state():
    c = Contact3D(KT, KN, MU, N0)
    u = np.array([[0.0, 0.0, 0.0], [0.2, 0.1, -0.05], [0.1, 0.3, 0.02]])
    res = c.simulate_path(u)
    assert isinstance(res, PathResult3D) and isinstance(res.state, ContactState3D)
    assert res.f.shape == (3, 3) and res.w.shape == (3, 2) and res.phase.shape == (3,)
    assert res.state.u.shape == (3,) and res.state.f.shape == (2,)
    np.testing.assert_array_equal(res.state.f, res.f[-1, :2])
    out = np.empty((3, 3))
    assert c.simulate(u, out=out) is out
    np.testing.assert_allclose(out, res.f, rtol=0, atol=ROUND)
    assert c.normal_load(-0.2) == 0.0 and c.slip_limit(0.05) == MU * (N0 + KN * 0.05)
    np.testing.assert_allclose(c.slip_position(u, res.f), res.w)
    assert "Contact3D(kt=10.0" in repr(c)
    st0 = c.initial_state((0.1, 0.2))
    np.testing.assert_array_equal(st0.u, [0.1, 0.2, 0.0])


def test_nonfinite_u_is_caught_in_every_phase():
    """A NaN anywhere (stick, slip, open) raises, also on the force-only loop."""
    th = np.linspace(0, 6 * np.pi, 300)
    u = np.c_[0.3 * np.cos(th), 0.15 * np.sin(th), 0.15 * np.cos(th + 0.7)]
    c = Contact3D(KT, KN, MU, N0)
    for i in range(1, 300, 7):
        for j in range(3):
            v = u.copy()
            v[i, j] = np.nan if (i + j) % 2 else np.inf
            with pytest.raises(FrictionInputError, match="`u` must be finite"):
                c.simulate(v)


def test_bad_f0_state_and_out():
    c = Contact3D(KT, KN, MU, N0)
    u = np.array([[0.0, 0.0, 0.0], [0.1, 0.0, 0.0]])
    with pytest.raises(FrictionInputError, match=r"`f0` must satisfy \|f0\| <= mu\*n\(u0\) = 1.0"):
        c.simulate(u, f0=[1.5, 0.0])
    with pytest.raises(FrictionInputError, match=r"mu\*n\(u0\) = 0.0"):
        c.simulate(np.array([[0.0, 0.0, -0.2]]), f0=[0.1, 0.0])
    with pytest.raises(FrictionInputError, match=r"`f0` must have shape \(2,\)"):
        c.simulate(u, f0=[0.1, 0.0, 0.0])
    with pytest.raises(FrictionInputError, match="`f0` must not be given together with `state`"):
        c.simulate_path(u, c.initial_state(), f0=[0.0, 0.0])
    with pytest.raises(FrictionInputError, match="`state` must be a ContactState3D, got tuple"):
        c.simulate_path(u, (np.zeros(3), np.zeros(2), 0.0))
    with pytest.raises(FrictionInputError, match=r"`out` must be a C-contiguous float64 array of shape \(2, 3\)"):
        c.simulate(u, out=np.empty((2, 2)))
    with pytest.raises(FrictionInputError, match="the force overflowed"):
        Contact3D(1e300, KN, MU, 1e300).simulate(np.array([[0.0, 0.0, 0.0], [1e300, 0.0, 0.0]]))


@pytest.mark.parametrize("nb", [4.704674330265583e-18, 1e-300, 5e-324, 1e-17])
def test_limit_reaching_zero_by_round_off_at_segment_end(nb):
    """Regression (found by the 3D AFT): a normal load falling to a tiny positive value at the end
    of a slipping segment made ``r1 ds / Rs`` round to just below -1 and the update NaN.  The
    limit there is ``mu nb`` (round-off above 0), so the force must be finite and within it, to
    the round-off of the kernel's force scale ``S ~ max(k|du|, mu Na, |f|) = 0.41`` N."""
    from contact._law3d_kernels import segment3d_iso
    d = 0.203125
    for want in (False, True):
        fx, fy, slip, en, _ = segment3d_iso(0.01318359375, 0.0, d * math.cos(5.5), d * math.sin(5.5),
                                            2.0, 0.5, 0.125, nb, want)
        assert all(math.isfinite(v) for v in (fx, fy, slip, en))
        assert math.hypot(fx, fy) <= 0.5 * nb + 4 * 2.2e-16 * 0.41
        assert slip >= 0.0 and en >= 0.0
