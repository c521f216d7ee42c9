"""Alternating frequency-time evaluation (AFT) of the exact contact law.

The displacement harmonics ``U_h`` of every contact are synthesised at ``S``
samples ``theta_j = 2 pi j / S`` of one period, the exact time-domain contact
law runs over the sampled path (straight segments between samples: the exact
isotropic update, or the backward-Euler return mapping for a general SPD
``k``) to its periodic steady state, and the force samples are projected
back onto the harmonics (rectangle rule = DFT), with the exact Jacobian
``dF/dU`` (``docs/mhb.md``, "AFT and its periodic steady state").
:class:`AFT` does this for a contact list (used by
:mod:`oscillator.balance.multi`), :func:`aft_forces` for one contact.

Periodic steady state (the convention): the contact starts from the
mean-free state, ``f = k (u(theta_{S-1}) - U_0)``, clipped onto the slip disk
by the first segment if outside, and is cycled over the period.  A cycle
without slip is periodic (stick is exact and linear): the force keeps that
start, which for a stuck contact is ``k (u - U_0)`` (zero mean, the
describing-function convention).  A cycle with slip is repeated until the
state at the period start repeats to ``1e-12 max F`` (after the second cycle
Newton's method on the 2D fixed point of the period map accelerates the
geometric convergence of the force direction).  When the contact slips, the
periodic state is an attracting fixed point and is independent of the start.

Analytic Jacobian: each segment update is differentiated with respect to its
start force and its displacement increment (``contact._law_jac_kernels.seg_iso_d``,
``seg_aniso_d``), chained over the samples, and through the periodic steady
state by the implicit function theorem, ``ds/dU = (I - dP/ds)^{-1} dP/dU``
(slipping), or along the cycles from the mean-free start (stuck), then
projected on the harmonics.

Time-varying normal load: the slip limit of the segment ending at sample
``j`` is ``mu n(theta_j)`` (its end value, so that a slipping contact has
``|f| = mu n`` at the samples; the contact library's segment update applies
a drop of the limit as an instantaneous radial return); the force is zero at every sample with
``n(theta_j) <= 0`` (separation), and when ``n`` crosses zero upwards inside
a segment the contact restarts from ``f = 0`` at the (linearly
interpolated) crossing, so that the events are located to second order.
The normal load is given, not an unknown.

Threads: from :data:`PARALLEL_MIN_SAMPLES` (contacts x samples) on, the contacts are shared among
Numba's threads (``NUMBA_NUM_THREADS``, ``numba.set_num_threads`` in the calling thread), with
bit for bit the results of one thread (``docs/mhb.md``, "Threads in the AFT"); ``AFT(...,
parallel=True / False)`` (or the attribute :attr:`AFT.parallel`) forces the threaded or the
one-thread kernel.

Real layout of the harmonics (``M = 2H + 1`` per coordinate):
``[U_0, Re U_1, Im U_1, ..., Re U_H, Im U_H]`` with
``u(theta) = U_0 + Re sum_h U_h e^{i h theta}``; :func:`pack_harmonics` and
:func:`unpack_harmonics` convert from and to complex ``(H + 1, ...)`` arrays.
"""

from __future__ import annotations

import math
import threading
from typing import List, Optional

import numba
import numpy as np

from contact._law_jac_kernels import ANISO, FREE, ISO, STUCK, slip_limits
from contact.validation import FrictionInputError, check_int

from ..model.contacts import ModalContact, kernel_stiffness
from ._aft3d_kernels import ISO3
from ._aft_kernels import aft_eval, aft_eval_parallel

__all__ = ["AFT", "ISO3", "PARALLEL_MIN_SAMPLES", "aft_forces", "pack_harmonics", "unpack_harmonics"]


#: Work (contacts x samples per period, of one kind group: 2D or 3D contacts) from which an
#: evaluation of 2 contacts or more shares them among Numba's threads: 8 contacts at S = 256,
#: 32 at S = 64.  Below it one thread (the launch and the wait for a second thread cost more
#: than they save).  Read at every call (a test may lower it).  Measured in
#: ``benchmarks/bench_aft_threads.py``.
PARALLEL_MIN_SAMPLES = 2048

#: One parallel AFT region at a time in a process: another Python thread (a Dask worker running
#: several tasks) that finds it taken runs its evaluation in its own thread instead.  Numba's
#: ``workqueue`` layer aborts the process on concurrent parallel regions, ``omp`` gives every
#: calling thread a team of its own (more threads than ``NUMBA_NUM_THREADS``).
_PARALLEL_LOCK = threading.Lock()


