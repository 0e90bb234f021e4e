"""The auto-driller's law against a closed-form plant: the drill line and the string as one
axial spring of the stiffness of their series (E A / L of each section), a bit drilling at the
linearised Tucker-Wang rate ``rop = a2 WOB - a1 + a3 w`` and a hook load ``W_hang - WOB``.

- On bottom within the limits, from steady drilling at 60 kN, the WOB follows the second-order
  response of the module docstring (natural frequency sqrt(k ki), damping k (kp + c) / (2
  sqrt(k ki))) within 0.5 % of the step.
- From 0.5 m off bottom with the defaults (approach 0.05 m/s, ROP cap 0.01 m/s) and
  2 kN of hook-load noise it tags within a minute and holds 100 kN within 5 %; the overshoot
  and the settling time are printed and bounded.
- The ROP mode gives the closed-form steady WOB, the torque mode holds its torque on bit, a
  setpoint changed at run time is reached, and bad settings are refused in one line.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from drillstring_ros.config import load_config
from drillstring_ros.controllers.autodriller import (
    AutoDriller,
    axial_stiffness,
    settings_problem,
    tuned_gains,
    tuned_settings,
)

CONFIG = load_config()
LAW = CONFIG.bit_rock
SPEED = CONFIG.operation.top_speed
K = axial_stiffness(CONFIG)  # N/m, the string alone (a stiff line)
C = LAW.a2  # m/(N s)
R0 = LAW.a3 * SPEED - LAW.a1  # m/s, the rate at zero WOB (negative: no drilling below W0)
PER_WOB = LAW.a4 * LAW.a2 / SPEED  # m, torque on bit per newton of WOB
HANG = 1.0e6  # N, the hook load off bottom
TORQUE_OFF = 3.0e3  # N m, the surface torque off bottom
PERIOD = 0.01  # s, the control period
SUBSTEPS = 50


class Plant:
    """Block at ``block`` (m, down), hole bottom at ``hole`` (m); the spring compresses by the
    block's travel beyond the bottom; between control periods the bit drills at the linear
    rate (explicit Euler on SUBSTEPS substeps, 0.2 ms)."""

    def __init__(self, clearance: float, noise: float = 0.0, seed: int = 1) -> None:
        self.block, self.hole = 0.0, clearance
        self.noise = noise
        self.rng = np.random.default_rng(seed)

    @property
    def wob(self) -> float:
        return K * max(0.0, self.block - self.hole)

    def advance(self, velocity: float, dt: float = PERIOD) -> None:
        h = dt / SUBSTEPS
        for _ in range(SUBSTEPS):
            self.hole += h * max(0.0, C * self.wob + R0) if self.wob > 0.0 else 0.0
            self.block += h * velocity

    def measure(self) -> tuple[float, float]:
        """(hook load N, surface torque N m) as the rig reads them."""
        tob = PER_WOB * self.wob
        return HANG - self.wob + self.noise * self.rng.standard_normal(), TORQUE_OFF + tob


def run(driller: AutoDriller, plant: Plant, duration: float, changes=None) -> np.ndarray:
    """(t, WOB, velocity, ROP) of each control period."""
    rows = []
    for k in range(round(duration / PERIOD) + 1):
        t = k * PERIOD
        if changes and k in changes:
            driller.change(**changes[k])
        hook, torque = plant.measure()
        v = driller.command(t, hook, torque)
        rop = max(0.0, C * plant.wob + R0) if plant.wob > 0.0 else 0.0
        rows.append((t, plant.wob, v, rop))
        plant.advance(v)
    return np.array(rows)


def test_on_bottom_the_wob_follows_the_second_order_closed_form():
    kp, ki = tuned_gains(K, C)
    start, target = 60.0e3, 100.0e3
    settings = tuned_settings(
        CONFIG,
        setpoint=target,
        max_rop=1.0,
        tag_wob=1.0,
        approach_speed=C * start + R0,  # the block moving with the bit, drilling at `start`
        off_bottom_hook_load=HANG,
        off_bottom_torque=TORQUE_OFF,
    )
    assert (settings.kp, settings.ki) == (kp, ki)
    driller = AutoDriller(settings)
    plant = Plant(clearance=0.0)
    plant.block = start / K
    rows = run(driller, plant, 30.0)
    assert driller.tag_time == 0.0
    # the closed form: W'' + k (kp + c) W' + k ki (W - W*) = 0 from W(0), W'(0)
    wn = math.sqrt(K * ki)
    zeta = K * (kp + C) / (2.0 * wn)
    assert (wn, zeta) == pytest.approx((0.5, 0.9))
    v0 = min(settings.approach_speed, settings.max_rop)  # I-P: no proportional kick
    w0, dw0 = start - target, K * (v0 - C * start - R0)
    wd = wn * math.sqrt(1.0 - zeta**2)
    t = rows[:, 0]
    a, b = w0, (dw0 + zeta * wn * w0) / wd
    closed = target + np.exp(-zeta * wn * t) * (a * np.cos(wd * t) + b * np.sin(wd * t))
    # the law sees each period's WOB and holds its velocity over it: within 0.5 % of the step
    assert np.max(np.abs(rows[:, 1] - closed)) < 0.005 * (target - start)


def startup(
    noise: float = 2.0e3, duration: float = 120.0, **values
) -> tuple[AutoDriller, np.ndarray]:
    driller = AutoDriller(tuned_settings(CONFIG, **values))
    rows = run(driller, Plant(clearance=0.5, noise=noise), duration)
    return driller, rows


def test_from_half_a_metre_off_bottom_it_tags_within_a_minute_and_holds_100_kn():
    driller, rows = startup()
    t, wob = rows[:, 0], rows[:, 1]
    assert driller.phase == 'drilling'
    assert 0.5 / 0.05 < driller.tag_time < 60.0  # lowered at the approach speed, then tagged
    assert np.all(wob[t < driller.tag_time - 0.5] == 0.0)  # no weight before the tag
    after = t > driller.tag_time
    peak = wob[after].max()
    overshoot = (peak - 100.0e3) / 100.0e3
    outside = np.abs(wob - 100.0e3) > 0.05 * 100.0e3
    settled = t[np.nonzero(outside)[0][-1] + 1] - driller.tag_time
    print(
        f'\nauto-driller from 0.5 m off bottom: tag at {driller.tag_time:.2f} s, overshoot '
        f'{100 * overshoot:.1f} %, within 5 % of 100 kN {settled:.1f} s after the tag'
    )
    assert overshoot < 0.02 and settled < 30.0
    held = wob[t > driller.tag_time + settled]
    assert np.all(np.abs(held - 100.0e3) <= 0.05 * 100.0e3)
    rop = rows[t > 100.0, 3].mean()  # steady drilling: the block follows the bit
    assert rows[t > 100.0, 2].mean() == pytest.approx(rop, rel=0.02)
    assert rop == pytest.approx(C * 100.0e3 + R0, rel=0.02)


def test_the_rop_mode_gives_the_closed_form_steady_wob_and_the_cap_holds():
    _, rows = startup(noise=0.0, duration=240.0, mode='rop', setpoint=2.0e-3)
    steady = rows[rows[:, 0] > 230.0]  # 10 time constants 1 / (k c) = 21 s after the tag
    assert np.all(steady[:, 2] == 2.0e-3)
    assert steady[:, 1].mean() == pytest.approx((2.0e-3 - R0) / C, rel=0.01)
    _, capped = startup(noise=0.0, mode='rop', setpoint=5.0e-3, max_rop=3.0e-3)
    assert capped[capped[:, 0] > 100.0, 2].max() == 3.0e-3


def test_the_torque_mode_holds_its_torque_on_bit():
    target = PER_WOB * 100.0e3  # the torque on bit at 100 kN, N m
    _, rows = startup(mode='torque', setpoint=target)
    tob = PER_WOB * rows[rows[:, 0] > 80.0, 1]
    assert np.all(np.abs(tob - target) <= 0.05 * target)


def test_a_setpoint_changed_at_run_time_is_reached():
    driller = AutoDriller(tuned_settings(CONFIG))
    rows = run(driller, Plant(clearance=0.5), 150.0, changes={8000: {'setpoint': 140.0e3}})
    late = rows[rows[:, 0] > 130.0, 1]
    assert np.all(np.abs(late - 140.0e3) <= 0.02 * 140.0e3)
    with pytest.raises(ValueError, match='^setpoint: '):
        driller.change(setpoint=math.nan)


@pytest.mark.parametrize(
    ('values', 'start'),
    [
        ({'mode': 'speed'}, 'mode: '),
        ({'max_rop': 0.0}, 'max_rop: '),
        ({'setpoint': -1.0}, 'setpoint: '),
        ({'ki': math.inf}, 'ki: '),
    ],
)
def test_bad_settings_are_refused_in_one_line(values, start):
    settings = tuned_settings(CONFIG)
    problem = settings_problem(type(settings)(**{**settings.__dict__, **values}))
    assert problem.startswith(start) and '\n' not in problem
