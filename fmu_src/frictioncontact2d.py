"""FMI 2.0 co-simulation slave ``FrictionContact2D`` (pythonfmu 0.7).

A thin adapter of the contact library to FMI; no physics lives here.  Each
step calls the very kernels the native build (``fmu_src/native/``) compiles
into its binary: ``contact_setup`` (the stiffness as ``Contact2D`` prepares
it), ``contact_initial`` (the committed start), ``contact_eval`` (one
straight segment by ``segment_iso`` / ``segment_aniso``, energy, slipping,
slip position) and ``contact_state_check`` of ``contact._law_step_kernels``,
so both builds run the same code.  The FMI side (variable table, fast
get/set, state format) is ``fmi_common.SlaveBase``.  ``build_fmu.py`` turns
this file into the FMU's slave module: it sets ``_CONFIG``, inlines the
bootstrap of ``_bootstrap.py`` at the marker below, points the imports of
``contact``, ``fmi_common`` (and pythonfmu) into the FMU's private package
(``_CONFIG["package"]``) and ships there exactly the library modules these
imports need.

Semantics
---------
* Inputs ``u_x``, ``u_y`` [m]: relative displacement of the moving body.
  Between communication points the input moves on a straight line from the
  last committed value, so the outputs are exactly those of
  ``contact.Contact2D.simulate`` on the sampled path, for any step size.
* Outputs are direct feedthrough: after ``fmi2SetReal`` of new inputs,
  ``fmi2GetReal`` returns the outputs at those inputs (the segment from the
  committed input to the current one), without committing.  ``fmi2DoStep``
  commits the current input as the start of the next segment.  If the input
  has not moved since the last commit, the outputs are those of the committed
  segment.
* ``f_x``, ``f_y`` [N]: the force of the contact ON THE MOVING BODY, ``-f``
  with ``f = k (u - w)`` the library's force on the ground.  ``slipping``:
  the segment ending at the current input slipped; ``dissipated_energy``
  [J]: cumulative friction work; ``w_x``, ``w_y`` [m]: slip position.
* At the end of initialization (``fmi2ExitInitializationMode``) the
  committed state is the current input ``u`` with the force on the ground
  ``f = -(f0_x, f0_y)`` (parameters, default 0: relaxed).  A force beyond
  the slip limit is returned onto it by the library's kernel, exactly as
  ``contact.Contact2D.simulate_path`` does with a state whose force exceeds
  the limit: radially for an isotropic ``k`` (``segment_iso``), by the
  load-drop return mapping of ``segment_aniso`` otherwise; that
  instantaneous slip counts in ``dissipated_energy`` and sets ``slipping``.
  The outputs in initialization mode and right after it show that state
  (``w = u - k^-1 f``).  So the outputs at the samples ``u[0], u[1], ...``
  (``u[0]`` the input at the end of initialization) are those of
  ``Contact2D.simulate_path(u, ContactState(u[0], -f0, 0))`` at every
  sample, and ``-Contact2D.simulate(u, f0=-f0)`` if ``|f0| <= mu n``.
* ``normal_load`` [N] is a fixed parameter, or (FMU built with
  ``--normal-load-input``) a continuous input; the slip limit of a segment is
  ``mu * normal_load`` at its end (``Contact2D.simulate_path(normal_load=)``).
"""

import math

_CONFIG = dict(package="", normal_load_input=False, tag="FC2D")  # set by build_fmu.py
_PKG = _CONFIG["package"]

# @BOOTSTRAP@

_pkg = _load_private_package()  # noqa: F821 - defined by the inlined bootstrap

# build_fmu.py points these imports into the private package and ships exactly the library
# modules they need (the closure of their imports of contact/oscillator modules)
import numpy as np  # noqa: E402

from contact._law_step_kernels import (AUX_LEN, INITIAL_ERRORS, OUT_LEN, SETUP_ERRORS,  # noqa: E402
                                       ST_LEN, contact_eval, contact_initial, contact_setup,
                                       contact_state_check)
from contact.validation import FrictionInputError  # noqa: E402
from fmi_common import SlaveBase, StateFormatError, finite, with_starts  # noqa: E402