class AFT:
    """AFT of a contact list: kinds, stiffness parameters, slip limits, bases; call to evaluate.

    Parameters
    ----------
    contacts : list of ModalContact
    H : int
        Highest harmonic.
    S : int
        Samples per period.
    tol : float
        Periodicity tolerance of the contact cycles, relative to ``max F``.
    max_cycles : int
        Cycle limit of the periodic steady state.
    parallel : bool or None
        Numba's threads for the contacts: ``None`` (default) from :data:`PARALLEL_MIN_SAMPLES`
        contacts x samples on (and 2 contacts, more than one Numba thread), ``True`` always (the
        threaded kernel also for one contact or one thread), ``False`` never.  The results are bit
        for bit the same; while another parallel AFT runs in the process, one thread is used
        (``docs/mhb.md``, "Threads in the AFT").  An attribute: it may be changed between calls.

    Attributes
    ----------
    T, W : ndarray, shape (S, 2H + 1)
        Synthesis matrix ``[1, cos th, -sin th, cos 2th, ...]`` and projection
        weights at ``th_j = 2 pi j / S``.
    kind : ndarray of int, shape (C,)
        ``FREE``, ``STUCK``, ``ISO`` or ``ANISO`` (``contact._law_jac_kernels``),
        or :data:`ISO3` (a 3D contact).
    d : int
        Coordinates per contact: 2, or 3 (``x, y, z``) if any contact is 3D
        (then a 2D contact's ``z`` is a zero coordinate with zero force).
    us : ndarray, shape (dC,)
        Scales of the dimensionless unknowns, ``k_max / (mu n_mean)`` per
        contact (3D: ``max(k, kn) / (mu n0)``; 1 for a free or stuck contact).
    info : ndarray, shape (C, 8)
        Of the last evaluation (see ``_aft_kernels.aft_eval``).
    """

    def __init__(self, contacts: List[ModalContact], H: int, S: int, tol: float = 1e-12,
                 max_cycles: int = 200, parallel: Optional[bool] = None):
        self.parallel = parallel
        self.contacts = contacts
        self.H = H
        self.S = S
        self.M = M = 2 * H + 1
        C = len(contacts)
        self.C = C
        th = 2.0 * math.pi * np.arange(S) / S
        T = np.empty((S, M))
        T[:, 0] = 1.0
        for h in range(1, H + 1):
            T[:, 2 * h - 1] = np.cos(h * th)
            T[:, 2 * h] = -np.sin(h * th)
        self.T = T
        W = T * (2.0 / S)
        W[:, 0] = 1.0 / S
        self.W = np.ascontiguousarray(W)
        self.theta = th
        self.kind = np.empty(C, dtype=np.int64)
        self.kpar = np.empty((C, 8))
        self.sub = np.empty(C, dtype=np.int64)
        self.Fs = np.zeros((C, S))
        self.Fm = np.zeros((C, S))
        self.Lam = np.full((C, S), -1.0)
        self.d = d = 3 if any(ct.is_3d for ct in contacts) else 2
        self.us = np.ones(d * C)
        for c, ct in enumerate(contacts):
            self.kpar[c] = kernel_stiffness(ct.k)
            self.sub[c] = ct.substeps
            if ct.is_3d:
                self.kind[c] = ISO3
                if not ct.isotropic:
                    raise FrictionInputError(
                        f"`contacts[{c}].k` must be isotropic for the multi-harmonic balance of a 3D "
                        f"contact (anisotropic: use time_integrate_contacts), got {ct.k.tolist()!r}")
                sc = max(float(ct.k[0, 0]), ct.kn) / (ct.mu * ct.n0) if ct.mu * ct.n0 > 0 else 1.0
                self.us[d * c:d * c + 3] = sc
                continue
            if ct.stuck:
                self.kind[c] = STUCK
                continue
            slip_limits(np.ascontiguousarray(ct.normal_load, dtype=complex), float(ct.mu), S,
                          self.Fs[c], self.Fm[c], self.Lam[c])
            Fs = self.Fs[c]
            if not np.any(Fs > 0.0):
                self.kind[c] = FREE
                continue
            self.kind[c] = ISO if ct.isotropic else ANISO
            # dimensionless unknowns u_bar = k u / (mu n) (the paper's, with the
            # largest eigenvalue of k and the mean slip limit)
            kmax = float(np.max(np.linalg.eigvalsh(ct.k)))
            fmx = float(np.max(Fs))  # mean of Fs / max: no overflow of the sum at mu n = 1e308
            self.us[d * c:d * c + 2] = kmax / (float(np.mean(Fs / fmx)) * fmx)
        self.tol = tol
        self.max_cycles = max_cycles
        #: The 2D contacts' parameters of the kernels (``_aft_kernels.aft_eval``).
        self.par = (self.Fs, self.Fm, self.Lam, self.kind, self.kpar, self.sub)
        self.fhat = np.empty((C, d, M))
        self.dF = np.empty((C, d * M, d * M))
        self.fout = np.empty((C, S, d))
        self.info = np.empty((C, 8))
        if d == 3:
            self._split(contacts)

    @property
    def parallel(self) -> Optional[bool]:
        """The thread choice (see the class parameters): ``None``, ``True`` or ``False``."""
        return self._parallel

    @parallel.setter
    def parallel(self, value: Optional[bool]) -> None:
        if value is not None and not isinstance(value, (bool, np.bool_)):
            raise FrictionInputError(f"`parallel` must be None, True or False, got {value!r}")
        self._parallel = None if value is None else bool(value)

    def _run(self, contacts: int, *args) -> None:
        """``aft_eval_parallel(*args)`` if :attr:`parallel` asks for it (``None``: 2 contacts or more,
        ``contacts * S >= PARALLEL_MIN_SAMPLES`` and more than one Numba thread in the calling thread)
        and no other parallel AFT is running, else ``aft_eval(*args)``; the two give bit for bit the
        same outputs.  The work is tested first: ``numba.get_num_threads()`` starts Numba's thread
        pool, which a small model never needs."""
        threaded = self._parallel
        if threaded is None:
            threaded = contacts > 1 and contacts * self.S >= PARALLEL_MIN_SAMPLES and numba.get_num_threads() > 1
        if threaded and _PARALLEL_LOCK.acquire(blocking=False):
            try:
                aft_eval_parallel(*args)
            finally:
                _PARALLEL_LOCK.release()
        else:
            aft_eval(*args)

    def _split(self, contacts: List[ModalContact]) -> None:
        """The 2D and the 3D contacts of a problem with 3 coordinates per contact."""
        i3 = np.flatnonzero(self.kind == ISO3)
        i2 = np.flatnonzero(self.kind != ISO3)
        self.i2, self.i3 = i2, i3
        self.p2 = tuple(np.ascontiguousarray(a[i2]) for a in self.par)
        self.p3 = tuple(np.array([getattr(contacts[c], f) if f != "k" else contacts[c].k[0, 0] for c in i3],
                                 dtype=float) for f in ("k", "mu", "kn", "n0"))
        M, S = self.M, self.S
        self.b2 = (np.empty((i2.size, 2, M)), np.empty((i2.size, 2 * M, 2 * M)), np.empty((i2.size, S, 2)),
                   np.empty((i2.size, 8)))
        self.b3 = (np.empty((i3.size, 3, M)), np.empty((i3.size, 3 * M, 3 * M)), np.empty((i3.size, S, 3)),
                   np.empty((i3.size, 8)))

    def __call__(self, U: np.ndarray, want_jac: bool = True):
        """``U`` (C, d, M) [m] -> ``fhat`` (C, d, M) [N], ``dF`` (C, dM, dM) (internal buffers).

        ``want_jac=False`` skips the Jacobian: ``dF`` is then not written (it keeps the
        Jacobian of the last evaluation that computed one); ``fhat``, ``info`` and the force
        samples are bit for bit those of ``want_jac=True``.  Many contacts run in Numba's
        threads (:data:`PARALLEL_MIN_SAMPLES`, ``docs/mhb.md``, "Threads in the AFT"), with
        the same results as one thread.
        """
        want_jac = bool(want_jac)
        tail = (self.tol, self.max_cycles, want_jac)
        if self.d == 2:
            self._run(self.C, np.ascontiguousarray(U), self.T, self.W, self.par, *tail, self.fhat, self.dF,
                      self.fout, self.info)
            return self.fhat, self.dF
        M = self.M
        self.fhat[:] = 0.0
        self.fout[:] = 0.0
        if want_jac:
            self.dF[:] = 0.0
        if self.i2.size:
            fh, dF, fo, inf = self.b2
            self._run(self.i2.size, np.ascontiguousarray(U[self.i2, :2]), self.T, self.W, self.p2, *tail, fh, dF,
                      fo, inf)
            self.fhat[self.i2, :2] = fh
            if want_jac:
                self.dF[self.i2, :2 * M, :2 * M] = dF
            self.fout[self.i2, :, :2] = fo
            self.info[self.i2] = inf
        if self.i3.size:
            fh, dF, fo, inf = self.b3
            self._run(self.i3.size, np.ascontiguousarray(U[self.i3]), self.T, self.W, self.p3, *tail, fh, dF, fo,
                      inf)
            self.fhat[self.i3] = fh
            if want_jac:
                self.dF[self.i3] = dF
            self.fout[self.i3] = fo
            self.info[self.i3] = inf
        return self.fhat, self.dF

    def open_fraction(self) -> np.ndarray:
        """Fraction of the samples of the last evaluation at which each contact is open (3D), shape (C,)."""
        out = np.zeros(self.C)
        for c in range(self.C):
            if self.kind[c] == ISO3:
                out[c] = float(np.mean(self.fout[c, :, 2] <= 0.0))
        return out

    def regimes(self) -> List[str]:
        out = []
        for c in range(self.C):
            kd = self.kind[c]
            if kd == FREE:
                out.append("free")
            elif kd == STUCK:
                out.append("stuck")
            else:
                nsl, nsep = self.info[c, 5], self.info[c, 6]
                if nsep > 0:
                    out.append("separating")
                elif nsl == 0:
                    out.append("stuck")
                elif nsl >= self.S:
                    out.append("slip")
                else:
                    out.append("stick-slip")
        return out


