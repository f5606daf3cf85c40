"""Plots and the comparison report: files are written, content follows the inputs."""

import json
import math

import numpy as np
import pytest
from fd_bringup.analysis import plots, report

PNG_MAGIC = b'\x89PNG\r\n\x1a\n'


def _is_png(path):
    with open(path, 'rb') as fh:
        return fh.read(8) == PNG_MAGIC


def _run(scale, fs=200.0, duration=6.0, full=True):
    t = np.arange(int(fs * duration)) / fs
    s = np.sin(2 * np.pi * 1.5 * t)
    c = np.cos(2 * np.pi * 1.5 * t)
    ws = 0.01 * scale * s[:, None] * np.ones(4)
    run = {'t': t, 'cg_acc': scale * s, 'working_space': ws,
           'meta': {'controller': 'test', 'mu': 0.4, 'array': np.arange(3)}}
    if full:
        run.update({
            'working_space_rate': 0.01 * scale * 2 * np.pi * 1.5 * c[:, None] * np.ones(4),
            'tyre_force': 2500.0 + 100.0 * scale * s[:, None] * np.ones(4),
            'normal_force': np.where((s * c)[:, None] < 0, 22000.0 * np.abs(ws), 0.0),
            'friction_force': 10.0 * s[:, None] * np.ones(4),
            'pitch': 0.01 * s, 'roll': 0.005 * s,
            'hydraulic_power': np.full((t.size, 4), 25.0),
        })
    return run


def test_each_plot_writes_a_png(tmp_path):
    t = np.linspace(0.0, 2.0, 401)
    x = 0.01 * np.sin(2 * np.pi * t)
    v = 0.01 * 2 * np.pi * np.cos(2 * np.pi * t)
    x4 = np.c_[x, x, x, x]
    paths = [
        plots.plot_time_traces(tmp_path / 'a' / 'trace.png', t, {'x': x, 'y': (t, 2 * x)},
                               ylabel='x [m]'),
        plots.plot_time_traces(tmp_path / 'trace4.png', t, {'x': x4}, ylabel='x [m]'),
        plots.plot_psd_comparison(tmp_path / 'psd.png', {'r': (t, x ** 2 + 1e-3)}),
        plots.plot_phase_plane(tmp_path / 'pp.png', x, v, title='one corner'),
        plots.plot_phase_plane(tmp_path / 'pp4.png', x4, np.c_[v, v, v, v]),
        plots.plot_spring_normal_force(tmp_path / 'sn.png', t, x4, np.abs(x4) * 1e4,
                                       [22000, 22000, 19000, 19000]),
        plots.plot_transmissibility(tmp_path / 'tr.png', {'p': ([1, 2, 3], [2.0, 1.0, 0.5])},
                                    logy=True),
    ]
    for p in paths:
        assert isinstance(p, str) and _is_png(p)
    with pytest.raises(ValueError):
        plots.plot_phase_plane(tmp_path / 'bad.png', x4, v)


def test_write_report_compares_runs(tmp_path):
    runs = {'passive': _run(1.0), 'semi': _run(0.5), 'partial': _run(2.0, full=False),
            'empty': {'meta': {'note': 'no data'}}}
    out = report.write_report(tmp_path / 'rep', runs, ks=22000.0)
    assert _is_png(out['plots']['cg_acc'])
    assert _is_png(out['plots']['psd_cg_acc'])
    assert 'phase_plane_semi' in out['plots'] and 'spring_normal_force_semi' in out['plots']
    assert 'phase_plane_partial' not in out['plots']  # no rate recorded
    for p in out['plots'].values():
        assert _is_png(p)
    m = out['metrics']
    assert m['empty'] == {}
    assert m['semi']['rms_cg_acc'] == pytest.approx(0.5 / math.sqrt(2), rel=1e-3)
    pct = out['percent_change']
    # the metrics scale linearly with the input amplitude
    assert pct['semi']['rms_cg_acc'] == pytest.approx(-50.0, abs=1e-6)
    assert pct['partial']['wk_rms_cg_acc'] == pytest.approx(100.0, abs=1e-6)
    assert pct['semi']['rms_ws_rr'] == pytest.approx(-50.0, abs=1e-6)
    assert 'hydraulic_energy' not in pct['partial']

    with open(out['metrics_json'], encoding='utf-8') as fh:
        doc = json.load(fh)
    assert doc['baseline'] == 'passive'
    assert doc['runs']['passive']['meta']['array'] == [0, 1, 2]
    assert doc['runs']['semi']['metrics']['rms_cg_acc'] == pytest.approx(
        m['semi']['rms_cg_acc'])

    md = open(out['report_md'], encoding='utf-8').read()
    assert '| metric | unit | passive | semi | partial |' in md
    assert '-50.0 %' in md and '+100.0 %' in md
    assert 'empty' in md and 'no time vector' in md
    assert '![cg_acc](cg_acc.png)' in md


