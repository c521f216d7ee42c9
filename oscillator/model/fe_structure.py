"""A finite-element benchmark structure with a distributed friction interface (issue 20).

A steel cantilever strip standing on its edge (axis ``x``, width ``b`` along ``y``, height ``h``
along ``z``, ``b < h`` by default so that its first mode bends in ``x-y``), welded at ``x = 0``,
whose lower edge face over ``0 < x <= L_c`` (the *clamp*) is pressed onto a rigid ground by a
total preload ``P``: the interface of ``C`` 3D friction contact nodes
(:class:`~oscillator.model.contacts.ModalContact` with ``kn``, ``n0``).  A lateral force at the
tip bends it in the plane of the interface, so that the clamp sticks, slips partly (micro-slip from
the clamp's end inwards) or slides.  Built from first principles, in SI units:

* **Finite elements.** 3D Euler-Bernoulli frame elements (axial, torsion, bending in the
  ``x-y`` and ``x-z`` planes; 6 DOFs per node ``(u_x, u_y, u_z, theta_x, theta_y, theta_z)``),
  the textbook stiffness and consistent mass matrices (Przemieniecki, *Theory of matrix
  structural analysis*, 1968, ch. 5 and 11); Saint-Venant torsion constant of a rectangle.
  The clamp span has one element per contact section, the free span ``n_free_elements``.
* **Interface.** ``n_along = C / n_across`` sections at ``x_i = i L_c / n_along``
  (``i = 1..n_along``), ``n_across`` points each at ``y_j`` evenly spread over the width
  (edges included; the centre line if ``n_across = 1``) on the lower face ``z = -h / 2``,
  numbered from the clamp's edge ``x = L_c`` inwards (contact 0, whose ``t_1`` amplitude is the
  ``amp_x`` of the MHB results, is at the edge, where the slip starts).  A point follows its
  section rigidly, ``u_p = u + theta x r`` with ``r = (0, y_j, -h/2)``.  Local contact directions
  ``(t_1, t_2, n) = (y, x, -z)`` (right-handed; ``t_1`` lateral, ``n > 0`` presses into the
  ground).  Each node stands for an equal share ``A = L_c b / C`` of the interface:
  tangential stiffness ``k = k_t A``, normal stiffness ``k_n A`` (interface stiffnesses per unit
  area [N/m^3]), friction coefficient ``mu``; its preload ``n0`` is the total preload times the
  node's weight in the pressure distribution (``"uniform"``, or ``"bolt"``: a bolt at the centre
  of the clamp, pressure ``1 - 0.75 (r / r_max)^2`` of the distance ``r`` to it).
* **Reduction.** The ``n_modes`` lowest modes of the beam *without* contact springs
  (shift-invert Lanczos, :func:`lowest_modes`), each scaled so that the largest displacement of a
  section's corners is 1 (dimensionless mode shapes, modal masses ``phi^T M phi`` [kg], modal
  coordinates [m]); a damping ratio per mode; the contact
  mode shapes ``Phi_c = T_c phi`` (N, 3) in each contact's local directions; the modal force of a
  harmonic force ``F`` [N] (global components) at the tip node.

The two linear limits of the reduced model, all contacts stuck (springs ``k, k, k_n``) and all
slipping without friction (normal springs ``k_n`` only), and the free beam are checked against the
full FE model with the same springs (:meth:`FrictionBeam.natural_frequencies`, tests in
``tests/oscillator/model/test_fe_structure.py``; numbers in ``docs/examples/friction_beam.md``).

:func:`friction_beam` returns the :class:`~oscillator.model.system.ModalSystem` (with its
``contacts``) for :func:`oscillator.multi_harmonic_balance` and
:func:`oscillator.time_integrate_contacts`; :func:`friction_beam_model` returns the
:class:`FrictionBeam` (FE matrices, reduction, response shape) it comes from.
"""

from __future__ import annotations

import math
from dataclasses import field
from typing import Any, Sequence, Tuple

