"""One communication step of the 3D contact, with the FMU's bookkeeping (private kernels).

The 3D contact FMU (``fmu_src/frictioncontact3d.py``, pythonfmu) and the
native FMU (``fmu_src/native/frictioncontact3d.c``, the same kernels compiled
with ``numba.cfunc``) advance the contact by one straight input segment in
``(u_x, u_y, u_z)`` per communication step.  The law itself is
``contact._law3d_kernels.segment3d_iso`` (isotropic ``kt``, exact) and
``segment3d_aniso`` (anisotropic ``kt``, backward-Euler return mapping), the
kernels ``Contact3D`` runs, with the normal load interpolated linearly along
the segment (the 3D meaning of a step; the 2D step takes the load at the
segment's end: ``contact._step_stiffness_kernels``, which holds the
bookkeeping both steps share); this module adds what a step needs around
them and nothing of the law (``docs/contact3d.md``):

* :func:`contact3d_setup`: the validated parameters, the stiffness as
  ``Contact3D``/``check_stiffness`` make it (isotropic to 1e-12 made exactly
  ``k I``), its eigen-decomposition (as ``path3d_aniso``) and ``kt^-1``, with
  an error code naming the first invalid parameter;
* :func:`contact3d_initial`: the state committed at the end of
  initialization: input ``u``, tangential force ``-(f0_x, f0_y)`` on the
  ground, which must lie in the slip disk ``mu n(u)`` (as
  ``Contact3D.initial_state``);
* :func:`contact3d_eval`: the outputs for the current input (direct
  feedthrough, nothing committed) and the state a commit takes: one sample
  of ``path3d_iso``/``path3d_aniso`` (energy, phase, ``n``, slip position
  ``w = u_t - kt^-1 f``);
* :func:`contact3d_state_check`: the consistency rules of a restored state.

Overflow safety (issue 13, as the 2D step ``contact._law_step_kernels``): the
parameters obey the rules of ``contact.law.check_slip_limit`` (the stiffness
by the shared ``contact._step_stiffness_kernels.step_stiffness``: eigenvalues
of ``kt`` in ``[1e-300, 1e300]`` N/m, ``kn`` in ``[1e-300, 1e300]`` N/m, the
slip limit ``mu n0`` 0 or in ``[1e-300, 1e300]`` N and ``kt`` over it in
``[1e-300, 1e300]`` 1/m), and so must the slip limit ``mu n(u_z)`` of every
closed input.  The segment kernels square forces, so a step whose forces lie
outside ``[1e-100, 1e100]`` N runs in units of a power of 2 near them (exact
scaling: the same bits where the unscaled step is representable).  What
still cannot be represented is an error code, never a NaN, inf or 0
committed: a dissipated energy (or an intermediate of it) beyond 1.8e308 J,
an increment of ``u`` or a force or slip position that overflows.  At a
constant load a segment whose 3D kernels overflow (an increment beyond about
1e150 elastic ranges ``mu n / kt``) runs through the 2D law's overflow-safe
kernels (:func:`_constant_load`); while the load changes such a segment is
refused (codes 14, 15).

``mu = 0`` (``Contact3D`` runs it in numpy, the segment kernels need
``mu > 0``): no tangential force, the slip point follows ``u_t``; the phase is
open for ``n = 0``, else slip if ``u_t`` moved, else stick (as
``contact.law3d._frictionless``).

Every kernel takes flat float64 buffers and only indexes them, so the same
source compiles for numpy arrays and for ``CPointer(float64)`` arguments;
nothing allocates or raises.  Layouts:

``par`` (:data:`PAR_LEN`): ``kt_xx, kt_xy, kt_yy, kn, mu, n0``.

``aux`` (:data:`AUX_LEN`): the layout both steps share
(``contact._step_stiffness_kernels.AUX_COMMON``: ``iso, k, kxx, kxy, kyy, c,
s, k1, k2, ixx, ixy, iyx, iyy, mu, substeps, flo, fhi``), then ``kn, n0``.

``st`` (:data:`ST_LEN`): committed ``u_x, u_y, u_z, f_x, f_y, energy,
phase`` (``f`` the tangential force on the ground [N]; phase 0 stick, 1 slip,
2 open, of the committed segment).

``u`` (3): current inputs ``u_x, u_y, u_z`` [m].

``out`` (:data:`OUT_LEN`): outputs ``f_x, f_y, f_z`` (force on the moving
body: ``-(f_x, f_y, n)``), ``normal_load`` ``n``, ``in_contact`` (0/1),
``slipping`` (0/1), ``dissipated_energy``, ``w_x, w_y``, then the state a
commit takes: ``f_x, f_y, energy, phase`` (force on the ground).
"""

