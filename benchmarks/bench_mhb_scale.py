"""Multi-harmonic balance at scale: ms per converged point on random modal models (issue 20).

Random modal models (seeded): ``N`` modes (1-10 Hz band starting at 1 Hz, unit masses,
1 % damping, modal forces on every mode), ``C`` 2D contacts with random mode shapes, the
paper's ``k = 20 N/m`` and ``mu = 0.5``, each normal load set so that the contact is in
stick-slip near the first resonance (``mu n`` a third of the force the stuck-free linear
response would need).  ``multi_harmonic_balance`` (H = 5, S = 256 by default) on a short
sweep through the first resonance peak (0.97-1.00 of the first natural frequency with the
contacts stuck; the peak is at about 0.988), after a warm-up on a small model (JIT / cache load).
``--fe C``: the FE benchmark structure (:func:`oscillator.model.friction_beam`, ``C`` 3D contacts)
on 0.97-1.01 of its stuck first bending frequency.

Per case it prints: unknowns (``2 C (2H + 1)``), ms per converged point, points, Newton
iterations per point, residual evaluations per point (counted at ``MHBProblem.__call__``),
the share of the time inside those evaluations (AFT + Jacobian assembly), and the time of one
LAPACK LU (``scipy.linalg.lu_factor``) of a dense matrix of the bordered size for comparison.
No assertions: the figures are printed, ``docs/mhb.md`` ("Speed at scale") quotes them.

BLAS threads: ``$FRICTIONFMU_BENCH_THREADS`` (default 1; an ``OPENBLAS_NUM_THREADS`` set by the
caller wins).

Run::

    nice python benchmarks/bench_mhb_scale.py                        # 20/16, 50/16, 50/64, 100/100
    nice python benchmarks/bench_mhb_scale.py --cases 100x100 --freqs 3
"""

from __future__ import annotations

import argparse
import os
import time

#: BLAS/LAPACK threads (before numpy is imported): ``$FRICTIONFMU_BENCH_THREADS``, default 1
#: (one core, as the other MHB figures; several threads on a shared loaded machine made a
#: 353-unknown LU 100x slower); an ``OPENBLAS_NUM_THREADS`` etc. of the caller wins.
THREADS = os.environ.get("FRICTIONFMU_BENCH_THREADS", "1")
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, THREADS)

import numpy as np  # noqa: E402
import scipy.linalg  # noqa: E402

import smoke  # noqa: E402


def model(modes: int, contacts: int, seed: int = 0):
    """A random modal model with ``contacts`` 2D contacts loaded in stick-slip near mode 1."""
    import oscillator as o
    from oscillator.model import ModalContact

    rng = np.random.default_rng(seed)
    fr = np.sort(np.concatenate([[1.0], rng.uniform(1.5, 10.0, modes - 1)]))
    m = np.ones(modes)
    zeta = np.full(modes, 0.01)
    q = rng.uniform(0.5, 1.0, modes)
    shapes = [rng.normal(size=(modes, 2)) / np.sqrt(modes) for _ in range(contacts)]
    w = 2 * np.pi * fr[0]
    wr = 2 * np.pi * fr
    X = q / (m * (wr ** 2 - w ** 2 + 2j * zeta * wr * w))        # linear response at f_1, no contact
    k, mu = 20.0, 0.5
    cs = []
    for i, ph in enumerate(shapes):
        u = np.abs(ph.T @ X).max()
        cs.append(ModalContact(ph, k, mu, max(k * u / mu / 3.0, 1e-3), name=f"c{i}"))
    s = o.ModalSystem(m, fr, zeta, shapes[0], q, contacts=tuple(cs))
    return s


