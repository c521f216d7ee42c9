"""The report section "Variable normal load and separation" (oscillator.report.normal_load, issue 14).

References: the time integration of the same model (oscillator.time_integrate_contacts, an
independent solution: no harmonic truncation, no AFT sampling) for the amplitudes and the open
fractions; the open fractions of tests/oscillator/timeint/test_contacts_3d.py (about 51 % at
n0 = 0.5 N, 0.95 Hz); for the optimum, direct evaluations of the peak beside it.
"""

import csv
import math

import numpy as np
import pytest

from contact import FrictionInputError
from oscillator.balance.multi import multi_harmonic_balance
from oscillator.model.system import ModalSystem
from oscillator.report import html
from oscillator.report.normal_load import (COSIM3D_TOLERANCE, MODEL, NORMAL_LOAD_TOLERANCE, frf_peak,
                                           normal_load_study, optimal_preload, study_settings)
from oscillator.timeint.contacts import time_integrate_contacts
from oscillator.balance.multi import mhb_point
from oscillator.report.fmus import stage_fmus
from oscillator.report.normal_load_cosim import FMUCosim3D, report_cosim3d
from _support.fmu import fmus  # noqa: F401 (session fixture)

SYS = ModalSystem.from_file(MODEL)
BASE = SYS.contacts[0]


class _TIPoint:
    """A time integration as the hook's result (``amp_x``, ``success``, ``open_fraction``, ``cycles``)."""

    def __init__(self, ti):
        self.ti, self.amp_x, self.success, self.cycles = ti, ti.amp_x, ti.success, ti.cycles
        self.open_fraction = float(np.mean(ti.f[:, 0, 2] <= 0.0))


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    """The quick study with a stand-in co-simulation hook (time integration at 512 steps per period)."""
    calls = []

    def cosim(ct, f, initial):
        calls.append((ct.n0, f, initial))
        return _TIPoint(time_integrate_contacts(SYS, [ct], f, steps_per_period=512, initial=initial))

    out = tmp_path_factory.mktemp("normal_load")
    st = normal_load_study(out, quick=True, preloads=(0.5, 2.0), cosim=cosim)
    return st, out, calls


def test_mhb_agrees_with_time_integration_to_the_issue_tolerance(study):
    """|MHB/TI - 1| <= 0.5 % at every TI point of every response, openings included."""
    st, _, _ = study
    assert st.preloads[:2] == [0.5, 2.0] and len(st.frfs) == 3  # + the optimum's response
    for c in st.comparisons:
        assert c.success and np.all(np.isfinite(c.rel_dev))
        assert np.max(np.abs(c.rel_dev)) <= NORMAL_LOAD_TOLERANCE
    assert not st.beyond_tolerance and st.ok
    # the TI points include the refined peaks (points off the MHB grid)
    assert any(abs(st.comparisons[0].freq_hz - pk.freq_hz).min() < 1e-12 for pk in st.frfs[0].peaks)


def test_open_fractions_mhb_against_time_integration(study):
    """The MHB open fraction (AFT samples) equals the TI's (time steps) to 2 % of the cycle at every
    TI point (the two sample the same motion at 1/256 and 1/1024 of the period); n0 = 0.5 N opens
    about half the cycle near the first resonance, n0 = 2 N never."""
    st, _, _ = study
    for v, c, op in zip(st.views, st.comparisons, st.ti_open):
        mhb = np.array([v.largest_at(f).open_fraction[0] for f in c.freq_hz])
        assert np.max(np.abs(mhb - op)) < 0.02
    mo = st.max_open_fraction
    assert 0.49 < mo["0.5"] < 0.55 and mo["2"] == 0.0


def test_optimum_is_a_local_minimum_and_consistent_with_the_scan(study):
    st, _, _ = study
    o = st.optimum
    assert o.success and o.consistent and o.message == "converged"
    assert o.bracket[0] <= o.n0 <= o.bracket[1]
    assert o.peak_amp_x <= min(a for _, a, _ in o.scan)
    s = study_settings(True)
    for dn in (-0.4, 0.4):  # independent evaluations beside the optimum are higher
        r = multi_harmonic_balance(SYS, [BASE.with_preload(o.n0 + dn)], s.grid(s.opt_step), harmonics=7,
                                   samples=256)
        assert frf_peak(r)[0] > o.peak_amp_x
    # its response on the report grid has the same peak to 0.1 % (refined peaks; grids differ)
    assert abs(frf_peak(st.frfs[-1])[0] / o.peak_amp_x - 1.0) < 1e-3