from __future__ import annotations

import math

from ._jit import kernel
from ._law3d_kernels import OPEN, SLIP, STICK, segment3d_aniso, segment3d_iso
from ._step_stiffness_kernels import (A_C, A_FHI, A_FLO, A_ISO, A_IXX, A_IXY, A_IYY, A_K, A_K1, A_K2, A_KXX,
                                      A_KXY, A_KYY, A_MU, A_S, A_SUB, AUX_COMMON, force_state_ok, limit_code,
                                      outputs_code, segment2d, setup_code, stiffness_errors, write_slip_state)
from ._step_stiffness_kernels import RANGE as STIFFNESS_RANGE

__all__ = ["contact3d_setup", "contact3d_initial", "contact3d_eval", "contact3d_state_check", "PAR_LEN",
           "AUX_LEN", "ST_LEN", "OUT_LEN", "SETUP_ERRORS", "INITIAL_ERRORS"]

# aux layout: the shared one, then the normal stiffness and the preload
A_KN, A_N0 = AUX_COMMON, AUX_COMMON + 1
PAR_LEN = 6
AUX_LEN = AUX_COMMON + 2
ST_LEN = 7
OUT_LEN = 13

#: error codes, one numbering for :func:`contact3d_setup` (1-12), :func:`contact3d_initial` and
#: :func:`contact3d_eval` (13-15: a step that cannot be represented) and
#: :func:`contact3d_state_check` (16-18): (variable named, rule)
_RULES = stiffness_errors("kt", "n0")
SETUP_ERRORS = {
    **{c: _RULES[c] for c in range(1, 6)},    # the stiffness entries (step_stiffness)
    6: ("kn", "must be finite and > 0"),
    7: ("mu", "must be finite and >= 0"),
    8: ("n0", "must be finite and >= 0"),
    9: _RULES[STIFFNESS_RANGE],
    10: ("kn", "must be in [1e-300, 1e300] N/m"),
    11: _RULES["limit"],
    12: _RULES["ratio"],
    13: ("u_z", "the normal load n0 + kn*u_z must be finite, and the slip limit mu*n(u_z) 0 (open) or in "
                "[1e-300, 1e300] N with kt/(mu*n) in [1e-300, 1e300] 1/m"),
    14: ("dissipated_energy", "would overflow (> 1.8e308 J): the friction work of the segment, or an "
                              "intermediate of it (a slip beyond about 1e150 elastic ranges mu*n/kt while "
                              "the load changes), is beyond the float range"),
    15: ("u_x", "the increment of (u_x, u_y) from the committed input, the force it gives or the slip "
                "position u - kt^-1 f overflows the float range"),
    16: ("dissipated_energy", "must be finite and >= 0 in a committed state"),
    17: ("u_z", "the committed phase must be 0 (stick), 1 (slip) or 2 (open), open iff n(u_z) = 0, and the "
                "committed normal load obey the rules of code 13"),
    18: ("f_x", "the committed force must lie in the slip disk |f| <= mu*n(u_z) (to 1e-9 relative; 0 while "
                "open) with a finite slip position u - kt^-1 f"),
}
#: error codes of :func:`contact3d_initial` (besides 13 and 15 of :data:`SETUP_ERRORS`)
INITIAL_ERRORS = {
    1: ("f0_x", "must be finite"),
    2: ("f0_y", "must be finite"),
    3: ("f0_x", "the initial force must satisfy |f0| <= mu*n(u_z) (f0 = 0 while open)"),
}
#: force magnitudes the segment kernels take unscaled (their squares stay normal floats)
_BAND_LO = 1e-100
_BAND_HI = 1e100
_P64 = 18446744073709551616.0          # 2**64
_M64 = 1.0 / 18446744073709551616.0    # 2**-64


