"""FMI 2.0 co-simulation slave ``FrictionContact3D`` (pythonfmu 0.7).

A thin adapter of the 3D contact (``contact.Contact3D``: 2D friction with a
normal stiffness and separation, ``docs/contact3d.md``) to FMI; no physics
lives here.  Each step calls the kernels the native build
(``fmu_src/native/frictioncontact3d.c``) compiles into its binary:
``contact3d_setup``, ``contact3d_initial``, ``contact3d_eval`` (one straight
segment by the library's ``segment3d_iso`` / ``segment3d_aniso``, energy,
phase, normal load, slip position) and ``contact3d_state_check`` of
``contact._law3d_step_kernels``, so both builds run the same code.  The
slave is a ``contact_slave.ContactSlave`` as ``FrictionContact2D`` (one code
path: buffers, feedthrough, commit, state); the build turns this file into
the FMU's slave module as for ``frictioncontact2d.py``.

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

# the build points these imports into the private package and ships exactly the modules they
# need (the closure of their imports of contact/oscillator and fmu_src modules)
from contact._law3d_step_kernels import (AUX_LEN, INITIAL_ERRORS, OUT_LEN,  # noqa: E402
                                         SETUP_ERRORS, ST_LEN, contact3d_eval, contact3d_initial,
                                         contact3d_setup, contact3d_state_check)
from contact.validation import FrictionInputError  # noqa: E402
from contact_slave import (ContactSlave, StepKernels, displacement_inputs, force_outputs,  # noqa: E402
                           friction_coefficient, friction_outputs, initial_force_parameters,
                           stiffness_parameters)
from fmi_common import boolean_output, real, with_starts  # noqa: E402

# name, type, causality, variability, initial, start, unit, min, max, description (the rows the 2D
# contact shares: contact_slave's constructors; the normal direction between them)
VARIABLES = [
    *displacement_inputs(),
    real("u_z", "input", 0.0, "m", "Relative normal displacement of the moving body (> 0 presses the surfaces "
         "together)"),
    *force_outputs("the tangential force on the ground kt (u - w)"),
    real("f_z", "output", None, "N", "Contact force on the moving body, normal: -normal_load", vmax=0.0),
    real("normal_load", "output", None, "N", "Normal load n = max(0, n0 + kn u_z)", 0.0),
    boolean_output("in_contact", "True if the contact is closed (normal_load > 0) at the current input"),
    *friction_outputs("slips at the end of the segment ending at the current input",
                      "w = u - kt^-1 f; w = u while open"),
    *stiffness_parameters("kt", "Tangential"),
    real("kn", "parameter", 40.0, "N/m", "Normal stiffness (> 0)", 0.0),
    friction_coefficient("; slip limit mu * normal_load"),
    real("n0", "parameter", 1.0, "N", "Normal preload at u_z = 0 (>= 0)", 0.0),
    *initial_force_parameters("tangential contact force", "|f0| <= mu n(u_z)"),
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
#: what each value of the serialized state (version 1, 20 values) is (contact_slave: the committed
#: state ``st`` (7: committed u, f, energy, phase), the current inputs (3), the parameters,
#: initialized, time, f0)
_STATE_NAMES = ("committed u_x", "committed u_y", "committed u_z", "committed f_x", "committed f_y",
                "dissipated_energy", "phase", "u_x", "u_y", "u_z", *_PAR_NAMES, "initialized", "time",
                "f0_x", "f0_y")


class FrictionContact3D(ContactSlave):
    """3D friction contact (2D stick-slip with normal stiffness and separation) as an FMI 2.0 slave."""

    description = ("3D friction contact: 2D stick-slip friction (Yang & Menq, J. Sound Vib. 1998) "
                   "with a normal stiffness, a normal load that follows the motion and separation; "
                   "exact response to straight-line input segments (isotropic kt); outputs are the "
                   "force on the moving body")

    VARIABLES = VARIABLES
    STATE_TAG = _CONFIG["tag"]
    STATE_VERSION = 1
    #: layouts: contact._law3d_step_kernels
    KERNELS = StepKernels(contact3d_setup, contact3d_initial, contact3d_eval, contact3d_state_check, AUX_LEN,
                          ST_LEN, OUT_LEN, SETUP_ERRORS, INITIAL_ERRORS)
    SETUP_PARAMETERS = _PAR_NAMES
    WARM_PARAMETERS = (1.0, 0.0, 1.0, 1.0, 0.5, 1.0)
    #: u: u_x, u_y, u_z; st: committed u (3), f (2), energy, phase
    KERNEL_INPUTS, COMMITTED_INPUTS = _INPUTS, 3
    STATE_PARAMETERS = _PAR_NAMES
    STATE_NAMES = _STATE_NAMES
    STATE_FLAGS = ()            # the phase is checked by contact3d_state_check

    @classmethod
    def _initial_setup(cls, v, aux):
        """NaN while an input is not finite or a parameter is invalid."""
        if not all(math.isfinite(v[name]) for name in _INPUTS):
            return False
        try:
            cls._setup(v, aux)
        except FrictionInputError:
            return False
        return True

    @classmethod
    def _initial_error(cls, code, v, out):
        if code in (13, 15):       # n(u_z) out of range, an overflowing slip position
            var, rule = SETUP_ERRORS[code]
            return f"`{var}` {rule}, got u_x={v['u_x']!r}, u_y={v['u_y']!r}, u_z={v['u_z']!r}"
        # the kernel left the slip limit and |f0| in out[0], out[1]
        return (f"`f0_x`, `f0_y`: the initial force must satisfy |f0| <= mu*n(u_z) = {float(out[0])!r} N, "
                f"got |f0| = {float(out[1])!r} N")

    @classmethod
    def _state_check(cls, aux, st, v):
        """``contact3d_state_check``: energy >= 0, the committed normal load within the kernels'
        range, a phase 0-2 that matches it, the force in the slip disk to 1e-9, a finite slip
        position."""
        return cls.STATE_CHECK(aux, st)

    @classmethod
    def _state_context(cls, vals):
        st, mu = vals[:ST_LEN], vals[ST_LEN + 3 + _PAR_NAMES.index("mu")]
        return (f"force ({st[3]!r}, {st[4]!r}) N, committed u_z {st[2]!r} m, phase {st[6]!r}, mu={mu!r}, "
                f"energy {st[5]!r} J")

    @staticmethod
    def _as_outputs(o):
        return (o[0], o[1], o[2], o[3], o[4] != 0.0, o[5] != 0.0, o[6], o[7], o[8])

    def _step_context(self):
        v, st = self._values, self._st
        return (f"u=({v['u_x']!r}, {v['u_y']!r}, {v['u_z']!r}), committed u=({st[0]!r}, {st[1]!r}, "
                f"{st[2]!r}), mu={v['mu']!r}, energy {st[5]!r} J")
