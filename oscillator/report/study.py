"""The one signature of a report section's study function, and its shared documentation.

The report's own sections beyond the paper's figures (:mod:`~oscillator.report.normal_load`,
:mod:`~oscillator.report.friction_interface`, :mod:`~oscillator.report.nonlinear_modes`) are each
computed by one function ``<section>_study(out, *, quick=False, ..., progress=None)`` (the
:class:`StudyFunction` protocol) that writes the section's files into ``out`` and returns its
typed result; :func:`oscillator.report.reproduce` runs them as stages.  :func:`study_function`
states the shared part of their docstrings once, in the manner of :mod:`scipy._lib.doccer`:
a study function's docstring names the shared entries as ``%(summary)s``, ``%(out)s`` and
``%(progress)s``; its own parameters (``quick`` included: what "quick" means is the section's)
it documents itself.
"""

from __future__ import annotations

import inspect
from typing import Any, Callable, Optional, Protocol, TypeVar

__all__ = ["StudyProgress", "StudyFunction", "study_function", "STUDY_DOCS", "section_checks"]

#: ``progress(i, n)``: ``i`` of the study's ``n`` steps are done.
StudyProgress = Callable[[int, int], None]

#: The docstring entries every study function shares (numpydoc, indented for a function body).
STUDY_DOCS = {
    "summary": "The section's computations and files, into ``out`` (module docstring).",
    "out": "out : path\n        Report directory (exists).",
    "progress": "progress : callable, optional\n        ``progress(i, n)``: ``i`` of the study's ``n`` steps done.",
}

F = TypeVar("F", bound=Callable[..., Any])


class StudyFunction(Protocol):
    """``study(out, *, quick=False, ..., progress=None) -> result``: a section's computations."""

    def __call__(self, out: Any, *, quick: bool = False, progress: Optional[StudyProgress] = None,
                 **section: Any) -> Any: ...


def study_function(func: F) -> F:
    """Give a section's study function the shared docstring entries (:data:`STUDY_DOCS`).

    Also checks (at import) that ``func`` has the :class:`StudyFunction` signature: ``out`` first
    and ``quick`` (default False) and ``progress`` (default None) keyword-only.
    """
    params = inspect.signature(func).parameters
    first = next(iter(params.values()), None)
    kw = {n: p for n, p in params.items() if p.kind is inspect.Parameter.KEYWORD_ONLY}
    if (first is None or first.name != "out" or kw.get("quick") is None or kw["quick"].default is not False
            or kw.get("progress") is None or kw["progress"].default is not None):
        raise TypeError(f"{func.__qualname__} must have the signature (out, *, quick=False, ..., "
                        f"progress=None) of a StudyFunction")
    if func.__doc__:   # None under python -OO
        func.__doc__ = func.__doc__ % STUDY_DOCS
    return func


def section_checks(section: str, entries: dict) -> dict:
    """A section's ``summary.json`` entries: ``{"<section>_<name>": value}``.

    Parameters
    ----------
    section : str
        The section's key prefix (``"normal_load"``, ...).
    entries : dict
        ``name: value`` in the order they are written (``ok`` last, by convention; a section
        that did not run writes only ``skipped``, why).
    """
    return {f"{section}_{name}": value for name, value in entries.items()}
