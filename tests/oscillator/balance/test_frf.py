"""Regression pins of the balance layer: HB and MHB single points and FRFs (peaks, folds).

Reference values: the pre-refactor implementation, commit d77521b
(``oscillator.harmonic_balance`` / ``oscillator.mhb`` before issue 10), stored
in ``frf_reference.json`` beside this file.  They were written by running
:func:`compute` against that commit::

    cd <checkout of d77521b> && PYTHONPATH=. python <this file> --write <json path>

Tolerance: 1e-10 relative (with an absolute floor of 1e-12 of the largest
value of each quantity).  The refactor moves code without changing the
arithmetic, so the results are expected to agree to the last bit; 1e-10 leaves
room only for a reordered floating-point sum, far below any change of the
method (a different Newton or continuation path shows up at the solver
tolerance, 1e-10 on the residual, i.e. >= 1e-8 on the amplitudes, or as a
different number of branch points, which is compared exactly).
"""

from __future__ import annotations

import functools
import json
import math
import os
import sys
import types

import numpy as np
import pytest

from oscillator.model.examples import EXAMPLES_DIR

HERE = os.path.dirname(os.path.abspath(__file__))
REFERENCE = os.path.join(HERE, "frf_reference.json")
EXAMPLES = str(EXAMPLES_DIR)   # the package data (oscillator.model.example_path)
RTOL = 1e-10


def _soft(a, b):
    """A softening, lightly damped describing function (gives folds on Table 1 at n = 2)."""
    g = 1.0 + 0.1 * (a - 1.0)
    c = 0.002 * (a - 1.0)
    return (g, c, b / a * g, b / a * c)


def _c(z):
    return [float(np.real(z)), float(np.imag(z))]


def _point(p) -> dict:
    d = {"freq_hz": p.freq_hz, "X": _c(p.X), "Y": _c(p.Y), "a": p.a, "b": p.b,
         "a_bar": p.a_bar if math.isfinite(p.a_bar) else None,
         "b_bar": p.b_bar if math.isfinite(p.b_bar) else None,
         "energy_per_cycle": p.energy_per_cycle, "regime": p.regime, "iterations": p.iterations,
         "success": p.success, "modal_amplitudes": [_c(z) for z in p.modal_amplitudes],
         "contact_force": [_c(z) for z in p.contact_force]}
    if hasattr(p, "harmonics") and p.harmonics is not None and np.ndim(p.harmonics) == 2:
        d["harmonics"] = [[_c(z) for z in row] for row in p.harmonics]
        d["force_harmonics"] = [[_c(z) for z in row] for row in p.force_harmonics]
        d["amp_x_p2p"] = p.amp_x_p2p
        d["contact_regimes"] = list(p.contact_regimes)
        d["aft_cycles"] = p.aft_cycles
    return d


def _frf(r) -> dict:
    return {"n_points": len(r.points), "freq_hz": r.freq_hz.tolist(), "amp_x": r.amp_x.tolist(),
            "amp_y": r.amp_y.tolist(), "phase_x_deg": r.phase_x_deg.tolist(),
            "on_grid": r.on_grid.tolist(), "iterations": r.iterations.tolist(),
            "regime": r.regime.tolist(), "folds_hz": list(r.folds_hz),
            "peaks": [pk.to_dict() for pk in r.peaks], "success": r.success, "message": r.message}


def compute(single, multi, describing, model) -> dict:
    """The pinned quantities, from the modules of the single-term HB, the MHB, the
    describing-function providers and the model (old or new layout)."""
    s = model.ModalSystem.yang_menq()
    two = model.ModalSystem.from_file(os.path.join(EXAMPLES, "two_contacts.json"))
    var = model.ModalSystem.from_file(os.path.join(EXAMPLES, "varying_load.json"))
    out = {}
    out["hb_point_n2_f1.05"] = _point(single.hb_point(s, 2.0, 1.05))
    out["hb_point_n5_f1.3"] = _point(single.hb_point(s, 5.0, 1.3))
    out["hb_point_stuck_f1.4"] = _point(single.hb_point(s, "stuck", 1.4))
    out["hb_point_free_f1.0"] = _point(single.hb_point(s, 0.0, 1.0))
    out["hb_frf_n5"] = _frf(single.harmonic_balance(s, 5.0, single.frequency_grid(0.8, 1.7, 0.01)))
    out["hb_frf_n0.5"] = _frf(single.harmonic_balance(s, 0.5, single.frequency_grid(0.8, 1.7, 0.01)))
    out["hb_frf_stuck"] = _frf(single.harmonic_balance(s, "stuck", single.frequency_grid(0.8, 1.7, 0.05)))
    out["hb_frf_soft_folds"] = _frf(single.harmonic_balance(
        s, 2.0, single.frequency_grid(0.8, 1.7, 0.02), provider=describing.FunctionProvider(_soft)))
    out["mhb_point_n2_f1.05"] = _point(multi.mhb_point(s, 2.0, 1.05, harmonics=5, samples=256))
    out["mhb_point_two_contacts"] = _point(multi.mhb_point(two, None, 1.1, harmonics=3, samples=128))
    out["mhb_point_varying_load"] = _point(multi.mhb_point(var, None, 1.1, harmonics=3, samples=128))
    out["mhb_frf_n2"] = _frf(multi.multi_harmonic_balance(
        s, 2.0, single.frequency_grid(0.8, 1.7, 0.02), harmonics=3, samples=128))
    out["mhb_frf_two_contacts"] = _frf(multi.multi_harmonic_balance(
        two, None, single.frequency_grid(0.9, 1.5, 0.03), harmonics=3, samples=64))
    return out