_NL_INPUT = bool(_CONFIG["normal_load_input"])

# name, type, causality, variability, initial, start, unit, min, max, description
VARIABLES = [
    ("u_x", "Real", "input", "continuous", None, 0.0, "m", None, None,
     "Relative displacement of the moving body, x (straight line between communication points)"),
    ("u_y", "Real", "input", "continuous", None, 0.0, "m", None, None,
     "Relative displacement of the moving body, y (straight line between communication points)"),
    ("f_x", "Real", "output", "continuous", "calculated", None, "N", None, None,
     "Contact force on the moving body, x (minus the force on the ground k (u - w))"),
    ("f_y", "Real", "output", "continuous", "calculated", None, "N", None, None,
     "Contact force on the moving body, y (minus the force on the ground k (u - w))"),
    ("slipping", "Boolean", "output", "discrete", "calculated", None, None, None, None,
     "True if the contact slipped on the segment ending at the current input"),
    ("dissipated_energy", "Real", "output", "continuous", "calculated", None, "J", 0.0, None,
     "Energy dissipated by friction since the start"),
    ("w_x", "Real", "output", "continuous", "calculated", None, "m", None, None,
     "Slip position of the contact point, x (w = u - k^-1 f)"),
    ("w_y", "Real", "output", "continuous", "calculated", None, "m", None, None,
     "Slip position of the contact point, y (w = u - k^-1 f)"),
    ("k_xx", "Real", "parameter", "fixed", "exact", 20.0, "N/m", 0.0, None,
     "Contact stiffness k_xx (k symmetric positive definite: k_xx > 0, k_xx k_yy > k_xy^2)"),
    ("k_xy", "Real", "parameter", "fixed", "exact", 0.0, "N/m", None, None,
     "Contact stiffness k_xy = k_yx"),
    ("k_yy", "Real", "parameter", "fixed", "exact", 20.0, "N/m", 0.0, None,
     "Contact stiffness k_yy"),
    ("mu", "Real", "parameter", "fixed", "exact", 0.5, "1", 0.0, None,
     "Friction coefficient (>= 0)"),
    ("normal_load", "Real", "input" if _NL_INPUT else "parameter",
     "continuous" if _NL_INPUT else "fixed", None if _NL_INPUT else "exact", 5.0, "N", 0.0, None,
     "Normal load (>= 0); slip limit mu * normal_load"
     + (" at the end of each segment (time-varying input)" if _NL_INPUT else "")),
    ("f0_x", "Real", "parameter", "fixed", "exact", 0.0, "N", None, None,
     "Initial contact force on the moving body at the end of initialization, x (default 0: "
     "relaxed); a force beyond the slip limit mu*normal_load is returned onto it (radially "
     "for isotropic k)"),
    ("f0_y", "Real", "parameter", "fixed", "exact", 0.0, "N", None, None,
     "Initial contact force on the moving body at the end of initialization, y (default 0: "
     "relaxed); a force beyond the slip limit mu*normal_load is returned onto it (radially "
     "for isotropic k)"),
]
#: an SSP file's copy is built with its bound values as the defaults (fmu_src/ssp.py)
VARIABLES = with_starts(VARIABLES, _CONFIG.get("start"))
_INPUTS = ("u_x", "u_y", "normal_load") if _NL_INPUT else ("u_x", "u_y")
_OUTPUTS = ("f_x", "f_y", "slipping", "dissipated_energy", "w_x", "w_y")
#: parameters that define the contact (a state restore rebuilds it if one differs)
_CONTACT_PARAMETERS = ("k_xx", "k_xy", "k_yy", "mu") + (() if _NL_INPUT else ("normal_load",))
#: ModelStructure: every output depends on the current inputs (direct feedthrough) ...
OUTPUT_DEPENDENCIES = {name: _INPUTS for name in _OUTPUTS}
#: ... and, in initialization mode (FMI 2.0: the knowns are the inputs and the variables with
#: initial="exact", i.e. the parameters), the force, slipping and energy on the initial force,
#: the slip limit and (anisotropic return mapping) k; w also on u.
_INIT_KNOWNS = ("k_xx", "k_xy", "k_yy", "mu", "normal_load", "f0_x", "f0_y")
INITIAL_DEPENDENCIES = {"f_x": _INIT_KNOWNS, "f_y": _INIT_KNOWNS, "slipping": _INIT_KNOWNS,
                        "dissipated_energy": _INIT_KNOWNS,
                        "w_x": ("u_x",) + _INIT_KNOWNS, "w_y": ("u_y",) + _INIT_KNOWNS}