def test_report_without_ks_skips_force_plot(tmp_path):
    full = _run(1.0)
    run = {k: full[k] for k in ('t', 'working_space', 'normal_force', 'meta')}
    out = report.write_report(tmp_path, {'only': run})
    assert not any(k.startswith('spring_normal_force') for k in out['plots'])
    assert any('ks' in n for n in out['notes'])
    run['meta'] = {'ks': [22000.0, 22000.0, 19000.0, 19000.0]}
    out = report.write_report(tmp_path / 'b', {'only': run})
    assert 'spring_normal_force_only' in out['plots']


def test_comparison_table_text():
    mbr = {'passive': {'rms_cg_acc': 1.0, 'rms_ws_fl': 0.02, 'vdv_cg_acc': 2.0},
           'semi': {'rms_cg_acc': 0.75, 'rms_ws_fl': 0.03}}
    txt = report.comparison_table(mbr)
    lines = txt.splitlines()
    assert lines[0].split()[:4] == ['metric', 'unit', 'passive', 'semi']
    row = next(ln for ln in lines if ln.startswith('rms_cg_acc'))
    assert 'm/s^2' in row and '-25.0 %' in row
    row = next(ln for ln in lines if ln.startswith('rms_ws_fl'))
    assert '+50.0 %' in row and ' m ' in row
    row = next(ln for ln in lines if ln.startswith('vdv_cg_acc'))
    assert 'm/s^1.75' in row and 'n/a' in row
    assert report.comparison_table({}).startswith('metric')


def test_metric_units():
    assert report.metric_unit('wk_rms_cg_acc') == 'm/s^2'
    assert report.metric_unit('crest_cg_acc') == '-'
    assert report.metric_unit('min_tyre_force_rl') == 'N'
    assert report.metric_unit('rms_roll') == 'rad'
    assert report.metric_unit('hydraulic_energy_fr') == 'J'
    assert report.metric_unit('rms_jerk_cg') == 'm/s^3'


def test_the_verdict_comes_first_and_states_the_trade_off(tmp_path):
    """Linear runs: half the input amplitude halves every verdict figure (comfort, road
    holding, working space), and the report says so before the full table."""
    runs = {'passive': _run(1.0), 'semi': _run(0.5)}
    runs['passive']['meta']['static_tyre_load'] = [2500.0] * 4
    runs['semi']['meta']['static_tyre_load'] = [2500.0] * 4
    # the whole record (a whole number of periods: the RMS about the mean is exact)
    out = report.write_report(tmp_path / 'rep', runs, baseline='passive', settle=0.0)
    v = {n: report.verdict(m, runs[n]['meta']['static_tyre_load'])
         for n, m in out['metrics'].items()}
    for key in ('wk_rms_cg_acc', 'max_rms_dynamic_tyre_force', 'max_rms_ws', 'max_abs_ws',
                'max_dynamic_to_static_tyre_load'):
        assert v['semi'][key] == pytest.approx(0.5 * v['passive'][key], rel=1e-6), key
    # 100 N amplitude about 2500 N: RMS 100/sqrt(2) N over the static load
    assert v['passive']['max_dynamic_to_static_tyre_load'] == pytest.approx(
        100.0 / math.sqrt(2) / 2500.0, rel=1e-3)
    assert v['passive']['max_abs_ws'] == pytest.approx(0.01, rel=1e-3)   # peaks as |x|
    text = open(out['report_md'], encoding='utf-8').read()
    assert text.index('## Verdict') < text.index('## Comfort and handling metrics')
    assert '**semi** against passive: comfort better by 50.0 %' in text


def test_the_statistics_leave_the_start_transient_out_by_default(tmp_path):
    run = _run(1.0, full=False)
    run['cg_acc'] = np.where(run['t'] < 1.0, 100.0, run['cg_acc'])    # a start transient
    out = report.write_report(tmp_path / 'a', {'r': run})
    # 1-6 s of a 1.5 Hz unit sine: a whole number of half periods, RMS 1/sqrt(2)
    assert out['metrics']['r']['rms_cg_acc'] == pytest.approx(1 / math.sqrt(2), rel=1e-3)
    assert out['metrics']['r']['duration'] == pytest.approx(5.0, abs=0.01)
    whole = report.write_report(tmp_path / 'b', {'r': run}, settle=0.0)
    assert whole['metrics']['r']['rms_cg_acc'] > 40.0
    md = open(out['report_md'], encoding='utf-8').read()
    assert 'statistics over 1-' in md
    with pytest.raises(report.AnalysisError):
        report.write_report(tmp_path / 'c', {'r': run}, settle=-1.0)