import numpy as np
import scipy.linalg
import scipy.sparse
import scipy.sparse.linalg

from contact.validation import FrictionInputError, as_float_array, check_int, check_scalar

from .contacts import ModalContact
from .records import record
from .system import ModalSystem

__all__ = ["FrictionBeam", "friction_beam", "friction_beam_model", "frame_element", "lowest_modes",
           "torsion_constant", "PRESSURES", "LIMITS", "CANTILEVER_BETA_L", "MAX_FE_DOFS"]

#: Pressure distributions of the preload over the interface.
PRESSURES = ("uniform", "bolt")
#: The linear limits of :meth:`FrictionBeam.natural_frequencies`.
LIMITS = ("free", "slipping", "stuck")
#: ``beta_n L`` of a cantilever's bending modes, roots of ``1 + cos(x) cosh(x) = 0`` (closed form).
CANTILEVER_BETA_L = (1.8751040687, 4.6940911330, 7.8547574382, 10.9955407349, 14.1371683910)

_DOF = 6    # per node: u_x, u_y, u_z, theta_x, theta_y, theta_z
#: Largest FE model (DOFs) :func:`friction_beam_model` builds (dense matrices, 128 MB each at the limit).
MAX_FE_DOFS = 4000


# ------------------------------------------------------------------ elements
def _bending(EI: float, rhoA: float, le: float) -> Tuple[np.ndarray, np.ndarray]:
    """Euler-Bernoulli bending element (``w1, w1', w2, w2'``): stiffness, consistent mass."""
    L = le
    k = EI / L ** 3 * np.array([[12, 6 * L, -12, 6 * L], [6 * L, 4 * L * L, -6 * L, 2 * L * L],
                                [-12, -6 * L, 12, -6 * L], [6 * L, 2 * L * L, -6 * L, 4 * L * L]])
    m = rhoA * L / 420.0 * np.array([[156, 22 * L, 54, -13 * L], [22 * L, 4 * L * L, 13 * L, -3 * L * L],
                                     [54, 13 * L, 156, -22 * L], [-13 * L, -3 * L * L, -22 * L, 4 * L * L]])
    return k, m


def _rod(stiff: float, inertia: float, le: float) -> Tuple[np.ndarray, np.ndarray]:
    """Two-node rod (axial or torsion): stiffness ``stiff / le``, consistent mass ``inertia le``."""
    return stiff / le * np.array([[1.0, -1.0], [-1.0, 1.0]]), inertia * le / 6.0 * np.array([[2.0, 1.0],
                                                                                             [1.0, 2.0]])


def frame_element(E: float, G: float, rho: float, A: float, Iy: float, Iz: float, J: float,
                  le: float) -> Tuple[np.ndarray, np.ndarray]:
    """Stiffness and consistent mass (12, 12) of a 3D Euler-Bernoulli frame element along ``x``.

    DOFs ``(u_x, u_y, u_z, theta_x, theta_y, theta_z)`` at node 1 then node 2 [m], [rad].
    Bending in ``x-y`` uses ``(u_y, theta_z)`` with ``theta_z = du_y/dx`` and ``I_z``; bending in
    ``x-z`` uses ``(u_z, theta_y)`` with ``theta_y = -du_z/dx`` and ``I_y``; torsion ``GJ`` with the
    polar inertia ``rho (I_y + I_z)``.
    """
    K = np.zeros((12, 12))
    M = np.zeros((12, 12))

    def put(idx, k, m, sign=None):
        if sign is not None:
            k = sign[:, None] * k * sign[None, :]
            m = sign[:, None] * m * sign[None, :]
        ix = np.ix_(idx, idx)
        K[ix] += k
        M[ix] += m

    put([0, 6], *_rod(E * A, rho * A, le))
    put([3, 9], *_rod(G * J, rho * (Iy + Iz), le))
    put([1, 5, 7, 11], *_bending(E * Iz, rho * A, le))
    put([2, 4, 8, 10], *_bending(E * Iy, rho * A, le), sign=np.array([1.0, -1.0, 1.0, -1.0]))
    return K, M