#: serialized state: version 2 = 18 values (version 1, 16 values without ``f0_x``,
#: ``f0_y``, is still read, with ``f0 = 0``: the relaxed start of those builds)
_STATE_FORMATS = {1: 16, 2: 18}
_NAN_OUTPUTS = (math.nan, math.nan, False, math.nan, math.nan, math.nan)
#: what each value of the serialized state is (``_get_fmu_state``), for messages
_STATE_NAMES = ("committed u_x", "committed u_y", "committed f_x", "committed f_y", "dissipated_energy",
                "slipping", "slip limit", "u_x", "u_y", "normal_load", "k_xx", "k_xy", "k_yy", "mu",
                "initialized", "time", "f0_x", "f0_y")

_LOADED = []


def _load_kernels():
    """Load (from Numba's cache, or compile) the step kernels before their first use (once per process).

    Numba's first compilation in a process imports ``numba.np.arraymath``,
    which probes for BLAS by importing ``scipy.linalg``: 0.3-0.4 s, and it
    loads scipy's own OpenBLAS and libgfortran into the host.  The kernels
    need no BLAS, so while this FMU is the first to initialize Numba the
    probe is answered "no BLAS" (``scipy.linalg`` briefly marked absent in
    ``sys.modules``); Numba then uses its plain loop for ``np.convolve``
    and ``np.correlate``, and nothing else changes.  A host that has
    imported ``scipy.linalg`` or initialized Numba already is not touched.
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
        contact_setup(np.array([1.0, 0.0, 1.0, 0.5, 1.0]), aux)
        contact_initial(aux, u, 0.0, 0.0, out)
        contact_eval(aux, st, u, out)
        contact_state_check(aux, st, 1.0, 1.0)
    finally:
        if block and sys.modules.get("scipy.linalg", 0) is None:
            del sys.modules["scipy.linalg"]


def _parameters(v):
    """``par`` of ``contact_setup``: ``k_xx, k_xy, k_yy, mu, normal_load`` from the values ``v``."""
    return np.array([v["k_xx"], v["k_xy"], v["k_yy"], v["mu"], v["normal_load"]], dtype=float)


def _setup_message(code, v):
    var, rule = SETUP_ERRORS[code]
    return (f"`{var}` {rule}, got k_xx={v['k_xx']!r}, k_xy={v['k_xy']!r}, k_yy={v['k_yy']!r}, "
            f"mu={v['mu']!r}, normal_load={v['normal_load']!r}")


def _setup(v, aux):
    """Validate the contact parameters of ``v`` and write ``aux`` (``contact_setup``).

    Raises ``FrictionInputError`` naming the first invalid parameter.
    """
    _load_kernels()
    code = contact_setup(_parameters(v), aux)
    if code:
        raise FrictionInputError(_setup_message(code, v))


def _initial(v, aux, out):
    """The state committed at the end of initialization into ``out`` (``contact_initial``).

    The force on the ground ``-(f0_x, f0_y)`` is returned onto the slip limit
    by the library's kernel on a zero-length segment (the first sample of
    ``Contact2D.simulate_path`` from a state with that force; its slip counts
    as dissipated energy).  Raises ``FrictionInputError`` naming ``f0_x`` /
    ``f0_y`` if they are invalid.
    """
    f0x, f0y = v["f0_x"], v["f0_y"]
    code = contact_initial(aux, np.array([v["u_x"], v["u_y"], v["normal_load"]], dtype=float),
                           float(f0x), float(f0y), out)
    if code in (1, 2):
        name = INITIAL_ERRORS[code][0]
        raise FrictionInputError(f"`{name}` must be finite, got {v[name]!r}")
    if code == 12:
        raise FrictionInputError(f"`u_x`, `u_y` ({v['u_x']!r}, {v['u_y']!r}): the slip position "
                                 f"u - k^-1 f overflows the float range")
    if code:
        raise FrictionInputError(
            f"`f0_x`, `f0_y`: the initial force ({f0x!r}, {f0y!r}) N is too large to be returned "
            f"onto the slip limit mu*normal_load = {float(v['mu']) * v['normal_load']!r} N")


def _as_outputs(o):
    """The outputs tuple from a kernel's ``out`` as a list of floats."""
    return (o[0], o[1], o[2] != 0.0, o[3], o[4], o[5])


