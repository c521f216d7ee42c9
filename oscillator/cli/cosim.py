"""``frictionfmu cosim``: co-simulation of the two FMUs at one frequency (fmpy master).

Added to the console script by :func:`register` (see :mod:`oscillator.cli`).  The FMUs are
``--contact-fmu`` / ``--oscillator-fmu``, else those of :func:`oscillator.cosim.default_fmu_paths`
(``$FRICTIONFMU_DIST``, ``./dist`` built from the current sources, else built once into the user
cache); with ``--native`` the native build (docs/native.md).  The JSON says which build ran:
``fmu_build`` is ``"native"`` when both FMUs are native (no Python at run time), else
``"pythonfmu"``; ``fmu_builds`` gives each FMU's, ``{"contact": ..., "oscillator": ...}`` (``--native``
with a 3D model runs the native contact with the pythonfmu ModalOscillator3D).  Every input is
checked before an FMU runs: the contact against the contact FMU's parameter limits, the frequency
against the oscillator FMU's step (:func:`oscillator.cosimulate`), the FMUs against the model (a 2D
contact needs the 2D pair, a 3D one the 3D pair).

The structure is Table 1 (``ModalSystem.yang_menq()``), or ``--model FILE``: a two-mode model
with one contact (``docs/mhb.md``).  A 3D contact (``kn``, ``n0``) runs the 3D pair
(``FrictionContact3D.fmu``, ``ModalOscillator3D.fmu``; the same :func:`oscillator.cosimulate`), with
``--normal-load`` as its preload ``n0`` (default: the model's); ``--compare`` then runs
:func:`oscillator.time_integrate_contacts` on the same model.
"""

from __future__ import annotations

from contact import FrictionInputError
from contact.cli_common import Progress, parse_int, parse_real

import dataclasses

from ..cosim.fmus import default_fmu_paths
from ..cosim.master import cosimulate
from ..model.system import ModalSystem
from ..timeint.contacts import time_integrate_contacts
from ..timeint.single import time_integrate
from .common import subcommand

__all__ = ["register"]


def _cosim_system(args):
    """``(system, contact)``: Table 1, or ``--model``'s two modes and its one contact (``None``:
    Table 1 with ``--normal-load``)."""
    if args.model is None:
        if args.normal_load is None:
            raise FrictionInputError("`--normal-load` must be given (or `--model` with its contact's load)")
        return ModalSystem.yang_menq(), None
    system = ModalSystem.from_file(args.model)
    if system.n_modes != 2 or len(system.contacts) != 1:
        raise FrictionInputError(
            f"`--model` must have 2 modes and one contact for the 2DOF FMUs, got {system.n_modes} mode(s) "
            f"and {len(system.contacts)} contact(s)")
    ct = system.contacts[0]
    if args.normal_load is not None:
        ct = ct.with_normal_load(args.normal_load)
    if not ct.is_3d and not ct.constant_load:
        raise FrictionInputError("`--normal-load` must be given: the model's contact has a time-varying "
                                 f"normal load (got {ct.label!r}), which the 2D contact FMU does not take")
    return system, ct


def _fmu_pair(args, three_d: bool):
    """The FMU paths: given, else found (or built once) by :func:`default_fmu_paths` (3D with
    ``--native``: the native FrictionContact3D.fmu beside the native 2D contact)."""
    if args.contact_fmu and args.oscillator_fmu:
        return args.contact_fmu, args.oscillator_fmu
    # a 3D contact given with --native: the oscillator as without (the 3D pair's native lookup is the contact's)
    native = args.native and not (three_d and args.contact_fmu)
    dc, do = default_fmu_paths(native=native, three_d=three_d)   # found, or built once into the user cache
    return args.contact_fmu or dc, args.oscillator_fmu or do


#: The keys of ``cosim --json`` with a 3D contact, in this order (then those of :func:`_summary`).
KEYS_3D = ("contact", "freq_hz", "n0", "amp_x", "amp_y", "amp_z", "open_fraction", "max_normal_load",
           "energy_per_cycle", "cycles", "periodicity_residual", "residual_estimate", "success", "message",
           "steps", "step_size", "steps_per_period", "coupling", "fmu_build", "fmu_builds", "elapsed_s")


def _cmd_cosim(args) -> dict:
    if args.iterate and args.coupling != "gauss-seidel":
        raise FrictionInputError("`--iterate` applies to `--coupling gauss-seidel` only")
    system, ct = _cosim_system(args)
    three_d = ct is not None and ct.is_3d
    if three_d and args.iterate:
        raise FrictionInputError("`--iterate` applies to the 2D pair only")
    if three_d:
        contact = [ct]
    else:
        contact = args.normal_load if ct is None else ct.label  # a number or "stuck"
    contact_fmu, oscillator_fmu = _fmu_pair(args, three_d)
    if ct is not None and not three_d:  # the model's one 2D contact as the system's own (what the 2DOF FMU takes)
        system = dataclasses.replace(system, mode_shape=ct.mode_shape, contact_stiffness=ct.k, mu=ct.mu,
                                     contacts=())
    with Progress.for_args(args, "cosim") as bar:
        r = cosimulate(contact, args.freq, system=system, contact_fmu=contact_fmu,
                       oscillator_fmu=oscillator_fmu, fmus="native" if args.native else "pythonfmu",
                       steps_per_period=args.steps_per_period, tol=args.tol, max_periods=args.max_periods,
                       coupling=args.coupling, iterate=args.iterate,
                       progress=lambda p, res: bar.status(f"period {p}, residual {res:.2e}"))
    if three_d:
        ti = time_integrate_contacts(system, [ct], args.freq) if args.compare else None
        full = r.to_dict()
        return _summary({k: full[k] for k in KEYS_3D}, r, contact_fmu, oscillator_fmu, ti)
    ti = time_integrate(system, contact, args.freq) if args.compare else None
    return _summary(r.to_dict(), r, contact_fmu, oscillator_fmu, ti)


