"""Nonlinear dynamics: closed forms, self-excited torsion, contact, stalls, dt convergence."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

import drillstring_ros as ds
from drillstring_ros.config import ConfigError, replace
from drillstring_ros.dynamics.bit.law import steady_state
from drillstring_ros.dynamics.simulator import SolverError

AXIAL_TORSIONAL = {'physics': {'lateral': False}}


def make(**changes) -> ds.Simulator:
    return ds.Simulator(replace(ds.load_config(), **changes))


def history(sim: ds.Simulator, duration: float, rate: float = 100.0, setpoint=None):
    """Columns: time, bit speed, rop, wob, tob, top torque, top speed, on_bottom."""
    rows = []
    t0 = sim.time
    for k in range(1, round(duration * rate) + 1):
        t = t0 + k / rate
        s = sim.step(t, None if setpoint is None else setpoint(t))
        rows.append(
            (s.time, s.bit_speed, s.rop, s.wob, s.torque, s.top_torque, s.top_speed, s.on_bottom)
        )
    return np.array(rows)


def torsion_fixed_free_hz(cfg) -> float:
    """First torsional frequency of the two-section string with the top held (closed form)."""
    (s1, s2) = cfg.geometry.sections
    g = cfg.material.shear_modulus
    c = math.sqrt(g / cfg.material.density)

    def polar(s):
        return math.pi * (s.outer_diameter**4 - s.inner_diameter**4) / 32.0

    def f(k):
        return polar(s1) / math.tan(k * s1.length) - polar(s2) * math.tan(k * s2.length)

    k = brentq(f, 1e-6, 0.999 * math.pi / (2 * s1.length))
    return c * k / (2 * math.pi)


@pytest.mark.parametrize(('wob', 'rop_mm_s'), [(100e3, 2.624), (150e3, 5.097)])
def test_steady_drilling_matches_closed_form(wob, rop_mm_s):
    # Start from the twisted equilibrium of steady drilling; stiffness-proportional damping
    # (it does not act on the rigid-body motion) keeps the self-excitation from growing.
    sim = make(
        **AXIAL_TORSIONAL,
        operation={'initial_wob': wob, 'initial_twist': True},
        damping={'alpha': 0.0, 'beta': 0.5},
    )
    h = history(sim, 40.0, rate=20.0)
    end = h[h[:, 0] > 35.0]
    rop_cf, tob_cf = steady_state(sim.config.bit_rock, wob, 5.215)
    assert rop_cf * 1e3 == pytest.approx(rop_mm_s, abs=1e-3)  # check values of docs/theory.md §7
    assert np.ptp(end[:, 1]) < 1e-3  # no vibration left
    assert end[:, 2].mean() == pytest.approx(rop_cf, rel=1e-4)
    assert end[:, 3].mean() == pytest.approx(wob, rel=1e-6)
    assert end[:, 4].mean() == pytest.approx(tob_cf, rel=1e-4)
    assert end[:, 5].mean() == pytest.approx(tob_cf, rel=1e-4)  # top torque balances TOB


def test_paper_case_self_excited_torsion_and_lateral_motion():
    sim = ds.Simulator(ds.load_config())
    rows = []
    for k in range(1, 4001):
        s = sim.step(k / 100.0)
        rows.append((s.time, s.bit_speed, s.radial.max(), np.abs(s.lateral_z).max()))
    h = np.array(rows)
    late = h[h[:, 0] > 15.0]
    w = late[:, 1] - late[:, 1].mean()
    spec = np.abs(np.fft.rfft(w * np.hanning(w.size)))
    freq = np.fft.rfftfreq(w.size, 0.01)
    f_peak = freq[np.argmax(spec)]
    f_tors = torsion_fixed_free_hz(sim.config)
    assert f_tors == pytest.approx(0.231, abs=1e-3)
    assert abs(f_peak / f_tors - 1.0) < 0.25
    # Self-excited: a limit cycle of large amplitude that does not decay.
    assert np.ptp(late[:, 1]) > 0.8 * sim.config.operation.top_speed
    first, second = late[late[:, 0] <= 27.5], late[late[:, 0] > 27.5]
    assert np.std(second[:, 1]) > 0.8 * np.std(first[:, 1])
    # Lateral motion from the initial deflection in y spreads into z (gyroscopic coupling).
    assert np.ptp(h[:, 2]) > 1e-3
    assert h[:, 3].max() > 1e-6
    assert sim.stats.halvings == 0


def test_impacts_where_the_gap_closes():
    # At 250 kN the compressed collars buckle slowly from the initial deflection (their lowest
    # mode) into the wall.
    sim = make(operation={'initial_wob': 250e3, 'initial_lateral_shape': 'lowest_mode'})
    seen = 0
    for k in range(1, 1001):
        s = sim.step(k / 100.0)
        beyond = s.radial > sim.gap
        beyond[[0, -1]] = False  # fixed laterally
        np.testing.assert_array_equal(s.contact, beyond)
        seen += int(s.contact.sum())
        # The wall (1e8 N/m) holds the string: penetration stays below a millimetre.
        assert np.max(s.radial - sim.gap) < 1e-3
    assert seen > 10


def test_runs_through_a_stall_and_restarts():
    # The top drive does not reverse (stream.speed_refusal): stopped, the bit stalls on the
    # rock; restarted, it drills again.
    sim = make(**AXIAL_TORSIONAL, operation={'initial_wob': 200e3, 'max_top_accel': 5.0})

    def setpoint(t):
        return 5.215 if t < 5 else (0.0 if t < 12 else 5.0)

    h = history(sim, 30.0, setpoint=setpoint)
    assert np.all(np.isfinite(h))
    assert h[:, 3].min() >= 0.0  # WOB never tensile
    assert np.abs(h[(h[:, 0] > 9) & (h[:, 0] < 12), 1]).min() < 0.05  # stalled
    assert h[(h[:, 0] > 25), 1].mean() > 2.0  # turning again
    assert h[-1, 6] == pytest.approx(5.0)
    with pytest.raises(ValueError, match='does not reverse'):
        sim.set_setpoint(-3.0)


def test_dt_convergence_second_order_on_smooth_case():
    base = dict(**AXIAL_TORSIONAL, damping={'alpha': 0.0, 'beta': 0.5})

    def bit_speed_at(dt, t_end=2.0):
        sim = make(**base, integrator={'dt': dt})
        return sim.step(t_end).bit_speed

    ref = bit_speed_at(1.25e-4)
    dts = np.array([4e-3, 2e-3, 1e-3])
    err = np.array([abs(bit_speed_at(dt) - ref) for dt in dts])
    slope = np.polyfit(np.log(dts), np.log(err), 1)[0]
    assert 1.7 < slope < 2.4, (err, slope)


def test_dt_halving_keeps_mean_rop_and_spectrum_peak():
    def stats(dt):
        sim = make(**AXIAL_TORSIONAL, integrator={'dt': dt})
        h = history(sim, 60.0)
        late = h[h[:, 0] > 20.0]
        w = late[:, 1] - late[:, 1].mean()
        spec = np.abs(np.fft.rfft(w * np.hanning(w.size)))
        return late[:, 2].mean(), np.fft.rfftfreq(w.size, 0.01)[np.argmax(spec)]

    rop1, f1 = stats(2e-3)
    rop2, f2 = stats(1e-3)
    assert rop1 == pytest.approx(rop2, rel=5e-3)
    assert f1 == pytest.approx(f2, abs=0.026)  # one bin of the 40 s window


def test_internal_forces_are_the_gradient_of_the_strain_energy():
    cfg = replace(ds.load_config(), physics={'gyroscopic': False, 'impacts': False})
    sim = ds.Simulator(cfg)
    rng = np.random.default_rng(1)
    basis = sim.basis
    q = np.zeros(basis.n_modes)
    lat = basis.family == 'lateral'
    q[lat] = rng.normal(0, 0.05, lat.sum()) / np.maximum(basis.omega[lat], 1.0)
    tors = basis.family == 'torsional'
    q[tors] = rng.normal(0, 20.0, tors.sum())
    ax = basis.family == 'axial'
    q[ax] = rng.normal(0, 5.0, ax.sum())
    f, _ = sim.forces.evaluate(q, np.zeros_like(q), np.zeros_like(q))
    grad = np.zeros_like(q)
    for k in range(q.size):
        h = 1e-6 * max(1.0, abs(q[k]))
        e = np.zeros_like(q)
        e[k] = h
        grad[k] = (sim.forces.strain_energy(q + e) - sim.forces.strain_energy(q - e)) / (2 * h)
    scale = np.abs(f).max()
    assert scale > 0.0
    np.testing.assert_allclose(f, -grad, atol=1e-6 * scale)


def test_free_vibration_conserves_energy():
    cfg = replace(
        ds.load_config(),
        damping={'alpha': 0.0, 'beta': 0.0},
        fluid={'density': 0.0},
        physics={'bit_rock': False, 'impacts': False, 'gyroscopic': False},
        operation={'top_speed': 0.0, 'initial_wob': 0.0, 'initial_lateral_deflection': 0.05},
        stabilizers=[],
    )

    sim = ds.Simulator(cfg)
    b = sim.basis

    def energies():
        q, v = sim.state.q, sim.state.v
        nonlinear = sim.forces.strain_energy(q)
        return 0.5 * v @ b.Mr @ v + 0.5 * q @ b.Kr @ q + nonlinear, nonlinear

    e0, _ = energies()
    drift = 0.0
    nonlinear_peak = 0.0
    for k in range(1, 41):
        sim.step(k * 0.25)
        e, nl = energies()
        drift = max(drift, abs(e - e0) / e0)
        nonlinear_peak = max(nonlinear_peak, abs(nl) / e0)
    # The higher-order energy is exchanged with the linear one; the total stays constant to far
    # less than its share (a non-conservative f_se would show up at that level).
    assert drift < 1e-7
    assert nonlinear_peak > 1e3 * drift


def test_invalid_inputs_are_refused():
    sim = make(**AXIAL_TORSIONAL)
    sim.step(0.1)
    with pytest.raises(ValueError, match='finite'):
        sim.step(0.2, float('nan'))
    with pytest.raises(ValueError, match='max_top_speed'):
        sim.step(0.2, 1e3)
    with pytest.raises(ValueError, match='finite'):
        sim.step(float('inf'))
    with pytest.raises(ConfigError, match='integrator.dt'):
        ds.load_config(overrides={'integrator': {'dt': -1e-3}})
    assert sim.time == pytest.approx(0.1)


def test_failed_step_keeps_last_good_state():
    sim = make(**AXIAL_TORSIONAL, integrator={'max_iterations': 1, 'tolerance': 1e-14})
    before = sim.sample()
    with pytest.raises(SolverError, match='did not converge'):
        sim.step(0.01)
    after = sim.sample()
    assert after.time == before.time
    assert after.bit_speed == before.bit_speed
    assert after.rop == before.rop


def test_stick_slip_trend_with_wob_and_top_speed():
    def amplitude(wob, speed):
        sim = make(**AXIAL_TORSIONAL, operation={'initial_wob': wob, 'top_speed': speed})
        h = history(sim, 40.0, rate=50.0)
        return np.ptp(h[h[:, 0] > 20.0, 1]) / speed

    assert amplitude(50e3, 5.215) < 0.1 < amplitude(100e3, 5.215) < amplitude(200e3, 5.215)
    assert amplitude(250e3, 5.0) > amplitude(250e3, 8.0) > amplitude(250e3, 15.0)


def test_reset_restores_the_initial_state():
    sim = make(**AXIAL_TORSIONAL)
    s0 = sim.sample()
    sim.step(1.0)
    s1 = sim.reset()
    assert s1.time == 0.0 and s1.bit_speed == s0.bit_speed and s1.rop == s0.rop
    assert sim.step(1.0).bit_speed == pytest.approx(
        make(**AXIAL_TORSIONAL).step(1.0).bit_speed, rel=0, abs=0
    )


def test_bit_leaves_the_rock_and_comes_back():
    # A strongly dispersed germ (delta 0.6, seed 4: G12 = -0.46) drives the random WOB to
    # zero at times: the bit lifts off, flies free and lands on the hole bottom again.
    sim = make(**AXIAL_TORSIONAL, uncertainty={'delta': 0.6, 'seed': 4})
    h = history(sim, 20.0, rate=500.0)
    assert np.all(np.isfinite(h))
    off = h[:, 7] < 0.5
    assert off.any() and not off[-1]
    assert np.count_nonzero(np.diff(off.astype(int)) == -1) >= 1  # landings
    assert np.all(h[off, 3] == 0.0) and np.all(h[off, 4] == 0.0)  # no WOB/TOB in the air
    assert h[:, 3].min() >= 0.0
    assert sim.stats.halvings == 0


def test_held_top_torsional_basis_converges_faster():
    # Limit cycle of the axial-torsional paper case: mean ROP with 4 torsional modes of either
    # basis against the complete torsional space (56 modes: both bases span it).
    def mean_rop(basis, modes):
        sim = make(
            **AXIAL_TORSIONAL,
            discretization={'torsional_basis': basis, 'modes': {'torsional': modes}},
        )
        h = history(sim, 60.0, rate=20.0)
        return h[h[:, 0] > 20.0, 2].mean()

    exact = mean_rop('free_free', 56)
    assert mean_rop('held_top', 56) == pytest.approx(exact, rel=1e-6)
    err_free = abs(mean_rop('free_free', 4) / exact - 1.0)
    err_held = abs(mean_rop('held_top', 4) / exact - 1.0)
    assert err_held < 5e-4 < 3e-3 < err_free


def test_sample_without_the_lateral_profile_has_the_same_scalars_and_contacts():
    sim = make()
    full = sim.step(0.2)
    bare = sim.sample(lateral=False)
    for name in ('time', 'bit_speed', 'rop', 'wob', 'torque', 'depth', 'top_torque'):
        assert getattr(bare, name) == getattr(full, name)
    np.testing.assert_array_equal(bare.contact, full.contact)
    assert bare.lateral_y.size == bare.lateral_z.size == bare.radial.size == 0
    f = sim.forces  # the profile against numpy's products of the nodal rows
    np.testing.assert_allclose(full.lateral_y, f.node_v @ sim.state.q, rtol=1e-12, atol=1e-18)
    np.testing.assert_allclose(full.lateral_z, f.node_w @ sim.state.q, rtol=1e-12, atol=1e-18)
    np.testing.assert_allclose(full.radial, np.hypot(full.lateral_y, full.lateral_z), rtol=0)
