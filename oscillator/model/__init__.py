"""The model layer: modal structures, their friction contacts, model files, ellipses.

Modules (each imports only the ones above it in this list, and ``contact``):

* :mod:`~oscillator.model.records`: :func:`record`, the dataclass of results and
  models that keeps its array fields out of the repr.
* :mod:`~oscillator.model.contacts`: :class:`ContactSpec`, :class:`ModalContact`
  (one encoding of the stuck limit: an infinite normal load), their resolution
  against a system (:func:`resolve_contact`, :func:`resolve_contacts`), the 2x2
  stiffness eigendecomposition :func:`stiffness_eig`.
* :mod:`~oscillator.model.io`: modal data files (JSON with a CSV option), parsed
  and validated into the fields of a :class:`ModalSystem`.
* :mod:`~oscillator.model.system`: :class:`ModalSystem` (Section 5 of the
  paper; Table 1 is ``ModalSystem.yang_menq()``), :func:`load_modal_model`.
* :mod:`~oscillator.model.ellipse`: principal axes of a single-harmonic 2D motion.
* :mod:`~oscillator.model.examples`: the example model files shipped in the package
  (:func:`example_path`, :func:`example_names`; ``frictionfmu examples --out DIR``).
* :mod:`~oscillator.model.discretize`: exact discretization of the linear modal
  equations (the oscillator FMU's propagator; its function ``discretize`` is
  not re-exported here, so that the name stays the module's).
* :mod:`~oscillator.model.fe_structure`: the FE benchmark structure, a cantilever beam with a
  clamped friction interface of 3D contact nodes, reduced to modes (:func:`friction_beam`,
  :func:`friction_beam_model`, :class:`FrictionBeam`; ``docs/examples/friction_beam.md``).
"""

from .contacts import (STUCK, ContactSpec, ModalContact, NormalLoad, check_contacts, is_stuck,
                       kernel_stiffness, normal_load_harmonics, resolve_contact, resolve_contacts,
                       stiffness_eig)
from .discretize import DiscreteModal, ModalPropagator, modal_state_space
from .examples import example_names, example_path
from .ellipse import Ellipse, compose_ellipse, decompose_ellipse
from .fe_structure import FrictionBeam, friction_beam, friction_beam_model
from .io import model_fields, read_model
from .system import ModalSystem, load_modal_model, model_from_dict

__all__ = [
    "STUCK",
    "ContactSpec",
    "DiscreteModal",
    "Ellipse",
    "FrictionBeam",
    "ModalContact",
    "ModalPropagator",
    "ModalSystem",
    "NormalLoad",
    "check_contacts",
    "compose_ellipse",
    "decompose_ellipse",
    "example_names",
    "example_path",
    "friction_beam",
    "friction_beam_model",
    "is_stuck",
    "kernel_stiffness",
    "load_modal_model",
    "modal_state_space",
    "model_fields",
    "model_from_dict",
    "normal_load_harmonics",
    "read_model",
    "resolve_contact",
    "resolve_contacts",
    "stiffness_eig",
]
