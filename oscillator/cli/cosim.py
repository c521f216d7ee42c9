"""``frictionfmu cosim``: co-simulation of the two FMUs at one frequency (fmpy master).

Added to the console script by :func:`register` (see :mod:`oscillator.cli`).  The FMUs are
``--contact-fmu`` / ``--oscillator-fmu``, else those of :func:`oscillator.cosim.default_fmu_paths`
(``$FRICTIONFMU_DIST``, ``./dist`` built from the current sources, else built once into the user
cache); with ``--native`` the native build (docs/native.md).  The JSON says which build ran
(``fmu_build``).
"""

from __future__ import annotations

from contact import FrictionInputError
from contact.cli_common import Progress, add_json_flag, parse_real

from ..cosim.fmus import default_fmu_paths
from ..cosim.master import cosimulate
from ..model.system import ModalSystem
from ..timeint.single import time_integrate

__all__ = ["register"]


def _cmd_cosim(args) -> dict:
    fmus = "native" if args.native else "pythonfmu"
    if args.contact_fmu and args.oscillator_fmu:
        contact_fmu, oscillator_fmu = args.contact_fmu, args.oscillator_fmu
    else:
        dc, do = default_fmu_paths(native=args.native)     # found, or built once into the user cache
        contact_fmu = args.contact_fmu or dc
        oscillator_fmu = args.oscillator_fmu or do
    if args.iterate and args.coupling != "gauss-seidel":
        raise FrictionInputError("`--iterate` applies to `--coupling gauss-seidel` only")
    system = ModalSystem.yang_menq()
    with Progress.for_args(args, "cosim") as bar:
        r = cosimulate(args.normal_load, args.freq, system=system, contact_fmu=contact_fmu,
                       oscillator_fmu=oscillator_fmu, fmus=fmus, steps_per_period=args.steps_per_period,
                       tol=args.tol, max_periods=args.max_periods, coupling=args.coupling,
                       iterate=args.iterate,
                       progress=lambda p, res: bar.status(f"period {p}, residual {res:.2e}"))
    d = r.to_dict()
    d["contact_fmu"] = str(contact_fmu)
    d["oscillator_fmu"] = str(oscillator_fmu)
    d["us_per_step"] = 1e6 * r.elapsed / r.steps if r.steps else None
    if args.compare:
        ti = time_integrate(system, args.normal_load, args.freq)
        d["timeint_amp_x"] = ti.amp_x
        d["timeint_amp_y"] = ti.amp_y
        d["rel_dev_amp_x"] = r.amp_x / ti.amp_x - 1.0 if ti.amp_x else None
        d["success"] = bool(r.success and ti.success)
    return d


def _fmt(p: dict) -> str:
    build = ", native FMUs" if p.get("fmu_build") == "native" else ""
    rows = [f"co-simulation ({p['coupling']}{build}) at {p['freq_hz']:g} Hz, n = {p['normal_load']:g} N: "
            f"{p['message']}",
            f"  amp_x = {p['amp_x']:.8g} m, amp_y = {p['amp_y']:.8g} m, b/a = {p['aspect_ratio']:.4f}",
            f"  {p['steps']} steps of {p['step_size']:.6g} s, {p['elapsed_s']:.2f} s "
            f"({p['us_per_step']:.1f} us per step)"]
    if "timeint_amp_x" in p:
        rows.append(f"  library time integration: amp_x = {p['timeint_amp_x']:.8g} m "
                    f"(deviation {100 * p['rel_dev_amp_x']:+.4f} %)")
    return "\n".join(rows)


def register(subparsers) -> None:
    """Add ``cosim`` to the ``frictionfmu`` CLI."""
    p = subparsers.add_parser(
        "cosim", help="co-simulate the oscillator and contact FMUs at one frequency (fmpy)",
        description="Fixed-step co-simulation of ModalOscillator2DOF.fmu and FrictionContact2D.fmu "
        "(found in dist/ or built once into the user cache) with the paper's Table 1, run until periodic.")
    p.add_argument("--normal-load", type=parse_real, required=True, metavar="N", help="normal load [N] (>= 0)")
    p.add_argument("--freq", type=parse_real, required=True, help="excitation frequency [Hz]")
    p.add_argument("--steps-per-period", type=int, default=400, help="communication steps per period (default 400)")
    p.add_argument("--tol", type=parse_real, default=1e-6, help="periodicity tolerance (default 1e-6)")
    p.add_argument("--max-periods", type=int, default=5000, help="default 5000")
    p.add_argument("--coupling", choices=("gauss-seidel", "jacobi"), default="gauss-seidel",
                   help="gauss-seidel (default) or jacobi (as libcosim's fixed-step master)")
    p.add_argument("--iterate", action="store_true",
                   help="iterate each step to a fixed point with FMU state rollback")
    p.add_argument("--compare", action="store_true",
                   help="also run the library's time integration and report the deviation")
    p.add_argument("--native", action="store_true",
                   help="run the native FMUs (dist/native/ or the user cache, `frictionfmu build-fmu --native`: no "
                   "Python at run time, same results) instead of the pythonfmu ones; --contact-fmu and "
                   "--oscillator-fmu still win")
    p.add_argument("--contact-fmu", default=None, metavar="FMU", help="default: dist/FrictionContact2D.fmu or the user cache's")
    p.add_argument("--oscillator-fmu", default=None, metavar="FMU", help="default: dist/ModalOscillator2DOF.fmu or the user cache's")
    add_json_flag(p)
    p.set_defaults(handler=_cmd_cosim, format_text=_fmt, func=_cmd_cosim)
