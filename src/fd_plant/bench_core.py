"""Benchmark of the plant core: cost per step and per simulated second.

Run: ``PYTHONPATH=src/fd_common:src/fd_plant python src/fd_plant/bench_core.py``.
Prints timings only (no assertions); numbers depend on the machine and its load.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np
from fd_plant.core import PRESETS, make_plant

CASES = (('one_dof', 'study_4_4'), ('quarter_car', 'quarter_appendix_d'),
         ('full_car', 'orion_literal'))


def _time_steps(plant, dt: float, n: int, with_outputs: bool) -> float:
    z0 = np.zeros(4)
    z0d = np.zeros(4)
    fd = np.zeros(4)
    rng = np.random.default_rng(0)
    roads = rng.normal(size=(n, 4)) * 1e-3
    t0 = time.perf_counter()
    for k in range(n):
        z0[:] = roads[k]
        plant.step(z0, z0d, fd, dt)
        if with_outputs:
            plant.outputs()
    return (time.perf_counter() - t0) / n


def main() -> None:
    print(f'{"model":12s} {"integrator":10s} {"rate":>7s} {"us/step":>9s} '
          f'{"+outputs":>9s} {"ms/sim-s":>9s} {"x realtime":>11s}')
    for model, preset in CASES:
        for integrator in ('exact', 'rk4'):
            params = dataclasses.replace(PRESETS[preset], integrator=integrator)
            for rate in (500.0, 1000.0):
                dt = 1.0 / rate
                plant = make_plant(model, params)
                _time_steps(plant, dt, 200, False)          # warm-up, matrices cached
                n = 20000
                step = _time_steps(plant, dt, n, False)
                both = _time_steps(plant, dt, n // 4, True)
                per_sim_s = both * rate
                print(f'{model:12s} {integrator:10s} {rate:7.0f} {step * 1e6:9.2f} '
                      f'{both * 1e6:9.2f} {per_sim_s * 1e3:9.2f} {1.0 / per_sim_s:11.0f}')


if __name__ == '__main__':
    main()
