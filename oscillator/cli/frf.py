"""``frictionfmu`` subcommands of the oscillator: ``frf``, ``timeint``, ``optimum``.

Added to the console script by :func:`register` (see :mod:`oscillator.cli`); each subcommand's
handler returns the JSON payload (protocol in :mod:`contact.cli_common`).

``frf``
    Frequency responses by harmonic balance for a list of normal loads
    (Figure 8), with refined peaks and their aspect ratios (Table 2);
    ``--validate`` adds time-integration points, ``--plot`` draws Figure 8
    (:func:`oscillator.report.figures.plot_figure8`).
    ``--harmonics H`` switches to the multi-harmonic balance
    (:func:`oscillator.multi_harmonic_balance`, ``--samples S``; the JSON has
    the same fields plus ``"harmonics"``); ``--model FILE`` loads a modal
    model with its contacts (``docs/mhb.md``); ``--stability`` adds the Hill stability of
    every point (``"stable"``, ``"stability_changes"``; unstable segments dashed in ``--plot``).
``timeint``
    Direct time integration at one load and frequency until periodic.
``optimum``
    The normal load that minimises the peak x amplitude over a band.
"""

from __future__ import annotations

import time

import numpy as np

from contact import FrictionInputError
from contact.cli_common import Progress, parse_int, parse_real, plot_path, save_figure

from ..balance.describing import default_provider
from ..balance.multi import multi_harmonic_balance
from ..balance.single import MAX_SCAN_LOADS, frequency_grid, harmonic_balance, optimal_normal_load
from ..model.contacts import resolve_contacts
from ..model.system import ModalSystem
from ..report.compare import compare_frf_ti, compare_hb_ti
from ..report.figures import plot_figure8
from ..timeint.contacts import time_integrate_contacts
from ..timeint.single import time_integrate
from .common import DEFAULT_LOADS, load_value, parse_normal_load, subcommand

__all__ = ["register"]


# -------------------------------------------------------------------- frf
def _frf_system(args):
    """The modal system (Table 1 or ``--model``) and the list of contact sets to trace."""
    if args.model is None:
        loads = args.normal_load if args.normal_load is not None else [parse_normal_load(x) for x in DEFAULT_LOADS]
        return ModalSystem.yang_menq(), [load_value(n) for n in loads]
    system = ModalSystem.from_file(args.model)
    if not system.contacts:
        if args.normal_load is None:
            raise FrictionInputError(
                "`--normal-load` must be given for a model file without contacts (a CSV mode table)")
        return system, [load_value(n) for n in args.normal_load]
    if args.normal_load is None:
        return system, [None]  # the model's own contacts and loads
    # every contact at each given constant load
    return system, [[c.with_normal_load(load_value(n)) for c in system.contacts] for n in args.normal_load]


def _validation_grid(args, f):
    """The ``--validate-step`` frequencies, each moved to the nearest point of the HB grid ``f``."""
    vf = frequency_grid(args.fmin, args.fmax, args.validate_step)
    idx = np.unique(np.clip(np.rint((vf - f[0]) / args.step).astype(int), 0, f.size - 1))
    return f[idx]


def _validate(args, f, items, compare_one) -> list:
    """``compare_one(item, freqs, tick)`` for every item, with one progress bar for all."""
    vf = _validation_grid(args, f)
    prog = Progress.for_args(args, "time integration")
    total = len(items) * vf.size
    done = [0]

    def tick(i, m):
        done[0] += 1
        prog(done[0], total)

    comps = [compare_one(it, vf, tick) for it in items]
    prog.close()
    return comps


#: ``frf --model`` with a 3D contact (``kn``, ``n0``) runs the MHB with this many harmonics
#: unless ``--harmonics`` is given (the single-term HB has no 3D contact).
HARMONICS_3D = 7


def _cmd_frf(args) -> dict:
    if args.harmonics is not None:
        return _cmd_frf_mhb(args)
    system, loads = _frf_system(args)
    if args.model is not None and any(c.is_3d for c in system.contacts):
        args.harmonics = HARMONICS_3D
        return _cmd_frf_mhb(args)
    if args.stability:
        raise FrictionInputError("`--stability` needs the multi-harmonic balance: give `--harmonics H` "
                                 "(Hill's method on the AFT Jacobian)")
    if args.model is not None and system.contacts:
        cs = system.contacts
        if len(cs) != 1 or not cs[0].isotropic or not cs[0].constant_load:
            raise FrictionInputError(
                "`--model` has several contacts, an anisotropic k or a time-varying normal load: "
                "use `--harmonics H` (multi-harmonic balance)")
        loads = [cs[0].label if ld is None else ld[0].label for ld in loads]
    f = frequency_grid(args.fmin, args.fmax, args.step)
    prov = default_provider(args.provider)
    prog = Progress.for_args(args, "harmonic balance")
    t0 = time.perf_counter()
    results = []
    for i, n in enumerate(loads):
        results.append(harmonic_balance(system, load_value(n), f, provider=prov))
        prog(i + 1, len(loads))
    payload = {"curves": [r.to_dict() for r in results], "provider": prov.name,
               "elapsed_s": time.perf_counter() - t0, "n_frequencies": int(f.size)}
    comps = []
    if args.validate:
        comps = _validate(args, f, results, lambda r, vf, tick: compare_hb_ti(
            system, r.normal_load, vf, hb=r, provider=prov, progress=tick))
        payload["validation"] = [c.to_dict() for c in comps]
        payload["max_abs_rel_dev"] = max(c.max_abs_rel_dev for c in comps)
    return _frf_finish(args, payload, results, comps)