def _initial_outputs(v):
    """Outputs in initialization mode: those of the state ``_initial`` would commit.

    Relaxed (``f = 0``, ``w = u``) for ``f0 = 0`` whatever the other parameters; otherwise NaN
    while a parameter is invalid (``fmi2ExitInitializationMode`` then fails and says why).
    """
    _load_kernels()
    aux, out = np.zeros(AUX_LEN), np.zeros(OUT_LEN)
    if contact_setup(_parameters(v), aux) != 0 and (v["f0_x"] != 0.0 or v["f0_y"] != 0.0):
        return _NAN_OUTPUTS       # (relaxed needs no valid parameter: aux stays zero)
    try:
        _initial(v, aux, out)
    except FrictionInputError:
        return _NAN_OUTPUTS
    return _as_outputs(out.tolist())


def _check_state(vals):
    """Raise StateFormatError unless ``vals`` is a consistent state (see ``_get_fmu_state``).

    Checked (issue 13; the same rules as the native ``check_state``): every value finite, the
    current inputs included; the flags 0 or 1; for an initialized state, the parameters as
    ``fmi2ExitInitializationMode`` checks them (``contact_setup``) and the committed state
    against them (``contact_state_check``: energy >= 0, slip limit ``mu * normal_load`` to
    1e-12 and within the kernels' range, force in the slip disk to 1e-9, finite slip position).
    """
    if len(vals) != _STATE_FORMATS[2]:
        raise StateFormatError(f"FMU state must hold {_STATE_FORMATS[2]} values, got {len(vals)}")
    (ux, uy, fx, fy, e, slipping, F, inx, iny, n, kxx, kxy, kyy, mu, init, t, f0x, f0y) = vals
    if not finite(*vals):
        bad = [name for name, x in zip(_STATE_NAMES, vals) if not finite(x)]
        raise StateFormatError(f"FMU state holds a non-finite value: {', '.join(bad)}")
    if slipping not in (0.0, 1.0) or init not in (0.0, 1.0):
        raise StateFormatError("FMU state flags must be 0 or 1")
    if init == 1.0:
        v = dict(normal_load=n, k_xx=kxx, k_xy=kxy, k_yy=kyy, mu=mu)
        aux = np.zeros(AUX_LEN)
        try:
            _setup(v, aux)
        except FrictionInputError as exc:
            raise StateFormatError(f"FMU state holds an invalid parameter: {exc}") from None
        code = contact_state_check(aux, np.array(vals[:ST_LEN], dtype=float), n, 0.0 if _NL_INPUT else 1.0)
        if code:
            var, rule = SETUP_ERRORS[code]
            raise StateFormatError(
                f"FMU state is inconsistent: `{var}` {rule} (force ({fx!r}, {fy!r}) N, slip limit "
                f"{F!r} N, mu={mu!r}, normal_load={n!r}, energy {e!r} J)")


