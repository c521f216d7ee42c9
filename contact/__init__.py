"""Two-dimensional stick-slip friction contact (Yang & Menq, JSV 1998).

Public API
----------
Contact2D, ContactState, PathResult, simulate_batch
    The contact element and its exact path integration (Section 2).
Contact3D, ContactState3D, PathResult3D
    The 3D contact: normal stiffness, a normal load that varies with the
    motion, separation (stick-slip-separation; ``docs/contact3d.md``).
steady_state, full_slip_boundary, describing_function, rigid_coulomb_df
    Elliptical motion: steady states, stick-slip diagram, describing
    functions (Sections 3-4).
df_table, full_slip_boundary_table, DFTable
    The shipped describing-function table (C1 interpolation, vectorized).
FrictionInputError
    The ``ValueError`` subclass raised for invalid input.
"""

from .validation import FrictionInputError
from .ellipse import (DescribingFunction, SteadyState, describing_function,
                      full_slip_boundary, rigid_coulomb_df, steady_state)
from .law import Contact2D, ContactState, PathResult, simulate_batch
from .law3d import Contact3D, ContactState3D, PathResult3D
from .table import DFTable, df_table, full_slip_boundary_table

__all__ = [
    "DescribingFunction",
    "SteadyState",
    "describing_function",
    "full_slip_boundary",
    "rigid_coulomb_df",
    "steady_state",
    "Contact2D",
    "ContactState",
    "Contact3D",
    "ContactState3D",
    "PathResult3D",
    "FrictionInputError",
    "PathResult",
    "simulate_batch",
    "DFTable",
    "df_table",
    "full_slip_boundary_table",
]
