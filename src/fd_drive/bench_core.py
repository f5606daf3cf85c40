"""Benchmark of the drive core: microseconds per exchange step and drive.

Run ``python bench_core.py`` (with ``fd_common`` and ``fd_drive`` on the path). One exchange
step is ``output(x, x_dot)`` followed by ``advance(current, x_dot, dt)`` with the default
``max_substep`` of 1e-4 s (20 substeps at 500 Hz, 10 at 1 kHz). No assertion on the timing.
"""

from __future__ import annotations

import math
import time

from fd_drive.core import Drive, DriveParams, SharedSupplyDrives


def bench_single(params: DriveParams, rate: float, seconds: float = 2.0) -> float:
    """Mean wall time [us] per exchange step of one :class:`Drive` at ``rate`` [Hz]."""
    d = Drive(params, current=0.0)
    dt = 1.0 / rate
    n = int(seconds * rate)
    t0 = time.perf_counter()
    for k in range(n):
        t = k * dt
        v = 0.3 * math.cos(7.0 * t)
        d.output(0.01 * math.sin(7.0 * t), v)
        d.advance(0.8 * math.sin(13.0 * t), v, dt)
    return (time.perf_counter() - t0) / n * 1e6


def bench_shared(params: DriveParams, rate: float, seconds: float = 1.0) -> float:
    """Mean wall time [us] per exchange step of four drives on one supply, per drive."""
    d = SharedSupplyDrives([params] * 4, currents=[0.0] * 4)
    dt = 1.0 / rate
    n = int(seconds * rate)
    t0 = time.perf_counter()
    for k in range(n):
        t = k * dt
        v = [0.3 * math.cos(7.0 * t + j) for j in range(4)]
        d.output([0.0] * 4, v)
        d.advance([0.8 * math.sin(13.0 * t + j) for j in range(4)], v, dt)
    return (time.perf_counter() - t0) / n * 1e6 / 4


def main() -> None:
    """Print the timings."""
    base = DriveParams()
    cases = [('default (coulomb, constant B)', base),
             ('dissolving_air', DriveParams(bulk_model='dissolving_air')),
             ('stribeck + velocity_sign', DriveParams(friction_model='stribeck',
                                                      friction_memory='velocity_sign'))]
    for rate in (500.0, 1000.0):
        n_sub = math.ceil(1.0 / rate / base.max_substep - 1e-9)
        print(f'--- exchange rate {rate:.0f} Hz ({n_sub} substeps) ---')
        for name, p in cases:
            print(f'  Drive, {name:32s}: {bench_single(p, rate):6.1f} us/step')
        print(f'  SharedSupplyDrives (per drive)       : {bench_shared(base, rate):6.1f} us/step')


if __name__ == '__main__':
    main()