def aft_forces(contact: ModalContact, u_harmonics, *, samples: int = 256, jacobian: bool = False):
    """AFT of one contact: force harmonics for displacement harmonics.

    Parameters
    ----------
    contact : ModalContact
        (its ``mode_shape`` is not used).
    u_harmonics : array_like, complex, shape (H + 1, 2) or, 3D contact, (H + 1, 3)
        ``U_h`` of ``(x, y)`` (3D: ``(x, y, z)``) [m],
        ``u(theta) = U_0 + Re sum_h U_h e^{i h theta}`` (``Im U_0`` ignored);
        finite.  A 3D contact with (H + 1, 2) means ``z = 0``.
    samples : int
        Samples per period ``S``.
    jacobian : bool
        Also return ``d F / d U`` in the real layout
        ``[U_0, Re U_1, Im U_1, ..., Im U_H]`` per coordinate, shape
        (2(2H+1), 2(2H+1)) [N/m].

    Returns
    -------
    F : ndarray, complex, shape (H + 1, 2) or (H + 1, 3)
        Force harmonics (force on the ground; 3D: ``(f_x, f_y, n)``) [N].
    f : ndarray, shape (S, 2) or (S, 3)
        Force samples of the periodic cycle at ``theta_j = 2 pi j / S`` [N].
    info : dict
        ``cycles``, ``converged``, ``slipping``, ``regime`` (3D: also ``open_fraction``).
    dF : ndarray (only with ``jacobian``)
    """
    if not isinstance(contact, ModalContact):
        raise FrictionInputError(f"`contact` must be a ModalContact, got {type(contact).__name__}")
    try:
        Uh = np.asarray(u_harmonics, dtype=complex)
    except (TypeError, ValueError):
        raise FrictionInputError(f"`u_harmonics` must be complex numbers, got {u_harmonics!r:.80}") from None
    d = 3 if contact.is_3d else 2
    if contact.is_3d and Uh.ndim == 2 and Uh.shape[1] == 2:
        Uh = np.column_stack([Uh, np.zeros(Uh.shape[0])])
    if Uh.ndim != 2 or Uh.shape[1] != d or Uh.shape[0] < 2:
        raise FrictionInputError(f"`u_harmonics` must have shape (H + 1, {d}) with H >= 1, got {Uh.shape}")
    if not np.all(np.isfinite(Uh)):
        bad = Uh[~np.isfinite(Uh)][0]
        raise FrictionInputError(f"`u_harmonics` must be finite, got {bad!r}")
    H = Uh.shape[0] - 1
    S = check_int("samples", samples, 4 * H + 4)
    aft = AFT([contact], H, S)
    U = pack_harmonics(Uh[None], H)
    fhat, dF = aft(U)
    F = unpack_harmonics(fhat[0], H)
    info = {"cycles": int(aft.info[0, 0]), "converged": bool(aft.info[0, 1] > 0.5),
            "slipping": bool(aft.info[0, 2] > 0.5), "regime": aft.regimes()[0]}
    if contact.is_3d:
        F[0, 2] += contact.n0  # the normal load itself (the AFT's z force is n - n0)
        info["open_fraction"] = float(aft.open_fraction()[0])
    if jacobian:
        return F, aft.fout[0].copy(), info, dF[0].copy()
    return F, aft.fout[0].copy(), info


def pack_harmonics(Uh: np.ndarray, H: int) -> np.ndarray:
    """complex (C, H+1, d) -> real (C, d, M)."""
    C = Uh.shape[0]
    U = np.empty((C, Uh.shape[2], 2 * H + 1))
    U[:, :, 0] = Uh[:, 0, :].real
    for h in range(1, H + 1):
        U[:, :, 2 * h - 1] = Uh[:, h, :].real
        U[:, :, 2 * h] = Uh[:, h, :].imag
    return U


def unpack_harmonics(U: np.ndarray, H: int) -> np.ndarray:
    """real (..., M) -> complex (H+1, ...) along the last axis."""
    out = np.empty((H + 1,) + U.shape[:-1], dtype=complex)
    out[0] = U[..., 0]
    for h in range(1, H + 1):
        out[h] = U[..., 2 * h - 1] + 1j * U[..., 2 * h]
    return out