def _summary(d: dict, r, contact_fmu, oscillator_fmu, ti) -> dict:
    """The JSON object: the result's ``d`` plus the FMUs, the cost per step and, with ``ti`` (the
    library's time integration of the same model), its amplitudes and the deviation."""
    d["contact_fmu"] = str(contact_fmu)
    d["oscillator_fmu"] = str(oscillator_fmu)
    d["us_per_step"] = 1e6 * r.elapsed / r.steps if r.steps else None
    if ti is not None:
        d["timeint_amp_x"] = ti.amp_x
        d["timeint_amp_y"] = ti.amp_y
        d["rel_dev_amp_x"] = r.amp_x / ti.amp_x - 1.0 if ti.amp_x else None
        d["success"] = bool(r.success and ti.success)
    return d


def _build_text(p: dict) -> str:
    """", native FMUs" (both native), ", native contact FMU, pythonfmu oscillator FMU" (mixed) or ""."""
    builds = p.get("fmu_builds") or {}
    if len(set(builds.values())) > 1:
        return "".join(f", {builds[k]} {k} FMU" for k in ("contact", "oscillator"))
    return ", native FMUs" if p.get("fmu_build") == "native" else ""


def _fmt(p: dict) -> str:
    build = _build_text(p)
    if p.get("contact") == "3d":
        rows = [f"co-simulation of the 3D pair ({p['coupling']}{build}) at {p['freq_hz']:g} Hz, "
                f"n0 = {p['n0']:g} N: {p['message']}",
                f"  amp_x = {p['amp_x']:.8g} m, amp_y = {p['amp_y']:.8g} m, amp_z = {p['amp_z']:.8g} m, "
                f"open {100 * p['open_fraction']:.1f} % of the period, max n = {p['max_normal_load']:.6g} N"]
    else:
        rows = [f"co-simulation ({p['coupling']}{build}) at {p['freq_hz']:g} Hz, n = {p['normal_load']:g} N: "
                f"{p['message']}",
                f"  amp_x = {p['amp_x']:.8g} m, amp_y = {p['amp_y']:.8g} m, b/a = {p['aspect_ratio']:.4f}"]
    rows.append(f"  {p['steps']} steps of {p['step_size']:.6g} s, {p['elapsed_s']:.2f} s "
                f"({p['us_per_step']:.1f} us per step)")
    if "timeint_amp_x" in p:
        rows.append(f"  library time integration: amp_x = {p['timeint_amp_x']:.8g} m "
                    f"(deviation {100 * p['rel_dev_amp_x']:+.4f} %)")
    return "\n".join(rows)


@subcommand("cosim", handler=_cmd_cosim, format_text=_fmt,
            help="co-simulate the oscillator and contact FMUs at one frequency (fmpy)")
def register(p) -> None:
    """Fixed-step co-simulation of ModalOscillator2DOF.fmu and FrictionContact2D.fmu (found in dist/ or
    built once into the user cache) with the paper's Table 1, or of a two-mode --model with one
    contact (a 3D contact: ModalOscillator3D.fmu and FrictionContact3D.fmu), run until periodic."""
    p.add_argument("--normal-load", type=parse_real, default=None, metavar="N",
                   help="normal load [N] (>= 0; required without --model); a 3D contact: its preload n0 "
                   "(default: the model's)")
    p.add_argument("--freq", type=parse_real, required=True, help="excitation frequency [Hz]")
    p.add_argument("--steps-per-period", type=parse_int, default=400, help="communication steps per period (default 400)")
    p.add_argument("--tol", type=parse_real, default=1e-6, help="periodicity tolerance [1] (default 1e-6)")
    p.add_argument("--max-periods", type=parse_int, default=5000, help="default 5000")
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
    p.add_argument("--model", metavar="FILE", default=None,
                   help="two-mode model with one contact (JSON; docs/mhb.md), e.g. examples/table1_3d.json "
                   "after `frictionfmu examples --out examples/` (default: Table 1)")
    p.add_argument("--contact-fmu", default=None, metavar="FMU", help="default: dist/FrictionContact2D.fmu (a 3D --model: FrictionContact3D.fmu) or the user cache's")
    p.add_argument("--oscillator-fmu", default=None, metavar="FMU", help="default: dist/ModalOscillator2DOF.fmu (a 3D --model: ModalOscillator3D.fmu) or the user cache's")
