"""FMI 2.0 co-simulation slave ``FrictionContact3D`` (pythonfmu 0.7).

A thin adapter of the 3D contact (``contact.Contact3D``: 2D friction with a
normal stiffness and separation, ``docs/contact3d.md``) to FMI; no physics
lives here.  Each step calls the kernels the native build
(``fmu_src/native/frictioncontact3d.c``) compiles into its binary:
``contact3d_setup``, ``contact3d_initial``, ``contact3d_eval`` (one straight
segment by the library's ``segment3d_iso`` / ``segment3d_aniso``, energy,
phase, normal load, slip position) and ``contact3d_state_check`` of
``contact._law3d_step_kernels``, so both builds run the same code.  The FMI
side is ``fmi_common.SlaveBase``; the build turns this file into the FMU's
slave module as for ``frictioncontact2d.py``.

Semantics
---------
* Inputs ``u_x``, ``u_y``, ``u_z`` [m]: relative displacement of the moving
  body (``u_z > 0`` presses the surfaces together).  Between communication
  points the input moves on a straight line from the last committed value,
  so the outputs are exactly those of ``contact.Contact3D.simulate_path`` on
  the sampled path, for any step size.
* Direct feedthrough as the 2D contact: ``fmi2GetReal`` after
  ``fmi2SetReal`` answers for the segment from the committed input to the
  current one without committing; ``fmi2DoStep`` commits.  An input that has
  not moved since the last commit gives the committed outputs.
* ``f_x``, ``f_y``, ``f_z`` [N]: the force of the contact ON THE MOVING BODY,
  ``-(f_x, f_y, n)`` with ``(f_x, f_y, n)`` the library's force on the
  ground; ``normal_load`` ``n = max(0, n0 + kn u_z)`` [N]; ``in_contact``:
  ``n > 0`` at the current input; ``slipping``: the segment ending at the
  current input slips at its end (``Contact3D``'s phase ``"slip"``);
  ``dissipated_energy`` [J]: cumulative friction work; ``w_x``, ``w_y`` [m]:
  slip position (``w = u_t`` while open).
* At the end of initialization the committed state is the current input
  ``u`` with the tangential force ``-(f0_x, f0_y)`` on the ground (parameters,
  default 0: relaxed), which must lie in the slip disk ``mu n(u_z)``
  (``Contact3D.initial_state``; so ``f0 = 0`` if the contact starts open).
  The outputs at the samples ``u[0], u[1], ...`` are those of
  ``Contact3D.simulate_path(u[1:], ContactState3D(u[0], -f0, 0))``.
"""

import math

_CONFIG = dict(package="", tag="FC3D")  # set by build_fmu.py
_PKG = _CONFIG["package"]

# @BOOTSTRAP@

_pkg = _load_private_package()  # noqa: F821 - defined by the inlined bootstrap

# the build points these imports into the private package and ships exactly the library
# modules they need (the closure of their imports of contact/oscillator modules)
import numpy as np  # noqa: E402

from contact._law3d_step_kernels import (AUX_LEN, INITIAL_ERRORS, OUT_LEN, PAR_LEN,  # noqa: E402
                                         SETUP_ERRORS, ST_LEN, contact3d_eval, contact3d_initial,
                                         contact3d_setup, contact3d_state_check)
from contact.validation import FrictionInputError  # noqa: E402
from fmi_common import SlaveBase, StateFormatError, finite, with_starts  # noqa: E402

