"""Write the reference data of tests/fmu/test_build_fmu.py and test_fmi_common.py from a build.

The committed data were made from the pre-refactor build (commit d77521b, before
issue 10), so that the tests pin what that build wrote::

    (cd <checkout of d77521b> && python build_fmu.py --out /tmp/fmu_before --normal-load-input)
    python tests/fmu/data/make_reference.py /tmp/fmu_before [OUT]

Writes, into ``OUT`` (default: next to this script),

* ``<file>.modelDescription.xml`` of each FMU (``FrictionContact2D``,
  ``FrictionContact2D_load_input``, ``ModalOscillator2DOF``), as built;
* ``states.json``: serialized FMU states (hex) taken by that build in a few
  situations, the inputs that continue each run and the outputs the build
  gave for them.  Floats are stored with ``repr``, which round-trips exactly.
"""

from __future__ import annotations

import json
import sys
import zipfile
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parents[1]))

from _support.fmu import K_ANISO, K_ISO, ellipse, open_contact, open_oscillator  # noqa: E402

FILES = ("FrictionContact2D", "FrictionContact2D_load_input", "ModalOscillator2DOF")
CONTACT_OUT = ("f_x", "f_y", "dissipated_energy", "w_x", "w_y")
OSC_OUT = ("x", "y", "v_x", "v_y")


def _serialize(fmu) -> str:
    st = fmu.getFMUstate()
    data = bytes(fmu.serializeFMUstate(st))
    fmu.freeFMUstate(st)
    return data.hex()


def _contact_run(s, inputs, h, loads=None, t0=0.0):
    """Set each input, read the outputs, step from ``t0`` (the FMU's time: doStep refuses others)."""
    f = s.fmu
    vu, vo, vs = s.refs("u_x", "u_y"), s.refs(*CONTACT_OUT), s.refs("slipping")
    out = []
    for i, u in enumerate(inputs):
        f.setReal(vu, [float(u[0]), float(u[1])])
        if loads is not None:
            f.setReal(s.refs("normal_load"), [float(loads[i])])
        out.append(f.getReal(vo) + [float(f.getBoolean(vs)[0])])
        f.doStep(t0 + i * h, h)
    return out


def contact_case(path, params, u, split, h=0.1, loads=None, init_mode=False):
    """State after ``u[:split]`` (or in initialization mode), then the run through ``u[split:]``."""
    s = open_contact(path, params, u0=u[0], init=not init_mode)
    try:
        if init_mode:
            state = _serialize(s.fmu)
            s.fmu.exitInitializationMode()
            rest = u[1:]
            rest_loads = None
        else:
            _contact_run(s, u[1:split], h, None if loads is None else loads[1:split])
            state = _serialize(s.fmu)
            rest = u[split:]
            rest_loads = None if loads is None else loads[split:]
        out = _contact_run(s, rest, h, rest_loads, t0=0.0 if init_mode else (split - 1) * h)
    finally:
        s.close()
    return {"state": state, "init_mode": init_mode, "params": params, "u0": u[0].tolist(),
            "inputs": rest.tolist(), "loads": None if rest_loads is None else rest_loads.tolist(),
            "step": h, "outputs": out}


def oscillator_case(path, params, forces, split, h=0.02):
    s = open_oscillator(path, params)
    f = s.fmu
    vin, vout = s.refs("f_x", "f_y"), s.refs(*OSC_OUT)
    out = []
    try:
        for i, fk in enumerate(forces[:split]):
            f.setReal(vin, list(map(float, fk)))
            f.doStep(i * h, h)
        state = _serialize(f)
        for i, fk in enumerate(forces[split:]):
            f.setReal(vin, list(map(float, fk)))
            f.doStep((split + i) * h, h)
            out.append(f.getReal(vout))
    finally:
        s.close()
    return {"state": state, "params": params, "inputs": forces[split:].tolist(), "first_step": split,
            "step": h, "outputs": out}


def main(build: Path, out: Path = HERE) -> None:
    out.mkdir(parents=True, exist_ok=True)
    for name in FILES:
        with zipfile.ZipFile(build / f"{name}.fmu") as zf:
            (out / f"{name}.modelDescription.xml").write_bytes(zf.read("modelDescription.xml"))
    contact = build / "FrictionContact2D.fmu"
    u = ellipse(8e-5, 2e-5, 50)
    rng = np.random.default_rng(11)
    walk = np.cumsum(rng.normal(size=(40, 2)) * 2e-5, axis=0)
    loads_u = ellipse(5e-5, 3e-5, 32)
    loads = 6.0 + 4.0 * np.sin(np.linspace(0, 5 * np.pi, len(loads_u)))
    forces = np.column_stack([np.sin(0.3 * np.arange(40)), np.cos(0.2 * np.arange(40))])
    cases = {
        "contact_anisotropic_slipping": contact_case(contact, dict(K_ANISO, mu=0.5, normal_load=10.0),
                                                     u, 33),
        "contact_isotropic_walk": contact_case(contact, dict(K_ISO, mu=0.4, normal_load=3.0), walk, 25,
                                               h=0.01),
        "contact_initialization_mode_f0": contact_case(
            contact, dict(K_ANISO, mu=0.5, normal_load=10.0, f0_x=4.0, f0_y=-2.5), u[:30], 0,
            init_mode=True),
        "contact_load_input": contact_case(build / "FrictionContact2D_load_input.fmu",
                                           dict(K_ISO, mu=0.5), loads_u, 20, h=0.01, loads=loads),
        "oscillator_foh": oscillator_case(build / "ModalOscillator2DOF.fmu",
                                          {"frequency": 1.2, "q0_1": 0.01}, forces, 20),
        "oscillator_zoh": oscillator_case(build / "ModalOscillator2DOF.fmu",
                                          {"frequency": 0.95, "qd0_2": -0.1, "input_hold": 0}, forces, 13,
                                          h=0.05),
    }
    (out / "states.json").write_text(json.dumps(cases, indent=1) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main(Path(sys.argv[1] if len(sys.argv) > 1 else "/tmp/fmu_before"),
         Path(sys.argv[2]) if len(sys.argv) > 2 else HERE)
