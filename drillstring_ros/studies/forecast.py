"""What-if forecasts under uncertainty: the request, its checks and the reduction to bands.

A forecast forks the live simulator's state into N realizations of the random bit-rock law
(realization i of a forecast seeded s has the germ of (s, i), as in the Monte Carlo) and runs
each scenario's setpoint schedules over the horizon (:mod:`forecast_rows`, in worker processes:
:mod:`forecast_pool`). Per scenario it returns quantile bands on a time grid of the bit speed,
the ROP, the WOB and the surface torque, the probabilities of stick-slip (the severity of the
bit speed over the horizon above a threshold) and of a stall (the bit sticks or the rock holds
it, at some control period of the horizon), and the quantiles of the mean ROP. SI units.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from drillstring_ros.analysis.metrics import severity
from drillstring_ros.analysis.stick_phase import sticking
from drillstring_ros.dynamics.bit.germ import check_delta
from drillstring_ros.dynamics.rig.drawworks import checked_wob_setpoint

MAX_HORIZON = 600.0  # s
MAX_REALIZATIONS = 1024
QUANTILES = (0.05, 0.5, 0.95)
SEVERITY_THRESHOLD = 0.5
GRID = 0.1  # s between the points of the bands' time grid (a multiple of the control period)
# Per control period and realization, the recorded columns (forecast_rows.record_periods).
BIT_SPEED, ROP, WOB, SURFACE_TORQUE, TOP_SPEED, STALLED_COLUMN = range(6)
COLUMNS = 6
BANDS = ('bit_speed', 'rop', 'wob', 'surface_torque')  # the banded columns, in column order


@dataclass(frozen=True)
class Scenario:
    """Setpoint schedules from the fork: from ``times[k]`` (s after the fork) on, the top-drive
    speed ``top_speed[k]`` (rad/s) and the WOB ``wob[k]`` (N); empty arrays hold."""

    name: str
    times: tuple[float, ...] = ()
    top_speed: tuple[float, ...] = ()
    wob: tuple[float, ...] = ()


@dataclass(frozen=True)
class Request:
    """A checked forecast request (``check_request``)."""

    horizon: float  # s
    realizations: int
    delta: float
    seed: int
    scenarios: tuple[Scenario, ...]
    quantiles: tuple[float, ...]
    severity_threshold: float


@dataclass(frozen=True)
class Limits:
    """What the simulator accepts: top-drive speed (rad/s), WOB and buckling load (N)."""

    max_top_speed: float
    max_wob: float
    buckling_wob: float

    @classmethod
    def of(cls, sim) -> Limits:
        """The limits of a Simulator."""
        return cls(sim.max_top_speed, sim.config.operation.max_wob, sim.buckling_wob)


def check_request(
    horizon: float,
    realizations: int,
    delta: float,
    seed: int,
    scenarios: list[Scenario],
    quantiles: list[float],
    severity_threshold: float,
    limits: Limits,
    node_delta: float,
) -> Request:
    """The request of the goal's fields, defaults filled in (delta NaN: ``node_delta``; no
    scenario: one that holds; no quantiles: ``QUANTILES``; threshold 0: 0.5); ValueError whose
    message names the field otherwise."""
    horizon = float(horizon)
    if not (math.isfinite(horizon) and 0.0 < horizon <= MAX_HORIZON):
        raise ValueError(f'horizon must be in (0, {MAX_HORIZON:g}] s, got {horizon}')
    if not 1 <= int(realizations) <= MAX_REALIZATIONS:
        raise ValueError(f'realizations must be in [1, {MAX_REALIZATIONS}], got {realizations}')
    delta = node_delta if math.isnan(delta) else float(delta)
    try:
        check_delta(delta)
    except ValueError as exc:
        raise ValueError(f'delta: {exc}') from None
    qs = tuple(float(q) for q in quantiles) or QUANTILES
    if not all(0.0 < q < 1.0 for q in qs) or any(b <= a for a, b in itertools.pairwise(qs)):
        raise ValueError(f'quantiles must be in (0, 1) and increasing, got {list(qs)}')
    threshold = float(severity_threshold) or SEVERITY_THRESHOLD
    if not (math.isfinite(threshold) and threshold > 0.0):
        raise ValueError(f'severity_threshold must be a positive number, got {threshold}')
    checked = tuple(
        _check_scenario(s, f'scenarios[{k}]', horizon, limits) for k, s in enumerate(scenarios)
    )
    return Request(
        horizon,
        int(realizations),
        delta,
        int(seed),
        checked or (Scenario('hold'),),
        qs,
        threshold,
    )


def _check_scenario(s: Scenario, where: str, horizon: float, limits: Limits) -> Scenario:
    """``s`` with float tuples and a name; ValueError naming ``where``'s field otherwise."""
    times = tuple(float(t) for t in s.times)
    if not all(math.isfinite(t) and 0.0 <= t <= horizon for t in times):
        raise ValueError(f'{where}.times must be finite, in [0, horizon = {horizon:g}] s')
    if any(b <= a for a, b in itertools.pairwise(times)):
        raise ValueError(f'{where}.times must be strictly increasing, got {list(times)}')
    speeds, wobs = tuple(map(float, s.top_speed)), tuple(map(float, s.wob))
    for field, values in (('top_speed', speeds), ('wob', wobs)):
        if values and len(values) != len(times):
            raise ValueError(
                f'{where}.{field} needs one value per time ({len(times)}), got {len(values)}'
            )
    if times and not (speeds or wobs):
        raise ValueError(f'{where}: times given without top_speed or wob')
    for v in speeds:
        if not (math.isfinite(v) and abs(v) <= limits.max_top_speed):
            raise ValueError(
                f'{where}.top_speed must be finite, within max_top_speed '
                f'{limits.max_top_speed:g} rad/s, got {v}'
            )
    for v in wobs:
        try:
            checked_wob_setpoint(v, limits.max_wob, limits.buckling_wob)
        except ValueError as exc:
            raise ValueError(f'{where}.wob: {exc}') from None
    return Scenario(s.name or where, times, speeds, wobs)


