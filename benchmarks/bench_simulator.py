"""Real-time factor of the full paper model on one core, and the per-step cost split.

Run: ``python benchmarks/bench_simulator.py [--duration S] [--dt DT]``. Prints the real-time
factor (simulated seconds per wall second) and what one step costs in its parts, so that the
next optimization is obvious. Nothing is asserted.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from threadpoolctl import threadpool_limits

import drillstring_ros as ds
from drillstring_ros.config import replace
from drillstring_ros.dynamics.batch import Batch
from drillstring_ros.dynamics.bitrock import solve_on_bottom
from drillstring_ros.dynamics.element_forces import nodal_forces
from drillstring_ros.dynamics.integrator import block_matvec
from drillstring_ros.dynamics.projection import modal_forces_rows


def per_call(fn, repeat: int) -> float:
    """Mean wall time of one call, s (best of three batches)."""
    best = np.inf
    for _ in range(3):
        t = time.perf_counter()
        for _ in range(repeat):
            fn()
        best = min(best, (time.perf_counter() - t) / repeat)
    return best


KERNEL_FLOPS_PER_POINT = 190  # counted in element_forces.nodal_forces (sin and cos as 20 each)


def floor_per_step(sim, iterations: float) -> tuple[float, float]:
    """Floating-point work of one step (flop) and its time (s) at this core's dense
    matrix-matrix rate (the floor: every product as fast as a well-blocked gemm)."""
    f = sim.forces
    fam = f.fam
    phi = fam.phi_axial.size + fam.phi_torsional.size
    phi += fam.phi_lateral.size + fam.phi_lateral[:, : fam.lateral_z.size].size
    ops = sim._operators(sim.dt)
    pb = ops.P_blocks
    blocks = sum(b.size for b in pb[:4]) + (pb[2].size if pb[3].size == 0 else 0)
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
        sims = [first] + [ds.Simulator(cfg, basis=first.basis) for _ in range(size - 1)]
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
        sim.step(0.05)  # compile / load the cached kernels
        t = time.perf_counter()
        cpu = time.thread_time()
        k = 0
        while sim.time < args.duration - 1e-9:
            k += 1
            sim.step(0.05 + k * 0.01)
        wall = time.perf_counter() - t
        step_cpu = (time.thread_time() - cpu) / sim.stats.steps
        simulated = sim.time - 0.05
        stats = sim.stats
        step_cost = wall / stats.steps

        f = sim.forces
        q, v, a = sim._q.copy(), sim._v.copy(), sim._a.copy()
        touch = np.zeros(len(f.gap), dtype=np.bool_)
        rows = (q.reshape(1, -1), v.reshape(1, -1), a.reshape(1, -1), *f.args(), touch[None])
        t_modal = per_call(lambda: modal_forces_rows(*rows), 2000)
        fam = f.fam

        def fields(cols, modes):
            return modes[:, : cols.size] @ np.stack([q[cols], v[cols], a[cols]], axis=1)

        ua = fam.phi_axial @ q[fam.axial]
        ut = fields(fam.torsional, fam.phi_torsional)
        uy = fields(fam.lateral_y, fam.phi_lateral)
        uz = fam.rotation_sign[:, None] * fields(fam.lateral_z, fam.phi_lateral)
        work = f.work
        t_kernel = per_call(
            lambda: nodal_forces(
                ua, ut, uy, uz, f.packed, f.sections, f.args()[3], f.flags, work, touch
            ),
            2000,
        )
        ops = sim._operators(sim.dt)
        rhs = np.random.default_rng(0).normal(size=q.size)
        t_solve = per_call(lambda: block_matvec(ops.P_blocks, sim._idx, rhs) + ops.c * 1.0, 5000)
        law = sim.law
        t_bit = per_call(
            lambda: solve_on_bottom(
                2.6e-3, 5.0, ops.Wb, 1e5, law.params, law.germ, 5.0, 1e5, 1e-9, 60
            ),
            5000,
        )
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
        f'per step {step_cost * us:.1f} us, {stats.mean_iterations:.2f} fixed-point iterations '
        f'per step (max {stats.max_iterations}), {stats.halvings} halvings'
    )
    print('per iteration:')
    print(f'  nonlinear forces (kernel)          {t_kernel * us:7.1f} us')
    print(f'  modal <-> nodal projections        {(t_modal - t_kernel) * us:7.1f} us')
    print(f'  constrained solve (P r + c theta)  {t_solve * us:7.1f} us')
    print(f'  bit-rock Newton solve              {t_bit * us:7.1f} us')
    rest = step_cost - stats.mean_iterations * (t_modal + t_solve + t_bit)
    print(
        f'per step, outside the iterations (history, updates, call overhead) {rest * us:7.1f} us'
    )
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
