"""``frictionfmu nlmode``: the nonlinear mode (backbone) of one mode of a model by EPMC.

``frictionfmu nlmode --model FILE --mode K --amplitude A0 A1 [--points P] [--harmonics H]
[--samples S] [--tol T] [--plot FILE.png] [--json]``: :func:`oscillator.nonlinear_mode` on the
model's own contacts, at ``P`` log-spaced modal amplitudes from ``A0`` to ``A1`` (both
included; ``P = 2``: just the two).  ``modal_amplitude`` is the amplitude of the
fundamental of the modal coordinate ``q_K`` [m] (``u = Phi^T q``, the model files'
convention).  ``--plot`` draws frequency and modal damping ratio vs amplitude.
``docs/nlmode.md``.
"""

from __future__ import annotations

import math

from contact import FrictionInputError
from contact.cli_common import Progress, parse_int, parse_real, plot_path, save_figure

from ..balance.nlmode import nonlinear_mode
from ..model.system import ModalSystem
from .common import subcommand

__all__ = ["register", "plot_backbone"]


def plot_backbone(result, title: str = ""):
    """Frequency [Hz] and modal damping ratio vs modal amplitude (log) of a :class:`NonlinearMode`.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7.0, 6.5))
    ax1 = fig.add_subplot(2, 1, 1)
    ax2 = fig.add_subplot(2, 1, 2, sharex=ax1)
    a = result.modal_amplitude
    ax1.semilogx(a, result.freq_hz, "o-", ms=3)
    ax2.semilogx(a, 100.0 * result.damping_ratio, "o-", ms=3, color="C3")
    ax1.set_ylabel("frequency [Hz]")
    ax2.set_ylabel("modal damping ratio [%]")
    ax2.set_xlabel(f"modal amplitude of q_{result.mode} (fundamental) [m]")
    for ax in (ax1, ax2):
        ax.grid(True, which="both", alpha=0.3)
    ax1.set_title(title or f"nonlinear mode {result.mode} (EPMC, H = {result.harmonics})")
    return fig


def _cmd_nlmode(args) -> dict:
    a0, a1 = args.amplitude
    if not (math.isfinite(a0) and math.isfinite(a1) and 0 < a0 < a1):
        raise FrictionInputError(f"`--amplitude` must be two modal amplitudes 0 < A0 < A1 [m], got {a0!r} {a1!r}")
    if args.points < 2:
        raise FrictionInputError(f"`--points` must be an integer >= 2, got {args.points!r}")
    system = ModalSystem.from_file(args.model)
    if not system.contacts:
        raise FrictionInputError("`--model` must define its contacts (a JSON model with \"contacts\")")
    with Progress.for_args(args, f"nonlinear mode {args.mode} (amplitudes)") as prog:
        r = nonlinear_mode(system, args.mode, [a0, a1], harmonics=args.harmonics, samples=args.samples,
                           points=args.points if args.points > 2 else 0, tol=args.tol, progress=prog)
    payload = r.to_dict()
    if args.plot:
        payload["file"] = save_figure(plot_backbone(r), args.plot)
    return payload


def _fmt_nlmode(p: dict) -> str:
    rows = [f"nonlinear mode {p['mode']} (EPMC, H = {p['harmonics']}, S = {p['samples']}): "
            f"stuck linear {p['linear_freq_hz']:.5g} Hz, D = {p['linear_damping_ratio']:.4g}; "
            f"{p['message']}, {p['elapsed_s']:.2f} s",
            f"{'amplitude':>11} {'freq Hz':>9} {'D':>9} {'E/cycle':>10}  regimes"]
    for q in p["points"]:
        rows.append(f"{q['modal_amplitude']:11.4g} {q['freq_hz']:9.5f} {q['damping_ratio']:9.5f} "
                    f"{q['energy_per_cycle']:10.4g}  {','.join(q['contact_regimes'])}")
    if "file" in p:
        rows.append(f"plot written to {p['file']}")
    return "\n".join(rows)


@subcommand("nlmode", handler=_cmd_nlmode, format_text=_fmt_nlmode,
            help="nonlinear mode (backbone: frequency and damping vs amplitude) by EPMC")
def register(p) -> None:
    """Extended periodic motion concept (Krack 2015) with the exact contact laws by AFT: frequency and
    modal damping ratio of one mode vs its modal amplitude, continued from the stuck linear mode."""
    p.add_argument("--model", metavar="FILE", required=True, help="modal model with its contacts (JSON)")
    p.add_argument("--mode", type=parse_int, required=True, metavar="K", help="mode index (0-based)")
    p.add_argument("--amplitude", type=parse_real, nargs=2, required=True, metavar=("A0", "A1"),
                   help="range of the modal amplitude of q_K's fundamental [m]")
    p.add_argument("--points", type=parse_int, default=20, metavar="P",
                   help="log-spaced amplitudes from A0 to A1, both included (default 20)")
    p.add_argument("--harmonics", type=parse_int, default=7, metavar="H", help="harmonics 0..H (default 7)")
    p.add_argument("--samples", type=parse_int, default=256, metavar="S",
                   help="AFT samples per period (default 256, >= 4H + 4)")
    p.add_argument("--tol", type=parse_real, default=1e-10,
                   help="Newton tolerance on the dimensionless residual [1] (default 1e-10)")
    p.add_argument("--plot", type=plot_path, metavar="FILE.png", default=None,
                   help="draw frequency and damping ratio vs amplitude")
