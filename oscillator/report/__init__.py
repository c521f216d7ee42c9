"""The report of ``frictionfmu reproduce``: the paper's figures and tables, checked.

Modules
-------
reproduce
    :func:`reproduce` (the stages, the validation sweep, ``summary.json``), :class:`ReproduceResult`,
    :func:`validation_jobs`.
compare
    Harmonic balance against time integration (:func:`compare_hb_ti`, :class:`Comparison`), the
    report's comparison tables and the multi-harmonic check; the tolerances.
table2
    Table 2 beside the paper's (the one builder, :func:`build_table2`; ``python -m
    oscillator.report.table2``).
figures
    Figure 8 (the one plotter, also used by ``frictionfmu frf --plot``).
contact_figures, contact_plots
    Figures 3-6 of the contact library with their checks; their drawing (sized for the page).
sections, html
    The report as dataclasses, and its self-contained ``index.html``.
paper
    The values the paper prints (Table 2) and the cases of Figures 3-4.
fmus
    The FMUs of the co-simulation points (:func:`~oscillator.report.fmus.stage_fmus`): the native
    pair when it is built or can be built, else pythonfmu, and which build ran.
normal_load, friction_interface
    The 3D-contact benchmark (variable normal load and separation); the FE structure with a
    distributed friction interface (:func:`~oscillator.report.friction_interface.friction_interface_study`).
nonlinear_modes
    EPMC backbones of Table 1 with the forced peaks on them, and of the 3D benchmark with its open
    fraction (:func:`~oscillator.report.nonlinear_modes.nonlinear_modes_study`).
scaling, rows, csvfile
    The 1-vs-2-worker measurement and what its speed-up means; reading the sweep's rows; writing
    the report's files, each atomically (:func:`~oscillator.report.csvfile.atomic_write`).
study
    The one signature of the sections' study functions (:class:`~oscillator.report.study.StudyFunction`)
    and their shared docstring entries (:func:`~oscillator.report.study.study_function`).
"""

from .compare import COSIM_TI_TOLERANCE, HB_TI_TOLERANCE, Comparison, compare_frf_ti, compare_hb_ti
from .paper import PAPER_TABLE2
from .reproduce import ReproduceResult, reproduce, validation_jobs
from .table2 import Table2, build_table2

__all__ = ["reproduce", "ReproduceResult", "validation_jobs", "HB_TI_TOLERANCE", "COSIM_TI_TOLERANCE",
           "Comparison", "compare_hb_ti", "compare_frf_ti", "PAPER_TABLE2", "Table2", "build_table2"]
