"""The figure of the tuning example (matplotlib, off screen)."""

from __future__ import annotations

from collections.abc import Sequence

from matplotlib.figure import Figure


def plot_tuning(result: Sequence, path: str) -> None:
    """Episode return of the mean policy and of the best candidate per iteration, and the mean
    policy's severity, as a PNG at ``path``; ``result`` the tuning's iterations (each with
    ``reward``, ``best`` and ``severity``: ``envs.tuning.Iteration``)."""
    k = range(len(result))
    fig = Figure(figsize=(7, 5))
    top, bottom = fig.subplots(2, 1, sharex=True)
    top.plot(k, [it.reward for it in result], 'o-', label='mean policy')
    top.plot(k, [it.best for it in result], 's--', ms=4, label='best candidate')
    top.set_ylabel('episode return')
    top.legend()
    top.grid(alpha=0.3)
    bottom.plot(k, [it.severity for it in result], 'o-', color='C3')
    bottom.set_ylabel('severity (2nd half)')
    bottom.set_xlabel('iteration (0: untuned SoftTorque)')
    bottom.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
