"""The 3D contact: 2D stick-slip friction with a normal stiffness and separation.

Yang & Menq (1998) hold the normal load constant (Section 2).  Here the
contact also has a normal direction: with ``u = (u_x, u_y, u_z)`` the
relative displacement [m] (``u_z > 0`` presses the surfaces together), the
normal load is

.. math::

    n = \\max(0,\\ n_0 + k_n u_z),

and the tangential part is the element of eqs. (1)-(3) of the paper with the
slip limit ``mu n`` following the motion:

.. math::

    \\mathbf f = \\mathbf k (\\mathbf u_t - \\mathbf w), \\qquad
    |\\mathbf f| \\le \\mu n, \\qquad
    \\dot{\\mathbf w} = \\lambda\\, \\mathbf f / |\\mathbf f|,\\ \\lambda \\ge 0.

A falling normal load forces slip even without tangential motion.  The
contact is open while ``n = 0``: then ``f = 0`` and the slip point follows
the motion (``w = u_t``), so that at closing the force restarts from zero.
``(f_x, f_y, n)`` is the force of the contact on the ground (the sign
convention of :class:`contact.Contact2D`); the force on the moving body is
its negative.  The derivation of the exact isotropic update is in
``docs/contact3d.md`` and ``contact._law3d_kernels``.
"""

from __future__ import annotations

import numpy as np

from . import _law3d_kernels as _k3
from . import _law3d_path_kernels as _kp
from .law import result_types, start_state
from .validation import (SCALE_MAX, SCALE_MIN, FrictionInputError, check_scalar, check_slip_limit,
                          check_stiffness, raise_nonfinite)

__all__ = ["Contact3D", "ContactState3D", "PathResult3D", "PHASES"]

#: Names of the phase codes of :attr:`PathResult3D.phase_code`.
PHASES = ("stick", "slip", "open")
_EMPTY = np.empty(0)
_EMPTY8 = np.empty(0, dtype=np.uint8)


#: The state between calls and the result of :meth:`Contact3D.simulate_path`: the NamedTuples of
#: :class:`contact.Contact2D` in three directions (one definition, :func:`contact.law.result_types`).
ContactState3D, PathResult3D = result_types(3, __name__)