def torsion_constant(b: float, h: float) -> float:
    """Saint-Venant torsion constant of a ``b x h`` rectangle [m^4] (``b >= h`` or not), the series
    approximation ``a c^3 (1/3 - 0.21 (c/a)(1 - (c/a)^4 / 12))`` of Roark's formulas (``a >= c``)."""
    a, c = max(b, h), min(b, h)
    return a * c ** 3 * (1.0 / 3.0 - 0.21 * (c / a) * (1.0 - (c / a) ** 4 / 12.0))


# ------------------------------------------------------------------ the model
@record(frozen=True, eq=False)
class FrictionBeam:
    """The FE model of :func:`friction_beam_model` and its modal reduction.

    Attributes
    ----------
    system : ModalSystem
        The reduced model with its 3D ``contacts`` (one per interface node).
    x_nodes : ndarray, shape (n_nodes,)
        Node positions along the axis [m] (node 0 is welded: its DOFs are removed).
    stiffness, mass : ndarray, shape (n_dof, n_dof)
        FE matrices of the free nodes (``n_dof = 6 (n_nodes - 1)``) [N/m], [kg] (SI, mixed with
        [N m/rad], [kg m^2] on the rotations).
    contact_operator : ndarray, shape (3C, n_dof)
        ``T``: the local displacements ``(t_1, t_2, n)`` of each contact node from the FE DOFs.
    contact_positions : ndarray, shape (C, 3)
        ``(x, y, z)`` of the contact points [m].
    contact_stiffness : ndarray, shape (C, 3)
        ``(k, k, k_n)`` per node [N/m].
    preloads : ndarray, shape (C,)
        ``n0`` per node [N] (their sum is the total preload).
    modes : ndarray, shape (n_dof, N)
        The retained FE modes (largest corner displacement of a section 1) [1], [1/m].
    force_vector : ndarray, shape (n_dof,)
        The FE load vector of the excitation ``F`` [N] at the tip node.
    response_shape : ndarray, shape (N,)
        The tip displacement along the excitation direction per modal coordinate [1]: the response
        is ``response_shape @ q``.
    parameters : dict
        The arguments of :func:`friction_beam_model`.
    """

    system: ModalSystem
    x_nodes: np.ndarray
    stiffness: np.ndarray
    mass: np.ndarray
    contact_operator: np.ndarray
    contact_positions: np.ndarray
    contact_stiffness: np.ndarray
    preloads: np.ndarray
    modes: np.ndarray
    force_vector: np.ndarray
    response_shape: np.ndarray
    parameters: dict = field(default_factory=dict)

    @property
    def n_contacts(self) -> int:
        return int(self.preloads.shape[0])

    def _springs(self, limit: str) -> np.ndarray:
        if limit not in LIMITS:
            raise FrictionInputError(f"`limit` must be one of {', '.join(LIMITS)}, got {limit!r}")
        kd = self.contact_stiffness.copy()
        if limit == "free":
            kd[:] = 0.0
        elif limit == "slipping":
            kd[:, :2] = 0.0
        return kd.ravel()

    def natural_frequencies(self, limit: str = "stuck", *, reduced: bool = True, count: int | None = None
                            ) -> np.ndarray:
        """Undamped natural frequencies [Hz], ascending, of a linear limit of the interface.

        Parameters
        ----------
        limit : {"free", "slipping", "stuck"}
            ``"free"``: no contact springs; ``"slipping"``: every contact closed and sliding without
            friction (normal springs ``k_n`` only); ``"stuck"``: every contact stuck (``k, k, k_n``).
        reduced : bool
            The reduced model (``diag(m_r omega_r^2) + sum_c Phi_c^T k_c Phi_c`` over the modal
            masses) if True, else the full FE model with the same springs
            (``K + T^T diag(k) T`` over ``M``).
        count : int, optional
            How many (default: the number of retained modes).
        """
        kd = self._springs(limit)
        n = self.system.n_modes if count is None else check_int("count", count, 1)
        if reduced:
            if n > self.system.n_modes:
                raise FrictionInputError(f"`count` must be <= n_modes ({self.system.n_modes}) for the "
                                         f"reduced model, got {n}")
            Phi = self.contact_operator @ self.modes
            Kr = np.diag(self.system.mass * self.system.omega ** 2) + Phi.T @ (kd[:, None] * Phi)
            lam = scipy.linalg.eigh(Kr, np.diag(self.system.mass), eigvals_only=True)
        else:
            T = self.contact_operator
            lam = lowest_modes(self.stiffness + T.T @ (kd[:, None] * T), self.mass, min(n, self.mass.shape[0]))[0]
        return np.sqrt(np.maximum(lam[:n], 0.0)) / (2.0 * math.pi)

    def linear_response(self, freq_hz, limit: str = "stuck") -> np.ndarray:
        """Tip displacement along the excitation [m] (complex, ``Re(Y e^{i omega t})``) of the
        reduced model in a linear limit of the interface (``limit`` as in
        :meth:`natural_frequencies`): ``psi^T (diag(m_r (omega_r^2 - omega^2 + 2 i zeta_r omega_r
        omega)) + sum_c Phi_c^T k_c Phi_c)^{-1} Q``, shape of ``freq_hz``."""
        kd = self._springs(limit)
        Phi = self.contact_operator @ self.modes
        d = self.system.dynamic_stiffness(freq_hz) + Phi.T @ (kd[:, None] * Phi)
        q = np.linalg.solve(d, np.broadcast_to(self.system.modal_force, d.shape[:-1])[..., None])[..., 0]
        return q @ self.response_shape

    def response(self, modal_harmonics) -> np.ndarray:
        """Tip displacement harmonics along the excitation [m] from modal harmonics ``(..., N)``
        (e.g. :attr:`oscillator.MHBPoint.modal_harmonics`)."""
        return np.asarray(modal_harmonics) @ self.response_shape