@dataclass(frozen=True)
class Band:
    """The forecast of one scenario: bands (len(quantiles), len(times)) of each of ``BANDS``,
    the probabilities, the mean ROP quantiles (m/s) and the wall time (s); ``failed``
    realizations (the solver gave up) are left out of the figures."""

    name: str
    times: np.ndarray
    quantiles: tuple[float, ...]
    bands: dict[str, np.ndarray]
    probability_stick_slip: float
    probability_stall: float
    mean_rop: np.ndarray
    wall_time: float
    failed: int

    def fields(self) -> dict:
        """The fields of drillstring_msgs/ForecastBand as plain values (bands quantile-major)."""
        return {
            'name': self.name,
            'times': self.times.tolist(),
            'quantiles': list(self.quantiles),
            **{b: self.bands[b].ravel().tolist() for b in BANDS},
            'probability_stick_slip': self.probability_stick_slip,
            'probability_stall': self.probability_stall,
            'mean_rop': self.mean_rop.tolist(),
            'wall_time': self.wall_time,
        }


@dataclass(frozen=True)
class Rows:
    """What a worker returns of its realizations of a scenario: the banded columns on the grid
    (R, len(BANDS), n_grid), per realization the severity over the horizon, whether it stalled
    and its mean ROP (m/s), the failed flags and the wall time of the work (s)."""

    grid: np.ndarray
    severity: np.ndarray
    stalled: np.ndarray
    mean_rop: np.ndarray
    failed: np.ndarray
    wall_time: float

    @classmethod
    def of_record(cls, record: np.ndarray, grid_every: int, failed, wall_time: float) -> Rows:
        """From the record (n_periods + 1, R, COLUMNS: the fork, then each period's end)."""
        horizon = record[1:]
        bit = horizon[:, :, BIT_SPEED]
        sev = np.array(
            [
                severity(lo, hi, m)
                for lo, hi, m in zip(bit.min(0), bit.max(0), bit.mean(0), strict=True)
            ]
        )
        stuck = sticking(bit, horizon[:, :, TOP_SPEED]) | (horizon[:, :, STALLED_COLUMN] > 0.5)
        grid = record[::grid_every, :, : len(BANDS)].transpose(1, 2, 0)
        return cls(
            np.ascontiguousarray(grid),
            sev,
            stuck.any(0),
            horizon[:, :, ROP].mean(0),
            np.asarray(failed, bool).copy(),
            wall_time,
        )

    @classmethod
    def join(cls, parts: list[Rows]) -> Rows:
        """The rows of ``parts`` in order; the wall time their longest."""
        return cls(
            *(np.concatenate([getattr(p, f) for p in parts]) for f in _ROW_FIELDS),
            max(p.wall_time for p in parts),
        )


_ROW_FIELDS = ('grid', 'severity', 'stalled', 'mean_rop', 'failed')


def reduce(name: str, rows: Rows, times: np.ndarray, request: Request, wall: float) -> Band:
    """The band of a scenario from all its rows (``wall``: its wall time, s)."""
    ok = ~rows.failed
    q = np.asarray(request.quantiles)
    n = int(ok.sum())
    if n == 0:
        nan = np.full((q.size, times.size), np.nan)
        bands = {b: nan for b in BANDS}
        none = np.full(q.size, np.nan)
        return Band(
            name, times, request.quantiles, bands, math.nan, math.nan, none, wall, rows.failed.size
        )
    grid = rows.grid[ok]
    bands = {b: np.quantile(grid[:, k], q, axis=0) for k, b in enumerate(BANDS)}
    return Band(
        name,
        times,
        request.quantiles,
        bands,
        float(np.count_nonzero(rows.severity[ok] > request.severity_threshold) / n),
        float(np.count_nonzero(rows.stalled[ok]) / n),
        np.quantile(rows.mean_rop[ok], q),
        wall,
        int(rows.failed.size - n),
    )
