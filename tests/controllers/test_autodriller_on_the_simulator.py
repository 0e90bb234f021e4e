"""The auto-driller's law closed on the real Simulator, without ROS.

Each control period (10 ms, as the node at its default publish rate): the Simulator's sample
-> the rig/surface message exactly as the node publishes it (its bytes, from
``messages.sensors.RigTopics``) -> the law in mode ``wob`` at 100 kN (the gains the node tunes
from the configuration) -> ``Simulator.set_block_velocity``, applied over the next period as
the node's lock-step applies the answer to a state. The configuration is the paper's string on
the drill line (``hoisting.model: block``), axial-torsional (the tests' reduced model, for
speed), off bottom at 0.5 m, the top drive at 5.2 rad/s, and a formation layer whose a1, a2,
a3 are halved 15 cm below the starting bottom; the weight indicator exact, then with 2 kN of
noise (``sensors.noise.hook_load``, seeded: the same bits every run).

- It tags the bottom within a minute, never in the air (before the ramp of the approach the
  starting block's axial mode swung the hook load by +-30 kN and the law tagged at 1.07 s,
  then lowered at the ROP cap for 50 s);
- it then holds the bit's WOB within 5 % of 100 kN; the overshoot, the settling time and the
  steady error are printed;
- the layer, entered at the held WOB, halves the ROP and the WOB stays held; only the sample
  of the entry itself (the step whose law switched under a bit still moving at the old ROP)
  carries a spike (~130 kN for that one step, printed, not asserted). The ROP: the law's
  rate is linear in a1, a2, a3 at a given WOB and bit speed, but the bit speed oscillates (2
  to 8.5 rad/s at 5.2 rad/s and 100 kN) and the ROP's regularised dependence on it
  (``bit_rock.regularization`` 2 rad/s) makes a window's mean ROP follow its mean bit speed:
  over 10 s windows the ratio scatters from 0.49 to 0.53; over the ~45 s held before the top
  and the 60 s after it, it is within 2 %.
"""

from __future__ import annotations

import struct

import numpy as np
import pytest

from drillstring_ros.config import load_config, replace
from drillstring_ros.controllers.autodriller import AutoDriller, line_stiffness, tuned_settings
from drillstring_ros.dynamics.evolve import run_info
from drillstring_ros.dynamics.simulator import Simulator
from drillstring_ros.messages import schemas
from drillstring_ros.messages.sensors import RigTopics

PERIOD = 0.01  # s, the control period (publish_rate 100 Hz)
CLEARANCE = 0.5  # m, off bottom at the start
TOP_SPEED = 5.2  # rad/s
SETPOINT = 100.0e3  # N
BAND = 0.05  # the WOB held within 5 % of the setpoint
LAYER_BELOW = 0.15  # m, the layer's top below the starting hole bottom (entered at ~80 s)
AFTER_LAYER = 80.0  # s simulated after the layer is entered
HOOK_NOISE = 2.0e3  # N, standard deviation of the weight indicator's noise (seeded)
SETTLING = 20.0  # s after the entry before the new layer's ROP is measured
SURFACE = struct.Struct('<6d')  # SurfaceMeasurements' fields after the header, float64


def surface_message(topics: RigTopics, sample) -> tuple[float, float, float]:
    """(stamp s, hook load N, surface torque N m) of the rig/surface message the node
    publishes with ``sample``, read back from its CDR bytes as the autodriller node reads it."""
    ns = topics.origin + round(sample.time * 1e9)
    data = dict(topics.messages(ns, sample))[schemas.SURFACE]
    hook_load, surface_torque = SURFACE.unpack_from(data, len(data) - SURFACE.size)[:2]
    sec, nanosec = divmod(ns, 1_000_000_000)
    return sec + 1e-9 * nanosec, hook_load, surface_torque


@pytest.fixture(scope='module', params=[0.0, HOOK_NOISE], ids=['exact', 'noisy'])
def run(request):
    """The closed loop from off bottom until AFTER_LAYER s after the layer's top, the hook
    load read exact or with HOOK_NOISE: (law, samples of every period, the layer's top m)."""
    base = replace(
        load_config(),
        physics={'lateral': False},
        hoisting={'model': 'block'},
        operation={
            'start': 'off_bottom',
            'off_bottom_clearance': CLEARANCE,
            'top_speed': TOP_SPEED,
        },
    )
    rock = base.bit_rock
    top = base.geometry.length + CLEARANCE + LAYER_BELOW
    halved = {'name': 'hard', 'top': top, 'a1': rock.a1 / 2, 'a2': rock.a2 / 2}
    cfg = replace(
        base,
        formation={'layers': [halved | {'a3': rock.a3 / 2}]},
        sensors={'noise': {'hook_load': request.param}},
    )
    sim = Simulator(cfg)
    topics = RigTopics.of_run(run_info(sim, 1.0 / PERIOD, 10.0))
    law = AutoDriller(tuned_settings(cfg, line_stiffness(cfg), mode='wob', setpoint=SETPOINT))
    sample = sim.sample(lateral=False)
    samples, entered = [sample], None
    while entered is None or sample.time < entered + AFTER_LAYER - 1e-9:
        sim.set_block_velocity(law.command(*surface_message(topics, sample)))
        sample = sim.step(sample.time + PERIOD, lateral=False)
        samples.append(sample)
        if entered is None and sample.layer == 'hard':
            entered = sample.time
        assert sample.time < 300.0, 'the layer was never reached'
    return law, samples, top


