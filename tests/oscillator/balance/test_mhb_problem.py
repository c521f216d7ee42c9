"""Tests of oscillator.balance.mhb_problem: the MHB in contact space and in modal space.

The two formulations solve the same harmonic balance: the modal residual mapped by ``Phi^T``
is the contact-space residual (an identity, checked to rounding), the modal Jacobian is the
finite-difference Jacobian of its residual, and FRFs by both paths agree on the grid and at
the peaks to the Newton tolerance (1e-10 on the dimensionless residual: 1e-9 relative).
"""

import numpy as np
import pytest
from _support.finite_differences import assert_residual_jacobian

from contact import FrictionInputError
from oscillator.balance.frf import check_mhb_memory
from oscillator.balance.mhb_problem import MHBProblem, ModalMHBProblem, make_problem
from oscillator.balance.multi import mhb_point, multi_harmonic_balance
from oscillator.balance.single import frequency_grid
from oscillator.model import ModalContact, ModalSystem
from oscillator.model.examples import example_path


@pytest.fixture(scope="module")
def sys1():
    return ModalSystem.yang_menq()


def _contacts(sys1, case):
    """Contact sets on the two-mode Table 1 system: more contact coordinates than modes."""
    a = ModalContact(sys1.mode_shape, [[20.0, 5.0], [5.0, 10.0]], 0.5, 2.0, name="a")
    b = ModalContact(np.array([[0.5, 0.2], [0.3, -0.6]]), 15.0, 0.4, 1.0, name="b")
    c = ModalContact(np.array([[-0.3, 0.4], [0.6, 0.1]]), 10.0, 0.3, [0.5, 0.2], name="varying")
    z = ModalContact(np.array([[0.2, -0.1, 0.3], [0.1, 0.4, -0.2]]), 20.0, 0.5, None, kn=40.0, n0=1.0,
                     name="3d")
    return {"2d": [a, b], "varying": [a, c], "3d": [z], "3d+2d": [z, b],
            "stuck+free": [a, b.with_normal_load("stuck"), c.with_normal_load(0.0)]}[case]


CASES = ["2d", "varying", "3d", "3d+2d", "stuck+free"]


@pytest.mark.parametrize("case", CASES)
def test_modal_residual_is_the_contact_residual_projected(sys1, case):
    """``Phi^T`` of the modal residual equals the contact-space residual at the same motion
    (``U = Phi^T q``), both unscaled: the same equations (rounding: 1e-12 of the terms)."""
    cts = _contacts(sys1, case)
    mp = ModalMHBProblem(sys1, cts, 3, 64)
    cp = MHBProblem(sys1, cts, 3, 64)
    rng = np.random.default_rng(1)
    for f in (0.95, 1.1):
        x = mp.guess(f, "stuck")
        x[:-1] *= rng.uniform(0.5, 1.5, x.size - 1)
        Rm, _ = mp(x)
        U = mp.U_of(x).reshape(cp.P, cp.M)
        xc = np.append((U * cp.ux[:, None]).ravel(), f)
        Rc, _ = cp(xc)
        got = mp.Phi.T @ (Rm.reshape(mp.N, mp.M) / mp.s[:, None])
        want = Rc.reshape(cp.P, cp.M) / cp.ux[:, None]
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-12 * np.abs(U).max())


@pytest.mark.parametrize("case", CASES)
def test_modal_jacobian_vs_finite_differences(sys1, case):
    """The modal Jacobian (AFT analytic Jacobian, projected) against central differences of
    its own residual, frequency column included: 1e-6 of its largest entry (step 1e-6, as the
    contact-space test in test_multi.py)."""
    cts = _contacts(sys1, case)
    p = mhb_point(sys1, cts, 1.1, harmonics=3, samples=128, space="modal")
    assert p.success
    prob = ModalMHBProblem(sys1, cts, 3, 128)
    assert_residual_jacobian(prob, (prob.x_of_modal(p.modal_harmonics, 1.1),
                                    prob.x_of_modal(p.modal_harmonics * 1.05, 1.12)))


def _frf_both(system, contacts, f, **kw):
    return [multi_harmonic_balance(system, contacts, f, space=sp, **kw) for sp in ("contact", "modal")]


