"""The values the paper prints, and the cases it draws without printing them.

Yang & Menq (1998), *Non-linear spring resistance and friction damping of frictional constraint
having two-dimensional motion*, J. Sound Vib. 217(5): Table 2 (aspect ratios at the resonance
peaks of Figure 8), and the elliptical motions of Figures 3 and 4 (the paper gives no values for
those; ours lie well inside the regions of Figure 5).
"""

from __future__ import annotations

from typing import Any, Dict, List, Tuple

__all__ = ["PAPER_TABLE2", "FIGURE3_AB", "FIGURE4_CASES"]

#: Table 2 of Yang & Menq (1998): normal load [N] -> ``[(aspect ratio b/a [-], resonance [Hz]), ...]``
#: (n = 2: "location unclear ... the maximum over the range of the flat response";
#: the last row is "> 30", i.e. fully stuck).
PAPER_TABLE2: Dict[Any, List[Tuple[float, float]]] = {
    0.0: [(0.08, 0.90), (0.12, 1.10)],
    0.5: [(0.14, 0.91), (0.23, 1.10)],
    1.0: [(0.32, 0.93), (0.42, 1.10)],
    2.0: [(0.35, 1.26)],
    5.0: [(0.78, 1.39)],
    10.0: [(0.34, 1.40), (0.29, 1.44)],
    15.0: [(0.17, 1.38), (0.24, 1.47)],
    20.0: [(0.16, 1.37), (0.19, 1.48)],
    "stuck": [(0.12, 1.35), (0.16, 1.49)],
}

#: The three cases of Figure 4: ``(label, a, b)`` of the dimensionless motion
#: ``u_bar = (a cos th, b sin th)``; the paper gives no values, these lie well inside the three
#: regions of Figure 5 (``b_crit(2) = 0.810``).
FIGURE4_CASES: Tuple[Tuple[str, float, float], ...] = (
    ("(a) fully stuck", 0.8, 0.4),
    ("(b) stick-slip", 2.0, 0.5),
    ("(c) fully slipping", 2.0, 1.5),
)

#: Motion ``(a, b)`` [-] of the Figure 3 transient (the stick-slip case of Figure 4).
FIGURE3_AB: Tuple[float, float] = (2.0, 0.5)
