"""The kernel-contact slave base of ``FrictionContact2D`` and ``FrictionContact3D`` (shipped inside the FMUs).

Both contact slaves run one straight input segment per evaluation through
four step kernels of the library (``contact._law_step_kernels``,
``contact._law3d_step_kernels``: the very kernels the native build compiles),
with the same buffers, the same direct feedthrough and the same state
layout.  :class:`ContactSlave` is that one code path; a slave module sets
its kernels, buffer lengths and names as class attributes and writes only
its messages (what a kernel's error code means with its values).

Buffers (layouts: the kernel modules)
    ``_aux`` derived contact data (``SETUP``), ``_st`` the committed state
    (``ST_LEN`` values: the committed input ``u[:COMMITTED_INPUTS]``,
    then force, energy and the kernel's flags), ``_u`` the kernel inputs
    of the last evaluation (``KERNEL_INPUTS``), ``_out`` its outputs
    (``len(OUTPUTS)`` values) followed by the state a commit takes.
Direct feedthrough
    ``fmi2GetReal`` after ``fmi2SetReal`` evaluates the segment from the
    committed input to the current one (``EVAL``) once and caches the
    outputs (:meth:`ContactSlave._inputs_changed` drops them);
    ``fmi2DoStep`` commits that evaluation (:meth:`ContactSlave._commit`).
FMU state
    ``_st`` (``ST_LEN``), the values of ``KERNEL_INPUTS`` (3), of
    ``STATE_PARAMETERS``, then initialized (0/1), the time [s], ``f0_x``,
    ``f0_y`` [N] (docs/fmu.md, "FMU state").

The build ships this module beside ``fmi_common.py`` in the FMU's private
package (``fmu_src/shipping.py``: the slaves import it).
"""

from __future__ import annotations

import math
from operator import itemgetter
from typing import Callable, Dict, NamedTuple, Optional, Tuple

import numpy as np

from contact.validation import FrictionInputError

if __package__:     # inside an FMU's private package
    from .fmi_common import SlaveBase, StateFormatError, boolean_output, finite, real
else:               # imported from fmu_src/ (tools, tests)
    from fmi_common import SlaveBase, StateFormatError, boolean_output, finite, real

__all__ = ["ContactSlave", "StepKernels", "displacement_inputs", "force_outputs", "friction_outputs",
           "stiffness_parameters", "friction_coefficient", "initial_force_parameters"]

#: the tangential directions, which both contacts have
_TANGENTIAL = ("x", "y")


# ------------------------------------------------------------------ variable table
# The rows both contact slaves have (the 3D contact adds its normal direction between them):
# each written once here, with the words that differ as arguments.
def displacement_inputs() -> list:
    """``u_x``, ``u_y`` [m]: the tangential inputs."""
    return [real(f"u_{d}", "input", 0.0, "m", f"Relative displacement of the moving body, {d} (straight line "
                 f"between communication points)") for d in _TANGENTIAL]


def force_outputs(ground_force: str) -> list:
    """``f_x``, ``f_y`` [N]: the tangential force on the moving body, minus ``ground_force``."""
    return [real(f"f_{d}", "output", None, "N", f"Contact force on the moving body, {d} (minus {ground_force})")
            for d in _TANGENTIAL]


def friction_outputs(slips: str, slip_position: str) -> list:
    """``slipping`` (the contact ``slips``), ``dissipated_energy`` [J], ``w_x``, ``w_y`` [m] (``slip_position``)."""
    return ([boolean_output("slipping", f"True if the contact {slips}"),
             real("dissipated_energy", "output", None, "J", "Energy dissipated by friction since the start", 0.0)]
            + [real(f"w_{d}", "output", None, "m", f"Slip position of the contact point, {d} ({slip_position})")
               for d in _TANGENTIAL])


def stiffness_parameters(k: str, kind: str) -> list:
    """``{k}_xx``, ``{k}_xy``, ``{k}_yy`` [N/m]: the ``kind`` (tangential) stiffness matrix."""
    rule = f"{k} symmetric positive definite: {k}_xx > 0, {k}_xx {k}_yy > {k}_xy^2"
    return [real(f"{k}_xx", "parameter", 20.0, "N/m", f"{kind} stiffness {k}_xx ({rule})", 0.0),
            real(f"{k}_xy", "parameter", 0.0, "N/m", f"{kind} stiffness {k}_xy = {k}_yx"),
            real(f"{k}_yy", "parameter", 20.0, "N/m", f"{kind} stiffness {k}_yy", 0.0)]


