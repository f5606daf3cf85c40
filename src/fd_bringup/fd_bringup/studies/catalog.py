"""The thesis studies, reproduced with the batch engine: the table of studies
(:data:`STUDIES`: name -> (function, one-line description)) and :func:`run_study`, which runs
one and writes its JSON; ``ros2_ws/fdsim study NAME`` (:mod:`fd_bringup.commands.study`) is
the command line. Which of the thesis ambiguities each study depends on is in
``src/fd_bringup/STUDIES.md``.

The studies live in one module per study family (:mod:`~fd_bringup.studies.quarter_car`,
:mod:`~fd_bringup.studies.pilot_rig`, :mod:`~fd_bringup.studies.full_car`,
:mod:`~fd_bringup.studies.four_poster`, :mod:`~fd_bringup.studies.sliding_mode`,
:mod:`~fd_bringup.studies.car_tests`, :mod:`~fd_bringup.studies.drive`,
:mod:`~fd_bringup.studies.time_histories`, :mod:`~fd_bringup.studies.monte_carlo`,
:mod:`~fd_bringup.studies.thesis_report`; shared helpers in
:mod:`~fd_bringup.studies.common`); every entry of :data:`STUDIES` imports its module only
when it runs, so ``--list`` imports none of them.

No rclpy here; SI units in every JSON value and CSV column (the printed tables use cm where
the thesis does).
"""

from __future__ import annotations

import importlib
import json
import os
import sys
from collections.abc import Callable, Mapping, Sequence
from typing import TYPE_CHECKING, Any, TextIO

import yaml

if TYPE_CHECKING:
    from fd_bringup.studies.common import Ctx

__all__ = ['STUDIES', 'parse_set', 'run_study', 'study_dir']


def _lazy(module: str, name: str) -> Callable[[Ctx], dict[str, Any]]:
    """A study defined in ``module``, imported when it runs: ``--list`` imports no study
    module, and :mod:`~fd_bringup.studies.thesis_report`, which imports :data:`STUDIES`
    from here, is no import cycle."""
    def run(ctx: Ctx) -> dict[str, Any]:
        return getattr(importlib.import_module(module), name)(ctx)
    run.__name__ = name
    return run


STUDIES: dict[str, tuple[Callable[[Ctx], dict[str, Any]], str]] = {
    'thesis-quarter-car': (_lazy('fd_bringup.studies.quarter_car', 'study_quarter_car'),
                           'Tables 5.1-5.3: quarter car, random road and bump, passive and the '
                           'four b=2.5 benchmarks'),
    'thesis-transmissibility': (_lazy('fd_bringup.studies.quarter_car', 'study_transmissibility'),
                                'Figures 5.1-5.6: RMS transmissibility 1-5 Hz, controllers and '
                                'mu = 0.3/0.4/0.5'),
    'thesis-full-car': (_lazy('fd_bringup.studies.full_car', 'study_full_car'),
                        'Tables 7.1-7.2, figures 7.1-7.8: 7-DOF car, multivariable balance '
                        'logic against passive'),
    'pilot-rig': (_lazy('fd_bringup.studies.pilot_rig', 'study_pilot_rig'),
                  '§5.4: 1-DOF pilot rig, balance logic up to 3.2 Hz and the b sweep at '
                  '1.5 Hz'),
    'drive-response': (_lazy('fd_bringup.studies.drive', 'study_drive_response'),
                       'Figure 4.8 static pressure gain and figures 6.13-6.17 current -> '
                       'pressure Bode plots'),
    'controller-tuning': (_lazy('fd_bringup.studies.quarter_car', 'study_controller_tuning'),
                          'Minimise J(b, z1, z2) (eq 5.9) with scipy.optimize per road and '
                          'mu'),
    'thesis-four-poster': (_lazy('fd_bringup.studies.four_poster', 'study_four_poster'),
                           'Chapter 3, figs 3.4-3.16: passive four-poster tests of the 7-DOF '
                           'car (single wheel 1-22 Hz, bounce, pitch, roll, 3/5/7 mm, c)'),
    'thesis-sliding-mode': (_lazy('fd_bringup.studies.sliding_mode', 'study_sliding_mode'),
                            'Chapter 4, figs 4.11-4.30: sliding-mode control, 1-DOF and 2-DOF, '
                            'force tracking, Lyapunov switching'),
    'thesis-car-tests': (_lazy('fd_bringup.studies.car_tests', 'study_car_tests'),
                         'Chapter 6, figs 6.13-6.45: RR wheel 7 mm car tests, controllers, dry '
                         'vs lubricated, sensitivities, white noise, offset bump'),
    'pilot-rig-lockup': (_lazy('fd_bringup.studies.pilot_rig', 'study_pilot_lockup'),
                         '§5.4: lock-up of the pilot-rig mass by stiction, b sweep with and '
                         'without stiction (seven-parameter law)'),
    'pilot-rig-transient': (_lazy('fd_bringup.studies.pilot_rig', 'study_pilot_transient'),
                            'Figure 5.22: controlled transient of the pilot rig against the '
                            'passive one'),
    'thesis-power': (_lazy('fd_bringup.studies.drive', 'study_power'),
                     '§5.2, eqs 5.10-5.11: pump power per damper and the valve dissipation '
                     'against the underlap (drive core)'),
    'thesis-time-histories': (_lazy('fd_bringup.studies.time_histories', 'study_time_histories'),
                              'Figures 5.7-5.10, 5.13-5.16, 7.9-7.12: time trends and their '
                              'smoothness (Fn rate, jerk index, >5 Hz share)'),
    'thesis': (_lazy('fd_bringup.studies.thesis_report', 'study_thesis'),
               'every thesis study (chapters 3-7) and thesis-report.md: each table and figure '
               'of chapters 3-7 with the thesis finding and whether it holds'),
    'monte-carlo': (_lazy('fd_bringup.studies.monte_carlo', 'study_monte_carlo'),
                    'rank passive, the four benchmarks, skyhook, groundhook and the '
                    'multivariable law over N random ISO 8608 roads, speeds, mu and seeds '
                    '(mean, 95 % CI, share of wins); --n --seed --duration'),
}