def _compare(got, ref, path=""):
    if isinstance(ref, dict):
        assert isinstance(got, dict) and set(got) == set(ref), path
        for k in ref:
            _compare(got[k], ref[k], f"{path}.{k}")
    elif isinstance(ref, (str, bool)) or ref is None:
        assert got == ref, f"{path}: {got!r} != {ref!r}"
    elif isinstance(ref, int) and not isinstance(ref, bool):
        assert got == ref, f"{path}: {got!r} != {ref!r}"
    elif isinstance(ref, list) and ref and all(isinstance(v, (str, bool, dict)) for v in ref):
        assert len(got) == len(ref), path
        for i, (g, r) in enumerate(zip(got, ref)):
            _compare(g, r, f"{path}[{i}]")
    else:
        g = np.asarray(got, dtype=float)
        r = np.asarray(ref, dtype=float)
        assert g.shape == r.shape, f"{path}: shape {g.shape} != {r.shape}"
        floor = 1e-12 * (float(np.max(np.abs(r))) if r.size else 0.0)
        np.testing.assert_allclose(g, r, rtol=RTOL, atol=floor, err_msg=path)


@pytest.fixture(scope="module")
def reference():
    with open(REFERENCE) as fh:
        return json.load(fh)


@pytest.fixture(scope="module")
def current():
    from oscillator.balance import describing, multi, single
    from oscillator import model

    # the pins are of the contact-space formulation (d77521b had no other); the modal-space
    # formulation is checked against it on the same models in test_mhb_problem.py (grid points
    # to 1e-9; its continuation takes other off-grid steps)
    contact_space = types.SimpleNamespace(
        mhb_point=functools.partial(multi.mhb_point, space="contact"),
        multi_harmonic_balance=functools.partial(multi.multi_harmonic_balance, space="contact"))
    return compute(single, contact_space, describing, model)


KEYS = ["hb_point_n2_f1.05", "hb_point_n5_f1.3", "hb_point_stuck_f1.4", "hb_point_free_f1.0",
        "hb_frf_n5", "hb_frf_n0.5", "hb_frf_stuck", "hb_frf_soft_folds", "mhb_point_n2_f1.05",
        "mhb_point_two_contacts", "mhb_point_varying_load", "mhb_frf_n2", "mhb_frf_two_contacts"]


@pytest.mark.parametrize("key", KEYS)
def test_equals_pre_refactor(key, reference, current):
    _compare(current[key], reference[key], key)


def test_reference_covers_peaks_and_folds(reference):
    """The pinned FRFs exercise the driver: refined peaks and folds."""
    assert len(reference["hb_frf_soft_folds"]["folds_hz"]) == 2
    assert len(reference["hb_frf_n5"]["peaks"]) == 2
    assert all(pk["refined"] for pk in reference["mhb_frf_n2"]["peaks"])
    assert reference["mhb_frf_n2"]["peaks"]


if __name__ == "__main__":  # regenerate (only against commit d77521b)
    if len(sys.argv) != 3 or sys.argv[1] != "--write":
        raise SystemExit("usage: test_frf.py --write FILE.json")
    import importlib

    data = compute(*(importlib.import_module(f"oscillator.{m}")
                     for m in ("harmonic_balance", "mhb", "describing", "modal")))
    data["source"] = "pre-refactor implementation, commit d77521b"
    with open(sys.argv[2], "w") as fh:
        json.dump(data, fh, indent=1)
