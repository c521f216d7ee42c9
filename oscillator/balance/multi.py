"""Multi-harmonic balance with alternating frequency-time evaluation of the exact contact law.

Model (Section 5.1 of the paper, generalised): ``N`` modes and ``C`` 2D
friction contacts (:class:`oscillator.model.contacts.ModalContact`), contact ``c``
with mode shapes ``Phi_c`` (N, 2) in its own tangential directions, its own
SPD stiffness ``k_c``, friction coefficient ``mu_c`` and normal load
``n_c(t)`` (constant, stuck, or with harmonics of the excitation).  With
``u_c = Phi_c^T q`` the relative displacement of contact ``c`` and ``f_c``
its force on the ground,

.. math::

    m_r (\\ddot q_r + 2 \\zeta_r \\omega_r \\dot q_r + \\omega_r^2 q_r)
    = \\mathrm{Re}(Q_r e^{i \\omega t}) - \\sum_c \\boldsymbol\\phi_{cr}^T \\mathbf f_c .

Harmonic balance with harmonics ``h = 0..H`` of ``omega``,
``u(t) = U_0 + Re sum_h U_h e^{i h omega t}``, condensed exactly onto the
``P = 2C`` contact coordinates as in the single-term path
(:mod:`oscillator.balance.single`, generalised):

.. math::

    \\mathbf U_h - \\mathbf U_{lin,h}(\\omega) + \\mathbf G_h(\\omega) \\mathbf F_h(\\mathbf U) = 0,\\qquad
    \\mathbf G_h = \\boldsymbol\\Phi^T \\mathrm{diag}\\big(1/(m_r(\\omega_r^2 - h^2\\omega^2
    + 2 i \\zeta_r \\omega_r h \\omega))\\big) \\boldsymbol\\Phi ,

``U_lin`` the linear response to the excitation (fundamental only).

The contact forces ``F_h(U)`` and their exact Jacobian come from the
alternating frequency-time evaluation of the exact contact law,
:mod:`oscillator.balance.aft` (the periodic steady-state convention, the
analytic Jacobian and the time-varying normal load are documented there and
in ``docs/mhb.md``).  The normal load of a 2D contact is given, not an
unknown; a 3D contact (``kn``, ``n0``) adds its normal coordinate ``z`` and the
load ``n = max(0, n0 + kn u_z)`` follows the motion (AFT of the exact 3D law,
:mod:`oscillator.balance._aft3d_kernels`; 3 coordinates per contact then).

Frequency is followed by the FRF driver :mod:`oscillator.balance.frf`,
exactly as the single-term path; results are :class:`MHBResult` (an
:class:`FRFResult`) of :class:`MHBPoint` (an :class:`HBPoint`: fundamental
amplitudes, phases, ellipse, regime, ...) plus the harmonic content.

``oscillator.time_integrate_contacts`` integrates the same model directly
(the arbiter for several contacts, anisotropic ``k`` and time-varying normal
loads).
"""

from __future__ import annotations

import time
from typing import Any, List

import numpy as np

from contact.validation import FrictionInputError, check_int, check_scalar

from ..model.contacts import ModalContact, resolve_contacts
from ..model.system import ModalSystem
from .frf import check_freq_range, check_freqs, check_mhb_memory, solve_start, trace_frf
from .mhb_problem import MHBProblem, ModalMHBProblem, make_problem, resolve_space
from .results import MHBPoint, MHBResult
from .stability import label_losses

__all__ = ["MHBProblem", "ModalMHBProblem", "multi_harmonic_balance", "mhb_point", "mhb_memory", "hb_stability"]


def mhb_memory(system: ModalSystem, contacts: Any, harmonics: int = 5, samples: int = 256,
               space: str = "auto") -> int:
    """Validate the size of a multi-harmonic balance before it runs: its memory [bytes].

    Parameters as :func:`multi_harmonic_balance`.  Raises
    :class:`~contact.FrictionInputError` naming ``harmonics``, ``samples`` or
    ``space`` when the balance would need more than
    :data:`oscillator.balance.frf.MAX_BALANCE_BYTES` (the model of
    :func:`oscillator.balance.frf.check_mhb_memory` for the formulation taken).
    """
    return _sizes(system, resolve_contacts(system, contacts), harmonics, samples, space)[3]


def _sizes(system, cts, harmonics, samples, space):
    H = check_int("harmonics", harmonics, 1)
    S = check_int("samples", samples, 4 * H + 4)
    space = resolve_space(system, cts, space)
    d = 3 if any(c.is_3d for c in cts) else 2
    need = check_mhb_memory(H, S, len(cts), d, modes=system.n_modes if space == "modal" else None)
    return H, S, space, need


def _setup(system, contacts, harmonics, samples, tol, space, aft_tol=1e-12, stability=False):
    cts = resolve_contacts(system, contacts)
    H, S, space, _ = _sizes(system, cts, harmonics, samples, space)
    tol = check_scalar("tol", tol, minimum=0.0, strict=True)
    if not isinstance(stability, (bool, np.bool_)):
        raise FrictionInputError(f"`stability` must be True or False, got {stability!r}")
    prob = make_problem(system, cts, H, S, space, aft_tol)
    prob.stability = bool(stability)
    return prob, tol