def stuck_frequency(s) -> float:
    """First natural frequency [Hz] of ``s`` with its contacts stuck (tangential ``k``; 3D: ``kn``)."""
    Phi = np.column_stack([c.mode_shape for c in s.contacts])
    d = Phi.shape[1] // len(s.contacts)
    Kc = np.zeros((Phi.shape[1], Phi.shape[1]))
    for i, c in enumerate(s.contacts):
        Kc[d * i:d * i + 2, d * i:d * i + 2] = c.k
        if d == 3:
            Kc[d * i + 2, d * i + 2] = c.kn
    K = np.diag(s.mass * s.omega ** 2) + Phi @ Kc @ Phi.T
    w2 = scipy.linalg.eigh(K, np.diag(s.mass), eigvals_only=True)[0]
    return float(np.sqrt(w2) / (2 * np.pi))


class _Count:
    """Counts and times the residual evaluations (``__call__`` of both MHB problem classes)."""

    def __init__(self) -> None:
        from oscillator.balance import mhb_problem

        self.n = 0
        self.t = 0.0
        for cls in (mhb_problem.MHBProblem, mhb_problem.ModalMHBProblem):
            self._wrap(cls)

    def _wrap(self, cls) -> None:
        orig = cls.__dict__["__call__"]
        count = self

        def call(prob, x):
            t = time.perf_counter()
            try:
                return orig(prob, x)
            finally:
                count.n += 1
                count.t += time.perf_counter() - t

        cls.__call__ = call

    def reset(self) -> None:
        self.n, self.t = 0, 0.0


def lu_time(n: int, repeat: int) -> float:
    """Best time [ms] of one ``scipy.linalg.lu_factor`` of a random dense (n, n) matrix."""
    a = np.random.default_rng(1).normal(size=(n, n)) + n * np.eye(n)
    best = float("inf")
    for _ in range(repeat):
        t = time.perf_counter()
        scipy.linalg.lu_factor(a, check_finite=False)
        best = min(best, time.perf_counter() - t)
    return 1e3 * best


