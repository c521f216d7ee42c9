"""FMI 2.0 co-simulation slave ``ModalOscillator2DOF`` (pythonfmu 0.7).

A thin adapter of :class:`oscillator.model.discretize.ModalPropagator` (the exact
discretization of the linear modal equations) to FMI; no physics lives
here, and the FMI side (variable table, fast get/set, state format) is
``fmi_common.SlaveBase``.  ``build_fmu.py`` sets ``_CONFIG``, inlines the
bootstrap at the marker below, points the imports of ``contact``,
``oscillator`` and ``fmi_common`` into the FMU's private package and ships
there exactly the library modules these imports need.

Semantics
---------
* Two modes with all modal data of Table 1 of Yang & Menq (1998) as
  parameters (defaults: the paper's values) and the harmonic modal
  excitation ``Q_r cos(2 pi frequency t + alpha_r)`` (``t`` the FMU time).
* Inputs ``f_x``, ``f_y`` [N]: force on the structure at the contact (connect
  the contact FMU's outputs, which are the force on the moving body).
* Outputs ``x``, ``y``, ``v_x``, ``v_y``: contact point displacement [m] and
  velocity [m/s].  No direct feedthrough: ``fmi2DoStep`` propagates the
  modal state exactly over the step, with the input held over the step by
  ``input_hold``: 1 (default) first-order hold, the ramp through the current
  input with the slope of the last two inputs (at the first step, or after
  a step that was not committed, zero slope); 0 zero-order hold.
"""

import math

_CONFIG = dict(package="", tag="MO2D")  # set by build_fmu.py
_PKG = _CONFIG["package"]

# @BOOTSTRAP@

_pkg = _load_private_package()  # noqa: F821 - defined by the inlined bootstrap

# build_fmu.py points these imports into the private package and ships exactly the library
# modules they need (the closure of their imports of contact/oscillator modules)
from contact.validation import FrictionInputError, check_scalar  # noqa: E402
from fmi_common import SlaveBase, StateFormatError, finite, variable_names, with_starts  # noqa: E402
from oscillator.model.discretize import ModalPropagator  # noqa: E402

