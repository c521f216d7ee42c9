"""FMI machinery shared by the frictionfmu slaves (shipped inside each FMU).

``build_fmu.py`` copies this module into each FMU's private package
(``resources/<package>/fmi_common.py``, the package name is unique per FMU
and build) beside that package's copy of pythonfmu's Python part
(``<package>/pythonfmu/``) and ``pythonfmu_refs.py``, which it imports
relatively.  It imports nothing else of the project: only the standard
library.  Imported from ``fmu_src/`` itself (tools, tests) it uses the
installed pythonfmu and the ``pythonfmu_refs.py`` beside it.

Slave base class
----------------
:class:`SlaveBase` is the whole FMI side of a slave: the variable table and
its registration with pythonfmu, the fast ``fmi2GetReal``/``fmi2SetReal``
paths, fixed parameters, the status and log conventions of
``fmi2ExitInitializationMode``/``fmi2DoStep``/``fmi2SetFMUstate`` and the
serialized state format below.  A slave (one module per FMU) declares its
table and state format as class attributes and implements only what is its
own: :meth:`SlaveBase._outputs`, :meth:`~SlaveBase._initialize`,
:meth:`~SlaveBase._step`, :meth:`~SlaveBase._get_fmu_state`,
:meth:`~SlaveBase._load_state` and :meth:`~SlaveBase._check_state`.

FMU state format
----------------
The serialized FMU state is a small versioned record of plain numbers, never
a pickle (state bytes may come from elsewhere)::

    offset  size  content
    0       4     magic  b"FFMU"
    4       8     model tag, ASCII, NUL padded (e.g. b"FC2D\\0\\0\\0\\0")
    12      2     format version, uint16 little-endian
    14      2     n, number of values, uint16 little-endian
    16      8 n   the values, IEEE-754 float64 little-endian
    16+8n   4     CRC-32 (zlib.crc32) of bytes [0, 16 + 8 n), uint32 LE

Decoding checks the length, the magic, the tag, the version, ``n`` and the
checksum, so truncated, padded or corrupted bytes raise
:class:`StateFormatError` and are never loaded; each slave's
``_check_state`` then checks the physics of the values.

pythonfmu 0.7's reference counting
----------------------------------
What the slaves compensate of pythonfmu 0.7's reference counts lives in
``pythonfmu_refs.py`` (shipped beside this module): :class:`SlaveBase` has
its metaclass ``SlaveMeta``.
"""

from __future__ import annotations

import math
import struct
import sys
import zlib
from typing import Dict, Optional, Sequence, Tuple


def _beside(name: str):
    """The module ``name`` of the file ``<name>.py`` beside this one (imported from ``fmu_src/``
    with it on ``sys.path``, or loaded by path as the build tools do)."""
    mod = sys.modules.get(name)
    if mod is None:
        import importlib.util
        import os

        spec = importlib.util.spec_from_file_location(name, os.path.join(os.path.dirname(__file__), f"{name}.py"))
        mod = importlib.util.module_from_spec(spec)
        sys.modules[name] = mod
        spec.loader.exec_module(mod)
    return mod


if __package__:     # inside an FMU's private package: its own copy of pythonfmu
    from .pythonfmu import Boolean, Fmi2Slave, Integer, Real
    from .pythonfmu.enums import Fmi2Causality, Fmi2Initial, Fmi2Status, Fmi2Variability
    from .pythonfmu_refs import SlaveMeta
else:               # imported from fmu_src/ (tools, tests): the installed pythonfmu
    from pythonfmu import Boolean, Fmi2Slave, Integer, Real
    from pythonfmu.enums import Fmi2Causality, Fmi2Initial, Fmi2Status, Fmi2Variability
    SlaveMeta = _beside("pythonfmu_refs").SlaveMeta

__all__ = ["SlaveBase", "StateFormatError", "encode_state", "decode_state", "finite",
           "variable_names", "with_starts", "real", "boolean_output", "step_refusal", "HEADER"]

MAGIC = b"FFMU"
HEADER = struct.Struct("<4s8sHH")
CRC = struct.Struct("<I")

#: pythonfmu variable class and value conversion of each FMI type of the table
_TYPES = {"Real": (Real, float), "Integer": (Integer, int), "Boolean": (Boolean, bool)}


class StateFormatError(ValueError):
    """Serialized FMU state bytes that cannot be loaded (the message says why)."""


# ------------------------------------------------------------ state format
def _tag(tag: str) -> bytes:
    raw = tag.encode("ascii")
    if len(raw) > 8:
        raise ValueError(f"model tag {tag!r} is longer than 8 bytes")
    return raw.ljust(8, b"\0")


