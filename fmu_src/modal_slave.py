"""The modal-oscillator slave base of ``ModalOscillator2DOF`` and ``ModalOscillator3D`` (shipped inside the FMUs).

Both oscillators are Table 1's two modes of Yang & Menq (1998) driven by the
contact force at one point (2 or 3 directions) and the harmonic modal
excitation, propagated exactly over each step by the library's
``oscillator.model.discretize.ModalPropagator``.  :class:`ModalSlave` is
their one code path: the modal parameters and their checks, the input hold
(``input_hold``: 1 first-order hold, the ramp through the current input with
the slope of the last two committed inputs, zero slope at the first step;
0 zero-order hold), the step, and the state.  A slave module sets the
table and supplies its model: :meth:`ModalSlave._make_model`,
:meth:`~ModalSlave._motion`, :meth:`~ModalSlave._advance` and
:meth:`~ModalSlave._initial_outputs`.

FMU state (version 1, ``n`` inputs)
    ``z`` (4: ``q_1, q_2, q_dot_1, q_dot_2``), time [s], the previous
    inputs (``n``) and step [s] (``0, ..., 1`` if none), has_previous
    (0/1), initialized (0/1), the inputs (``n``), the parameters in table
    order (``input_hold`` as a float).

The build ships this module beside ``fmi_common.py`` in the FMU's private
package (``fmu_src/shipping.py``: the slaves import it).
"""

from __future__ import annotations

import math
from operator import itemgetter
from typing import Tuple

from contact.validation import FrictionInputError, check_scalar

if __package__:     # inside an FMU's private package
    from .fmi_common import SlaveBase, StateFormatError, finite, real
else:               # imported from fmu_src/ (tools, tests)
    from fmi_common import SlaveBase, StateFormatError, finite, real

__all__ = ["ModalSlave", "modal_variables", "modal_initial_dependencies"]

#: the modes (Table 1 of Yang & Menq 1998), their natural frequencies [Hz] ...
_MODES = (1, 2)
_NATURAL_HZ = (0.9, 1.1)
#: ... and the default mode shapes at the contact by direction (x, y: Table 1; z: the example
#: model table1_3d.json), one value a mode
_SHAPES = {"x": (1.0, 1.0), "y": (1.0, -1.0), "z": (0.4, -0.3)}
#: what the description of a direction's mode shapes adds
_SHAPE_NOTES = {"z": " (normal: > 0 presses the contact)"}


def modal_variables(dirs: Tuple[str, ...], extra_parameters: Tuple[tuple, ...] = ()) -> list:
    """The table (``SlaveBase.VARIABLES``) of the two-mode structure at a contact in the directions ``dirs``.

    The force at the contact in (inputs ``f_<d>`` [N]), its motion out (``<d>`` [m], ``v_<d>``
    [m/s]), the modal parameters of each mode ``r`` (``m_r``, ``f_r``, ``zeta_r``, the mode shapes
    ``phi_r<d>``, ``Q_r``, ``alpha_r``), ``frequency``, then ``extra_parameters`` (rows), the
    initial conditions ``q0_r``, ``qd0_r`` and ``input_hold``.
    """
    motion = {d: " + ".join(f"phi_{r}{d} q_{r}" for r in _MODES) for d in dirs}
    return (
        [real(f"f_{d}", "input", 0.0, "N", f"Contact force on the structure at the contact point, {d}") for d in dirs]
        + [real(d, "output", None, "m", f"Displacement of the contact point, {d} = {motion[d]}") for d in dirs]
        + [real(f"v_{d}", "output", None, "m/s", f"Velocity of the contact point, {d}") for d in dirs]
        + [real(f"m_{r}", "parameter", 1.0, "kg", f"Modal mass of mode {r} (> 0)", 0.0) for r in _MODES]
        + [real(f"f_{r}", "parameter", hz, "Hz", f"Natural frequency of mode {r} (> 0)", 0.0)
           for r, hz in zip(_MODES, _NATURAL_HZ)]
        + [real(f"zeta_{r}", "parameter", 0.02, "1", f"Modal damping ratio of mode {r} (>= 0)", 0.0) for r in _MODES]
        + [real(f"phi_{r}{d}", "parameter", _SHAPES[d][i], "1",
                f"Mode shape of mode {r} at the contact, {d}{_SHAPE_NOTES.get(d, '')}")
           for i, r in enumerate(_MODES) for d in dirs]
        + [real(f"Q_{r}", "parameter", 1.0, "N", f"Modal excitation amplitude of mode {r} (>= 0)", 0.0)
           for r in _MODES]
        + [real(f"alpha_{r}", "parameter", 0.0, "deg", f"Modal excitation phase of mode {r}"
                + (": Q_1 cos(2 pi frequency t + alpha_1)" if r == 1 else "")) for r in _MODES]
        + [real("frequency", "parameter", 1.3, "Hz", "Excitation frequency (>= 0)", 0.0), *extra_parameters]
        + [real(f"q0_{r}", "parameter", 0.0, "m", f"Initial modal displacement of mode {r}") for r in _MODES]
        + [real(f"qd0_{r}", "parameter", 0.0, "m/s", f"Initial modal velocity of mode {r}") for r in _MODES]
        + [("input_hold", "Integer", "parameter", "fixed", "exact", 1, None, 0, 1,
            "Input hold over a step: 1 first-order hold (ramp with the slope of the last two "
            "inputs), 0 zero-order hold")])


