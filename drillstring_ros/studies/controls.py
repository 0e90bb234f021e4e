"""Closed-loop studies of the controls testbed (no ROS): the SoftTorque law on the simulator
through the Python API, stick-slip figures of a run, and the bit-speed plot of docs/controls.md.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Sequence

import numpy as np

from drillstring_ros.analysis.metrics import SlidingMetrics
from drillstring_ros.config import Config
from drillstring_ros.controllers.softtorque import SoftTorque
from drillstring_ros.dynamics.evolve import evolve
from drillstring_ros.dynamics.simulator import Simulator
from drillstring_ros.stream import Metrics, Sample


def run_with_law(
    config: Config, duration: float, rate: float, law: SoftTorque | None, delay: int = 0
) -> list[Sample]:
    """``duration`` s of the simulator in control periods of 1 / ``rate`` s, the setpoint from
    ``law`` and the string torque at the top (the nominal top speed when ``law`` is None).

    The law gets the sample's top torque and speed (:meth:`SoftTorque.state_command`: with the
    PI drive, the motor torque less the rotor's inertia torque over the last period). Its
    command is applied ``delay`` control periods later (0: in the next period, as a
    controller in the loop without delay; the nominal speed until then).
    """
    nominal = config.operation.top_speed
    pending = deque([nominal] * delay)
    out: list[Sample] = []

    def setpoint() -> float:
        s = out[-1]
        if law is None:
            pending.append(nominal)
        else:
            pending.append(law.state_command(nominal, s.top_torque, s.top_speed, 1.0 / rate))
        return pending.popleft()

    for s, _ in evolve(Simulator(config), rate, until=duration, setpoint=setpoint):
        out.append(s)  # read by the setpoint of the next period
    return out[1:]  # the control periods, without the initial state


def stick_slip_figures(
    config: Config, samples: Sequence[Sample], rate: float, transient: float
) -> dict:
    """Bit and top speed ranges and the window metrics of the samples after ``transient`` s."""
    kept = [s for s in samples if s.time > transient]
    metrics = SlidingMetrics.from_config(config, rate, window=len(kept) / rate)
    for s in kept:
        metrics.add(s)
    r = metrics.result()
    bit = np.array([s.bit_speed for s in kept])
    top = np.array([s.top_speed for s in kept])
    return {
        'bit_min': float(bit.min()),
        'bit_max': float(bit.max()),
        'top_min': float(top.min()),
        'top_max': float(top.max()),
        'severity': r.severity,
        'stall_fraction': r.stall_fraction,
        'mean_rop': r.mean_rop,
        'mse': r.mse,
    }


def format_figures(name: str, f: dict) -> str:
    """One line of :func:`stick_slip_figures`."""
    return (
        f'{name:15s} bit speed {f["bit_min"]:6.3f} .. {f["bit_max"]:6.3f} rad/s, severity '
        f'{f["severity"]:.3f}, stalled {100 * f["stall_fraction"]:5.1f} %, mean ROP '
        f'{1e3 * f["mean_rop"]:.3f} mm/s, MSE {f["mse"] / 1e6:.1f} MPa, top speed '
        f'{f["top_min"]:.3f} .. {f["top_max"]:.3f} rad/s'
    )


def _pyplot():
    import matplotlib

    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    return plt


def plot_points(runs: dict[str, dict[str, Sequence[Sample]]], path: str) -> None:
    """PNG, one panel per point: the bit speed of each of its runs and the top speed of its
    run ``softtorque``."""
    plt = _pyplot()
    fig, axes = plt.subplots(len(runs), 1, figsize=(9, 2.8 * len(runs)), squeeze=False)
    for ax, (point, by_law) in zip(axes[:, 0], runs.items(), strict=True):
        for law, samples in by_law.items():
            t = [s.time for s in samples]
            ax.plot(t, [s.bit_speed for s in samples], lw=0.9, label=f'bit speed, {law}')
            if law == 'softtorque':
                ax.plot(t, [s.top_speed for s in samples], lw=0.6, label=f'top speed, {law}')
        ax.set_title(point, fontsize=10)
        ax.set_ylabel('rad/s')
        ax.legend(loc='upper right', fontsize=8)
        ax.grid(alpha=0.3)
    axes[-1, 0].set_xlabel('simulated time (s)')
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_wob_step(samples: Sequence[Sample], metrics: Sequence[Metrics], path: str) -> None:
    """PNG of a WOB step: WOB and ROP of the samples and the window means of the metrics."""
    plt = _pyplot()
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(9, 5.5), sharex=True)
    t = [s.time for s in samples]
    tm = [m.stamp for m in metrics]
    top.plot(t, [s.wob / 1e3 for s in samples], lw=0.6, label='WOB')
    top.plot(tm, [m.values['mean_wob'] / 1e3 for m in metrics], 'o-', ms=3, label='metrics mean')
    top.set_ylabel('kN')
    bottom.plot(t, [3600 * s.rop for s in samples], lw=0.6, label='ROP')
    bottom.plot(
        tm, [3600 * m.values['mean_rop'] for m in metrics], 'o-', ms=3, label='metrics mean'
    )
    bottom.set_ylabel('m/h')
    bottom.set_xlabel('simulated time (s)')
    for ax in (top, bottom):
        ax.legend(loc='lower right', fontsize=8)
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_bit_speed(runs: dict[str, Sequence[Sample]], path: str, top_of: str | None = None):
    """PNG of the bit speed of each run (and the top speed of run ``top_of``)."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(9, 4))
    for name, samples in runs.items():
        t = [s.time for s in samples]
        ax.plot(t, [s.bit_speed for s in samples], lw=1, label=f'bit speed, {name}')
        if name == top_of:
            ax.plot(t, [s.top_speed for s in samples], lw=0.8, label=f'top speed, {name}')
    ax.set_xlabel('simulated time (s)')
    ax.set_ylabel('rad/s')
    ax.legend(loc='upper right')
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
