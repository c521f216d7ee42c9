"""Single-term harmonic balance of a modal structure with a 2D friction contact.

Section 5.2 of the paper.  With ``x(t) = Re(X exp(i omega t))`` and
``y(t) = Re(Y exp(i omega t))`` at the contact and ``F`` the complex fundamental
of the contact force on the ground, the modal equations condense exactly onto
the contact:

.. math::

    \\mathbf z = \\mathbf z_{lin}(\\omega) - \\mathbf G(\\omega)\\,\\mathbf F(\\mathbf z),\\qquad
    \\mathbf G = \\sum_r \\boldsymbol\\phi_r \\boldsymbol\\phi_r^T H_r,\\quad
    \\mathbf z_{lin} = \\sum_r \\boldsymbol\\phi_r H_r Q_r e^{i\\alpha_r},

``H_r = 1 / (m_r (omega_r^2 - omega^2 + 2 i zeta_r omega_r omega))``.  In the
dimensionless unknowns ``u_bar = k z / (mu n)`` (isotropic ``k``) the residual
solved by Newton's method is

.. math::

    \\mathbf R = \\bar{\\mathbf u} - \\bar{\\mathbf u}_{lin} + k \\mathbf G\\, \\bar{\\mathbf F}(\\bar{\\mathbf u}) = 0 .

``F_bar`` is eq. (16) in the principal axes of the ellipse of ``u_bar``
(:mod:`oscillator.model.ellipse`), rotated back; a clockwise ellipse is the
mirror image of a counter-clockwise one, and written as
``F_bar = c_u (E1 u_bar)/a + c_v (E2 u_bar)/b`` (``E_i`` the projectors on the
principal axes, ``c_u = fs_u + i fc_u``, ``c_v = fs_v + i fc_v``) the phase and
the mirror drop out, which gives the analytic Jacobian by the chain rule
(``oscillator.balance._hb_kernels.hb_force``).  Frequency is followed by the
FRF driver :mod:`oscillator.balance.frf` (pseudo-arclength continuation
through folds, refined peaks).  The two linear limits (``n = 0`` and fully
stuck) are solved by the same path with ``F = 0`` and ``F = k z``: they are
exact.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any, Callable, List, Optional, Sequence

import numpy as np
from scipy.optimize import minimize_scalar

from contact.validation import FrictionInputError, check_scalar

from ..model.contacts import STUCK, ContactSpec, resolve_contact
from ..model.ellipse import decompose_ellipse
from ..model.system import ModalSystem
from ._hb_kernels import hb_axes, hb_force_batch, hb_linear, hb_residual
from .describing import REGIMES, DFProvider, default_provider
from .frf import (SCALE_FLOOR, amplitude_scale, check_freq_range, check_freqs, cycle_energy, solve_start,
                  static_response, trace_frf)
from .results import FRFResult, HBPoint

__all__ = [
    "FIG8_LOADS",
    "HBProblem",
    "OptimumResult",
    "harmonic_balance",
    "hb_point",
    "frequency_sweep",
    "optimal_normal_load",
    "frequency_grid",
    "MAX_GRID_POINTS",
    "MAX_SCAN_LOADS",
]

#: Normal loads of Figure 8 of the paper [N] (plus the stuck limit).
FIG8_LOADS: tuple = (0.0, 0.5, 1.0, 2.0, 5.0, 10.0, 15.0, 20.0, STUCK)


#: Most frequencies a :func:`frequency_grid` may have (1e7: 80 MB of floats, and every one is solved).
MAX_GRID_POINTS = 10_000_000


#: Most loads of :func:`optimal_normal_load`'s coarse scan (each a full harmonic-balance sweep of
#: the band: 1000 sweeps of Figure 8's 361 frequencies at 0.03-0.05 s each, docs/limits.md).
MAX_SCAN_LOADS = 1000


def frequency_grid(fmin: float = 0.8, fmax: float = 1.7, step: float = 0.0025) -> np.ndarray:
    """Equally spaced frequencies ``fmin, fmin + step, ..., fmax`` [Hz] (Figure 8 band).

    At most :data:`MAX_GRID_POINTS` (1e7) frequencies; the count is formed in
    floats and written compactly ("`step` must be >= 9e-08 [Hz] (at most 1e+07
    frequencies from fmin = 0.8 to fmax = 1.7), got 1e-300, which gives 9e+299").
    """
    fmin = check_scalar("fmin", fmin, minimum=0.0, strict=True)
    fmax = check_scalar("fmax", fmax, minimum=0.0, strict=True)
    step = check_scalar("step", step, minimum=0.0, strict=True)
    if not fmax > fmin:
        raise FrictionInputError(f"`fmax` must be > fmin = {fmin:g}, got {fmax:g}")
    count = (fmax - fmin) / step  # float: inf or 1e300 for a tiny step, never a 300-digit integer
    if not count < MAX_GRID_POINTS:
        least = (fmax - fmin) / (MAX_GRID_POINTS - 1)
        raise FrictionInputError(
            f"`step` must be >= {least:.3g} [Hz] (at most {MAX_GRID_POINTS:.0e} frequencies from fmin = {fmin:g} "
            f"to fmax = {fmax:g}), got {step:g}, which gives {count + 1:.3g}")
    n = int(math.floor(count + 1e-9)) + 1
    return fmin + step * np.arange(n)


# --------------------------------------------------------------------------
# the condensed problem
# --------------------------------------------------------------------------


class HBProblem:
    """Residual/Jacobian of the condensed harmonic balance; ``x = (Re u, Im u, f_hz)``.

    The :class:`oscillator.balance.frf.FRFProblem` of the single-term balance:
    ``x = (Re u_x, Re u_y, Im u_x, Im u_y, f_hz)`` with ``u = us z`` (``us =
    k / (mu n)`` with friction, the paper's ``u_bar``; 1 for the linear limits).
    """

    #: ``amp_rows @ x`` = (Re X, Im X): x[0], x[2] (frf.FRFProblem)
    amp_rows = np.array([[1.0, 0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0, 0.0]])

    def __init__(self, system: ModalSystem, spec: ContactSpec, provider: Optional[DFProvider]):
        self.system = system
        self.spec = spec
        if spec.free:
            self.mode = 0
        elif spec.stuck:
            self.mode = 1
        else:
            self.mode = 2
        if self.mode != 0 and not spec.isotropic:
            raise FrictionInputError(
                "`contact` must have an isotropic stiffness k*I for the harmonic balance (the "
                f"describing functions of eq. 15 are dimensionless with a scalar k), got k = {spec.k.tolist()!r}")
        self.k = float(spec.k[0, 0])
        Q = system.modal_force
        # unknowns: u_bar = k z / (mu n) with friction; z [m] otherwise; x holds u / c
        self.us, self.c = self._scale(static_response(system.mode_shape, Q, system.mass, system.omega),
                                      spec, float(np.max(np.abs(Q))))
        self.kc = self.k if self.mode != 0 else 0.0
        self.provider = provider if self.mode == 2 else None
        self.mass = np.ascontiguousarray(system.mass)
        self.wr = np.ascontiguousarray(system.omega)
        self.zeta = np.ascontiguousarray(system.damping_ratio)
        self.phx = np.ascontiguousarray(system.mode_shape[:, 0])
        self.phy = np.ascontiguousarray(system.mode_shape[:, 1])
        self.qre = np.ascontiguousarray(Q.real)
        self.qim = np.ascontiguousarray(Q.imag)
        self.lin = np.zeros(12, dtype=complex)
        self.R = np.zeros(4)
        self.J = np.zeros((4, 5))
        self.Fb = np.zeros(2, dtype=complex)
        self._z4 = np.zeros(4)
        self.nev = 0
        self.linear_only = self.mode != 2
        # the friction force F_bar is homogeneous of degree 0 in u, the stuck one of degree 1
        self.kl = self.kc / self.c if self.mode == 2 else self.kc

    def _scale(self, static: np.ndarray, spec: ContactSpec, qmax: float):
        """``(us, c)``: unknowns ``u = us z`` held as ``u / c`` (:func:`.frf.amplitude_scale`).

        With friction and ``k |z| / (mu n)`` below ``2**-SCALE_FLOOR``, or a scale ``c`` so
        small that ``k / c`` overflows, the contact is stuck: the problem becomes the stuck
        limit (exact).
        """
        what = "`modal_force` (a model's `force_amplitude`)"
        if self.mode == 2:
            us = self.k / spec.slip_limit
            c = amplitude_scale(us, static, what + " with `mu * normal_load`")
            # the stuck term of the residual carries k / c: at the floor of c (k |z| / (mu n)
            # about 2**-1020, deep in stick, exactly the stuck limit) it overflowed for k > 1.8
            if c != 0.0 and math.isfinite(self.k / c):
                return us, c
            self.mode = 1
        c = amplitude_scale(1.0, static, what)
        if c == 0.0:
            raise FrictionInputError(f"{what} must give a linear response above 2**-{SCALE_FLOOR} (9e-308) "
                                     f"[m], got max |Q| = {qmax:.3g}: scale the model's units")
        return 1.0, c

    def linear(self, f_hz: float) -> np.ndarray:
        hb_linear(2.0 * math.pi * f_hz, self.mass, self.wr, self.zeta, self.phx, self.phy,
                           self.qre, self.qim, self.kl, self.us / self.c, self.lin)
        return self.lin

    def __call__(self, x: np.ndarray):
        self.nev += 1
        self.linear(x[4])
        if self.mode == 2:
            a, b = hb_axes(x)
            c = self.c
            vals, da, db = self.provider.scalar(c * a, c * b)
            if c != 1.0:  # derivatives in the scaled unknowns
                da = da * c
                db = db * c
        else:
            vals = da = db = self._z4
        R = np.empty(4)
        J = np.empty((4, 5))
        hb_residual(x, self.lin, self.mode, vals, da, db, R, J, self.Fb)
        J[:, 4] *= 2.0 * math.pi  # d/df_hz
        return R, J

    # ------------------------------------------------------------- helpers
    def y_scale(self, x: np.ndarray) -> float:
        """Scale of the unknowns for the continuation: 5% of ``|u|``."""
        return 0.05 * max(math.sqrt(float(x[0] ** 2 + x[1] ** 2 + x[2] ** 2 + x[3] ** 2)), 1e-300)

    def guesses(self, f0: float, initial=None) -> List[np.ndarray]:
        """``initial`` (complex ``(X, Y)`` [m]), the stuck and free linear responses, and
        with friction the stuck shape scaled to ``a_bar = 3`` (rigid-Coulomb-like)."""
        guesses = []
        if initial is not None:
            z = np.asarray(initial, dtype=complex).reshape(2) * (self.us / self.c)
            guesses.append(np.array([z[0].real, z[1].real, z[0].imag, z[1].imag, f0]))
        g = self.guess(f0, "stuck")
        guesses += [g, self.guess(f0, "free")]
        if self.mode == 2:
            a, _ = hb_axes(g)
            if a > 0:
                h = g.copy()
                h[:4] *= 3.0 / (a * self.c)
                guesses.append(h)
        return guesses

    def guess(self, f_hz: float, which: str) -> np.ndarray:
        s = self.system
        z = s.stuck_response(f_hz) if which == "stuck" else s.free_response(f_hz)
        u = np.asarray(z) * (self.us / self.c)
        return np.array([u[0].real, u[1].real, u[0].imag, u[1].imag, f_hz])

    def points(self, xs: np.ndarray, residual, iterations, success, on_grid) -> List[HBPoint]:
        """HBPoints from solutions ``xs`` (P, 5), vectorized (one provider call)."""
        xs = np.atleast_2d(np.asarray(xs, dtype=float))
        P = xs.shape[0]
        u = np.column_stack([xs[:, 0] + 1j * xs[:, 2], xs[:, 1] + 1j * xs[:, 3]])
        z = u / (self.us / self.c)
        f_hz = xs[:, 4]
        el = decompose_ellipse(z)
        a = np.asarray(el.a, float).reshape(P)
        b = np.asarray(el.b, float).reshape(P)
        lam = np.asarray(el.aspect_ratio, float).reshape(P)
        if self.mode == 0:
            F = np.zeros((P, 2), complex)
            regimes = ["free"] * P
            abar = bbar = np.full(P, math.inf)
        elif self.mode == 1:
            F = self.k * z
            regimes = ["stuck"] * P
            abar = bbar = np.zeros(P)
        else:
            abar, bbar = a * self.us, b * self.us
            vals = np.ascontiguousarray(self.provider.values(abar, bbar).reshape(P, 4))
            Fb = np.empty((P, 2), complex)
            hb_force_batch(np.ascontiguousarray(xs[:, :4]), vals, Fb)
            F = Fb * self.spec.slip_limit
            codes = np.atleast_1d(self.provider.regime_codes(abar, bbar))
            regimes = [REGIMES[int(c)] for c in codes]
        H = self.system.receptance(f_hz)  # (P, N)
        q = H * (self.system.modal_force[None, :] - F @ self.system.mode_shape.T)
        energy = cycle_energy(z, F)
        X = z[:, 0]
        Y = z[:, 1]
        ax = np.abs(X)
        ay = np.abs(Y)
        px = np.degrees(np.angle(X))
        py = np.degrees(np.angle(Y))
        res = np.broadcast_to(np.asarray(residual, float), (P,))
        its = np.broadcast_to(np.asarray(iterations, int), (P,))
        ok = np.broadcast_to(np.asarray(success, bool), (P,))
        og = np.broadcast_to(np.asarray(on_grid, bool), (P,))
        return [HBPoint(freq_hz=float(f_hz[i]), X=complex(X[i]), Y=complex(Y[i]),
                        amp_x=float(ax[i]), amp_y=float(ay[i]), phase_x_deg=float(px[i]),
                        phase_y_deg=float(py[i]), a=float(a[i]), b=float(b[i]),
                        a_bar=float(abar[i]), b_bar=float(bbar[i]), aspect_ratio=float(lam[i]),
                        regime=regimes[i], residual=float(res[i]), iterations=int(its[i]),
                        success=bool(ok[i]), modal_amplitudes=q[i], contact_force=F[i],
                        energy_per_cycle=float(energy[i]), on_grid=bool(og[i]))
                for i in range(P)]

    def point(self, x: np.ndarray, residual: float, iterations: int, success: bool,
              on_grid: bool) -> HBPoint:
        return self.points(x[None, :], residual, iterations, success, on_grid)[0]


def hb_point(system: ModalSystem, contact: Any, freq_hz: float, *, provider=None,
             initial=None, tol: float = 1e-10) -> HBPoint:
    """Harmonic balance at a single frequency (Newton from linear guesses).

    ``initial`` (complex ``(X, Y)`` [m]) is tried first.  On a folded part of
    the response several solutions exist; use :func:`harmonic_balance` to
    follow them.
    """
    if not isinstance(system, ModalSystem):
        raise FrictionInputError(f"`system` must be a ModalSystem, got {type(system).__name__}")
    spec = resolve_contact(system, contact)
    f0 = check_scalar("freq_hz", freq_hz, minimum=0.0, strict=True)
    check_freq_range(system, f0, 1, "freq_hz")
    prob = HBProblem(system, spec, default_provider(provider) if not (spec.free or spec.stuck) else None)
    r = solve_start(prob, prob.guesses(f0, initial), tol)
    return prob.point(r.x, r.residual, r.iterations, r.success, True)


def harmonic_balance(system: ModalSystem, contact: Any, freqs_hz, *, provider=None,
                     tol: float = 1e-10, refine_peaks: bool = True,
                     initial=None) -> FRFResult:
    """Frequency response by single-term harmonic balance with continuation.

    Parameters
    ----------
    system : ModalSystem
    contact : Contact2D, ContactSpec, float or "stuck"
        The contact; a number is the normal load ``n`` [N] with the system's
        default ``k`` and ``mu``; ``0`` and ``"stuck"`` are the exact linear
        limits.  ``k`` must be isotropic.
    freqs_hz : array_like, shape (G,)
        Increasing frequencies [Hz] (the grid of the continuation).
    provider : DFProvider or {"table", "exact", "path", "auto"}, optional
        Describing functions (default: the table if available, else exact).
    tol : float
        Newton tolerance on the dimensionless residual (default 1e-10).
    refine_peaks : bool
        Locate the peaks of ``|X|`` between samples (default True).
    initial : array_like, complex, shape (2,), optional
        Guess ``(X, Y)`` [m] at the first frequency.

    Returns
    -------
    FRFResult
    """
    t0 = time.perf_counter()
    if not isinstance(system, ModalSystem):
        raise FrictionInputError(f"`system` must be a ModalSystem, got {type(system).__name__}")
    spec = resolve_contact(system, contact)
    f = check_freqs(freqs_hz)
    check_freq_range(system, float(f[-1]))
    tol = check_scalar("tol", tol, minimum=0.0, strict=True)
    prov = None if (spec.free or spec.stuck) else default_provider(provider)
    prob = HBProblem(system, spec, prov)
    if prob.linear_only:
        tol = min(tol, 1e-14)  # linear limits: one Newton step is exact, always take it
    tr = trace_frf(prob, f, tol, refine_peaks, initial)
    return FRFResult(spec.label, tr.points, tr.peaks, tr.folds_hz, tr.success, tr.message,
                     prov.name if prov else "linear", time.perf_counter() - t0)


# --------------------------------------------------------------------------
# sweeps and the optimal load
# --------------------------------------------------------------------------


def frequency_sweep(system: ModalSystem, normal_loads: Sequence = FIG8_LOADS, freqs_hz=None, *,
                    provider=None, tol: float = 1e-10, refine_peaks: bool = True,
                    progress: Optional[Callable[[int, int], None]] = None) -> List[FRFResult]:
    """:func:`harmonic_balance` for each normal load (Figure 8 by default).

    ``freqs_hz`` defaults to :func:`frequency_grid` (0.8-1.7 Hz by 0.0025 Hz).
    ``progress(i, n)`` is called after each curve.
    """
    if freqs_hz is None:
        freqs_hz = frequency_grid()
    prov = default_provider(provider)
    loads = list(normal_loads)
    if not loads:
        raise FrictionInputError("`normal_loads` must not be empty")
    out = []
    for i, n in enumerate(loads):
        out.append(harmonic_balance(system, n, freqs_hz, provider=prov, tol=tol,
                                    refine_peaks=refine_peaks))
        if progress is not None:
            progress(i + 1, len(loads))
    return out


@dataclass
class OptimumResult:
    """Result of :func:`optimal_normal_load`.

    Attributes
    ----------
    normal_load : float
        Load minimising the largest ``|X|`` over the band [N].
    peak_amp_x : float
        That largest ``|X|`` [m].
    peak_freq_hz : float
        Where it occurs [Hz].
    aspect_ratio : float
        ``b / a`` there.
    scan : list of (float, float)
        ``(n, max |X|)`` of the coarse scan and of every evaluation.
    evaluations : int
    success : bool
    message : str
    """

    normal_load: float
    peak_amp_x: float
    peak_freq_hz: float
    aspect_ratio: float
    scan: list
    evaluations: int
    success: bool
    message: str

    def to_dict(self) -> dict:
        return {"normal_load": self.normal_load, "peak_amp_x": self.peak_amp_x,
                "peak_freq_hz": self.peak_freq_hz, "aspect_ratio": self.aspect_ratio,
                "evaluations": self.evaluations, "success": self.success,
                "message": self.message,
                "scan": [{"normal_load": n, "peak_amp_x": a} for n, a in self.scan]}


def _max_amp(res: FRFResult):
    """Largest ``|X|`` over the band: refined peaks or samples (band edges included)."""
    best = (-1.0, math.nan, math.nan)
    for p in res.points:
        if p.amp_x > best[0]:
            best = (p.amp_x, p.freq_hz, p.aspect_ratio)
    for pk in res.peaks:
        if pk.amp_x >= best[0]:
            best = (pk.amp_x, pk.freq_hz, pk.aspect_ratio)
    return best


def optimal_normal_load(system: Optional[ModalSystem] = None, *, fmin: float = 0.8,
                        fmax: float = 1.7, step: float = 0.0025, bounds=(0.2, 30.0),
                        n_scan: int = 13, xtol: float = 1e-3, provider=None,
                        progress: Optional[Callable[[int, int], None]] = None) -> OptimumResult:
    """Normal load minimising the peak ``|X|`` over a band (paper: about n = 2).

    A coarse scan of ``n_scan`` log-spaced loads in ``bounds`` brackets the
    minimum of ``n -> max_band |X|`` (each value a full harmonic-balance sweep
    with refined peaks); Brent's bounded method then refines it to ``xtol``
    [N].

    Parameters
    ----------
    system : ModalSystem, optional
        Default :meth:`ModalSystem.yang_menq`.
    fmin, fmax, step : float
        The band and its grid [Hz] (Figure 8 by default).
    bounds : (float, float)
        Search interval for ``n`` [N], ``0 < lo < hi``.
    n_scan : int
        Loads of the coarse scan, 3 to :data:`MAX_SCAN_LOADS` (1000).
    """
    system = ModalSystem.yang_menq() if system is None else system
    lo, hi = (check_scalar("bounds[0]", bounds[0], minimum=0.0, strict=True),
              check_scalar("bounds[1]", bounds[1], minimum=0.0, strict=True))
    if not hi > lo:
        raise FrictionInputError(f"`bounds` must satisfy lo < hi, got {tuple(bounds)!r}")
    if (isinstance(n_scan, bool) or not isinstance(n_scan, (int, np.integer))
            or not 3 <= n_scan <= MAX_SCAN_LOADS):
        raise FrictionInputError(f"`n_scan` must be an integer in [3, {MAX_SCAN_LOADS}] (each load is a "
                                 f"harmonic-balance sweep of the band), got {n_scan!r}")
    grid = frequency_grid(fmin, fmax, step)
    prov = default_provider(provider)
    scan = []
    memo = {}
    total = n_scan + 25

    def peak(n):
        n = float(n)
        if n not in memo:
            r = harmonic_balance(system, n, grid, provider=prov)
            memo[n] = (_max_amp(r), r.success)
            scan.append((n, memo[n][0][0]))
            if progress is not None:
                progress(min(len(scan), total - 1), total)
        return memo[n][0][0]

    ns = np.geomspace(lo, hi, n_scan)
    vals = np.array([peak(n) for n in ns])
    i = int(np.argmin(vals))
    a = ns[max(i - 1, 0)]
    b = ns[min(i + 1, n_scan - 1)]
    res = minimize_scalar(peak, bounds=(a, b), method="bounded",
                          options={"xatol": xtol, "maxiter": 40})
    nbest = min(memo, key=lambda k: memo[k][0][0])
    (amp, fpk, lam), ok = memo[nbest]
    edge = nbest <= lo * (1 + 1e-9) or nbest >= hi * (1 - 1e-9)
    success = bool(ok and res.success and not edge)
    msg = "converged" if success else ("minimum at the bound" if edge else "a sweep or Brent failed")
    if progress is not None:
        progress(total, total)
    return OptimumResult(float(nbest), float(amp), float(fpk), float(lam),
                         sorted(scan), len(memo), success, msg)