class Contact3D:
    """Elastic 2D friction contact with a normal stiffness and separation.

    Parameters
    ----------
    kt : float or array_like, shape (2, 2)
        Tangential stiffness [N/m]; a scalar means isotropic ``kt * I``.  Must
        be symmetric positive definite (as ``k`` of :class:`contact.Contact2D`).
    kn : float
        Normal stiffness [N/m], ``> 0``.
    mu : float
        Friction coefficient [1], ``>= 0``.
    n0 : float
        Normal preload [N] at ``u_z = 0``, ``>= 0``.
    substeps : int, optional
        Anisotropic ``kt`` only: each path segment is split into this many
        return-mapping steps (default 1).

    Notes
    -----
    Normal load ``n = max(0, n0 + kn u_z)``; slip limit ``R = mu n``.  The path
    between two samples is a straight line in ``(u_x, u_y, u_z)``, so ``R``
    is linear along it until the contact opens.

    For an isotropic ``kt`` each segment is integrated exactly: stick is
    linear, the stick-to-slip point is the smaller positive root of
    ``|f_a + kt du s|^2 = R(s)^2``, the contact opens and closes where
    ``n0 + kn u_z`` changes sign, and during slip the angle ``phi`` between
    ``f`` and ``du`` obeys ``dphi/ds = -(kt |du| / R(s)) sin(phi)`` (eq. 9 of
    the paper with a varying limit), so that

    .. math::

        \\tan\\frac{\\phi}{2} = \\tan\\frac{\\phi_*}{2}
        \\left(\\frac{R_*}{R(s)}\\right)^{k_t |du| / R_1},
        \\qquad R(s) = R_a + R_1 s,

    ``exp(-kt |du| s / R_a)`` for ``R_1 = 0`` (the closed form of
    :class:`contact.Contact2D`).  The slip rate ``lambda = (kt du.e - R_1)/kt``
    only grows during slip, so a segment that starts slipping slips to its
    end or until the contact opens.  At closing the force restarts from
    zero: it sticks if ``kt |du| <= R_1`` (the limit grows faster than the
    elastic force) and otherwise slips along ``du`` with ``|f| = R``.
    Splitting a segment into pieces gives the same force to round-off.

    The dissipated energy is the friction work ``int R lambda ds``, in closed
    form up to one integral ``G`` (a series, or Gauss-Legendre panels where
    ``phi > 53`` deg) evaluated to round-off (``docs/contact3d.md``); force,
    energy and slip agree with an ODE integration of the law to 1e-9 (the
    ODE's own accuracy) in ``tests/contact/test_law3d.py``.

    For an anisotropic ``kt`` a segment is closed by the backward-Euler
    return mapping of :class:`contact.Contact2D` with the limit at the
    segment end (from zero force at the closing point if the segment
    closes; an opening segment dissipates its elastic energy).  This is
    first order in the segment length: the force error is about
    ``C max|kt du|`` with, measured in ``tests/contact/test_law3d.py`` for
    ``kt = [[20, 5], [5, 10]]`` N/m on the ellipse ``(0.3 cos t, 0.15 sin t)`` m
    at 100-1600 samples per cycle, ``C = 0.13-0.15`` at constant load (as
    :class:`contact.Contact2D`), 0.15-0.18 with ``n`` varying in
    ``[n0/2, 3 n0/2]`` and 0.19-0.23 with the contact open 27 % of the cycle
    (observed orders 0.85-0.99, energy error ``~0.9 / N`` relative at N
    samples per cycle).  Use ``substeps`` (the error falls as
    ``1/substeps``) or a finer path where that matters.
    """

    def __init__(self, kt, kn: float, mu: float, n0: float, *, substeps: int = 1) -> None:
        self.kt = check_stiffness(kt, "kt")
        self.kn = check_scalar("kn", kn, minimum=0.0, strict=True)
        if not SCALE_MIN <= self.kn <= SCALE_MAX:
            raise FrictionInputError(f"`kn` must be in [{SCALE_MIN:g}, {SCALE_MAX:g}] N/m, got {self.kn!r}")
        self.mu = check_scalar("mu", mu)
        self.n0 = check_scalar("n0", n0)
        # the rules of Contact2D for the preload's slip limit (docs/limits.md, "Contact3D")
        check_slip_limit(self.kt, self.mu * self.n0, "`mu` * `n0`", mu=self.mu, load=self.n0, kname="kt")
        if isinstance(substeps, bool) or not isinstance(substeps, (int, np.integer)) or substeps < 1:
            raise FrictionInputError(f"`substeps` must be an integer >= 1, got {substeps!r}")
        self.substeps = int(substeps)
        self.isotropic = bool(self.kt[0, 1] == 0.0 and self.kt[0, 0] == self.kt[1, 1])
        self._ktinv = np.linalg.inv(self.kt)

    # ------------------------------------------------------------------ info
    def normal_load(self, u_z) -> np.ndarray | float:
        """Normal load ``max(0, n0 + kn u_z)`` [N] for normal displacements ``u_z`` [m]."""
        n = np.maximum(0.0, self.n0 + self.kn * np.asarray(u_z, dtype=float))
        return float(n) if n.ndim == 0 else n

    def slip_limit(self, u_z) -> np.ndarray | float:
        """Slip limit ``mu * normal_load(u_z)`` [N]."""
        return self.mu * self.normal_load(u_z)

    def __repr__(self) -> str:
        kk = float(self.kt[0, 0]) if self.isotropic else self.kt.tolist()
        return f"Contact3D(kt={kk!r}, kn={self.kn!r}, mu={self.mu!r}, n0={self.n0!r})"

    # ----------------------------------------------------------------- state
    def initial_state(self, u0=(0.0, 0.0, 0.0), f0=None) -> ContactState3D:
        """State at displacement ``u0`` [m] (shape (3,), or (2,) with ``u_z = 0``).

        ``f0`` (shape (2,)) is the tangential force [N] (default 0); raises if
        ``|f0| > mu n(u0)`` beyond round-off (so ``f0 = 0`` when open).
        """
        u0 = _vec("u0", u0, (2, 3))
        if u0.shape == (2,):
            u0 = np.append(u0, 0.0)
        f0 = np.zeros(2) if f0 is None else _vec("f0", f0, (2,))
        R = self.slip_limit(u0[2])
        fn = float(np.hypot(*f0))
        if fn > R * (1.0 + 1e-12) + 1e-300:
            raise FrictionInputError(
                f"`f0` must satisfy |f0| <= mu*n(u0) = {float(R)!r}, got |f0| = {fn!r}")
        return ContactState3D(u0, f0, 0.0)

    def slip_position(self, u, f) -> np.ndarray:
        """Slip position ``w = u_t - kt^{-1} f_t`` [m], shape (N, 2).

        ``u`` (N, 2) or (N, 3) [m], ``f`` (N, 2) or (N, 3) [N] (the first two
        columns are used).
        """
        u = np.asarray(u, float)
        f = np.asarray(f, float)
        ki = self._ktinv
        w = np.empty(np.broadcast_shapes(u[..., :2].shape, f[..., :2].shape))
        fx, fy = f[..., 0], f[..., 1]
        if self.isotropic:
            np.subtract(u[..., 0], ki[0, 0] * fx, out=w[..., 0])
            np.subtract(u[..., 1], ki[0, 0] * fy, out=w[..., 1])
        else:
            w[..., 0] = u[..., 0] - (ki[0, 0] * fx + ki[0, 1] * fy)
            w[..., 1] = u[..., 1] - (ki[1, 0] * fx + ki[1, 1] * fy)
        return w

    # ------------------------------------------------------------ simulation
    def _check_result(self, u: np.ndarray, acc: float, st: np.ndarray) -> None:
        """Raise for a non-finite ``u``, normal load or slip limit, or an overflowed force or energy.

        The kernels validate ``u`` this way (their sum ``acc`` and final state ``st`` are finite iff
        ``u``, the loads and the results are); this pass over ``u`` runs only on an error.
        """
        if np.isfinite(acc) and np.all(np.isfinite(st)):
            return
        if not np.all(np.isfinite(u)):
            raise_nonfinite("u", u)
        if u.shape[1] == 3:
            with np.errstate(over="ignore", invalid="ignore"):
                n = self.n0 + self.kn * u[:, 2]
                bad = ~np.isfinite(n) | ~np.isfinite(self.mu * n)
            if bad.any():
                i = int(np.argmax(bad))
                raise FrictionInputError(
                    f"`u` must give a normal load n0 + kn*u_z with a finite slip limit mu*n, got u_z = "
                    f"{float(u[i, 2])!r} at index {i} (n = {float(n[i])!r} N)")
        if not np.all(np.isfinite(st[3:5])):
            raise FrictionInputError(
                "`u` is too large for the stiffness: the force overflowed "
                f"(max |u| = {float(np.abs(u).max())!r})")
        raise FrictionInputError(
            "the dissipated energy overflows (> 1.8e308 J): the slip limit mu*n times the path "
            f"length of `u` is too large (max |u| = {float(np.abs(u).max())!r})")

    def _run(self, u, st, f, slip, energy, phase) -> None:
        if self.mu == 0.0:
            if not np.all(np.isfinite(u)):
                raise_nonfinite("u", u)
            _frictionless(u, self.n0, self.kn, st, f, slip, energy, phase)
            if not np.all(np.isfinite(f[:, 2])):
                i = int(np.argmax(~np.isfinite(f[:, 2])))
                raise FrictionInputError(f"`u` must give a finite normal load n0 + kn*u_z, got u_z = "
                                         f"{float(u[i, 2])!r} at index {i}")
            return
        if self.isotropic:
            acc = _kp.path3d_iso(u, self.kt[0, 0], self.mu, self.n0, self.kn, st, f, slip, energy, phase)
        else:
            acc = _kp.path3d_aniso(u, self.kt, self.mu, self.n0, self.kn, self.substeps, st, f, slip,
                                   energy, phase)
        self._check_result(u, acc, st)

    def simulate(self, u, f0=None, *, out: np.ndarray | None = None) -> np.ndarray:
        """Force path for a displacement path.

        Parameters
        ----------
        u : array_like, shape (N, 3) or (N, 2)
            Relative displacement samples ``(u_x, u_y, u_z)`` [m]; straight
            lines in between.  Shape (N, 2) means ``u_z = 0`` (constant normal
            load ``n0``).
        f0 : array_like, shape (2,), optional
            Tangential force at ``u[0]`` [N] (default zero), ``|f0| <= mu n``.
        out : ndarray, shape (N, 3), float64, C-contiguous, optional
            Where to write the force.

        Returns
        -------
        f : ndarray, shape (N, 3)
            Force on the ground ``(f_x, f_y, n)`` [N]; ``f[0, :2] == f0``.
        """
        u = _check_path3("u", u)
        n = u.shape[0]
        if out is not None:
            if (not isinstance(out, np.ndarray) or out.dtype != np.float64 or out.shape != (n, 3)
                    or not out.flags.c_contiguous):
                raise FrictionInputError(
                    f"`out` must be a C-contiguous float64 array of shape ({n}, 3), "
                    f"got {getattr(out, 'dtype', type(out).__name__)} {getattr(out, 'shape', '')}")
        st0 = self.initial_state(u[0], f0)
        st = np.array([*st0.u, *st0.f, 0.0])
        f = np.empty((n, 3)) if out is None else out
        if self.isotropic and self.mu > 0.0:
            acc = _kp.path3d_iso_force(u, self.kt[0, 0], self.mu, self.n0, self.kn, st, f)
            self._check_result(u, acc, st)
        else:
            self._run(u, st, f, _EMPTY, _EMPTY, _EMPTY8)
        return f

    def simulate_path(self, u, state: ContactState3D | None = None, *, f0=None) -> PathResult3D:
        """Run the contact along a path, with full details and state carry.

        Parameters
        ----------
        u : array_like, shape (N, 3) or (N, 2)
            Displacement samples [m] ((N, 2): ``u_z = 0``).
        state : ContactState3D, optional
            Where to start.  Given, the path runs from ``state.u`` through
            ``u[0], u[1], ...`` (so consecutive calls chain exactly).  Absent,
            it starts at ``u[0]`` with tangential force ``f0``.
        f0 : array_like, shape (2,), optional
            Initial tangential force [N] when ``state`` is absent (default 0).

        Returns
        -------
        PathResult3D
        """
        u = _check_path3("u", u)
        n = u.shape[0]
        state = start_state(self, u[0], state, f0, ContactState3D)
        st = np.array([*state.u, *state.f, state.energy], dtype=float)
        if st.shape != (6,) or not np.all(np.isfinite(st)):
            raise FrictionInputError(f"`state` must hold finite u (3,), f (2,), energy, got {state!r}")
        f = np.empty((n, 3))
        slip = np.empty(n)
        energy = np.empty(n)
        code = np.empty(n, dtype=np.uint8)
        self._run(u, st, f, slip, energy, code)
        w = self.slip_position(u, f)
        phase = np.array(PHASES)[code]
        new_state = ContactState3D(st[0:3].copy(), st[3:5].copy(), float(st[5]))
        return PathResult3D(f, w, phase, code, code == _k3.SLIP, code != _k3.OPEN, slip, energy, new_state)