@kernel
def contact3d_setup(par, aux):
    """Validate ``par`` and write ``aux``; 0 or a :data:`SETUP_ERRORS` code (``aux`` then untouched).

    The rules both contact FMUs share (``contact._step_stiffness_kernels.setup_code``, its
    numbering): the stiffness (1-5), then ``kn``, ``mu``, ``n0`` finite and in range, then the
    ranges of ``contact.law.check_slip_limit``: the eigenvalues of ``kt`` (9), ``kn`` (10), the
    slip limit ``mu n0`` (11) and ``kt`` over it (12).
    """
    code = setup_code(aux, par, par[4], par[5], par[3])
    if code == 0:
        aux[A_KN] = par[3]
        aux[A_N0] = par[5]
    return code


@kernel
def _load_code(aux, N):
    """0 if the normal load ``N`` (unclipped) is one a step can take, else 13."""
    if not math.isfinite(N):
        return 13
    if N > 0.0 and limit_code(aux[A_MU], N, aux[A_FLO], aux[A_FHI]):
        return 13
    return 0


@kernel
def _scale(M):
    """``(S, 1/S)``: 1 for a force magnitude ``M`` in the band, else a power of 2 near ``M``.

    Powers of 2 scale exactly, so the scaled segment gives the unscaled one's bits where that
    one is representable; inside the band nothing is scaled.
    """
    S = 1.0
    iS = 1.0
    if M == 0.0 or (M >= _BAND_LO and M <= _BAND_HI):
        return S, iS
    while M * iS > _P64:
        S *= _P64
        iS *= _M64
    while M * iS < _M64:
        S *= _M64
        iS *= _P64
    return S, iS


_DBL_MIN = 2.2250738585072014e-308


@kernel
def _scaled_loads(mu, Na, Nb, iS):
    """``(mu', Na', Nb')`` with ``mu' N' = mu N / S``: the loads times ``iS``, unless that makes a
    nonzero load subnormal or 0 (a load far below the force scale, e.g. ``mu = 1e91``,
    ``n = 5e-229``: it read as open, a state the FMU then refused); then ``mu`` times ``iS``."""
    a = Na * iS
    b = Nb * iS
    if (Na != 0.0 and abs(a) < _DBL_MIN) or (Nb != 0.0 and abs(b) < _DBL_MIN):
        m = mu * iS
        if m >= _DBL_MIN:
            return m, Na, Nb
    return mu, a, b


