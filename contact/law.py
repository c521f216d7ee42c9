"""The two-dimensional stick-slip contact element (Yang & Menq 1998, Section 2).

A massless elastic element of stiffness ``k`` (2x2, symmetric positive
definite) in series with a Coulomb point of friction coefficient ``mu`` under
the normal load ``n``.  With ``u`` the relative displacement and ``w`` the slip
position of the contact point (both in the contact plane, [m]),

.. math::

    \\mathbf f = \\mathbf k (\\mathbf u - \\mathbf w), \\qquad
    |\\mathbf f| \\le \\mu n, \\qquad
    \\dot{\\mathbf w} = \\lambda\\, \\mathbf f / |\\mathbf f|,\\ \\lambda \\ge 0,

``f`` being the force that the element exerts on the ground (eq. 1 of the
paper in dimensional form; the force on the moving body is ``-f``).  Stick is
``|f| < mu n`` with ``w`` fixed (eq. 2); slip is ``|f| = mu n`` with ``w``
moving along ``f`` (eq. 3), which for an isotropic ``k`` gives eq. (9).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from . import _law_kernels, _law_safe_kernels
from .validation import (SCALE_MAX, SCALE_MIN, FrictionInputError, as_float_array, check_path, check_scalar,
                          check_slip_limit, check_stiffness, check_vec2, raise_nonfinite)

__all__ = ["Contact2D", "ContactState", "PathResult", "simulate_batch"]
# check_slip_limit, SCALE_MIN, SCALE_MAX: contact.validation (shared with Contact3D)

_EMPTY = np.empty(0)
_EMPTY8 = np.empty(0, dtype=np.uint8)

def result_types(dim: int, module: str = __name__) -> tuple[type, type]:
    """The state and path-result NamedTuples of the contact with ``dim`` displacement directions.

    One definition of the results of both contacts: ``dim = 2`` gives :class:`ContactState` and
    :class:`PathResult` (:class:`Contact2D`), ``dim = 3`` gives
    :class:`~contact.law3d.ContactState3D` and :class:`~contact.law3d.PathResult3D`
    (:class:`~contact.law3d.Contact3D`: ``u`` has the normal displacement, ``f`` the normal load,
    and the path result adds the phases with separation).  ``module`` is where the types are
    public (their ``__module__``, for pickling).

    Parameters
    ----------
    dim : int
        2 or 3.
    module : str, optional
        The module that defines the public names.

    Returns
    -------
    state_type, path_result_type : type
        NamedTuple classes (``ContactState``, ``PathResult``, with the suffix ``3D`` for 3D).
    """
    three = dim == 3
    suffix = "3D" if three else ""
    owner = f":meth:`Contact{dim}D.simulate_path`"
    # (name, annotation, numpydoc type, description); fields of one dimension only are skipped
    state = [
        ("u", np.ndarray, f"ndarray, shape ({dim},)",
         "Last committed relative displacement " + ("``(u_x, u_y, u_z)`` " if three else "") + "[m]."),
        ("f", np.ndarray, "ndarray, shape (2,)",
         ("Tangential force" if three else "Force") + " on the ground at that displacement [N]"
         + (" (zero while open)." if three else ".")),
        ("energy", float, "float", "Energy dissipated " + ("by friction " if three else "") + "so far [J]."),
    ]
    state_type = _named_tuple(f"ContactState{suffix}", module,
                              f"State of a {'3D ' if three else ''}contact between two calls.", state)
    path = [
        ("f", np.ndarray, f"ndarray, shape (N, {dim})",
         "Force on the ground " + ("``(f_x, f_y, n)`` " if three else "") + "after each sample [N]."),
        ("w", np.ndarray, "ndarray, shape (N, 2)",
         "Slip position of the contact point [m]" + (" (``w = u_t`` while open)." if three else ".")),
    ]
    if three:
        path += [
            ("phase", np.ndarray, "ndarray of str, shape (N,)",
             '``"stick"``, ``"slip"`` or ``"open"`` for the segment that ends at each sample: ``"open"`` if\n'
             '``n = 0`` at the sample, ``"slip"`` if the contact slips at the end of the segment, else\n'
             '``"stick"``.'),
            ("phase_code", np.ndarray, "ndarray of uint8, shape (N,)",
             "The same as codes 0, 1, 2 (indices into :data:`PHASES`)."),
        ]
    path.append(("slipping", np.ndarray, "ndarray of bool, shape (N,)",
                 '``phase == "slip"``.' if three else "True where the segment that ends at the sample slipped."))
    if three:
        path.append(("in_contact", np.ndarray, "ndarray of bool, shape (N,)", '``phase != "open"`` (``n > 0``).'))
    path += [
        ("slip", np.ndarray, "ndarray, shape (N,)",
         "Length " + ("travelled by the slip point" if three else "slipped") + " on each segment [m]"
         + (", including\nwhile open (where ``w`` follows ``u_t``)." if three else ".")),
        ("energy", np.ndarray, "ndarray, shape (N,)",
         "Cumulative energy dissipated " + ("by friction " if three else "") + "[J]."),
        ("state", state_type, state_type.__name__, "State after the last sample (pass it to the next call to go on)."),
    ]
    return state_type, _named_tuple(f"PathResult{suffix}", module, f"Result of {owner} (N samples).", path)


def _named_tuple(name: str, module: str, summary: str, fields) -> type:
    """A NamedTuple class with a numpydoc "Attributes" section from ``fields`` (see result_types)."""
    cls = NamedTuple(name, [(n, t) for n, t, _, _ in fields])
    doc = "".join(f"{n} : {kind}\n" + "".join(f"    {line}\n" for line in text.split("\n"))
                  for n, _, kind, text in fields)
    cls.__doc__ = f"{summary}\n\nAttributes\n----------\n{doc}"
    cls.__module__ = module
    return cls


ContactState, PathResult = result_types(2)


class Contact2D:
    """Elastic element in series with a 2D Coulomb friction point.

    Parameters
    ----------
    k : float or array_like, shape (2, 2)
        Contact stiffness [N/m]; a scalar means isotropic ``k * I``.  Must be
        symmetric positive definite.
    mu : float
        Friction coefficient [1], ``>= 0``.
    normal_load : float
        Constant normal load ``n`` [N], ``>= 0``.  ``mu * normal_load == 0``
        is valid: the element then transmits no force.
    substeps : int, optional
        Anisotropic ``k`` only: each path segment is split into this many
        return-mapping steps (default 1).  See Notes.

    Notes
    -----
    The path between two samples is a straight line.  For an isotropic
    ``k`` the update is exact on each segment: stick is linear, the
    stick-to-slip crossing solves ``|f0 + k s e| = mu n`` in closed form, and
    during slip the angle ``psi`` between ``f`` and the segment direction
    ``e`` obeys

    .. math::

        \\frac{d\\psi}{d\\sigma} = -\\sin\\psi,\\quad
        \\sigma = \\frac{k s}{\\mu n}
        \\;\\Rightarrow\\;
        \\tan\\frac{\\psi}{2} = \\tan\\frac{\\psi_0}{2} e^{-\\sigma},

    (eq. 9 of the paper on a straight segment).  Splitting a segment into
    any number of pieces therefore gives the same force to round-off.

    For an anisotropic ``k`` the paper's dimensionless form (eqs. 1-14,
    ``u_bar = k u / mu n`` with a scalar ``k``) no longer applies: the slip
    velocity ``w_dot`` is parallel to ``f`` but ``f_dot = k (u_dot - w_dot)`` is
    not.  Stick stays exact; a segment whose trial force
    ``f + k du`` leaves the disk is closed by the implicit (backward-Euler)
    return mapping ``f + gamma k f = f_trial``, ``|f| = mu n``, a scalar
    equation for the slip multiplier ``gamma`` solved by Newton's method.
    This is first order in the slip increment: on a curved path the force
    error is about ``C * |k du|`` with, measured in ``tests/contact/test_law.py``,
    ``C = 0.13-0.15`` for ``k = [[20, 5], [5, 10]]`` on an ellipse at
    100-800 samples per cycle (0.004-0.22 on other ellipses) and
    ``C = 1/(2 a)`` for a circle of dimensionless radius ``a`` (isotropic k
    through this kernel), so use ``substeps`` or a finer path
    where that matters.  With ``k`` isotropic the exact kernel is used.
    """

    def __init__(self, k, mu: float, normal_load: float, *, substeps: int = 1) -> None:
        self.k = check_stiffness(k)
        self.mu = check_scalar("mu", mu)
        self.normal_load = check_scalar("normal_load", normal_load)
        check_slip_limit(self.k, self.mu * self.normal_load, mu=self.mu, load=self.normal_load)
        if isinstance(substeps, bool) or not isinstance(substeps, (int, np.integer)) or substeps < 1:
            raise FrictionInputError(f"`substeps` must be an integer >= 1, got {substeps!r}")
        self.substeps = int(substeps)
        self.isotropic = bool(self.k[0, 1] == 0.0 and self.k[0, 0] == self.k[1, 1])
        self._kinv = np.linalg.inv(self.k)

    # ------------------------------------------------------------------ info
    @property
    def slip_limit(self) -> float:
        """Slip load ``mu * normal_load`` [N]."""
        return self.mu * self.normal_load

    def __repr__(self) -> str:
        kk = self.k[0, 0] if self.isotropic else self.k.tolist()
        return f"Contact2D(k={kk!r}, mu={self.mu!r}, normal_load={self.normal_load!r})"

    # ----------------------------------------------------------------- state
    def initial_state(self, u0=(0.0, 0.0), f0=None) -> ContactState:
        """State at displacement ``u0`` [m] with force ``f0`` [N] (default 0).

        Raises if ``|f0| > mu * normal_load`` (beyond round-off).
        """
        u0 = _vec2("u0", u0)
        f0 = np.zeros(2) if f0 is None else _vec2("f0", f0)
        F = self.slip_limit
        if np.hypot(*f0) > F * (1.0 + 1e-12) + 1e-300:
            raise FrictionInputError(
                f"`f0` must satisfy |f0| <= mu*normal_load = {float(F)!r}, got |f0| = {float(np.hypot(*f0))!r}")
        return ContactState(u0, f0, 0.0)

    def slip_position(self, u, f) -> np.ndarray:
        """Slip position ``w = u - k^{-1} f`` [m] for displacements and forces."""
        return np.asarray(u, float) - np.asarray(f, float) @ self._kinv.T

    # ------------------------------------------------------------ simulation
    def _run(self, u, state_arr, F, f_out, slip_out, e_out, s_out):
        if self.isotropic:
            _law_kernels.path_iso(u, self.k[0, 0], F, state_arr, f_out, slip_out, e_out, s_out)
        else:
            st0 = state_arr.copy()
            _law_kernels.path_aniso(u, self.k, F, self.substeps, state_arr, f_out, slip_out, e_out, s_out)
            if not np.all(np.isfinite(state_arr)):  # a trial force overflowed, or non-finite input
                state_arr[:] = st0
                _law_safe_kernels.path_aniso_safe(u, self.k, F, self.substeps, state_arr, f_out, slip_out,
                                                  e_out, s_out)

    def simulate(self, u, f0=None, *, out: np.ndarray | None = None) -> np.ndarray:
        """Force path for a displacement path.

        Parameters
        ----------
        u : array_like, shape (N, 2) or (M, N, 2)
            Relative displacement samples [m]; straight lines in between.
            A 3D array is M independent paths of the same contact.
        f0 : array_like, shape (2,) or (M, 2), optional
            Force at ``u[0]`` [N] (default zero), ``|f0| <= mu n``.
        out : ndarray, shape (N, 2), float64, C-contiguous, optional
            Where to write the force (2D ``u`` only); reusing it avoids the
            page faults of a fresh allocation on long paths.

        Returns
        -------
        f : ndarray, same shape as ``u``
            Force on the ground [N]; ``f[0] == f0``.

        Notes
        -----
        The force-only loop accumulates the dissipated energy as a product
        (see ``_law_kernels._seg_iso``) and takes a shortcut for continuing slip;
        it equals :meth:`simulate_path` to round-off.
        """
        # 2D isotropic: finiteness is checked from the kernel's final state
        # below; 3D input is validated by simulate_batch
        u = check_path("u", u, finite=False)
        if u.ndim == 2 and not self.isotropic and not np.all(np.isfinite(u)):
            raise_nonfinite("u", u)
        if out is not None:
            if (not isinstance(out, np.ndarray) or out.dtype != np.float64 or out.shape != u.shape
                    or not out.flags.c_contiguous or u.ndim != 2):
                raise FrictionInputError(
                    f"`out` must be a C-contiguous float64 array of shape {u.shape} (2D u only), "
                    f"got {getattr(out, 'dtype', type(out).__name__)} {getattr(out, 'shape', '')}")
        if u.ndim == 3:
            m = u.shape[0]
            return simulate_batch(self.k, np.full(m, self.mu), np.full(m, self.normal_load),
                                  u, f0, substeps=self.substeps)
        st = self.initial_state(u[0], f0)
        sa = np.array([st.u[0], st.u[1], st.f[0], st.f[1], 0.0])
        f = np.empty_like(u) if out is None else out
        if self.isotropic:
            _law_kernels.path_iso_force(u, self.k[0, 0], np.array([self.slip_limit]), sa, f)
            # a non-finite sample leaves a NaN force at the end (see path_iso);
            # with mu n = 0 the force is identically zero, so check u itself
            if self.slip_limit <= 0.0 and not np.all(np.isfinite(u)):
                raise_nonfinite("u", u)
        else:
            self._run(u, sa, np.array([self.slip_limit]), f, _EMPTY, _EMPTY, _EMPTY8)
        _check_final(u, sa)
        return f

    def simulate_path(self, u, state: ContactState | None = None, *, f0=None,
                      normal_load=None) -> PathResult:
        """Run the contact along a path, with full details and state carry.

        Parameters
        ----------
        u : array_like, shape (N, 2)
            Displacement samples [m].
        state : ContactState, optional
            Where to start.  Given, the path runs from ``state.u`` through
            ``u[0], u[1], ...`` (so consecutive calls chain exactly).  Absent,
            it starts at ``u[0]`` with force ``f0``.
        f0 : array_like, shape (2,), optional
            Initial force [N] when ``state`` is absent (default zero).
        normal_load : array_like, shape (N,), optional
            Time-varying normal load [N] on the segment that ends at each
            sample (slip limit ``mu * n_i``); default the constant load.

        Returns
        -------
        PathResult
        """
        u = check_path("u", u, allow_batch=False, finite=False)
        lo, hi = u.min(), u.max()  # one pass each, no temporary; NaN propagates
        if not (lo >= -1e307 and hi <= 1e307):
            if not np.all(np.isfinite(u)):
                raise_nonfinite("u", u)
        huge = not (lo >= -1e307 and hi <= 1e307)  # |w| <= |u| + mu n / k_min < 1.8e308 otherwise
        n = u.shape[0]
        state = start_state(self, u[0], state, f0, ContactState)
        su = check_vec2("state.u", state.u)
        sf = check_vec2("state.f", state.f)
        se = check_scalar("state.energy", state.energy)
        if normal_load is None:
            F = np.array([self.slip_limit])
        else:
            nl = np.ascontiguousarray(as_float_array("normal_load", normal_load))
            if nl.shape != (n,):
                raise FrictionInputError(f"`normal_load` must have shape ({n},), got shape {nl.shape}")
            if not np.all(np.isfinite(nl)) or np.any(nl < 0):
                bad = nl[~(np.isfinite(nl) & (nl >= 0))][0]
                raise FrictionInputError(f"`normal_load` must be finite and >= 0, got {float(bad)!r}")
            with np.errstate(over="ignore", under="ignore"):
                F = self.mu * nl
            check_slip_limit(self.k, F, "`mu` * `normal_load[i]`", mu=self.mu, load=nl)
        st = np.array([su[0], su[1], sf[0], sf[1], se], dtype=float)
        f = np.empty((n, 2))
        slip = np.empty(n)
        energy = np.empty(n)
        sliding = np.empty(n, dtype=np.uint8)
        self._run(u, st, F, f, slip, energy, sliding)
        _check_final(u, st, state=True, energy=True)
        w = self.slip_position(u, f)
        if huge and not np.all(np.isfinite(w)):
            raise FrictionInputError(f"`u` must leave the slip position u - k^-1 f finite: |u| up to "
                                     f"{float(np.abs(u).max())!r} is too close to the float limit")
        new_state = ContactState(st[0:2].copy(), st[2:4].copy(), float(st[4]))
        return PathResult(f, w, sliding.astype(bool), slip, energy, new_state)


def start_state(contact, u0, state, f0, state_type: type):
    """Where ``contact.simulate_path`` starts: ``state``, or without it ``contact.initial_state(u0, f0)``.

    The rule of both contacts (:class:`Contact2D`, :class:`~contact.law3d.Contact3D`): ``state``
    and ``f0`` exclude each other.

    Parameters
    ----------
    contact : Contact2D or Contact3D
        The contact (its ``initial_state`` validates ``u0`` and ``f0``).
    u0 : ndarray
        First displacement sample [m].
    state : ContactState or ContactState3D or None
        The state given to ``simulate_path``; must be a ``state_type``.
    f0 : array_like or None
        The initial tangential force given to ``simulate_path`` [N].
    state_type : type
        The contact's state NamedTuple (:func:`result_types`).

    Returns
    -------
    state_type
        The start state (its fields are validated by the caller).
    """
    if state is None:
        return contact.initial_state(u0, f0)
    if f0 is not None:
        raise FrictionInputError("`f0` must not be given together with `state`")
    if not isinstance(state, state_type):
        raise FrictionInputError(f"`state` must be a {state_type.__name__}, got {type(state).__name__}")
    return state


_vec2 = check_vec2


def _check_final(u: np.ndarray, st: np.ndarray, *, state: bool = False, energy: bool = False) -> None:
    """Raise if the kernel's final state (5,) or (M, 5) is not finite (its energy: if ``energy``).

    A non-finite sample of ``u`` propagates a NaN force to the end of its
    path (see ``_law_kernels.path_iso``), and so does an increment of ``u``
    that overflows (``|u[i] - u[i-1]| > 1.8e308``); an infinite energy is an
    overflow of ``mu n |du|`` (or, with a ``state`` whose force exceeds the
    slip limit by more than 1e150, of its radial return).  Increments up to
    the float limit are otherwise integrated exactly (scale-invariant
    kernels), so this costs nothing per sample.
    """
    if np.all(np.isfinite(st if energy else st[..., 2:4])):
        return
    if not np.all(np.isfinite(u)):
        raise_nonfinite("u", u)
    force_ok = np.all(np.isfinite(st[..., 2:4]))
    if force_ok:
        raise FrictionInputError(
            "the dissipated energy overflows (> 1.8e308 J): `mu` * `normal_load` times the path length of `u` "
            + ("(or the radial return of `state.f` onto a much smaller slip limit) " if state else "")
            + "is too large")
    raise FrictionInputError(
        "`u` must have increments |u[i] - u[i-1]| below the float limit 1.8e308 "
        + ("(and `state.f` within 1e150 of the slip limit) " if state else "")
        + f"(max |u| = {float(np.abs(u).max())!r})")


def simulate_batch(k, mu, normal_load, u, f0=None, *, substeps: int = 1) -> np.ndarray:
    """Force paths for M contacts and/or M paths at once (parallel over M).

    Parameters
    ----------
    k : float or array_like, shape (2, 2), (M,) or (M, 2, 2)
        Stiffness of each contact [N/m] (scalar entries mean isotropic).
    mu : float or array_like, shape (M,)
        Friction coefficients [1].
    normal_load : float or array_like, shape (M,)
        Normal loads [N].
    u : array_like, shape (M, N, 2)
        Displacement paths [m].
    f0 : array_like, shape (2,) or (M, 2), optional
        Initial forces [N] (default zero).
    substeps : int, optional
        Return-mapping substeps for anisotropic contacts.

    Returns
    -------
    f : ndarray, shape (M, N, 2)
        Force on the ground [N].
    """
    u = check_path("u", u)
    if u.ndim != 3:
        raise FrictionInputError(f"`u` must have shape (M, N, 2), got shape {u.shape}")
    m, n, _ = u.shape
    karr = as_float_array("k", k)
    if karr.ndim == 0 or karr.shape == (2, 2):
        kk = np.broadcast_to(check_stiffness(karr), (m, 2, 2)).copy()
    elif karr.shape == (m,):
        kk = np.stack([check_stiffness(x, f"k[{i}]") for i, x in enumerate(karr)])
    elif karr.shape == (m, 2, 2):
        kk = np.stack([check_stiffness(x, f"k[{i}]") for i, x in enumerate(karr)])
    else:
        raise FrictionInputError(f"`k` must be a scalar or have shape (2, 2), ({m},) or ({m}, 2, 2), got shape {karr.shape}")
    mus = _per_contact("mu", mu, m)
    nls = _per_contact("normal_load", normal_load, m)
    with np.errstate(over="ignore", under="ignore"):
        F = (mus * nls).reshape(m, 1).copy()
    if f0 is None:
        f0a = np.zeros((m, 2))
    else:
        f0a = as_float_array("f0", f0)
        if f0a.shape == (2,):
            f0a = np.broadcast_to(f0a, (m, 2))
        if f0a.shape != (m, 2) or not np.all(np.isfinite(f0a)):
            raise FrictionInputError(f"`f0` must be finite with shape (2,) or ({m}, 2), got {f0a.tolist()!r}")
        over = np.hypot(f0a[:, 0], f0a[:, 1]) > F[:, 0] * (1 + 1e-12) + 1e-300
        if np.any(over):
            i = int(np.argmax(over))
            raise FrictionInputError(
                f"`f0` must satisfy |f0| <= mu*normal_load, got |f0[{i}]| = {float(np.hypot(*f0a[i]))!r} > {float(F[i, 0])!r}")
    if isinstance(substeps, bool) or not isinstance(substeps, (int, np.integer)) or substeps < 1:
        raise FrictionInputError(f"`substeps` must be an integer >= 1, got {substeps!r}")
    for i in range(m):
        check_slip_limit(kk[i], F[i], f"`mu[{i}]` * `normal_load[{i}]`" if m > 1 else "`mu` * `normal_load`",
                         mu=mus[i], load=nls[i])
    states = np.empty((m, 5))
    states[:, 0:2] = u[:, 0, :]
    states[:, 2:4] = f0a
    states[:, 4] = 0.0
    f = np.empty_like(u)
    st0 = states.copy()
    _law_kernels.path_batch(u, kk, F, int(substeps), states, f)
    for j in np.flatnonzero(~np.all(np.isfinite(states[:, 2:4]), axis=1)):  # see Contact2D._run
        if not (kk[j, 0, 1] == 0.0 and kk[j, 0, 0] == kk[j, 1, 1]):
            states[j] = st0[j]
            _law_safe_kernels.path_aniso_safe(u[j], kk[j], F[j], int(substeps), states[j], f[j],
                                              _EMPTY, _EMPTY, _EMPTY8)
    _check_final(u, states)
    return f


def _per_contact(name: str, v, m: int) -> np.ndarray:
    arr = as_float_array(name, v)
    if arr.ndim == 0:
        arr = np.full(m, float(arr))
    if arr.shape != (m,):
        raise FrictionInputError(f"`{name}` must be a scalar or have shape ({m},), got shape {arr.shape}")
    bad = ~np.isfinite(arr) | (arr < 0)
    if np.any(bad):
        raise FrictionInputError(f"`{name}` must be finite and >= 0, got {float(arr[bad][0])!r}")
    return arr