# name, type, causality, variability, initial, start, unit, min, max, description
VARIABLES = [
    ("f_x", "Real", "input", "continuous", None, 0.0, "N", None, None,
     "Contact force on the structure at the contact point, x"),
    ("f_y", "Real", "input", "continuous", None, 0.0, "N", None, None,
     "Contact force on the structure at the contact point, y"),
    ("x", "Real", "output", "continuous", "calculated", None, "m", None, None,
     "Displacement of the contact point, x = phi_1x q_1 + phi_2x q_2"),
    ("y", "Real", "output", "continuous", "calculated", None, "m", None, None,
     "Displacement of the contact point, y = phi_1y q_1 + phi_2y q_2"),
    ("v_x", "Real", "output", "continuous", "calculated", None, "m/s", None, None,
     "Velocity of the contact point, x"),
    ("v_y", "Real", "output", "continuous", "calculated", None, "m/s", None, None,
     "Velocity of the contact point, y"),
    ("m_1", "Real", "parameter", "fixed", "exact", 1.0, "kg", 0.0, None, "Modal mass of mode 1 (> 0)"),
    ("m_2", "Real", "parameter", "fixed", "exact", 1.0, "kg", 0.0, None, "Modal mass of mode 2 (> 0)"),
    ("f_1", "Real", "parameter", "fixed", "exact", 0.9, "Hz", 0.0, None,
     "Natural frequency of mode 1 (> 0)"),
    ("f_2", "Real", "parameter", "fixed", "exact", 1.1, "Hz", 0.0, None,
     "Natural frequency of mode 2 (> 0)"),
    ("zeta_1", "Real", "parameter", "fixed", "exact", 0.02, "1", 0.0, None,
     "Modal damping ratio of mode 1 (>= 0)"),
    ("zeta_2", "Real", "parameter", "fixed", "exact", 0.02, "1", 0.0, None,
     "Modal damping ratio of mode 2 (>= 0)"),
    ("phi_1x", "Real", "parameter", "fixed", "exact", 1.0, "1", None, None,
     "Mode shape of mode 1 at the contact, x"),
    ("phi_1y", "Real", "parameter", "fixed", "exact", 1.0, "1", None, None,
     "Mode shape of mode 1 at the contact, y"),
    ("phi_2x", "Real", "parameter", "fixed", "exact", 1.0, "1", None, None,
     "Mode shape of mode 2 at the contact, x"),
    ("phi_2y", "Real", "parameter", "fixed", "exact", -1.0, "1", None, None,
     "Mode shape of mode 2 at the contact, y"),
    ("Q_1", "Real", "parameter", "fixed", "exact", 1.0, "N", 0.0, None,
     "Modal excitation amplitude of mode 1 (>= 0)"),
    ("Q_2", "Real", "parameter", "fixed", "exact", 1.0, "N", 0.0, None,
     "Modal excitation amplitude of mode 2 (>= 0)"),
    ("alpha_1", "Real", "parameter", "fixed", "exact", 0.0, "deg", None, None,
     "Modal excitation phase of mode 1: Q_1 cos(2 pi frequency t + alpha_1)"),
    ("alpha_2", "Real", "parameter", "fixed", "exact", 0.0, "deg", None, None,
     "Modal excitation phase of mode 2"),
    ("frequency", "Real", "parameter", "fixed", "exact", 1.3, "Hz", 0.0, None,
     "Excitation frequency (>= 0)"),
    ("q0_1", "Real", "parameter", "fixed", "exact", 0.0, "m", None, None,
     "Initial modal displacement of mode 1"),
    ("q0_2", "Real", "parameter", "fixed", "exact", 0.0, "m", None, None,
     "Initial modal displacement of mode 2"),
    ("qd0_1", "Real", "parameter", "fixed", "exact", 0.0, "m/s", None, None,
     "Initial modal velocity of mode 1"),
    ("qd0_2", "Real", "parameter", "fixed", "exact", 0.0, "m/s", None, None,
     "Initial modal velocity of mode 2"),
    ("input_hold", "Integer", "parameter", "fixed", "exact", 1, None, 0, 1,
     "Input hold over a step: 1 first-order hold (ramp with the slope of the last two "
     "inputs), 0 zero-order hold"),
]
#: an SSP file's copy is built with its bound values as the defaults (fmu_src/ssp.py)
VARIABLES = with_starts(VARIABLES, _CONFIG.get("start"))
_OUTPUTS = variable_names(VARIABLES, "output")
_PARAMETERS = variable_names(VARIABLES, "parameter")
#: ModelStructure: no direct feedthrough (outputs depend on the state only) ...
OUTPUT_DEPENDENCIES = {name: () for name in _OUTPUTS}
#: ... and the initial outputs on the initial conditions and mode shapes.
INITIAL_DEPENDENCIES = {"x": ("phi_1x", "phi_2x", "q0_1", "q0_2"),
                        "y": ("phi_1y", "phi_2y", "q0_1", "q0_2"),
                        "v_x": ("phi_1x", "phi_2x", "qd0_1", "qd0_2"),
                        "v_y": ("phi_1y", "phi_2y", "qd0_1", "qd0_2")}
# state: z (4), time, previous input (2), previous step, has_previous, initialized, inputs (2), parameters
_STATE_LEN = 4 + 1 + 2 + 1 + 1 + 1 + 2 + len(_PARAMETERS)


def _check_params(v):
    """Raise FrictionInputError naming the first invalid parameter."""
    for name in ("q0_1", "q0_2", "qd0_1", "qd0_2", "phi_1x", "phi_1y", "phi_2x", "phi_2y",
                 "alpha_1", "alpha_2"):
        check_scalar(name, v[name], minimum=None)
    for name in ("m_1", "m_2", "f_1", "f_2"):
        check_scalar(name, v[name], minimum=0.0, strict=True)
    for name in ("zeta_1", "zeta_2", "Q_1", "Q_2", "frequency"):
        check_scalar(name, v[name], minimum=0.0)
    if v["input_hold"] not in (0, 1):
        raise FrictionInputError(f"`input_hold` must be 0 or 1, got {v['input_hold']!r}")


def _propagator_from(v):
    _check_params(v)
    return ModalPropagator(
        [v["m_1"], v["m_2"]], [v["f_1"], v["f_2"]], [v["zeta_1"], v["zeta_2"]],
        [[v["phi_1x"], v["phi_1y"]], [v["phi_2x"], v["phi_2y"]]], [v["Q_1"], v["Q_2"]],
        [v["alpha_1"], v["alpha_2"]], excitation_hz=v["frequency"])