def _positive(name: str, value: Any) -> float:
    return check_scalar(name, value, minimum=0.0, strict=True)


def _damping(value: Any, n: int) -> np.ndarray:
    arr = np.atleast_1d(as_float_array("damping_ratio", value))
    if arr.ndim != 1 or arr.shape[0] not in (1, n):
        raise FrictionInputError(f"`damping_ratio` must be a number or one per mode ({n}), got shape {arr.shape}")
    if not np.all(np.isfinite(arr)) or np.any(arr < 0):
        i = int(np.argmax(~(np.isfinite(arr) & (arr >= 0))))
        raise FrictionInputError(f"`damping_ratio` must be finite and >= 0, got {float(arr[i])!r}")
    return np.broadcast_to(arr, (n,)).copy()


def _force(value: Any) -> np.ndarray:
    f = as_float_array("force", value)
    if f.shape != (3,):
        raise FrictionInputError(f"`force` must be 3 components (F_x, F_y, F_z) [N], got shape {f.shape}")
    if not np.all(np.isfinite(f)) or not np.any(f != 0.0):
        raise FrictionInputError(f"`force` must be finite and not zero, got {f.tolist()!r}")
    return f


def _pressure_weights(pressure: str, xs: np.ndarray, ys: np.ndarray, lc: float) -> np.ndarray:
    """Weights (sum 1) of the preload per node (nodes ``x`` fastest within a section ``y``)."""
    if pressure == "uniform":
        w = np.ones(xs.size)
    else:  # bolt at the clamp centre: a parabolic pressure cone, positive at every node
        r = np.hypot(xs - 0.5 * lc, ys)
        w = 1.0 - 0.75 * (r / max(float(np.max(r)), 1e-300)) ** 2
    return w / np.sum(w)


