"""PNG figures of a Monte Carlo run, laid out like figures 2-5 of the paper.

Spectra (modulus of the Fourier transform of the stationary part, 0-2 Hz, log scale) and time
histories, each with the mean model, the mean of the stochastic model and the 95 % envelope;
plus the distribution of the mean ROP and the convergence curves. Matplotlib's object API
(no pyplot, no global state): figures render with the Agg canvas.
"""

from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_all_start_methods, get_context
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from drillstring_ros.studies.ensemble import Band, EnsembleStats

# Signal -> (label, display unit, factor from SI to the display unit).
DISPLAY = {
    'bit_speed': ('bit speed', 'rad/s', 1.0),
    'rop': ('ROP', 'mm/s', 1e3),
    'wob': ('WOB', 'kN', 1e-3),
    'torque': ('torque on bit', 'kN m', 1e-3),
    'radial': ('radial displacement', 'mm', 1e3),
}
ENVELOPE = {'color': '0.75', 'label': '95 % envelope (2.5 % - 97.5 % quantiles)'}
MEAN_MODEL = {'color': 'k', 'lw': 1.4, 'label': 'mean model'}
STOCH_MEAN = {'color': 'tab:red', 'lw': 1.2, 'ls': '--', 'label': 'mean of the stochastic model'}


def _figure(
    width: float, height: float, rows: int = 1, left: float = 0.85, right: float = 0.15
) -> Figure:
    """A ``width`` x ``height`` in figure with ``rows`` axes in fixed margins (``left`` and
    ``right`` in in): a fixed layout draws the figure once, where a layout engine draws it
    twice and measures every tick label."""
    fig = Figure(figsize=(width, height))
    fig.subplots_adjust(
        left=left / width,
        right=1.0 - right / width,
        bottom=0.55 / height,
        top=1.0 - 0.35 / height,
        hspace=0.08,
    )
    fig.subplots(rows, 1, sharex=True)
    return fig


def _band(ax, band: Band, factor: float) -> None:
    ax.fill_between(band.axis, band.lower * factor, band.upper * factor, **ENVELOPE)
    if band.mean_model is not None:
        ax.plot(band.axis, band.mean_model * factor, **MEAN_MODEL)
    ax.plot(band.axis, band.mean * factor, **STOCH_MEAN)


def _title(stats: EnsembleStats, what: str) -> str:
    failed = f', {len(stats.failed)} failed' if stats.failed else ''
    return f'{what}, delta = {stats.delta:g}, N = {len(stats.realizations)}{failed}'


def spectrum_figure(stats: EnsembleStats, signal: str) -> Figure:
    """Spectrum of ``signal`` (log scale, 0 to f_max Hz) with mean model, mean and envelope."""
    label, unit, factor = DISPLAY[signal]
    fig = _figure(7.0, 4.5)
    ax = fig.axes[0]
    band = stats.spectrum[signal]
    _band(ax, band, factor)
    if np.any(band.upper > 0.0):  # a signal that never moved (e.g. lateral off) stays linear
        ax.set_yscale('log')
    ax.set_xlim(0.0, stats.spec.f_max)
    ax.set_xlabel('frequency (Hz)')
    ax.set_ylabel(f'|FFT| of the {label} ({unit})')
    where = f' at x = {stats.spec.x_radial:g} m' if signal == 'radial' else ''
    ax.set_title(_title(stats, f'{label} spectrum{where}'), y=1.0)
    ax.legend(loc='best', fontsize='small')
    ax.grid(True, which='both', alpha=0.3)
    return fig


def representative(values: np.ndarray, count: int) -> list[int]:
    """Indices of ``count`` entries at evenly spaced ranks of ``values`` (min and max included)."""
    order = np.argsort(values, kind='stable')
    ranks = np.unique(np.round(np.linspace(0, len(values) - 1, min(count, len(values)))))
    return sorted(int(order[int(r)]) for r in ranks)


def time_figure(stats: EnsembleStats, signal: str, shown: int = 5) -> Figure:
    """Time history of ``signal`` over the kept window: envelope, means and a few realizations.

    ``shown`` realizations spread over the distribution of the mean ROP (lowest, highest and
    evenly spaced ranks between) are drawn, plus up to ``shown`` that lost contact with the
    rock, those in a distinct colour, labelled with their index.
    """
    label, unit, factor = DISPLAY[signal]
    band = stats.time[signal]
    fig = _figure(7.0, 4.5, right=0.4)  # room for the labels of minima at the window's end
    ax = fig.axes[0]
    _band(ax, band, factor)
    lost = np.flatnonzero(stats.lost_contact)[:shown]
    kept = [i for i in representative(stats.mean_rop, shown) if i not in set(lost)]
    for n, i in enumerate(kept):
        ax.plot(
            band.axis,
            stats.windows[signal][i] * factor,
            lw=0.7,
            alpha=0.8,
            color='tab:blue',
            label='realizations' if n == 0 else None,
        )
    for n, i in enumerate(lost):
        r = stats.realizations[i]
        ax.plot(
            band.axis,
            stats.windows[signal][i] * factor,
            lw=0.9,
            color='tab:orange',
            label='lost contact with the rock' if n == 0 else None,
        )
        k = int(np.argmin(stats.windows[signal][i]))
        ax.annotate(
            f'#{r}',
            (band.axis[k], stats.windows[signal][i][k] * factor),
            fontsize='x-small',
            color='tab:orange',
        )
    ax.set_xlim(band.axis[0], band.axis[-1])
    ax.set_xlabel('time (s)')
    ax.set_ylabel(f'{label} ({unit})')
    n_lost = int(stats.lost_contact.sum())
    ax.set_title(_title(stats, f'{label}, {n_lost} realizations lose contact'), y=1.0)
    ax.legend(loc='best', fontsize='small')
    ax.grid(True, alpha=0.3)
    return fig