def series(samples, name: str) -> np.ndarray:
    return np.array([getattr(s, name) for s in samples])


def settling(law, samples) -> tuple[float, float, float]:
    """(settling time s after the tag: the bit's WOB within BAND of the setpoint from then
    until the layer, the layer's entry s, the overshoot as a fraction of the setpoint)."""
    t, wob = series(samples, 'time'), series(samples, 'wob')
    entered = t[np.argmax(series(samples, 'layer') == 'hard')]
    drilling = (t > law.tag_time) & (t < entered)
    outside = drilling & (np.abs(wob / SETPOINT - 1.0) > BAND)
    settled = t[np.flatnonzero(outside)[-1] + 1] - law.tag_time
    return settled, entered, max(0.0, wob[drilling].max() / SETPOINT - 1.0)


def test_it_tags_within_a_minute_and_holds_100_kn(run):
    law, samples, _ = run
    t, wob, on_bottom = (
        series(samples, 'time'),
        series(samples, 'wob'),
        series(samples, 'on_bottom'),
    )
    contact = t[np.argmax(on_bottom)]  # the first period the bit is on the rock
    settled, entered, overshoot = settling(law, samples)
    assert law.phase == 'drilling'
    assert law.tag_time < 60.0
    # Not in the air: lowered over the clearance first, tagged when the weight came on.
    assert CLEARANCE / law.settings.approach_speed < law.tag_time
    assert contact <= law.tag_time < contact + 1.0
    assert np.all(wob[t < contact] == 0.0)
    held = (t > law.tag_time + settled + 10.0) & (t < entered)
    error = wob[held].mean() / SETPOINT - 1.0
    print(
        f'\nauto-driller on the Simulator from {CLEARANCE} m off bottom: contact at '
        f'{contact:.2f} s, tag at {law.tag_time:.2f} s, overshoot {100 * overshoot:.2f} %, '
        f'within 5 % of 100 kN {settled:.1f} s after the tag, steady WOB error '
        f'{100 * error:+.3f} % (range {wob[held].min():.0f}..{wob[held].max():.0f} N over '
        f'{held.sum() * PERIOD:.0f} s), tare off by {law.hook_off - samples[0].hook_load:+.0f} N'
    )
    assert settled < 30.0 and overshoot < BAND
    assert held.sum() * PERIOD > 10.0  # the layer is entered at the held WOB
    steady = (t > law.tag_time + settled) & (t < entered)
    assert np.all(np.abs(wob[steady] / SETPOINT - 1.0) <= BAND)
    assert abs(error) < 0.01


def test_the_layer_with_a1_a2_a3_halved_halves_the_rop(run):
    law, samples, top = run
    t, hole = series(samples, 'time'), series(samples, 'hole_depth')
    speed = series(samples, 'bit_speed')
    settled, entered, _ = settling(law, samples)
    assert hole[t < entered].max() < top <= hole[t >= entered].min() + 1e-4

    def mean_rop(start: float, end: float) -> tuple[float, float]:
        """(the hole's mean ROP m/s, the mean bit speed rad/s) over [start, end] s."""
        inside = (t >= start) & (t <= end)
        rop = (hole[inside][-1] - hole[inside][0]) / (t[inside][-1] - t[inside][0])
        return rop, speed[inside].mean()

    held = law.tag_time + settled + 10.0
    assert entered - held > 30.0  # a long held window before the top
    before, speed_before = mean_rop(held, entered)
    after, speed_after = mean_rop(entered + SETTLING, t[-1])
    wob = series(samples, 'wob')
    spike, wob = wob[t == entered][0], wob[t > entered]
    print(
        f'\nlayer entered at {entered:.2f} s: ROP {1e3 * before:.3f} mm/s over '
        f'{held:.0f}..{entered:.0f} s (bit speed {speed_before:.3f} rad/s) -> '
        f'{1e3 * after:.3f} mm/s over {entered + SETTLING:.0f}..{t[-1]:.0f} s '
        f'({speed_after:.3f} rad/s), ratio {after / before:.4f}; WOB {spike:.0f} N at the '
        f'entry, {wob.min():.0f}..{wob.max():.0f} N after it'
    )
    assert after / before == pytest.approx(0.5, rel=0.03)
    assert np.all(np.abs(wob / SETPOINT - 1.0) <= BAND)
