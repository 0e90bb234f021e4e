"""Resident set size of a process tree from /proc, and the growth of an RSS curve."""

from __future__ import annotations

from pathlib import Path

import numpy as np

WARM_UP = 120.0  # s of wall time excluded from the growth figure


def status_kb(pid: int | str, key: str) -> int:
    """A ``kB`` field of /proc/PID/status (0 when the process is gone)."""
    try:
        text = Path(f'/proc/{pid}/status').read_text()
    except OSError:
        return 0
    for line in text.splitlines():
        if line.startswith(key + ':'):
            return int(line.split()[1])
    return 0


def descendants(root: int) -> list[int]:
    """``root`` and every process below it (from the parent ids in /proc/PID/stat)."""
    children: dict[int, list[int]] = {}
    for entry in Path('/proc').iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / 'stat').read_text()
        except OSError:
            continue
        ppid = int(stat.rsplit(')', 1)[1].split()[1])
        children.setdefault(ppid, []).append(int(entry.name))
    tree, todo = [], [root]
    while todo:
        pid = todo.pop()
        tree.append(pid)
        todo.extend(children.get(pid, []))
    return tree


def tree_rss_mb(root: int) -> tuple[float, int]:
    """Summed VmRSS of ``root`` and its descendants (MB) and how many processes that is."""
    pids = descendants(root)
    return sum(status_kb(pid, 'VmRSS') for pid in pids) / 1024.0, len(pids)


def growth(curve: list[tuple[float, float]]) -> tuple[float, float] | None:
    """RSS growth after WARM_UP: (last - first point, MB) and the least-squares slope (MB/min)."""
    after = [(t, m) for t, m in curve if t >= WARM_UP]
    if len(after) < 2:
        return None
    t, m = np.array(after).T
    return float(m[-1] - m[0]), float(np.polyfit(t / 60.0, m, 1)[0])


def growth_line(curve: list[tuple[float, float]]) -> str:
    """The growth after WARM_UP as one printed line."""
    result = growth(curve)
    if result is None:
        return f'RSS growth after {WARM_UP:.0f} s: too short a run'
    at = next(m for t, m in curve if t >= WARM_UP)
    return (
        f'RSS {at:.1f} MB at {WARM_UP:.0f} s, {curve[-1][1]:.1f} MB at {curve[-1][0]:.0f} s: '
        f'growth {result[0]:+.1f} MB, least-squares slope {result[1]:+.3f} MB/min'
    )
