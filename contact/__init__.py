"""Two-dimensional stick-slip friction contact (Yang & Menq, JSV 1998).

Public API
----------
Contact2D, ContactState, PathResult, simulate_batch
    The contact element and its exact path integration (Section 2).
FrictionInputError
    The ``ValueError`` subclass raised for invalid input.
"""

from ._validation import FrictionInputError
from .law import Contact2D, ContactState, PathResult, simulate_batch

__all__ = [
    "Contact2D",
    "ContactState",
    "FrictionInputError",
    "PathResult",
    "simulate_batch",
]
