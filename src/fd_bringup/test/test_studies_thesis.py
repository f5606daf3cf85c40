"""Chapter 3, 4 and 6 studies and the thesis report: JSON layout on the --quick variants,
physics of the passive four-poster car against its own matrices, and the report's coverage of
every table and figure of chapters 3-7."""

import io
import json
import math
import os

import numpy as np
import pytest
from fd_bringup.batch import engine as batch
from fd_bringup.studies import car_tests as ct
from fd_bringup.studies import catalog as studies
from fd_bringup.studies import four_poster as fp
from fd_bringup.studies import sliding_mode as sm
from fd_bringup.studies import thesis_report as tr

THESIS = '/work/shared/thesis/friction-damper-thesis.txt'


def _run(name, tmp_path):
    text = io.StringIO()
    res = studies.run_study(name, out=str(tmp_path / name), jobs=2, quick=True,
                            progress=False, text=text)
    assert text.getvalue().strip()
    json.dumps(res, allow_nan=False)
    return res


@pytest.fixture(scope='module')
def quick_results(tmp_path_factory):
    tmp = tmp_path_factory.mktemp('thesis')
    return {n: _run(n, tmp) for n in ('thesis-four-poster', 'thesis-car-tests',
                                      'thesis-sliding-mode')}, tmp


def test_registered():
    for name in ('thesis-four-poster', 'thesis-sliding-mode', 'thesis-car-tests', 'thesis'):
        assert name in studies.STUDIES
    assert set(tr.SUBSTUDIES) <= set(studies.STUDIES)


def test_four_poster_layout(quick_results):
    res = quick_results[0]['thesis-four-poster']
    groups = ['single_3mm', 'single_5mm', 'single_7mm', 'bounce', 'pitch'] + \
        [f'roll_{a * 1e3:g}mm' for a in fp.ROLL_AMPS] + [f'c_{c:g}' for c in fp.C_VALUES]
    assert set(groups) <= set(res)
    for g in groups:
        n = len(res[g]['freq_hz'])
        for k in ('rr_body_wheel', 'rr_wheel_road', 'rr_body_road', 'rr_ws_road', 'roll',
                  'pitch', 'thd_body'):
            assert len(res[g][k]) == n and all(math.isfinite(v) and v >= 0 for v in res[g][k])
    assert len(res['model_modes']['freq_hz']) == 7
    assert all((quick_results[1] / 'thesis-four-poster' / f).exists() for f in res['files'])


def test_car_tests_layout(quick_results):
    res = quick_results[0]['thesis-car-tests']
    assert set(res['cases']) == set(ct.CAR_CASES)
    assert set(res['sensitivity']) == set(ct.SENS_CASES) | {'nominal'}
    for c in list(res['cases'].values()) + list(res['sensitivity'].values()):
        assert all(math.isfinite(v) for v in c['body_wheel'])
    assert set(res['white_noise']) >= {'passive', 'X'}
    for b in res['offset_bump'].values():
        assert b['passive']['max_acc'] > 0 > b['passive']['min_acc']


def test_sliding_mode_layout(quick_results):
    res = quick_results[0]['thesis-sliding-mode']
    for k in ('free_1dof_passive', 'free_1dof_smc', 'forced_1dof_passive', 'forced_1dof_smc',
              'free_2dof_passive', 'free_2dof_smc', 'ft_2dof_passive', 'ft_2dof_force_tracking',
              'ft_2dof_lyapunov'):
        assert k in res and 'switch_rate' in res[k]
    # the passive runs never switch; the free response starts at x(0) = 0.2 m
    assert res['free_1dof_passive']['switch_rate'] == 0.0
    assert res['free_1dof_passive']['on_fraction'] == 0.0


def test_step_input_is_the_initial_condition(tmp_path):
    """The free response of §4.4 as a base held at -x0: the passive 1-DOF relative motion is
    x0 e^(-zeta w t) (cos wd t + zeta w / wd sin wd t)."""
    path = sm._step_csv(str(tmp_path / 'step.csv'), 0.2)
    road = {'mode': 'csv', 'csv_path': path, 'csv_kind': 'time', 'pattern': 'single',
            'single_corner': 'rr', 'enforce_limits': False}
    v, ov = sm._smc_ov('one_dof', None, road)
    run = batch.simulate(batch.load('quarter_car_random_50', v, ov, duration=1.0))
    t = np.asarray(run['t'])
    m, k, zeta = 165.0, 12000.0, 0.25
    w = math.sqrt(k / m)
    wd = w * math.sqrt(1 - zeta ** 2)
    x = 0.2 * np.exp(-zeta * w * t) * (np.cos(wd * t) + zeta * w / wd * np.sin(wd * t))
    # (the plant's output of step 0 precedes the first road sample, so it starts at sample 1)
    ws = np.asarray(run['working_space'])[1:, fp.RR]
    assert np.max(np.abs(ws - x[1:])) < 1e-3 * 0.2


def _passive_single(f, amp=0.003, pattern='single'):
    job = fp.car_sine_job(f, pattern, amp, 'passive', 2.0, 3, 1.0)
    run = batch.simulate(batch.load(job.scenario, job.variant, job.overrides,
                                    duration=job.duration))
    return fp.red_car(run, **job.reduce_args)


def test_wheel_hop_peak_at_model_frequency():
    """Single-wheel shaking: the RR wheel acceleration ratio is larger at the rear axle's
    wheel-hop frequency (from M and K) than well below or above it."""
    mm = fp.model_frequencies()
    fh = [f for f, d in zip(mm['freq_hz'], mm['dominant']) if d == 'axle_bounce'][0]
    r = [_passive_single(f)['rr']['wheel_road'] for f in (0.6 * fh, fh, min(1.5 * fh, 24.0))]
    assert r[1] > r[0] and r[1] > r[2]


