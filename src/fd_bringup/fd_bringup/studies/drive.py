"""Studies of the drive core alone (no vehicle): ``drive-response`` (figure 4.8 static
pressure gain, figures 6.13-6.17 current -> pressure Bode plots) and ``thesis-power`` (§5.2,
eqs 5.10-5.11: pump power per damper, valve dissipation against the underlap).

No rclpy here; SI units in every JSON value and CSV column.
"""

from __future__ import annotations

import dataclasses
import math
import os
from typing import Any

import numpy as np
from fd_drive.core import Drive, DriveParams, static_pressure, static_supply_pressure
from fd_drive.core import power as pw
from fd_drive.response import bench_params, frequency_response

from fd_bringup.analysis.plots import figure
from fd_bringup.batch.sweep import map_parallel
from fd_bringup.studies.common import Ctx, fmt, table, write_csv


# ============================================================================ drive response
def _bode_case(item: tuple[float, bool, list[float], int]) -> dict[str, Any]:
    bar, quick, freqs, cycles = item
    p = bench_params(bar * 1e5)
    r = frequency_response(p, freqs, 0.0, 0.03, cycles=cycles,
                           settle=0.1 if quick else 0.3)
    return {'freq_hz': [float(v) for v in r['freq']], 'gain_pa_per_a': r['gain'].tolist(),
            'gain_db': r['gain_db'].tolist(), 'phase_deg': r['phase'].tolist(),
            'bandwidth_hz': float(r['bandwidth']), 'pa0_pa': float(r['pa0'])}