# name, type, causality, variability, initial, start, unit, min, max, description
VARIABLES = [
    ("u_x", "Real", "input", "continuous", None, 0.0, "m", None, None,
     "Relative displacement of the moving body, x (straight line between communication points)"),
    ("u_y", "Real", "input", "continuous", None, 0.0, "m", None, None,
     "Relative displacement of the moving body, y (straight line between communication points)"),
    ("u_z", "Real", "input", "continuous", None, 0.0, "m", None, None,
     "Relative normal displacement of the moving body (> 0 presses the surfaces together)"),
    ("f_x", "Real", "output", "continuous", "calculated", None, "N", None, None,
     "Contact force on the moving body, x (minus the tangential force on the ground kt (u - w))"),
    ("f_y", "Real", "output", "continuous", "calculated", None, "N", None, None,
     "Contact force on the moving body, y (minus the tangential force on the ground kt (u - w))"),
    ("f_z", "Real", "output", "continuous", "calculated", None, "N", None, 0.0,
     "Contact force on the moving body, normal: -normal_load"),
    ("normal_load", "Real", "output", "continuous", "calculated", None, "N", 0.0, None,
     "Normal load n = max(0, n0 + kn u_z)"),
    ("in_contact", "Boolean", "output", "discrete", "calculated", None, None, None, None,
     "True if the contact is closed (normal_load > 0) at the current input"),
    ("slipping", "Boolean", "output", "discrete", "calculated", None, None, None, None,
     "True if the contact slips at the end of the segment ending at the current input"),
    ("dissipated_energy", "Real", "output", "continuous", "calculated", None, "J", 0.0, None,
     "Energy dissipated by friction since the start"),
    ("w_x", "Real", "output", "continuous", "calculated", None, "m", None, None,
     "Slip position of the contact point, x (w = u - kt^-1 f; w = u while open)"),
    ("w_y", "Real", "output", "continuous", "calculated", None, "m", None, None,
     "Slip position of the contact point, y (w = u - kt^-1 f; w = u while open)"),
    ("kt_xx", "Real", "parameter", "fixed", "exact", 20.0, "N/m", 0.0, None,
     "Tangential stiffness kt_xx (kt symmetric positive definite: kt_xx > 0, kt_xx kt_yy > kt_xy^2)"),
    ("kt_xy", "Real", "parameter", "fixed", "exact", 0.0, "N/m", None, None,
     "Tangential stiffness kt_xy = kt_yx"),
    ("kt_yy", "Real", "parameter", "fixed", "exact", 20.0, "N/m", 0.0, None,
     "Tangential stiffness kt_yy"),
    ("kn", "Real", "parameter", "fixed", "exact", 40.0, "N/m", 0.0, None,
     "Normal stiffness (> 0)"),
    ("mu", "Real", "parameter", "fixed", "exact", 0.5, "1", 0.0, None,
     "Friction coefficient (>= 0); slip limit mu * normal_load"),
    ("n0", "Real", "parameter", "fixed", "exact", 1.0, "N", 0.0, None,
     "Normal preload at u_z = 0 (>= 0)"),
    ("f0_x", "Real", "parameter", "fixed", "exact", 0.0, "N", None, None,
     "Initial tangential contact force on the moving body at the end of initialization, x "
     "(default 0: relaxed); |f0| <= mu n(u_z)"),
    ("f0_y", "Real", "parameter", "fixed", "exact", 0.0, "N", None, None,
     "Initial tangential contact force on the moving body at the end of initialization, y "
     "(default 0: relaxed); |f0| <= mu n(u_z)"),
]
#: an SSP file's copy is built with its bound values as the defaults (fmu_src/ssp.py)
VARIABLES = with_starts(VARIABLES, _CONFIG.get("start"))
_INPUTS = ("u_x", "u_y", "u_z")
_OUTPUTS = ("f_x", "f_y", "f_z", "normal_load", "in_contact", "slipping", "dissipated_energy",
            "w_x", "w_y")
