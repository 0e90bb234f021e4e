"""Time-step convergence: the published statistics of the regimes users meet, at each candidate
dt against a fine-step reference, and the largest dt that keeps every one within tolerance.

Every run publishes at 100 Hz through :func:`evolve` (the stream every consumer sees) and is
summarized by :class:`RunSummary` after the regime's transient; the spectrum peak of the bit
speed comes from :func:`spectrum_peak`. SI units throughout (s, rad/s, m/s, N).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field

import numpy as np

from drillstring_ros.config import Config, load_config, replace

PUBLISH_RATE = 100.0  # Hz: the control period 10 ms, a multiple of every candidate dt
CANDIDATES = (0.0005, 0.001, 0.002, 0.0025, 0.005, 0.01)  # s, divisors of the control period
REFERENCE_DT = 0.00025  # s
EXTREME_FLOOR = 1.0  # rad/s: bit-speed extremes are compared relative to max(|ref|, this)
PERTURBATION = 1e-9  # relative change of the initial state that shows a regime's predictability
PAD = 16  # zero padding of the spectrum: at least this many FFT points per sample


@dataclass(frozen=True)
class Metric:
    """One compared statistic: ``kind`` 'relative' (error / |ref|), 'extreme' (error /
    max(|ref|, EXTREME_FLOOR)) or 'points' (absolute difference of a fraction, in %)."""

    key: str
    label: str
    kind: str
    tolerance: float  # relative, or percentage points for 'points'


METRICS = (
    Metric('mean_rop', 'ROP', 'relative', 1e-3),
    Metric('mean_wob', 'WOB', 'relative', 1e-3),
    Metric('bit_speed_min', 'w min', 'extreme', 1e-2),
    Metric('bit_speed_max', 'w max', 'extreme', 1e-2),
    Metric('stick_slip_severity', 'severity', 'relative', 1e-2),
    Metric('spectrum_peak', 'peak', 'relative', 5e-3),
    Metric('contact_fraction', 'contact', 'points', 0.5),
    Metric('off_bottom_fraction', 'off bottom', 'points', 0.5),
)


@dataclass(frozen=True)
class Regime:
    """A scenario: configuration changes over the defaults, run length and windows (s).

    Statistics are taken after ``transient``, the spectrum after ``spectrum_from``;
    ``setpoints`` holds (time from which, top-drive speed setpoint in rad/s) pairs.
    """

    name: str
    changes: dict = field(default_factory=dict)
    duration: float = 45.0
    transient: float = 15.0
    spectrum_from: float = 15.0
    setpoints: tuple[tuple[float, float], ...] = ()

    def config(self, dt: float, base: Config | None = None, perturbation: float = 0.0) -> Config:
        """The regime's configuration with time step ``dt`` (s) and the initial lateral
        deflection scaled by 1 + ``perturbation``."""
        cfg = replace(base if base is not None else load_config(), **self.changes)
        deflection = cfg.operation.initial_lateral_deflection * (1.0 + perturbation)
        return replace(
            cfg, integrator={'dt': dt}, operation={'initial_lateral_deflection': deflection}
        )


REGIMES = (
    Regime('paper case'),
    Regime('250 kN, wall contact', {'operation': {'initial_wob': 250e3}}),
    Regime(
        'stall and backward, 200 kN',
        {'operation': {'initial_wob': 200e3, 'max_top_accel': 5.0}},
        duration=60.0,
        transient=2.0,
        spectrum_from=35.0,
        setpoints=((5.0, 0.0), (12.0, -3.0), (20.0, 5.215)),
    ),
    # The germ of seed 8 at delta 0.3 lifts the bit off in the first 0.06 s (the window starts
    # at 0); that of seed 47 at delta 0.6 lifts it off at 24.1 s, in the limit cycle.
    Regime('delta 0.3, seed 8', {'uncertainty': {'delta': 0.3, 'seed': 8}}, transient=0.0),
    Regime('delta 0.6, seed 47', {'uncertainty': {'delta': 0.6, 'seed': 47}}, duration=60.0),
    Regime(
        'setpoint 5 -> 15 rad/s',
        {'operation': {'top_speed': 5.0}},
        duration=50.0,
        transient=5.0,
        spectrum_from=20.0,
        setpoints=((10.0, 15.0),),
    ),
    Regime('top speed 3 rad/s', {'operation': {'top_speed': 3.0}}),
    Regime('top speed 15 rad/s', {'operation': {'top_speed': 15.0}}),
)


def spectrum_peak(x: np.ndarray, rate: float, pad: int = PAD) -> float:
    """Frequency (Hz) of the largest peak of the spectrum of ``x`` sampled at ``rate`` Hz.

    The linear trend is removed, the signal Hann-windowed and zero-padded to at least ``pad``
    points per sample; the peak is the vertex of the parabola through the log magnitudes of
    the largest bin and its two neighbours. Bins inside the main lobe of zero frequency
    (below 2 / duration) are not searched.
    """
    x = np.asarray(x, dtype=float)
    n = x.size
    if n < 8:
        raise ValueError(f'need at least 8 samples for a spectrum, got {n}')
    t = np.arange(n)
    x = x - np.polyval(np.polyfit(t, x, 1), t)
    nfft = 1 << (pad * n - 1).bit_length()
    mag = np.abs(np.fft.rfft(x * np.hanning(n), nfft))
    lo = math.ceil(2 * nfft / n)
    k = lo + int(np.argmax(mag[lo:-1]))
    a, b, c = np.log(np.maximum(mag[k - 1 : k + 2], np.finfo(float).tiny))
    curvature = a - 2.0 * b + c
    offset = 0.5 * (a - c) / curvature if curvature < 0.0 else 0.0
    return (k + offset) * rate / nfft


def measure(
    regime: Regime, dt: float, base: Config | None = None, perturbation: float = 0.0
) -> dict[str, float]:
    """Run ``regime`` at time step ``dt`` (s), the initial deflection scaled by
    1 + ``perturbation``; its statistics (SI units, fractions 0..1)."""
    from drillstring_ros.analysis.summary import RunSummary
    from drillstring_ros.dynamics.evolve import evolve
    from drillstring_ros.dynamics.simulator import Simulator

    sim = Simulator(regime.config(dt, base, perturbation))
    summary = RunSummary(regime.transient)
    setpoint = _schedule(regime.setpoints, lambda: sim.time) if regime.setpoints else None
    speeds = []
    for sample, _ in evolve(sim, PUBLISH_RATE, 0.0, regime.duration, setpoint):
        summary.add(sample)
        if sample.time > regime.spectrum_from + 1e-9:
            speeds.append(sample.bit_speed)
    result = summary.result()
    out = {m.key: float(result[m.key]) for m in METRICS if m.key in result}
    speeds = np.array(speeds)
    peak = spectrum_peak(speeds, PUBLISH_RATE)
    out['spectrum_peak'] = peak
    # Resolution of the peak: how far it moves when the window loses its first period.
    later = spectrum_peak(speeds[round(PUBLISH_RATE / peak) :], PUBLISH_RATE)
    out['peak_spread'] = abs(later / peak - 1.0)
    out['halvings'] = float(sim.stats.halvings)
    return out


def _schedule(
    setpoints: tuple[tuple[float, float], ...], clock: Callable[[], float]
) -> Callable[[], float | None]:
    """Setpoint callable for :func:`evolve`: the speed of the last entry already due."""

    def setpoint() -> float | None:
        t = clock()
        due = [speed for start, speed in setpoints if t >= start - 1e-9]
        return due[-1] if due else None

    return setpoint


def errors(result: dict[str, float], reference: dict[str, float]) -> dict[str, float]:
    """Error of each metric against the reference: relative, or in % points for fractions."""
    out = {}
    for m in METRICS:
        x, ref = result[m.key], reference[m.key]
        if m.kind == 'points':
            out[m.key] = 100.0 * abs(x - ref)
        else:
            scale = max(abs(ref), EXTREME_FLOOR) if m.kind == 'extreme' else abs(ref)
            out[m.key] = abs(x - ref) / scale if scale > 0.0 else abs(x - ref)
    return out


@dataclass
class RegimeRuns:
    """The runs of one regime: the reference, the reference from the perturbed initial state
    and the statistics at each candidate dt (s)."""

    regime: Regime
    reference: dict[str, float] = field(default_factory=dict)
    perturbed: dict[str, float] = field(default_factory=dict)
    runs: dict[float, dict[str, float]] = field(default_factory=dict)

    def floor(self) -> dict[str, float]:
        """How far each metric moves when the initial state changes by PERTURBATION: the
        error below which no dt can bring it (sensitive dependence on the initial state)."""
        return errors(self.perturbed, self.reference)

    def determined(self) -> set[str]:
        """Metrics the reference fixes to their tolerance: a floor within tolerance, for the
        spectrum peak a window shift of one period that moves it within tolerance too, and an
        error at the finest candidate dt that converges: within tolerance (a metric that half
        the reference step already moves beyond its tolerance does not converge with dt), and
        either within a tenth of it or no larger than at the next candidate (a second-order
        error that would reach the tolerance at the largest candidates is a few hundredths of
        it at twice the reference step, and shrinks as the step does)."""
        floor = self.floor()
        keys = {m.key for m in METRICS if floor[m.key] <= m.tolerance}
        peak = next(m for m in METRICS if m.key == 'spectrum_peak')
        if self.reference['peak_spread'] > peak.tolerance:
            keys.discard(peak.key)
        steps = sorted(self.runs)
        if steps:
            finest = self.errors(steps[0])
            keys -= {m.key for m in METRICS if finest[m.key] > m.tolerance}
        if len(steps) > 1:
            finest, next_ = self.errors(steps[0]), self.errors(steps[1])
            keys -= {
                m.key
                for m in METRICS
                if finest[m.key] > m.tolerance / 10.0 and finest[m.key] > next_[m.key]
            }
        return keys

    def errors(self, dt: float) -> dict[str, float]:
        """Errors of the run at ``dt`` against the reference."""
        return errors(self.runs[dt], self.reference)

    def passes(self, dt: float) -> bool:
        """Whether every determined metric at ``dt`` is within its tolerance."""
        err, keys = self.errors(dt), self.determined()
        return all(err[m.key] <= m.tolerance for m in METRICS if m.key in keys)


def _measure_job(job: tuple[Regime, float, Config | None, float]) -> dict[str, float]:
    from drillstring_ros.dynamics.evolve import single_thread_blas

    single_thread_blas()
    return measure(*job)


def run_study(
    regimes: Iterable[Regime] = REGIMES,
    dts: Iterable[float] = CANDIDATES,
    reference_dt: float = REFERENCE_DT,
    base: Config | None = None,
    workers: int = 2,
    progress: Callable[[str, float, dict], None] | None = None,
) -> dict[str, RegimeRuns]:
    """Every regime at ``reference_dt`` (s, from the initial state and from the perturbed
    one) and at every dt in ``dts`` (s). Longest runs first, over ``workers`` processes."""
    study = {r.name: RegimeRuns(r) for r in regimes}
    jobs = [(r.regime, reference_dt, base, PERTURBATION) for r in study.values()]
    jobs += [(r.regime, dt, base, 0.0) for r in study.values() for dt in {reference_dt, *dts}]
    jobs.sort(key=lambda j: (-j[0].duration / j[1], -j[3]))
    with ProcessPoolExecutor(max(1, workers)) as pool:
        for (regime, dt, _, perturbation), result in zip(
            jobs, pool.map(_measure_job, jobs), strict=True
        ):
            runs = study[regime.name]
            if perturbation:
                runs.perturbed = result
            elif dt == reference_dt:
                runs.reference = result
            else:
                runs.runs[dt] = result
            if progress is not None:
                progress(regime.name + (' (perturbed)' if perturbation else ''), dt, result)
    return study


def largest_passing(study: dict[str, RegimeRuns]) -> float | None:
    """The largest dt (s) at which every regime passes, with every smaller dt passing too."""
    best = None
    for dt in sorted(next(iter(study.values())).runs):
        if not all(r.passes(dt) for r in study.values()):
            break
        best = dt
    return best


def markdown(study: dict[str, RegimeRuns], reference_dt: float = REFERENCE_DT) -> str:
    """The study as Markdown: reference values per regime, then the errors per regime and dt."""
    lines = [
        f'Reference (dt = {reference_dt * 1e3:g} ms), statistics after the transient; peak '
        'spread: how far the peak moves when the window loses its first period:',
        '',
        '| regime | window (s) | mean ROP (mm/s) | mean WOB (kN) | bit speed (rad/s) | severity '
        '| peak (Hz) | peak spread (%) | contact (%) | off bottom (%) |',
        '| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |',
    ]
    for runs in study.values():
        r, ref = runs.regime, runs.reference
        lines.append(
            f'| {r.name} | {r.transient:g}-{r.duration:g} (peak {r.spectrum_from:g}-'
            f'{r.duration:g}) | {ref["mean_rop"] * 1e3:.4f} | {ref["mean_wob"] / 1e3:.3f} | '
            f'{ref["bit_speed_min"]:.3f} .. {ref["bit_speed_max"]:.3f} | '
            f'{ref["stick_slip_severity"]:.4f} | {ref["spectrum_peak"]:.4f} | '
            f'{ref["peak_spread"] * 100:.3f} | {ref["contact_fraction"] * 100:.2f} | '
            f'{ref["off_bottom_fraction"] * 100:.2f} |'
        )
    head = ' | '.join(f'{m.label} ({_tolerance(m)})' for m in METRICS)
    lines += [
        '',
        'Errors against the reference (relative in %; contact and off bottom: difference in '
        'percentage points). Row "floor": the reference from an initial state changed by '
        f'{PERTURBATION:g}; a metric whose floor exceeds its tolerance (or whose peak spread '
        'does, or whose error at the finest dt does, or whose error at the finest dt exceeds a '
        'tenth of its tolerance and the error at the next dt: it does not converge with dt) is '
        'not fixed by the reference: its errors are in parentheses and do not count. '
        'Bold: out of tolerance.',
        '',
        f'| regime | dt (ms) | {head} | pass |',
        '| --- | --- | ' + '--- | ' * len(METRICS) + '--- |',
    ]
    for runs in study.values():
        keys = runs.determined()
        floor = ' | '.join(_cell(m, runs.floor()[m.key], m.key in keys) for m in METRICS)
        lines.append(f'| {runs.regime.name} | floor | {floor} | |')
        for dt in sorted(runs.runs):
            err = runs.errors(dt)
            cells = ' | '.join(_cell(m, err[m.key], m.key in keys) for m in METRICS)
            verdict = 'yes' if runs.passes(dt) else '**no**'
            lines.append(f'| {runs.regime.name} | {dt * 1e3:g} | {cells} | {verdict} |')
    return '\n'.join(lines)


def _tolerance(m: Metric) -> str:
    return f'{m.tolerance:g} pt' if m.kind == 'points' else f'{m.tolerance * 100:g} %'


def _cell(m: Metric, err: float, counted: bool) -> str:
    text = f'{err:.3f}' if m.kind == 'points' else f'{err * 100:.4f}'
    if not counted:
        return f'({text})'
    return f'**{text}**' if err > m.tolerance else text