class FrictionContact2D(SlaveBase):
    """2D stick-slip friction contact (Yang & Menq 1998) as an FMI 2.0 co-simulation slave."""

    description = ("2D stick-slip friction contact (Yang & Menq, J. Sound Vib. 1998): elastic "
                   "element in series with a Coulomb point; exact response to straight-line "
                   "input segments; outputs are the force on the moving body")

    VARIABLES = VARIABLES
    STATE_TAG = _CONFIG["tag"]
    STATE_VERSION = 2
    STATE_FORMATS = _STATE_FORMATS
    INPUT_ERROR = FrictionInputError
    _check_state = staticmethod(_check_state)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        # the buffers of the kernels (layouts: contact._law_step_kernels)
        self._aux = np.zeros(AUX_LEN)   # derived contact data (contact_setup)
        self._st = np.zeros(ST_LEN)     # committed u_x, u_y, f_x, f_y, energy, slipping, F
        self._u = np.zeros(3)           # inputs of the last evaluation: u_x, u_y, normal_load
        self._out = np.zeros(OUT_LEN)   # its outputs, then the state a commit takes
        self._cache = None              # outputs at the current inputs (tuple) or None
        self._code = 0                  # contact_eval's error code for them (SETUP_ERRORS)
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
        self._u[:] = (v["u_x"], v["u_y"], v["normal_load"])
        self._commit()
        self._initialized = True

    def _commit(self):
        """The evaluation in ``_u``/``_out`` becomes the committed state."""
        st = self._st
        st[0] = self._u[0]
        st[1] = self._u[1]
        st[2:] = self._out[6:]
        self._pending = False

    def _step(self, t, h):
        out = self._outputs()
        if out[0] != out[0]:        # NaN: a non-finite or invalid input, or an overflow
            return self._bad_input() or self._step_error()
        if self._pending:
            self._commit()
        self._time = t + h
        return None

    def _step_error(self):
        """Why ``contact_eval`` refused the current inputs (its code, with the values)."""
        v = self._values
        if not self._code:
            return "the outputs would be non-finite"
        var, rule = SETUP_ERRORS[self._code]
        return (f"`{var}` {rule} (u_x={v['u_x']!r}, u_y={v['u_y']!r}, committed u=({self._st[0]!r}, "
                f"{self._st[1]!r}), mu={v['mu']!r}, normal_load={v['normal_load']!r}, energy "
                f"{self._st[4]!r} J)")

    def _bad_input(self):
        bad = self._nonfinite_input()
        if bad is None and _NL_INPUT and self._values["normal_load"] < 0.0:
            bad = f"input `normal_load` must be >= 0, got {self._values['normal_load']!r}"
        return bad

    # ------------------------------------------------------------- outputs
    def _outputs(self):
        out = self._cache
        if out is not None:
            return out
        v = self._values
        ux, uy = v["u_x"], v["u_y"]
        if not self._initialized:
            out = _initial_outputs(v)             # the state exitInitializationMode would commit
        elif not (math.isfinite(ux) and math.isfinite(uy)) or (_NL_INPUT and self._bad_input() is not None):
            out = _NAN_OUTPUTS
        else:
            # one straight segment from the committed input (contact_eval: the library's
            # segment_iso / segment_aniso, energy, slipping, w = u - k^-1 f)
            u = self._u
            u[0] = ux
            u[1] = uy
            u[2] = v["normal_load"]
            self._code = contact_eval(self._aux, self._st, u, self._out)
            out = _as_outputs(self._out.tolist())
            self._pending = self._code == 0
        self._cache = out
        return out

    # ----------------------------------------------------------- FMU state
    def _get_fmu_state(self):
        v = self._values
        return (*self._st.tolist(), v["u_x"], v["u_y"], v["normal_load"], v["k_xx"], v["k_xy"],
                v["k_yy"], v["mu"], 1.0 if self._initialized else 0.0, float(self._time),
                v["f0_x"], v["f0_y"])

    def _load_state(self, vals):
        _check_state(vals)
        (ux, uy, fx, fy, e, slipping, F, inx, iny, n, kxx, kxy, kyy, mu, init, t, f0x, f0y) = vals
        values = dict(self._values)
        values.update(u_x=inx, u_y=iny, normal_load=n, k_xx=kxx, k_xy=kxy, k_yy=kyy, mu=mu,
                      f0_x=f0x, f0_y=f0y)
        if init != 0.0:
            _setup(values, self._aux)             # valid: checked by _check_state
        self._values = values
        self._initialized = init != 0.0
        self._st[:] = vals[:ST_LEN]
        self._cache = None
        self._pending = False
        self._time = t

    @staticmethod
    def _upgrade_state(version, vals):
        return vals + (0.0, 0.0) if version == 1 else vals      # builds without f0 started relaxed
