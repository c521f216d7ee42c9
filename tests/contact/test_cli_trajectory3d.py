"""``frictionfmu trajectory3d`` (contact/cli.py) and its cycle (contact/plots3d.py).

References: the exact 2D steady state (contact.steady_state, Sections 3-4 of the paper) for
``c = 0``; closed forms for pure normal motion (``n = max(0, 1 + c cos th)``); the friction work
``W = closed integral of f . du`` by trapezoid quadrature (no shared formula with the kernel's
energy); invariants of the law (docs/contact3d.md).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import contact
from contact import plots3d
from contact.plots3d import cycle3d

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("a, b", [(0.5, 0.3), (2.0, 0.5), (1.5, 0.0), (3.0, 1.0), (5.0, 5.0)])
def test_no_normal_motion_is_the_2d_steady_state(a, b):
    """c = 0: the exact 2D steady state.  Energy to 1e-5 (the 3600-gon differs from the ellipse by
    O(M^-2), measured 1e-7 .. 4e-7); transitions of the same kinds, within one sample (0.1 deg)
    plus the 2D root's own position inside it."""
    cyc = cycle3d(a, b, samples=3600)
    ss = contact.steady_state(a, b)
    assert cyc.success and cyc.regime == ss.regime
    assert cyc.energy == pytest.approx(ss.energy, rel=1e-5, abs=1e-12)
    assert cyc.transition_kinds == tuple(ss.transition_kinds)
    np.testing.assert_allclose(cyc.transitions, np.asarray(ss.transitions), atol=2 * 2 * np.pi / 3600)
    assert cyc.fractions["open"] == 0.0 and np.all(cyc.f[:, 2] == 1.0)


def test_pure_normal_motion_opens_a_third_of_the_cycle():
    """a = b = 0, c = 2: n = max(0, 1 + 2 cos th) = 0 for 120 < th < 240 deg (1/3 of the cycle);
    no tangential force, no energy."""
    cyc = cycle3d(0.0, 0.0, 2.0, 0.0, samples=360)
    assert cyc.fractions["open"] == pytest.approx(1 / 3, abs=1 / 360)
    assert cyc.regime == "stick-open" and cyc.energy == 0.0
    np.testing.assert_allclose(np.degrees(cyc.transitions), [120.0, 240.0], atol=1.0)
    assert cyc.transition_kinds == ("stick-to-open", "open-to-stick")
    np.testing.assert_allclose(cyc.f[:, 2], np.maximum(0.0, 1.0 + 2.0 * np.cos(cyc.theta)), atol=1e-14)


def test_energy_equals_the_friction_work():
    """Periodic cycle: the elastic energy returns, so W = closed integral of f_t . du_t (trapezoid on
    a 20000-gon, O(M^-2): 1e-4 relative)."""
    for args in [(2.0, 0.5, 1.5, 0.0), (2.0, 0.5, 1.5, 90.0), (3.0, 1.0, 0.6, -40.0)]:
        cyc = cycle3d(*args, samples=20000)
        du = np.diff(cyc.u[:, :2], axis=0)
        fm = 0.5 * (cyc.f[1:, :2] + cyc.f[:-1, :2])
        work = float(np.sum(fm * du))
        assert cyc.success and cyc.energy > 0
        assert cyc.energy == pytest.approx(work, rel=1e-4)


@settings(deadline=None, max_examples=25)
@given(a=st.floats(0.0, 6.0), b=st.floats(0.0, 6.0), c=st.floats(0.0, 3.0), psi=st.floats(-180.0, 180.0))
def test_cycle_invariants(a, b, c, psi):
    """|f_t| <= n, n = max(0, 1 + z), f_t = 0 while open, fractions sum to 1, energy >= 0,
    phases consistent with the forces."""
    cyc = cycle3d(a, b, c, psi, samples=256)
    assert cyc.success
    n = cyc.f[:, 2]
    np.testing.assert_allclose(n, np.maximum(0.0, 1.0 + cyc.u[:, 2]), atol=1e-14)
    ft = np.hypot(cyc.f[:, 0], cyc.f[:, 1])
    assert np.all(ft <= n * (1 + 1e-12) + 1e-14)
    assert np.all(ft[cyc.phase == "open"] == 0.0) and np.all(n[cyc.phase == "open"] == 0.0)
    assert np.all(n[cyc.phase != "open"] > 0.0)
    assert sum(cyc.fractions.values()) == pytest.approx(1.0)
    assert cyc.energy >= 0.0
    assert len(cyc.transitions) == len(cyc.transition_kinds)


