"""``fdsim study monte-carlo``: rank the controllers over N random road cases.

The thesis compared its controllers on one road at one speed with one friction level. This
study runs every controller of :data:`CONTROLLERS` on the 7-DOF car (scenario
``full_car_random_50``, four friction dampers, batch engine) over ``N`` random cases drawn
from a seeded :class:`numpy.random.Generator` (:func:`draw_cases`):

* road: ISO 8608 class (:data:`ISO_CLASSES`, equally likely), road mode ``iso8608``
  (waviness 2, left/right tracks with the exponential coherence model), band-limited to the
  rig's 25 Hz at the case's speed, with one line per 1/duration Hz so that the profile does
  not repeat within a run;
* vehicle speed uniform in :data:`SPEED_RANGE`;
* pad friction coefficient of the drives uniform in mu0 (1 +- 20 %), mu0 = 0.4 (the
  controllers keep assuming 0.4);
* the random phases of the road (the scenario seed).

Figures of each run (window ``t >= t_start``), computed in the worker by
:func:`red_monte_carlo` with :func:`fd_bringup.analysis.metrics.comfort_metrics`, so only
three numbers per run travel back:

``comfort``
    ISO 2631-1 Wk-weighted RMS of the CG vertical acceleration [m/s^2];
``road_holding``
    RMS of the dynamic tyre load, quadratic mean over the four corners [N];
``working_space``
    RMS working space, quadratic mean over the four corners [m].

For every controller and figure: the mean over the cases with its 95 % confidence interval
(Student t), the mean ratio to the passive car of the same case with its interval (the
paired comparison, free of the road-class spread), the rank (by that ratio, lower is
better) and the share of cases the controller wins (lowest value of the case; ties share
the win, so the shares of a figure sum to 1).

No rclpy here; SI units in every JSON value and CSV column.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy import stats

from fd_bringup.analysis.metrics import comfort_metrics
from fd_bringup.analysis.plots import figure
from fd_bringup.batch import engine as batch
from fd_bringup.batch.sweep import Job
from fd_bringup.studies.common import Ctx, fmt, run_batch, table, write_csv

__all__ = ['CONTROLLERS', 'FIGURES', 'ISO_CLASSES', 'SPEED_RANGE', 'MU_NOMINAL', 'MU_SPREAD',
           'DEFAULT_N', 'DEFAULT_DURATION', 'DEFAULT_SEED', 'Case', 'draw_cases',
           'case_overrides', 'red_monte_carlo', 'summarise', 'study_monte_carlo']

#: Base scenario: the 7-DOF car with four friction dampers (its road is replaced).
SCENARIO = 'full_car_random_50'
#: Scalar-law gains on the full car: the mean corner stiffness and a quarter of the body
#: mass (:data:`fd_controller.core.params.FULL_CAR`).
_FULL_CAR_SCALAR = {'ks': 20500.0, 'm1': 255.0}
#: label -> (scenario variant, controller overrides); passive is the thesis's passive car
#: (c = 400 N s/m, no pads), the four b = 2.5 benchmarks are those of Tables 5.1-5.2
#: (switched state feedback) at every corner, skyhook and groundhook are the clipped
#: continuous baselines with their design gains, multivariable the scenario's own law.
CONTROLLERS: tuple[tuple[str, str | None, dict[str, Any] | None], ...] = (
    ('passive', 'passive', None),
    ('b=2.5,z1=0,z2=0', None, {'law': 'switched_state_feedback', 'b': 2.5, 'z1': 0.0,
                               'z2': 0.0, **_FULL_CAR_SCALAR}),
    ('b=2.5,z1=0.2,z2=0', None, {'law': 'switched_state_feedback', 'b': 2.5, 'z1': 0.2,
                                 'z2': 0.0, **_FULL_CAR_SCALAR}),
    ('b=2.5,z1=0,z2=0.2', None, {'law': 'switched_state_feedback', 'b': 2.5, 'z1': 0.0,
                                 'z2': 0.2, **_FULL_CAR_SCALAR}),
    ('b=2.5,z1=0.2,z2=0.2', None, {'law': 'switched_state_feedback', 'b': 2.5, 'z1': 0.2,
                                   'z2': 0.2, **_FULL_CAR_SCALAR}),
    ('skyhook', None, {'law': 'skyhook_continuous', **_FULL_CAR_SCALAR}),
    ('groundhook', None, {'law': 'groundhook_continuous', **_FULL_CAR_SCALAR}),
    ('multivariable', None, None),
)
#: figure -> (metric description, unit, printed scale, printed unit)
FIGURES: dict[str, tuple[str, str, float, str]] = {
    'comfort': ('Wk-weighted RMS CG acceleration', 'm/s^2', 1.0, 'm/s2'),
    'road_holding': ('RMS dynamic tyre load (4 corners)', 'N', 1.0, 'N'),
    'working_space': ('RMS working space (4 corners)', 'm', 100.0, 'cm'),
}
#: ISO 8608 classes drawn (A very good ... D poor), equally likely.
ISO_CLASSES = ('A', 'B', 'C', 'D')
#: Vehicle speed range [m/s] (30-90 km/h).
SPEED_RANGE = (30.0 / 3.6, 90.0 / 3.6)
#: Nominal pad friction coefficient and its relative spread (mu0 (1 +- 20 %)).
MU_NOMINAL = 0.4
MU_SPREAD = 0.2
#: Rig frequency limit [Hz]: the ISO band is cut at limit / V (fd_road ``limit_frequency``).
RIG_LIMIT = 25.0
#: ISO 8608 band edges [cycles/m] (fd_road defaults).
ISO_N_MIN, ISO_N_MAX = 0.011, 2.83
#: Defaults: cases, simulated time per run [s], run-in excluded from the figures [s], seed.
#: N = 100 (800 runs of 10 s) is sized for under 5 minutes with two local workers on the
#: 2-core development machine even when it is shared (2026-12-17: 63 s wall, 84 s of CPU at
#: a load average of 4; 120 cases took 5.0 min wall at a load average of 10).
DEFAULT_N = 100
DEFAULT_DURATION = 10.0
RUN_IN = 2.0
DEFAULT_SEED = 2026
CONFIDENCE = 0.95


@dataclass(frozen=True)
class Case:
    """One random case: ISO 8608 class, speed V [m/s], pad friction mu [-], road seed."""

    iso_class: str
    speed: float
    mu: float
    seed: int

    def as_dict(self) -> dict[str, Any]:
        """JSON form (SI: ``speed_m_s``)."""
        return {'iso_class': self.iso_class, 'speed_m_s': self.speed, 'mu': self.mu,
                'seed': self.seed}


def draw_cases(n: int, seed: int) -> list[Case]:
    """``n`` cases from ``numpy.random.default_rng(seed)``, drawn case after case (so the
    first k cases of a larger N are the same)."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(int(n)):
        cls = ISO_CLASSES[int(rng.integers(len(ISO_CLASSES)))]
        v = float(rng.uniform(*SPEED_RANGE))
        mu = float(MU_NOMINAL * (1.0 + rng.uniform(-MU_SPREAD, MU_SPREAD)))
        out.append(Case(cls, v, mu, int(rng.integers(0, 2**31 - 1))))
    return out


