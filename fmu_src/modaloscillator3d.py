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
The step, the holds, the initial conditions and the state are those of
``ModalOscillator2DOF``: both are ``modal_slave.ModalSlave`` (docs/fmu.md).
"""

import math

_CONFIG = dict(package="", tag="MO3D")  # set by build_fmu.py
_PKG = _CONFIG["package"]

# @BOOTSTRAP@

_pkg = _load_private_package()  # noqa: F821 - defined by the inlined bootstrap

from fmi_common import real, variable_names, with_starts  # noqa: E402
from modal_slave import ModalSlave, modal_initial_dependencies, modal_variables  # noqa: E402
from oscillator.model.discretize import ModalPropagator  # noqa: E402

_DIRS = ("x", "y", "z")
#: the mode shapes' keys ``1x, ..., 2z`` (``phi_<key>``)
_SHAPES = tuple(f"{r}{d}" for r in (1, 2) for d in _DIRS)
# name, type, causality, variability, initial, start, unit, min, max, description
VARIABLES = modal_variables(_DIRS, (
    real("f_static_z", "parameter", 0.0, "N",
         "Constant force on the structure at the contact, z, added to f_z: the static load that "
         "balances the contact preload (set it to the contact's n0 to make u = 0 the static "
         "equilibrium, as oscillator.time_integrate_contacts)"),))
#: an SSP file's copy is built with its bound values as the defaults (fmu_src/ssp.py)
VARIABLES = with_starts(VARIABLES, _CONFIG.get("start"))
_OUTPUTS = variable_names(VARIABLES, "output")
#: ModelStructure: no direct feedthrough (outputs depend on the state only) ...
OUTPUT_DEPENDENCIES = {name: () for name in _OUTPUTS}
#: ... and the initial outputs on the initial conditions and mode shapes.
INITIAL_DEPENDENCIES = modal_initial_dependencies(_DIRS)


def _modal(phi, f):
    """Modal forces ``p_r = phi_r . f`` of a force ``f`` (3) at the contact."""
    return (phi[0][0] * f[0] + phi[0][1] * f[1] + phi[0][2] * f[2],
            phi[1][0] * f[0] + phi[1][1] * f[1] + phi[1][2] * f[2])


def _point_motion(phi, q):
    """``(x, y, z, v_x, v_y, v_z)`` from the modal ``(q_1, q_2, qd_1, qd_2)``."""
    return tuple(phi[0][i] * q[0] + phi[1][i] * q[1] for i in range(3)) + tuple(
        phi[0][i] * q[2] + phi[1][i] * q[3] for i in range(3))


class ModalOscillator3D(ModalSlave):
    """Table 1's modal 2DOF with normal mode-shape components, as an FMI 2.0 co-simulation slave."""

    description = ("Two-mode structure of Yang & Menq (J. Sound Vib. 1998, Table 1) with normal "
                   "components of the mode shapes at the contact (3D contact); harmonic modal "
                   "excitation; exact discretization of the modal equations over each step "
                   "(first-order-hold input), outputs the contact point motion in x, y, z")

    VARIABLES = VARIABLES
    STATE_TAG = _CONFIG["tag"]
    FREE_PARAMETERS = ("q0_1", "q0_2", "qd0_1", "qd0_2", *(f"phi_{k}" for k in _SHAPES), "alpha_1", "alpha_2",
                       "f_static_z")

    @classmethod
    def _make_model(cls, v):
        """The modal-coordinate propagator (mode shapes the identity) and the mode shapes ``((phi_1), (phi_2))``."""
        prop = ModalPropagator([v["m_1"], v["m_2"]], [v["f_1"], v["f_2"]], [v["zeta_1"], v["zeta_2"]],
                               [[1.0, 0.0], [0.0, 1.0]], [v["Q_1"], v["Q_2"]], [v["alpha_1"], v["alpha_2"]],
                               excitation_hz=v["frequency"])
        phi = tuple(tuple(float(v[f"phi_{r}{d}"]) for d in _DIRS) for r in (1, 2))
        return prop, phi

    @staticmethod
    def _motion(model, z):
        return _point_motion(model[1], z)

    def _advance(self, z, t, h, f, df):
        prop, phi = self._model
        s = _modal(phi, df) if df is not None else (0.0, 0.0)
        z, q = prop.advance(z, t, h, _modal(phi, (f[0], f[1], f[2] + self._values["f_static_z"])), s)
        return z, _point_motion(phi, q)

    @staticmethod
    def _initial_outputs(v):
        try:
            phi = tuple(tuple(float(v[f"phi_{r}{d}"]) for d in _DIRS) for r in (1, 2))
            return _point_motion(phi, [float(v[n]) for n in ("q0_1", "q0_2", "qd0_1", "qd0_2")])
        except (TypeError, ValueError):
            return (math.nan,) * 6