def test_cli_json_and_plot(run, tmp_path):
    png = tmp_path / "t3.png"
    rc, out, err = run("trajectory3d", 2, 0.5, "--normal-amplitude", 1.5, "--normal-phase", 90,
                       "--samples", 720, "--plot", png, "--json")
    assert rc == 0 and err == ""
    d = json.loads(out)
    cyc = cycle3d(2.0, 0.5, 1.5, 90.0, samples=720)
    assert d["regime"] == cyc.regime == "stick-slip-open"
    assert d["fractions"] == cyc.fractions and d["energy"] == cyc.energy
    assert d["transition_kinds"] == list(cyc.transition_kinds)
    assert d["transitions_deg"] == pytest.approx(np.degrees(cyc.transitions).tolist())
    assert d["normal_load_min"] == 0.0 and d["normal_load_max"] == pytest.approx(2.5, rel=1e-12)
    assert d["success"] is True and d["file"] == str(png)
    assert png.read_bytes()[:8] == PNG_MAGIC


def test_cli_text(run, tmp_path):
    rc, out, _ = run("trajectory3d", 0.5, 0.3, "--plot", tmp_path / "t.png")
    assert rc == 0 and "stuck" in out and "plot written to" in out


@pytest.mark.parametrize("argv, match", [
    (["-1", "0.5"], "`a` must be >= 0"),
    (["1", "0.5", "--normal-amplitude", "-2"], "`c` must be >= 0"),
    (["1", "0.5", "--normal-phase", "nan"], "`phase_deg` must be finite"),
    (["1", "0.5", "--samples", "8"], "`samples` must be"),
])
def test_cli_bad_input_exit_2(run, tmp_path, argv, match):
    png = tmp_path / "x.png"
    rc, out, err = run("trajectory3d", *argv, "--plot", png, "--json")
    assert rc == 2 and match in json.loads(out)["error"] and "Traceback" not in err
    assert not png.exists()


def test_cli_not_periodic_exit_1(run, tmp_path, monkeypatch):
    """A state that does not become periodic (two cycles allowed; a = 2, b = 0.5 needs 6)
    exits 1 with the JSON still printed."""
    real = plots3d.cycle3d
    monkeypatch.setattr(plots3d, "cycle3d", lambda *a, **k: real(*a, max_cycles=2, **k))
    rc, out, err = run("trajectory3d", 2.0, 0.5, "--plot",
                       tmp_path / "t.png", "--json")
    d = json.loads(out)
    assert rc == 1 and d["success"] is False and "did not repeat" in d["message"] and "warning" in err


def test_plot_legends_name_the_bands_and_lie_outside_the_data():
    """Issue 19: the stick/slip/open bands of the right panel were not in any legend, and the
    legend lay over the curves.  Each panel's legend lists what is drawn (the phases, the
    transition markers; the shaded bands and the curves) and its box, as drawn, does not meet
    the panel's data area."""
    import matplotlib.pyplot as plt

    cyc = cycle3d(2.0, 0.5, 1.5, 30.0, samples=360)
    assert cyc.regime == "stick-slip-open"
    fig = plots3d.plot_cycle3d(cyc)
    try:
        ax, bx = fig.axes
        left = [t.get_text() for t in ax.get_legend().get_texts()]
        right = [t.get_text() for t in bx.get_legend().get_texts()]
        assert {"stick", "into slip", "opening", "closing"} <= set(left)
        assert {"stick (shaded)", "slip (shaded)", "open (shaded)", "transition"} <= set(right)
        fig.canvas.draw()
        rend = fig.canvas.get_renderer()
        for a in (ax, bx):
            leg = a.get_legend().get_window_extent(rend)
            assert not leg.overlaps(a.get_window_extent(rend)), a
            for ln in a.get_lines():                      # nor any drawn curve
                if len(ln.get_xdata()):
                    assert not leg.overlaps(ln.get_window_extent(rend))
    finally:
        plt.close(fig)


def test_slowly_contracting_cycle_is_found_by_newton():
    """CI's Hypothesis run found ``(a, b, c, psi) = (1, 0.5, 0.5, 0)``: the cycle barely slips and
    plain iteration did not repeat the start force to 1e-12 within 2000 cycles.  Newton's method on
    the cycle map finishes it.  Checks: one more cycle from the returned start force repeats it to
    ``tol`` (periodicity, computed here); at ``a = 1.001`` the force agrees with plain iteration run
    to 60000 cycles (the independent reference; it stops at 2496) to 1e-9, the distance to the
    fixed point at which a contraction this slow meets the 1e-12 step criterion."""
    from contact.law3d import Contact3D

    cyc = cycle3d(1.0, 0.5, 0.5, 0.0, samples=256)
    assert cyc.success and 1940 < cyc.cycles <= 2000, cyc.message
    law = Contact3D(1.0, 1.0, 1.0, 1.0)
    again = law.simulate_path(cyc.u[1:], law.initial_state(cyc.u[0], cyc.f[0, :2]))
    assert np.max(np.abs(again.state.f - cyc.f[0, :2])) <= 1e-12
    newton = cycle3d(1.001, 0.5, 0.5, 0.0, samples=256)
    plain = cycle3d(1.001, 0.5, 0.5, 0.0, samples=256, max_cycles=60000)
    assert newton.success and newton.cycles <= 2000 and plain.success and plain.cycles > 2000
    np.testing.assert_allclose(newton.f, plain.f, rtol=0, atol=1e-9)
    assert newton.energy == pytest.approx(plain.energy, rel=1e-6)