def encode_state(tag: str, version: int, values: Sequence[float]) -> bytes:
    """Serialize ``values`` (plain floats) with header and checksum."""
    vals = [float(v) for v in values]
    body = HEADER.pack(MAGIC, _tag(tag), int(version), len(vals)) + struct.pack(f"<{len(vals)}d", *vals)
    return body + CRC.pack(zlib.crc32(body) & 0xFFFFFFFF)


def decode_state(tag: str, versions: dict, data) -> Tuple[int, Tuple[float, ...]]:
    """Parse serialized state bytes.

    Parameters
    ----------
    tag : str
        Expected model tag.
    versions : dict
        ``{version: number_of_values}`` of the formats this model can read.
    data : bytes-like

    Returns
    -------
    (version, values)

    Raises
    ------
    StateFormatError
        If the bytes are not a complete, intact state of this model.
    """
    try:
        data = bytes(data)
    except TypeError:
        raise StateFormatError(f"FMU state must be bytes, got {type(data).__name__}") from None
    if len(data) < HEADER.size + CRC.size:
        raise StateFormatError(f"FMU state is truncated: {len(data)} bytes, "
                               f"at least {HEADER.size + CRC.size} expected")
    magic, mtag, version, n = HEADER.unpack_from(data, 0)
    if magic != MAGIC:
        raise StateFormatError(f"FMU state has a wrong magic number {magic!r} (expected {MAGIC!r})")
    if mtag != _tag(tag):
        other = mtag.rstrip(b"\0").decode("ascii", "replace")
        raise StateFormatError(f"FMU state belongs to model {other!r}, not {tag!r}")
    if version not in versions:
        raise StateFormatError(f"FMU state format version {version} is not supported "
                               f"(supported: {sorted(versions)})")
    if n != versions[version]:
        raise StateFormatError(f"FMU state version {version} must hold {versions[version]} values, got {n}")
    size = HEADER.size + 8 * n + CRC.size
    if len(data) != size:
        what = "truncated" if len(data) < size else "too long"
        raise StateFormatError(f"FMU state is {what}: {len(data)} bytes, {size} expected")
    body = data[:size - CRC.size]
    (crc,) = CRC.unpack_from(data, size - CRC.size)
    if zlib.crc32(body) & 0xFFFFFFFF != crc:
        raise StateFormatError("FMU state is corrupt: checksum mismatch")
    values = struct.unpack_from(f"<{n}d", data, HEADER.size)
    return version, tuple(values)


def finite(*values: float) -> bool:
    """True if every value is a finite float."""
    try:
        return all(math.isfinite(v) for v in values)
    except TypeError:
        return False


# ------------------------------------------------------- communication points
#: doStep's t may be ``TIME_RTOL * max(|time|, h)`` from the FMU time (native/glue.c too; docs/fmu.md)
TIME_RTOL = 1e-9


def step_refusal(time: float, t: float, h: float) -> Optional[str]:
    """Why ``fmi2DoStep(t, h)`` at the FMU time ``time`` [s] breaks the FMI rules, or None."""
    tol = TIME_RTOL * max(abs(time), h)
    if not (math.isfinite(h) and h > 0.0):
        return f"`communicationStepSize` must be > 0 and finite, got {h!r}"
    if not math.isfinite(t):
        return f"`currentCommunicationPoint` must be finite, got {t!r}"
    if not math.isfinite(t + h):
        return (f"the end of the step `currentCommunicationPoint + communicationStepSize` must be "
                f"finite, got {t!r} + {h!r}")
    if not abs(t - time) <= tol:
        return f"`currentCommunicationPoint` must be the FMU time {time!r} (within {tol!r}), got {t!r}"
    return None


# -------------------------------------------------------- variable table
#: variability and initial of a Real row by causality: an input (its start is where the FMU
#: begins), an output (calculated: no start) or a fixed parameter (exact: its start is its default)
_REAL_KINDS = {"input": ("continuous", None), "output": ("continuous", "calculated"),
               "parameter": ("fixed", "exact")}


def real(name: str, causality: str, start: Optional[float], unit: str, description: str,
         vmin: Optional[float] = None, vmax: Optional[float] = None) -> tuple:
    """One Real row of a slave's table (``SlaveBase.VARIABLES``): ``causality`` ``"input"``,
    ``"output"`` (``start`` None) or ``"parameter"``, with ``unit``, bounds ``vmin``, ``vmax``."""
    variability, initial = _REAL_KINDS[causality]
    return (name, "Real", causality, variability, initial, start, unit, vmin, vmax, description)