def _cmd_frf_mhb(args) -> dict:
    """``frf --harmonics H``: multi-harmonic balance (AFT), same payload plus ``harmonics``."""
    if args.harmonics < 1:
        raise FrictionInputError(f"`--harmonics` must be an integer >= 1, got {args.harmonics!r}")
    system, loads = _frf_system(args)
    f = frequency_grid(args.fmin, args.fmax, args.step)
    prog = Progress.for_args(args, f"multi-harmonic balance (H = {args.harmonics})")
    t0 = time.perf_counter()
    results, sets = [], []
    for i, n in enumerate(loads):
        cts = resolve_contacts(system, n)
        sets.append(cts)
        results.append(multi_harmonic_balance(system, cts, f, harmonics=args.harmonics,
                                              samples=args.samples, stability=args.stability))
        prog(i + 1, len(loads))
    payload = {"curves": [r.to_dict() for r in results], "provider": "aft",
               "elapsed_s": time.perf_counter() - t0, "n_frequencies": int(f.size),
               "harmonics": int(args.harmonics), "samples": int(args.samples),
               "n_contacts": len(sets[0]) if sets else 0}
    comps = []
    if args.validate:
        comps = _validate(args, f, list(zip(results, sets)), lambda rc, vf, tick: compare_frf_ti(
            rc[0], vf, lambda fr: time_integrate_contacts(system, rc[1], fr), progress=tick))
        payload["validation"] = [c.to_dict() for c in comps]
        payload["max_abs_rel_dev"] = max(c.max_abs_rel_dev for c in comps)
    return _frf_finish(args, payload, results, comps)


def _frf_finish(args, payload, results, comps) -> dict:
    if args.plot:
        title = "Resonant response of the 2DOF oscillator (Yang & Menq 1998, Fig. 8)" + (
            "\nlines: harmonic balance, markers: time integration" if comps else "")
        ti = [(c.freq_hz, c.amp_x_ti) for c in comps] if comps else None
        payload["file"] = save_figure(plot_figure8(results, ti=ti, peaks=True, title=title), args.plot)
    ok = all(r.success for r in results) and all(c.success for c in comps)
    payload["success"] = ok
    if not ok:
        bad = [str(r.normal_load) for r in results if not r.success]
        payload["message"] = "harmonic balance incomplete for normal load(s) " + ", ".join(bad) if bad \
            else "a time integration did not become periodic"
    return payload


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
        if "stable" in c:
            ch = ", ".join(f"{'regained' if x['stable'] else 'lost'} at {x['freq_hz']:.4f} Hz ({x['kind']})"
                           for x in c["stability_changes"])
            rows.append(f"{'':>12} unstable at {c['stable'].count(False)} of {len(c['stable'])} grid points"
                        + (f"; {ch}" if ch else ""))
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
    system = ModalSystem.yang_menq()
    # warm-up (loads the compiled kernel) so that elapsed_s / steps_per_second are the run's
    time_integrate(system, 1.0, 1.0, steps_per_period=64, min_periods=2, max_periods=2)
    r = time_integrate(system, load_value(args.normal_load), args.freq,
                       steps_per_period=args.steps_per_period, tol=args.tol,
                       max_periods=args.max_periods)
    d = r.to_dict()
    d["steps_per_period"] = args.steps_per_period
    d["elapsed_s"] = r.elapsed
    d["steps_per_second"] = r.steps / r.elapsed if r.elapsed > 0 else None
    return d


# ---------------------------------------------------------------- optimum
def _cmd_optimum(args) -> dict:
    with Progress.for_args(args, "optimum") as prog:
        r = optimal_normal_load(fmin=args.fmin, fmax=args.fmax, step=args.step,
                                bounds=tuple(args.bounds), provider=args.provider, progress=prog,
                                xtol=args.xtol, n_scan=args.n_scan)
    return r.to_dict()


