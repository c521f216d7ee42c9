"""FMI 2.0 co-simulation slave ``ModalOscillator3D`` (pythonfmu 0.7): Table 1's 2DOF in three directions.

The structure of ``ModalOscillator2DOF`` with a normal direction at the
contact: the mode shapes have ``z`` components (``phi_1z``, ``phi_2z``;
defaults 0.4, -0.3: the example model ``table1_3d.json``), the force on the
structure has ``f_z`` and the motion ``z``, ``v_z``; connect it to
``FrictionContact3D`` (``x, y, z -> u_x, u_y, u_z``, ``f_x, f_y, f_z`` back).

No physics lives here.  The modal equations are propagated exactly by the
library's :class:`oscillator.model.discretize.ModalPropagator` in modal
coordinates (mode shapes the identity, so its "force" is the modal force and
its "motion" the modal coordinates): the input ``f`` enters as the modal force
``p_r = phi_r . f`` (the first-order hold ramps ``f``, hence ``p``, linearly:
the same exact step), and the contact point moves as ``u = sum_r phi_r q_r``.
The step, the holds, the initial conditions and the state follow
``modaloscillator2dof.py`` (docs/fmu.md).
"""

import math

_CONFIG = dict(package="", tag="MO3D")  # set by build_fmu.py
_PKG = _CONFIG["package"]

# @BOOTSTRAP@

_pkg = _load_private_package()  # noqa: F821 - defined by the inlined bootstrap

from contact.validation import FrictionInputError, check_scalar  # noqa: E402
from fmi_common import SlaveBase, StateFormatError, finite, variable_names, with_starts  # noqa: E402
from oscillator.model.discretize import ModalPropagator  # noqa: E402

_DIRS = ("x", "y", "z")


def _real(name, causality, start, unit, description, vmin=None):
    if causality in ("input", "output"):
        return (name, "Real", causality, "continuous", None if causality == "input" else "calculated",
                start, unit, vmin, None, description)
    return (name, "Real", "parameter", "fixed", "exact", start, unit, vmin, None, description)


_SHAPES = {"1x": 1.0, "1y": 1.0, "1z": 0.4, "2x": 1.0, "2y": -1.0, "2z": -0.3}
# name, type, causality, variability, initial, start, unit, min, max, description
VARIABLES = (
    [_real(f"f_{d}", "input", 0.0, "N", f"Contact force on the structure at the contact point, {d}")
     for d in _DIRS]
    + [_real(d, "output", None, "m", f"Displacement of the contact point, {d} = phi_1{d} q_1 + phi_2{d} q_2")
       for d in _DIRS]
    + [_real(f"v_{d}", "output", None, "m/s", f"Velocity of the contact point, {d}") for d in _DIRS]
    + [_real(f"m_{r}", "parameter", 1.0, "kg", f"Modal mass of mode {r} (> 0)", 0.0) for r in (1, 2)]
    + [_real(f"f_{r}", "parameter", f, "Hz", f"Natural frequency of mode {r} (> 0)", 0.0)
       for r, f in ((1, 0.9), (2, 1.1))]
    + [_real(f"zeta_{r}", "parameter", 0.02, "1", f"Modal damping ratio of mode {r} (>= 0)", 0.0)
       for r in (1, 2)]
    + [_real(f"phi_{k}", "parameter", v, "1", f"Mode shape of mode {k[0]} at the contact, {k[1]}"
             + (" (normal: > 0 presses the contact)" if k[1] == "z" else "")) for k, v in _SHAPES.items()]
    + [_real(f"Q_{r}", "parameter", 1.0, "N", f"Modal excitation amplitude of mode {r} (>= 0)", 0.0)
       for r in (1, 2)]
    + [("alpha_1", "Real", "parameter", "fixed", "exact", 0.0, "deg", None, None,
        "Modal excitation phase of mode 1: Q_1 cos(2 pi frequency t + alpha_1)"),
       ("alpha_2", "Real", "parameter", "fixed", "exact", 0.0, "deg", None, None,
        "Modal excitation phase of mode 2"),
       _real("frequency", "parameter", 1.3, "Hz", "Excitation frequency (>= 0)", 0.0),
       _real("f_static_z", "parameter", 0.0, "N",
             "Constant force on the structure at the contact, z, added to f_z: the static load that "
             "balances the contact preload (set it to the contact's n0 to make u = 0 the static "
             "equilibrium, as oscillator.time_integrate_contacts)")]
    + [_real(f"q0_{r}", "parameter", 0.0, "m", f"Initial modal displacement of mode {r}") for r in (1, 2)]
    + [_real(f"qd0_{r}", "parameter", 0.0, "m/s", f"Initial modal velocity of mode {r}") for r in (1, 2)]
    + [("input_hold", "Integer", "parameter", "fixed", "exact", 1, None, 0, 1,
        "Input hold over a step: 1 first-order hold (ramp with the slope of the last two "
        "inputs), 0 zero-order hold")])
