"""A germ with no drilling equilibrium stalls the bit on the rock, the same way at dt and dt/2."""

from __future__ import annotations

import numpy as np
import pytest

import drillstring_ros as ds
from drillstring_ros.analysis.summary import RunSummary, format_summary
from drillstring_ros.config import replace
from drillstring_ros.model.modal import modal_analysis

REALIZATION = 54  # G12 = 0.106 at delta 0.1, seed 0: WOB_r > 100 kN at every rop > 0
DURATION = 1.0  # s


@pytest.fixture(scope='module')
def runs():
    """(onset time, samples every 10 ms) at dt = 2 ms and 1 ms."""
    base = replace(ds.load_config(), uncertainty={'delta': 0.1})
    basis = modal_analysis(base)
    out = {}
    for dt in (0.002, 0.001):
        sim = ds.Simulator(
            replace(base, integrator={'dt': dt}), realization=REALIZATION, basis=basis
        )
        onset = None
        while onset is None and sim.time < DURATION:
            if sim.step(sim.time + dt).stalled:
                onset = sim.time
        samples = [sim.step(0.01 * k) for k in range(round(onset / 0.01) + 1, 101)]
        out[dt] = onset, samples
    return out


def test_germ_has_no_drilling_root_and_stalls_at_once(runs):
    for onset, samples in runs.values():
        # The bit decelerates from 2.6 mm/s to rest within a few ms and stays there.
        assert onset < 0.01
        assert all(s.stalled and s.on_bottom for s in samples)
        assert max(abs(s.rop) for s in samples) < 1e-12


def test_stall_is_dt_independent(runs):
    (on1, s1), (on2, s2) = runs[0.002], runs[0.001]
    assert abs(on1 - on2) <= 0.002  # within one coarse step
    late = slice(-50, None)  # 0.5-1 s
    wob1 = np.array([s.wob for s in s1[late]])
    wob2 = np.array([s.wob for s in s2[late]])
    # The reaction holding the bit is the string's, free of the period-2 oscillation of a
    # velocity multiplier: the same at both steps to 0.1 %.
    np.testing.assert_allclose(wob1, wob2, rtol=1e-3)
    assert np.ptp(wob1) < 5e3
    w1 = np.array([s.bit_speed for s in s1[late]])
    w2 = np.array([s.bit_speed for s in s2[late]])
    np.testing.assert_allclose(w1, w2, atol=2e-3 * np.max(np.abs(w1)))
    # Drilled before the stall: microns, equal to within the initial ROP times a coarse step.
    assert 0.0 < s2[-1].depth < s1[-1].depth < 2.7e-3 * on1
    assert s1[-1].depth - s2[-1].depth < 2.7e-3 * 0.002


def test_run_summary_counts_the_stalled_samples(runs):
    _, samples = runs[0.002]
    summary = RunSummary()
    for s in samples:
        summary.add(s)
    result = summary.result()
    assert result['bit_stalled_fraction'] == 1.0 and result['off_bottom_fraction'] == 0.0
    assert 'held on the rock at ROP = 0 100.0 %' in format_summary(result)