def _check_values(vals):
    """Parameter values of the state ``vals``; StateFormatError unless it is consistent."""
    if len(vals) != _STATE_LEN:
        raise StateFormatError(f"FMU state must hold {_STATE_LEN} values, got {len(vals)}")
    if not finite(*vals):
        raise StateFormatError("FMU state holds a non-finite value")
    prev, has_prev, init = vals[5:8], vals[8], vals[9]
    if has_prev not in (0.0, 1.0) or init not in (0.0, 1.0) or not prev[2] > 0.0:
        raise StateFormatError("FMU state flags must be 0 or 1 and the step > 0")
    values = dict(zip(_PARAMETERS, vals[12:]))
    hold = values["input_hold"]
    if hold != int(hold):
        raise StateFormatError("FMU state: `input_hold` must be an integer")
    values["input_hold"] = int(hold)
    try:
        _check_params(values)
    except FrictionInputError as exc:
        raise StateFormatError(f"FMU state holds an invalid parameter: {exc}") from None
    return values


class ModalOscillator2DOF(SlaveBase):
    """Modal 2DOF oscillator of Yang & Menq (1998), Table 1, as an FMI 2.0 co-simulation slave."""

    description = ("Two-mode structure of Yang & Menq (J. Sound Vib. 1998, Table 1) with harmonic "
                   "modal excitation; exact discretization of the modal equations over each step "
                   "(first-order-hold input), outputs the contact point motion")

    VARIABLES = VARIABLES
    STATE_TAG = _CONFIG["tag"]
    STATE_VERSION = 1
    STATE_FORMATS = {1: _STATE_LEN}
    INPUT_ERROR = FrictionInputError
    _check_state = staticmethod(_check_values)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._prop = None
        self._z = [0.0, 0.0, 0.0, 0.0]      # (q_1, q_2, q_dot_1, q_dot_2)
        self._prev = None          # (f_x, f_y, h) of the last committed step, or None
        self._out = (0.0, 0.0, 0.0, 0.0)

    # ---------------------------------------------------------- life cycle
    def _initialize(self):
        v = self._values
        self._prop = _propagator_from(v)
        self._z = [float(v["q0_1"]), float(v["q0_2"]), float(v["qd0_1"]), float(v["qd0_2"])]
        self._prev = None
        self._initialized = True
        self._out = tuple(float(a) for a in self._prop.contact_motion(self._z))

    def _outputs(self):
        if not self._initialized:
            v = self._values
            try:
                return (v["phi_1x"] * v["q0_1"] + v["phi_2x"] * v["q0_2"],
                        v["phi_1y"] * v["q0_1"] + v["phi_2y"] * v["q0_2"],
                        v["phi_1x"] * v["qd0_1"] + v["phi_2x"] * v["qd0_2"],
                        v["phi_1y"] * v["qd0_1"] + v["phi_2y"] * v["qd0_2"])
            except TypeError:
                return (math.nan,) * 4
        return self._out

    def _step(self, t, h):
        v = self._values
        fx, fy = v["f_x"], v["f_y"]
        prev = self._prev
        if prev is not None and v["input_hold"] == 1:
            ph = prev[2]
            s = ((fx - prev[0]) / ph, (fy - prev[1]) / ph)
        else:
            s = (0.0, 0.0)
        z, out = self._prop.advance(self._z, t, h, (fx, fy), s)
        if not math.isfinite(out[0] + out[1] + out[2] + out[3]):
            return self._nonfinite_input() or "the motion would become non-finite"
        self._z = z
        self._prev = (fx, fy, h)
        self._time = t + h
        self._out = tuple(out)
        return None

    # ----------------------------------------------------------- FMU state
    def _get_fmu_state(self):
        v = self._values
        prev = self._prev if self._prev is not None else (0.0, 0.0, 1.0)
        return (tuple(float(a) for a in self._z) + (float(self._time),) + tuple(float(a) for a in prev)
                + (1.0 if self._prev is not None else 0.0, 1.0 if self._initialized else 0.0,
                   float(v["f_x"]), float(v["f_y"])) + tuple(float(v[n]) for n in _PARAMETERS))

    def _load_state(self, vals):
        values = _check_values(vals)
        z, t, prev, has_prev, init = vals[0:4], vals[4], vals[5:8], vals[8], vals[9]
        values["f_x"], values["f_y"] = vals[10:12]
        prop = None
        if init == 1.0:
            same = self._prop is not None and all(self._values.get(n) == values[n] for n in _PARAMETERS)
            prop = self._prop if same else _propagator_from(values)
        self._z = [float(a) for a in z]
        self._time = t
        self._prev = tuple(prev) if has_prev == 1.0 else None
        self._initialized = init == 1.0
        self._values = values
        self._prop = prop
        if self._initialized:
            self._out = tuple(float(a) for a in prop.contact_motion(self._z))
