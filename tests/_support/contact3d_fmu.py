"""Shared helpers of the FrictionContact3D tests (pythonfmu and native builds).

``run3d`` drives one FMU along a sampled path (outputs at every sample, as a
co-simulation master reads them: set the input, read the direct-feedthrough
outputs, step); ``reference3d`` is the library's answer for the same path
(``contact.Contact3D.simulate_path`` from the state the FMU starts in), and
``paths3d`` the test paths: stick, slip, opening and closing.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import contact
from _support.fmu import Slave, load_state, open_fmu, session_build, state_bytes

#: the benchmark contact of the example table1_3d.json (kt = 20 N/m, kn = 40 N/m, mu = 0.5, n0 = 1 N)
ISO3 = {"kt_xx": 20.0, "kt_xy": 0.0, "kt_yy": 20.0, "kn": 40.0, "mu": 0.5, "n0": 1.0}
ANISO3 = dict(ISO3, kt_xx=20.0, kt_xy=5.0, kt_yy=10.0)
REALS = ("f_x", "f_y", "f_z", "normal_load", "dissipated_energy", "w_x", "w_y")
BOOLS = ("in_contact", "slipping")


@pytest.fixture(scope="session")
def fmu3d(tmp_path_factory):
    """The pythonfmu ``FrictionContact3D.fmu`` of the session's build (``_support.fmu.session_build``)."""
    pytest.importorskip("pythonfmu")
    return session_build(tmp_path_factory)["contact3d"]


@pytest.fixture(scope="session")
def fmus3d(tmp_path_factory, fmu3d):
    """The pythonfmu 3D pair: ``{"contact": FrictionContact3D.fmu, "oscillator": ModalOscillator3D.fmu}``."""
    return {"contact": fmu3d, "oscillator": session_build(tmp_path_factory)["oscillator3d"]}


def open3d(path, params=None, u0=(0.0, 0.0, 0.0), log=None, init=True) -> Slave:
    """FrictionContact3D set up with ``params`` at input ``u0`` (initialized unless ``init=False``)."""
    return open_fmu(path, "contact3d", params, dict(zip(("u_x", "u_y", "u_z"), u0)), log, init)


def outputs3d(s: Slave):
    """``(reals, bools)`` at the current inputs: :data:`REALS`, :data:`BOOLS`."""
    return s.fmu.getReal(s.refs(*REALS)), s.fmu.getBoolean(s.refs(*BOOLS))


def drive3d(s: Slave, u, h=0.01, rng=None, t0=0.0):
    """Feed ``u[1:]`` (read the outputs, then doStep); return ``(reals (N, 7), bools (N, 2))``.

    The step is ``h``, or random in ``[1e-4, 1)`` from ``rng``.
    """
    f = s.fmu
    vu = s.refs("u_x", "u_y", "u_z")
    r, b = outputs3d(s)
    reals, bools = [r], [b]
    t = t0
    for i in range(1, len(u)):
        f.setReal(vu, [float(x) for x in u[i]])
        r, b = outputs3d(s)
        reals.append(r)
        bools.append(b)
        step = h if rng is None else float(rng.uniform(1e-4, 1.0))
        f.doStep(t, step)
        t += step
    return np.array(reals, dtype=float), np.array(bools, dtype=bool)


def run3d(path, u, params, h=0.01, rng=None, f0=(0.0, 0.0)):
    """A fresh FMU along ``u`` from ``u[0]`` with initial force ``f0`` on the body."""
    p = dict(params, f0_x=f0[0], f0_y=f0[1])
    s = open3d(path, p, u0=u[0])
    try:
        return drive3d(s, u, h=h, rng=rng)
    finally:
        s.close()


def contact_of(params) -> contact.Contact3D:
    kt = np.array([[params["kt_xx"], params["kt_xy"]], [params["kt_xy"], params["kt_yy"]]])
    return contact.Contact3D(kt, params["kn"], params["mu"], params["n0"])


def reference3d(params, u, f0=(0.0, 0.0)):
    """The library on ``u``: ``(reals (N, 7), bools (N, 2))`` in :func:`drive3d`'s layout.

    Sample 0 is the start state (``Contact3D.initial_state(u[0], -f0)``),
    samples 1.. are ``simulate_path(u[1:], state)``.
    """
    c = contact_of(params)
    st = c.initial_state(u[0], -np.asarray(f0, float))
    p = c.simulate_path(u[1:], st)
    f = np.vstack([[*st.f, c.normal_load(u[0][2])], p.f])
    w = np.vstack([c.slip_position(u[:1], st.f[None, :]), p.w])
    e = np.concatenate([[0.0], p.energy])
    reals = np.column_stack([-f, f[:, 2], e, w])
    bools = np.column_stack([np.concatenate([[f[0, 2] > 0.0], p.in_contact]),
                             np.concatenate([[False], p.slipping])])
    return reals, bools, p


def max_dev(a, b) -> float:
    """Largest deviation per column relative to the column's largest ``|b|`` (1 if zero)."""
    scale = np.abs(b).max(axis=0)
    scale[scale == 0.0] = 1.0
    return float((np.abs(a - b).max(axis=0) / scale).max())


def paths3d(kind: str, n: int, rng=None) -> np.ndarray:
    """Test paths ``(n, 3)`` [m] for :data:`ISO3` (slip limit 0.5 N at u_z = 0, opens at u_z < -0.025 m).

    ``"open"``: a tangential ellipse beyond the stick range with a normal
    motion at twice the frequency that opens the contact part of each cycle;
    ``"pressed"``: the same, never open, the load varying 0.2-1.8 N;
    ``"stick"``: small motion that sticks (after the first slip, if any);
    ``"normal"``: no tangential motion after a first slip, a falling and
    rising load (slip by unloading), through opening; ``"walk"``: a random
    walk in all three directions.
    """
    th = np.linspace(0.0, 4.0 * np.pi, n) + 0.3
    if kind == "open":
        return np.column_stack([0.08 * np.cos(th), 0.05 * np.sin(th), 0.03 * np.sin(2 * th + 0.4)])
    if kind == "pressed":
        return np.column_stack([0.06 * np.cos(th), 0.03 * np.sin(th), 0.02 * np.sin(2 * th + 0.4)])
    if kind == "stick":
        return np.column_stack([0.01 * np.cos(th), 0.005 * np.sin(th), 0.002 * np.sin(th)])
    if kind == "normal":
        m = n // 3
        a = np.column_stack([np.linspace(0.0, 0.04, m), np.zeros(m), np.zeros(m)])
        z = -0.04 * np.sin(np.linspace(0.0, 2.0 * np.pi, n - m + 1)[1:])   # no repeated sample
        return np.vstack([a, np.column_stack([np.full(n - m, 0.04), np.zeros(n - m), z])])
    if kind == "walk":
        rng = rng or np.random.default_rng(0)
        return np.cumsum(rng.normal(size=(n, 3)) * np.array([0.02, 0.02, 0.01]), axis=0)
    raise ValueError(kind)


def serialize(s: Slave) -> bytes:
    """The FMU's serialized state (``fmi2GetFMUstate`` + ``fmi2SerializeFMUstate``)."""
    return state_bytes(s.fmu)


def restore(s: Slave, data: bytes) -> None:
    """Load serialized state bytes into the FMU (``fmi2DeSerializeFMUstate`` + ``fmi2SetFMUstate``)."""
    load_state(s.fmu, data)