def mean_rop_figure(stats: EnsembleStats) -> Figure:
    """Histogram (probability density) of the mean ROP of the stationary part, mm/s."""
    fig = _figure(6.0, 4.0)
    ax = fig.axes[0]
    rop = stats.mean_rop * 1e3
    ax.hist(
        rop,
        bins=max(5, min(50, len(rop) // 10)),
        density=True,
        color='tab:blue',
        alpha=0.7,
        label='realizations',
    )
    if np.isfinite(stats.mean_rop_mean_model):
        ax.axvline(stats.mean_rop_mean_model * 1e3, **MEAN_MODEL)
    ax.axvline(rop.mean(), **STOCH_MEAN)
    for n, q in enumerate(np.quantile(rop, [0.025, 0.975])):
        ax.axvline(
            q, color='0.5', lw=0.8, ls=':', label='2.5 % and 97.5 % quantiles' if n else None
        )
    ax.set_xlabel('mean ROP (mm/s)')
    ax.set_ylabel('probability density (s/mm)')
    ax.set_title(_title(stats, 'mean ROP'), y=1.0)
    ax.legend(loc='best', fontsize='small')
    return fig


def convergence_figure(stats: EnsembleStats) -> Figure:
    """Statistics on the first N realizations versus N."""
    c = stats.convergence
    fig = _figure(6.0, 6.0, rows=2, left=0.95)
    a1, a2 = fig.axes
    a1.plot(c['n'], c['conv_bit_speed_spectrum'], 'o-', ms=3)
    a1.set_ylabel('conv(N), bit-speed spectrum\n(rad/s Hz^1/2)')
    a1.set_title(_title(stats, 'convergence'), y=1.0)
    a2.plot(c['n'], c['mean_rop_mean'] * 1e3, 'o-', ms=3, label='mean')
    a2.plot(c['n'], c['mean_rop_q025'] * 1e3, ':', label='2.5 % quantile')
    a2.plot(c['n'], c['mean_rop_q975'] * 1e3, ':', label='97.5 % quantile')
    a2.set_ylabel('mean ROP (mm/s)')
    a2.set_xlabel('number of realizations N')
    a2.set_xscale('log')
    a2.legend(fontsize='small')
    for a in (a1, a2):
        a.grid(True, which='both', alpha=0.3)
    return fig


def save(fig: Figure, path: Path) -> Path:
    """Write ``fig`` as PNG at ``path``."""
    fig.savefig(path, dpi=120)
    return path


# File stem -> (figure function, its arguments after the statistics), in the order written.
FIGURES = {
    **{f'spectrum_{s}': (spectrum_figure, (s,)) for s in ('rop', 'radial', 'bit_speed', 'wob')},
    'time_rop': (time_figure, ('rop',)),
    'time_bit_speed': (time_figure, ('bit_speed',)),
    'mean_rop': (mean_rop_figure, ()),
    'convergence': (convergence_figure, ()),
}


def _draw(stats: EnsembleStats, out: Path, names: list[str]) -> list[Path]:
    """The figures ``names`` (keys of FIGURES) into directory ``out``; their paths."""
    paths = []
    for name in names:
        make, args = FIGURES[name]
        paths.append(save(make(stats, *args), out / f'{name}.png'))
    return paths


def write_all(stats: EnsembleStats, out: Path, processes: int = 1) -> list[Path]:
    """Every figure of a run into directory ``out``; returns the paths written, in the order
    of FIGURES. ``processes`` > 1 shares the figures with processes-1 forked copies of this
    one (where the platform forks; serial otherwise): rendering is CPU-bound and serial."""
    out.mkdir(parents=True, exist_ok=True)
    names = list(FIGURES)
    processes = min(processes, len(names))
    if processes < 2 or 'fork' not in get_all_start_methods():
        return _draw(stats, out, names)
    shares = [names[i::processes] for i in range(processes)]  # the 4 spectra spread first
    with ProcessPoolExecutor(processes - 1, mp_context=get_context('fork')) as pool:
        futures = [pool.submit(_draw, stats, out, share) for share in shares[1:]]
        drawn = _draw(stats, out, shares[0])
        for fut in futures:
            drawn += fut.result()
    return sorted(drawn, key=lambda p: names.index(p.stem))