def test_cosim_hook_rows(study):
    """The quick study calls the hook at its 3 co-simulation frequencies of the smallest preload
    only, with the MHB point there; with time integration at 512 steps per period standing in, it
    agrees with the 1024-step TI to 0.1 % (the stand-in's own step error), and the rows carry the
    MHB's and the hook's open fractions (TI samples: within 2 % of the cycle, as above)."""
    st, _, calls = study
    assert study_settings(True).cosim_preloads == 1
    assert [c[:2] for c in calls] == [(0.5, 0.94), (0.5, 1.1), (0.5, 1.24)]   # 0.95, 1.1, 1.25 on the grid
    assert all(c[2] is not None and abs(c[2].freq_hz - c[1]) < 1e-12 for c in calls)
    assert len(st.cosim_rows) == len(calls) and st.cosim_errors == []
    assert max(abs(r[4]) for r in st.cosim_rows) < COSIM3D_TOLERANCE
    for r in st.cosim_rows:
        assert r[7] >= 0 and r[8] is True
        assert abs(r[5] - r[6]) < 0.02
    ch = st.checks()["normal_load_cosim"]
    assert ch["points"] == len(calls) and ch["ok"] is True and ch["tolerance"] == COSIM3D_TOLERANCE
    assert ch["beyond_tolerance"] == [] and ch["not_periodic"] == [] and ch["setup"] == "a co-simulation hook"


def test_cosim_beyond_tolerance_or_failing_fails_the_section(study, tmp_path):
    """A point beyond the tolerance, not periodic, or raising makes normal_load_ok false."""
    import copy
    st = copy.copy(study[0])
    bad = list(st.cosim_rows[0])
    bad[4] = 2 * COSIM3D_TOLERANCE
    st.cosim_rows = [bad] + st.cosim_rows[1:]
    assert not st.ok and st.checks()["normal_load_cosim"]["beyond_tolerance"] == [[0.5, 0.94, bad[4]]]
    bad = list(study[0].cosim_rows[0])
    bad[8] = False
    st.cosim_rows = [bad]
    assert not st.ok and st.checks()["normal_load_cosim"]["not_periodic"] == [[0.5, 0.94]]
    st.cosim_rows, st.cosim_errors = study[0].cosim_rows, ["n0 = 0.5 N, 1.1 Hz: boom"]
    assert not st.checks()["normal_load_ok"] and "boom" in st.section().text[-1]