def boolean_output(name: str, description: str) -> tuple:
    """One Boolean output row of a slave's table (discrete, calculated)."""
    return (name, "Boolean", "output", "discrete", "calculated", None, None, None, None, description)


def variable_names(variables: Sequence[tuple], causality: str) -> Tuple[str, ...]:
    """Names of the variables of ``causality`` in a slave's table, in table order."""
    return tuple(spec[0] for spec in variables if spec[2] == causality)


def with_starts(variables: Sequence[tuple], start: Optional[dict]) -> list:
    """A slave's table with the start values ``start`` (parameter name -> value) in place of its own.

    The FMUs inside the SSP file are variants whose defaults are the file's bound values
    (``fmu_src/ssp.py``): ``build_fmu.py`` passes them in ``_CONFIG["start"]``.  Raises
    ``ValueError`` naming a name that is not a parameter of the table or a value that is not
    a finite number of the variable's type.
    """
    table = [tuple(spec) for spec in variables]
    if not start:
        return table
    parameters = variable_names(table, "parameter")
    for name in sorted(start):
        if name not in parameters:
            raise ValueError(f"`start` must name parameters {parameters}, got {name!r}")
    out = []
    for spec in table:
        if spec[0] in start:
            value = start[spec[0]]
            convert = _TYPES[spec[1]][1]
            if (isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value)
                    or convert(value) != value):
                raise ValueError(f"`start` of `{spec[0]}` must be a finite {spec[1]}, got {value!r}")
            spec = spec[:5] + (convert(value),) + spec[6:]
        out.append(spec)
    return out