def _fmt_optimum(p: dict) -> str:
    return (f"optimal normal load n = {p['normal_load']:.4g} N: peak x amplitude "
            f"{p['peak_amp_x']:.6g} m at {p['peak_freq_hz']:.4f} Hz (b/a = {p['aspect_ratio']:.3f}); "
            f"{p['evaluations']} sweeps, {p['message']}")


# --------------------------------------------------------------- register

def _band_options(p, provider: bool = True) -> None:
    """The frequency band of an FRF (``frf``, ``optimum``) and the describing functions' provider."""
    p.add_argument("--fmin", type=parse_real, default=0.8, help="lowest frequency [Hz] (default 0.8)")
    p.add_argument("--fmax", type=parse_real, default=1.7, help="highest frequency [Hz] (default 1.7)")
    p.add_argument("--step", type=parse_real, default=0.0025, help="frequency step [Hz] (default 0.0025)")
    if provider:
        _provider_option(p)


def _provider_option(p) -> None:
    p.add_argument("--provider", choices=("auto", "table", "exact", "path"), default="auto",
                   help="describing functions: the table if available (auto), exact, or path")

@subcommand("frf", handler=_cmd_frf, format_text=_fmt_frf,
            help="frequency responses by harmonic balance (Figure 8, Table 2)")
def _register_frf(p) -> None:
    """Single-term harmonic balance of the 2DOF oscillator of Table 1 for each normal load, continued
    in frequency; peaks refined between samples."""
    p.add_argument("--normal-load", nargs="+", type=parse_normal_load, default=None,
                   metavar="N", help="normal loads [N] (numbers or 'stuck'; default: Figure 8, or the "
                   "model file's loads with --model; with --model every contact gets each load)")
    _band_options(p)
    p.add_argument("--validate", action="store_true",
                   help="also integrate in time at every --validate-step Hz and compare")
    p.add_argument("--validate-step", type=parse_real, default=0.02,
                   help="frequency step of the time-integration points [Hz] (default 0.02)")
    p.add_argument("--plot", type=plot_path, metavar="FILE.png", default=None,
                   help="draw Figure 8 (checked before any computation: a figure extension)")
    p.add_argument("--harmonics", type=parse_int, default=None, metavar="H",
                   help="multi-harmonic balance with harmonics 0..H (alternating frequency-time "
                   "evaluation of the exact contact law) instead of the single-term path")
    p.add_argument("--samples", type=parse_int, default=256, metavar="S",
                   help="AFT samples per period with --harmonics (default 256, >= 4H + 4)")
    p.add_argument("--model", metavar="FILE", default=None,
                   help="modal model with its contacts (JSON, or a CSV mode table; docs/mhb.md) "
                   "instead of Table 1")
    p.add_argument("--stability", action="store_true",
                   help="with the multi-harmonic balance: Hill stability of every point (\"stable\" in "
                   "--json, unstable segments dashed in --plot)")


@subcommand("timeint", handler=_cmd_timeint, help="direct time integration until periodic")
def _register_timeint(p) -> None:
    """Central-difference integration of the modal equations with the exact contact update, run until
    the response is periodic."""
    p.add_argument("--normal-load", type=parse_normal_load, required=True, metavar="N",
                   help="normal load [N] (a number or 'stuck')")
    p.add_argument("--freq", type=parse_real, required=True, help="excitation frequency [Hz]")
    p.add_argument("--steps-per-period", type=parse_int, default=1024, help="default 1024")
    p.add_argument("--tol", type=parse_real, default=1e-9, help="periodicity tolerance [1] (default 1e-9)")
    p.add_argument("--max-periods", type=parse_int, default=20000, help="default 20000")


@subcommand("optimum", handler=_cmd_optimum, format_text=_fmt_optimum,
            help="normal load minimising the peak x amplitude")
def _register_optimum(p) -> None:
    """Normal load that minimises the largest x amplitude over the band (Brent's method on
    harmonic-balance sweeps)."""
    _band_options(p, provider=False)
    p.add_argument("--bounds", type=parse_real, nargs=2, default=[0.2, 30.0], metavar=("LO", "HI"),
                   help="search interval [N] (default 0.2 30)")
    p.add_argument("--xtol", type=parse_real, default=1e-3, help="tolerance on n [N] (default 1e-3)")
    p.add_argument("--n-scan", type=parse_int, default=13,
                   help="loads of the coarse log-spaced scan before Brent (default 13, at most "
                   f"{MAX_SCAN_LOADS}: each is a sweep of the band)")
    _provider_option(p)


def register(subparsers) -> None:
    """Add ``frf``, ``timeint`` and ``optimum`` to the ``frictionfmu`` CLI."""
    for add in (_register_frf, _register_timeint, _register_optimum):
        add(subparsers)
