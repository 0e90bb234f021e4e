"""Bit-rock law: closed forms, the implicit solve, contact state machine, random law."""

from __future__ import annotations

import numpy as np
import pytest

import drillstring_ros as ds
from drillstring_ros.dynamics.bit.law import (
    DRILLING,
    OFF_BOTTOM,
    STALLED,
    BitLaw,
    bit_on_rock,
    consistent_rop,
    forward_rop,
    mean_tob,
    mean_wob,
    random_forces,
    solve_on_bottom,
    solve_stalled,
    steady_state,
)
from drillstring_ros.dynamics.step.stages import bit_forces

CFG = ds.load_config()
LAW = BitLaw.from_config(CFG.bit_rock)
P = LAW.params
W = np.array([[2.0e-9, 1.0e-10], [1.0e-10, 1.0e-4]])  # a compliance of the reduced model's size


def test_forward_law_check_values():
    # docs/theory.md §7: 2.624 mm/s at 100 kN and 5.097 mm/s at 150 kN, 5.215 rad/s.
    assert forward_rop(100e3, 5.215, P) == pytest.approx(2.624e-3, abs=5e-7)
    assert forward_rop(150e3, 5.215, P) == pytest.approx(5.097e-3, abs=5e-7)
    rop, tob = steady_state(CFG.bit_rock, 100e3, 5.215)
    assert mean_wob(rop, 5.215, P) == pytest.approx(100e3, rel=1e-12)
    # TOB of the inverse law written in the paper's form: -t_bit = rop a4 Z^2 / w + a5 Z.
    z = 5.215 / np.hypot(5.215, 2.0)
    assert tob == pytest.approx(rop * 9.537e6 * z**2 / 5.215 + 1.475e3 * z, rel=1e-12)


@pytest.mark.parametrize('w', [5.215, 0.3, 1e-3, 0.0, -2.0])
def test_implicit_bit_solve_satisfies_the_law(w):
    # Build x0 so that the exact solution is (rop, w) at WOB 120 kN, then solve from a poor guess.
    wob = 120e3
    rop = forward_rop(wob, w, P)
    tob = mean_tob(rop, w, P)
    f = np.array([100e3 - wob, -tob])
    x0 = np.array([rop, w]) - W @ f
    ok, rop_s, w_s, wob_s, tob_s, _, it, det = solve_on_bottom(
        x0[0], x0[1], W, 100e3, P, LAW.germ, 5.0, 90e3, 1e-11, 60
    )
    assert ok and det < 0.0  # the mean law's single root is the stable one
    assert w_s == pytest.approx(w, abs=1e-9)
    assert rop_s == pytest.approx(rop, abs=1e-12)
    assert wob_s == pytest.approx(wob, rel=1e-6)
    assert np.isfinite([rop_s, w_s, wob_s, tob_s]).all()


def test_contact_state_machine():
    a1 = 2000.0
    x0 = np.array([2.0e-3, 5.0])
    # Off bottom and above the hole bottom: free flight, no WOB, no TOB.
    ok, fu, ft, wob, tob, mode, _, _, _ = bit_forces(
        x0, np.array([-1e-3, 0.0]), W, a1, OFF_BOTTOM, 0.0, 100e3, P, LAW.germ, 5.0, 1e5, 0.0
    )
    assert ok and mode == OFF_BOTTOM and wob == 0.0 and tob == 0.0
    assert fu == 100e3 and ft == 0.0
    # Off bottom but reaching the hole bottom within the step: lands, the law applies.
    ok, fu, ft, wob, tob, mode, _, _, _ = bit_forces(
        x0, np.array([1e-3, 0.0]), W, a1, OFF_BOTTOM, 0.0, 100e3, P, LAW.germ, 5.0, 1e5, 0.0
    )
    assert ok and mode == DRILLING and wob > 0.0 and tob > 0.0
    # On bottom while the string pulls up hard: the law would be tensile, the bit lifts off.
    ok, fu, ft, wob, tob, mode, _, _, _ = bit_forces(
        np.array([-0.5, 5.0]),
        np.array([0.0, 0.0]),
        W,
        a1,
        DRILLING,
        0.0,
        100e3,
        P,
        LAW.germ,
        5.0,
        1e5,
        1e5,
    )
    assert ok and mode == OFF_BOTTOM and wob == 0.0


def test_random_law_is_the_congruence_of_the_mean_law():
    g = np.array([[1.1, -0.05], [-0.05, 0.9]])
    law = BitLaw.from_config(CFG.bit_rock, g)
    rop, w = 3e-3, 5.0
    wob_m = mean_wob(rop, w, P)
    tob_m = mean_tob(rop, w, P)
    a = np.diag([wob_m / rop, tob_m / w])  # mean A_b, diagonal
    L = np.sqrt(a)
    f_expected = L.T @ g @ L @ np.array([rop, w])  # (WOB_r, TOB_r) = -F_bit
    wob_r, tob_r = random_forces(wob_m, rop, w, P, law.germ)
    # Inside the admissible set the law is the paper's (the w cut-off is 1 to within 1e-3).
    assert wob_r == pytest.approx(f_expected[0], rel=2e-3)
    assert tob_r == pytest.approx(f_expected[1], rel=2e-3)
    # The identity germ is the mean law exactly.
    assert random_forces(wob_m, rop, w, P, LAW.germ) == (wob_m, tob_m)
    # Outside the admissible set the cross terms vanish and nothing is singular.
    for r, s in [(0.0, 5.0), (-1e-3, 5.0), (3e-3, 0.0), (3e-3, -1.0)]:
        out = random_forces(mean_wob(r, s, P) if s else 1e5, r, s, P, law.germ)
        assert np.isfinite(out).all()


