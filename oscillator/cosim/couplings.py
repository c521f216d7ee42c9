"""The coupling schemes of the co-simulation master, as a table.

One communication step ``t -> t + h`` of the two FMUs.  The oscillator has
no direct feedthrough (its outputs ``x, y, v_x, v_y`` follow from its state);
the contact has (its force answers the current input ``u`` at once,
``fmi2DoStep`` commits that input as the start of the next segment).

==========================  =====  ===========================================================
scheme                      hold   one step
==========================  =====  ===========================================================
``gauss-seidel``            1      oscillator steps with the force ``f_k``; the contact commits
                                   ``u_k`` and answers for ``u_{k+1}`` (second order in ``h``)
``jacobi``                  1      both step with the outputs of ``t_k`` (libcosim's fixed-step
                                   algorithm); the oscillator sees the force one step late
                                   (first order in ``h``)
``gauss-seidel-iterative``  0      Gauss-Seidel iterated to a fixed point with FMU state
                                   rollback, the oscillator fed the mean ``(f_k + f_{k+1}) / 2``
                                   (the implicit trapezoidal coupling, second order)
==========================  =====  ===========================================================

(*hold*: the oscillator FMU's ``input_hold``: 1 first-order hold, 0 zero-order hold.)

Each step function advances an :class:`Exchange` (the wired FMUs and what the
scheme remembers) by one step.  The sequence of FMI calls of each scheme is
part of its definition: the results depend on it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Dict

from contact.validation import FrictionInputError

__all__ = ["COUPLINGS", "Coupling", "Exchange", "coupling_for", "step_gauss_seidel",
           "step_iterative", "step_jacobi"]


class Exchange:
    """The wired FMUs of one run and the coupling's memory.

    Attributes
    ----------
    of, cf : fmpy.fmi2.FMU2Slave
        Oscillator and contact.
    d : int
        Directions at the contact (``pair.d``): 2, or 3 for the 3D pair (``ModalOscillator3D`` and
        ``FrictionContact3D``: ``z``, ``v_z``, ``u_z``, ``f_z`` too).
    vr_fin, vr_motion, vr_u, vr_fout : list
        Value references: the oscillator's force input, its outputs
        ``x, y, v_x, v_y`` (3D: ``x, y, z, v_x, v_y, v_z``), the contact's input
        ``u_x, u_y`` (``u_z``) and its outputs ``f_x, f_y`` (``f_z``), ``dissipated_energy``.
    motion : list
        The oscillator's outputs at the current communication point.
    fb, prev_fb : list
        The contact's outputs (force on the body, energy) at the current and
        the previous point.
    fin : list
        Jacobi: the force input of the oscillator's next step.
    sweeps : int
        Oscillator steps taken (with iteration: every try counts).
    max_used : int
        Largest number of sweeps of one step.
    max_iterations : int; force_tol : float [N]
        Iterative scheme: sweeps per step at most, fixed-point tolerance.
    """

    __slots__ = ("of", "cf", "d", "vr_fin", "vr_motion", "vr_u", "vr_fout", "motion", "fb", "prev_fb",
                 "fin", "sweeps", "max_used", "max_iterations", "force_tol")

    def __init__(self, pair, motion, fb, max_iterations: int = 1, force_tol: float = 0.0) -> None:
        osc, con = pair.oscillator, pair.contact
        self.of, self.cf = osc.fmu, con.fmu
        d = self.d = pair.d
        dirs = "xyz"[:d]
        self.vr_fin = osc.refs(*(f"f_{c}" for c in dirs))
        self.vr_motion = osc.refs(*dirs, *(f"v_{c}" for c in dirs))
        self.vr_u = con.refs(*(f"u_{c}" for c in dirs))
        self.vr_fout = con.refs(*(f"f_{c}" for c in dirs), "dissipated_energy")
        self.motion = motion
        self.fb = fb
        self.prev_fb = list(fb)
        self.fin = list(fb[:d])
        self.sweeps = 0
        self.max_used = 1
        self.max_iterations = max_iterations
        self.force_tol = force_tol


def step_gauss_seidel(x: Exchange, t: float, h: float) -> None:
    """Oscillator with ``f_k``, then the contact: commit ``u_k``, answer for ``u_{k+1}``."""
    of, cf = x.of, x.cf
    of.setReal(x.vr_fin, x.fb[:x.d])
    of.doStep(t, h)
    x.motion = of.getReal(x.vr_motion)
    cf.doStep(t, h)
    cf.setReal(x.vr_u, x.motion[:x.d])
    x.sweeps += 1
    x.prev_fb = x.fb
    x.fb = cf.getReal(x.vr_fout)


def step_jacobi(x: Exchange, t: float, h: float) -> None:
    """Both step with the outputs of ``t_k``; the outputs are exchanged after the step."""
    of, cf = x.of, x.cf
    of.setReal(x.vr_fin, x.fin)
    of.doStep(t, h)
    cf.doStep(t, h)
    x.fin = cf.getReal(x.vr_fout)[:x.d]   # force at the committed u_k
    x.motion = of.getReal(x.vr_motion)
    cf.setReal(x.vr_u, x.motion[:x.d])
    x.sweeps += 1
    x.prev_fb = x.fb
    x.fb = cf.getReal(x.vr_fout)


def step_iterative(x: Exchange, t: float, h: float) -> None:
    """Gauss-Seidel sweeps with rollback until the contact force changes by ``<= force_tol``.

    The first guess of ``f_{k+1}`` is the linear extrapolation
    ``2 f_k - f_{k-1}``; the oscillator (zero-order hold) is fed
    ``(f_k + guess) / 2``, and the contact's answer is the next guess.

    Raises
    ------
    RuntimeError
        If ``max_iterations`` sweeps do not converge.
    """
    of, cf = x.of, x.cf
    fb, prev = x.fb, x.prev_fb
    so = of.getFMUstate()
    sc = cf.getFMUstate()
    nd = x.d
    guess = [2.0 * fb[i] - prev[i] for i in range(nd)] + [0.0]
    try:
        for it in range(1, x.max_iterations + 1):
            of.setReal(x.vr_fin, [0.5 * (fb[i] + guess[i]) for i in range(nd)])
            of.doStep(t, h)
            x.motion = of.getReal(x.vr_motion)
            cf.doStep(t, h)
            cf.setReal(x.vr_u, x.motion[:nd])
            fnew = cf.getReal(x.vr_fout)
            x.sweeps += 1
            d = max(abs(fnew[i] - guess[i]) for i in range(nd))
            if d <= x.force_tol:
                break
            if it == x.max_iterations:
                raise RuntimeError(f"the step at t = {t!r} did not converge in {x.max_iterations} "
                                   f"iterations (force change {d:.3e} N)")
            of.setFMUstate(so)
            cf.setFMUstate(sc)
            guess = list(fnew)
        x.max_used = max(x.max_used, it)
    finally:
        of.freeFMUstate(so)
        cf.freeFMUstate(sc)
    x.prev_fb = fb
    x.fb = fnew


@dataclass(frozen=True)
class Coupling:
    """One row of :data:`COUPLINGS`: the scheme's ``name``, the oscillator's ``input_hold``
    and the ``step`` function ``step(exchange, t, h)``."""

    name: str
    input_hold: int
    step: Callable[[Exchange, float, float], None]


#: The coupling schemes by name (module docstring).
COUPLINGS: Dict[str, Coupling] = {c.name: c for c in (
    Coupling("gauss-seidel", 1, step_gauss_seidel),
    Coupling("jacobi", 1, step_jacobi),
    Coupling("gauss-seidel-iterative", 0, step_iterative),
)}


def coupling_for(coupling: Any, iterate: bool) -> Coupling:
    """The scheme of :func:`oscillator.cosim.cosimulate`'s ``coupling`` and ``iterate``.

    ``coupling`` is ``"gauss-seidel"`` or ``"jacobi"``; ``iterate`` (Gauss-Seidel
    only) selects ``"gauss-seidel-iterative"``.
    """
    if coupling not in ("gauss-seidel", "jacobi"):
        raise FrictionInputError(f"`coupling` must be 'gauss-seidel' or 'jacobi', got {coupling!r}")
    if coupling == "jacobi" and iterate:
        raise FrictionInputError("`iterate` applies to the Gauss-Seidel coupling only")
    return COUPLINGS["gauss-seidel-iterative" if iterate else coupling]