#: an SSP file's copy is built with its bound values as the defaults (fmu_src/ssp.py)
VARIABLES = with_starts(VARIABLES, _CONFIG.get("start"))
_INPUTS = variable_names(VARIABLES, "input")
_OUTPUTS = variable_names(VARIABLES, "output")
_PARAMETERS = variable_names(VARIABLES, "parameter")
#: ModelStructure: no direct feedthrough (outputs depend on the state only) ...
OUTPUT_DEPENDENCIES = {name: () for name in _OUTPUTS}
#: ... and the initial outputs on the initial conditions and mode shapes.
INITIAL_DEPENDENCIES = {
    **{d: (f"phi_1{d}", f"phi_2{d}", "q0_1", "q0_2") for d in _DIRS},
    **{f"v_{d}": (f"phi_1{d}", f"phi_2{d}", "qd0_1", "qd0_2") for d in _DIRS}}
# state: z (4), time, previous input (3) and step, has_previous, initialized, inputs (3), parameters
_STATE_LEN = 4 + 1 + 4 + 1 + 1 + 3 + len(_PARAMETERS)


def _check_params(v):
    """Raise FrictionInputError naming the first invalid parameter."""
    for name in ("q0_1", "q0_2", "qd0_1", "qd0_2", *(f"phi_{k}" for k in _SHAPES), "alpha_1", "alpha_2",
                 "f_static_z"):
        check_scalar(name, v[name], minimum=None)
    for name in ("m_1", "m_2", "f_1", "f_2"):
        check_scalar(name, v[name], minimum=0.0, strict=True)
    for name in ("zeta_1", "zeta_2", "Q_1", "Q_2", "frequency"):
        check_scalar(name, v[name], minimum=0.0)
    if v["input_hold"] not in (0, 1):
        raise FrictionInputError(f"`input_hold` must be 0 or 1, got {v['input_hold']!r}")


def _propagator_from(v):
    """The modal-coordinate propagator (mode shapes the identity) and the mode shapes ``((phi_1), (phi_2))``."""
    _check_params(v)
    prop = ModalPropagator([v["m_1"], v["m_2"]], [v["f_1"], v["f_2"]], [v["zeta_1"], v["zeta_2"]],
                           [[1.0, 0.0], [0.0, 1.0]], [v["Q_1"], v["Q_2"]], [v["alpha_1"], v["alpha_2"]],
                           excitation_hz=v["frequency"])
    phi = tuple(tuple(float(v[f"phi_{r}{d}"]) for d in _DIRS) for r in (1, 2))
    return prop, phi


def _modal(phi, f):
    """Modal forces ``p_r = phi_r . f`` of a force ``f`` (3) at the contact."""
    return (phi[0][0] * f[0] + phi[0][1] * f[1] + phi[0][2] * f[2],
            phi[1][0] * f[0] + phi[1][1] * f[1] + phi[1][2] * f[2])


def _motion(phi, q):
    """``(x, y, z, v_x, v_y, v_z)`` from the modal ``(q_1, q_2, qd_1, qd_2)``."""
    return tuple(phi[0][i] * q[0] + phi[1][i] * q[1] for i in range(3)) + tuple(
        phi[0][i] * q[2] + phi[1][i] * q[3] for i in range(3))


