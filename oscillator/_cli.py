"""``frictionfmu`` subcommands of the oscillator package: ``frf``, ``timeint``, ``optimum``.

Registered by :mod:`contact.cli` through :func:`register` (see its
"Extending" notes): each subcommand's handler returns the JSON payload.

``frf``
    Frequency responses by harmonic balance for a list of normal loads
    (Figure 8), with refined peaks and their aspect ratios (Table 2);
    ``--validate`` adds time-integration points, ``--plot`` draws Figure 8.
    ``--harmonics H`` switches to the multi-harmonic balance
    (:func:`oscillator.multi_harmonic_balance`, ``--samples S``; the JSON has
    the same fields plus ``"harmonics"``); ``--model FILE`` loads a modal
    model with its contacts (``docs/mhb.md``).
``timeint``
    Direct time integration at one load and frequency until periodic.
``optimum``
    The normal load that minimises the peak x amplitude over a band.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from typing import Any

import numpy as np

from contact import FrictionInputError

__all__ = ["register"]

_DEFAULT_LOADS = ["0", "0.5", "1", "2", "5", "10", "15", "20", "stuck"]


def _load(text: str):
    t = text.strip().lower()
    if t in ("stuck", "inf", "infinity"):
        return "stuck"
    try:
        return float(t)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"invalid normal load: {text!r} (a number >= 0 or 'stuck')") from None


def _real(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"invalid number: {text!r}") from None


def _json_flag(p) -> None:
    try:
        from contact.cli import add_json_flag
        add_json_flag(p)
    except ImportError:  # pragma: no cover - contact.cli always ships add_json_flag
        p.add_argument("--json", action="store_true", help="print one JSON object on stdout")


class _Progress:
    """A progress bar on stderr, only on a terminal and without ``--json``."""

    def __init__(self, args, label: str) -> None:
        self.on = (not getattr(args, "json", False)) and sys.stderr.isatty()
        self.label = label
        self.t0 = time.perf_counter()

    def __call__(self, i: int, n: int) -> None:
        if not self.on:
            return
        w = 30
        k = int(w * i / max(n, 1))
        el = time.perf_counter() - self.t0
        sys.stderr.write(f"\r{self.label} [{'#' * k}{'.' * (w - k)}] {i}/{n} {el:5.1f}s")
        if i >= n:
            sys.stderr.write("\n")
        sys.stderr.flush()


def _label(n) -> Any:
    return "stuck" if n == "stuck" else float(n)


# -------------------------------------------------------------------- frf
def _frf_system(args):
    """The modal system (Table 1 or ``--model``) and the list of contact sets to trace."""
    from .modal import ModalSystem

    if args.model is None:
        loads = args.normal_load if args.normal_load is not None else [_load(x) for x in _DEFAULT_LOADS]
        return ModalSystem.yang_menq(), [_label(n) for n in loads]
    system = ModalSystem.from_file(args.model)
    if not system.contacts:
        if args.normal_load is None:
            raise FrictionInputError(
                "`--normal-load` must be given for a model file without contacts (a CSV mode table)")
        return system, [_label(n) for n in args.normal_load]
    if args.normal_load is None:
        return system, [None]  # the model's own contacts and loads
    # every contact at each given constant load
    return system, [[c.with_normal_load(_label(n)) for c in system.contacts] for n in args.normal_load]


def _cmd_frf(args) -> dict:
    if args.harmonics is not None:
        return _cmd_frf_mhb(args)
    from .harmonic_balance import frequency_grid, harmonic_balance
    from .describing import default_provider
    from .validation import compare_hb_ti

    system, loads = _frf_system(args)
    if args.model is not None and system.contacts:
        cs = system.contacts
        if len(cs) != 1 or not cs[0].isotropic or not cs[0].constant_load:
            raise FrictionInputError(
                "`--model` has several contacts, an anisotropic k or a time-varying normal load: "
                "use `--harmonics H` (multi-harmonic balance)")
        loads = [cs[0].label if ld is None else ld[0].label for ld in loads]
    f = frequency_grid(args.fmin, args.fmax, args.step)
    prov = default_provider(args.provider)
    prog = _Progress(args, "harmonic balance")
    t0 = time.perf_counter()
    results = []
    for i, n in enumerate(loads):
        results.append(harmonic_balance(system, _label(n), f, provider=prov))
        prog(i + 1, len(loads))
    elapsed = time.perf_counter() - t0
    curves = []
    for r in results:
        d = r.to_dict()
        curves.append(d)
    payload = {"curves": curves, "provider": prov.name, "elapsed_s": elapsed,
               "n_frequencies": int(f.size)}
    comps = []
    if args.validate:
        vf = _validation_grid(args, f)
        prog = _Progress(args, "time integration")
        total = len(results) * vf.size
        done = [0]

        def tick(i, m):
            done[0] += 1
            prog(done[0], total)

        for r in results:
            c = compare_hb_ti(system, r.normal_load, vf, hb=r, provider=prov, progress=tick)
            comps.append(c)
        payload["validation"] = [c.to_dict() for c in comps]
        payload["max_abs_rel_dev"] = max(c.max_abs_rel_dev for c in comps)
    return _frf_finish(args, payload, results, comps)


def _validation_grid(args, f):
    from .harmonic_balance import frequency_grid

    vf = frequency_grid(args.fmin, args.fmax, args.validate_step)
    # validation frequencies on the HB grid (nearest grid value)
    idx = np.unique(np.clip(np.rint((vf - f[0]) / args.step).astype(int), 0, f.size - 1))
    return f[idx]


def _frf_finish(args, payload, results, comps) -> dict:
    if args.plot:
        payload["file"] = _plot_fig8(results, comps, args.plot)
    ok = all(r.success for r in results) and all(c.success for c in comps)
    payload["success"] = ok
    if not ok:
        bad = [str(r.normal_load) for r in results if not r.success]
        payload["message"] = "harmonic balance incomplete for normal load(s) " + ", ".join(bad) if bad \
            else "a time integration did not become periodic"
    return payload


def _cmd_frf_mhb(args) -> dict:
    """``frf --harmonics H``: multi-harmonic balance (AFT), same payload plus ``harmonics``."""
    from .harmonic_balance import frequency_grid
    from .mhb import multi_harmonic_balance, resolve_contacts, time_integrate_contacts
    from .validation import Comparison

    if args.harmonics < 1:
        raise FrictionInputError(f"`--harmonics` must be an integer >= 1, got {args.harmonics!r}")
    system, loads = _frf_system(args)
    f = frequency_grid(args.fmin, args.fmax, args.step)
    prog = _Progress(args, f"multi-harmonic balance (H = {args.harmonics})")
    t0 = time.perf_counter()
    results = []
    sets = []
    for i, n in enumerate(loads):
        cts = resolve_contacts(system, n)
        sets.append(cts)
        results.append(multi_harmonic_balance(system, cts, f, harmonics=args.harmonics,
                                              samples=args.samples))
        prog(i + 1, len(loads))
    elapsed = time.perf_counter() - t0
    payload = {"curves": [r.to_dict() for r in results], "provider": "aft", "elapsed_s": elapsed,
               "n_frequencies": int(f.size), "harmonics": int(args.harmonics),
               "samples": int(args.samples), "n_contacts": len(sets[0]) if sets else 0}
    comps = []
    if args.validate:
        vf = _validation_grid(args, f)
        prog = _Progress(args, "time integration")
        total = len(results) * vf.size
        k = 0
        for r, cts in zip(results, sets):
            hx, tx, hy, ty, tis = [], [], [], [], []
            ok = True
            for fr in vf:
                cands = r.at(float(fr))
                ti = time_integrate_contacts(system, cts, float(fr))
                ok &= ti.success
                best = min(cands, key=lambda p: abs(p.amp_x - ti.amp_x)) if cands else None
                hx.append(best.amp_x if best else math.nan)
                hy.append(best.amp_y if best else math.nan)
                tx.append(ti.amp_x)
                ty.append(ti.amp_y)
                tis.append(ti)
                k += 1
                prog(k, total)
            hx, hy, tx, ty = map(np.array, (hx, hy, tx, ty))
            dev = hx / tx - 1.0
            j = int(np.nanargmax(np.abs(dev)))
            comps.append(Comparison(r.normal_load, vf, hx, tx, hy, ty, dev, float(abs(dev[j])),
                                    float(vf[j]), tis, bool(ok)))
        payload["validation"] = [c.to_dict() for c in comps]
        payload["max_abs_rel_dev"] = max(c.max_abs_rel_dev for c in comps)
    return _frf_finish(args, payload, results, comps)


def _plot_fig8(results, comps, path: str) -> str:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    markers = "so^D v<>o"
    fig, ax = plt.subplots(figsize=(7.5, 5.0))
    for i, r in enumerate(results):
        g = r.on_grid
        nl = r.normal_load
        lab = ("fully stuck" if nl == "stuck" else f"n = {nl:g}" if isinstance(nl, float)
               else f"n = {nl}")
        line, = ax.plot(r.freq_hz, r.amp_x, lw=1.2, label=lab)
        if comps:
            c = comps[i]
            ax.plot(c.freq_hz, c.amp_x_ti, ls="none", marker=markers[i % len(markers)], ms=4,
                    mfc="none", color=line.get_color())
        for pk in r.peaks:
            ax.plot([pk.freq_hz], [pk.amp_x], "k.", ms=3)
        del g
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("x amplitude [m]")
    ax.set_title("Resonant response of the 2DOF oscillator (Yang & Menq 1998, Fig. 8)"
                 + ("\nlines: harmonic balance, markers: time integration" if comps else ""))
    ax.legend(fontsize=8, ncol=2)
    ax.grid(alpha=0.3)
    try:
        fig.savefig(path, dpi=120, bbox_inches="tight")
    except OSError as exc:
        raise FrictionInputError(f"`--plot` could not be written: {exc}") from None
    finally:
        plt.close(fig)
    return path


def _fmt_frf(p: dict) -> str:
    kind = (f"multi-harmonic balance (H = {p['harmonics']}, S = {p['samples']})" if "harmonics" in p
            else f"harmonic balance ({p['provider']})")
    rows = [f"{kind}, {p['n_frequencies']} frequencies, {p['elapsed_s']:.2f} s"]
    rows.append(f"{'normal load':>12} {'peak Hz':>9} {'amp_x':>10} {'b/a':>6}")
    for c in p["curves"]:
        nl = c["normal_load"]
        name = f"{nl:g}" if isinstance(nl, float) else str(nl)
        if not c["peaks"]:
            rows.append(f"{name:>12} {'-':>9}")
        for k, pk in enumerate(c["peaks"]):
            rows.append(f"{name if k == 0 else '':>12} {pk['freq_hz']:9.4f} {pk['amp_x']:10.5f} "
                        f"{pk['aspect_ratio']:6.3f}")
    if "validation" in p:
        rows.append(("multi-" if "harmonics" in p else "") +
                    "harmonic balance vs time integration (x fundamental):")
        for v in p["validation"]:
            nl = v["normal_load"]
            name = f"{nl:g}" if isinstance(nl, float) else str(nl)
            rows.append(f"{name:>12}  max |dev| = {100 * v['max_abs_rel_dev']:.2f}% "
                        f"at {v['freq_at_max']:.4f} Hz")
    if "file" in p:
        rows.append(f"plot written to {p['file']}")
    return "\n".join(rows)


# ---------------------------------------------------------------- timeint
def _cmd_timeint(args) -> dict:
    from .modal import ModalSystem
    from .timeint import time_integrate

    system = ModalSystem.yang_menq()
    # warm-up (loads the compiled kernel) so that elapsed_s / steps_per_second are the run's
    time_integrate(system, 1.0, 1.0, steps_per_period=64, min_periods=2, max_periods=2)
    r = time_integrate(system, _label(args.normal_load), args.freq,
                       steps_per_period=args.steps_per_period, tol=args.tol,
                       max_periods=args.max_periods)
    d = r.to_dict()
    d["steps_per_period"] = args.steps_per_period
    d["elapsed_s"] = r.elapsed
    d["steps_per_second"] = r.steps / r.elapsed if r.elapsed > 0 else None
    return d


# ---------------------------------------------------------------- optimum
def _cmd_optimum(args) -> dict:
    from .harmonic_balance import optimal_normal_load

    prog = _Progress(args, "optimum")
    r = optimal_normal_load(fmin=args.fmin, fmax=args.fmax, step=args.step,
                            bounds=tuple(args.bounds), provider=args.provider, progress=prog,
                            xtol=args.xtol, n_scan=args.n_scan)
    return r.to_dict()


def _fmt_optimum(p: dict) -> str:
    return (f"optimal normal load n = {p['normal_load']:.4g} N: peak x amplitude "
            f"{p['peak_amp_x']:.6g} m at {p['peak_freq_hz']:.4f} Hz (b/a = {p['aspect_ratio']:.3f}); "
            f"{p['evaluations']} sweeps, {p['message']}")


# --------------------------------------------------------------- register
def register(subparsers) -> None:
    """Add ``frf``, ``timeint`` and ``optimum`` to the ``frictionfmu`` CLI."""
    p = subparsers.add_parser(
        "frf", help="frequency responses by harmonic balance (Figure 8, Table 2)",
        description="Single-term harmonic balance of the 2DOF oscillator of Table 1 for each "
        "normal load, continued in frequency; peaks refined between samples.")
    p.add_argument("--normal-load", nargs="+", type=_load, default=None,
                   metavar="N", help="normal loads [N] (numbers or 'stuck'; default: Figure 8, or the "
                   "model file's loads with --model; with --model every contact gets each load)")
    p.add_argument("--fmin", type=_real, default=0.8, help="lowest frequency [Hz] (default 0.8)")
    p.add_argument("--fmax", type=_real, default=1.7, help="highest frequency [Hz] (default 1.7)")
    p.add_argument("--step", type=_real, default=0.0025, help="frequency step [Hz] (default 0.0025)")
    p.add_argument("--provider", choices=("auto", "table", "exact", "path"), default="auto",
                   help="describing functions: the table if available (auto), exact, or path")
    p.add_argument("--validate", action="store_true",
                   help="also integrate in time at every --validate-step Hz and compare")
    p.add_argument("--validate-step", type=_real, default=0.02,
                   help="frequency step of the time-integration points [Hz] (default 0.02)")
    p.add_argument("--plot", metavar="FILE.png", default=None, help="draw Figure 8")
    p.add_argument("--harmonics", type=int, default=None, metavar="H",
                   help="multi-harmonic balance with harmonics 0..H (alternating frequency-time "
                   "evaluation of the exact contact law) instead of the single-term path")
    p.add_argument("--samples", type=int, default=256, metavar="S",
                   help="AFT samples per period with --harmonics (default 256, >= 4H + 4)")
    p.add_argument("--model", metavar="FILE", default=None,
                   help="modal model with its contacts (JSON, or a CSV mode table; docs/mhb.md) "
                   "instead of Table 1")
    _json_flag(p)
    p.set_defaults(handler=_cmd_frf, format_text=_fmt_frf)

    p = subparsers.add_parser(
        "timeint", help="direct time integration until periodic",
        description="Central-difference integration of the modal equations with the exact "
        "contact update, run until the response is periodic.")
    p.add_argument("--normal-load", type=_load, required=True, metavar="N",
                   help="normal load [N] (a number or 'stuck')")
    p.add_argument("--freq", type=_real, required=True, help="excitation frequency [Hz]")
    p.add_argument("--steps-per-period", type=int, default=1024, help="default 1024")
    p.add_argument("--tol", type=_real, default=1e-9, help="periodicity tolerance (default 1e-9)")
    p.add_argument("--max-periods", type=int, default=20000, help="default 20000")
    _json_flag(p)
    p.set_defaults(handler=_cmd_timeint)

    p = subparsers.add_parser(
        "optimum", help="normal load minimising the peak x amplitude",
        description="Normal load that minimises the largest x amplitude over the band "
        "(Brent's method on harmonic-balance sweeps).")
    p.add_argument("--fmin", type=_real, default=0.8)
    p.add_argument("--fmax", type=_real, default=1.7)
    p.add_argument("--step", type=_real, default=0.0025)
    p.add_argument("--bounds", type=_real, nargs=2, default=[0.2, 30.0], metavar=("LO", "HI"),
                   help="search interval [N] (default 0.2 30)")
    p.add_argument("--xtol", type=_real, default=1e-3, help="tolerance on n [N] (default 1e-3)")
    p.add_argument("--n-scan", type=int, default=13,
                   help="loads of the coarse log-spaced scan before Brent (default 13)")
    p.add_argument("--provider", choices=("auto", "table", "exact", "path"), default="auto")
    _json_flag(p)
    p.set_defaults(handler=_cmd_optimum, format_text=_fmt_optimum)