def study_drive_response(ctx: Ctx) -> dict[str, Any]:
    """Figure 4.8 (static pressure gain) and figures 6.13-6.17 (current -> pressure Bode)."""
    n = 21 if ctx.quick else 101
    cur = np.linspace(-1.0, 1.0, n)
    cases = {'appendix_d_60bar': DriveParams(),
             'appendix_d_60bar_no_leakage': DriveParams(leakage=False),
             'bench_10bar': bench_params(1e6), 'bench_60bar': bench_params(6e6)}
    static: dict[str, Any] = {'current_a': cur.tolist()}
    rows = []
    for name, p in cases.items():
        z = p.kz * cur
        ps = np.asarray(static_supply_pressure(z, p), dtype=float)
        pa = np.asarray(static_pressure(z, p), dtype=float)
        static[name] = {'pressure_pa': pa.tolist(), 'supply_pa': ps.tolist(),
                        'normal_force_n': (p.pad_area * np.maximum(pa, 0.0)).tolist()}
        rows += [[name, float(i), float(a), float(s)] for i, a, s in zip(cur, pa, ps)]
    files = [write_csv(os.path.join(ctx.out, 'static_gain.csv'),
                       ['case', 'current_a', 'pressure_pa', 'supply_pa'], rows)]
    fig, (ax,) = figure(1, 1, (6.5, 4.0))
    for name in cases:
        ax.plot(cur, np.asarray(static[name]['pressure_pa']) / 1e5, label=name)
    ax.set_xlabel('drive current [A]')
    ax.set_ylabel('static actuator pressure [bar]')
    ax.set_title('Static pressure gain (fig. 4.8)')
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize='small')
    path = os.path.join(ctx.out, 'fig4_8_static_gain.png')
    fig.savefig(path, dpi=110)
    files.append(path)
    if ctx.quick:
        freqs = [1.0, 5.0, 30.0]
        cycles = 2
    else:
        freqs = np.logspace(math.log10(0.5), math.log10(200.0), 25).tolist()
        cycles = 4
    bars = [10.0, 60.0]
    res = map_parallel(_bode_case, [(b, ctx.quick, freqs, cycles) for b in bars], ctx.jobs,
                       progress=ctx.progress, label='drive response', scheduler=ctx.scheduler)
    bode = {f'{b:g}bar': r for b, r in zip(bars, res)}
    rows = [[k, f, g, gd, ph] for k, r in bode.items()
            for f, g, gd, ph in zip(r['freq_hz'], r['gain_pa_per_a'], r['gain_db'],
                                    r['phase_deg'])]
    files.append(write_csv(os.path.join(ctx.out, 'bode.csv'),
                           ['supply', 'freq_hz', 'gain_pa_per_a', 'gain_db', 'phase_deg'], rows))
    fig, axes = figure(2, 1, (6.5, 6.0))
    for k, r in bode.items():
        axes[0].semilogx(r['freq_hz'], r['gain_db'], marker='.',
                         label=f'{k} (-3 dB {r["bandwidth_hz"]:.1f} Hz)')
        axes[1].semilogx(r['freq_hz'], r['phase_deg'], marker='.', label=k)
    axes[0].axhline(-3.0, color='0.6', ls='--', lw=0.8)
    axes[0].set_ylabel('|PA/i| [dB re low f]')
    axes[1].set_ylabel('phase [deg]')
    axes[1].set_xlabel('frequency [Hz]')
    axes[0].set_title('Current -> actuator pressure, bench set (dissolving air; figs 6.13-6.17)')
    for ax in axes:
        ax.grid(True, which='both', alpha=0.3)
        ax.legend(fontsize='small')
    path = os.path.join(ctx.out, 'fig6_13-17_bode.png')
    fig.savefig(path, dpi=110)
    files.append(path)
    pick = [0, n // 4, n // 2, 3 * n // 4, n - 1]
    t1 = table('Static actuator pressure [bar] against drive current (fig. 4.8)',
               ['case'] + [f'i={cur[i]:+.2f} A' for i in pick],
               [[name] + [fmt(static[name]['pressure_pa'][i] / 1e5, 2) for i in pick]
                for name in cases])
    t2 = table('Current -> pressure response (bench set, bias 0 A, 0.03 A sine)',
               ['supply', 'PA0 [bar]', '-3 dB bandwidth [Hz]'],
               [[k, fmt(r['pa0_pa'] / 1e5, 2), fmt(r['bandwidth_hz'], 2)]
                for k, r in bode.items()])
    ctx.text.write(t1 + '\n' + t2)
    return {'static': static, 'bode': bode,
            'files': [os.path.basename(p) for p in files]}


# ============================================================================ §5.2 power
#: Underlaps of the dissipation sweep [m] (0.1 mm App. D / §6.2 fit; 0.6 mm the §6.2 initial
#: guess) and the supply pressures [Pa] (the §5.2 estimate's 15 bar, App. D's 60 bar).
POWER_UNDERLAPS = (0.05e-3, 0.1e-3, 0.2e-3, 0.4e-3, 0.6e-3)
POWER_PRESSURES = (1.5e6, 6.0e6)


def valve_power_run(underlap: float, ps: float, *, freq: float = 2.0, duration: float = 2.0,
                    dt: float = 2e-3, settle: float = 0.2) -> dict[str, float]:
    """Drive core alone (ideal supply at ``ps`` [Pa], Appendix D otherwise, ``underlap``
    [m]): held at the centre current for ``settle`` s, then a sine current of the rated
    amplitude at ``freq`` [Hz] (spool over +-u) for ``duration`` s. Returns the mean power
    dissipated in the valve lands [W], the mean leakage (actuator -> tank) flow and the
    largest supply flow [m^3/s], and the mean actuator pressure [Pa] over the sine."""

    p = dataclasses.replace(DriveParams(), underlap=underlap, cracking_pressure=ps)
    d = Drive(p, current=0.0)
    n0 = int(round(settle / dt))
    for _ in range(n0):
        d.advance(0.0, 0.0, dt)
    w, q3, q1max, pa = [], [], 0.0, []
    for k in range(int(round(duration / dt))):
        i = p.rated_current * math.sin(2.0 * math.pi * freq * (k + 1) * dt)
        d.advance(i, 0.0, dt)
        s = d.state()
        w.append(pw.valve_dissipation(s.q1, s.q3, s.ps, s.pa, p.tank_pressure))
        q3.append(s.q3)
        pa.append(s.pa)
        q1max = max(q1max, s.q1)
    return {'dissipation_w': float(np.mean(w)), 'leakage_flow': float(np.mean(q3)),
            'max_supply_flow': q1max, 'mean_pa': float(np.mean(pa))}


def study_power(ctx: Ctx) -> dict[str, Any]:
    """§5.2, eqs 5.10-5.11: pump power per damper from the supply parameters, and the power
    the underlapped valve dissipates against the underlap (eq. 4.30), drive core alone."""
    p = DriveParams()
    eta = pw.pump_efficiency()
    est = {}
    for name, ps in (('thesis_15bar', pw.THESIS_PRESSURE), ('pilot_10bar', 1.0e6),
                     ('project_supply', p.cracking_pressure)):
        w = pw.pump_power(ps, p.pump_flow)
        est[name] = {'ps_pa': ps, 'pump_flow': p.pump_flow, 'mechanical_w': w,
                     'electrical_w': pw.electrical_power(w)}
    implied = {'mechanical': pw.pump_flow_for_power(pw.THESIS_POWER, pw.THESIS_PRESSURE),
               'electrical': pw.pump_flow_for_power(pw.THESIS_POWER * pw.MOTOR_EFFICIENCY,
                                                    pw.THESIS_PRESSURE)}
    us = POWER_UNDERLAPS[:3] if ctx.quick else POWER_UNDERLAPS
    dur = 0.5 if ctx.quick else 2.0
    sweep: dict[str, Any] = {}
    for ps in POWER_PRESSURES:
        runs = [valve_power_run(u, ps, duration=dur) for u in us]
        sweep[f'{ps / 1e5:g}bar'] = {
            'ps_pa': ps, 'underlap': list(us),
            **{k: [r[k] for r in runs] for k in runs[0]},
            'centre_bridge_flow': [pw.centre_bridge_flow(u, ps) for u in us],
            'pump_w_at_max_flow': [pw.pump_power(ps, r['max_supply_flow']) for r in runs]}
    out = {'efficiency': {'volumetric': pw.PUMP_VOLUMETRIC_EFFICIENCY,
                          'mechanical': pw.PUMP_MECHANICAL_EFFICIENCY, 'pump': eta,
                          'motor': pw.MOTOR_EFFICIENCY},
           'thesis_w': pw.THESIS_POWER, 'estimate': est, 'implied_pump_flow': implied,
           'valve': sweep}
    rows = [[k, e['ps_pa'], e['pump_flow'], e['mechanical_w'], e['electrical_w']]
            for k, e in est.items()]
    write_csv(os.path.join(ctx.out, 'power_estimate.csv'),
              ['case', 'ps_pa', 'pump_flow_m3_s', 'mechanical_w', 'electrical_w'], rows)
    write_csv(os.path.join(ctx.out, 'valve_dissipation.csv'),
              ['ps_pa', 'underlap_m', 'dissipation_w', 'leakage_flow_m3_s',
               'max_supply_flow_m3_s', 'centre_bridge_flow_m3_s', 'pump_w_at_max_flow'],
              [[s['ps_pa'], u, s['dissipation_w'][j], s['leakage_flow'][j],
                s['max_supply_flow'][j], s['centre_bridge_flow'][j],
                s['pump_w_at_max_flow'][j]]
               for s in sweep.values() for j, u in enumerate(s['underlap'])])
    fig, axes = figure(1, 2, (10.0, 3.6))
    for k, s in sweep.items():
        u_mm = 1e3 * np.asarray(s['underlap'])
        axes[0].plot(u_mm, s['dissipation_w'], 'o-', ms=3, label=f'Ps {k}')
        axes[1].plot(u_mm, 6e4 * np.asarray(s['leakage_flow']), 'o-', ms=3, label=f'Ps {k}')
    axes[1].axhline(6e4 * p.pump_flow, color='0.5', ls='--', label='App. D pump flow')
    axes[0].set_ylabel('valve dissipation [W]')
    axes[1].set_ylabel('mean leakage flow [l/min]')
    for ax in axes:
        ax.set_xlabel('underlap u [mm]')
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize='small')
    fig.suptitle('Power dissipated by the underlapped valve (sine current over +-u, 2 Hz)')
    fig.savefig(os.path.join(ctx.out, 'fig5_power_underlap.png'), dpi=110)
    ctx.text.write(table('§5.2 pump power per damper (App. D pump flow '
                         f'{p.pump_flow * 6e4:.2f} l/min, eta {eta:.3f}, motor '
                         f'{pw.MOTOR_EFFICIENCY:g})', ['case', 'Ps [bar]', 'W [W]', 'W_el [W]'],
                         [[k, fmt(e['ps_pa'] / 1e5, 3), fmt(e['mechanical_w'], 4),
                           fmt(e['electrical_w'], 4)] for k, e in est.items()]))
    ctx.text.write(table('Valve dissipation against the underlap', ['Ps', 'u [mm]', 'W [W]',
                                                                    'leak [l/min]'],
                         [[k, fmt(1e3 * u, 3), fmt(s['dissipation_w'][j], 4),
                           fmt(6e4 * s['leakage_flow'][j], 3)]
                          for k, s in sweep.items() for j, u in enumerate(s['underlap'])]))
    out['files'] = ['power_estimate.csv', 'valve_dissipation.csv', 'fig5_power_underlap.png']
    return out