def case_overrides(case: Case, duration: float,
                   controller: Mapping[str, Any] | None = None) -> dict[str, dict[str, Any]]:
    """Parameter overrides of one run: the ISO road of ``case`` (band cut at the rig limit,
    line spacing 1/duration in time), its pad friction, and the controller's settings."""
    n_max = min(ISO_N_MAX, RIG_LIMIT / case.speed)
    lines = max(16, int(math.ceil(n_max * case.speed * duration)))
    ov: dict[str, dict[str, Any]] = {
        'road': {'mode': 'iso8608', 'iso_class': case.iso_class, 'speed': case.speed,
                 'iso_waviness': 2.0, 'iso_n_min': ISO_N_MIN, 'iso_n_max': n_max,
                 'iso_harmonics': lines, 'coherence': 'exponential'},
        'drive': {'mu': case.mu},
    }
    if controller:
        ov['controller'] = dict(controller)
    return ov


# ============================================================================ worker side
def _quadratic_mean(metrics: Mapping[str, float], prefix: str) -> float:
    vals = [metrics[k] for k in metrics if k.startswith(prefix)]
    return float(math.sqrt(sum(v * v for v in vals) / len(vals))) if vals else math.nan


def red_monte_carlo(run: Mapping[str, Any], t_start: float = RUN_IN) -> dict[str, float]:
    """The three figures of one run (see the module docstring) over ``t >= t_start``."""
    m = comfort_metrics(run['t'], {'cg_acc': run['cg_acc'],
                                   'working_space': run['working_space'],
                                   'tyre_force': run['tyre_force']}, t_start=t_start)
    return {'comfort': float(m['wk_rms_cg_acc']),
            'road_holding': _quadratic_mean(m, 'rms_tyre_force_'),
            'working_space': _quadratic_mean(m, 'rms_ws_')}