def _assemble(x: np.ndarray, props: tuple) -> Tuple[np.ndarray, np.ndarray]:
    """FE stiffness and mass of the frame elements between the nodes ``x`` (node 0 welded: its
    DOFs removed)."""
    n_nodes = x.size
    Kf = np.zeros((_DOF * n_nodes, _DOF * n_nodes))
    Mf = np.zeros_like(Kf)
    cache: dict = {}
    for e in range(n_nodes - 1):
        le = float(x[e + 1] - x[e])
        key = round(le, 15)
        if key not in cache:
            cache[key] = frame_element(*props, le)
        ke, me = cache[key]
        s = slice(_DOF * e, _DOF * e + 12)
        Kf[s, s] += ke
        Mf[s, s] += me
    return Kf[_DOF:, _DOF:].copy(), Mf[_DOF:, _DOF:].copy()


def _interface(nal: int, ys: np.ndarray, x: np.ndarray, h: float, ndof: int) -> Tuple[np.ndarray, np.ndarray]:
    """``T`` (3C, ndof) and the contact points (C, 3): sections ``nal..1`` (from the clamp's edge
    ``x = L_c`` inwards), points ``ys`` across the width on the lower face, rigidly attached to their
    section; local directions ``(t_1, t_2, n) = (y, x, -z)``."""
    C = nal * ys.size
    T = np.zeros((3 * C, ndof))
    pos = np.zeros((C, 3))
    rz = -0.5 * h
    c = 0
    for i in range(nal, 0, -1):
        o = _DOF * (i - 1)        # node i's DOFs among the free ones
        for yj in ys:
            # u_p = u + theta x r, r = (0, y, rz): (u_x + th_y rz - th_z y, u_y - th_x rz, u_z + th_x y)
            T[3 * c, [o + 1, o + 3]] = (1.0, -rz)                 # t1 = y
            T[3 * c + 1, [o, o + 4, o + 5]] = (1.0, rz, -yj)      # t2 = x
            T[3 * c + 2, [o + 2, o + 3]] = (-1.0, -yj)            # n = -z (presses into the ground)
            pos[c] = (x[i], yj, rz)
            c += 1
    return T, pos


def lowest_modes(K: np.ndarray, M: np.ndarray, n: int) -> Tuple[np.ndarray, np.ndarray]:
    """The ``n`` lowest eigenpairs ``(lambda, V)`` of ``K v = lambda M v`` (``K`` positive definite),
    ascending, ``V`` M-orthonormal.

    Shift-invert Lanczos about 0 (``scipy.sparse.linalg.eigsh``, ``sigma=0``, a fixed start vector):
    the short clamp elements make ``K`` and ``M`` badly conditioned (largest to smallest eigenvalue
    about 1e9 at 300 contacts), and LAPACK's generalized dense solvers then lose the lowest
    frequencies (measured: 0.6 % off on the first at 300 contacts, 5e-5 at 100), while the
    shift-invert iteration works with ``K^-1 M``, whose largest eigenvalues are the wanted ones.
    Small models (``n`` close to the size) use the dense solver.
    """
    size = K.shape[0]
    if n >= size - 1 or size <= 60:
        lam, V = scipy.linalg.eigh(K, M)
        return lam[:n], V[:, :n]
    lam, V = scipy.sparse.linalg.eigsh(scipy.sparse.csc_matrix(K), k=n, M=scipy.sparse.csc_matrix(M), sigma=0.0,
                                       which="LM", v0=np.ones(size))
    order = np.argsort(lam)
    return lam[order], V[:, order]