@pytest.mark.parametrize("case", CASES)
def test_modal_and_contact_frf_agree(sys1, case):
    """Same grid amplitudes, harmonics and regimes by both formulations: 1e-9 relative (both
    converge to the Newton tolerance 1e-10; measured 1e-14 .. 1e-12).  Peaks: each path's
    refined peak lies on the other path's response (``mhb_point`` there, 1e-9).  They need not
    be the same point: with S = 64 the sampled AFT makes the response rippled near "2d"'s peak
    (two local maxima 5 mHz apart, 0.124280 and 0.124230 m at 1.2750 and 1.2800 Hz), and the
    brackets between branch points differ."""
    f = frequency_grid(0.85, 1.5, 0.05)
    cts = _contacts(sys1, case)
    rc, rm = _frf_both(sys1, cts, f, harmonics=3, samples=64)
    assert rc.success and rm.success
    gc = [p for p in rc.points if p.on_grid]
    gm = [p for p in rm.points if p.on_grid]
    assert [p.freq_hz for p in gc] == [p.freq_hz for p in gm] == list(f)
    scale = max(np.abs(p.harmonics).max() for p in gc)
    for a, b in zip(gc, gm):
        assert b.amp_x == pytest.approx(a.amp_x, rel=1e-9)
        np.testing.assert_allclose(b.harmonics, a.harmonics, rtol=0, atol=1e-9 * scale)
        np.testing.assert_allclose(b.modal_harmonics, a.modal_harmonics, rtol=1e-8,
                                   atol=1e-9 * np.abs(a.modal_harmonics).max())
    # regimes: a label at a threshold (the force reaching mu n at a sample), so a contact that
    # just touches its limit may read "stuck" on one path and "stick-slip" on the other: measured
    # at one grid point of "varying"; more would be a difference in the solution
    assert sum(a.contact_regimes != b.contact_regimes for a, b in zip(gc, gm)) <= 1
    assert len(rc.peaks) == len(rm.peaks) and rc.peaks
    assert len(rc.folds_hz) == len(rm.folds_hz) == 0
    for r, other in ((rc, "modal"), (rm, "contact")):
        for pk in r.peaks:
            q = mhb_point(sys1, cts, pk.freq_hz, harmonics=3, samples=64, space=other)
            assert q.success and q.amp_x == pytest.approx(pk.amp_x, rel=1e-9)


@pytest.mark.parametrize("name", ["two_contacts.json", "fe_model.json", "table1_3d.json"])
def test_example_models_both_paths(name):
    """The packaged example models with more contact coordinates than modes: both paths."""
    s = ModalSystem.from_file(example_path(name))
    f0 = float(s.freq_hz[0])
    rc, rm = _frf_both(s, None, np.linspace(0.95, 1.25, 7) * f0, harmonics=3, samples=64)
    assert rc.success and rm.success
    np.testing.assert_allclose([p.amp_x for p in rm.points if p.on_grid],
                               [p.amp_x for p in rc.points if p.on_grid], rtol=1e-9)


def test_auto_takes_modal_space_when_modes_are_fewer(sys1):
    one = _contacts(sys1, "2d")[:1]
    assert make_problem(sys1, one, 2, 16).space == "contact"            # N = 2 = P
    assert make_problem(sys1, _contacts(sys1, "2d"), 2, 16).space == "modal"   # N = 2 < 4
    assert make_problem(sys1, _contacts(sys1, "3d"), 2, 16).space == "modal"   # N = 2 < 3
    assert make_problem(sys1, one, 2, 16, "modal").space == "modal"
    with pytest.raises(FrictionInputError, match=r"`space` must be one of \('auto', 'contact', 'modal'\), got 'x'"):
        multi_harmonic_balance(sys1, one, [1.0, 1.1], space="x")


def test_initial_point_in_modal_space(sys1):
    """An MHBPoint as ``initial`` starts modal space from its modal harmonics: at the same
    frequency Newton has nothing left to do."""
    cts = _contacts(sys1, "2d")
    p = mhb_point(sys1, cts, 1.1, harmonics=3, samples=64, space="modal")
    q = mhb_point(sys1, cts, 1.1, harmonics=3, samples=64, space="modal", initial=p)
    assert q.success and q.iterations == 0
    assert q.amp_x == pytest.approx(p.amp_x, rel=1e-12)


def test_memory_bound_follows_the_formulation():
    """300 2D contacts at H = 7 on 100 modes: contact space needs 9000^2 Jacobians (over
    1 GiB, refused); modal space 1500^2 (accepted, a few hundred MB).  The formula is compared
    with measured peaks in docs/mhb.md ("Memory")."""
    with pytest.raises(FrictionInputError, match="`harmonics` must be <= .*contact coordinates"):
        check_mhb_memory(7, 256, 300, 2)
    need = check_mhb_memory(7, 256, 300, 2, modes=100)
    assert 50e6 < need < 400e6
    with pytest.raises(FrictionInputError, match="`harmonics` must be <= .*of 3000 modes"):
        check_mhb_memory(7, 256, 300, 2, modes=3000)
