"""Tests of the contact-library stage of the report (``oscillator/report/contact_figures.py``).

``contact_figures(tmp, quick=True)`` runs once (module fixture, about 6 s
with a warm Numba cache); its files are checked against sources independent
of the stage:

* the paper's closed forms, recomputed here: circle ``b = a`` (eqs. 22-23)
  and one-dimensional motion ``b = 0`` (eqs. 28-29), the fully stuck
  trajectory ``f = u`` (Figure 4(a): zero-mean periodic stick, eq. 2), slip on
  the unit circle (eq. 3), the first stick-to-slip angle from zero force
  (``|u - u0| = 1``, Section 3);
* the library functions recomputed (``full_slip_boundary``, ``steady_state``);
* the identity ``W = pi (a fc_u + b fc_v)`` (eq. 15 and the energy balance).
"""

from __future__ import annotations

import csv
import math

import numpy as np
import pytest
from scipy.optimize import brentq

import contact
from oscillator.report.contact_figures import N_TRANSITIONS, TOLERANCES, contact_figures
from oscillator.report.html import write_index_html
from oscillator.report.paper import FIGURE3_AB, FIGURE4_CASES
from _support.report_stage import run_stage

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
FILES = {"figure3.png", "figure3.csv", "figure3_transitions.csv", "figure4.png", "figure4.csv",
         "figure4_transitions.csv", "figure5.png", "figure5.csv", "figure6.png", "figure6.csv",
         "figure6_closed_forms.csv"}
FIELDS = ("fs_u", "fc_u", "fs_v", "fc_v")

# Surface vs closed forms: the surface is the shipped table (the exact solver
# if the table were unavailable).  The table's documented max abs error is
# 4.2e-6 (TABLE_INFO["errors"], 3100 validation points), the exact solver's
# ~1e-10; 1e-5 covers the table with a factor 2.4 of margin.
TOL_SURFACE = 1e-5
# The general exact solver (closed forms switched off) vs the closed forms:
# its documented accuracy is ~1e-10 (contact.describing_function); 1e-8.
TOL_SOLVER = 1e-8


@pytest.fixture(scope="module")
def stage(tmp_path_factory):
    return run_stage(tmp_path_factory, "report", contact_figures, quick=True)


def read_csv(path) -> tuple[list[str], list[dict]]:
    with open(path, newline="", encoding="utf-8") as fh:
        rows = list(csv.reader(fh))
    header = rows[0]
    return header, [dict(zip(header, r)) for r in rows[1:]]


def column(rows, name, cast=float) -> np.ndarray:
    return np.array([cast(r[name]) for r in rows])


