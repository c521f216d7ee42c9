"""oscillator.cosim.couplings: the table of coupling schemes and its selection.

The schemes' results are pinned in test_master.py (regression, every
coupling) and checked there against the library's time integration (orders of
accuracy); here: the table itself and the FMI call sequence of one step, on
recording fakes of the two FMUs.
"""

from __future__ import annotations

import pytest

from contact import FrictionInputError
from oscillator.cosim import COUPLINGS
from oscillator.cosim.couplings import Exchange, coupling_for


def test_table():
    assert set(COUPLINGS) == {"gauss-seidel", "jacobi", "gauss-seidel-iterative"}
    assert {n: c.input_hold for n, c in COUPLINGS.items()} == {
        "gauss-seidel": 1, "jacobi": 1, "gauss-seidel-iterative": 0}
    assert all(c.name == n for n, c in COUPLINGS.items())


@pytest.mark.parametrize("coupling,iterate,name", [
    ("gauss-seidel", False, "gauss-seidel"), ("gauss-seidel", True, "gauss-seidel-iterative"),
    ("jacobi", False, "jacobi")])
def test_selection(coupling, iterate, name):
    assert coupling_for(coupling, iterate) is COUPLINGS[name]


def test_selection_errors():
    with pytest.raises(FrictionInputError, match="`coupling` must be 'gauss-seidel' or 'jacobi', got 'magic'"):
        coupling_for("magic", False)
    with pytest.raises(FrictionInputError, match="`iterate` applies to the Gauss-Seidel coupling only"):
        coupling_for("jacobi", True)


class _FakeFMU:
    """Records the FMI calls; ``getReal`` answers from ``out``."""

    def __init__(self, name, log, out):
        self.name, self.log, self.out = name, log, out

    def setReal(self, vr, v):
        self.log.append((self.name, "set", tuple(vr), tuple(v)))

    def getReal(self, vr):
        self.log.append((self.name, "get", tuple(vr)))
        return [self.out[r] for r in vr]

    def doStep(self, t, h):
        self.log.append((self.name, "doStep", t, h))

    def getFMUstate(self):
        self.log.append((self.name, "getFMUstate"))
        return "state"

    def setFMUstate(self, s):
        self.log.append((self.name, "setFMUstate"))

    def freeFMUstate(self, s):
        self.log.append((self.name, "freeFMUstate"))


class _FakeSlave:
    def __init__(self, fmu, names):
        self.fmu = fmu
        self.vr = {n: i for i, n in enumerate(names)}

    def refs(self, *names):
        return [self.vr[n] for n in names]


class _FakePair:
    d = 2          # the 2D pair (FMUPair.d)

    def __init__(self, log):
        self.oscillator = _FakeSlave(_FakeFMU("osc", log, [0.0, 0.0, 1.0, 2.0, 3.0, 4.0]),
                                     ["f_x", "f_y", "x", "y", "v_x", "v_y"])
        self.contact = _FakeSlave(_FakeFMU("con", log, [0.0, 0.0, 5.0, 6.0, 7.0]),
                                  ["u_x", "u_y", "f_x", "f_y", "dissipated_energy"])


@pytest.mark.parametrize("name", ["gauss-seidel", "jacobi"])
def test_one_step_call_sequence(name):
    log = []
    x = Exchange(_FakePair(log), [1.0, 2.0, 3.0, 4.0], [0.5, 0.25, 0.0])
    COUPLINGS[name].step(x, 0.0, 0.1)
    seq = [(e[0], e[1]) for e in log]
    if name == "gauss-seidel":       # the oscillator with f_k, then the contact answers u_{k+1}
        assert seq == [("osc", "set"), ("osc", "doStep"), ("osc", "get"), ("con", "doStep"),
                       ("con", "set"), ("con", "get")]
        assert log[0][3] == (0.5, 0.25)
    else:                            # both step with the outputs at t_k, then exchange
        assert seq == [("osc", "set"), ("osc", "doStep"), ("con", "doStep"), ("con", "get"),
                       ("osc", "get"), ("con", "set"), ("con", "get")]
        assert x.fin == [5.0, 6.0]
    assert x.fb == [5.0, 6.0, 7.0] and x.prev_fb == [0.5, 0.25, 0.0] and x.sweeps == 1


def test_iterative_step_rolls_back_until_the_force_settles():
    log = []
    pair = _FakePair(log)
    x = Exchange(pair, [1.0, 2.0, 3.0, 4.0], [5.0, 6.0, 0.0], max_iterations=5, force_tol=1e-12)
    x.prev_fb = [5.0, 6.0, 0.0]          # guess 2 f_k - f_{k-1} = f_k = the contact's answer
    COUPLINGS["gauss-seidel-iterative"].step(x, 0.0, 0.1)
    assert x.sweeps == 1 and x.max_used == 1
    assert [e[1] for e in log].count("setFMUstate") == 0 and [e[1] for e in log].count("freeFMUstate") == 2
    x.prev_fb = [0.0, 0.0, 0.0]          # guess 2 f_k = (10, 12): one rollback, then settled
    log.clear()
    COUPLINGS["gauss-seidel-iterative"].step(x, 0.1, 0.1)
    assert x.sweeps == 3 and x.max_used == 2 and [e[1] for e in log].count("setFMUstate") == 2
    x.max_iterations = 1
    x.prev_fb = [0.0, 0.0, 0.0]
    with pytest.raises(RuntimeError, match="did not converge in 1 iterations"):
        COUPLINGS["gauss-seidel-iterative"].step(x, 0.2, 0.1)
