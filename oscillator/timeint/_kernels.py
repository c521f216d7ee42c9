"""Numba kernels of the direct time integration (private).

Public, validated wrappers: :func:`oscillator.timeint.time_integrate` (one
contact, :func:`timeint_run`) and :func:`oscillator.timeint.time_integrate_contacts`
(several contacts, general ``k``, time-varying normal load, :func:`ti_run`).
Kernels take plain floats, arrays and the small named tuples below, and write
into ``out`` arrays.

Scheme (second order in the step ``h``): central differences on the modal
equations, for each mode ``r``::

    q[n+1] = A_r q[n] - B_r q[n-1] + C_r g_r[n]
    g_r[n] = Re(Q_r e^{i w t_n}) - sum_c phi_cr . f_c[n]

with ``A = (2 - w_r^2 h^2)/(1 + z_r w_r h)``, ``B = (1 - z_r w_r h)/(1 + z_r w_r h)``,
``C = h^2 / (m_r (1 + z_r w_r h))``.  The contact force at node ``n`` is the
contact's update over the straight displacement segment ``u[n-1] -> u[n]``.
Periodicity: :mod:`oscillator.timeint.periodicity`.

Conventions: the contact force ``f`` is the force on the ground,
``f = k (u - w)``; the structure feels ``-f``.
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np

from contact._jit import inline_kernel, kernel
from contact._law3d_kernels import segment3d_aniso, segment3d_iso
from contact._law_jac_kernels import FREE, ISO, STUCK, interval_slip_limit, seg_sample
from contact._law_kernels import segment_aniso, segment_iso
from contact._store_kernels import put4

from .periodicity import poincare_update, scaled_change

#: The modal recursion, each field ``(N,)``: ``a, b, c`` the coefficients ``A, B, C``,
#: ``damp_h`` the modal damping ``c_r / h`` (energy balance only), ``qc, qs`` the excitation
#: ``Re Q`` and ``Im Q`` (the force is ``Re(Q e^{i w t}) = qc cos(w t) - qs sin(w t)``).
Scheme = namedtuple("Scheme", "a b c damp_h qc qs")

#: One contact (:func:`timeint_run`): its mode-shape rows ``phx, phy`` ``(N,)``; ``iso``
#: (bool) with the isotropic stiffness ``k``, else ``kxx, kxy, kyy`` and the eigen-decomposition
#: ``ec, es, k1, k2`` (``contact._law_kernels.segment_aniso``); the slip limit ``F`` [N]
#: (``inf``: stuck, ``0``: no contact).
ContactLaw = namedtuple("ContactLaw", "phx phy iso k kxx kxy kyy ec es k1 k2 F")

#: Several contacts (:func:`ti_run`): ``Phi`` ``(N, dC)`` the mode shapes at the contact
#: coordinates (``d = 2``, or 3 with 3D contacts: ``x, y, z``); per contact ``kind`` (``FREE,
#: STUCK, ISO, ANISO``, or ``ISO3, ANISO3`` for a 3D contact), ``kpar`` ``(C, 8)``,
#: ``substeps`` (as ``contact._law_jac_kernels.seg_d``), ``mu`` and ``nload`` ``(C, Hn + 1)``
#: complex, the normal-load harmonics ``N_ch`` [N] (``n_c(t) = Re sum_h N_ch e^{i h w t}``;
#: 3D: ``[n0]``, the force scale only), ``kn``, ``n0`` ``(C,)`` of the 3D contacts.
Contacts = namedtuple("Contacts", "Phi kind kpar substeps mu nload kn n0")

#: 3D contacts (``contact._law3d_kernels``): isotropic (exact), general SPD (return mapping).
ISO3 = 4
ANISO3 = 5

#: The run: ``nper`` steps of ``h`` [s] per period, excitation ``omega`` [rad/s] with
#: ``cw, sw = cos(omega h), sin(omega h)``; stop after ``min_periods .. max_periods`` periods
#: (periodicity tolerance ``tol``).
Run = namedtuple("Run", "nper h omega cw sw min_periods max_periods tol")


# --------------------------------------------------------------------------
# the scheme's pieces (inlined into every loop)
# --------------------------------------------------------------------------


@inline_kernel
def _project(phx, phy, q):
    """The contact displacement ``(u_x, u_y) = sum_r (phx_r, phy_r) q_r`` of the modes ``q``."""
    ux = 0.0
    uy = 0.0
    for r in range(q.shape[0]):
        ux += phx[r] * q[r]
        uy += phy[r] * q[r]
    return ux, uy


@inline_kernel
def _excitation(qc, qs, c, s):
    """The modal excitation ``Re(Q e^{i w t}) = Re Q cos(w t) - Im Q sin(w t)``, ``(c, s)`` the phasor."""
    return qc * c - qs * s


@inline_kernel
def _recursion(a, b, c, q, qp, g):
    """The central-difference step of one mode: ``q[n+1] = A q[n] - B q[n-1] + C g[n]``."""
    return a * q - b * qp + c * g


@inline_kernel
def _shift(q, qp, qn):
    """Advance the modal state one step: ``q[n-1], q[n] <- q[n], q[n+1]``."""
    for r in range(q.shape[0]):
        qp[r] = q[r]
        q[r] = qn[r]


@inline_kernel
def _rotate(c, s, cw, sw):
    """The excitation phasor ``(cos, sin)`` one step on: rotated by ``(cw, sw)``."""
    return c * cw - s * sw, s * cw + c * sw


@inline_kernel
def _put_modes(q, qp, out):
    """``out[:2N] = [q, q_prev]``: the modal part of a state."""
    n = q.shape[0]
    for r in range(n):
        out[r] = q[r]
        out[n + r] = qp[r]


@inline_kernel
def _contact_state(state, o):
    """``(fx, fy, ux_prev, uy_prev)`` of a contact from ``state[o:o + 4]``."""
    return state[o], state[o + 1], state[o + 2], state[o + 3]


#: ``state[o:o + 4] = (fx, fy, ux_prev, uy_prev)``, as :func:`_contact_state` reads it
_set_contact_state = put4


# --------------------------------------------------------------------------
# one contact
# --------------------------------------------------------------------------


@kernel
def _period(scheme, law, nper, cw, sw, q, qp, qn, fx, fy, uxp, uyp, traj_q, traj_f):
    """Integrate one excitation period of ``nper`` steps (:func:`timeint_run`).

    The excitation phasor ``(c, s)`` starts at ``(1, 0)`` (a period start)
    and is rotated by ``(cw, sw)`` each step.  ``q, qp`` (in/out) are the
    modal displacements at the current and the previous node, ``qn`` work
    space; ``(fx, fy)`` the force and ``(uxp, uyp)`` the displacement at the
    previous node.  Records the period in ``traj_q`` ``(nper, N)`` and
    ``traj_f`` ``(nper, 3)`` (``fx, fy``, cumulative slip).

    Returns ``(fx, fy, uxp, uyp, slip, work_in, energy_damping, qmax)``: the
    contact state at the end, the slip length [m], the excitation work and
    the modal damping energy [J] over the period (central-difference
    velocity ``(q[n+1] - q[n-1]) / 2h``), and the largest ``|q_r|``.
    """
    n = q.shape[0]
    a_, b_, c_, damp_h, qc, qs = scheme
    phx, phy, iso, k, kxx, kxy, kyy, ec, es, k1, k2, F = law
    c = 1.0
    s = 0.0
    slip = 0.0
    w_in = 0.0
    e_damp = 0.0
    qmax = 0.0
    for j in range(nper):
        ux, uy = _project(phx, phy, q)
        if iso:
            fx, fy, sl = segment_iso(fx, fy, ux - uxp, uy - uyp, k, F)
        else:
            fx, fy, sl = segment_aniso(fx, fy, ux - uxp, uy - uyp, kxx, kxy, kyy, ec, es, k1, k2, F)
        slip += sl
        uxp = ux
        uyp = uy
        traj_f[j, 0] = fx
        traj_f[j, 1] = fy
        traj_f[j, 2] = slip
        for r in range(n):
            qr = q[r]
            traj_q[j, r] = qr
            ex = _excitation(qc[r], qs[r], c, s)
            qnew = _recursion(a_[r], b_[r], c_[r], qr, qp[r], ex - (phx[r] * fx + phy[r] * fy))
            qn[r] = qnew
            dq = 0.5 * (qnew - qp[r])
            w_in += ex * dq
            e_damp += damp_h[r] * dq * dq
            a = abs(qr)
            if a > qmax:
                qmax = a
        _shift(q, qp, qn)
        c, s = _rotate(c, s, cw, sw)
    return fx, fy, uxp, uyp, slip, w_in, e_damp, qmax


@kernel
def _nodal_state(q, qp, fx, fy, out):
    """``out = [q, q_prev, fx, fy]``: the state compared by the periodicity criterion."""
    n = q.shape[0]
    _put_modes(q, qp, out)
    out[2 * n] = fx
    out[2 * n + 1] = fy


@kernel
def timeint_run(scheme, law, run, state, traj_q, traj_f, stats, hist):
    """Central-difference integration with one exact contact until periodic.

    The contact update over each step's segment is ``segment_iso`` (exact)
    or, for an anisotropic ``k``, ``segment_aniso`` (backward-Euler return
    mapping).  The Poincare residual of a period compares the nodal state
    ``[q, q_prev]`` over the largest modal amplitude of the period and, for
    ``0 < F < inf``, the force over ``F``
    (:func:`oscillator.timeint.periodicity.poincare_update`).

    Parameters
    ----------
    scheme : Scheme
    law : ContactLaw
    run : Run
    state : (2N + 4,) in/out
        ``[q (N), q_prev (N), fx, fy, ux_prev, uy_prev]``: ``q`` at a period
        start, ``q_prev`` one step earlier, and the contact force and
        displacement at that earlier node.
    traj_q : (nper, N) out
        Modal displacements at the nodes of the last period.
    traj_f : (nper, 3) out
        ``(fx, fy, cumulative slip)`` at the nodes of the last period.
    stats : (8,) out
        ``[periods, residual, rho, energy_friction, converged, work_in,
        energy_damping, estimate]`` (energies over the last period [J]).
    hist : (max_periods,) out
        Poincare residual of each period.
    """
    n = scheme.a.shape[0]
    F = law.F
    q = state[:n].copy()
    qp = state[n:2 * n].copy()
    qn = np.empty(n)
    s0 = np.empty(2 * n + 2)
    s1 = np.empty(2 * n + 2)
    fx, fy, uxp, uyp = _contact_state(state, 2 * n)
    friction = F > 0.0 and F < math.inf
    fscale = F if friction else 1.0
    rho = math.nan
    res = math.inf
    est = math.inf
    conv = False
    p = 0
    slip = w_in = e_damp = 0.0
    while p < run.max_periods:
        _nodal_state(q, qp, fx, fy, s0)
        fx, fy, uxp, uyp, slip, w_in, e_damp, qmax = _period(
            scheme, law, run.nper, run.cw, run.sw, q, qp, qn, fx, fy, uxp, uyp, traj_q, traj_f)
        p += 1
        _nodal_state(q, qp, fx, fy, s1)
        res = scaled_change(s1, s0, 0, 2 * n, qmax if qmax > 0.0 else 1.0, 0.0)
        if friction:
            res = scaled_change(s1, s0, 2 * n, 2 * n + 2, fscale, res)
        rho, est, conv = poincare_update(hist, p, res, run.min_periods, run.tol)
        if conv:
            break
    state[:n] = q
    state[n:2 * n] = qp
    _set_contact_state(state, 2 * n, fx, fy, uxp, uyp)
    stats[0] = p
    stats[1] = res
    stats[2] = rho
    stats[3] = F * slip if slip > 0.0 else 0.0
    stats[4] = 1.0 if conv else 0.0
    stats[5] = w_in
    stats[6] = e_damp
    stats[7] = est


@kernel
def timeint_steps(coef_a, coef_b, coef_c, phx, phy, qc, qs, cw, sw, k, F, nsteps, state):
    """Bare stepping loop (isotropic contact, no bookkeeping) for benchmarks.

    Same recursion as :func:`timeint_run`; ``state`` as there.  Returns the
    accumulated slip length [m].
    """
    n = coef_a.shape[0]
    q = np.empty(n)
    qp = np.empty(n)
    qn = np.empty(n)
    for r in range(n):
        q[r] = state[r]
        qp[r] = state[n + r]
    fx, fy, uxp, uyp = _contact_state(state, 2 * n)
    c = 1.0
    s = 0.0
    slip = 0.0
    for j in range(nsteps):
        ux, uy = _project(phx, phy, q)
        fx, fy, sl = segment_iso(fx, fy, ux - uxp, uy - uyp, k, F)
        slip += sl
        uxp = ux
        uyp = uy
        for r in range(n):
            g = _excitation(qc[r], qs[r], c, s) - (phx[r] * fx + phy[r] * fy)
            qn[r] = _recursion(coef_a[r], coef_b[r], coef_c[r], q[r], qp[r], g)
        _shift(q, qp, qn)
        c, s = _rotate(c, s, cw, sw)
    _put_modes(q, qp, state)
    _set_contact_state(state, 2 * n, fx, fy, uxp, uyp)
    return slip


# --------------------------------------------------------------------------
# several contacts, general k, time-varying normal load
# --------------------------------------------------------------------------


@inline_kernel
def _seg3(kd, kp, sub, mu, fx, fy, dux, duy, Na, Nb):
    """One step of a 3D contact (``ISO3``: exact; ``ANISO3``: ``sub`` return mappings)."""
    if not mu > 0.0:
        return 0.0, 0.0
    if kd == ISO3:
        a, b, _, _, _ = segment3d_iso(fx, fy, dux, duy, kp[0], mu, Na, Nb, False)
        return a, b
    kxx, kxy, kyy = kp[1], kp[2], kp[3]
    det = kxx * kyy - kxy * kxy
    inv = 1.0 / sub
    N0 = Na
    for i in range(sub):
        N1 = Nb if i == sub - 1 else Na + (Nb - Na) * ((i + 1) * inv)
        fx, fy, _, _, _ = segment3d_aniso(fx, fy, dux * inv, duy * inv, kxx, kxy, kyy, kp[4], kp[5], kp[6],
                                          kp[7], kyy / det, -kxy / det, kxx / det, mu, N0, N1)
        N0 = N1
    return fx, fy



def _make_ti_period(d):
    """The kernel of one excitation period with several contacts, ``d`` coordinates per contact
    (2, or 3 when 3D contacts are present; :func:`ti_run`), compiled per ``d``."""
    three = d == 3

    @kernel
    def period(scheme, cts, run, q, qp, qn, fx, fy, uxp, uyp, uzp, traj_q, traj_f):
        """One excitation period with several contacts (:func:`ti_run`); returns ``max |q_r|``.

        At each node ``t`` the force of every contact is its update over the
        straight segment ``u_c(t - h) -> u_c(t)``: ``contact._law_jac_kernels.seg_sample``
        (exact for isotropic ``k``, ``substeps`` backward-Euler return mappings
        otherwise) with the slip limit ``mu_c max(n_c(t), 0)`` at the segment's
        end, zero force when ``n_c(t) <= 0``, the re-contact located inside the
        step (``interval_slip_limit``).  With 3 coordinates a 3D contact's step
        is the element's own update with the normal load ``N = n0 + kn u_z``
        linear along the segment (:func:`_seg3`); the structure feels
        ``-(f_x, f_y, n - n0)`` (equilibrium under the preload at ``u = 0``).
        ``q, qp`` and the contact state ``fx, fy, uxp, uyp`` (C,) (``uzp``: 3
        coordinates only) in/out as in :func:`_period` (``uxp, uyp``:
        ``u_c(t - h)``); records ``traj_q`` ``(nper, N)`` and ``traj_f``
        ``(nper, C, d)`` (3 coordinates: ``f_x, f_y, n``, ``n = 0`` for a 2D contact).
        (One loop: a call per step of a helper taking the arrays costs their
        reference counting: 1.4-2x the time of the step, measured.)
        """
        N = q.shape[0]
        C = fx.shape[0]
        Phi, kind, kpar, substeps, mu, nload, kn, n0 = cts
        a_, b_, c_, _, qc, qs = scheme
        h = run.h
        omega = run.omega
        J = np.empty((2, 4))
        Jt = np.empty((2, 4))
        fz = np.zeros(C)
        qmax = 0.0
        for j in range(run.nper):
            t = j * h
            for c in range(C):
                ux = 0.0
                uy = 0.0
                uz = 0.0
                for r in range(N):
                    ux += Phi[r, d * c] * q[r]
                    uy += Phi[r, d * c + 1] * q[r]
                    if three:
                        uz += Phi[r, d * c + 2] * q[r]
                kd = kind[c]
                n = 0.0
                if kd == FREE:
                    fx[c] = 0.0
                    fy[c] = 0.0
                elif kd == STUCK:
                    kp = kpar[c]
                    fx[c] = kp[1] * ux + kp[2] * uy
                    fy[c] = kp[2] * ux + kp[3] * uy
                elif three and kd >= ISO3:
                    Na = n0[c] + kn[c] * uzp[c]
                    Nb = n0[c] + kn[c] * uz
                    fx[c], fy[c] = _seg3(kd, kpar[c], substeps[c], mu[c], fx[c], fy[c], ux - uxp[c],
                                         uy - uyp[c], Na, Nb)
                    n = Nb if Nb > 0.0 else 0.0
                    fz[c] = n - n0[c]
                else:
                    F, Fmid, lam = interval_slip_limit(nload[c], mu[c], omega, t - h, t)
                    a, b, code = seg_sample(kd, kpar[c], substeps[c], fx[c], fy[c], ux - uxp[c],
                                            uy - uyp[c], F, Fmid, lam, J, Jt)
                    fx[c] = a
                    fy[c] = b
                uxp[c] = ux
                uyp[c] = uy
                traj_f[j, c, 0] = fx[c]
                traj_f[j, c, 1] = fy[c]
                if three:
                    uzp[c] = uz
                    traj_f[j, c, 2] = n
            cw = math.cos(omega * t)
            sw = math.sin(omega * t)
            for r in range(N):
                qr = q[r]
                traj_q[j, r] = qr
                g = _excitation(qc[r], qs[r], cw, sw)
                for c in range(C):
                    e = Phi[r, d * c] * fx[c] + Phi[r, d * c + 1] * fy[c]
                    if three:
                        e += Phi[r, d * c + 2] * fz[c]
                    g -= e
                qn[r] = _recursion(a_[r], b_[r], c_[r], qr, qp[r], g)
                a = abs(qr)
                if a > qmax:
                    qmax = a
            _shift(q, qp, qn)
        return qmax
    return period


_ti_period = _make_ti_period(2)
_ti_period3 = _make_ti_period(3)


@kernel
def _nodal_state_contacts(q, qp, fx, fy, out):
    """``out = [q, q_prev, (fx_c, fy_c) per contact]`` (the periodicity criterion's state)."""
    N = q.shape[0]
    _put_modes(q, qp, out)
    for c in range(fx.shape[0]):
        out[2 * N + 2 * c] = fx[c]
        out[2 * N + 2 * c + 1] = fy[c]


@kernel
def ti_run(scheme, cts, run, state, traj_q, traj_f, stats, hist):
    """Central-difference integration with several contacts until periodic (the MHB arbiter).

    The recursion of :func:`timeint_run`; the contact forces of
    :func:`_ti_period`.  The Poincare residual compares ``[q, q_prev]``
    over the largest modal amplitude of the period and the force of each
    friction contact (``ISO``, ``ANISO``) over ``mu_c sum_h |N_ch|``.

    Parameters
    ----------
    scheme : Scheme (``damp_h`` unused)
    cts : Contacts
    run : Run (``cw, sw`` unused: the excitation is evaluated at each node)
    state : (2N + 4C,) in/out, with 3D contacts (2N + 5C,)
        ``[q, q_prev, (fx, fy, ux_prev, uy_prev) per contact]`` (then ``uz_prev`` per contact).
    traj_q : (nper, N) out; traj_f : (nper, C, 2) out (last period; 3D: (nper, C, 3),
        ``_ti_period3``).
    stats : (4,) out: ``[periods, residual, converged, estimate]``.
    hist : (max_periods,) out.
    """
    N = scheme.a.shape[0]
    C = cts.kind.shape[0]
    q = state[:N].copy()
    qp = state[N:2 * N].copy()
    qn = np.empty(N)
    s0 = np.empty(2 * N + 2 * C)
    s1 = np.empty(2 * N + 2 * C)
    fx = np.empty(C)
    fy = np.empty(C)
    uxp = np.empty(C)
    uyp = np.empty(C)
    three = cts.Phi.shape[1] == 3 * C
    uzp = np.zeros(C)
    if three:
        for c in range(C):
            uzp[c] = state[2 * N + 4 * C + c]
    Fsc = np.empty(C)
    for c in range(C):
        fx[c], fy[c], uxp[c], uyp[c] = _contact_state(state, 2 * N + 4 * c)
        mx = 0.0
        for hh in range(cts.nload.shape[1]):
            mx += abs(cts.nload[c, hh])
        Fsc[c] = cts.mu[c] * mx if cts.mu[c] * mx > 0.0 else 1.0
    p = 0
    res = math.inf
    est = math.inf
    conv = False
    while p < run.max_periods:
        _nodal_state_contacts(q, qp, fx, fy, s0)
        if three:
            qmax = _ti_period3(scheme, cts, run, q, qp, qn, fx, fy, uxp, uyp, uzp, traj_q, traj_f)
        else:
            qmax = _ti_period(scheme, cts, run, q, qp, qn, fx, fy, uxp, uyp, uzp, traj_q, traj_f)
        p += 1
        _nodal_state_contacts(q, qp, fx, fy, s1)
        res = scaled_change(s1, s0, 0, 2 * N, qmax if qmax > 0.0 else 1.0, 0.0)
        for c in range(C):
            if cts.kind[c] >= ISO:
                res = scaled_change(s1, s0, 2 * N + 2 * c, 2 * N + 2 * c + 2, Fsc[c], res)
        rho, est, conv = poincare_update(hist, p, res, run.min_periods, run.tol)
        if conv:
            break
    state[:N] = q
    state[N:2 * N] = qp
    for c in range(C):
        _set_contact_state(state, 2 * N + 4 * c, fx[c], fy[c], uxp[c], uyp[c])
        if three:
            state[2 * N + 4 * C + c] = uzp[c]
    stats[0] = p
    stats[1] = res
    stats[2] = 1.0 if conv else 0.0
    stats[3] = est