def modal_initial_dependencies(dirs: Tuple[str, ...]) -> dict:
    """ModelStructure's initial unknowns of :func:`modal_variables`' outputs: the motion on the
    initial conditions and the mode shapes."""
    return {f"{kind}{d}": (*(f"phi_{r}{d}" for r in _MODES), *(f"{z}_{r}" for r in _MODES))
            for kind, z in (("", "q0"), ("v_", "qd0")) for d in dirs}

#: the modal initial conditions, ``z`` at the start
_Z0 = ("q0_1", "q0_2", "qd0_1", "qd0_2")


def _slope2(f, prev, h):
    """The slope [N/s] from the previous input ``prev[:2]`` to ``f`` over the step ``h`` [s]."""
    return ((f[0] - prev[0]) / h, (f[1] - prev[1]) / h)


def _slope3(f, prev, h):
    """:func:`_slope2` in three directions."""
    return ((f[0] - prev[0]) / h, (f[1] - prev[1]) / h, (f[2] - prev[2]) / h)


#: the first-order hold's slope by the number of inputs (written out: the step's hot path)
_SLOPES = {2: _slope2, 3: _slope3}


class ModalSlave(SlaveBase):
    """FMI 2.0 slave of the two-mode structure of Table 1, stepped exactly (no direct feedthrough).

    Subclasses set ``VARIABLES`` (inputs: the force at the contact; outputs:
    its motion; parameters: at least Table 1's modal data ``m_r``, ``f_r``,
    ``zeta_r``, ``Q_r``, ``alpha_r``, ``frequency``, the initial conditions
    ``q0_r``, ``qd0_r`` and ``input_hold``) and ``FREE_PARAMETERS``, the
    parameters that may take any finite value (the others are checked by
    their rule here).
    """

    STATE_VERSION = 1
    INPUT_ERROR = FrictionInputError
    FREE_PARAMETERS: Tuple[str, ...] = ()

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        n = len(cls.INPUTS)
        # z (4), time, previous input (n) and step, has_previous, initialized, inputs (n), parameters
        cls.STATE_FORMATS = {1: 4 + 1 + n + 1 + 1 + 1 + n + len(cls.PARAMETERS)}
        if n in _SLOPES:
            cls._input_values = staticmethod(itemgetter(*cls.INPUTS))     # values -> the inputs (tuple)
            cls._slope = staticmethod(_SLOPES[n])

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._model = None                  # what _make_model made of the parameters
        self._z = [0.0, 0.0, 0.0, 0.0]      # (q_1, q_2, q_dot_1, q_dot_2)
        self._prev = None                   # (inputs..., h) of the last committed step, or None
        self._out = (0.0,) * len(self.OUTPUTS)

    # ------------------------------------------------------------ parameters
    @classmethod
    def _check_params(cls, v) -> None:
        """Raise FrictionInputError naming the first invalid parameter."""
        for name in cls.FREE_PARAMETERS:
            check_scalar(name, v[name], minimum=None)
        for name in ("m_1", "m_2", "f_1", "f_2"):
            check_scalar(name, v[name], minimum=0.0, strict=True)
        for name in ("zeta_1", "zeta_2", "Q_1", "Q_2", "frequency"):
            check_scalar(name, v[name], minimum=0.0)
        if v["input_hold"] not in (0, 1):
            raise FrictionInputError(f"`input_hold` must be 0 or 1, got {v['input_hold']!r}")

    @classmethod
    def _model_from(cls, v):
        """The checked parameters ``v`` made into the slave's model (:meth:`_make_model`)."""
        cls._check_params(v)
        return cls._make_model(v)

    @classmethod
    def _check_state(cls, vals) -> dict:
        """Parameter values of the state ``vals``; StateFormatError unless it is consistent."""
        n, size = len(cls.INPUTS), cls.STATE_FORMATS[1]
        if len(vals) != size:
            raise StateFormatError(f"FMU state must hold {size} values, got {len(vals)}")
        if not finite(*vals):
            raise StateFormatError("FMU state holds a non-finite value")
        prev, has_prev, init = vals[5:6 + n], vals[6 + n], vals[7 + n]
        if has_prev not in (0.0, 1.0) or init not in (0.0, 1.0) or not prev[n] > 0.0:
            raise StateFormatError("FMU state flags must be 0 or 1 and the step > 0")
        values = dict(zip(cls.PARAMETERS, vals[8 + 2 * n:]))
        hold = values["input_hold"]
        if hold != int(hold):
            raise StateFormatError("FMU state: `input_hold` must be an integer")
        values["input_hold"] = int(hold)
        try:
            cls._check_params(values)
        except FrictionInputError as exc:
            raise StateFormatError(f"FMU state holds an invalid parameter: {exc}") from None
        return values

    # ------------------------------------------------ the slave's own part
    @classmethod
    def _make_model(cls, v):
        """The model of the valid parameters ``v`` (a propagator, with what else the slave needs)."""
        raise NotImplementedError

    @staticmethod
    def _motion(model, z) -> tuple:
        """The outputs (floats, ``OUTPUTS`` order) at the modal state ``z``."""
        raise NotImplementedError

    def _advance(self, z, t: float, h: float, f: tuple, df) -> tuple:
        """``(z, outputs)`` after the exact step ``[t, t + h]`` from ``z``, the input ``f`` at ``t``
        ramped with the slope ``df`` [N/s] (None: held constant)."""
        raise NotImplementedError

    @staticmethod
    def _initial_outputs(v) -> tuple:
        """Outputs in initialization mode, from the initial conditions (NaN if they are not numbers)."""
        raise NotImplementedError

    # ---------------------------------------------------------- life cycle
    def _initialize(self):
        v = self._values
        self._model = self._model_from(v)
        self._z = [float(v[name]) for name in _Z0]
        self._prev = None
        self._initialized = True
        self._out = self._motion(self._model, self._z)

    def _outputs(self):
        if not self._initialized:
            return self._initial_outputs(self._values)
        return self._out

    def _step(self, t, h):
        v = self._values
        f = self._input_values(v)
        prev = self._prev
        df = None
        if prev is not None and v["input_hold"] == 1:
            df = self._slope(f, prev, prev[-1])
        z, out = self._advance(self._z, t, h, f, df)
        if not math.isfinite(sum(out)):
            return self._nonfinite_input() or "the motion would become non-finite"
        self._z = z
        self._prev = (*f, h)
        self._time = t + h
        self._out = tuple(out)
        return None

    # ----------------------------------------------------------- FMU state
    def _get_fmu_state(self):
        v = self._values
        prev = self._prev if self._prev is not None else (0.0,) * len(self.INPUTS) + (1.0,)
        return (tuple(float(a) for a in self._z) + (float(self._time),) + tuple(float(a) for a in prev)
                + (1.0 if self._prev is not None else 0.0, 1.0 if self._initialized else 0.0)
                + tuple(float(v[name]) for name in self.INPUTS)
                + tuple(float(v[name]) for name in self.PARAMETERS))

    def _load_state(self, vals):
        values = self._check_state(vals)
        n = len(self.INPUTS)
        z, t, prev, has_prev, init = vals[0:4], vals[4], vals[5:6 + n], vals[6 + n], vals[7 + n]
        values.update(zip(self.INPUTS, vals[8 + n:8 + 2 * n]))
        model = None
        if init == 1.0:
            same = self._model is not None and all(self._values.get(k) == values[k] for k in self.PARAMETERS)
            model = self._model if same else self._model_from(values)
        self._z = [float(a) for a in z]
        self._time = t
        self._prev = tuple(prev) if has_prev == 1.0 else None
        self._initialized = init == 1.0
        self._values = values
        self._model = model
        if self._initialized:
            self._out = self._motion(model, self._z)
