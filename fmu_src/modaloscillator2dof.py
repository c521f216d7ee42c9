"""FMI 2.0 co-simulation slave ``ModalOscillator2DOF`` (pythonfmu 0.7).

A thin adapter of :class:`oscillator.model.discretize.ModalPropagator` (the exact
discretization of the linear modal equations) to FMI; no physics lives
here.  The slave is a ``modal_slave.ModalSlave`` (parameter checks, input
hold, step, state; its FMI side is ``fmi_common.SlaveBase``): this module
sets the table and the propagator.  ``build_fmu.py`` sets ``_CONFIG``,
inlines the bootstrap at the marker below, points the imports of
``oscillator``, ``modal_slave`` and ``fmi_common`` into the FMU's private
package and ships there exactly the modules these imports need.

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

# build_fmu.py points these imports into the private package and ships exactly the modules
# they need (the closure of their imports of contact/oscillator and fmu_src modules)
from fmi_common import variable_names, with_starts  # noqa: E402
from modal_slave import ModalSlave, modal_initial_dependencies, modal_variables  # noqa: E402
from oscillator.model.discretize import ModalPropagator  # noqa: E402

_DIRS = ("x", "y")
# name, type, causality, variability, initial, start, unit, min, max, description
VARIABLES = modal_variables(_DIRS)
#: an SSP file's copy is built with its bound values as the defaults (fmu_src/ssp.py)
VARIABLES = with_starts(VARIABLES, _CONFIG.get("start"))
_OUTPUTS = variable_names(VARIABLES, "output")
#: ModelStructure: no direct feedthrough (outputs depend on the state only) ...
OUTPUT_DEPENDENCIES = {name: () for name in _OUTPUTS}
#: ... and the initial outputs on the initial conditions and mode shapes.
INITIAL_DEPENDENCIES = modal_initial_dependencies(_DIRS)


class ModalOscillator2DOF(ModalSlave):
    """Modal 2DOF oscillator of Yang & Menq (1998), Table 1, as an FMI 2.0 co-simulation slave."""

    description = ("Two-mode structure of Yang & Menq (J. Sound Vib. 1998, Table 1) with harmonic "
                   "modal excitation; exact discretization of the modal equations over each step "
                   "(first-order-hold input), outputs the contact point motion")

    VARIABLES = VARIABLES
    STATE_TAG = _CONFIG["tag"]
    FREE_PARAMETERS = ("q0_1", "q0_2", "qd0_1", "qd0_2", "phi_1x", "phi_1y", "phi_2x", "phi_2y",
                       "alpha_1", "alpha_2")

    @classmethod
    def _make_model(cls, v):
        """The propagator with the mode shapes at the contact (its force and motion are the contact's)."""
        return ModalPropagator(
            [v["m_1"], v["m_2"]], [v["f_1"], v["f_2"]], [v["zeta_1"], v["zeta_2"]],
            [[v["phi_1x"], v["phi_1y"]], [v["phi_2x"], v["phi_2y"]]], [v["Q_1"], v["Q_2"]],
            [v["alpha_1"], v["alpha_2"]], excitation_hz=v["frequency"])

    @staticmethod
    def _motion(model, z):
        return tuple(float(a) for a in model.contact_motion(z))

    def _advance(self, z, t, h, f, df):
        return self._model.advance(z, t, h, f, df if df is not None else (0.0, 0.0))

    @staticmethod
    def _initial_outputs(v):
        try:
            return (v["phi_1x"] * v["q0_1"] + v["phi_2x"] * v["q0_2"],
                    v["phi_1y"] * v["q0_1"] + v["phi_2y"] * v["q0_2"],
                    v["phi_1x"] * v["qd0_1"] + v["phi_2x"] * v["qd0_2"],
                    v["phi_1y"] * v["qd0_1"] + v["phi_2y"] * v["qd0_2"])
        except TypeError:
            return (math.nan,) * 4