def test_body_peak_at_model_body_frequency():
    """Bounce input: the RR body/road acceleration ratio at the most responsive body mode
    (bounce, roll or pitch, from M and K) exceeds its value 25 % below and above it."""
    mm = fp.model_frequencies()
    fb = [f for f, d in zip(mm['freq_hz'], mm['dominant']) if d in ('bounce', 'pitch', 'roll')]
    assert len(fb) == 3
    resp = {f: _passive_single(f, pattern='bounce')['rr']['body_road'] for f in fb}
    fm = max(resp, key=resp.get)
    for g in (0.75 * fm, 1.25 * fm):
        assert resp[fm] > _passive_single(g, pattern='bounce')['rr']['body_road']


def test_passive_linearity_3_5_7mm():
    """The passive model is linear: responses scale with the input amplitude."""
    rs = [_passive_single(3.0, a) for a in fp.FP_AMPS]
    ratios = [r['rr']['body_wheel'] for r in rs]
    assert max(ratios) - min(ratios) < 1e-3 * ratios[0]
    for a, r in zip(fp.FP_AMPS, rs):
        assert r['rr']['ws_rms'] / rs[0]['rr']['ws_rms'] == pytest.approx(a / fp.FP_AMPS[0],
                                                                          rel=1e-3)


def test_helpers_on_known_signals():
    t = np.linspace(0.0, 2.0, 2001)
    assert fp.harmonic_content(np.sin(2 * np.pi * 3 * t), t, 3.0) < 1e-9
    x = np.sin(2 * np.pi * 3 * t) + 0.1 * np.sin(2 * np.pi * 9 * t)
    assert fp.harmonic_content(x, t, 3.0) == pytest.approx(0.1, rel=1e-6)
    assert fp.local_maxima([1, 2, 3, 4, 5], [0, 2, 1, 3, 0]) == [2.0, 4.0]
    decay = np.exp(-t) * np.cos(2 * np.pi * 2 * t)
    # extrema at t_k = (k pi - atan(1/(4 pi)))/(4 pi), k = 1..8 inside (0, 2), all above
    # e^-2 = 0.135 > 10 % of the peak; with the first swing (from the peak at t = 0) nine
    # half-oscillations (the 2 Hz signal passes the 30 Hz low-pass unchanged)
    assert ct.count_oscillations(decay, 1e-3) == 9
    assert ct.count_oscillations(decay, 1e-3, 0.3) == 5    # e^-t_k > 0.3: t_k < 1.20


def test_rig_inputs(tmp_path):
    path = ct.white_noise_csv(str(tmp_path / 'n.csv'), 20.0)
    z = np.loadtxt(path, delimiter=',', skiprows=1)
    assert np.sqrt(np.mean(z[:, 1] ** 2)) == pytest.approx(ct.WHITE_NOISE_RMS, rel=1e-6)
    spec = np.abs(np.fft.rfft(z[:, 1])) ** 2
    f = np.fft.rfftfreq(len(z), z[1, 0] - z[0, 0])
    # 2nd-order low-pass at 25 Hz: the band 100-200 Hz carries far less than 0-25 Hz
    assert spec[(f > 100) & (f < 200)].mean() < 0.01 * spec[f < 25].mean()
    b = np.loadtxt(ct.offset_bump_csv(str(tmp_path / 'b.csv'), 0.2), delimiter=',',
                   skiprows=1)
    assert b[:, 1].min() >= 0.0 and b[:, 1].max() < ct.OFFSET_BUMP_HEIGHT


# ============================================================================ report
CHAPTER_MAX = {3: 16, 4: 30, 5: 33, 6: 45, 7: 16}
TABLES = {'Table 3.1', 'Table 5.1', 'Table 5.2', 'Table 5.3', 'Table 7.1', 'Table 7.2'}


def _catalogued():
    return {i for f in tr.catalogue() for i in f.items}


def test_catalogue_lists_every_item():
    want = {f'Figure {c}.{i}' for c, n in CHAPTER_MAX.items() for i in range(1, n + 1)} | TABLES
    assert want <= _catalogued()


@pytest.mark.skipif(not os.path.exists(THESIS), reason='thesis text not available')
def test_catalogue_covers_the_thesis_text():
    with open(THESIS, encoding='utf-8') as fh:
        items = tr.thesis_items(fh.read())
    assert {'Figure 3.4', 'Figure 6.45', 'Table 7.2', 'Figure 4.23'} <= items
    assert items <= _catalogued()


def test_checked_findings_name_their_modelling_choice():
    for f in tr.catalogue():
        assert f.quote and f.section.startswith('§')
        if f.check is not None and not f.reason:
            assert f.depends, f.items


def test_report_marks_every_finding(quick_results, tmp_path):
    res, _ = quick_results
    findings = tr.evaluate(res)
    by = {f.items: f for f in findings}
    # the chapter 3, 4 and 6 checks run on these results (the others lack their studies)
    for f in findings:
        ch = f.items[0].split()[1][0]
        if ch in '36' and f.check is not None and 'drive-response' not in f.quote:
            assert 'check failed' not in f.detail, (f.items, f.detail)
        assert f.status in (tr.HOLDS, tr.FAILS, tr.UNCHECKED, tr.NONE)
    assert by[('Figure 3.6',)].status == tr.HOLDS       # the passive model is linear
    path = tr.write_report(str(tmp_path / 'r.md'), findings, {'x': 1.0}, True)
    text = open(path, encoding='utf-8').read()
    for item in _catalogued():
        assert item in text
    assert text.count('**') >= 2 * len(findings)
    assert '## Ambiguities' in text
