"""FMI 2.0 co-simulation slave ``FrictionContact2D`` (pythonfmu 0.7).

A thin adapter of the contact library to FMI; no physics lives here.  Each
step calls the very kernels the native build (``fmu_src/native/``) compiles
into its binary: ``contact_setup`` (the stiffness as ``Contact2D`` prepares
it), ``contact_initial`` (the committed start), ``contact_eval`` (one
straight segment by ``segment_iso`` / ``segment_aniso``, energy, slipping,
slip position) and ``contact_state_check`` of ``contact._law_step_kernels``,
so both builds run the same code.  The slave is a
``contact_slave.ContactSlave`` (buffers, direct feedthrough, commit, state
get/set; its FMI side is ``fmi_common.SlaveBase``): this module sets the
kernels, the variable table and the state format, and words its messages.
``build_fmu.py`` turns this file into the FMU's slave module: it sets
``_CONFIG``, inlines the bootstrap of ``_bootstrap.py`` at the marker below,
points the imports of ``contact``, ``contact_slave``, ``fmi_common`` (and
pythonfmu) into the FMU's private package (``_CONFIG["package"]``) and
ships there exactly the modules these imports need.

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

_CONFIG = dict(package="", normal_load_input=False, tag="FC2D")  # set by build_fmu.py
_PKG = _CONFIG["package"]

# @BOOTSTRAP@

_pkg = _load_private_package()  # noqa: F821 - defined by the inlined bootstrap

# build_fmu.py points these imports into the private package and ships exactly the modules
# they need (the closure of their imports of contact/oscillator and fmu_src modules)
from contact._law_step_kernels import (AUX_LEN, INITIAL_ERRORS, OUT_LEN, SETUP_ERRORS,  # noqa: E402
                                       ST_LEN, contact_eval, contact_initial, contact_setup,
                                       contact_state_check)
from contact_slave import (ContactSlave, StepKernels, displacement_inputs, force_outputs,  # noqa: E402
                           friction_coefficient, friction_outputs, initial_force_parameters,
                           stiffness_parameters)
from fmi_common import real, with_starts  # noqa: E402

_NL_INPUT = bool(_CONFIG["normal_load_input"])

# name, type, causality, variability, initial, start, unit, min, max, description (the rows the 3D
# contact shares: contact_slave's constructors)
VARIABLES = [
    *displacement_inputs(),
    *force_outputs("the force on the ground k (u - w)"),
    *friction_outputs("slipped on the segment ending at the current input", "w = u - k^-1 f"),
    *stiffness_parameters("k", "Contact"),
    friction_coefficient(),
    real("normal_load", "input" if _NL_INPUT else "parameter", 5.0, "N", "Normal load (>= 0); slip limit "
         "mu * normal_load" + (" at the end of each segment (time-varying input)" if _NL_INPUT else ""), 0.0),
    *initial_force_parameters("contact force", "a force beyond the slip limit mu*normal_load is returned "
                              "onto it (radially for isotropic k)"),
]
#: an SSP file's copy is built with its bound values as the defaults (fmu_src/ssp.py)
VARIABLES = with_starts(VARIABLES, _CONFIG.get("start"))
_INPUTS = ("u_x", "u_y", "normal_load") if _NL_INPUT else ("u_x", "u_y")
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
#: what each value of the serialized state (version 2, 18 values) is (contact_slave: the committed
#: state ``st``, the kernel inputs, the parameters, initialized, time, f0), for messages
_STATE_NAMES = ("committed u_x", "committed u_y", "committed f_x", "committed f_y", "dissipated_energy",
                "slipping", "slip limit", "u_x", "u_y", "normal_load", "k_xx", "k_xy", "k_yy", "mu",
                "initialized", "time", "f0_x", "f0_y")


class FrictionContact2D(ContactSlave):
    """2D stick-slip friction contact (Yang & Menq 1998) as an FMI 2.0 co-simulation slave."""

    description = ("2D stick-slip friction contact (Yang & Menq, J. Sound Vib. 1998): elastic "
                   "element in series with a Coulomb point; exact response to straight-line "
                   "input segments; outputs are the force on the moving body")

    VARIABLES = VARIABLES
    STATE_TAG = _CONFIG["tag"]
    STATE_VERSION = 2
    #: version 1, 16 values without ``f0_x``, ``f0_y``, is still read, with ``f0 = 0``: the relaxed
    #: start of those builds
    OLDER_STATE_FORMATS = {1: 16}
    #: layouts: contact._law_step_kernels
    KERNELS = StepKernels(contact_setup, contact_initial, contact_eval, contact_state_check, AUX_LEN, ST_LEN,
                          OUT_LEN, SETUP_ERRORS, INITIAL_ERRORS)
    SETUP_PARAMETERS = ("k_xx", "k_xy", "k_yy", "mu", "normal_load")
    WARM_PARAMETERS = (1.0, 0.0, 1.0, 0.5, 1.0)
    #: u: u_x, u_y, normal_load; st: committed u_x, u_y, f_x, f_y, energy, slipping, F
    KERNEL_INPUTS, COMMITTED_INPUTS = ("u_x", "u_y", "normal_load"), 2
    STATE_PARAMETERS = ("k_xx", "k_xy", "k_yy", "mu")
    STATE_NAMES = _STATE_NAMES
    STATE_FLAGS = (5,)          # slipping
    NONNEGATIVE_INPUT = 2 if _NL_INPUT else None        # the normal load as an input

    @classmethod
    def _initial_setup(cls, v, aux):
        """Relaxed (``f = 0``, ``w = u``) for ``f0 = 0`` whatever the other parameters; otherwise NaN
        while a parameter is invalid (``fmi2ExitInitializationMode`` then fails and says why)."""
        # (relaxed needs no valid parameter: aux stays zero)
        return cls.SETUP(cls._parameters(v), aux) == 0 or (v["f0_x"] == 0.0 and v["f0_y"] == 0.0)

    @classmethod
    def _initial_error(cls, code, v, out):
        """The force on the ground ``-(f0_x, f0_y)`` is returned onto the slip limit by the library's
        kernel on a zero-length segment (the first sample of ``Contact2D.simulate_path`` from a
        state with that force; its slip counts as dissipated energy)."""
        if code == 12:
            return (f"`u_x`, `u_y` ({v['u_x']!r}, {v['u_y']!r}): the slip position "
                    f"u - k^-1 f overflows the float range")
        return (f"`f0_x`, `f0_y`: the initial force ({v['f0_x']!r}, {v['f0_y']!r}) N is too large to be "
                f"returned onto the slip limit mu*normal_load = {float(v['mu']) * v['normal_load']!r} N")

    @classmethod
    def _state_check(cls, aux, st, v):
        """``contact_state_check``: energy >= 0, slip limit ``mu * normal_load`` to 1e-12 and within the
        kernels' range, force in the slip disk to 1e-9, finite slip position."""
        return cls.STATE_CHECK(aux, st, v["normal_load"], 0.0 if _NL_INPUT else 1.0)

    @classmethod
    def _state_context(cls, vals):
        (ux, uy, fx, fy, e, slipping, F, inx, iny, n, kxx, kxy, kyy, mu, init, t, f0x, f0y) = vals
        return f"force ({fx!r}, {fy!r}) N, slip limit {F!r} N, mu={mu!r}, normal_load={n!r}, energy {e!r} J"

    def _step_context(self):
        v = self._values
        return (f"u_x={v['u_x']!r}, u_y={v['u_y']!r}, committed u=({self._st[0]!r}, {self._st[1]!r}), "
                f"mu={v['mu']!r}, normal_load={v['normal_load']!r}, energy {self._st[4]!r} J")

    @staticmethod
    def _as_outputs(o):
        return (o[0], o[1], o[2] != 0.0, o[3], o[4], o[5])

    @staticmethod
    def _upgrade_state(version, vals):
        return vals + (0.0, 0.0) if version == 1 else vals      # builds without f0 started relaxed