def parse_set(items: Sequence[str]) -> dict[str, dict[str, Any]]:
    """``['drive.friction_memory=velocity_sign', ...]`` -> ``{'drive': {...}}`` (values
    parsed as YAML scalars / lists)."""
    from fd_bringup.batch import engine as batch  # noqa: PLC0415 (batch engine: numba+scipy, +1.1 s on fdsim study --list)
    out: dict[str, dict[str, Any]] = {}
    for item in items:
        key, sep, val = item.partition('=')
        sec, dot, name = key.strip().partition('.')
        if not sep or not dot or not name:
            raise batch.BatchError(f'--set {item!r}: expected SECTION.PARAM=VALUE')
        out.setdefault(sec, {})[name] = yaml.safe_load(val)
    return out


def study_dir(name: str, out: str | None = None) -> str:
    """Where study ``name`` writes its files: ``out``, else ``runs/study-<name>``."""
    return out or os.path.join('runs', f'study-{name}')


def run_study(name: str, *, out: str | None = None, jobs: int | None = None,
              quick: bool = False, progress: bool = True,
              text: TextIO | None = None,
              overrides: Mapping[str, Mapping[str, Any]] | None = None,
              scheduler: str | None = None,
              options: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """Run one study; returns its JSON object (tables written to ``text``).

    ``overrides`` (``{section: {param: value}}``) are added to every batch job of the
    studies that run scenarios (quarter car, transmissibility, full car, pilot rig), e.g.
    ``{'drive': {'friction_memory': 'velocity_sign'}}`` to run one under the other
    frictional-memory reading; the keys of the result do not change. ``scheduler`` is
    the address of an existing Dask scheduler for the sweeps (default: a local cluster of
    ``jobs`` processes). ``options`` are study-specific settings (``monte-carlo``: ``n``,
    ``seed``, ``duration``).
    """
    from fd_bringup.batch import engine as batch  # noqa: PLC0415 (batch engine: numba+scipy, +1.1 s on fdsim study --list)
    from fd_bringup.studies.common import Ctx  # noqa: PLC0415 (batch sweeps and plots: +1.3 s on fdsim study --list)
    if name not in STUDIES:
        raise batch.BatchError(f'unknown study {name!r} (studies: {", ".join(STUDIES)})')
    out_dir = study_dir(name, out)
    os.makedirs(out_dir, exist_ok=True)
    ctx = Ctx(out=out_dir, jobs=jobs, quick=quick, progress=progress,
              text=sys.stdout if text is None else text, overrides=overrides,
              scheduler=scheduler, options=dict(options or {}))
    result = STUDIES[name][0](ctx)
    from fd_bringup.analysis.report import _jsonable  # noqa: PLC0415 (analysis: scipy+matplotlib, +1.1 s on fdsim study --list)
    clean = _jsonable(result)
    with open(os.path.join(out_dir, f'{name}.json'), 'w') as fh:
        json.dump(clean, fh, indent=1, allow_nan=False)
    return clean