# ============================================================================ statistics
def _mean_ci(x: np.ndarray, confidence: float = CONFIDENCE) -> tuple[float, float, float, float]:
    """(mean, low, high, standard deviation) of ``x``: Student-t interval of the mean
    (``[mean, mean]`` for one value or no spread)."""
    x = np.asarray(x, dtype=float)
    mean = float(x.mean())
    if x.size < 2:
        return mean, mean, mean, 0.0
    sd = float(x.std(ddof=1))
    half = float(stats.t.ppf(0.5 + 0.5 * confidence, x.size - 1)) * sd / math.sqrt(x.size)
    return mean, mean - half, mean + half, sd


def summarise(values: Mapping[str, Mapping[str, Sequence[float]]],
              baseline: str = 'passive') -> dict[str, Any]:
    """Statistics of the per-case figures ``values[controller][figure]``.

    Returns
    -------
    dict
        ``results[controller][figure]`` with ``mean``, ``ci95`` ([low, high]), ``std``,
        ``ratio_to_passive`` (``mean``, ``ci95``; the per-case ratio to ``baseline``),
        ``wins`` (share of the cases) and ``rank`` (1 = lowest mean ratio); ``ranking``
        (``figure -> controllers, best first``).
    """
    names = list(values)
    figures = list(next(iter(values.values())))
    results: dict[str, dict[str, Any]] = {c: {} for c in names}
    ranking: dict[str, list[str]] = {}
    for fig in figures:
        table = np.array([values[c][fig] for c in names], dtype=float)   # (controllers, N)
        base = table[names.index(baseline)] if baseline in names else None
        best = table.min(axis=0)
        winners = table == best[None, :]
        share = (winners / winners.sum(axis=0, keepdims=True)).mean(axis=1)
        for i, c in enumerate(names):
            mean, lo, hi, sd = _mean_ci(table[i])
            e: dict[str, Any] = {'mean': mean, 'ci95': [lo, hi], 'std': sd,
                                 'wins': float(share[i])}
            if base is not None:
                rm, rlo, rhi, _ = _mean_ci(table[i] / base)
                e['ratio_to_passive'] = {'mean': rm, 'ci95': [rlo, rhi]}
            results[c][fig] = e
        score = {c: (results[c][fig]['ratio_to_passive']['mean'] if base is not None
                     else results[c][fig]['mean']) for c in names}
        ranking[fig] = sorted(names, key=lambda c: (score[c], names.index(c)))
        for r, c in enumerate(ranking[fig], 1):
            results[c][fig]['rank'] = r
    return {'results': results, 'ranking': ranking}


# ============================================================================ study
def _plot(path: str, summary: Mapping[str, Any], names: Sequence[str], n: int) -> str:
    fig, axes = figure(2, len(FIGURES), (4.6 * len(FIGURES), 6.4))
    y = np.arange(len(names))
    for j, (key, (desc, _, _, _)) in enumerate(FIGURES.items()):
        ax, axw = axes[j], axes[len(FIGURES) + j]
        res = summary['results']
        r = [res[c][key]['ratio_to_passive'] for c in names]
        mean = np.array([e['mean'] for e in r])
        err = np.array([[e['mean'] - e['ci95'][0] for e in r],
                        [e['ci95'][1] - e['mean'] for e in r]])
        ax.errorbar(mean, y, xerr=err, fmt='o', ms=4, color='C3', ecolor='0.3', capsize=3)
        ax.axvline(1.0, color='k', lw=0.8, ls='--')
        ax.set_ylim(len(names) - 0.5, -0.5)
        ax.set_yticks(y, names if j == 0 else [''] * len(names), fontsize='small')
        ax.set_xlabel(f'{desc} / passive [-]', fontsize='small')
        ax.grid(True, axis='x', alpha=0.3)
        axw.barh(y, [100.0 * res[c][key]['wins'] for c in names], color='C0')
        axw.set_yticks(y, names if j == 0 else [''] * len(names), fontsize='small')
        axw.invert_yaxis()
        axw.set_xlabel(f'cases won, {key.replace("_", " ")} [%]', fontsize='small')
        axw.grid(True, axis='x', alpha=0.3)
    fig.suptitle(f'Monte Carlo over {n} random cases: mean ratio to passive with 95 % CI '
                 '(top), share of cases won (bottom)')
    fig.savefig(path, dpi=110)
    return path


