"""Hostile scales in the balance layer (issue 13): forcing and friction far out of proportion.

Coulomb friction on a linear structure is homogeneous, so only the ratio of the
forcing to the slip limit ``mu n`` matters, and the two ends of that ratio have
closed forms:

* ``k |z| / (mu n)`` far below 1 everywhere: the contact never slips, the
  response is the linear response with the contact spring ``k`` added (stuck);
* far above 1: the friction force (at most about ``mu n``) is negligible
  against the forcing, the response is the linear response without contact
  (free), to a relative ``|k G| (mu n) / (k |z|)``.

Reference values: :func:`linear_x`, the closed-form linear response of the
modal equations of Section 5.1 of the paper (Table 1: two modes, ``k = 20``,
``mu = 0.5``), solved here with ``numpy.linalg.solve`` independently of the
package.  Tolerances: 1e-12 relative for the stuck limit (the balance solves
the same linear equations; rounding and the 1e-10 Newton tolerance on the
order-one scaled unknowns, after one exact Newton step, are far below it) and
for the free limit at ratios >= 1e100 (friction is 1e-98 relative there); at
ratios 1e14 and above 1e-9 (friction contributes about 1e-13 times
``|k G| <= 20``).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from contact import FrictionInputError
from oscillator.balance.describing import PathProvider
from oscillator.balance.frf import check_mhb_memory
from oscillator.balance.continuation import BranchError, tangent, trace_branch
from oscillator.balance.frf import SCALE_BAND, amplitude_scale
from oscillator.balance.multi import multi_harmonic_balance
from oscillator.balance.single import frequency_grid, harmonic_balance, hb_point
from oscillator.cli import main
from oscillator.model.contacts import ModalContact
from oscillator.model.system import ModalSystem

K = 20.0
MU = 0.5
GRID = frequency_grid(0.8, 1.7, 0.01)   # 91 frequencies over both resonances


def table1(force: float) -> ModalSystem:
    """Table 1 of the paper with both modal forces ``force`` [N]."""
    return ModalSystem(mass=[1.0, 1.0], freq_hz=[0.9, 1.1], damping_ratio=[0.02, 0.02],
                       mode_shape=[[1.0, 1.0], [1.0, -1.0]], force_amplitude=[force, force],
                       contact_stiffness=np.diag([K, K]), mu=MU)


def linear_x(force: float, freqs, stuck: bool) -> np.ndarray:
    """Closed-form ``X(f)`` [m] of Table 1 (complex), contact stuck (spring ``k``) or free."""
    phi = np.array([[1.0, 1.0], [1.0, -1.0]])
    wr = 2.0 * math.pi * np.array([0.9, 1.1])
    out = []
    for f in np.atleast_1d(freqs):
        w = 2.0 * math.pi * f
        D = np.diag(wr ** 2 - w ** 2 + 2j * 0.02 * wr * w)
        if stuck:
            D = D + K * phi @ phi.T
        q = np.linalg.solve(D, np.array([force, force], dtype=complex))
        out.append(phi[:, 0] @ q)
    return np.array(out)


def grid_x(res) -> tuple:
    pts = [p for p in res.points if p.on_grid]
    return np.array([p.freq_hz for p in pts]), np.array([p.X for p in pts])


def rel_err(X, ref) -> float:
    return float(np.max(np.abs(X - ref)) / np.max(np.abs(ref)))


def solve(kind: str, force: float, load: float):
    s = table1(force)
    if kind == "hb":
        return harmonic_balance(s, load, GRID)
    return multi_harmonic_balance(s, load, GRID, harmonics=int(kind[3:]), samples=64)


# ---------------------------------------------------------------- the reproducer and its relatives

@pytest.mark.parametrize("kind", ["hb", "mhb1", "mhb5"])
@pytest.mark.parametrize("force, load", [(1e150, 2.0), (1e300, 2.0), (1.0, 2e-150), (1.0, 1e-300)])
def test_huge_ratio_is_the_free_response(kind, force, load):
    # issue 13: force 1e150 crashed the continuation (SVD of J * sigma ~ 1e149)
    res = solve(kind, force, load)
    assert res.success, res.message
    f, X = grid_x(res)
    assert f.size == GRID.size and np.all(np.isfinite(X))
    assert rel_err(X, linear_x(force, f, stuck=False)) < 1e-12
    assert {p.regime for p in res.points} == {"slip"}


@pytest.mark.parametrize("kind", ["hb", "mhb5"])
@pytest.mark.parametrize("force, load", [(1e-150, 2.0), (1e-300, 2.0), (1.0, 2e150), (1.0, 1e300),
                                         (1e-300, 1e300), (1e-7, 2.0)])
def test_tiny_ratio_is_the_stuck_response(kind, force, load):
    # (1e-300, 1e300): k |z| / (mu n) ~ 1e-600 underflows; (1e-7, 2): was 8e-4 off before the
    # scaling (absolute Newton tolerance against amplitudes of 1e-6)
    res = solve(kind, force, load)
    assert res.success, res.message
    f, X = grid_x(res)
    assert f.size == GRID.size
    assert rel_err(X, linear_x(force, f, stuck=True)) < 1e-12
    assert {p.regime for p in res.points} == {"stuck"}
    assert all(p.energy_per_cycle == 0.0 or abs(p.energy_per_cycle) < 1e-12 * abs(p.X) ** 2 * K
               for p in res.points)


def test_tiny_ratio_peaks_are_the_stuck_peaks():
    # the refined peaks of |X| at force 1e-7: the maxima of the closed form (were 2e-5 off)
    from scipy.optimize import minimize_scalar

    res = solve("hb", 1e-7, 2.0)
    assert len(res.peaks) == 2
    for pk in res.peaks:
        best = minimize_scalar(lambda f: -abs(linear_x(1e-7, f, True)[0]),
                               bracket=(pk.freq_hz - 0.01, pk.freq_hz, pk.freq_hz + 0.01), tol=1e-12)
        assert pk.amp_x == pytest.approx(-best.fun, rel=1e-8)


@pytest.mark.parametrize("kind", ["hb", "mhb5"])
def test_friction_active_at_huge_scale_is_homogeneous(kind):
    # forcing and mu n both times 2**500: the same dimensionless problem, scaled exactly
    s = 2.0 ** 500
    ref = solve(kind, 1.0, 2.0)
    big = solve(kind, s, 2.0 * s)
    assert big.success and ref.success
    fa, Xa = grid_x(ref)
    fb, Xb = grid_x(big)
    assert np.array_equal(fa, fb)
    assert rel_err(Xb / s, Xa) < 1e-12
    assert {p.regime for p in big.points} == {p.regime for p in ref.points} >= {"stick-slip"}
    # energy per cycle ~ mu n a scales with s**2 = 2**1000 (3e300 J: still a float)
    ea = np.array([p.energy_per_cycle for p in ref.points if p.on_grid])
    eb = np.array([p.energy_per_cycle for p in big.points if p.on_grid])
    np.testing.assert_allclose(eb / s / s, ea, rtol=1e-9, atol=1e-12 * np.max(ea))


def test_stuck_energy_at_huge_amplitude_is_zero():
    # pi Im(conj(z) k z) at |z| ~ 1e200: rounding noise of 1e384 J overflowed to +-inf before
    for res in (harmonic_balance(table1(1e200), "stuck", GRID),
                multi_harmonic_balance(table1(1e200), 2e200 * 1e10, GRID, harmonics=3, samples=32)):
        assert res.success
        assert all(p.energy_per_cycle == 0.0 for p in res.points)


@pytest.mark.parametrize("kind", ["hb", "mhb5"])
def test_ratio_beyond_the_floats_names_the_parameters(kind):
    with pytest.raises(FrictionInputError, match=r"`modal_force`.*`mu \* normal_load`"):
        solve(kind, 1e300, 1e-300)


@pytest.mark.parametrize("kind", ["hb", "mhb5"])
def test_zero_forcing_is_rest(kind):
    res = solve(kind, 0.0, 2.0)
    assert res.success and all(p.X == 0 and p.Y == 0 for p in res.points)


def _table1_3d(force: float, n0: float) -> ModalSystem:
    """Table 1 with the 3D contact of the example ``table1_3d.json`` (kn = 40, normal shapes 0.4, -0.3)."""
    return ModalSystem(mass=[1.0, 1.0], freq_hz=[0.9, 1.1], damping_ratio=[0.02, 0.02],
                       mode_shape=[[1.0, 1.0], [1.0, -1.0]], force_amplitude=[force, force],
                       contacts=[ModalContact(np.array([[1.0, 1.0, 0.4], [1.0, -1.0, -0.3]]), K, MU, 0.0,
                                              "contact", 1, 40.0, n0)])


def test_3d_contact_far_below_its_preload_is_an_error():
    # the normal force n0 + kn u_z is resolved to 1e-16 n0: at forcing 1e-150 the MHB "converged"
    # to 1e-17 m of rounding noise (true response 1e-151 m)
    with pytest.raises(FrictionInputError, match=r"`modal_force`.*`mu \* n0`"):
        multi_harmonic_balance(_table1_3d(1e-150, 1.0), None, GRID[:3], harmonics=3, samples=32)


def test_3d_contact_at_huge_forcing_is_homogeneous():
    # forcing 2**500 on n0 = 1 is forcing 1 on n0 = 2**-500 (the preload negligible either way)
    f = frequency_grid(1.0, 1.1, 0.05)
    big = multi_harmonic_balance(_table1_3d(2.0 ** 500, 1.0), None, f, harmonics=3, samples=32)
    ref = multi_harmonic_balance(_table1_3d(1.0, 2.0 ** -500), None, f, harmonics=3, samples=32)
    assert big.success and ref.success
    assert rel_err(grid_x(big)[1] / 2.0 ** 500, grid_x(ref)[1]) < 1e-12


def test_subnormal_forcing_is_an_error():
    with pytest.raises(FrictionInputError, match="`modal_force`"):
        harmonic_balance(table1(1e-320), "stuck", GRID)


def test_single_point_at_huge_forcing():
    p = hb_point(table1(1e200), 2.0, 1.05)
    assert p.success and p.regime == "slip"
    assert p.X == pytest.approx(linear_x(1e200, 1.05, stuck=False)[0], rel=1e-12)


def test_cli_reproducer_gives_one_json_object(tmp_path, capsys):
    model = {"freq_hz": [0.9, 1.1], "damping_ratio": [0.02, 0.02], "mass": [1.0, 1.0],
             "force_amplitude": [1e150, 1e150], "force_phase_deg": [0.0, 0.0],
             "contacts": [{"name": "contact", "mode_shape": [[1.0, 1.0], [1.0, -1.0]], "k": K,
                           "mu": MU, "normal_load": 2.0}]}
    path = tmp_path / "table1.json"
    path.write_text(json.dumps(model))
    rc = main(["frf", "--model", str(path), "--fmin", "1.0", "--fmax", "1.2", "--step", "0.05",
               "--json"])
    out = capsys.readouterr().out
    assert rc == 0
    c = json.loads(out)["curves"][0]
    assert c["converged"] is True
    ref = np.abs(linear_x(1e150, c["freq_hz"], stuck=False))
    assert np.allclose(c["amp_x"], ref, rtol=1e-12, atol=0.0)


# ---------------------------------------------------------------- the pieces

def test_amplitude_scale():
    assert amplitude_scale(20.0, np.array([0.06]), "x") == 1.0           # Table 1: unscaled
    assert amplitude_scale(1.0, 2.0 ** SCALE_BAND, "x") == 1.0
    c = amplitude_scale(2e-149, np.array([3e-2, 1e5]), "x")
    assert c == 2.0 ** round(math.log2(2e-149 * 1e5))                     # a power of two
    assert amplitude_scale(1e-300, 1e-300, "x") == 0.0                    # below 2**-1020
    assert amplitude_scale(5.0, 0.0, "x") == 1.0                          # no forcing
    with pytest.raises(FrictionInputError, match="`q`"):
        amplitude_scale(1e300, 1e300, "`q`")
    with pytest.raises(FrictionInputError, match="`q`"):
        amplitude_scale(math.inf, 1.0, "`q`")


def test_tangent_of_a_nonfinite_jacobian_raises_branch_error():
    J = np.array([[1.0, np.inf, 0.0], [0.0, 1.0, 1.0]])
    with pytest.raises(BranchError):
        tangent(J, np.ones(3))


def test_trace_branch_ends_with_a_message_when_the_jacobian_breaks():
    # R = y - lam (a straight branch) whose Jacobian turns non-finite past lam = 0.5
    def ev(x):
        J = np.array([[1.0, -1.0]])
        if x[-1] > 0.5:
            J = J * np.inf
        return np.array([x[0] - x[-1]]), J

    br = trace_branch(ev, np.array([0.0, 0.0]), np.linspace(0.0, 1.0, 11), y_scale=lambda x: 0.1)
    assert not br.success
    assert br.message
    assert br.points and all(p.x[-1] <= 0.5 + 1e-12 for p in br.points)


# ---------------------------------------------------------------- property: any scale

_COARSE = frequency_grid(0.85, 1.2, 0.05)


@settings(max_examples=20, deadline=None)
@given(ef=st.integers(-300, 300), en=st.integers(-300, 300), mhb=st.booleans())
@example(ef=300, en=-2, mhb=False)    # ratio 1e302: the error
@example(ef=-300, en=300, mhb=True)   # ratio 1e-600: solved as the stuck limit
@example(ef=150, en=150, mhb=False)   # friction active at 1e150
@example(ef=-7, en=300, mhb=False)    # c at its floor 2**-1020: k / c overflowed (found by CI's Hypothesis)
def test_any_force_and_friction_scale(ef, en, mhb):
    """Success with finite amplitudes matching the linear limit where it applies, or
    FrictionInputError naming the parameters (``k |z| / (mu n)`` beyond the floats)."""
    force, load = 10.0 ** ef, 2.0 * 10.0 ** en
    s = table1(force)
    ratio = ef - en  # log10 of k |z_static| / (mu n), within about 1.5
    try:
        if mhb:
            res = multi_harmonic_balance(s, load, _COARSE, harmonics=3, samples=32)
        else:
            res = harmonic_balance(s, load, _COARSE)
    except FrictionInputError as exc:
        assert ratio > 298, (ef, en, str(exc))
        assert "`modal_force`" in str(exc) and "normal_load" in str(exc)
        return
    assert ratio < 303, (ef, en)
    assert res.success, (ef, en, res.message)
    f, X = grid_x(res)
    assert f.size == _COARSE.size and np.all(np.isfinite(X)) and np.all(np.abs(X) > 0)
    if ratio <= -4:    # k |z| / (mu n) < 1e-2 at the resonances: stuck
        assert rel_err(X, linear_x(force, f, stuck=True)) < 1e-12, (ef, en)
    elif ratio >= 14:  # friction below 1e-13 of the forcing: free
        assert rel_err(X, linear_x(force, f, stuck=False)) < 1e-9, (ef, en)


# ---------------------------------------------------------------- issue 13: sizes, ranges, path
def test_mhb_samples_and_harmonics_bounded_before_allocating():
    """``samples=10**12`` (a MemoryError before) and ``harmonics=10**6`` name the parameter, the bound
    and the memory (``check_mhb_memory``: 1 GiB)."""
    s = table1(1.0)
    with pytest.raises(FrictionInputError, match=r"`samples` must be <= \d+ \(memory limit 1 GiB.*GB"):
        multi_harmonic_balance(s, 2.0, GRID, harmonics=3, samples=10 ** 12)
    with pytest.raises(FrictionInputError, match=r"`harmonics` must be <= \d+ \(memory limit 1 GiB"):
        multi_harmonic_balance(s, 2.0, GRID, harmonics=10 ** 6, samples=4 * 10 ** 6 + 4)


def test_huge_frequency_names_the_frequency(recwarn):
    """f = 1e307: the modal dynamic stiffness overflows; the error names ``freqs_hz``/``freq_hz``
    (it was "`z` must be finite" with RuntimeWarnings)."""
    s = table1(1.0)
    f = np.array([1e307, 1.1e307])
    with pytest.raises(FrictionInputError, match=r"`freqs_hz`.* must be <= [\d.e+]+ \[Hz\]"):
        harmonic_balance(s, 2.0, f)
    with pytest.raises(FrictionInputError, match=r"`freqs_hz`.*h <= 3"):
        multi_harmonic_balance(s, 2.0, f, harmonics=3)
    with pytest.raises(FrictionInputError, match=r"`freq_hz` must be <="):
        hb_point(s, 2.0, 1e200)
    assert not [w for w in recwarn if issubclass(w.category, RuntimeWarning)]


def test_mhb_normal_load_1e308_is_the_stuck_limit(recwarn):
    """``mu n = 5e307``: the AFT's mean slip limit overflowed (NaN, "`z` must be finite" after a full
    trace); now the stuck limit, as the single-term balance (closed form :func:`linear_x`, 1e-12)."""
    f = frequency_grid(0.8, 1.7, 0.05)
    r = multi_harmonic_balance(table1(1.0), 1e308, f, harmonics=3)
    assert r.success
    X = np.array([p.X for p in r.points if p.on_grid])
    np.testing.assert_allclose(X, linear_x(1.0, f, stuck=True), rtol=1e-12)
    assert not [w for w in recwarn if issubclass(w.category, RuntimeWarning)]


def test_frequency_grid_bounded_and_compact():
    """A step of 1e-300 printed a 300-digit count; now %g and the bound (1e7 frequencies)."""
    with pytest.raises(FrictionInputError) as e:
        frequency_grid(0.8, 1.7, 1e-300)
    msg = str(e.value)
    assert "`step` must be >= 9e-08" in msg and "1e+07" in msg and len(msg) < 200
    assert frequency_grid(0.8, 1.7, 0.0025).size == 361


def test_path_describing_function_just_above_one():
    """Just above a = 1 the path kernel crept for thousands of cycles (5000 = the cap, unconverged, at
    a = 1.00027, b = 0.118 on `frf --normal-load 26.5 --provider path`): the extrapolated cycles reach
    the periodic state in far fewer.  Reference: the exact describing functions
    (``contact.describing_function``), to 1e-6 (the path's polygon error is about 0.4 / m^2 = 2.4e-8
    at m = 4096; an unconverged cycle is off by far more near a = 1)."""
    from contact import describing_function

    p = PathProvider()
    for a, b in [(1.0002745360804222, 0.11784986561602734), (1.0001, 0.5), (1.02, 0.9)]:
        v = p.one(a, b)
        assert v[6] < 500
        d = describing_function(a, b, method="exact")
        np.testing.assert_allclose(v[:4], [d.fs_u, d.fc_u, d.fs_v, d.fc_v], atol=1e-6)


@pytest.mark.parametrize("args, name", [((3, 10 ** 400, 1, 2), "samples"), ((10 ** 400, 20, 1, 2), "harmonics")])
def test_mhb_memory_counts_beyond_the_floats(args, name):
    """A 400-digit count made ``check_mhb_memory``'s message an ``OverflowError`` (``total / 1e9``)."""
    with pytest.raises(FrictionInputError, match=rf"^`{name}` must be <= \d+ .*got an integer of about 401 "
                       r"digits, which would need about 10\^\d+ GB$"):
        check_mhb_memory(*args)
