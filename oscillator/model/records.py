"""Result and model records: dataclasses that show their scalars and keep their arrays out of the repr.

The results of the solvers (harmonic-balance points, time-integration
responses) and the models built in code carry large arrays (trajectories,
harmonics, FE matrices) beside a few scalars.  :func:`record` is the one place
of that repr policy: a :func:`dataclasses.dataclass` whose fields annotated as
arrays (``np.ndarray``, ``Optional[np.ndarray]``) have ``repr=False``; the
arrays are read as attributes.
"""

from __future__ import annotations

import dataclasses
from typing import Any

__all__ = ["record"]


def record(cls: Any = None, /, **options: Any) -> Any:
    """:func:`dataclasses.dataclass` with every array field left out of the repr.

    Used as ``@record`` or ``@record(frozen=True, ...)`` (``options`` are
    :func:`dataclasses.dataclass`'s).  A field is an array field when its
    annotation names ``ndarray``; its declaration may be bare
    (``t: np.ndarray``), have a default (``= None``) or be a
    :func:`dataclasses.field` (its other settings are kept).
    """
    def wrap(c):
        for name, annotation in c.__dict__.get("__annotations__", {}).items():
            if "ndarray" not in str(annotation):
                continue
            declared = c.__dict__.get(name, dataclasses.MISSING)
            if isinstance(declared, dataclasses.Field):
                declared.repr = False
            elif declared is dataclasses.MISSING:
                setattr(c, name, dataclasses.field(repr=False))
            else:
                setattr(c, name, dataclasses.field(default=declared, repr=False))
        return dataclasses.dataclass(c, **options)

    return wrap if cls is None else wrap(cls)