def test_consistent_initial_rop_of_a_random_law():
    g = np.array([[0.9, -0.2], [-0.2, 1.3]])
    law = BitLaw.from_config(CFG.bit_rock, g)
    rop = consistent_rop(law, 100e3, 5.215)
    wob_r, _ = random_forces(mean_wob(rop, 5.215, P), rop, 5.215, P, law.germ)
    assert wob_r == pytest.approx(100e3, rel=1e-9)
    assert consistent_rop(LAW, 100e3, 5.215) == forward_rop(100e3, 5.215, P)


def _step_residual(x0, rop, w, wob, tob):
    """x - x0 - W F of the step equation for the bit velocities (rop, w) and forces."""
    return np.array([rop, w]) - x0 - W @ np.array([100e3 - wob, -tob])


def test_stalled_bit_holds_rop_zero_with_the_reaction_of_the_string():
    g = BitLaw.from_config(CFG.bit_rock, np.array([[0.95, 0.08], [0.08, 1.1]])).germ
    x0 = np.array([-1.0e-4, 5.0])
    ok, w, fu, ft = solve_stalled(x0[0], x0[1], W, P, g, 1.0, 1e-12, 60)
    assert ok
    # Both rows of x = x0 + W F hold with rop = 0 and the law's torque at rop = 0.
    z = w / np.hypot(w, P.e)
    assert ft == pytest.approx(-1.1 * P.a5 * z, rel=1e-12)
    np.testing.assert_allclose(np.array([0.0, w]) - x0 - W @ np.array([fu, ft]), 0.0, atol=1e-12)


def test_no_drilling_root_stalls_and_a_stall_with_g12_positive_is_kept():
    g = BitLaw.from_config(CFG.bit_rock, np.array([[1.0, 0.15], [0.15, 1.0]])).germ
    # The string supplies about 100 kN: below the least WOB_r of this germ at rop > 0.
    x0 = np.array([0.0, 5.0])
    ok, mode, w, wob, tob, _ = bit_on_rock(
        x0[0], x0[1], W, 100e3, P, g, DRILLING, 5.0, 1e5, 1e-11, 60
    )
    rops = np.geomspace(1e-8, 0.05, 400)
    least = min(random_forces(mean_wob(r, w, P), r, w, P, g)[0] for r in rops)
    assert ok and mode == STALLED and 0.0 < wob < least
    np.testing.assert_allclose(_step_residual(x0, 0.0, w, wob, tob), 0.0, atol=1e-12)
    # Pushed hard (about 1.1 MN), the law has a stable root: drilling from a drilling state ...
    x0 = np.array([2.0e-3, 5.0])
    ok, mode, w, wob, tob, wm = bit_on_rock(
        x0[0], x0[1], W, 100e3, P, g, DRILLING, 5.0, 1e5, 1e-11, 60
    )
    rop = forward_rop(wm, w, P)
    assert ok and mode == DRILLING and rop > 0.0
    np.testing.assert_allclose(_step_residual(x0, rop, w, wob, tob), 0.0, atol=1e-10)
    # ... the larger of the two roots (WOB_r increasing in rop there) ...
    up = random_forces(mean_wob(1.01 * rop, w, P), 1.01 * rop, w, P, g)[0]
    assert up > wob
    # ... but a stalled bit stays stalled: it would need an unbounded WOB at rop = 0+.
    ok, mode, *_ = bit_on_rock(x0[0], x0[1], W, 100e3, P, g, STALLED, 5.0, 1e5, 1e-11, 60)
    assert ok and mode == STALLED


def test_mean_law_stalls_below_its_wob_at_rop_zero_and_drills_above():
    w0 = 5.215
    wob_zero = mean_wob(0.0, w0, P)  # the mean law's WOB at rop = 0 (about 47 kN)
    for start in (DRILLING, STALLED):
        # The string supplies 20 kN with the bit at rest: held at rop = 0, WOB = 20 kN.
        x0u = -W[0, 0] * (100e3 - 20e3) - W[0, 1] * (-P.a5 * w0 / np.hypot(w0, P.e))
        ok, mode, w, wob, tob, _ = bit_on_rock(
            x0u, w0, W, 100e3, P, LAW.germ, start, w0, 1e5, 1e-11, 60
        )
        assert ok and mode == STALLED and wob == pytest.approx(20e3, rel=1e-3)
        # Above WOB(rop = 0) the mean law drills again, from either mode.
        ok, mode, w, wob, tob, wm = bit_on_rock(
            1e-3, w0, W, 100e3, P, LAW.germ, start, w0, wob_zero, 1e-11, 60
        )
        assert ok and mode == DRILLING and wob > wob_zero and forward_rop(wm, w, P) > 0.0
    # A tensile reaction lifts the bit off, from a stall too (mean of the last two reactions):
    # 20 kN now after -1000 kN at the last step.
    ok, _, _, wob, _, mode, _, _, _ = bit_forces(
        np.array([x0u, w0]),
        np.zeros(2),
        W,
        2000.0,
        STALLED,
        0.0,
        100e3,
        P,
        LAW.germ,
        w0,
        1e5,
        -1e6,
    )
    assert ok and mode == OFF_BOTTOM and wob == 0.0
