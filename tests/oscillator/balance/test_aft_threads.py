"""The AFT's contacts in Numba's threads, and the evaluation without the Jacobian (issue 20).

Reference: the one-thread evaluation (``aft_eval``, 2D and 3D contacts) and the evaluation with
the Jacobian; every comparison is exact (``array_equal``): each contact is computed by the
same kernel code with its own scratch and writes only its own rows, and the force path does
not depend on ``want_jac``.  ``PARALLEL_MIN_SAMPLES`` (contacts x samples) is lowered so
that a few contacts take the parallel path.
"""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
import threading
from pathlib import Path

import numba
import numpy as np
import pytest

from contact.validation import FrictionInputError
from oscillator.balance import aft as A
from oscillator.model import ModalContact

ROOT = Path(__file__).resolve().parents[3]
H, S = 3, 32
Z2, Z3 = np.zeros((1, 2)), np.zeros((1, 3))
KANI = [[20.0, 5.0], [5.0, 10.0]]
#: 2D: stick-slip, slip, anisotropic, separating n(t), free, stuck, stuck throughout.
C2 = [ModalContact(Z2, 20.0, 0.5, 2.0), ModalContact(Z2, 20.0, 0.5, 0.3), ModalContact(Z2, KANI, 0.5, 2.0),
      ModalContact(Z2, 20.0, 0.5, [1.0, 0.8 + 0.9j, 0.2j]), ModalContact(Z2, 20.0, 0.5, 0.0),
      ModalContact(Z2, 20.0, 0.5, "stuck"), ModalContact(Z2, 20.0, 0.5, 100.0)]
#: 3D: separating, stick-slip, frictionless, stuck throughout.
C3 = [ModalContact(Z3, 20.0, 0.5, kn=40.0, n0=1.0), ModalContact(Z3, 20.0, 0.5, kn=40.0, n0=8.0),
      ModalContact(Z3, 20.0, 0.0, kn=40.0, n0=1.0), ModalContact(Z3, 20.0, 0.5, kn=40.0, n0=500.0)]
CASES = {"2d": C2, "mixed": C2 + C3}
THREADS = min(2, numba.config.NUMBA_NUM_THREADS)
needs_threads = pytest.mark.skipif(THREADS < 2, reason="NUMBA_NUM_THREADS < 2: no parallel path")


def _motion(contacts):
    rng = np.random.default_rng(7)
    d = 3 if any(c.is_3d for c in contacts) else 2
    U = 0.01 * rng.normal(size=(len(contacts), d, 2 * H + 1))
    U[:, :, 1:3] += 0.3 * rng.normal(size=(len(contacts), d, 2))
    U[:, 2 % d, 1:3] *= 0.1 if d == 3 else 1.0        # normal motion: opens the n0 = 1 contact only
    return U


def _evaluate(contacts, want_jac=True):
    aft = A.AFT(contacts, H, S)
    U = _motion(contacts)
    fhat, dF = aft(U, want_jac)
    return aft, [fhat.copy(), dF.copy(), aft.fout.copy(), aft.info.copy()]


@pytest.fixture
def spy(monkeypatch):
    """Records the calls of the parallel kernel (``AFT.__call__`` looks it up at every call) as
    ``"2d"`` or ``"3d"`` (the contacts' coordinates)."""
    calls = []
    fn = A.aft_eval_parallel
    monkeypatch.setattr(A, "aft_eval_parallel", lambda *a: (calls.append(f"{a[0].shape[1]}d"), fn(*a))[1])
    return calls


@pytest.fixture
def threads():
    numba.set_num_threads(THREADS)
    yield
    numba.set_num_threads(THREADS)


@needs_threads
@pytest.mark.parametrize("case", list(CASES))
def test_parallel_equals_serial_bit_for_bit(case, monkeypatch, spy, threads):
    """Every output of the threaded evaluation (forces, Jacobians, samples, info) equals the
    one-thread evaluation exactly, over a mix of stick-slip, slip, anisotropic, separating,
    free, stuck and open 3D contacts."""
    monkeypatch.setattr(A, "PARALLEL_MIN_SAMPLES", 10 ** 9)
    aft, serial = _evaluate(CASES[case])
    assert spy == []
    assert {"stick-slip", "separating", "free", "stuck"} <= set(aft.regimes())
    monkeypatch.setattr(A, "PARALLEL_MIN_SAMPLES", 2 * S)
    _, par = _evaluate(CASES[case])
    assert sorted(set(spy)) == (["2d", "3d"] if case == "mixed" else ["2d"])
    for a, b in zip(serial, par):
        np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("case", list(CASES))
@pytest.mark.parametrize("parallel", [False, True])
def test_without_jacobian_same_forces_and_no_jacobian_work(case, parallel, monkeypatch, threads):
    """``want_jac=False``: forces, samples and info bit for bit those with the Jacobian, and
    ``dF`` is not written (before issue 20 the kernels built it anyway)."""
    monkeypatch.setattr(A, "PARALLEL_MIN_SAMPLES", 2 * S if parallel else 10 ** 9)
    aft, ref = _evaluate(CASES[case])
    aft.dF[:] = 7.0
    fhat, dF = aft(_motion(CASES[case]), want_jac=False)
    assert dF is aft.dF and np.all(dF == 7.0)
    for a, b in zip([fhat, aft.fout, aft.info], [ref[0], ref[2], ref[3]]):
        np.testing.assert_array_equal(a, b)


