"""A forecast's bands in the rerun recording: beside the live bit speed and ROP.

Each quantile of each scenario is a series ``forecast/{bit_speed,rop}/<scenario>/q<level>`` on
the ``sim_time`` timeline, from the fork on (the future of the plot), drawn in the plots of the
bit speed and of the ROP (:mod:`~drillstring_ros.recorders.rerun.layout`).
"""

from __future__ import annotations

import re

import numpy as np

BANDED = ('bit_speed', 'rop')
_UNSAFE = re.compile(r'[^A-Za-z0-9_.-]')


def forecast_entities(message: dict) -> list[tuple[str, np.ndarray, np.ndarray]]:
    """(entity, times s of the sim_time timeline, values) of each banded series of a
    drillstring/forecast result (``stream.ForecastResult.message``)."""
    out = []
    for band in message['bands']:
        times = message['start_time'] + np.asarray(band['times'])
        name = _UNSAFE.sub('_', band['name']) or 'scenario'
        for signal in BANDED:
            rows = np.asarray(band[signal]).reshape(len(band['quantiles']), times.size)
            for level, values in zip(band['quantiles'], rows, strict=True):
                out.append((f'forecast/{signal}/{name}/q{level:g}', times, values))
    return out