def _frictionless(u, n0, kn, st, f, slip, energy, phase) -> None:
    """``mu = 0``: no tangential force; the slip point follows ``u_t`` (numpy)."""
    du = np.diff(np.vstack([st[None, 0:2], u[:, :2]]), axis=0)
    d = np.hypot(du[:, 0], du[:, 1])
    with np.errstate(over="ignore", invalid="ignore"):  # a non-finite load is refused by the caller
        N = n0 + kn * (u[:, 2] if u.shape[1] == 3 else np.zeros(len(u)))
    f[:, :2] = 0.0
    f[:, 2] = np.maximum(N, 0.0)
    if slip.shape[0]:
        slip[:] = d
    if energy.shape[0]:
        energy[:] = st[5]
    if phase.shape[0]:
        phase[:] = np.where(N > 0.0, np.where(d > 0.0, _k3.SLIP, _k3.STICK), _k3.OPEN)
    st[0:2] = u[-1, :2]
    st[2] = u[-1, 2] if u.shape[1] == 3 else 0.0
    st[3:5] = 0.0


def _vec(name: str, v, shapes) -> np.ndarray:
    try:
        arr = np.asarray(v, dtype=float)
    except (TypeError, ValueError):
        raise FrictionInputError(f"`{name}` must be an array of real numbers, got {v!r:.80}") from None
    if arr.shape not in [(m,) for m in shapes]:
        want = " or ".join(f"({m},)" for m in shapes)
        raise FrictionInputError(f"`{name}` must have shape {want}, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise FrictionInputError(f"`{name}` must be finite, got {arr.tolist()!r}")
    return arr.copy()


def _check_path3(name: str, u) -> np.ndarray:
    """A displacement path of shape (N, 2) or (N, 3), N >= 1, as a C-contiguous float array.

    Finiteness is checked by the kernels (they return the sum of ``u``).
    """
    if np.iscomplexobj(u):
        raise FrictionInputError(f"`{name}` must be real, got a complex array")
    try:
        arr = np.ascontiguousarray(u, dtype=float)
    except (TypeError, ValueError):
        raise FrictionInputError(
            f"`{name}` must be a rectangular array of real numbers, got {u!r:.80}") from None
    if arr.ndim != 2 or arr.shape[1] not in (2, 3):
        raise FrictionInputError(f"`{name}` must have shape (N, 3) or (N, 2), got shape {arr.shape}")
    if arr.shape[0] < 1:
        raise FrictionInputError(f"`{name}` must hold at least one sample, got shape {arr.shape}")
    if not np.all(np.isfinite(arr[0])):
        raise_nonfinite(name, arr)
    return arr
