"""Real-time factor of the full paper model on one core, and the per-step cost split.

Run: ``python benchmarks/bench_simulator.py [--duration S] [--dt DT]``. Prints the real-time
factor (simulated seconds per wall second) and what one step costs in its parts, so that the
next optimization is obvious. Nothing is asserted.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from numba import njit
from threadpoolctl import threadpool_limits

import drillstring_ros as ds
from drillstring_ros.config import replace
from drillstring_ros.dynamics.batch.rows import Batch
from drillstring_ros.dynamics.bit.law import solve_on_bottom
from drillstring_ros.dynamics.forces.element import nodal_forces
from drillstring_ros.dynamics.forces.projection import (
    block_rows_into,
    nodal_fields,
    nodal_forces_rows_into,
    nodal_rows_into,
    scratch,
)
from drillstring_ros.dynamics.step.stages import REPROJECT_STEPS

REPEAT = 5000  # calls per timed compiled loop


@njit
def _kernel_loop(n, d, vel, acc, tables, touching):
    for _ in range(n):
        nodal_forces(d, vel, acc, tables, touching)


@njit
def _forces_loop(n, fields, tables, touching, out, work):
    for _ in range(n):
        nodal_forces_rows_into(fields[0:1], fields[1:2], fields[2:3], tables, touching, out, work)


@njit
def _nodal_loop(n, q, fam, out, work):
    for _ in range(n):
        nodal_rows_into(q, fam, out, work)


@njit
def _fields_loop(n, q, v, a, fam):
    for _ in range(n):
        nodal_fields(q, v, a, fam)


@njit
def _solve_loop(n, blocks, modes, x, out, work):
    for _ in range(n):
        block_rows_into(blocks, modes, x, out, work)


@njit
def _bit_loop(n, wmat, law_p, law_g):
    for _ in range(n):
        solve_on_bottom(2.6e-3, 5.0, wmat, 1e5, law_p, law_g, 5.0, 1e5, 1e-9, 60)


def per_call(loop, *args) -> float:
    """Time of one call in the compiled ``loop`` (its first argument the count), s: the best
    of three runs of REPEAT calls, after one call to compile it."""
    loop(1, *args)
    best = np.inf
    for _ in range(3):
        t = time.thread_time()
        loop(REPEAT, *args)
        best = min(best, (time.thread_time() - t) / REPEAT)
    return best


KERNEL_FLOPS_PER_POINT = 190  # counted in element_forces.nodal_forces (sin and cos as 20 each)


def floor_per_step(sim, iterations: float) -> tuple[float, float]:
    """Floating-point work of one step (flop) and its time (s) at this core's dense
    matrix-matrix rate (the floor: every product as fast as a well-blocked gemm)."""
    f = sim.forces
    modes = f.modes
    phi = modes.phi_axial.size + modes.phi_torsional.size
    phi += modes.phi_lateral.size + modes.phi_lateral[:, : modes.lateral_z.size].size
    pb = sim.step_model(sim.dt).operators.solution
    blocks = sum(b.size for b in pb[:4]) + (pb.lateral_y.size if pb.lateral_z.size == 0 else 0)
    products = 2 * (phi + phi + blocks)  # nodal displacement of the iterate, forces back, solve
    kernel = KERNEL_FLOPS_PER_POINT * f.weights.size
    history = 2 * 2 * blocks
    work = iterations * (products + kernel) + history
    a = np.random.default_rng(0).normal(size=(256, 256))
    b = np.random.default_rng(1).normal(size=(256, 256))
    cpu = time.thread_time()
    for _ in range(50):
        a @ b
    rate = 50 * 2 * 256**3 / (time.thread_time() - cpu)
    return work, work / rate


def batched(cfg, duration: float, sizes: tuple[int, ...]) -> None:
    """CPU time per realization and step of Batch rows (delta 0.1), against the single run."""
    cfg = replace(cfg, uncertainty={'delta': 0.1})
    first = ds.Simulator(cfg)
    print(f'batched realizations (delta 0.1, {duration:g} s, CPU time of this thread):')
    for size in sizes:
        sims = [first] + [ds.Simulator(cfg, reduced=first.reduced) for _ in range(size - 1)]
        batch = Batch(sims)
        batch.reset([(1, i, 0.1) for i in range(size)])
        batch.advance(1)  # compile / load the cached kernel
        steps = int(round(duration / first.dt))
        cpu = time.thread_time()
        for _ in range(steps // 4):  # 4 steps per 10 ms sample, as Monte Carlo records
            batch.advance(4)
        cpu = time.thread_time() - cpu
        per = cpu / (size * (steps // 4) * 4)
        print(
            f'  batch {size:3d}: {per * 1e6:6.1f} us per realization-step, real-time factor '
            f'{first.dt / per:6.1f} per core'
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument('--duration', type=float, default=20.0, help='simulated seconds')
    parser.add_argument('--dt', type=float, default=None, help='time step, s')
    parser.add_argument(
        '--batch', type=int, nargs='*', default=[1, 4, 8, 16], help='batch sizes to time'
    )
    args = parser.parse_args()
    cfg = ds.load_config()
    if args.dt:
        cfg = replace(cfg, integrator={'dt': args.dt})
    with threadpool_limits(1):
        t = time.perf_counter()
        sim = ds.Simulator(cfg)
        build = time.perf_counter() - t
        period_steps = round(0.01 / sim.dt)
        sim.periods(2, period_steps)  # compile / load the cached kernels
        start, steps0 = sim.time, sim.stats.steps
        t = time.perf_counter()
        cpu = time.thread_time()
        while sim.time < args.duration - 1e-9:  # as the offline run: periods in compiled calls
            sim.periods(min(100, round((args.duration - sim.time) / 0.01)), period_steps)
        wall = time.perf_counter() - t
        steps = sim.stats.steps - steps0
        step_cpu = (time.thread_time() - cpu) / steps
        simulated = sim.time - start
        stats = sim.stats
        step_cost = wall / steps

        f = sim.forces
        modes = f.modes
        q, v, a = sim.state.q.copy(), sim.state.v.copy(), sim.state.a.copy()
        fields = nodal_fields(q, v, a, modes)
        touch = np.zeros((1, len(f.gap)), dtype=np.bool_)
        t_kernel = per_call(_kernel_loop, fields[0], fields[1], fields[2], f.tables, touch[0])
        work = scratch(1, modes.lateral_y.size, modes.phi_axial.shape[0])
        out = np.empty((1, q.size))
        t_forces = per_call(_forces_loop, fields, f.tables, touch, out, work)
        t_nodal = per_call(
            _nodal_loop, q.reshape(1, -1), modes, np.empty((1, fields.shape[1])), work
        )
        t_fields = per_call(_fields_loop, q, v, a, modes)
        ops = sim.step_model(sim.dt).operators
        rhs = np.random.default_rng(0).normal(size=(1, q.size))
        t_solve = per_call(_solve_loop, ops.solution, modes, rhs, out, work)
        t_bit = per_call(_bit_loop, ops.bit_compliance, sim.law.params, sim.law.germ)
    us = 1e6
    print(
        f'model: {sim.basis.n_modes} modes, {len(sim.node_positions) - 1} elements, '
        f'dt = {sim.dt * 1e3:.3g} ms, build {build:.2f} s'
    )
    print(
        f'simulated {simulated:.1f} s in {wall:.2f} s of wall time: real-time factor '
        f'{simulated / wall:.1f} (target >= 5, aim 20)'
    )
    print(
        f'per step {step_cost * us:.1f} us ({step_cpu * us:.1f} us of CPU), '
        f'{stats.mean_iterations:.2f} fixed-point iterations per step '
        f'(max {stats.max_iterations}), {stats.halvings} halvings'
    )
    it = stats.mean_iterations
    print('per iteration (each part timed alone in a compiled loop):')
    print(f'  element kernel (C loop, contact)             {t_kernel * us:7.1f} us')
    print(f'  forces back on the modes                     {(t_forces - t_kernel) * us:7.1f} us')
    print(f'  constrained solve (P blocks)                 {t_solve * us:7.1f} us')
    print(f'  bit-rock Newton solve                        {t_bit * us:7.1f} us')
    print('per step:')
    print(f'  nodal displacement of the iterate, x {it:.2f}   {t_nodal * us:7.1f} us')
    print(f'  fresh nodal fields, every {REPROJECT_STEPS} steps          {t_fields * us:7.1f} us')
    parts = it * (t_forces + t_solve + t_bit + t_nodal) + t_fields / REPROJECT_STEPS
    rest = step_cpu - parts
    print(f'  the rest (history, updates, bookkeeping)     {rest * us:7.1f} us')
    work, floor = floor_per_step(sim, stats.mean_iterations)
    print(
        f'floating-point work {work / 1e3:.0f} kflop per step: floor {floor * us:.1f} us of CPU '
        f"at this core's gemm rate; the step costs {step_cpu * us:.1f} us of CPU, "
        f'{step_cpu / floor:.1f} x the floor'
    )
    if args.batch:
        with threadpool_limits(1):
            batched(cfg, min(args.duration, 5.0), tuple(args.batch))


if __name__ == '__main__':
    main()
