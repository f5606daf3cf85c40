"""Frequency response of the drive: drive current -> actuator pressure (thesis §6.1.3).

A sine dwell at log-spaced frequencies on the nonlinear :class:`~fd_drive.core.Drive`:
around a bias current the drive signal is ``i = i_bias + a*sin(2*pi*f*t)``; after a settling
time the actuator pressure over whole periods is fitted by least squares with
``c0 + c1*sin + c2*cos`` and compared with the fitted (zero-order-held) input. Gain is in
Pa/A, the dB curve is normalised to the lowest frequency, and the -3 dB bandwidth is
interpolated on a log-frequency axis.

Thesis finding reproduced (ch. 6): on the bench the pressure bandwidth was ~4 Hz at 10 bar
and acceptable at 60 bar, because free air dissolves as the pressure rises. The parameter
set that shows it is :func:`bench_params`: Appendix D valve, ``actuator_volume`` 1e-4 m^3,
a stiff laboratory supply (``ideal_supply``, the thesis measured negligible supply ripple),
``bulk_model='dissolving_air'`` with ``air_fraction_atm`` 0.20 (3 % at 5 bar) and full
dissolution at 50 bar (``air_dissolve_pressure``).
With it the -3 dB bandwidth at the bias i = 0 (PA ≈ Ps/2) is a few Hz at 10 bar and a few
tens of Hz at 60 bar. With the constant Appendix D bulk modulus (``--bulk-model constant``)
the trend reverses: the flow-pressure coefficients scale as 1/sqrt(Ps), so
``tau_h = Vt/(B*(kc1+kc3))`` grows with the supply pressure.

Command line (console script ``drive_response``)::

    drive_response [--supply-pressure BAR [BAR ...]] [--bulk-model M] [--supply ideal|pump]
                   [--bias A] [--amplitude A] [--out DIR] [--quick]

writes ``DIR/drive_response.csv`` and ``DIR/drive_response.png`` and prints the bandwidths.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import math
import os
import sys
from collections.abc import Sequence
from typing import Any

import numpy as np

from fd_drive.core import BULK_MODELS, Drive, DriveParams, linear_gains

__all__ = ['frequency_response', 'bench_params', 'bandwidth', 'main']


def bench_params(supply_pressure: float = 6e6, bulk_model: str = 'dissolving_air',
                 ideal_supply: bool = True, **changes: Any) -> DriveParams:
    """Bench parameter set of the response tool (module docstring); pressure in Pa."""
    p = dataclasses.replace(DriveParams(), cracking_pressure=float(supply_pressure),
                            bulk_model=bulk_model, ideal_supply=ideal_supply, **changes)
    p.check()
    return p


def _fit(t: np.ndarray, y: np.ndarray, w: float) -> complex:
    """Least-squares phasor of ``y(t)`` at angular frequency ``w``: y ≈ Re(c*e^{jwt}) + c0."""
    m = np.column_stack([np.ones_like(t), np.cos(w * t), np.sin(w * t)])
    c, *_ = np.linalg.lstsq(m, y, rcond=None)
    return complex(c[1], -c[2])


def bandwidth(freqs: np.ndarray, gain_db: np.ndarray, level: float = -3.0) -> float:
    """First frequency [Hz] at which ``gain_db`` falls to ``level`` (log interpolation)."""
    for k in range(1, len(freqs)):
        if gain_db[k] <= level < gain_db[k - 1] or gain_db[k] <= level == gain_db[k - 1]:
            f0, f1 = math.log(freqs[k - 1]), math.log(freqs[k])
            g0, g1 = gain_db[k - 1], gain_db[k]
            a = (level - g0) / (g1 - g0) if g1 != g0 else 0.0
            return math.exp(f0 + a * (f1 - f0))
    return float('nan')


def frequency_response(params: DriveParams, freqs: Sequence[float], bias_current: float = 0.0,
                       amplitude: float = 0.03, *, cycles: int = 4, settle: float = 0.3,
                       settle_cycles: int = 2, points_per_cycle: int = 50,
                       max_dt: float = 1e-3) -> dict[str, Any]:
    """Small-signal current -> actuator-pressure response of the nonlinear drive.

    Parameters
    ----------
    params : DriveParams
        Drive parameters (for example :func:`bench_params`).
    freqs : sequence of float
        Frequencies [Hz], ascending.
    bias_current : float
        Operating-point current [A].
    amplitude : float
        Sine amplitude of the current [A].
    cycles, settle, settle_cycles, points_per_cycle, max_dt
        Periods fitted; minimum settling time [s] and periods; samples per period; largest
        exchange step [s].

    Returns
    -------
    dict
        ``freq`` [Hz], ``gain`` [Pa/A], ``phase`` [deg], ``gain_db`` [dB re the lowest
        frequency], ``bandwidth`` [Hz] (-3 dB), ``pa0`` [Pa] and ``ps0`` [Pa] at the bias.
    """
    fr = np.asarray(freqs, dtype=float)
    gain = np.zeros_like(fr)
    phase = np.zeros_like(fr)
    pa0 = ps0 = float('nan')
    for k, f in enumerate(fr):
        w = 2.0 * math.pi * f
        period = 1.0 / f
        dt = min(max_dt, period / points_per_cycle)
        steps_per = max(1, round(period / dt))
        dt = period / steps_per
        drive = Drive(params, current=bias_current)
        pa0, ps0 = drive.pa, drive.ps
        n_settle = steps_per * max(settle_cycles, math.ceil(settle / period))
        n_fit = steps_per * cycles
        t_in = np.empty(n_fit)
        i_in = np.empty(n_fit)
        t_out = np.empty(n_fit)
        p_out = np.empty(n_fit)
        for j in range(n_settle + n_fit):
            t = j * dt
            i = bias_current + amplitude * math.sin(w * t)
            drive.advance(i, 0.0, dt)
            if j >= n_settle:
                m = j - n_settle
                t_in[m] = t + 0.5 * dt          # centre of the held sample
                i_in[m] = i
                t_out[m] = t + dt
                p_out[m] = drive.pa
        h = _fit(t_out, p_out, w) / _fit(t_in, i_in, w)
        gain[k] = abs(h)
        phase[k] = math.degrees(math.atan2(h.imag, h.real))
    phase = np.degrees(np.unwrap(np.radians(phase)))
    gain_db = 20.0 * np.log10(gain / gain[0])
    return {'freq': fr, 'gain': gain, 'phase': phase, 'gain_db': gain_db,
            'bandwidth': bandwidth(fr, gain_db), 'pa0': pa0, 'ps0': ps0}


def _plot(results: dict[float, dict[str, Any]], path: str, title: str) -> None:
    import matplotlib  # noqa: PLC0415 (backend set for the CLI's plot only, not on import)
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt  # noqa: PLC0415 (must follow matplotlib.use('Agg'))

    fig, (ax1, ax2) = plt.subplots(2, 1, sharex=True, figsize=(7, 6))
    for bar, r in results.items():
        lab = f'{bar:g} bar (-3 dB: {r["bandwidth"]:.1f} Hz)'
        ax1.semilogx(r['freq'], r['gain_db'], marker='.', label=lab)
        ax2.semilogx(r['freq'], r['phase'], marker='.', label=f'{bar:g} bar')
    ax1.axhline(-3.0, color='0.6', lw=0.8, ls='--')
    ax1.set_ylabel('|PA/i| [dB re low f]')
    ax2.set_ylabel('phase [deg]')
    ax2.set_xlabel('frequency [Hz]')
    ax1.set_title(title)
    ax1.legend()
    ax1.grid(True, which='both', alpha=0.3)
    ax2.grid(True, which='both', alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv: Sequence[str] | None = None) -> int:
    """Console entry point ``drive_response``."""
    ap = argparse.ArgumentParser(prog='drive_response', description=__doc__.split('\n')[0])
    ap.add_argument('--supply-pressure', type=float, nargs='+', default=[10.0, 60.0],
                    metavar='BAR', help='relief cracking pressure(s) [bar] (default 10 60)')
    ap.add_argument('--bulk-model', choices=BULK_MODELS, default='dissolving_air')
    ap.add_argument('--supply', choices=('ideal', 'pump'), default='ideal',
                    help='ideal: Ps held at the cracking pressure; pump: Appendix D pump/relief')
    ap.add_argument('--bias', type=float, default=0.0, help='bias current [A]')
    ap.add_argument('--amplitude', type=float, default=0.03, help='sine amplitude [A]')
    ap.add_argument('--fmin', type=float, default=0.5, help='lowest frequency [Hz]')
    ap.add_argument('--fmax', type=float, default=200.0, help='highest frequency [Hz]')
    ap.add_argument('--out', default='.', help='output directory')
    ap.add_argument('--quick', action='store_true', help='fewer frequencies and periods')
    a = ap.parse_args(argv)
    n = 10 if a.quick else 25
    freqs = np.logspace(math.log10(a.fmin), math.log10(a.fmax), n)
    os.makedirs(a.out, exist_ok=True)
    results = {}
    rows = []
    for bar in a.supply_pressure:
        p = bench_params(bar * 1e5, a.bulk_model, a.supply == 'ideal')
        r = frequency_response(p, freqs, a.bias, a.amplitude, cycles=2 if a.quick else 4)
        results[bar] = r
        lin = ''
        z0 = p.kz * a.bias
        if abs(z0) < p.underlap:
            g = linear_gains(p, z0, ps=r['ps0'])
            lin = f' (linear pole 1/(2*pi*tau_h) = {1.0 / (2 * math.pi * g.tau_h):.1f} Hz)'
        print(f'supply {bar:g} bar: PA0 = {r["pa0"] / 1e5:.2f} bar, -3 dB bandwidth = '
              f'{r["bandwidth"]:.2f} Hz{lin}')
        for f, gn, gd, ph in zip(r['freq'], r['gain'], r['gain_db'], r['phase']):
            rows.append((bar, f, gn, gd, ph))
    csv_path = os.path.join(a.out, 'drive_response.csv')
    with open(csv_path, 'w', newline='') as fh:
        wr = csv.writer(fh)
        wr.writerow(['supply_bar', 'freq_hz', 'gain_pa_per_a', 'gain_db', 'phase_deg'])
        wr.writerows(rows)
    png_path = os.path.join(a.out, 'drive_response.png')
    _plot(results, png_path, f'drive current -> PA, bulk model {a.bulk_model}, '
          f'bias {a.bias:g} A')
    print(f'wrote {csv_path} and {png_path}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
