"""Stick-slip map: the torsional response over a grid of initial WOB and top-drive speed."""

from __future__ import annotations

import csv
import math
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from drillstring_ros.analysis.stick_phase import sticking
from drillstring_ros.config import Config, replace


@dataclass(frozen=True)
class MapPoint:
    """Stationary response at one operating point (SI units)."""

    wob: float  # N, initial WOB (= mean WOB: the hook load is set from it)
    top_speed: float  # rad/s
    bit_speed_min: float
    bit_speed_max: float
    amplitude: float  # (max - min) / top speed of the bit speed
    stall_fraction: float  # fraction of time with bit speed below 0.1 top speed
    off_bottom_fraction: float
    mean_rop: float  # m/s


SAMPLE_RATE = 50.0  # Hz, samples of the response


def map_point(
    config: Config, wob: float, top_speed: float, duration: float, transient: float
) -> MapPoint:
    """Run one operating point for ``duration`` s; its response after ``transient`` s."""
    from drillstring_ros.dynamics.evolve import evolve
    from drillstring_ros.dynamics.simulator import Simulator

    cfg = replace(
        config,
        operation={
            'initial_wob': wob,
            'top_speed': top_speed,
            'max_top_speed': max(config.operation.max_top_speed, top_speed),
        },
    )
    kept = [
        s
        for s, _ in evolve(Simulator(cfg), SAMPLE_RATE, until=duration, profiles=False)
        if s.time > transient
    ]
    bit_speed = np.array([s.bit_speed for s in kept])
    return MapPoint(
        wob=wob,
        top_speed=top_speed,
        bit_speed_min=float(bit_speed.min()),
        bit_speed_max=float(bit_speed.max()),
        amplitude=float(np.ptp(bit_speed) / top_speed),
        stall_fraction=float(np.mean(sticking(bit_speed, top_speed))),
        off_bottom_fraction=float(1.0 - np.mean([s.on_bottom for s in kept])),
        mean_rop=float(np.mean([s.rop for s in kept])),
    )


def stick_slip_map(
    config: Config, wobs, speeds, duration: float = 40.0, transient: float = 20.0, workers: int = 1
) -> list[MapPoint]:
    """The map over ``wobs`` (N) x ``speeds`` (rad/s), row-major in WOB: each point run for
    ``duration`` s, its response taken after ``transient`` s (ValueError naming the argument
    unless 0 <= transient < duration)."""
    if not (math.isfinite(duration) and 0.0 <= transient < duration):
        raise ValueError(
            f'need 0 <= transient < duration (s), got transient = {transient}, '
            f'duration = {duration}'
        )
    grid = [(w, s) for w in wobs for s in speeds]
    if workers <= 1:
        return [map_point(config, w, s, duration, transient) for w, s in grid]
    with ProcessPoolExecutor(workers) as pool:
        futures = [pool.submit(map_point, config, w, s, duration, transient) for w, s in grid]
        return [f.result() for f in futures]


def write_map(points: list[MapPoint], out: Path) -> list[Path]:
    """CSV, Markdown table and PNG figure of the map into directory ``out``."""
    import matplotlib

    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    csv_path = out / 'stick_slip_map.csv'
    with csv_path.open('w', newline='') as fh:
        writer = csv.DictWriter(fh, fieldnames=list(asdict(points[0])))
        writer.writeheader()
        for p in points:
            writer.writerow(asdict(p))
    wobs = sorted({p.wob for p in points})
    speeds = sorted({p.top_speed for p in points})
    cell = {(p.wob, p.top_speed): p for p in points}
    lines = [
        '| WOB (kN) | ' + ' | '.join(f'{s:g} rad/s' for s in speeds) + ' |',
        '|---' * (len(speeds) + 1) + '|',
    ]
    for w in wobs:
        row = [f'{w / 1e3:g}']
        for s in speeds:
            p = cell[(w, s)]
            row.append(
                f'{p.amplitude:.2f} / {p.stall_fraction:.2f} / {p.off_bottom_fraction:.2f}'
                f' / {p.mean_rop * 1e3:.2f}'
            )
        lines.append('| ' + ' | '.join(row) + ' |')
    md_path = out / 'stick_slip_map.md'
    md_path.write_text(
        'Cells: bit-speed range / top speed, fraction of time below 0.1 top speed, fraction '
        'off bottom, mean ROP (mm/s).\n\n' + '\n'.join(lines) + '\n'
    )
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    for ax, key, title in (
        (axes[0], 'amplitude', 'bit-speed range / top speed'),
        (axes[1], 'stall_fraction', 'fraction of time below 0.1 top speed'),
    ):
        z = np.array([[getattr(cell[(w, s)], key) for s in speeds] for w in wobs])
        im = ax.imshow(z, origin='lower', aspect='auto', cmap='magma')
        ax.set_xticks(range(len(speeds)), [f'{v:g}' for v in speeds])
        ax.set_yticks(range(len(wobs)), [f'{w / 1e3:g}' for w in wobs])
        for i in range(len(wobs)):
            for j in range(len(speeds)):
                ax.text(
                    j, i, f'{z[i, j]:.2f}', ha='center', va='center', color='tab:cyan', fontsize=8
                )
        ax.set_xlabel('top-drive speed (rad/s)')
        ax.set_ylabel('initial WOB (kN)')
        ax.set_title(title)
        fig.colorbar(im, ax=ax)
    fig.tight_layout()
    png_path = out / 'stick_slip_map.png'
    fig.savefig(png_path, dpi=110)
    plt.close(fig)
    return [csv_path, md_path, png_path]