_PAR_NAMES = ("kt_xx", "kt_xy", "kt_yy", "kn", "mu", "n0")
#: ModelStructure: every output depends on the current inputs (direct feedthrough) ...
OUTPUT_DEPENDENCIES = {name: _INPUTS for name in _OUTPUTS}
#: ... and, in initialization mode (knowns: the inputs and the parameters), on the state
#: fmi2ExitInitializationMode commits from them (every output is NaN while a parameter is invalid)
_INIT_KNOWNS = _INPUTS + _PAR_NAMES + ("f0_x", "f0_y")
INITIAL_DEPENDENCIES = {name: _INIT_KNOWNS for name in _OUTPUTS}
#: serialized state: version 1 = 20 values (see ``_get_fmu_state``)
_STATE_LEN = ST_LEN + 3 + PAR_LEN + 2 + 2
_STATE_FORMATS = {1: _STATE_LEN}
_NAN_OUTPUTS = (math.nan, math.nan, math.nan, math.nan, False, False, math.nan, math.nan, math.nan)
#: what each value of the serialized state is (``_get_fmu_state``), for messages
_STATE_NAMES = ("committed u_x", "committed u_y", "committed u_z", "committed f_x", "committed f_y",
                "dissipated_energy", "phase", "u_x", "u_y", "u_z", *_PAR_NAMES, "initialized", "time",
                "f0_x", "f0_y")

_LOADED = []


def _load_kernels():
    """Load (from Numba's cache, or compile) the step kernels once per process.

    As ``frictioncontact2d._load_kernels``: while this FMU is the first to
    initialize Numba, its BLAS probe is answered "no BLAS" (the kernels need
    none), so the host does not import ``scipy.linalg``.
    """
    if _LOADED:
        return
    import sys
    _LOADED.append(True)
    block = "scipy.linalg" not in sys.modules and "numba.np.arraymath" not in sys.modules
    if block:
        sys.modules["scipy.linalg"] = None
    try:
        aux, st, u, out = np.zeros(AUX_LEN), np.zeros(ST_LEN), np.zeros(3), np.zeros(OUT_LEN)
        contact3d_setup(np.array([1.0, 0.0, 1.0, 1.0, 0.5, 1.0]), aux)
        contact3d_initial(aux, u, 0.0, 0.0, out)
        contact3d_eval(aux, st, u, out)
        contact3d_state_check(aux, st)
    finally:
        if block and sys.modules.get("scipy.linalg", 0) is None:
            del sys.modules["scipy.linalg"]


def _parameters(v):
    """``par`` of ``contact3d_setup`` from the values ``v``."""
    return np.array([v[name] for name in _PAR_NAMES], dtype=float)


def _setup(v, aux):
    """Validate the contact parameters of ``v`` and write ``aux``; FrictionInputError names the first bad one."""
    _load_kernels()
    code = contact3d_setup(_parameters(v), aux)
    if code:
        var, rule = SETUP_ERRORS[code]
        got = ", ".join(f"{name}={v[name]!r}" for name in _PAR_NAMES)
        raise FrictionInputError(f"`{var}` {rule}, got {got}")


def _initial(v, aux, out):
    """The state committed at the end of initialization into ``out`` (``contact3d_initial``)."""
    f0x, f0y = v["f0_x"], v["f0_y"]
    code = contact3d_initial(aux, np.array([v["u_x"], v["u_y"], v["u_z"]], dtype=float),
                             float(f0x), float(f0y), out)
    if code in (1, 2):
        name = INITIAL_ERRORS[code][0]
        raise FrictionInputError(f"`{name}` must be finite, got {v[name]!r}")
    if code in (13, 15):       # n(u_z) out of range, an overflowing slip position
        var, rule = SETUP_ERRORS[code]
        raise FrictionInputError(f"`{var}` {rule}, got u_x={v['u_x']!r}, u_y={v['u_y']!r}, "
                                 f"u_z={v['u_z']!r}")
    if code:       # the kernel left the slip limit and |f0| in out[0], out[1]
        raise FrictionInputError(
            f"`f0_x`, `f0_y`: the initial force must satisfy |f0| <= mu*n(u_z) = {float(out[0])!r} N, "
            f"got |f0| = {float(out[1])!r} N")