def run_case(s, label: str, H: int, S: int, nf: int, counter: _Count, space: str = "auto",
             refine: bool = False, lu_full: bool = True, band=(0.97, 1.0)):
    """One sweep of ``s`` (contacts ``s.contacts``) over ``band`` times its stuck first frequency:
    prints a table row, returns the result."""
    import oscillator as o
    from oscillator.balance.mhb_problem import make_problem

    f = np.linspace(band[0], band[1], nf) * stuck_frequency(s)
    prob = make_problem(s, list(s.contacts), H, 4 * H + 4, space)
    n_full = prob.P * prob.M          # contact-space unknowns
    counter.reset()
    t = time.perf_counter()
    r = o.multi_harmonic_balance(s, None, f, harmonics=H, samples=S, refine_peaks=refine, space=space)
    el = time.perf_counter() - t
    P = len(r.points)
    its = float(np.mean([p.iterations for p in r.points])) if P else float("nan")
    lu_n = lu_time(prob.n + 1, 3)
    lu_f = lu_time(n_full + 1, 3 if n_full < 5000 else 1) if lu_full else float("nan")
    print(f"  {label:>10} {prob.space:>7} {n_full:>8} {prob.n:>7} {1e3 * el / max(P, 1):10.1f} {P:>6} {its:7.2f} "
          f"{counter.n / max(P, 1):8.1f} {100 * counter.t / el:7.1f} {lu_n:9.2f} {lu_f:10.1f}"
          f"  {'ok' if r.success else 'FAIL: ' + r.message}", flush=True)
    return r


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cases", nargs="*", default=["20x16", "50x16", "50x64", "100x100"],
                    help="modes x contacts (default 20x16 50x16 50x64 100x100)")
    ap.add_argument("--harmonics", type=int, default=5)
    ap.add_argument("--samples", type=int, default=256)
    ap.add_argument("--freqs", type=int, default=8, help="frequencies of the sweep (default 8)")
    ap.add_argument("--big-freqs", type=int, default=3,
                    help="frequencies for cases of more than 5000 mode-contacts (default 3)")
    ap.add_argument("--space", choices=["auto", "contact", "modal", "both"], default="auto",
                    help="MHB formulation (default auto; both: each case in contact and modal space)")
    ap.add_argument("--fe", type=int, nargs="*", default=[100],
                    help="contact nodes of FE benchmark structures (friction_beam; default 100; none: --fe)")
    ap.add_argument("--fe-modes", type=int, default=20, help="modes of the FE structures (default 20)")
    ap.add_argument("--fe-harmonics", type=int, default=7, help="H of the FE structures (default 7)")
    ap.add_argument("--refine", action="store_true",
                    help="refine the peaks (multi_harmonic_balance's default; off here: the table is per point)")
    smoke.tiny(ap, cases=["3x2"], harmonics=2, samples=32, freqs=3, space="both", fe=[4], fe_modes=4,
               fe_harmonics=2)
    a = ap.parse_args()
    import oscillator as o

    counter = _Count()
    print(f"MHB at scale: H = {a.harmonics}, S = {a.samples}, 2D contacts, {a.freqs} frequencies over 0.97-1.00 "
          f"of the stuck first frequency (FE: H = {a.fe_harmonics}, 3D contacts, 0.97-1.01); "
          f"{os.cpu_count()} logical CPUs, OPENBLAS_NUM_THREADS={os.environ['OPENBLAS_NUM_THREADS']}, "
          f"load average {os.getloadavg()[0]:.2f}; oscillator from "
          f"{os.path.dirname(o.__file__)}")
    t = time.perf_counter()
    # warm-up (JIT / cache load): both formulations, 2D and 3D contacts, the AFT on one thread and
    # (8 contacts x S = 256: aft.PARALLEL_MIN_SAMPLES) on Numba's threads
    for sp in ("contact", "modal"):
        run_case(model(3, 2), "3x2", a.harmonics, a.samples, 3, counter, sp)
        run_case(model(3, 8), "3x8", a.harmonics, a.samples, 3, counter, sp)
        for C in (2, 8):
            run_case(o.model.friction_beam(C, n_modes=4), f"FE 4x{C}", a.fe_harmonics, a.samples, 3, counter, sp,
                     band=(0.97, 1.01))
    print(f"  (warm-up above, {time.perf_counter() - t:.1f} s)")
    print("  unknowns: contact space (d C M); solved: the formulation's (modal: N M); LU: one LAPACK LU of\n"
          "  the solved size + 1 and of the contact-space size + 1")
    print(f"  {'case':>10} {'space':>7} {'unknowns':>8} {'solved':>7} {'ms/point':>10} {'points':>6} {'its/pt':>7} "
          f"{'evals/pt':>8} {'eval %':>7} {'LU [ms]':>9} {'LU full':>10}")
    spaces = ["contact", "modal"] if a.space == "both" else [a.space]
    for case in a.cases:
        modes, contacts = (int(v) for v in case.lower().split("x"))
        nf = a.big_freqs if modes * contacts > 5000 else a.freqs
        amps = []
        for sp in spaces:
            r = run_case(model(modes, contacts), case, a.harmonics, a.samples, nf, counter, sp, a.refine)
            amps.append(np.array([p.amp_x for p in r.points if p.on_grid]))
        _compare(amps)
    for C in a.fe:
        amps = []
        for sp in spaces:
            s = o.model.friction_beam(C, n_modes=a.fe_modes)
            r = run_case(s, f"FE {a.fe_modes}x{C}", a.fe_harmonics, a.samples, a.freqs, counter, sp, a.refine,
                         band=(0.97, 1.01))
            amps.append(np.array([p.amp_x for p in r.points if p.on_grid]))
        _compare(amps)


def _compare(amps) -> None:
    if len(amps) == 2 and amps[0].shape == amps[1].shape:
        print(f"  {'':>10} grid amplitudes, modal vs contact: max relative difference "
              f"{float(np.max(np.abs(amps[1] / amps[0] - 1))):.1e}", flush=True)


if __name__ == "__main__":
    main()