def test_table_rows_are_the_meaningful_ones():
    m = {'a': {'duration': 5.0, 'fs': 200.0, 'max_ws_rr': 0.02, 'min_ws_rr': -0.03,
               'rms_roll': 1e-17, 'max_roll': 2e-17, 'min_roll': -2e-17, 'rms_pitch': 1e-3},
         'b': {'duration': 5.0, 'fs': 200.0, 'max_ws_rr': 0.01, 'min_ws_rr': -0.015,
               'rms_roll': 3e-18, 'max_roll': 1e-17, 'min_roll': -1e-17, 'rms_pitch': 2e-3}}
    rows, dropped = report.table_metrics(m)
    assert set(rows['a']) == {'peak_abs_ws_rr', 'rms_pitch'}
    assert rows['a']['peak_abs_ws_rr'] == 0.03 and rows['b']['peak_abs_ws_rr'] == 0.015
    assert dropped == ['peak_abs_roll', 'rms_roll']
    # a smaller peak reads as a negative change, like an RMS
    text = report.comparison_table(m)
    assert 'peak_abs_ws_rr' in text and '-50.0 %' in text and 'duration' not in text


def test_road_gains_of_a_static_gain_is_that_gain_at_every_frequency():
    fs, n = 200.0, 4000
    rng = np.random.default_rng(3)
    road = rng.standard_normal((n, 4)) * 0.01
    road[:, 1] = 0.0                                   # a corner whose pad does not move
    k = np.array([2.0, 5.0, 3.0, 0.5])
    run = {'t': np.arange(n) / fs, 'road': road, 'tyre_force': road * k}
    gains = report.road_gains(run, 'tyre_force')
    assert len(gains) == 4
    for j in (0, 2, 3):
        f, g = gains[j]
        band = (f > 0.5) & (f < 30.0)
        assert np.allclose(g[band], k[j], rtol=1e-9)
    assert np.all(np.isnan(gains[1][1]))
    one = {'t': run['t'], 'road': road[:, 0], 'tyre_force': 7.0 * road[:, 0]}
    (f, g), = report.road_gains(one, 'tyre_force')
    assert np.allclose(g[f > 0.5], 7.0, rtol=1e-9)
    assert report.road_gains({'t': run['t'], 'road': np.zeros((n, 4)),
                              'tyre_force': road}, 'tyre_force') == []


def test_viscous_force_is_minus_c_times_the_rate():
    v = np.array([[0.1, -0.2, 0.3, 0.0]])
    run = {'working_space_rate': v, 'meta': {'c_viscous': [400.0, 400.0, 160.0, 160.0]}}
    assert np.allclose(report._viscous_force(run), [[-40.0, 80.0, -48.0, 0.0]])
    run['meta'] = {'c_viscous': 1000.0}
    assert np.allclose(report._viscous_force(run), -1000.0 * v)
    assert report._viscous_force({'working_space_rate': v, 'meta': {}}) is None


def test_report_draws_spectra_transmissibility_and_force_loops(tmp_path):
    run = _run(1.0)
    t = run['t']
    rng = np.random.default_rng(1)
    run['road'] = 0.01 * rng.standard_normal((t.size, 4))
    run['corner_acc'] = 30.0 * run['road']
    run['meta']['c_viscous'] = [400.0] * 4
    out = report.write_report(tmp_path, {'passive': run})
    for key in ('psd_cg_acc', 'transmissibility_body', 'transmissibility_tyre_force',
                'force_velocity_passive', 'damper_force'):
        assert _is_png(out['plots'][key]), key
    with pytest.raises(report.AnalysisError):
        plots.plot_psd_loglog(tmp_path / 'x.png', {}, fmin=30.0, fmax=0.5)


def test_transmissibility_is_left_out_where_the_road_carries_no_power():
    from scipy import signal as sps
    fs, n = 200.0, 8000
    rng = np.random.default_rng(5)
    b, a = sps.butter(8, 25.0, fs=fs)                 # a road band-limited to 25 Hz
    road = sps.lfilter(b, a, rng.standard_normal(n))
    run = {'t': np.arange(n) / fs, 'road': road, 'tyre_force': 3.0 * road}
    (f, g), = report.road_gains(run, 'tyre_force')
    assert np.allclose(g[(f > 0.5) & (f < 20.0)], 3.0, rtol=1e-6)
    assert np.all(np.isnan(g[f > 60.0]))


def test_an_angle_that_stays_zero_is_not_plotted(tmp_path):
    run = _run(1.0)
    run['roll'] = np.full_like(run['t'], 1e-17)
    out = report.write_report(tmp_path, {'r': run})
    assert 'roll' not in out['plots'] and 'pitch' in out['plots']
    assert any('roll stays below' in n for n in out['notes'])
    md = open(out['report_md'], encoding='utf-8').read()
    assert '|working space|' not in md