def _as_outputs(o):
    """The outputs tuple from a kernel's ``out`` (list of floats)."""
    return (o[0], o[1], o[2], o[3], o[4] != 0.0, o[5] != 0.0, o[6], o[7], o[8])


def _initial_outputs(v):
    """Outputs in initialization mode: those of the state ``_initial`` would commit (NaN if invalid)."""
    _load_kernels()
    aux, out = np.zeros(AUX_LEN), np.zeros(OUT_LEN)
    try:
        if not all(math.isfinite(v[name]) for name in _INPUTS):
            return _NAN_OUTPUTS
        _setup(v, aux)
        _initial(v, aux, out)
    except FrictionInputError:
        return _NAN_OUTPUTS
    return _as_outputs(out.tolist())


def _check_state(vals):
    """Raise StateFormatError unless ``vals`` is a consistent state (see ``_get_fmu_state``).

    Checked (issue 13; the same rules as the native ``check_state``): every value finite, the
    current inputs included; the flag 0 or 1; for an initialized state, the parameters as
    ``fmi2ExitInitializationMode`` checks them (``contact3d_setup``) and the committed state
    against them (``contact3d_state_check``: energy >= 0, the committed normal load within the
    kernels' range, a phase 0-2 that matches it, the force in the slip disk to 1e-9, a finite
    slip position).
    """
    if len(vals) != _STATE_LEN:
        raise StateFormatError(f"FMU state must hold {_STATE_LEN} values, got {len(vals)}")
    st, rest = vals[:ST_LEN], vals[ST_LEN + 3:]
    if not finite(*vals):
        bad = [name for name, x in zip(_STATE_NAMES, vals) if not finite(x)]
        raise StateFormatError(f"FMU state holds a non-finite value: {', '.join(bad)}")
    init = rest[PAR_LEN]
    if init not in (0.0, 1.0):
        raise StateFormatError("FMU state flags must be 0 or 1")
    if init == 1.0:
        v = dict(zip(_PAR_NAMES, rest[:PAR_LEN]))
        aux = np.zeros(AUX_LEN)
        try:
            _setup(v, aux)
        except FrictionInputError as exc:
            raise StateFormatError(f"FMU state holds an invalid parameter: {exc}") from None
        code = contact3d_state_check(aux, np.array(st, dtype=float))
        if code:
            var, rule = SETUP_ERRORS[code]
            raise StateFormatError(
                f"FMU state is inconsistent: `{var}` {rule} (force ({st[3]!r}, {st[4]!r}) N, committed "
                f"u_z {st[2]!r} m, phase {st[6]!r}, mu={v['mu']!r}, energy {st[5]!r} J)")


