"""FMI 2.0 co-simulation slave ``FrictionContact2D`` (pythonfmu 0.7).

A thin adapter of the contact library (``contact.law`` and its Numba kernels
``path_iso`` / ``path_aniso``) to FMI; no physics lives here.  ``build_fmu.py``
turns this file into the FMU's slave module: it sets ``_CONFIG``, inlines the
bootstrap of ``_bootstrap.py`` at the marker below, and ships the library in
a private package (``_CONFIG["package"]``).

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

import importlib  # noqa: E402

import numpy as np  # noqa: E402

_pf = importlib.import_module(_PKG + ".pythonfmu")
_enums = importlib.import_module(_PKG + ".pythonfmu.enums")
_common = importlib.import_module(_PKG + ".fmi_common")
_law = importlib.import_module(_PKG + ".contact.law")
_kernels = importlib.import_module(_PKG + ".contact._kernels")
_validation = importlib.import_module(_PKG + ".contact._validation")

Fmi2Slave = _pf.Fmi2Slave
Fmi2Status = _enums.Fmi2Status
FrictionInputError = _validation.FrictionInputError

_NL_INPUT = bool(_CONFIG["normal_load_input"])
#: serialized state: version 2 = 18 values (version 1, 16 values without ``f0_x``,
#: ``f0_y``, is still read, with ``f0 = 0``: the relaxed start of those builds)
_STATE_VERSION = 2
_STATE_LEN = 18
_STATE_FORMATS = {1: 16, 2: 18}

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
_INPUTS = ("u_x", "u_y", "normal_load") if _NL_INPUT else ("u_x", "u_y")
#: parameters that define the contact (a state restore rebuilds it if one differs)
_CONTACT_PARAMETERS = ("k_xx", "k_xy", "k_yy", "mu") + (() if _NL_INPUT else ("normal_load",))
_PARAMETERS = _CONTACT_PARAMETERS + ("f0_x", "f0_y")
_OUTPUTS = ("f_x", "f_y", "slipping", "dissipated_energy", "w_x", "w_y")
#: ModelStructure: every output depends on the current inputs (direct feedthrough) ...
OUTPUT_DEPENDENCIES = {name: _INPUTS for name in _OUTPUTS}
#: ... and, in initialization mode (FMI 2.0: the knowns are the inputs and the variables with
#: initial="exact", i.e. the parameters), the force, slipping and energy on the initial force,
#: the slip limit and (anisotropic return mapping) k; w also on u.
_INIT_KNOWNS = ("k_xx", "k_xy", "k_yy", "mu", "normal_load", "f0_x", "f0_y")
INITIAL_DEPENDENCIES = {"f_x": _INIT_KNOWNS, "f_y": _INIT_KNOWNS, "slipping": _INIT_KNOWNS,
                        "dissipated_energy": _INIT_KNOWNS,
                        "w_x": ("u_x",) + _INIT_KNOWNS, "w_y": ("u_y",) + _INIT_KNOWNS}



_LOADED = set()


def _load_kernel(isotropic):
    """Load (from Numba's cache, or compile) the kernel before the first step (once per process).

    Numba's first compilation in a process imports ``numba.np.arraymath``,
    which probes for BLAS by importing ``scipy.linalg``: 0.3-0.4 s, and it
    loads scipy's own OpenBLAS and libgfortran into the host.  The kernels
    need no BLAS, so while this FMU is the first to initialize Numba the
    probe is answered "no BLAS" (``scipy.linalg`` briefly marked absent in
    ``sys.modules``); Numba then uses its plain loop for ``np.convolve``
    and ``np.correlate``, and nothing else changes.  A host that has
    imported ``scipy.linalg`` or initialized Numba already is not touched.
    """
    import sys
    if isotropic in _LOADED:
        return
    _LOADED.add(isotropic)
    block = "scipy.linalg" not in sys.modules and "numba.np.arraymath" not in sys.modules
    if block:
        sys.modules["scipy.linalg"] = None
    try:
        st = np.zeros(5)
        args = (np.zeros((1, 2)), np.ones(1), st, np.zeros((1, 2)), np.zeros(1), np.zeros(1),
                np.zeros(1, dtype=np.uint8))
        if isotropic:
            _kernels.segment_iso(0.0, 0.0, 0.0, 0.0, 1.0, 1.0)
        else:
            _kernels.path_aniso(args[0], np.eye(2), args[1], 1, *args[2:])
    finally:
        if block and sys.modules.get("scipy.linalg", 0) is None:
            del sys.modules["scipy.linalg"]


class FrictionContact2D(Fmi2Slave):
    """2D stick-slip friction contact (Yang & Menq 1998) as an FMI 2.0 co-simulation slave."""

    author = "frictionfmu"
    description = ("2D stick-slip friction contact (Yang & Menq, J. Sound Vib. 1998): elastic "
                   "element in series with a Coulomb point; exact response to straight-line "
                   "input segments; outputs are the force on the moving body")
    license = "MIT"
    version = "0.1.0"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        # pythonfmu 0.7 releases one reference too many to the objects involved
        # each time a Python exception reaches it (fmi2Fatal): pin them
        _common.pin(self)
        _common.pin(self.log_queue)
        self._values = {}
        for spec in VARIABLES:
            self._values[spec[0]] = spec[5]
        self._initialized = False
        self._time = 0.0
        self._contact = None
        self._st = (0.0,) * 5           # committed (u_x, u_y, f_x, f_y, energy), f on the ground
        self._slipping = False          # the committed segment slipped
        self._F = 0.0                   # slip limit of the committed segment
        self._cache = None              # outputs at the current inputs (tuple) or None
        self._pending = None            # (state array, slipping, F) to commit, or None
        self._trial = np.zeros(5)
        self._u1 = np.zeros((1, 2))
        self._F1 = np.zeros(1)
        self._f1 = np.zeros((1, 2))
        self._sl1 = np.zeros(1)
        self._e1 = np.zeros(1)
        self._s1 = np.zeros(1, dtype=np.uint8)
        for i, spec in enumerate(VARIABLES):
            self.register_variable(self._make_variable(spec, i))
        self._fast_get = {}
        self._fast_set = {}
        for i, spec in enumerate(VARIABLES):
            if spec[1] == "Real" and spec[2] == "output":
                self._fast_get[i] = _OUTPUTS.index(spec[0])
            elif spec[1] == "Real" and spec[2] == "input":
                self._fast_set[i] = spec[0]

    # ------------------------------------------------------------ variables
    def _make_variable(self, spec, index):
        name, vtype, causality, variability, initial, start = spec[:6]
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
        self._cache = None
        self._pending = None

    def _set(self, name, value):
        if name in _PARAMETERS and self._initialized:
            msg = (f"`{name}` is a fixed parameter and cannot be set after initialization "
                   f"(got {value!r})")
            self.log(msg, Fmi2Status.error)
            raise FrictionInputError(msg)
        self._values[name] = float(value)
        self._cache = None
        self._pending = None

    # ---------------------------------------------------------- life cycle
    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        self._time = float(start_time)

    def exit_initialization_mode(self):
        try:
            c = self._build_contact()
            for name in _INPUTS:
                v = self._values[name]
                if not math.isfinite(v):
                    raise FrictionInputError(f"`{name}` must be finite, got {v!r}")
            # load the kernel now that k is known (Numba's one-time start-up: 0.3 s warm, a
            # few seconds cold), so that the first step is as fast as the others
            st, slipping, F = _initial_state(self._values, c)
        except FrictionInputError as exc:
            self.log(f"exitInitializationMode: invalid parameter: {exc}", Fmi2Status.error)
            raise
        self._contact = c
        self._st = st
        self._slipping = slipping
        self._F = F
        self._initialized = True
        self._cache = None
        self._pending = None

    def _build_contact(self):
        return _contact_from(self._values)

    @property
    def _contact(self):
        return self.__dict__.get("_contact_obj")

    @_contact.setter
    def _contact(self, c):
        self.__dict__["_contact_obj"] = c
        self._kinv = None if c is None else tuple(float(x) for x in c._kinv.ravel())
        self._iso = None if c is None else bool(c.isotropic)
        self._k = None if c is None else float(c.k[0, 0])
        self._mu = None if c is None else float(c.mu)
        self._slip_limit = None if c is None else float(c.mu * c.normal_load)

    def _load(self):
        return self._values["normal_load"] if _NL_INPUT else self._contact.normal_load

    def do_step(self, current_time, step_size):
        try:
            h = float(step_size)
            if not (math.isfinite(h) and h > 0.0):
                self.log(f"doStep rejected: `communicationStepSize` must be > 0 and finite, got "
                         f"{h!r}; the state is unchanged", Fmi2Status.error)
                return False
            if not self._initialized:
                self.log("doStep rejected: the FMU is not initialized", Fmi2Status.error)
                return False
            out = self._outputs()
            if out[0] != out[0]:        # NaN: a non-finite or invalid input
                self.log(f"doStep rejected: {self._bad_input() or 'the outputs would be non-finite'}; "
                         f"the state is unchanged",
                         Fmi2Status.error)
                return False
            if self._pending is not None:
                st, slipping, F = self._pending
                self._st = st
                self._slipping = slipping
                self._F = F
                self._pending = None
            self._time = float(current_time) + h
            return True
        except Exception as exc:  # pythonfmu would report fmi2Fatal without the message
            self.log(f"doStep failed: {type(exc).__name__}: {exc}", Fmi2Status.fatal)
            raise

    def _bad_input(self):
        for name in _INPUTS:
            v = self._values[name]
            if not math.isfinite(v):
                return f"input `{name}` must be finite, got {v!r}"
        if _NL_INPUT and self._values["normal_load"] < 0.0:
            return f"input `normal_load` must be >= 0, got {self._values['normal_load']!r}"
        return None

    # ------------------------------------------------------------- outputs
    def _outputs(self):
        out = self._cache
        if out is not None:
            return out
        v = self._values
        ux, uy = v["u_x"], v["u_y"]
        if not self._initialized:
            out = _initial_outputs(v)             # the state exitInitializationMode would commit
        elif not math.isfinite(ux + uy) or (_NL_INPUT and self._bad_input() is not None):
            nan = math.nan
            out = (nan, nan, False, nan, nan, nan)
        else:
            F = self._mu * v["normal_load"] if _NL_INPUT else self._slip_limit
            st = self._st
            if ux == st[0] and uy == st[1] and F == self._F:
                f0, f1, e, slipping = st[2], st[3], st[4], self._slipping
            elif self._iso:
                # one straight segment, exact (the update of path_iso, scalar entry point)
                f0, f1, sl = _kernels.segment_iso(st[2], st[3], ux - st[0], uy - st[1], self._k, F)
                e = st[4] + F * sl
                slipping = sl > 0.0
                self._pending = ((ux, uy, f0, f1, e), slipping, F)
            else:
                c = self._contact
                tr = self._trial
                tr[:] = st
                self._u1[0, 0] = ux
                self._u1[0, 1] = uy
                self._F1[0] = F
                _kernels.path_aniso(self._u1, c.k, self._F1, c.substeps, tr, self._f1,
                                    self._sl1, self._e1, self._s1)
                f0, f1, e = float(tr[2]), float(tr[3]), float(tr[4])
                slipping = bool(self._s1[0])
                self._pending = ((ux, uy, f0, f1, e), slipping, F)
            # slip position w = u - k^-1 f (Contact2D.slip_position, inlined for speed)
            ki = self._kinv
            f0, f1 = float(f0), float(f1)
            out = (-f0, -f1, slipping, float(e), ux - (ki[0] * f0 + ki[1] * f1),
                   uy - (ki[2] * f0 + ki[3] * f1))
        self._cache = out
        return out

    # ----------------------------------------------------------- FMU state
    def _get_fmu_state(self):
        v = self._values
        st = self._st
        return (float(st[0]), float(st[1]), float(st[2]), float(st[3]), float(st[4]),
                1.0 if self._slipping else 0.0, float(self._F),
                v["u_x"], v["u_y"], v["normal_load"], v["k_xx"], v["k_xy"], v["k_yy"], v["mu"],
                1.0 if self._initialized else 0.0, float(self._time), v["f0_x"], v["f0_y"])

    def _set_fmu_state(self, state):
        try:
            vals = tuple(float(x) for x in state)
            _check_state(vals)
        except (TypeError, ValueError) as exc:
            self.log(f"fmi2SetFMUstate rejected: {exc}", Fmi2Status.error)
            raise
        (ux, uy, fx, fy, e, slipping, F, inx, iny, n, kxx, kxy, kyy, mu, init, t, f0x, f0y) = vals
        values = dict(self._values)
        values.update(u_x=inx, u_y=iny, normal_load=n, k_xx=kxx, k_xy=kxy, k_yy=kyy, mu=mu,
                      f0_x=f0x, f0_y=f0y)
        same = self._contact is not None and all(self._values.get(k) == values[k]
                                                 for k in _CONTACT_PARAMETERS)
        self._values = values
        self._initialized = init != 0.0
        if not self._initialized:
            self._contact = None
        elif not same:
            self._contact = self._build_contact()
        self._st = (ux, uy, fx, fy, e)
        self._slipping = slipping != 0.0
        self._F = F
        self._time = t
        self._cache = None
        self._pending = None

    def _check_state(self, vals):
        _check_state(vals)

    # pythonfmu 0.7 calls these two on the class (unbound), so they are static;
    # an exception becomes fmi2Fatal with its message in the log.
    @staticmethod
    def _fmu_state_to_bytes(state):
        return _common.encode_state(_CONFIG["tag"], _STATE_VERSION, state)

    @staticmethod
    def _fmu_state_from_bytes(data):
        try:
            version, vals = _common.decode_state(_CONFIG["tag"], _STATE_FORMATS, data)
            if version == 1:
                vals = vals + (0.0, 0.0)        # builds without f0 started relaxed
            _check_state(vals)
        except ValueError as exc:
            raise _common.StateFormatError(f"fmi2DeSerializeFMUstate rejected the bytes: {exc}") from None
        return vals


def _contact_from(v):
    """Validated ``contact.Contact2D`` from the parameter values (messages name the FMU parameter)."""
    check = _validation.check_scalar
    kxx = check("k_xx", v["k_xx"], minimum=None)
    kxy = check("k_xy", v["k_xy"], minimum=None)
    kyy = check("k_yy", v["k_yy"], minimum=None)
    if not (kxx > 0.0 and kxx * kyy - kxy * kxy > 0.0):
        bad = "k_xx" if not kxx > 0.0 else "k_xy"
        raise FrictionInputError(
            f"`{bad}`: the stiffness [[k_xx, k_xy], [k_xy, k_yy]] must be positive definite "
            f"(k_xx > 0 and k_xx*k_yy - k_xy^2 > 0), got k_xx={kxx!r}, k_xy={kxy!r}, k_yy={kyy!r}")
    mu = check("mu", v["mu"])
    n = check("normal_load", v["normal_load"])
    return _law.Contact2D([[kxx, kxy], [kxy, kyy]], mu, n)


def _initial_state(v, c):
    """State committed at the end of initialization: ``((u_x, u_y, f_x, f_y, energy), slipping, F)``.

    ``v`` are the variable values, ``c`` the validated ``Contact2D``; ``f`` is the force on the
    ground ``-(f0_x, f0_y)``.  A force beyond the slip limit ``F`` is returned onto it by the
    library's kernel on a zero-length segment (the first sample of ``Contact2D.simulate_path``
    from a state with that force; its slip counts as dissipated energy).  Raises
    ``FrictionInputError`` naming ``f0_x``/``f0_y`` if they are invalid.
    """
    check = _validation.check_scalar
    f0x = check("f0_x", v["f0_x"], minimum=None)
    f0y = check("f0_y", v["f0_y"], minimum=None)
    ux, uy = float(v["u_x"]), float(v["u_y"])
    F = c.mu * (v["normal_load"] if _NL_INPUT else c.normal_load)
    _load_kernel(c.isotropic)
    if f0x == 0.0 and f0y == 0.0:
        return (ux, uy, 0.0, 0.0, 0.0), False, F        # relaxed
    if c.isotropic:
        fx, fy, sl = _kernels.segment_iso(-f0x, -f0y, 0.0, 0.0, float(c.k[0, 0]), F)
        e, slipping = F * sl, sl > 0.0
    else:
        st = np.array([ux, uy, -f0x, -f0y, 0.0])
        s1 = np.zeros(1, dtype=np.uint8)
        _kernels.path_aniso(np.array([[ux, uy]]), c.k, np.array([F]), c.substeps, st,
                            np.zeros((1, 2)), np.zeros(1), np.zeros(1), s1)
        fx, fy, e, slipping = st[2], st[3], st[4], bool(s1[0])
    fx, fy, e = float(fx), float(fy), float(e)
    if not (_common.finite(fx, fy, e) and math.hypot(fx, fy) <= F * (1.0 + 1e-9) + 1e-300):
        raise FrictionInputError(
            f"`f0_x`, `f0_y`: the initial force ({f0x!r}, {f0y!r}) N is too large to be returned "
            f"onto the slip limit mu*normal_load = {F!r} N")
    return (ux, uy, fx, fy, e), bool(slipping), F


def _initial_outputs(v):
    """Outputs in initialization mode: those of the state ``_initial_state`` would commit.

    Relaxed (``f = 0``, ``w = u``) for ``f0 = 0`` whatever the other parameters; otherwise NaN
    while a parameter is invalid (``fmi2ExitInitializationMode`` then fails and says why).
    """
    ux, uy = v["u_x"], v["u_y"]
    if v["f0_x"] == 0.0 and v["f0_y"] == 0.0:
        return (0.0, 0.0, False, 0.0, ux, uy)
    try:
        c = _contact_from(v)
        (_, _, fx, fy, e), slipping, _ = _initial_state(v, c)
    except FrictionInputError:
        nan = math.nan
        return (nan, nan, False, nan, nan, nan)
    ki = c._kinv
    return (-fx, -fy, slipping, e, ux - (ki[0, 0] * fx + ki[0, 1] * fy),
            uy - (ki[1, 0] * fx + ki[1, 1] * fy))


def _check_state(vals):
    """Raise StateFormatError unless ``vals`` is a consistent state (see ``_get_fmu_state``)."""
    if len(vals) != _STATE_LEN:
        raise _common.StateFormatError(f"FMU state must hold {_STATE_LEN} values, got {len(vals)}")
    (ux, uy, fx, fy, e, slipping, F, inx, iny, n, kxx, kxy, kyy, mu, init, t, f0x, f0y) = vals
    if not _common.finite(ux, uy, fx, fy, e, slipping, F, n, kxx, kxy, kyy, mu, init, t, f0x, f0y):
        raise _common.StateFormatError("FMU state holds a non-finite value")
    if slipping not in (0.0, 1.0) or init not in (0.0, 1.0):
        raise _common.StateFormatError("FMU state flags must be 0 or 1")
    if init == 1.0:
        try:
            _contact_from(dict(normal_load=n, k_xx=kxx, k_xy=kxy, k_yy=kyy, mu=mu))
        except FrictionInputError as exc:
            raise _common.StateFormatError(f"FMU state holds an invalid parameter: {exc}") from None
        if F < 0.0 or e < 0.0 or math.hypot(fx, fy) > F * (1.0 + 1e-9) + 1e-300:
            raise _common.StateFormatError(
                f"FMU state is inconsistent: |f| = {math.hypot(fx, fy)!r} exceeds the slip "
                f"limit {F!r}, or a negative energy/limit")


_common.pin(FrictionContact2D)  # see __init__: the state (de)serializers are called on the class