def friction_coefficient(note: str = "") -> tuple:
    """``mu``, the friction coefficient (its description ends with ``note``)."""
    return real("mu", "parameter", 0.5, "1", f"Friction coefficient (>= 0){note}", 0.0)


def initial_force_parameters(force: str, rule: str) -> list:
    """``f0_x``, ``f0_y`` [N]: the initial ``force`` on the moving body (default 0), bound by ``rule``."""
    return [real(f"f0_{d}", "parameter", 0.0, "N", f"Initial {force} on the moving body at the end of "
                 f"initialization, {d} (default 0: relaxed); {rule}") for d in _TANGENTIAL]


class StepKernels(NamedTuple):
    """The four step kernels of a contact, their buffer lengths and error tables (a kernel module's
    interface: ``contact._law_step_kernels``, ``contact._law3d_step_kernels``)."""

    setup: Callable
    initial: Callable
    evaluate: Callable
    state_check: Callable
    aux_len: int
    st_len: int
    out_len: int
    setup_errors: dict
    initial_errors: dict


_isfinite = math.isfinite

#: the ``EVAL`` kernels loaded in this process (:meth:`ContactSlave._load_kernels`)
_LOADED = set()


class ContactSlave(SlaveBase):
    """FMI 2.0 slave of a contact stepped by the library's step kernels (one segment per evaluation).

    Subclasses set, besides :class:`~fmi_common.SlaveBase`'s attributes
    (``STATE_FORMATS`` excepted: it is derived, see ``OLDER_STATE_FORMATS``):

    ``KERNELS``
        A :class:`StepKernels`, which sets the class attributes
        ``SETUP``, ``INITIAL``, ``EVAL``, ``STATE_CHECK``: the kernels
        ``setup(par, aux) -> code``, ``initial(aux, u, f0x, f0y, out) ->
        code``, ``eval(aux, st, u, out) -> code`` and ``state_check(aux,
        st, ...) -> code`` (0: valid), each a ``staticmethod`` (a Numba
        dispatcher binds like a function); ``AUX_LEN``, ``ST_LEN``,
        ``OUT_LEN``: their buffer lengths; ``SETUP_ERRORS``,
        ``INITIAL_ERRORS``: ``{code: (variable, rule)}`` of the kernels.
    ``SETUP_PARAMETERS``
        The names of ``par`` of ``SETUP``, in its order.
    ``KERNEL_INPUTS``, ``COMMITTED_INPUTS``
        The names of the kernels' ``u`` (3) and how many of them the
        committed state begins with.
    ``STATE_PARAMETERS``, ``STATE_NAMES``, ``STATE_FLAGS``
        The parameters the state holds after ``KERNEL_INPUTS``, what each
        state value is (for messages; their number is that of the format
        ``STATE_VERSION``) and the indices of the state's flags besides
        initialized (0 or 1).
    ``OLDER_STATE_FORMATS``
        ``{version: n_values}`` of the older formats still read (default
        none); ``STATE_FORMATS`` is these and ``STATE_VERSION``'s.
    ``WARM_PARAMETERS``
        A valid ``par`` with which :meth:`_load_kernels` runs each kernel once.
    ``NONNEGATIVE_INPUT``
        The index in ``KERNEL_INPUTS`` of an input that must be >= 0 (None: none).

    and the static method :meth:`_as_outputs`, the outputs tuple of a kernel's ``out``.
    """

    KERNELS: Optional[StepKernels] = None
    OLDER_STATE_FORMATS: Dict[int, int] = {}
    SETUP: Callable = None
    INITIAL: Callable = None
    EVAL: Callable = None
    STATE_CHECK: Callable = None
    AUX_LEN = ST_LEN = OUT_LEN = 0
    SETUP_ERRORS: dict = {}
    INITIAL_ERRORS: dict = {}
    SETUP_PARAMETERS: Tuple[str, ...] = ()
    KERNEL_INPUTS: Tuple[str, ...] = ()
    COMMITTED_INPUTS = 0
    STATE_PARAMETERS: Tuple[str, ...] = ()
    STATE_NAMES: Tuple[str, ...] = ()
    STATE_FLAGS: Tuple[int, ...] = ()
    WARM_PARAMETERS: Tuple[float, ...] = ()
    NONNEGATIVE_INPUT: Optional[int] = None
    INPUT_ERROR = FrictionInputError
    #: the outputs while no evaluation is possible (NaN, the Booleans False); set per subclass
    NAN_OUTPUTS: tuple = ()

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        k = cls.KERNELS
        if k is not None:
            cls.SETUP, cls.INITIAL = staticmethod(k.setup), staticmethod(k.initial)
            cls.EVAL, cls.STATE_CHECK = staticmethod(k.evaluate), staticmethod(k.state_check)
            cls.AUX_LEN, cls.ST_LEN, cls.OUT_LEN = k.aux_len, k.st_len, k.out_len
            cls.SETUP_ERRORS, cls.INITIAL_ERRORS = k.setup_errors, k.initial_errors
        cls.STATE_FORMATS = {**cls.OLDER_STATE_FORMATS, cls.STATE_VERSION: len(cls.STATE_NAMES)}
        types = {spec[0]: spec[1] for spec in cls.VARIABLES}
        cls.NAN_OUTPUTS = tuple(False if types[name] == "Boolean" else math.nan for name in cls.OUTPUTS)
        if cls.KERNEL_INPUTS:
            cls._kernel_inputs = staticmethod(itemgetter(*cls.KERNEL_INPUTS))   # values -> u (tuple)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._aux = np.zeros(self.AUX_LEN)   # derived contact data (SETUP)
        self._st = np.zeros(self.ST_LEN)     # the committed state
        self._u = np.zeros(3)                # inputs of the last evaluation (KERNEL_INPUTS)
        self._out = np.zeros(self.OUT_LEN)   # its outputs, then the state a commit takes
        self._cache = None                   # outputs at the current inputs (tuple) or None
        self._code = 0                       # EVAL's error code for them (SETUP_ERRORS)
        self._pending = False                # _u/_out hold an evaluation that doStep commits

    def _inputs_changed(self):
        self._cache = None
        self._code = 0
        self._pending = False

    # ------------------------------------------------------------ kernels
    @classmethod
    def _load_kernels(cls) -> None:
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
        if cls.EVAL in _LOADED:
            return
        import sys
        _LOADED.add(cls.EVAL)
        block = "scipy.linalg" not in sys.modules and "numba.np.arraymath" not in sys.modules
        if block:
            sys.modules["scipy.linalg"] = None
        try:
            aux, st, u, out = np.zeros(cls.AUX_LEN), np.zeros(cls.ST_LEN), np.zeros(3), np.zeros(cls.OUT_LEN)
            cls.SETUP(np.array(cls.WARM_PARAMETERS), aux)
            cls.INITIAL(aux, u, 0.0, 0.0, out)
            cls.EVAL(aux, st, u, out)
            cls._state_check(aux, st, dict(zip(cls.KERNEL_INPUTS, (1.0,) * 3)))
        finally:
            if block and sys.modules.get("scipy.linalg", 0) is None:
                del sys.modules["scipy.linalg"]

    @classmethod
    def _parameters(cls, v) -> np.ndarray:
        """``par`` of ``SETUP`` from the values ``v``."""
        return np.array([v[name] for name in cls.SETUP_PARAMETERS], dtype=float)

    @classmethod
    def _setup(cls, v, aux) -> None:
        """Validate the contact parameters of ``v`` and write ``aux`` (``SETUP``).

        Raises ``FrictionInputError`` naming the first invalid parameter.
        """
        cls._load_kernels()
        code = cls.SETUP(cls._parameters(v), aux)
        if code:
            var, rule = cls.SETUP_ERRORS[code]
            got = ", ".join(f"{name}={v[name]!r}" for name in cls.SETUP_PARAMETERS)
            raise FrictionInputError(f"`{var}` {rule}, got {got}")

    @classmethod
    def _initial(cls, v, aux, out) -> None:
        """The state committed at the end of initialization into ``out`` (``INITIAL``).

        The force on the ground ``-(f0_x, f0_y)`` at the input ``u`` of ``v``;
        raises ``FrictionInputError`` naming ``f0_x`` / ``f0_y`` if they are not
        finite, or saying why the kernel refused them (:meth:`_initial_error`).
        """
        f0x, f0y = v["f0_x"], v["f0_y"]
        code = cls.INITIAL(aux, np.array([v[name] for name in cls.KERNEL_INPUTS], dtype=float),
                           float(f0x), float(f0y), out)
        if code in (1, 2):
            name = cls.INITIAL_ERRORS[code][0]
            raise FrictionInputError(f"`{name}` must be finite, got {v[name]!r}")
        if code:
            raise FrictionInputError(cls._initial_error(code, v, out))

    @staticmethod
    def _as_outputs(o) -> tuple:
        """The outputs tuple (``OUTPUTS`` order, the Booleans as ``bool``) from a kernel's ``out``
        (list of floats)."""
        raise NotImplementedError

    @classmethod
    def _initial_outputs(cls, v) -> tuple:
        """Outputs in initialization mode: those of the state ``_initial`` would commit (NaN if invalid)."""
        cls._load_kernels()
        aux, out = np.zeros(cls.AUX_LEN), np.zeros(cls.OUT_LEN)
        if not cls._initial_setup(v, aux):
            return cls.NAN_OUTPUTS
        try:
            cls._initial(v, aux, out)
        except FrictionInputError:
            return cls.NAN_OUTPUTS
        return cls._as_outputs(out.tolist())

    @classmethod
    def _check_state(cls, vals) -> None:
        """Raise StateFormatError unless ``vals`` is a consistent state (see the module docstring).

        Checked (issue 13; the same rules as the native ``check_state``): every value finite, the
        current inputs included; the flags 0 or 1; for an initialized state, the parameters as
        ``fmi2ExitInitializationMode`` checks them (``SETUP``) and the committed state against
        them (``STATE_CHECK``).
        """
        n = cls.STATE_FORMATS[cls.STATE_VERSION]
        if len(vals) != n:
            raise StateFormatError(f"FMU state must hold {n} values, got {len(vals)}")
        if not finite(*vals):
            bad = [name for name, x in zip(cls.STATE_NAMES, vals) if not finite(x)]
            raise StateFormatError(f"FMU state holds a non-finite value: {', '.join(bad)}")
        init = vals[-4]
        if any(vals[i] not in (0.0, 1.0) for i in cls.STATE_FLAGS) or init not in (0.0, 1.0):
            raise StateFormatError("FMU state flags must be 0 or 1")
        if init == 1.0:
            v = cls._state_values(vals)
            aux = np.zeros(cls.AUX_LEN)
            try:
                cls._setup(v, aux)
            except FrictionInputError as exc:
                raise StateFormatError(f"FMU state holds an invalid parameter: {exc}") from None
            code = cls._state_check(aux, np.array(vals[:cls.ST_LEN], dtype=float), v)
            if code:
                var, rule = cls.SETUP_ERRORS[code]
                raise StateFormatError(f"FMU state is inconsistent: `{var}` {rule} ({cls._state_context(vals)})")

    @classmethod
    def _state_values(cls, vals) -> dict:
        """The inputs and parameters of the state ``vals`` (name -> value)."""
        names = cls.KERNEL_INPUTS + cls.STATE_PARAMETERS
        return dict(zip(names, vals[cls.ST_LEN:cls.ST_LEN + len(names)]))

    # ------------------------------------------------ the slave's own part
    @classmethod
    def _initial_setup(cls, v, aux) -> bool:
        """Initialization mode: write ``aux`` for the initial outputs; False: they are NaN."""
        raise NotImplementedError

    @classmethod
    def _initial_error(cls, code: int, v: dict, out) -> str:
        """Why ``INITIAL`` refused the start (its code > 2, with ``out`` as it left it)."""
        raise NotImplementedError

    @classmethod
    def _state_check(cls, aux, st, v) -> int:
        """``STATE_CHECK`` of the committed state ``st`` with the state's values ``v``."""
        raise NotImplementedError

    @classmethod
    def _state_context(cls, vals) -> str:
        """The values an inconsistent state's message shows."""
        raise NotImplementedError

    def _step_context(self) -> str:
        """The values the message of a refused step shows."""
        raise NotImplementedError

    def _bad_input(self) -> Optional[str]:
        """Why the current inputs cannot be evaluated (one is not finite, or negative where it must
        be >= 0), or None."""
        bad = self._nonfinite_input()
        i = self.NONNEGATIVE_INPUT
        if bad is None and i is not None and self._values[self.KERNEL_INPUTS[i]] < 0.0:
            name = self.KERNEL_INPUTS[i]
            bad = f"input `{name}` must be >= 0, got {self._values[name]!r}"
        return bad

    # ---------------------------------------------------------- life cycle
    def _initialize(self):
        v = self._values
        self._setup(v, self._aux)
        for name in self.INPUTS:
            if not math.isfinite(v[name]):
                raise FrictionInputError(f"`{name}` must be finite, got {v[name]!r}")
        out = np.zeros(self.OUT_LEN)
        self._initial(v, self._aux, out)
        self._out[:] = out
        self._u[:] = self._kernel_inputs(v)
        self._commit()
        self._initialized = True

    def _commit(self):
        """The evaluation in ``_u``/``_out`` becomes the committed state."""
        n = self.COMMITTED_INPUTS
        st, u = self._st, self._u
        st[0] = u[0]
        st[1] = u[1]
        if n == 3:
            st[2] = u[2]
        st[n:] = self._out[len(self.OUTPUTS):]
        self._pending = False

    def _step(self, t, h):
        out = self._outputs()
        if out[0] != out[0]:        # NaN: a non-finite or invalid input, or a step that cannot be represented
            return self._bad_input() or self._step_error()
        if self._pending:
            self._commit()
        self._time = t + h
        return None

    def _step_error(self):
        """Why ``EVAL`` refused the current inputs (its code, with the values)."""
        if not self._code:
            return "the outputs would be non-finite"
        var, rule = self.SETUP_ERRORS[self._code]
        return f"`{var}` {rule} ({self._step_context()})"

    # ------------------------------------------------------------- outputs
    def _outputs(self):
        out = self._cache
        if out is not None:
            return out
        v = self._values
        if not self._initialized:
            self._cache = out = self._initial_outputs(v)    # the state exitInitializationMode would commit
            return out
        u = self._kernel_inputs(v)
        i = self.NONNEGATIVE_INPUT
        if not (_isfinite(u[0]) and _isfinite(u[1]) and _isfinite(u[2])) or (i is not None and u[i] < 0.0):
            out = self.NAN_OUTPUTS      # _bad_input says why (the parameters among u are finite once initialized)
        else:
            # one straight segment from the committed input (EVAL: the library's segment
            # kernels, energy, flags, slip position)
            buf = self._u
            buf[0] = u[0]
            buf[1] = u[1]
            buf[2] = u[2]
            self._code = self.EVAL(self._aux, self._st, buf, self._out)
            out = self._as_outputs(self._out.tolist())
            self._pending = self._code == 0
        self._cache = out
        return out

    # ----------------------------------------------------------- FMU state
    def _get_fmu_state(self):
        v = self._values
        return (*self._st.tolist(), *(v[name] for name in self.KERNEL_INPUTS),
                *(v[name] for name in self.STATE_PARAMETERS), 1.0 if self._initialized else 0.0,
                float(self._time), v["f0_x"], v["f0_y"])

    def _load_state(self, vals):
        self._check_state(vals)
        init, t, f0x, f0y = vals[-4:]
        values = dict(self._values)
        values.update(self._state_values(vals))
        values.update(f0_x=f0x, f0_y=f0y)
        if init != 0.0:
            self._setup(values, self._aux)        # valid: checked by _check_state
        self._values = values
        self._initialized = init != 0.0
        self._st[:] = vals[:self.ST_LEN]
        self._inputs_changed()
        self._time = t