def study_monte_carlo(ctx: Ctx) -> dict[str, Any]:
    """Rank :data:`CONTROLLERS` over N random cases (``ctx.options``: ``n``, ``seed``,
    ``duration``; ``--quick``: 3 cases of 1.5 s)."""
    opts = dict(getattr(ctx, 'options', None) or {})
    n = int(opts.get('n') or (3 if ctx.quick else DEFAULT_N))
    seed = int(opts['seed']) if opts.get('seed') is not None else DEFAULT_SEED
    duration = float(opts.get('duration') or (1.5 if ctx.quick else DEFAULT_DURATION))
    if n < 1:
        raise batch.BatchError(f'monte-carlo: --n {n} must be at least 1')
    if not (math.isfinite(duration) and duration > 0.0):
        raise batch.BatchError(f'monte-carlo: --duration {duration} s must be positive')
    t_start = min(RUN_IN, 0.25 * duration)
    cases = draw_cases(n, seed)
    names = [c[0] for c in CONTROLLERS]
    jobs = [Job(SCENARIO, variant, case_overrides(case, duration, ctrl), duration=duration,
                seed=case.seed, reduce=red_monte_carlo, reduce_args={'t_start': t_start},
                label=f'{i}:{name}')
            for i, case in enumerate(cases) for name, variant, ctrl in CONTROLLERS]
    res = run_batch(ctx, jobs, 'monte carlo')
    k = len(CONTROLLERS)
    values = {name: {fig: [float(res[i * k + j][fig]) for i in range(n)] for fig in FIGURES}
              for j, name in enumerate(names)}
    summary = summarise(values)
    rows = [[i, case.iso_class, case.speed, case.mu, case.seed, name]
            + [values[name][fig][i] for fig in FIGURES]
            for i, case in enumerate(cases) for name in names]
    files = [write_csv(os.path.join(ctx.out, 'monte_carlo_cases.csv'),
                       ['case', 'iso_class', 'speed_m_s', 'mu', 'seed', 'controller',
                        'comfort_wk_rms_m_s2', 'road_holding_rms_n', 'working_space_rms_m'],
                       rows)]
    files.append(_plot(os.path.join(ctx.out, 'monte_carlo.png'), summary, names, n))
    res_ = summary['results']
    text = [f'Monte Carlo: {n} cases (seed {seed}), {duration:g} s runs (figures from '
            f't = {t_start:g} s), ISO 8608 classes {"/".join(ISO_CLASSES)}, '
            f'{SPEED_RANGE[0] * 3.6:.0f}-{SPEED_RANGE[1] * 3.6:.0f} km/h, '
            f'mu {MU_NOMINAL:g} +- {100 * MU_SPREAD:.0f} %\n']
    for key, (desc, _, scale, unit) in FIGURES.items():
        hdr = ['rank', 'controller', f'mean [{unit}]', '95 % CI', 'vs passive', '95 % CI',
               'wins']
        body = []
        for c in summary['ranking'][key]:
            e = res_[c][key]
            r = e['ratio_to_passive']
            body.append([str(e['rank']), c, fmt(scale * e['mean']),
                         f'{fmt(scale * e["ci95"][0])}..{fmt(scale * e["ci95"][1])}',
                         fmt(r['mean']), f'{fmt(r["ci95"][0])}..{fmt(r["ci95"][1])}',
                         f'{100 * e["wins"]:.0f} %'])
        text.append(table(f'{key}: {desc}', hdr, body))
    ctx.text.write('\n'.join(text))
    return {'n': n, 'seed': seed, 'duration_s': duration, 't_start_s': t_start,
            'scenario': SCENARIO, 'controllers': names,
            'figures': {k_: {'description': d, 'unit': u} for k_, (d, u, _, _) in
                        FIGURES.items()},
            'cases': [c.as_dict() for c in cases],
            'results': summary['results'], 'ranking': summary['ranking'],
            'values': values, 'files': [os.path.basename(p) for p in files]}
