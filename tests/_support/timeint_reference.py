"""Regression cases of the time integrators and the co-simulation, pinned to commit d77521b.

The refactoring of issue 10 must not change what ``time_integrate``,
``time_integrate_contacts`` and ``cosimulate`` compute.  This module defines
a few cases of each (stick-slip, gross slip, stuck, anisotropic ``k``, two
contacts, a time-varying normal load, harmonic-balance starts; for the
co-simulation every coupling), the summary recorded of each result, and
their comparison.  Most cases run a fixed number of periods
(``min_periods = max_periods``), so that the stopping criterion cannot turn a
round-off difference into a different trajectory length; the converged cases
pin the period count too.

The reference values (``tests/oscillator/timeint/data/reference_d77521b.json``
and ``tests/oscillator/cosim/data/reference_d77521b.json``) come from the
pre-refactor implementation, commit d77521b.  Regenerate them from a checkout
of that commit (only public API paths are used)::

    PYTHONPATH=<checkout> python tests/_support/timeint_reference.py OUT.json [FMU_BUILD_DIR]

(without ``FMU_BUILD_DIR`` the co-simulation cases are skipped).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

#: Tolerance of the comparison (relative to the largest magnitude of each recorded quantity).
#: The refactoring keeps every arithmetic operation, so the results are expected bit for bit
#: (measured: identical); 1e-10 leaves room for a round-off-level difference of a reordered
#: evaluation (e.g. another fused multiply-add) amplified over the 10^4 steps of a damped,
#: contracting recursion, and is five orders below the discretisation error (1e-5 at 1024 steps).
RTOL = 1e-10

_KANI = [[20.0, 5.0], [5.0, 10.0]]


def _system():
    from oscillator import ModalSystem

    return ModalSystem.yang_menq()


def ti_cases():
    """``name -> (contact, freq_hz, kwargs)`` of :func:`oscillator.time_integrate`."""
    from oscillator import ContactSpec

    return {
        "stick_slip_converged": (5.0, 1.3, {}),
        "gross_slip_fixed": (0.5, 1.1, dict(steps_per_period=256, min_periods=40, max_periods=40)),
        "stuck_fixed": ("stuck", 1.35, dict(steps_per_period=128, min_periods=30, max_periods=30)),
        "aniso_fixed": (ContactSpec(np.array([[20.0, 3.0], [3.0, 12.0]]), 0.5, 5.0), 1.3,
                        dict(steps_per_period=512, min_periods=25, max_periods=25)),
        "hb_start": (20.0, 1.5, dict(steps_per_period=400, tol=1e-6, initial="HB")),
    }


def tic_cases():
    """``name -> (contacts, freq_hz, kwargs)`` of :func:`oscillator.time_integrate_contacts`."""
    from oscillator import ModalContact

    s = _system()
    c_ani = ModalContact(s.mode_shape, np.array(_KANI), 0.5, 2.0, substeps=4)
    c2 = ModalContact(np.array([[0.5, 0.2], [0.3, -0.6]]), 15.0, 0.4, 1.0, name="tip")
    c_var = ModalContact(s.mode_shape, 20.0, 0.5, [1.0, 1.3])
    return {
        "iso_converged": (5.0, 1.3, dict(steps_per_period=512)),
        "two_contacts_fixed": ([c_ani, c2], 1.1, dict(steps_per_period=512, min_periods=30, max_periods=30)),
        "varying_load_fixed": (c_var, 1.1, dict(steps_per_period=512, min_periods=30, max_periods=30)),
        "mhb_start": (c_ani, 1.3, dict(steps_per_period=512, initial="MHB")),
    }


def cosim_cases():
    """``name -> (normal_load, freq_hz, kwargs)`` of :func:`oscillator.cosim.cosimulate`."""
    fixed = dict(steps_per_period=200, min_periods=8, max_periods=8)
    return {
        "gs_fixed": (5.0, 1.3, dict(fixed)),
        "jacobi_fixed": (5.0, 1.3, dict(fixed, coupling="jacobi")),
        "iterative_fixed": (5.0, 1.3, dict(fixed, iterate=True)),
        "gs_converged": (1.0, 1.3, dict(steps_per_period=200, tol=1e-4)),
        "hb_start": (20.0, 1.5, dict(steps_per_period=400, tol=1e-6, max_periods=600, initial="HB")),
    }


def _c(z) -> list:
    return [float(z.real), float(z.imag)]


def ti_summary(r) -> dict:
    """What is pinned of a ``TimeIntResult`` (also of a ``CosimResult``)."""
    return dict(X=_c(r.X), Y=_c(r.Y), amp_x_p2p=r.amp_x_p2p, amp_y_p2p=r.amp_y_p2p, a=r.a, b=r.b,
                aspect_ratio=r.aspect_ratio, energy_per_cycle=r.energy_per_cycle, work_in=r.work_in,
                energy_damping=r.energy_damping, cycles=r.cycles,
                periodicity_residual=r.periodicity_residual, success=r.success,
                state=list(r.state), x_samples=list(r.x[::37]), f_samples=list(r.f[::41].ravel()),
                slip_end=float(r.slip[-1]))


def tic_summary(r) -> dict:
    """What is pinned of a ``ContactsTimeIntResult``."""
    return dict(X=_c(r.X), Y=_c(r.Y), amp_x_p2p=r.amp_x_p2p, amp_y_p2p=r.amp_y_p2p, cycles=r.cycles,
                success=r.success, periodicity_residual=r.periodicity_residual,
                harmonics=[_c(z) for z in r.harmonics[:4].ravel()],
                force_harmonics=[_c(z) for z in r.force_harmonics[:4].ravel()],
                state=list(r.state), f_samples=list(r.f[::53].ravel()))


def cosim_summary(r) -> dict:
    d = ti_summary(r)
    d.update(iterations=r.iterations, max_iterations_used=r.max_iterations_used, steps=r.steps,
             q_samples=list(r.q[::37].ravel()))
    return d


def run_ti(name: str):
    from oscillator import hb_point, time_integrate

    s = _system()
    load, f, kw = ti_cases()[name]
    if kw.get("initial") == "HB":
        kw["initial"] = hb_point(s, load, f)
    return time_integrate(s, load, f, **kw)


def run_tic(name: str):
    from oscillator import mhb_point, time_integrate_contacts

    s = _system()
    cts, f, kw = tic_cases()[name]
    if kw.get("initial") == "MHB":
        kw["initial"] = mhb_point(s, cts, f, harmonics=5, samples=128)
    return time_integrate_contacts(s, cts, f, **kw)


def run_cosim(name: str, pair):
    from oscillator import hb_point
    from oscillator.cosim import cosimulate

    load, f, kw = cosim_cases()[name]
    if kw.get("initial") == "HB":
        kw["initial"] = hb_point(_system(), load, f)
    return cosimulate(load, f, fmus=pair, **kw)


def load_reference(path: Path) -> dict:
    with open(path, encoding="utf-8") as fh:
        return json.load(fh)


#: Absolute tolerance of ``periodicity_residual``: it is a relative change of the state over one
#: period (a difference of nearly equal O(1) numbers), so its own round-off is absolute, about
#: eps times the cycle count; since the oscillator FMU's matrix exponential moved from scipy to
#: the shared Pade kernel (agreeing to ~1e-14 relative, tests/oscillator/model/
#: test_discretize_kernels.py) it moves by ~5e-15 at a residual of 7.5e-7.  The ``mhb_start``
#: case starts from a multi-harmonic balance solution, whose round-off follows the linear solver:
#: since the continuation solves by LAPACK (issue 20) instead of the hand-written elimination,
#: that start moves by ~1e-13 relative (its harmonics ``X``: 7.9e-15 at 0.07) and the residual
#: (5.9e-10 there) by 1.8e-13, the same order: hence 1e-12, still 3e-3 of that residual.
RESIDUAL_ATOL = 1e-12


def assert_matches(got: dict, ref: dict, rtol: float = RTOL) -> None:
    """Every recorded quantity of ``got`` equals ``ref``: integers and flags exactly, floats to
    ``rtol`` relative to the largest magnitude of that quantity (``periodicity_residual`` to
    :data:`RESIDUAL_ATOL` absolute)."""
    assert set(got) == set(ref), set(got) ^ set(ref)
    for key, want in ref.items():
        have = got[key]
        if isinstance(want, (bool, int)) and not isinstance(want, float):
            assert have == want, (key, have, want)
            continue
        a = np.asarray(have, dtype=float)
        b = np.asarray(want, dtype=float)
        assert a.shape == b.shape, (key, a.shape, b.shape)
        scale = float(np.max(np.abs(b))) if b.size else 0.0
        err = float(np.max(np.abs(a - b))) if b.size else 0.0
        tol = max(rtol * scale, RESIDUAL_ATOL) if key == "periodicity_residual" else rtol * scale
        assert err <= tol, (key, err, scale)


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    out = {"_meta": {"source": "pre-refactor implementation, commit d77521b"}}
    for name in ti_cases():
        out["ti_" + name] = ti_summary(run_ti(name))
    for name in tic_cases():
        out["tic_" + name] = tic_summary(run_tic(name))
    if len(argv) > 1:
        from oscillator.cosim import FMUPair

        sys.path.insert(0, str(Path.cwd()))
        import build_fmu

        paths = build_fmu.build_cached(argv[1])
        with FMUPair(paths["contact"], paths["oscillator"]) as pair:
            for name in cosim_cases():
                out["cosim_" + name] = cosim_summary(run_cosim(name, pair))
    with open(argv[0], "w", encoding="utf-8") as fh:
        json.dump(out, fh, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