def test_files_section_checks(study):
    st, out, _ = study
    assert set(st.files) == {"normal_load_frf.csv", "normal_load_ti.csv", "normal_load_optimum.csv",
                             "normal_load_cosim.csv", "normal_load.png"}
    with open(out / "normal_load_cosim.csv", newline="") as fh:
        assert len(list(csv.DictReader(fh))) == len(st.cosim_rows)
    with open(out / "normal_load_ti.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == sum(c.freq_hz.size for c in st.comparisons)
    assert max(abs(float(r["mhb/ti-1 [-]"])) for r in rows) <= NORMAL_LOAD_TOLERANCE
    ch = st.checks()
    assert ch["normal_load_ok"] is True and ch["normal_load_beyond_tolerance"] == {}
    assert math.isclose(ch["normal_load_optimum"]["n0"], st.optimum.n0)
    sec = st.section()
    assert sec.id == "normal-load" and len(sec.tables) == 3 and sec.figures[0].file == "normal_load.png"
    assert len(sec.tables[0].rows) == len(st.preloads)
    assert "Preload minimising the peak" in st.summary_line()
    page = html.render_html(out, {"title": "t", "sections": [sec]})
    assert 'id="normal-load"' in page and "data:image/png;base64," in page


def test_skipped_without_the_model(tmp_path):
    st = normal_load_study(tmp_path, quick=True, model=tmp_path / "missing.json")
    assert st.skipped and not st.ok and st.files == []
    assert list(st.checks()) == ["normal_load_skipped"]
    assert "not run" in st.summary_line() and "Not run" in st.section().text[0]


@pytest.mark.parametrize("kw, match", [
    (dict(preloads=()), "`preloads` must be finite numbers > 0"),
    (dict(preloads=(1.0, -2.0)), "`preloads` must be finite numbers > 0"),
])
def test_study_rejects_bad_preloads(tmp_path, kw, match):
    with pytest.raises(FrictionInputError, match=match):
        normal_load_study(tmp_path, quick=True, **kw)


@pytest.mark.parametrize("kw, match", [
    (dict(bounds=(2.0, 1.0)), "`bounds` must satisfy 0 < lo < hi"),
    (dict(bounds=(0.0, 1.0)), "`bounds` must satisfy 0 < lo < hi"),
    (dict(n_scan=2), "`n_scan` must be"),
    (dict(xtol=0.0), "`xtol` must be > 0"),
    (dict(bounds=(1.0,)), r"`bounds` must be \(lo, hi\)"),
])
def test_optimal_preload_rejects_bad_input(kw, match):
    with pytest.raises(FrictionInputError, match=match):
        optimal_preload(SYS, BASE, [1.0, 1.1], **kw)


def test_optimal_preload_needs_a_3d_contact():
    c2 = ModalSystem.yang_menq().contact(2.0)
    with pytest.raises(FrictionInputError, match="must be a 3D ModalContact"):
        optimal_preload(SYS, c2, [1.0, 1.1])


def test_optimum_at_the_bound_is_reported():
    """A scan whose minimum is its upper end (the peak falls towards n0 = 3 N) is not a success."""
    s = study_settings(True)
    o = optimal_preload(SYS, BASE, s.grid(0.04), bounds=(0.6, 1.6), n_scan=3, xtol=0.1)
    assert not o.success and not o.consistent and o.message == "minimum at a bound of the scan"


# ------------------------------------------------------------------ the 3D FMUs (the report's hook)
def test_fmu_hook_one_point_against_time_integration(fmus, tmp_path):  # noqa: F811
    """The report's hook with the session's pythonfmu 3D pair (staged as the report does) at one
    point, n0 = 0.5 N, 1.1 Hz, where the contact opens about 43 % of the cycle (measured), from the
    MHB point: periodic, within 5e-4 of the time integration (1024 steps per period, from the same
    point; measured 9.3e-5, the step error of both; COSIM3D_TOLERANCE is 0.5 %) and its open
    fraction within 2 % of the cycle of the MHB's (400 vs 256 samples)."""
    pytest.importorskip("fmpy")
    hook, why = report_cosim3d(stage_fmus(tmp_path, fmus["contact"].parent), MODEL)
    assert why == "" and isinstance(hook, FMUCosim3D)
    ct = BASE.with_preload(0.5)
    p = mhb_point(SYS, [ct], 1.1, harmonics=7, samples=256)
    r = hook(ct, 1.1, p)
    ti = time_integrate_contacts(SYS, [ct], 1.1, steps_per_period=1024, initial=p)
    assert r.success and ti.success and r.coupling == "gauss-seidel" and r.steps_per_period == 400
    assert abs(r.amp_x / ti.amp_x - 1.0) <= 5e-4 < COSIM3D_TOLERANCE
    assert 0.35 < r.open_fraction < 0.5 and abs(r.open_fraction - p.open_fraction[0]) < 0.02
    assert hook.builds() == ("pythonfmu", "pythonfmu")
    assert hook.describe().startswith("FrictionContact3D.fmu (pythonfmu) with ModalOscillator3D.fmu (pythonfmu), "
                                      "gauss-seidel coupling (second order), 400 steps per period, from the MHB point")


def test_report_stages_the_3d_pair_beside_the_2d_one(fmus, tmp_path):  # noqa: F811
    """The FMU stage's 3D pair: from the given folder; for a native/ folder without ModalOscillator3D
    (built before the native one existed) its FrictionContact3D and the pythonfmu ModalOscillator3D
    above it; missing: no hook, and why."""
    import shutil

    d = fmus["contact"].parent
    s = stage_fmus(tmp_path, d)
    assert (s.contact3d, s.oscillator3d) == (str(d / "FrictionContact3D.fmu"), str(d / "ModalOscillator3D.fmu"))
    lay = tmp_path / "dist"
    (lay / "native").mkdir(parents=True)
    for name in ("FrictionContact2D.fmu", "ModalOscillator2DOF.fmu", "FrictionContact3D.fmu"):
        shutil.copyfile(d / name, lay / "native" / name)     # stand-ins for the native files
    shutil.copyfile(d / "ModalOscillator3D.fmu", lay / "ModalOscillator3D.fmu")
    s = stage_fmus(tmp_path, lay)
    assert s.contact == str(lay / "native" / "FrictionContact2D.fmu")
    assert (s.contact3d, s.oscillator3d) == (str(lay / "native" / "FrictionContact3D.fmu"),
                                             str(lay / "ModalOscillator3D.fmu"))
    hook, why = report_cosim3d(s, MODEL)
    assert (hook.contact_fmu, hook.oscillator_fmu, why) == (s.contact3d, s.oscillator3d, "")
    (lay / "ModalOscillator3D.fmu").unlink()
    s = stage_fmus(tmp_path, lay)
    hook, why = report_cosim3d(s, MODEL)
    assert hook is None and s.oscillator3d == "" and "ModalOscillator3D.fmu" in why and str(lay) in why


def test_no_hook_is_reported(tmp_path):
    st = normal_load_study(tmp_path, quick=True, preloads=(2.0,), optimum=False, cosim_skipped="no 3D FMUs here")
    assert st.cosim_rows == [] and st.checks()["normal_load_cosim"] == "not run: no 3D FMUs here"
    assert st.section().text[-1] == "Co-simulation: not run (no 3D FMUs here)."
    assert "normal_load_cosim.csv" not in st.files and len(st.section().tables) == 1