class FrictionContact3D(SlaveBase):
    """3D friction contact (2D stick-slip with normal stiffness and separation) as an FMI 2.0 slave."""

    description = ("3D friction contact: 2D stick-slip friction (Yang & Menq, J. Sound Vib. 1998) "
                   "with a normal stiffness, a normal load that follows the motion and separation; "
                   "exact response to straight-line input segments (isotropic kt); outputs are the "
                   "force on the moving body")

    VARIABLES = VARIABLES
    STATE_TAG = _CONFIG["tag"]
    STATE_VERSION = 1
    STATE_FORMATS = _STATE_FORMATS
    INPUT_ERROR = FrictionInputError
    _check_state = staticmethod(_check_state)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        # the buffers of the kernels (layouts: contact._law3d_step_kernels)
        self._aux = np.zeros(AUX_LEN)   # derived contact data (contact3d_setup)
        self._st = np.zeros(ST_LEN)     # committed u (3), f (2), energy, phase
        self._u = np.zeros(3)           # inputs of the last evaluation
        self._out = np.zeros(OUT_LEN)   # its outputs, then the state a commit takes
        self._cache = None              # outputs at the current inputs (tuple) or None
        self._code = 0                  # contact3d_eval's error code for them (SETUP_ERRORS)
        self._pending = False           # _u/_out hold an evaluation that doStep commits

    def _inputs_changed(self):
        self._cache = None
        self._code = 0
        self._pending = False

    # ---------------------------------------------------------- life cycle
    def _initialize(self):
        v = self._values
        _setup(v, self._aux)
        for name in _INPUTS:
            if not math.isfinite(v[name]):
                raise FrictionInputError(f"`{name}` must be finite, got {v[name]!r}")
        out = np.zeros(OUT_LEN)
        _initial(v, self._aux, out)
        self._out[:] = out
        self._u[:] = (v["u_x"], v["u_y"], v["u_z"])
        self._commit()
        self._initialized = True

    def _commit(self):
        """The evaluation in ``_u``/``_out`` becomes the committed state."""
        st = self._st
        st[0:3] = self._u
        st[3:] = self._out[9:]
        self._pending = False

    def _step(self, t, h):
        out = self._outputs()
        if out[0] != out[0]:        # NaN: a non-finite input, or a step that cannot be represented
            return self._nonfinite_input() or self._step_error()
        if self._pending:
            self._commit()
        self._time = t + h
        return None

    def _step_error(self):
        """Why ``contact3d_eval`` refused the current inputs (its code, with the values)."""
        v = self._values
        if not self._code:
            return "the outputs would be non-finite"
        var, rule = SETUP_ERRORS[self._code]
        st = self._st
        return (f"`{var}` {rule} (u=({v['u_x']!r}, {v['u_y']!r}, {v['u_z']!r}), committed u=({st[0]!r}, "
                f"{st[1]!r}, {st[2]!r}), mu={v['mu']!r}, energy {st[5]!r} J)")

    # ------------------------------------------------------------- outputs
    def _outputs(self):
        out = self._cache
        if out is not None:
            return out
        v = self._values
        ux, uy, uz = v["u_x"], v["u_y"], v["u_z"]
        if not self._initialized:
            out = _initial_outputs(v)             # the state exitInitializationMode would commit
        elif not (math.isfinite(ux) and math.isfinite(uy) and math.isfinite(uz)):
            out = _NAN_OUTPUTS
        else:
            # one straight segment from the committed input (contact3d_eval: the library's
            # segment3d_iso / segment3d_aniso, energy, phase, n, w = u - kt^-1 f)
            u = self._u
            u[0] = ux
            u[1] = uy
            u[2] = uz
            self._code = contact3d_eval(self._aux, self._st, u, self._out)
            out = _as_outputs(self._out.tolist())
            self._pending = self._code == 0
        self._cache = out
        return out

    # ----------------------------------------------------------- FMU state
    def _get_fmu_state(self):
        """``st`` (7: committed u, f, energy, phase), the current inputs (3), the parameters
        ``kt_xx, kt_xy, kt_yy, kn, mu, n0``, initialized (0/1), time, ``f0_x``, ``f0_y``."""
        v = self._values
        return (*self._st.tolist(), v["u_x"], v["u_y"], v["u_z"], *(v[n] for n in _PAR_NAMES),
                1.0 if self._initialized else 0.0, float(self._time), v["f0_x"], v["f0_y"])

    def _load_state(self, vals):
        _check_state(vals)
        values = dict(self._values)
        values.update(zip(_INPUTS, vals[ST_LEN:ST_LEN + 3]))
        values.update(zip(_PAR_NAMES, vals[ST_LEN + 3:ST_LEN + 3 + PAR_LEN]))
        init, t, f0x, f0y = vals[ST_LEN + 3 + PAR_LEN:]
        values.update(f0_x=f0x, f0_y=f0y)
        if init != 0.0:
            _setup(values, self._aux)             # valid: checked by _check_state
        self._values = values
        self._initialized = init != 0.0
        self._st[:] = vals[:ST_LEN]
        self._cache = None
        self._code = 0
        self._pending = False
        self._time = t