def _reduce(K: np.ndarray, M: np.ndarray, N: int, arm: float) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The ``N`` lowest modes (each scaled so that the largest displacement of a section's corners,
    translation + rotation x ``arm``, is 1, its largest entry positive), modal masses [kg],
    natural frequencies [Hz]."""
    ndof = K.shape[0]
    lam, V = lowest_modes(K, M, N)
    trans = np.concatenate([np.arange(k, ndof, _DOF) for k in range(3)])
    rot = np.concatenate([np.arange(k, ndof, _DOF) for k in range(3, 6)])
    for r in range(N):
        scale = max(float(np.max(np.abs(V[trans, r]))), arm * float(np.max(np.abs(V[rot, r]))))
        j = int(np.argmax(np.abs(V[:, r])))
        V[:, r] *= math.copysign(1.0 / scale, V[j, r])
    mr = np.einsum("ir,ij,jr->r", V, M, V)
    fr = np.sqrt(np.maximum(lam, 0.0)) / (2.0 * math.pi)
    if not np.all(fr > 0):
        raise FrictionInputError("`n_modes` reaches a zero-frequency mode (the model is not restrained)")
    return V, mr, fr


def friction_beam_model(n_contacts: int = 100, *, n_across: int = 2, n_modes: int = 20,
                        preload: float = 200.0, mu: float = 0.5, force: Sequence[float] = (0.0, 1.0, 0.0),
                        length: float = 0.3, width: float = 0.01, height: float = 0.03,
                        clamp_length: float = 0.06, youngs_modulus: float = 210e9, poisson: float = 0.3,
                        density: float = 7850.0, kt_area: float = 2e11, kn_area: float = 5e11,
                        damping_ratio: Any = 0.005, pressure: str = "uniform",
                        n_free_elements: int = 24) -> FrictionBeam:
    """Build the FE cantilever with a clamped friction interface and reduce it (module docstring).

    Parameters
    ----------
    n_contacts : int
        Contact nodes ``C`` (default 100), a multiple of ``n_across``.
    n_across : int
        Contact points across the width per section (default 2: the two edges).
    n_modes : int
        Retained modes ``N`` of the beam without contact springs (default 20).
    preload : float
        Total clamp preload ``P`` [N] (default 200), ``>= 0``.
    mu : float
        Friction coefficient of every node (default 0.5).
    force : sequence of 3 floats
        Harmonic force ``(F_x, F_y, F_z)`` [N] at the tip node (default ``(0, 0, 20)``).
    length, width, height, clamp_length : float
        ``L``, ``b``, ``h``, ``L_c`` [m] (defaults 0.3, 0.03, 0.01, 0.06; ``L_c < L``).
    youngs_modulus, poisson, density : float
        Steel: ``E`` [Pa] (210e9), ``nu`` [1] (0.3), ``rho`` [kg/m^3] (7850).
    kt_area, kn_area : float
        Interface stiffness per unit area, tangential and normal [N/m^3] (defaults 2e11, 5e11).
    damping_ratio : float or array_like, shape (N,)
        Modal damping ratio(s) [1] (default 0.005).
    pressure : {"uniform", "bolt"}
        Distribution of the preload over the nodes (default uniform).
    n_free_elements : int
        Elements over the free span ``L - L_c`` (default 24).

    Returns
    -------
    FrictionBeam

    Raises
    ------
    contact.FrictionInputError
        An argument out of its range (the message names it, the rule and the value), or a model
        of more than :data:`MAX_FE_DOFS` FE DOFs.
    """
    C = check_int("n_contacts", n_contacts, 1)
    nac = check_int("n_across", n_across, 1)
    if C % nac:
        raise FrictionInputError(f"`n_contacts` must be a multiple of `n_across` ({nac}), got {C}")
    nal = C // nac
    N = check_int("n_modes", n_modes, 1)
    nfree = check_int("n_free_elements", n_free_elements, 1)
    P = check_scalar("preload", preload, minimum=0.0)
    mu = check_scalar("mu", mu, minimum=0.0)
    L, b, h = _positive("length", length), _positive("width", width), _positive("height", height)
    lc = _positive("clamp_length", clamp_length)
    if not lc < L:
        raise FrictionInputError(f"`clamp_length` must be < `length` ({L!r} m), got {lc!r}")
    E, rho = _positive("youngs_modulus", youngs_modulus), _positive("density", density)
    nu = check_scalar("poisson", poisson, minimum=-1.0, strict=True, maximum=0.5)
    kt, kn = _positive("kt_area", kt_area), _positive("kn_area", kn_area)
    if pressure not in PRESSURES:
        raise FrictionInputError(f"`pressure` must be one of {', '.join(PRESSURES)}, got {pressure!r}")
    F = _force(force)
    n_nodes = nal + nfree + 1
    ndof = _DOF * (n_nodes - 1)
    if ndof > MAX_FE_DOFS:   # dense FE matrices: 8 ndof^2 bytes each
        raise FrictionInputError(f"`n_contacts` / `n_across` + `n_free_elements` must be <= {MAX_FE_DOFS // _DOF} "
                                 f"(elements; the dense FE model is limited to {MAX_FE_DOFS} DOFs), got "
                                 f"{nal} + {nfree}")
    if N > ndof:
        raise FrictionInputError(f"`n_modes` must be <= {ndof} (the FE model's DOFs), got {N}")
    zeta = _damping(damping_ratio, N)

    # ---- assembly (node 0 welded)
    x = np.concatenate([np.linspace(0.0, lc, nal + 1), lc + (L - lc) * np.arange(1, nfree + 1) / nfree])
    A, Iy, Iz = b * h, b * h ** 3 / 12.0, h * b ** 3 / 12.0
    G = E / (2.0 * (1.0 + nu))
    J = torsion_constant(b, h)
    K, M = _assemble(x, (E, G, rho, A, Iy, Iz, J))

    # ---- the interface: sections 1..nal, points across the width on the lower face
    ys = np.array([0.0]) if nac == 1 else np.linspace(-0.5 * b, 0.5 * b, nac)
    T, pos = _interface(nal, ys, x, h, ndof)
    area = lc * b / C
    kc = np.tile([kt * area, kt * area, kn * area], (C, 1))
    n0 = P * _pressure_weights(pressure, pos[:, 0], pos[:, 1], lc)

    # ---- the reduction: N lowest modes without contact springs
    V, mr, fr = _reduce(K, M, N, 0.5 * math.hypot(b, h))
    fvec = np.zeros(ndof)
    tip = _DOF * (n_nodes - 2)
    fvec[tip:tip + 3] = F
    Q = V.T @ fvec
    psi = V[tip:tip + 3, :].T @ (F / np.linalg.norm(F))
    Phi = (T @ V).reshape(C, 3, N)
    contacts = tuple(ModalContact(Phi[c].T, k=float(kc[c, 0]), mu=mu, name=f"node{c}", kn=float(kc[c, 2]),
                                  n0=float(n0[c])) for c in range(C))
    system = ModalSystem(mass=mr, freq_hz=fr, damping_ratio=zeta, mode_shape=Phi[0, :2].T,
                         force_amplitude=np.abs(Q), force_phase_deg=np.where(Q < 0, 180.0, 0.0),
                         contact_stiffness=np.eye(2) * kc[0, 0], mu=mu, contacts=contacts)
    params = dict(n_contacts=C, n_across=nac, n_modes=N, preload=P, mu=mu, force=F.tolist(), length=L,
                  width=b, height=h, clamp_length=lc, youngs_modulus=E, poisson=nu, density=rho,
                  kt_area=kt, kn_area=kn, damping_ratio=zeta.tolist(), pressure=pressure,
                  n_free_elements=nfree)
    return FrictionBeam(system, x, K, M, T, pos, kc, n0, V, fvec, psi, params)


def friction_beam(n_contacts: int = 100, **kwargs: Any) -> ModalSystem:
    """The reduced :class:`~oscillator.model.system.ModalSystem` of :func:`friction_beam_model`
    (same parameters), with its ``contacts``: pass ``None`` as the contacts of
    :func:`oscillator.multi_harmonic_balance` and :func:`oscillator.time_integrate_contacts`."""
    return friction_beam_model(n_contacts, **kwargs).system
