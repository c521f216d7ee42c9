"""Modal structures with a 2D friction contact (Yang & Menq 1998, Section 5).

Public API
----------
ModalSystem, STUCK, ContactSpec, resolve_contact
    N-mode structure with one contact; Table 1 is ``ModalSystem.yang_menq()``;
    the two exact linear limits (no contact, fully stuck).
decompose_ellipse, compose_ellipse, Ellipse
    Principal axes, phase and sense of a single-harmonic 2D motion.
harmonic_balance, hb_point, frequency_sweep, optimal_normal_load, frequency_grid
    Single-term harmonic balance with the describing functions (Section 5.2),
    pseudo-arclength continuation in frequency, refined peaks (Table 2), the
    optimal normal load.
time_integrate, TimeIntResult
    Direct time integration until periodic (the arbiter, Section 5.3).
compare_hb_ti
    Harmonic balance against time integration of the same model.
multi_harmonic_balance, mhb_point, MHBResult, MHBPoint, aft_forces
    Multi-harmonic balance with alternating frequency-time evaluation of the
    exact contact law: several contacts, anisotropic stiffness, time-varying
    normal load (``docs/mhb.md``).
nonlinear_mode, NonlinearMode
    Nonlinear modes (backbones: frequency and modal damping ratio vs modal
    amplitude) by EPMC with the exact contact laws (``docs/nlmode.md``).
time_integrate_contacts, ContactsTimeIntResult
    Direct time integration of the same general model (its arbiter).
ModalContact, load_modal_model
    A contact of a modal model; modal data files (``ModalSystem.from_file``).
friction_beam, friction_beam_model, FrictionBeam
    The FE benchmark structure: a cantilever with a clamped interface of 3D friction
    contact nodes, reduced to modes (``docs/examples/friction_beam.md``).
DFProvider, TableProvider, ExactProvider, PathProvider, default_provider
    Describing-function providers for the harmonic balance.
cosimulate, CosimResult, FMUPair
    Co-simulation of the two FMUs built by ``build_fmu.py`` (fmpy master).
SweepJob, MHBJob, SweepResult, run_sweep, make_grid, make_mhb_grid, write_table
    Time-integration and co-simulation points, and MHB frequency responses of a model, as
    independent Dask jobs.
reproduce, ReproduceResult
    The report of the whole paper (``frictionfmu reproduce``).

Subpackages, bottom to top (a module imports only its own layer or below)
-------------------------------------------------------------------------
``model`` (system, contacts, model files, ellipses, discretization); ``balance`` (harmonic
balance) and ``timeint`` (time integration), siblings; ``cosim`` (the FMU master); ``sweep``
(Dask jobs); ``report`` (``frictionfmu reproduce``, Table 2, Figure 8, HB vs TI); ``cli`` (the
``frictionfmu`` console script, :func:`oscillator.cli.main`).
"""

from .balance.aft import aft_forces
from .balance.continuation import Branch, NewtonResult, newton, trace_branch
from .balance.describing import (DFProvider, ExactProvider, FunctionProvider, PathProvider,
                                 TableProvider, default_provider)
from .balance.multi import mhb_point, multi_harmonic_balance
from .balance.nlmode import NonlinearMode, NonlinearModePoint, nonlinear_mode
from .balance.results import FRFResult, HBPoint, MHBPoint, MHBResult, Peak
from .balance.single import (FIG8_LOADS, OptimumResult, frequency_grid, frequency_sweep,
                             harmonic_balance, hb_point, optimal_normal_load)
from .cosim.fmus import FMUPair
from .cosim.master import Cosim3DResult, CosimResult, cosimulate, cosimulate3d
from .model.contacts import STUCK, ContactSpec, ModalContact, resolve_contact, resolve_contacts
from .model.ellipse import Ellipse, compose_ellipse, decompose_ellipse
from .model.fe_structure import FrictionBeam, friction_beam, friction_beam_model
from .model.system import ModalSystem, load_modal_model
from .report.compare import Comparison, compare_hb_ti
from .report.reproduce import ReproduceResult, reproduce
from .sweep.jobs import SweepJob, make_grid
from .sweep.journal import write_table
from .sweep.mhb import MHBJob, make_mhb_grid
from .sweep.runner import SweepResult, run_sweep
from .timeint.contacts import ContactsTimeIntResult, time_integrate_contacts
from .timeint.single import TimeIntResult, time_integrate

__all__ = [
    "FIG8_LOADS",
    "STUCK",
    "Branch",
    "Comparison",
    "ContactSpec",
    "CosimResult",
    "FMUPair",
    "ContactsTimeIntResult",
    "DFProvider",
    "Ellipse",
    "ExactProvider",
    "FRFResult",
    "FrictionBeam",
    "FunctionProvider",
    "HBPoint",
    "MHBPoint",
    "MHBResult",
    "ModalContact",
    "ModalSystem",
    "NewtonResult",
    "NonlinearMode",
    "NonlinearModePoint",
    "OptimumResult",
    "PathProvider",
    "ReproduceResult",
    "SweepJob",
    "MHBJob",
    "SweepResult",
    "Peak",
    "TableProvider",
    "TimeIntResult",
    "aft_forces",
    "compare_hb_ti",
    "compose_ellipse",
    "cosimulate",
    "cosimulate3d",
    "Cosim3DResult",
    "decompose_ellipse",
    "default_provider",
    "frequency_grid",
    "frequency_sweep",
    "friction_beam",
    "friction_beam_model",
    "harmonic_balance",
    "hb_point",
    "load_modal_model",
    "make_grid",
    "make_mhb_grid",
    "mhb_point",
    "multi_harmonic_balance",
    "newton",
    "nonlinear_mode",
    "optimal_normal_load",
    "resolve_contact",
    "reproduce",
    "resolve_contacts",
    "run_sweep",
    "time_integrate",
    "time_integrate_contacts",
    "trace_branch",
    "write_table",
]
