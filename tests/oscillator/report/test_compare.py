"""Tests of the HB-vs-TI comparison (``oscillator/report/compare.py``).

:func:`compare_frf_ti` on made-up responses (the rules: the harmonic-balance solution nearest to
the time integration at a fold, the fallback where there is none, NaN without a fallback), and
:func:`compare_hb_ti` on the fully stuck system, which is linear: harmonic balance is exact there
and time integration agrees to its O(h^2) error (1024 steps per period: ~1e-5).
"""

from __future__ import annotations

import math
from types import SimpleNamespace as NS

import numpy as np
import pytest

from contact import FrictionInputError
from oscillator import ModalSystem
from oscillator.report.compare import compare_frf_ti, compare_hb_ti


class FakeFRF:
    normal_load = 7.0

    def at(self, f):
        if f == 1.0:
            return [NS(amp_x=0.5, amp_y=0.1), NS(amp_x=0.3, amp_y=0.2)]    # a fold: two solutions
        if f == 2.0:
            return []
        return [NS(amp_x=1.0, amp_y=0.0)]


def ti(f):
    return NS(amp_x=0.32 if f == 1.0 else 1.1, amp_y=0.25, success=f != 3.0)


def test_nearest_solution_fallback_and_nan():
    ticks = []
    c = compare_frf_ti(FakeFRF(), [1.0, 2.0, 3.0], ti, progress=lambda i, m: ticks.append((i, m)))
    assert ticks == [(1, 3), (2, 3), (3, 3)]
    assert c.normal_load == 7.0 and not c.success                    # TI at 3 Hz not periodic
    assert c.amp_x_hb[0] == 0.3 and c.amp_y_hb[0] == 0.2              # nearest to TI's 0.32
    assert math.isnan(c.amp_x_hb[1]) and math.isnan(c.rel_dev[1])
    assert c.rel_dev[2] == pytest.approx(1.0 / 1.1 - 1.0)
    assert c.max_abs_rel_dev == pytest.approx(abs(1.0 / 1.1 - 1.0)) and c.freq_at_max == 3.0
    c = compare_frf_ti(FakeFRF(), [2.0], ti, normal_load="x",
                       fallback=lambda f, t: NS(amp_x=t.amp_x, amp_y=t.amp_y))
    assert c.normal_load == "x" and c.rel_dev[0] == 0.0 and c.to_dict()["ti_periodic"]
    with pytest.raises(FrictionInputError, match="`freqs_hz`"):
        compare_frf_ti(FakeFRF(), [], ti)


def test_compare_hb_ti_linear_limit():
    c = compare_hb_ti(ModalSystem.yang_menq(), "stuck", np.array([1.3, 1.35]))
    assert c.success and c.normal_load == "stuck"
    assert c.max_abs_rel_dev < 1e-4
    assert set(c.to_dict()) == {"normal_load", "freq_hz", "amp_x_hb", "amp_x_ti", "rel_dev",
                                "max_abs_rel_dev", "freq_at_max", "ti_periodic"}