def _check_values(vals):
    """Parameter values of the state ``vals``; StateFormatError unless it is consistent."""
    if len(vals) != _STATE_LEN:
        raise StateFormatError(f"FMU state must hold {_STATE_LEN} values, got {len(vals)}")
    if not finite(*vals):
        raise StateFormatError("FMU state holds a non-finite value")
    prev, has_prev, init = vals[5:9], vals[9], vals[10]
    if has_prev not in (0.0, 1.0) or init not in (0.0, 1.0) or not prev[3] > 0.0:
        raise StateFormatError("FMU state flags must be 0 or 1 and the step > 0")
    values = dict(zip(_PARAMETERS, vals[14:]))
    hold = values["input_hold"]
    if hold != int(hold):
        raise StateFormatError("FMU state: `input_hold` must be an integer")
    values["input_hold"] = int(hold)
    try:
        _check_params(values)
    except FrictionInputError as exc:
        raise StateFormatError(f"FMU state holds an invalid parameter: {exc}") from None
    return values


class ModalOscillator3D(SlaveBase):
    """Table 1's modal 2DOF with normal mode-shape components, as an FMI 2.0 co-simulation slave."""

    description = ("Two-mode structure of Yang & Menq (J. Sound Vib. 1998, Table 1) with normal "
                   "components of the mode shapes at the contact (3D contact); harmonic modal "
                   "excitation; exact discretization of the modal equations over each step "
                   "(first-order-hold input), outputs the contact point motion in x, y, z")

    VARIABLES = VARIABLES
    STATE_TAG = _CONFIG["tag"]
    STATE_VERSION = 1
    STATE_FORMATS = {1: _STATE_LEN}
    INPUT_ERROR = FrictionInputError
    _check_state = staticmethod(_check_values)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._prop = None
        self._phi = None
        self._z = [0.0, 0.0, 0.0, 0.0]      # (q_1, q_2, q_dot_1, q_dot_2)
        self._prev = None          # (f_x, f_y, f_z, h) of the last committed step, or None
        self._out = (0.0,) * 6

    def _initialize(self):
        v = self._values
        self._prop, self._phi = _propagator_from(v)
        self._z = [float(v["q0_1"]), float(v["q0_2"]), float(v["qd0_1"]), float(v["qd0_2"])]
        self._prev = None
        self._initialized = True
        self._out = _motion(self._phi, self._z)

    def _outputs(self):
        if not self._initialized:
            v = self._values
            try:
                phi = tuple(tuple(float(v[f"phi_{r}{d}"]) for d in _DIRS) for r in (1, 2))
                return _motion(phi, [float(v[n]) for n in ("q0_1", "q0_2", "qd0_1", "qd0_2")])
            except (TypeError, ValueError):
                return (math.nan,) * 6
        return self._out

    def _step(self, t, h):
        v = self._values
        f = (v["f_x"], v["f_y"], v["f_z"])
        prev = self._prev
        if prev is not None and v["input_hold"] == 1:
            ph = prev[3]
            s = _modal(self._phi, [(f[i] - prev[i]) / ph for i in range(3)])
        else:
            s = (0.0, 0.0)
        z, q = self._prop.advance(self._z, t, h, _modal(self._phi, (f[0], f[1], f[2] + v["f_static_z"])), s)
        out = _motion(self._phi, q)
        if not math.isfinite(sum(out)):
            return self._nonfinite_input() or "the motion would become non-finite"
        self._z = z
        self._prev = (*f, h)
        self._time = t + h
        self._out = out
        return None

    def _get_fmu_state(self):
        v = self._values
        prev = self._prev if self._prev is not None else (0.0, 0.0, 0.0, 1.0)
        return (tuple(float(a) for a in self._z) + (float(self._time),) + tuple(float(a) for a in prev)
                + (1.0 if self._prev is not None else 0.0, 1.0 if self._initialized else 0.0)
                + tuple(float(v[n]) for n in _INPUTS) + tuple(float(v[n]) for n in _PARAMETERS))

    def _load_state(self, vals):
        values = _check_values(vals)
        z, t, prev, has_prev, init = vals[0:4], vals[4], vals[5:9], vals[9], vals[10]
        values.update(zip(_INPUTS, vals[11:14]))
        prop, phi = None, None
        if init == 1.0:
            prop, phi = _propagator_from(values)
        self._z = [float(a) for a in z]
        self._time = t
        self._prev = tuple(prev) if has_prev == 1.0 else None
        self._initialized = init == 1.0
        self._values = values
        self._prop, self._phi = prop, phi