def circle(a):
    """Eqs. (22)-(23): ``fs = 1/a``, ``fc = sqrt(1 - 1/a^2)`` for ``a > 1``; stuck below."""
    a = np.asarray(a, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        fs = np.where(a > 1, 1.0 / a, a)
        fc = np.where(a > 1, np.sqrt(np.clip(1.0 - 1.0 / a ** 2, 0, None)), 0.0)
    return {"fs_u": fs, "fc_u": fc, "fs_v": fs, "fc_v": fc}


def one_dim(a):
    """Eqs. (27)-(29): ``theta_1 = arccos(1 - 2/a)``, ``fs_u = a/pi (theta_1 - sin(2 theta_1)/2)``,
    ``fc_u = 4/pi (1 - 1/a)`` for ``a > 1``; stuck below; ``fs_v = fc_v = 0``."""
    out = {k: np.zeros(np.shape(a)) for k in FIELDS}
    for i, x in enumerate(np.asarray(a, dtype=float)):
        if x <= 1:
            out["fs_u"][i] = x
        else:
            t1 = math.acos(1 - 2 / x)
            out["fs_u"][i] = x / math.pi * (t1 - 0.5 * math.sin(2 * t1))
            out["fc_u"][i] = 4 / math.pi * (1 - 1 / x)
    return out


# --------------------------------------------------------------- the stage
def test_files_written(stage):
    out, result, calls = stage
    assert set(result.files) == FILES
    assert len(result.files) == len(FILES)
    for name in FILES:
        path = out / name
        assert path.is_file() and path.stat().st_size > 0, name
        if name.endswith(".png"):
            data = path.read_bytes()
            assert data.startswith(PNG_MAGIC) and len(data) > 20_000, name
    assert calls == [(1, 4), (2, 4), (3, 4), (4, 4)]
    assert set(result.seconds) == {"figure3", "figure4", "figure5", "figure6"}


@pytest.mark.parametrize("name", sorted(n for n in FILES if n.endswith(".csv")))
def test_csv_headers_carry_units(stage, name):
    out, _, _ = stage
    header, rows = read_csv(out / name)
    assert rows, name
    text_columns = {"regime", "case", "kind", "curve", "function"}
    for col in header:
        assert col in text_columns or (col.endswith("]") and " [" in col), (name, col)
    assert all(len(r) == len(header) for r in rows)


def test_checks_within_limits(stage):
    _, result, _ = stage
    checks = result.checks
    assert set(checks) == set(TOLERANCES)
    for name, value in checks.items():
        assert isinstance(value, float) and math.isfinite(value), name
        assert value <= TOLERANCES[name][0], (name, value)


def test_sections_render(stage, tmp_path):
    out, result, _ = stage
    sections = result.sections
    assert [s.id for s in sections] == ["figure3", "figure4", "figure5", "figure6"]
    for s in sections:
        assert s.title and all(isinstance(p, str) for p in s.text)
        for fig in s.figures:
            assert fig.file in result.files and fig.caption
        for tab in s.tables:
            assert all(len(row) == len(tab.columns) for row in tab.rows), tab.caption
            if tab.csv:
                assert tab.csv in result.files
    page = write_index_html(out, {"title": "contact stage", "sections": sections})
    text = page.read_text(encoding="utf-8")
    assert text.count('src="data:image/png;base64,') == 4
    # the Figure 6 check table reports the values computed by the stage
    assert f"{result.checks['fig6_surface_circle_max_abs_err']:.6g}" in text


def test_invalid_arguments(tmp_path):
    with pytest.raises(contact.FrictionInputError, match="`quick`"):
        contact_figures(tmp_path, quick="yes")
    with pytest.raises(contact.FrictionInputError, match="`progress`"):
        contact_figures(tmp_path, progress=5)


# ---------------------------------------------------------------- Figure 3
def test_figure3_transient(stage):
    out, _, _ = stage
    _, rows = read_csv(out / "figure3.csv")
    a, b = FIGURE3_AB
    th = column(rows, "theta [rad]")
    f = np.column_stack([column(rows, "f_u [-]"), column(rows, "f_v [-]")])
    fss = np.column_stack([column(rows, "f_u_steady [-]"), column(rows, "f_v_steady [-]")])
    assert np.allclose(column(rows, "u [-]"), a * np.cos(th), atol=1e-12, rtol=0)
    assert np.all(f[0] == 0.0)  # starts stuck with zero force (Section 3)
    assert np.all(np.hypot(*f.T) <= 1.0 + 1e-12)  # |f| <= mu n
    last = column(rows, "cycle [-]", int) == column(rows, "cycle [-]", int).max()
    # the last cycle is on the steady state; limit and reason: TOLERANCES
    assert np.abs(f[last] - fss[last]).max() < TOLERANCES["fig3_last_cycle_vs_steady_state"][0]
    # the steady-state columns are contact.steady_state recomputed
    ss = contact.steady_state(a, b, n_points=3601)
    i = np.searchsorted(ss.theta, th[last] % (2 * np.pi))
    ok = np.abs(ss.theta[np.minimum(i, len(ss.theta) - 1)] - th[last] % (2 * np.pi)) < 1e-9
    assert ok.sum() > 100
    assert np.allclose(fss[last][ok], ss.f[i[ok]], atol=1e-9, rtol=0)

    # first stick-to-slip angle from zero force: |(a (cos t - 1), b sin t)| = 1 (stick, eq. 2,
    # until the force reaches the circle); the CSV gives the midpoint of the segment in which
    # it happens, 720 segments per cycle in quick mode -> within half a segment
    _, trans = read_csv(out / "figure3_transitions.csv")
    t1 = brentq(lambda t: math.hypot(a * (math.cos(t) - 1), b * math.sin(t)) - 1, 1e-6, math.pi)
    assert trans[0]["kind"] == "stick-to-slip"
    assert abs(float(trans[0]["theta [rad]"]) - t1) <= math.pi / 720 + 1e-12
    kinds = [r["kind"] for r in trans]
    assert kinds == ["stick-to-slip", "slip-to-stick"] * (len(kinds) // 2)
    # the figure labels the table's transitions with the table's numbers (issue 12: theta_1-4
    # in the figure, 8 rows in the table); the drawing: test_contact_plots.py
    assert [int(r["k [-]"]) for r in trans] == list(range(1, N_TRANSITIONS + 1))
    sec = {s.id: s for s in stage[1].sections}["figure3"]
    assert f"labelled theta_1 .. theta_{N_TRANSITIONS}, numbered as in the table" in " ".join(sec.text)
    assert len(sec.tables[0].rows) == N_TRANSITIONS


# ---------------------------------------------------------------- Figure 4
def test_figure4_trajectories(stage):
    out, _, _ = stage
    _, rows = read_csv(out / "figure4.csv")
    expected = {"stuck": FIGURE4_CASES[0], "stick-slip": FIGURE4_CASES[1], "slip": FIGURE4_CASES[2]}
    regimes = list(dict.fromkeys(r["regime"] for r in rows))
    assert regimes == ["stuck", "stick-slip", "slip"]  # panels (a), (b), (c) of Figure 4
    for regime, (_, a, b) in expected.items():
        sel = [r for r in rows if r["regime"] == regime]
        assert {(float(r["a [-]"]), float(r["b [-]"])) for r in sel} == {(a, b)}
        th = column(sel, "theta [rad]")
        f = np.column_stack([column(sel, "f_u [-]"), column(sel, "f_v [-]")])
        slipping = column(sel, "slipping [bool]", int).astype(bool)
        assert np.all(np.hypot(*f.T) <= 1 + 1e-9)
        if regime == "stuck":
            # fully stuck: the force follows the ellipse of the motion, f = u (Figure 4(a))
            assert not slipping.any()
            assert np.allclose(f, np.column_stack([a * np.cos(th), b * np.sin(th)]),
                               atol=1e-12, rtol=0)
        elif regime == "slip":
            assert slipping.all()
        else:
            assert slipping.any() and not slipping.all()
        # slip: on the unit circle (eq. 3); solver accuracy ~1e-10
        if slipping.any():
            assert np.abs(np.hypot(*f[slipping].T) - 1).max() < 1e-9
        # the data are contact.steady_state recomputed
        ss = contact.steady_state(a, b)
        assert ss.regime == regime
        assert np.allclose(f, ss.f, atol=1e-12, rtol=0)

    _, trans = read_csv(out / "figure4_transitions.csv")
    by = {}
    for r in trans:
        by.setdefault(r["regime"], []).append(r)
    assert len(by["stuck"]) == 1 and by["stuck"][0]["theta [rad]"] == ""
    assert len(by["slip"]) == 1 and by["slip"][0]["theta [rad]"] == ""
    ss = contact.steady_state(*FIGURE4_CASES[1][1:])
    assert len(by["stick-slip"]) == 4
    assert np.allclose([float(r["theta [rad]"]) for r in by["stick-slip"]], ss.transitions,
                       atol=1e-12, rtol=0)
    # half-wave symmetry f(theta + pi) = -f(theta): transitions pi apart
    t = ss.transitions
    assert abs(t[2] - t[0] - math.pi) < 1e-9 and abs(t[3] - t[1] - math.pi) < 1e-9


# ---------------------------------------------------------------- Figure 5
def test_figure5_boundary(stage):
    out, _, _ = stage
    _, rows = read_csv(out / "figure5.csv")
    a = column(rows, "a [-]")
    bc = column(rows, "b_critical [-]")
    assert len(a) == 30 and np.all(np.diff(a) > 0) and a[0] > 1 and a[-1] == 4.0
    # the largest a: recomputed by contact.full_slip_boundary (deterministic; the CSV
    # holds repr() of the float, which round-trips)
    assert bc[-1] == contact.full_slip_boundary(a[-1])
    # documented bounds 0 < b_crit < min(a, sqrt(a)) (full_slip_boundary docstring)
    assert np.all((bc > 0) & (bc < np.minimum(a, np.sqrt(a))))
    # independent of the root finder: the steady state just below / above b_crit(4)
    # is stick-slip / full slip (b_crit is good to ~1e-9; 1e-3 relative is far above)
    assert contact.steady_state(a[-1], bc[-1] * (1 - 1e-3)).regime == "stick-slip"
    assert contact.steady_state(a[-1], bc[-1] * (1 + 1e-3)).regime == "slip"


# ---------------------------------------------------------------- Figure 6
def test_figure6_surfaces(stage):
    out, _, _ = stage
    _, rows = read_csv(out / "figure6.csv")
    assert len(rows) == 41 * 41  # quick grid
    a, b = column(rows, "a [-]"), column(rows, "b [-]")
    v = {k: column(rows, f"{k} [-]") for k in FIELDS}
    regime = column(rows, "regime", str)
    assert a.min() == 0.0 and a.max() == 4.0 and np.all(b <= a + 1e-15) and np.all(b >= 0)
    # energy per cycle W = pi (a fc_u + b fc_v)
    assert np.allclose(column(rows, "energy [-]"), np.pi * (a * v["fc_u"] + b * v["fc_v"]),
                       rtol=1e-12, atol=1e-14)
    # regimes: stuck exactly for a <= 1 (Section 3), else by the exact full-slip boundary
    assert np.all((regime == "stuck") == (a <= 1))
    for i in np.flatnonzero(a > 1)[::37]:
        bc = contact.full_slip_boundary(a[i])
        assert regime[i] == ("stick-slip" if b[i] < bc else "slip"), (a[i], b[i], bc)
    # stuck region: fs_u = a, fs_v = b, fc = 0 (eq. 2, no slip), exact
    st = a <= 1
    assert np.array_equal(v["fs_u"][st], a[st]) and np.array_equal(v["fs_v"][st], b[st])
    assert not v["fc_u"][st].any() and not v["fc_v"][st].any()
    # the edges against the closed forms recomputed here
    for cond, cf in ((b == 0, one_dim), (b == a, circle)):
        ref = cf(a[cond])
        for k in FIELDS:
            assert np.abs(v[k][cond] - ref[k]).max() < TOL_SURFACE, k
    # friction damping is non-negative (energy is dissipated)
    assert np.all(v["fc_u"] >= -TOL_SURFACE) and np.all(v["fc_v"] >= -TOL_SURFACE)


def test_figure6_closed_form_curves(stage):
    out, result, _ = stage
    _, rows = read_csv(out / "figure6_closed_forms.csv")
    assert {r["curve"] for r in rows} == {"b=0", "b=a"}
    worst = {}
    for curve, cf in (("b=0", one_dim), ("b=a", circle)):
        for k in FIELDS:
            sel = [r for r in rows if r["curve"] == curve and r["function"] == k]
            assert len(sel) == 41
            a = column(sel, "a [-]")
            b = column(sel, "b [-]")
            assert np.array_equal(b, np.zeros_like(a) if curve == "b=0" else a)
            closed = column(sel, "closed_form [-]")
            # the stage's closed forms equal the paper's formulas recomputed here
            assert np.allclose(closed, cf(a)[k], atol=1e-14, rtol=1e-14)
            surf = np.abs(column(sel, "surface [-]") - closed).max()
            solver = np.abs(column(sel, "exact_solver [-]") - closed).max()
            assert surf < TOL_SURFACE, (curve, k, surf)
            assert solver < TOL_SOLVER, (curve, k, solver)
            worst[curve] = max(worst.get(curve, (0, 0))[0], surf), max(worst.get(curve, (0, 0))[1],
                                                                        solver)
    # the check values reported in the section are these maxima (not hard-coded)
    ch = result.checks
    assert ch["fig6_surface_b0_max_abs_err"] == pytest.approx(worst["b=0"][0], rel=1e-12, abs=1e-300)
    assert ch["fig6_surface_circle_max_abs_err"] == pytest.approx(worst["b=a"][0], rel=1e-12,
                                                                  abs=1e-300)
    assert ch["fig6_solver_b0_max_abs_err"] == pytest.approx(worst["b=0"][1], rel=1e-12, abs=1e-300)
    assert ch["fig6_solver_circle_max_abs_err"] == pytest.approx(worst["b=a"][1], rel=1e-12,
                                                                 abs=1e-300)