@needs_threads
def test_thread_count_and_threshold_are_respected(monkeypatch, spy, threads):
    """One Numba thread (``numba.set_num_threads(1)``), less work (contacts x samples) than
    the threshold or a single contact: the one-thread kernel; otherwise the parallel one."""
    monkeypatch.setattr(A, "PARALLEL_MIN_SAMPLES", len(C2) * S)
    numba.set_num_threads(1)
    _evaluate(C2)
    assert spy == []
    numba.set_num_threads(2)
    _evaluate(C2[:-1])
    assert spy == []
    _evaluate(C2)
    assert spy == ["2d"]
    monkeypatch.setattr(A, "PARALLEL_MIN_SAMPLES", S)       # one contact is never split
    _evaluate(C2[:1])
    assert spy == ["2d"]


@pytest.mark.parametrize("case", list(CASES))
def test_parallel_switch(case, monkeypatch, spy, threads):
    """``AFT(..., parallel=True)`` runs the threaded kernel whatever the threshold, the thread
    count or the number of contacts, ``parallel=False`` never, ``None`` by the threshold (the
    attribute may change between calls); all bit for bit the same.  Anything else is refused."""
    monkeypatch.setattr(A, "PARALLEL_MIN_SAMPLES", 10 ** 9)
    cs = CASES[case]
    U = _motion(cs)
    aft = A.AFT(cs, H, S, parallel=False)
    ref = [a.copy() for a in aft(U)] + [aft.fout.copy(), aft.info.copy()]
    assert spy == [] and aft.parallel is False
    numba.set_num_threads(1)
    for parallel, calls in ((True, ["2d", "3d"] if case == "mixed" else ["2d"]), (None, [])):
        spy.clear()
        aft.parallel = parallel
        out = [a.copy() for a in aft(U)] + [aft.fout.copy(), aft.info.copy()]
        assert sorted(spy) == calls
        for a, b in zip(ref, out):
            np.testing.assert_array_equal(a, b)
    one = A.AFT(cs[:1], H, S, parallel=True)
    one(_motion(cs[:1]))
    assert spy == ["2d"]
    for bad in (1, "yes", 0.0):
        with pytest.raises(FrictionInputError, match="`parallel` must be None, True or False"):
            A.AFT(cs, H, S, parallel=bad)


@needs_threads
def test_from_other_threads(monkeypatch, spy, threads):
    """From a non-main thread the evaluation is the same; while another thread holds the
    parallel region, a caller runs its contacts in its own thread (no second region)."""
    monkeypatch.setattr(A, "PARALLEL_MIN_SAMPLES", 2 * S)
    _, ref = _evaluate(C2)
    out = {}

    def work(key):
        out[key] = _evaluate(C2)[1]

    with A._PARALLEL_LOCK:
        t = threading.Thread(target=work, args=("busy",))
        t.start()
        t.join()
    assert spy == ["2d"]            # only the main thread's reference
    t = threading.Thread(target=work, args=("free",))
    t.start()
    t.join()
    assert spy == ["2d"] * 2
    for key in ("busy", "free"):
        for a, b in zip(ref, out[key]):
            np.testing.assert_array_equal(a, b)


@needs_threads
def test_concurrent_calls_with_the_workqueue_layer():
    """Numba's workqueue threading layer aborts the process on concurrent parallel regions
    (measured: SIGABRT, "Concurrent access has been detected"); three Python threads
    evaluating many-contact AFTs at once run to the end with the same results.  Before that,
    a one-contact AFT has not started Numba's thread pool (no threading layer yet)."""
    code = textwrap.dedent(f"""
        import threading, numpy as np, numba
        from oscillator.balance import aft as A
        from oscillator.model import ModalContact
        A.PARALLEL_MIN_SAMPLES = {2 * S}
        cs = [ModalContact(np.zeros((1, 2)), 20.0, 0.5, 0.5 + 0.1 * i) for i in range(8)]
        U = np.random.default_rng(1).normal(size=(8, 2, {2 * H + 1}))
        A.AFT(cs[:1], {H}, {S})(U[:1])
        try:                                   # one contact: Numba's thread pool is not started
            numba.threading_layer()
            raise SystemExit("a thread pool for one contact")
        except ValueError:
            pass
        ref = A.AFT(cs, {H}, {S})(U)[0].copy()
        assert numba.threading_layer() == "workqueue"
        bad = []
        def run():
            aft = A.AFT(cs, {H}, {S})
            for _ in range(200):
                if not np.array_equal(aft(U)[0], ref):
                    bad.append(1)
        ts = [threading.Thread(target=run) for _ in range(3)]
        [t.start() for t in ts]
        [t.join() for t in ts]
        print("ok", len(bad))
    """)
    env = dict(os.environ, NUMBA_THREADING_LAYER="workqueue", NUMBA_NUM_THREADS="2",
               PYTHONPATH=os.pathsep.join([str(ROOT), *filter(None, [os.environ.get("PYTHONPATH")])]))
    p = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr[-2000:]
    assert p.stdout.split() == ["ok", "0"]
