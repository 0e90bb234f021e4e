"""The stick-slip metrics of the node's stream, without ROS: every published sample feeds a
sliding window, reported every ``METRICS_PERIOD`` s of simulated time after the first sample of
a stream (:meth:`MetricsWindow.restart`: at the start, after a reset and a change of rate)."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

from drillstring_ros.analysis.metrics import PeriodicMetrics, StickSlipMetrics
from drillstring_ros.config import Config
from drillstring_ros.stream import Event, Metrics, Sample

METRICS_PERIOD = 1.0  # s of simulated time between drillstring/metrics reports


class MetricsWindow:
    """Metrics of the published samples; ``publish`` gets every report, ``record`` its event
    for the recorders."""

    def __init__(
        self,
        record: Callable[[Event], None],
        publish: Callable[[StickSlipMetrics], None] = lambda metrics: None,
    ) -> None:
        self.record = record
        self.publish = publish
        self._metrics: PeriodicMetrics | None = None

    def restart(self, config: Config, values: dict[str, Any]) -> None:
        """A new window for a stream of ``config`` at ``values['publish_rate']`` (Hz)."""
        window = values['metrics_window'] or None
        rate = values['publish_rate']
        self._metrics = PeriodicMetrics(config, rate, window, METRICS_PERIOD)

    def add(self, samples: list[Sample]) -> None:
        """Feed published samples (node time) to the window; publish and record the reports
        that fell due."""
        for metrics in self._metrics.add_many(samples):
            self.publish(metrics)
            values = dataclasses.asdict(metrics)
            self.record(Metrics(values.pop('time'), values))