@kernel
def _segment(aux, fx, fy, dux, duy, Na, Nb, S, iS):
    """One sample of ``path3d_iso`` / ``path3d_aniso`` / ``_frictionless``: ``(fx, fy, energy, phase)``.

    Forces (and stiffnesses, loads or, for a load that would underflow, ``mu``) in units of ``S`` [N]
    (:func:`_scale`, :func:`_scaled_loads`; ``iS = 1/S``), the
    results back in N.  Without FMA contraction (``path3d_iso`` has it): the native build
    compiles for a generic CPU without FMA, so both builds give the same bits.
    """
    mu = aux[A_MU]
    if not mu > 0.0:
        if not Nb > 0.0:
            return 0.0, 0.0, 0.0, OPEN
        return 0.0, 0.0, 0.0, SLIP if (dux != 0.0 or duy != 0.0) else STICK
    if aux[A_ISO] != 0.0:
        if S == 1.0:
            fx, fy, _, en, ph = segment3d_iso(fx, fy, dux, duy, aux[A_K], mu, Na, Nb, True)
            return fx, fy, en, ph
        mu, Na, Nb = _scaled_loads(mu, Na, Nb, iS)
        fx, fy, _, en, ph = segment3d_iso(fx * iS, fy * iS, dux, duy, aux[A_K] * iS, mu, Na, Nb, True)
        return fx * S, fy * S, en * S, ph
    fx *= iS
    fy *= iS
    mu, Na, Nb = _scaled_loads(mu, Na, Nb, iS)
    sub = int(aux[A_SUB])
    inv = 1.0 / sub
    dx = dux * inv
    dy = duy * inv
    e = 0.0
    ph = STICK
    N0 = Na
    kxx, kxy, kyy = aux[A_KXX] * iS, aux[A_KXY] * iS, aux[A_KYY] * iS
    k1, k2 = aux[A_K1] * iS, aux[A_K2] * iS
    ixx, ixy, iyy = aux[A_IXX] * S, aux[A_IXY] * S, aux[A_IYY] * S
    for j in range(sub):
        N1 = Nb if j == sub - 1 else Na + (Nb - Na) * ((j + 1) * inv)
        fx, fy, _, de, ph = segment3d_aniso(fx, fy, dx, dy, kxx, kxy, kyy, aux[A_C], aux[A_S], k1, k2,
                                            ixx, ixy, iyy, mu, N0, N1)
        e += de
        N0 = N1
    return fx * S, fy * S, e * S, ph


@kernel
def _write(aux, ux, uy, Nb, fx, fy, e, ph, out):
    n = Nb if Nb > 0.0 else 0.0
    out[0] = -fx
    out[1] = -fy
    out[2] = -n
    out[3] = n
    out[4] = 0.0 if ph == OPEN else 1.0
    out[5] = 1.0 if ph == SLIP else 0.0
    out[6] = e
    write_slip_state(aux, out, 7, ux, uy, fx, fy, e)  # w = u_t while open (f = 0)
    out[12] = ph


@kernel
def _refuse(out, code):
    """NaN outputs (``in_contact``, ``slipping`` 0, no state to commit) and ``code``."""
    for i in range(OUT_LEN):
        out[i] = math.nan
    out[4] = 0.0
    out[5] = 0.0
    return code


@kernel
def _outputs_code(out):
    """0 if the outputs written by :func:`_write` are finite, else 15 (force, slip position) or 14."""
    return outputs_code(out[0], out[1], out[6], out[7], out[8], 15, 14)


@kernel
def contact3d_initial(aux, u, f0x, f0y, out):
    """State at the end of initialization: input ``u``, force on the body ``(f0x, f0y)``.

    The force on the ground ``-f0`` must lie in the slip disk ``mu n(u_z)``
    (to 1e-12 relative, as ``Contact3D.initial_state``); the phase is stick
    (open if ``n = 0``).  Writes ``out``; returns 0, an
    :data:`INITIAL_ERRORS` code (``out`` then undefined, but for code 3:
    ``out[0]`` the slip limit ``mu n(u_z)``, ``out[1]`` ``|f0|``, for the
    message) or a :data:`SETUP_ERRORS` code: 13 (``n(u_z)`` out of range), 15
    (the slip position overflows; ``out`` NaN).
    """
    if not math.isfinite(f0x):
        return 1
    if not math.isfinite(f0y):
        return 2
    Nb = aux[A_N0] + aux[A_KN] * u[2]
    if _load_code(aux, Nb):
        return _refuse(out, 13)
    R = aux[A_MU] * Nb if Nb > 0.0 else 0.0
    f0 = math.hypot(f0x, f0y)
    if f0 > R * (1.0 + 1e-12) + 1e-300:
        out[0] = R        # for the message: the slip limit and |f0|
        out[1] = f0
        return 3
    fx = -f0x if f0x != 0.0 else 0.0
    fy = -f0y if f0y != 0.0 else 0.0
    _write(aux, u[0], u[1], Nb, fx, fy, 0.0, STICK if Nb > 0.0 else OPEN, out)
    code = _outputs_code(out)
    return _refuse(out, code) if code else 0