class SlaveBase(Fmi2Slave, metaclass=SlaveMeta):
    """FMI 2.0 co-simulation slave with a declared variable table (pythonfmu 0.7).

    Subclasses set ``description`` (pythonfmu's model description; ``author``,
    ``license`` and ``version`` are common) and the class attributes

    ``VARIABLES``
        The table, in value-reference order: ``(name, type, causality,
        variability, initial, start, unit, min, max, description)``; ``type``
        is ``"Real"``, ``"Integer"`` or ``"Boolean"``.  ``build_fmu.py``
        writes ``modelDescription.xml`` from it.
    ``STATE_TAG``, ``STATE_VERSION``, ``STATE_FORMATS``
        The model tag, the version written and ``{version: n_values}`` of
        the versions read (see the module docstring).
    ``INPUT_ERROR``
        The exception class of invalid parameters and inputs (logged and
        re-raised by ``fmi2ExitInitializationMode``).

    ``INPUTS``, ``OUTPUTS`` and ``PARAMETERS`` (names, table order) are
    derived from ``VARIABLES``.  Values of inputs and parameters live in
    ``self._values`` (name -> value); outputs are read from
    :meth:`_outputs`; parameters are fixed after initialization.
    """

    author = "frictionfmu"
    license = "MIT"
    version = "0.1.0"

    VARIABLES: Sequence[tuple] = ()
    INPUTS: Tuple[str, ...] = ()
    OUTPUTS: Tuple[str, ...] = ()
    PARAMETERS: Tuple[str, ...] = ()
    STATE_TAG = ""
    STATE_VERSION = 1
    STATE_FORMATS: Dict[int, int] = {}
    INPUT_ERROR = ValueError

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        cls.INPUTS = variable_names(cls.VARIABLES, "input")
        cls.OUTPUTS = variable_names(cls.VARIABLES, "output")
        cls.PARAMETERS = variable_names(cls.VARIABLES, "parameter")

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        table = self.VARIABLES
        self._values = {spec[0]: spec[5] for spec in table if spec[5] is not None}
        self._convert = {spec[0]: _TYPES[spec[1]][1] for spec in table}
        self._initialized = False
        self._time = 0.0
        for spec in table:
            self.register_variable(self._make_variable(spec))
        # value reference -> index in _outputs() / input name, for the fast paths
        self._fast_get = {i: self.OUTPUTS.index(spec[0]) for i, spec in enumerate(table)
                          if spec[1] == "Real" and spec[2] == "output"}
        self._fast_set = {i: spec[0] for i, spec in enumerate(table)
                          if spec[1] == "Real" and spec[2] == "input"}

    # ------------------------------------------------------------ variables
    def _make_variable(self, spec):
        name, vtype, causality, variability, initial = spec[:5]
        kwargs = dict(causality=getattr(Fmi2Causality, causality),
                      variability=getattr(Fmi2Variability, variability),
                      description=spec[9])
        if initial is not None:
            kwargs["initial"] = getattr(Fmi2Initial, initial)
        if causality == "output":
            k = self.OUTPUTS.index(name)
            kwargs["getter"] = lambda: self._outputs()[k]
        else:
            kwargs["getter"] = lambda: self._values[name]
            kwargs["setter"] = lambda v: self._set(name, v)
        return _TYPES[vtype][0](name, **kwargs)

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
        self._inputs_changed()

    def _set(self, name, value):
        if self._initialized and name in self.PARAMETERS:
            msg = f"`{name}` is a fixed parameter and cannot be set after initialization (got {value!r})"
            self.log(msg, Fmi2Status.error)
            raise self.INPUT_ERROR(msg)
        self._values[name] = self._convert[name](value)
        self._inputs_changed()

    def _inputs_changed(self) -> None:
        """Hook: an input or parameter value was set (drop what was computed from the old ones)."""

    def _nonfinite_input(self) -> Optional[str]:
        """Message naming the first non-finite input, or None."""
        for name in self.INPUTS:
            v = self._values[name]
            if not math.isfinite(v):
                return f"input `{name}` must be finite, got {v!r}"
        return None

    # ---------------------------------------------------------- life cycle
    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        """``fmi2SetupExperiment``: the FMU time starts at ``start_time`` (non-finite: ``fmi2Fatal``)."""
        t0 = float(start_time)
        if not math.isfinite(t0):
            self.log(msg := f"fmi2SetupExperiment: `startTime` must be finite, got {t0!r}", Fmi2Status.error)
            raise ValueError(msg)
        self._time = t0

    def exit_initialization_mode(self):
        try:
            self._initialize()
        except self.INPUT_ERROR as exc:
            self.log(f"exitInitializationMode: invalid parameter: {exc}", Fmi2Status.error)
            raise

    def do_step(self, current_time, step_size):
        """``fmi2DoStep``: True if committed; False (``fmi2Discard``, logged) if refused (:func:`step_refusal`)."""
        try:
            t, h = float(current_time), float(step_size)
            reason = step_refusal(self._time, t, h)
            if reason is None:
                reason = "the FMU is not initialized" if not self._initialized else self._step(t, h)
            if reason is None:
                return True
            self.log(f"doStep rejected: {reason}; the state is unchanged", Fmi2Status.error)
            return False
        except Exception as exc:  # pythonfmu would report fmi2Fatal without the message
            self.log(f"doStep failed: {type(exc).__name__}: {exc}", Fmi2Status.fatal)
            raise

    # --------------------------------------------------------- the model's
    def _outputs(self) -> tuple:
        """The outputs in ``OUTPUTS`` order at the current inputs."""
        raise NotImplementedError

    def _initialize(self) -> None:
        """``fmi2ExitInitializationMode``: validate (raise ``INPUT_ERROR``) and commit the start."""
        raise NotImplementedError

    def _step(self, t: float, h: float) -> Optional[str]:
        """Commit a step ``[t, t + h]`` (valid: :func:`step_refusal`) and the time ``t + h``; None, or why not."""
        raise NotImplementedError

    def _get_fmu_state(self) -> tuple:
        """The whole state as plain floats (``STATE_FORMATS[STATE_VERSION]`` of them)."""
        raise NotImplementedError

    def _load_state(self, vals: tuple) -> None:
        """Restore the state ``vals``: validate first (raise ``ValueError``), then change the slave."""
        raise NotImplementedError

    @staticmethod
    def _check_state(vals: tuple) -> None:
        """Raise :class:`StateFormatError` unless ``vals`` is a consistent state."""
        raise NotImplementedError

    @staticmethod
    def _upgrade_state(version: int, vals: tuple) -> tuple:
        """The values of an older format ``version`` in the current format (default: as read)."""
        return vals

    # ----------------------------------------------------------- FMU state
    def _set_fmu_state(self, state):
        try:
            self._load_state(tuple(float(x) for x in state))
        except (TypeError, ValueError) as exc:
            self.log(f"fmi2SetFMUstate rejected: {exc}", Fmi2Status.error)
            raise

    # pythonfmu 0.7 calls these two on the class (unbound): an exception becomes fmi2Fatal with
    # its message in the log
    @classmethod
    def _fmu_state_to_bytes(cls, state):
        return encode_state(cls.STATE_TAG, cls.STATE_VERSION, state)

    @classmethod
    def _fmu_state_from_bytes(cls, data):
        try:
            version, vals = decode_state(cls.STATE_TAG, cls.STATE_FORMATS, data)
            vals = cls._upgrade_state(version, vals)
            cls._check_state(vals)
        except ValueError as exc:
            raise StateFormatError(f"fmi2DeSerializeFMUstate rejected the bytes: {exc}") from None
        return vals
