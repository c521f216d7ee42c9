"""FMI 2.0 co-simulation slave ``ModalOscillator2DOF`` (pythonfmu 0.7).

A thin adapter of :class:`oscillator.discretize.ModalPropagator` (the exact
discretization of the linear modal equations) to FMI; no physics lives
here.  ``build_fmu.py`` sets ``_CONFIG``, inlines the bootstrap at the marker
below and ships the library in a private package.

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

import importlib  # noqa: E402

import numpy as np  # noqa: E402

_pf = importlib.import_module(_PKG + ".pythonfmu")
_enums = importlib.import_module(_PKG + ".pythonfmu.enums")
_common = importlib.import_module(_PKG + ".fmi_common")
_disc = importlib.import_module(_PKG + ".oscillator.discretize")
_validation = importlib.import_module(_PKG + ".contact._validation")

Fmi2Slave = _pf.Fmi2Slave
Fmi2Status = _enums.Fmi2Status
FrictionInputError = _validation.FrictionInputError

_STATE_VERSION = 1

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
_NAMES = [v[0] for v in VARIABLES]
_INPUTS = ("f_x", "f_y")
_OUTPUTS = ("x", "y", "v_x", "v_y")
_PARAMETERS = tuple(n for n in _NAMES if n not in _INPUTS + _OUTPUTS)
#: ModelStructure: no direct feedthrough (outputs depend on the state only) ...
OUTPUT_DEPENDENCIES = {name: () for name in _OUTPUTS}
#: ... and the initial outputs on the initial conditions and mode shapes.
INITIAL_DEPENDENCIES = {"x": ("phi_1x", "phi_2x", "q0_1", "q0_2"),
                        "y": ("phi_1y", "phi_2y", "q0_1", "q0_2"),
                        "v_x": ("phi_1x", "phi_2x", "qd0_1", "qd0_2"),
                        "v_y": ("phi_1y", "phi_2y", "qd0_1", "qd0_2")}
# state: z (4), time, previous input (2), previous step, has_previous, initialized, inputs (2), parameters
_STATE_LEN = 4 + 1 + 2 + 1 + 1 + 1 + 2 + len(_PARAMETERS)


class ModalOscillator2DOF(Fmi2Slave):
    """Modal 2DOF oscillator of Yang & Menq (1998), Table 1, as an FMI 2.0 co-simulation slave."""

    author = "frictionfmu"
    description = ("Two-mode structure of Yang & Menq (J. Sound Vib. 1998, Table 1) with harmonic "
                   "modal excitation; exact discretization of the modal equations over each step "
                   "(first-order-hold input), outputs the contact point motion")
    license = "MIT"
    version = "0.1.0"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        # pythonfmu 0.7 releases one reference too many to the objects involved
        # each time a Python exception reaches it (fmi2Fatal): pin them
        _common.pin(self)
        _common.pin(self.log_queue)
        self._values = {spec[0]: spec[5] for spec in VARIABLES if spec[5] is not None}
        self._initialized = False
        self._time = 0.0
        self._prop = None
        self._z = [0.0, 0.0, 0.0, 0.0]      # (q_1, q_2, q_dot_1, q_dot_2)
        self._prev = None          # (f_x, f_y, h) of the last committed step, or None
        self._out = (0.0, 0.0, 0.0, 0.0)
        for spec in VARIABLES:
            self.register_variable(self._make_variable(spec))
        self._fast_get = {i: _OUTPUTS.index(v[0]) for i, v in enumerate(VARIABLES) if v[2] == "output"}
        self._fast_set = {i: v[0] for i, v in enumerate(VARIABLES) if v[2] == "input"}

    def _make_variable(self, spec):
        name, vtype, causality, variability, initial = spec[:5]
        cls = getattr(_pf, vtype)
        kwargs = dict(causality=getattr(_enums.Fmi2Causality, causality),
                      variability=getattr(_enums.Fmi2Variability, variability),
                      description=spec[9])
        if initial is not None:
            kwargs["initial"] = getattr(_enums.Fmi2Initial, initial)
        if causality == "output":
            k = _OUTPUTS.index(name)
            kwargs["getter"] = lambda: self._outputs()[k]
        else:
            kwargs["getter"] = lambda: self._values[name]
            kwargs["setter"] = lambda v: self._set(name, v)
        return cls(name, **kwargs)

    # fast paths of pythonfmu's get_real / set_real for outputs and inputs
    def get_real(self, vrs):
        fast = self._fast_get
        try:
            idx = [fast[vr] for vr in vrs]
        except KeyError:
            return super().get_real(vrs)
        out = self._outputs()
        return [out[i] for i in idx]

    def set_real(self, vrs, values):
        fast = self._fast_set
        try:
            names = [fast[vr] for vr in vrs]
        except KeyError:
            return super().set_real(vrs, values)
        vals = self._values
        for name, x in zip(names, values):
            vals[name] = float(x)

    def _set(self, name, value):
        if name in _PARAMETERS and self._initialized:
            msg = f"`{name}` is a fixed parameter and cannot be set after initialization (got {value!r})"
            self.log(msg, Fmi2Status.error)
            raise FrictionInputError(msg)
        self._values[name] = int(value) if name == "input_hold" else float(value)

    # ---------------------------------------------------------- life cycle
    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        self._time = float(start_time)

    def _build(self, v):
        return _propagator_from(v)

    def exit_initialization_mode(self):
        v = self._values
        try:
            self._prop = self._build(v)
        except FrictionInputError as exc:
            self.log(f"exitInitializationMode: invalid parameter: {exc}", Fmi2Status.error)
            raise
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

    def do_step(self, current_time, step_size):
        try:
            h = float(step_size)
            t = float(current_time)
            v = self._values
            fx, fy = v["f_x"], v["f_y"]
            ok = self._initialized and 0.0 < h < math.inf
            if ok:
                prev = self._prev
                if prev is not None and v["input_hold"] == 1:
                    ph = prev[2]
                    s = ((fx - prev[0]) / ph, (fy - prev[1]) / ph)
                else:
                    s = (0.0, 0.0)
                z, out = self._prop.advance(self._z, t, h, (fx, fy), s)
                ok = math.isfinite(out[0] + out[1] + out[2] + out[3] + t)
            if not ok:
                self.log(f"doStep rejected: {self._reason(t, h)}; the state is unchanged",
                         Fmi2Status.error)
                return False
            self._z = z
            self._prev = (fx, fy, h)
            self._time = t + h
            self._out = tuple(out)
            return True
        except Exception as exc:  # pythonfmu would report fmi2Fatal without the message
            self.log(f"doStep failed: {type(exc).__name__}: {exc}", Fmi2Status.fatal)
            raise

    def _reason(self, t, h):
        """Why a step is refused (the message of the log)."""
        if not (math.isfinite(h) and h > 0.0):
            return f"`communicationStepSize` must be > 0 and finite, got {h!r}"
        if not self._initialized:
            return "the FMU is not initialized"
        if not math.isfinite(t):
            return f"`currentCommunicationPoint` must be finite, got {t!r}"
        for name in _INPUTS:
            if not math.isfinite(self._values[name]):
                return f"input `{name}` must be finite, got {self._values[name]!r}"
        return "the motion would become non-finite"

    # ----------------------------------------------------------- FMU state
    def _get_fmu_state(self):
        v = self._values
        prev = self._prev if self._prev is not None else (0.0, 0.0, 1.0)
        return (tuple(float(a) for a in self._z) + (float(self._time),) + tuple(float(a) for a in prev)
                + (1.0 if self._prev is not None else 0.0, 1.0 if self._initialized else 0.0,
                   float(v["f_x"]), float(v["f_y"])) + tuple(float(v[n]) for n in _PARAMETERS))

    def _unpack(self, vals):
        values = _check_values(vals)
        z, t, prev, has_prev, init = vals[0:4], vals[4], vals[5:8], vals[8], vals[9]
        values["f_x"], values["f_y"] = vals[10:12]
        prop = None
        if init == 1.0:
            same = self._prop is not None and all(self._values.get(n) == values[n] for n in _PARAMETERS)
            prop = self._prop if same else self._build(values)
        return z, t, (tuple(prev) if has_prev == 1.0 else None), init == 1.0, values, prop

    def _set_fmu_state(self, state):
        try:
            z, t, prev, init, values, prop = self._unpack(tuple(float(x) for x in state))
        except (TypeError, ValueError) as exc:
            self.log(f"fmi2SetFMUstate rejected: {exc}", Fmi2Status.error)
            raise
        self._z = [float(a) for a in z]
        self._time = t
        self._prev = prev
        self._initialized = init
        self._values = values
        self._prop = prop
        if init:
            self._out = tuple(float(a) for a in prop.contact_motion(self._z))

    # pythonfmu 0.7 calls these two on the class (unbound), so they are static;
    # an exception becomes fmi2Fatal with its message in the log.
    @staticmethod
    def _fmu_state_to_bytes(state):
        return _common.encode_state(_CONFIG["tag"], _STATE_VERSION, state)

    @staticmethod
    def _fmu_state_from_bytes(data):
        try:
            _, vals = _common.decode_state(_CONFIG["tag"], {_STATE_VERSION: _STATE_LEN}, data)
            _check_values(vals)
        except ValueError as exc:
            raise _common.StateFormatError(f"fmi2DeSerializeFMUstate rejected the bytes: {exc}") from None
        return vals


def _check_params(v):
    """Raise FrictionInputError naming the first invalid parameter."""
    check = _validation.check_scalar
    for name in ("q0_1", "q0_2", "qd0_1", "qd0_2", "phi_1x", "phi_1y", "phi_2x", "phi_2y",
                 "alpha_1", "alpha_2"):
        check(name, v[name], minimum=None)
    for name in ("m_1", "m_2", "f_1", "f_2"):
        check(name, v[name], minimum=0.0, strict=True)
    for name in ("zeta_1", "zeta_2", "Q_1", "Q_2", "frequency"):
        check(name, v[name], minimum=0.0)
    if v["input_hold"] not in (0, 1):
        raise FrictionInputError(f"`input_hold` must be 0 or 1, got {v['input_hold']!r}")


def _propagator_from(v):
    _check_params(v)
    return _disc.ModalPropagator(
        [v["m_1"], v["m_2"]], [v["f_1"], v["f_2"]], [v["zeta_1"], v["zeta_2"]],
        [[v["phi_1x"], v["phi_1y"]], [v["phi_2x"], v["phi_2y"]]], [v["Q_1"], v["Q_2"]],
        [v["alpha_1"], v["alpha_2"]], excitation_hz=v["frequency"])


def _check_values(vals):
    """Raise StateFormatError unless ``vals`` is a consistent state (see ``_get_fmu_state``)."""
    if len(vals) != _STATE_LEN:
        raise _common.StateFormatError(f"FMU state must hold {_STATE_LEN} values, got {len(vals)}")
    if not _common.finite(*vals):
        raise _common.StateFormatError("FMU state holds a non-finite value")
    prev, has_prev, init = vals[5:8], vals[8], vals[9]
    if has_prev not in (0.0, 1.0) or init not in (0.0, 1.0) or not prev[2] > 0.0:
        raise _common.StateFormatError("FMU state flags must be 0 or 1 and the step > 0")
    values = dict(zip(_PARAMETERS, vals[12:]))
    hold = values["input_hold"]
    if hold != int(hold):
        raise _common.StateFormatError("FMU state: `input_hold` must be an integer")
    values["input_hold"] = int(hold)
    try:
        _check_params(values)
    except FrictionInputError as exc:
        raise _common.StateFormatError(f"FMU state holds an invalid parameter: {exc}") from None
    return values


_common.pin(ModalOscillator2DOF)  # see __init__: the state (de)serializers are called on the class