def mhb_point(system: ModalSystem, contacts: Any, freq_hz: float, *, harmonics: int = 5,
              samples: int = 256, initial=None, tol: float = 1e-10, space: str = "auto",
              stability: bool = False) -> MHBPoint:
    """Multi-harmonic balance at a single frequency (Newton from linear guesses).

    Parameters as :func:`multi_harmonic_balance`; ``initial`` may be an
    :class:`HBPoint`/:class:`MHBPoint`, or complex contact-displacement
    harmonics ``(H + 1, 2C)`` or fundamentals ``(2C,)`` [m].
    """
    prob, tol = _setup(system, contacts, harmonics, samples, tol, space, stability=stability)
    f0 = check_scalar("freq_hz", freq_hz, minimum=0.0, strict=True)
    check_freq_range(system, f0, prob.H, "freq_hz")
    r = solve_start(prob, prob.guesses(f0, initial), tol)
    return prob.point(r.x, r.residual, r.iterations, r.success, True)


def _label(contacts: List[ModalContact]) -> Any:
    if len(contacts) == 1:
        return contacts[0].label
    return [c.label for c in contacts]


def multi_harmonic_balance(system: ModalSystem, contacts: Any, freqs_hz, *, harmonics: int = 5,
                           samples: int = 256, tol: float = 1e-10, refine_peaks: bool = True,
                           initial=None, space: str = "auto", stability: bool = False) -> MHBResult:
    """Frequency response by multi-harmonic balance (AFT of the exact contact law).

    Parameters
    ----------
    system : ModalSystem
    contacts : None, ModalContact, sequence of ModalContact, float, "stuck", Contact2D or ContactSpec
        The contacts (see :func:`resolve_contacts`); ``None`` takes
        ``system.contacts`` (e.g. from :meth:`ModalSystem.from_file`); a
        normal load [N] is one contact with the system's default ``k``,
        ``mu`` and ``mode_shape``.
    freqs_hz : array_like, shape (G,)
        Increasing frequencies [Hz] (the grid of the continuation).
    harmonics : int
        Highest harmonic ``H >= 1`` (harmonics ``0..H`` are balanced).
    samples : int
        AFT samples per period ``S >= 4 H + 4`` (default 256).  The sampled
        path is a polygon through the exact displacement: the force
        coefficients carry an ``O(S^-2)`` error (about 3e-5 of ``mu n`` at
        256 for Table 1).
    tol : float
        Newton tolerance on the dimensionless residual (default 1e-10).
    refine_peaks : bool
        Locate the peaks of ``|X_1|`` between samples (default True).
    initial : optional
        Guess at the first frequency (see :func:`mhb_point`).
    space : {"auto", "contact", "modal"}
        The formulation (:mod:`oscillator.balance.mhb_problem`): the
        harmonics of the contact coordinates (``d C (2H + 1)`` unknowns) or
        of the modal coordinates (``N (2H + 1)``); both solve the same
        equations to ``tol``.  ``"auto"`` (default) takes modal space when the
        modes are fewer than the contact coordinates (``N < d C``, ``d = 3``
        with any 3D contact), where it is faster (``docs/mhb.md``, "Speed at
        scale").
    stability : bool
        Compute the Hill stability of every branch point (``MHBPoint.stable``,
        ``floquet_exponents``, ``stability_loss``; ``docs/mhb.md``, "Stability").
        Default False: no extra cost.

    Returns
    -------
    MHBResult
        The single-term result fields (fundamental of contact 0) plus the
        harmonic content of every point.
    """
    t0 = time.perf_counter()
    prob, tol = _setup(system, contacts, harmonics, samples, tol, space, stability=stability)
    f = check_freqs(freqs_hz)
    check_freq_range(system, float(f[-1]), prob.H)
    if prob.linear_only:
        tol = min(tol, 1e-14)
    tr = trace_frf(prob, f, tol, refine_peaks, initial)
    if prob.stability:
        label_losses(tr.points)
    return MHBResult(_label(prob.contacts), tr.points, tr.peaks, tr.folds_hz, tr.success, tr.message,
                     "aft", time.perf_counter() - t0, harmonics=prob.H, samples=prob.S,
                     contacts=prob.contacts)


def hb_stability(system: ModalSystem, result, *, samples: int = 256, rtol: float = 1e-3):
    """Hill stability of the points of a single-term frequency response (one contact).

    Each point of ``result`` (an :class:`~oscillator.balance.results.FRFResult` of
    :func:`oscillator.balance.single.harmonic_balance`) is solved again as the single-term
    balance by AFT (:func:`mhb_point` with ``harmonics=1``, started from the point: the same
    solution to the describing functions' accuracy, 0-2 Newton iterations) with
    ``stability=True`` (:mod:`oscillator.balance.stability`).

    Parameters
    ----------
    system : ModalSystem
    result : FRFResult
    samples : int
        AFT samples per period (default 256).
    rtol : float
        The AFT point is taken as the same solution when its ``amp_x`` is within ``rtol`` of the
        point's (default 1e-3); else the point's stability is not determined.

    Returns
    -------
    stable, known : ndarray of bool, shape (P,)
        Per point: stable (True where not determined) and whether it was determined.
    """
    pts = list(result.points)
    stable = np.ones(len(pts), dtype=bool)
    known = np.zeros(len(pts), dtype=bool)
    for i, p in enumerate(pts):
        q = mhb_point(system, result.normal_load, p.freq_hz, harmonics=1, samples=samples, initial=p,
                      stability=True)
        if q.success and q.stable is not None and abs(q.amp_x - p.amp_x) <= rtol * max(abs(p.amp_x), 1e-300):
            stable[i] = bool(q.stable)
            known[i] = True
    return stable, known