@kernel
def contact3d_eval(aux, st, u, out):
    """Outputs for the input ``u`` after the committed state ``st`` (nothing committed).

    The input moves on a straight line from ``st``'s ``u`` to ``u``.  An input
    equal to the committed one gives the committed outputs.  Writes ``out``;
    returns 0, or a :data:`SETUP_ERRORS` code (the outputs are then NaN and
    ``out`` holds no state to commit): 13 a normal load ``n(u_z)`` out of
    range, 14 a dissipated energy that overflows, 15 an increment, force or
    slip position that does.  Forces far from 1 N are computed in scaled
    units (:func:`_scale`), so the kernels' squares neither over- nor underflow.
    """
    ux = u[0]
    uy = u[1]
    uz = u[2]
    kn = aux[A_KN]
    n0 = aux[A_N0]
    Nb = n0 + kn * uz
    if ux == st[0] and uy == st[1] and uz == st[2]:
        _write(aux, ux, uy, Nb, st[3], st[4], st[5], int(st[6]), out)
        return 0
    if _load_code(aux, Nb):
        return _refuse(out, 13)
    dux = ux - st[0]
    duy = uy - st[1]
    if not (math.isfinite(dux) and math.isfinite(duy)):
        return _refuse(out, 15)
    Na = n0 + kn * st[2]
    mu = aux[A_MU]
    M = max(max(abs(st[3]), abs(st[4])), max(mu * Na, mu * Nb))
    S, iS = _scale(M)
    fx, fy, de, ph = _segment(aux, st[3], st[4], dux, duy, Na, Nb, S, iS)
    _write(aux, ux, uy, Nb, fx, fy, st[5] + de, ph, out)
    code = _outputs_code(out)
    if code and mu > 0.0 and Na == Nb and Nb > 0.0:
        code = _constant_load(aux, st, ux, uy, dux, duy, Nb, out)
    return _refuse(out, code) if code else 0


@kernel
def _constant_load(aux, st, ux, uy, dux, duy, N, out):
    """A segment at a constant load ``N`` whose 3D kernels overflowed (an increment beyond about
    1e150 times the elastic range ``mu N / k``): the 2D law's overflow-safe step
    (``contact._step_stiffness_kernels.segment2d``), the same law at a constant load, energy ``F slip``.
    Writes ``out``; returns 0 or the :func:`_outputs_code`."""
    F = aux[A_MU] * N
    fx, fy, sl = segment2d(aux, st[3], st[4], dux, duy, F)
    _write(aux, ux, uy, N, fx, fy, st[5] + F * sl, SLIP if sl > 0.0 else STICK, out)
    return _outputs_code(out)


@kernel
def contact3d_state_check(aux, st):
    """0 if the committed state ``st`` is consistent with the contact ``aux``, else a code.

    Codes (:data:`SETUP_ERRORS`): 16 the energy is negative or not finite;
    17 the normal load ``n(u_z)`` breaks the rules of code 13, or the phase is
    not 0-2 or does not match ``n(u_z)`` (open iff ``n <= 0``); 18 the force
    lies outside the slip disk ``mu n`` (to 1e-9 relative; exactly 0 while
    open or for ``mu = 0``) or the slip position is not finite.  ``aux`` must
    come from a successful :func:`contact3d_setup`.
    """
    e = st[5]
    if not (math.isfinite(e) and e >= 0.0):
        return 16
    N = aux[A_N0] + aux[A_KN] * st[2]
    if _load_code(aux, N):
        return 17
    ph = st[6]
    if not (ph == STICK or ph == SLIP or ph == OPEN):
        return 17
    if (ph == OPEN) != (not N > 0.0):
        return 17
    R = aux[A_MU] * N if N > 0.0 else 0.0
    if not force_state_ok(aux, st[0], st[1], st[3], st[4], math.hypot(st[3], st[4]), R):
        return 18
    return 0
