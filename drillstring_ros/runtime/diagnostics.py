"""The node's reports, without ROS: /diagnostics (two statuses and their flat record for the
recorders) and the summary printed at the end of the run.

``simulation`` carries the pace (real-time factor of the last window and of the run), step cost,
solver iterations, commands, resets and the germ; ``recording`` the state of each recorder.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from typing import Any

from drillstring_ros.analysis.summary import RunSummary, format_summary
from drillstring_ros.messages.schemas import flat_key
from drillstring_ros.recorders.sinks import OpenSink
from drillstring_ros.recorders.threaded import lag_text
from drillstring_ros.runtime.accounting import RunStats, Snapshot
from drillstring_ros.stream import DiagnosticValues

OK, WARN, ERROR = 0, 1, 2  # diagnostic_msgs/DiagnosticStatus levels
LAGGING = 0.97  # a window below this share of the asked real-time factor is a WARN


@dataclasses.dataclass(frozen=True)
class Status:
    """One diagnostic status: ``what`` it is about, level, message and key/values (text)."""

    what: str
    level: int
    message: str
    values: dict[str, str]


class DiagnosticsWindow:
    """Successive reports: each compares the counters with those of the previous report."""

    def __init__(self, clock: Callable[[], float] = time.monotonic) -> None:
        self.clock = clock
        self._t0 = clock()
        self._previous = RunStats()

    def report(
        self, snap: Snapshot, sinks: list[OpenSink], sink_errors: dict[str, str]
    ) -> list[Status]:
        """The ``simulation`` and ``recording`` statuses of this window."""
        now = self.clock()
        s, w = snap.stats, self._previous
        wall, self._t0, self._previous = now - self._t0, now, s
        n = s.steps - w.steps
        achieved = (s.node_time - w.node_time) / wall if wall > 0 else 0.0
        cost = (s.cost_sum - w.cost_sum) / n if n else 0.0
        target = snap.target
        lagging = not snap.paused and (
            s.overruns > w.overruns or (target > 0 and achieved < LAGGING * target)
        )
        values: dict[str, Any] = {
            'sim_time': f'{s.node_time:.6f}',
            'paused': snap.paused,
            'real_time_factor_target': target,
            'real_time_factor_achieved': f'{achieved:.4f}',
            'real_time_factor_mean': f'{s.run_sim / s.run_wall:.4f}' if s.run_wall else '0',
            'control_periods': s.steps,
            'step_cost_mean_ms': f'{cost * 1e3:.3f}',
            'step_cost_max_ms': f'{s.cost_max * 1e3:.3f}',
            'iterations_mean': f'{(s.iterations_sum - w.iterations_sum) / n:.2f}' if n else '0',
            'iterations_max': s.iterations_max,
            'pace_overruns': s.overruns,
            'commands_accepted': s.accepted,
            'commands_rejected': s.rejected,
            'wob_commands_accepted': s.wob_accepted,
            'wob_commands_rejected': s.wob_rejected,
            'block_commands_accepted': s.block_accepted,
            'block_commands_rejected': s.block_rejected,
            'resets': s.resets,
            'bit_stalled': s.bit_stalled,
            'bit_stalled_samples': s.stalled_samples,
            'realization': snap.realization,
            'seed': snap.seed,
            'delta': snap.delta,
        }
        solver = snap.solver
        values.update({f'solver_{k}': v for k, v in dataclasses.asdict(solver).items()})
        values['solver_mean_iterations'] = f'{solver.mean_iterations:.3f}'
        if snap.failure:
            level, message = ERROR, f'stopped: {snap.failure}'
        elif snap.paused:
            level, message = OK, 'paused'
        elif lagging:
            level = WARN
            message = f'cannot keep real_time_factor {target:g} (achieved {achieved:.3g})'
        else:
            level, message = OK, f'running at real_time_factor {achieved:.3g}'
        recorders = {
            kind: f'error: {sink.error}' if sink.error else f'writing {where}{lag_text(sink)}'
            for kind, where, sink in sinks
        }
        stopped = '; '.join(f'{k} stopped' for k in sink_errors)
        recording = stopped or ', '.join(recorders) + (
            ' recording' if recorders else 'not recording'
        )
        return [
            Status('simulation', level, message, text(values)),
            Status('recording', ERROR if sink_errors else OK, recording, text(recorders)),
        ]


def text(values: dict[str, Any]) -> dict[str, str]:
    """Values as the KeyValue strings of a DiagnosticStatus."""
    return {k: str(v) for k, v in values.items()}


def flatten(statuses: list[Status]) -> DiagnosticValues:
    """The flat record of a report for the recorders (see ``schemas.split_statuses``): each
    status' values, ``level`` and ``message``."""
    flat: DiagnosticValues = {}
    for status in statuses:
        fields = {**status.values, 'level': status.level, 'message': status.message}
        flat.update({flat_key(status.what, k): v for k, v in fields.items()})
    return flat


def summary_text(name: str, snap: Snapshot, summary: RunSummary, sinks: list[OpenSink]) -> str:
    """The end-of-run summary: mean ROP and WOB, bit speed range, real-time factor, files."""
    s = snap.stats
    result = summary.result(s.run_wall, s.run_sim)
    lines = [f'{name} summary: {s.node_time:.3f} s simulated']
    if summary.n:
        lines.append(format_summary(result))
    if s.run_cpu > 0.0:
        lines.append(
            f'simulated s per CPU s of the stepping thread: {s.run_sim / s.run_cpu:.2f}, '
            f'{100.0 * s.run_step_cpu / s.run_cpu:.1f} % of it in the simulator; the publishing '
            f'thread {s.publish_cpu:.2f} CPU s'
        )
    lines.append(f'real_time_factor asked: {snap.target:g}')
    lines.append(f'commands: {s.accepted} accepted, {s.rejected} rejected')
    lines.append(f'WOB commands: {s.wob_accepted} accepted, {s.wob_rejected} rejected')
    for kind, where, sink in sinks:
        state = f' (error: {sink.error})' if sink.error else ''
        lines.append(f'{kind} recording: {where}{state}')
    if not sinks:
        lines.append('no recordings (mcap_path and rerun not set)')
    if snap.failure:
        lines.append(f'stopped by: {snap.failure}')
    return '\n'.join(lines)
