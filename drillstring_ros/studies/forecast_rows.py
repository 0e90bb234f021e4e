"""One share of a forecast: realizations forked from a snapshot of a simulator, in one Batch.

A snapshot is a deep copy of the live Simulator (every attribute: modal coordinates and rates,
top drive, bit contact, hole, setpoints, counters and whatever state the simulator carries),
its modal basis shared (it never changes). Each realization is a copy of it with the germ of
(seed, i, delta) (``Simulator.redraw_germ``); the rows step control period after control period,
the scenario's setpoints applied at the start of the periods their times round to, as the node
applies commands (a WOB ramp steps each row on its own simulator: ``Batch.step_each``). After
each period the record of every row holds what the node publishes of that state
(``periods.record_state``): the forecast of delta 0 and one realization is the node's own
future bit for bit when the node runs the same setpoints.
"""

from __future__ import annotations

import copy
import io
import math
import pickle
import time
from dataclasses import dataclass

import numpy as np
from numba import njit

from drillstring_ros.dynamics.batch.rows import Batch
from drillstring_ros.dynamics.bit.law import STALLED
from drillstring_ros.dynamics.simulator import Simulator
from drillstring_ros.dynamics.step import state as slot
from drillstring_ros.dynamics.step.periods import (
    N_RECORD,
    RECORD_BIT_SPEED,
    RECORD_ROP,
    RECORD_TOP_TORQUE,
    record_state,
)
from drillstring_ros.dynamics.step.records import StepState
from drillstring_ros.model.modal import ModalBasis
from drillstring_ros.studies.forecast import (
    BIT_SPEED,
    COLUMNS,
    GRID,
    ROP,
    STALLED_COLUMN,
    SURFACE_TORQUE,
    TOP_SPEED,
    WOB,
    Request,
    Rows,
    Scenario,
)


class Cancelled(Exception):
    """The forecast was cancelled."""


def take_snapshot(sim: Simulator) -> Simulator:
    """A copy of ``sim`` with all its state (its reduced model and modal basis shared): see
    the module."""
    return copy.deepcopy(sim, {id(sim.basis): sim.basis, id(sim.reduced): sim.reduced})


def dumps(snapshot: Simulator) -> bytes:
    """The snapshot pickled without its modal basis (``loads`` takes it back)."""
    out = io.BytesIO()
    _Pickler(out, snapshot.basis).dump(snapshot)
    return out.getvalue()


def loads(data: bytes, basis: ModalBasis) -> Simulator:
    """The snapshot of ``dumps`` on ``basis`` (the one it was taken on)."""
    return _Unpickler(io.BytesIO(data), basis).load()


class _Pickler(pickle.Pickler):
    def __init__(self, file, basis: ModalBasis) -> None:
        super().__init__(file, protocol=pickle.HIGHEST_PROTOCOL)
        self._basis = basis

    def persistent_id(self, obj):
        return 'basis' if obj is self._basis else None


class _Unpickler(pickle.Unpickler):
    def __init__(self, file, basis: ModalBasis) -> None:
        super().__init__(file)
        self._basis = basis

    def persistent_load(self, pid):
        return self._basis


@dataclass(frozen=True)
class Plan:
    """The control periods of a forecast: ``periods`` of ``period_steps`` steps of dt, the
    grid every ``grid_every`` periods (``times`` s after the fork)."""

    period_steps: int
    period: float  # s
    periods: int
    grid_every: int

    @classmethod
    def of(cls, horizon: float, dt: float, period_steps: int) -> Plan:
        """The plan of ``horizon`` s in periods of ``period_steps`` steps of ``dt`` s."""
        period = period_steps * dt
        periods = max(1, math.ceil(horizon / period - 1e-9))
        return cls(period_steps, period, periods, max(1, round(GRID / period)))

    @property
    def times(self) -> np.ndarray:
        """The grid, s after the fork."""
        return np.arange(0, self.periods + 1, self.grid_every) * self.period

    def events(self, s: Scenario) -> dict[int, tuple[float | None, float | None]]:
        """Period index -> (top speed, WOB) setpoints (None: unchanged) of scenario ``s``."""
        out: dict[int, tuple[float | None, float | None]] = {}
        for k, t in enumerate(s.times):
            speed = s.top_speed[k] if s.top_speed else None
            wob = s.wob[k] if s.wob else None
            out[min(round(t / self.period), self.periods - 1)] = (speed, wob)
        return out


def fork(snapshot: Simulator, seed: int, first: int, count: int, delta: float) -> Batch:
    """Realizations first .. first + count - 1 of ``seed`` at ``delta`` from the snapshot."""
    sims = []
    for i in range(first, first + count):
        sim = take_snapshot(snapshot)
        sim.redraw_germ(seed, i, delta)
        sims.append(sim)
    return Batch(sims)


def run_rows(
    snapshot: Simulator,
    request: Request,
    scenario: Scenario,
    shares: tuple[int, int, int],
    cancelled,
) -> Rows:
    """Realizations ``first``, ``count`` of ``shares`` = (first, count, period_steps) of the
    scenario over the request's horizon; raises Cancelled once ``cancelled.is_set()``."""
    first, count, period_steps = shares
    start = time.perf_counter()
    batch = fork(snapshot, request.seed, first, count, request.delta)
    plan = Plan.of(request.horizon, snapshot.dt, period_steps)
    events = plan.events(scenario)
    record = np.empty((plan.periods + 1, count, COLUMNS))
    rows, sims = batch.rows, batch.sims
    args = (rows, batch.counters, snapshot.reduced.bit_modes)
    row = np.empty(N_RECORD)
    record_rows(record[0], *args, row)
    for p in range(plan.periods):
        if cancelled.is_set():
            raise Cancelled
        speed, wob = events.get(p, (None, None))
        for r in np.flatnonzero(~batch.failed):
            if speed is not None:
                sims[r].set_setpoint(speed)
            if wob is not None:
                sims[r].set_wob_setpoint(wob)
        st = rows.slots[~batch.failed]
        if np.any(st[:, slot.STATIC_WOB] != st[:, slot.WOB_SETPOINT]):
            batch.step_each(period_steps)
        else:
            batch.advance(period_steps)
        record_rows(record[p + 1], *args, row)
    return Rows.of_record(record, plan.grid_every, batch.failed, time.perf_counter() - start)


@njit(cache=True)
def record_rows(out, rows, counters, bit_modes, row):
    """out[r] = bit speed (rad/s), ROP (m/s), WOB (N), surface torque (N m), top-drive speed
    (rad/s) and stalled (1.0 or 0.0) of each row, as the node's sample of that state has them
    (``record_state`` into the scratch ``row``)."""
    for r in range(rows.v.shape[0]):
        state = StepState(
            rows.q[r],
            rows.v[r],
            rows.a[r],
            rows.fields[r],
            rows.slots[r],
            rows.touching[r],
            rows.drive[r],
        )
        record_state(row, state, counters[r], bit_modes)
        out[r, BIT_SPEED] = row[RECORD_BIT_SPEED]
        out[r, ROP] = row[RECORD_ROP]
        out[r, WOB] = row[slot.WOB]
        out[r, SURFACE_TORQUE] = row[RECORD_TOP_TORQUE]
        out[r, TOP_SPEED] = row[slot.TOP_SPEED]
        out[r, STALLED_COLUMN] = 1.0 if row[slot.BIT_CONTACT] == STALLED else 0.0
