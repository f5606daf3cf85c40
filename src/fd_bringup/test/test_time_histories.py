"""``thesis-time-histories`` (figs 5.7-5.10, 5.13-5.16, 7.9-7.12): the smoothness measures on
analytic signals, the study's layout and the report items that check the thesis's
statements about the traces."""

import io
import json
import math

import numpy as np
import pytest
from fd_bringup.studies import catalog as studies
from fd_bringup.studies import thesis_report as tr
from fd_bringup.studies import time_histories as sth

F = 1.5


def _t(periods=3, rate=1000.0, f=F):
    return np.arange(int(round(periods / f * rate))) / rate


# ============================================================================ measures
def test_a_sine_has_unit_indices_and_its_known_jerk_rms():
    t = _t()
    a = 2.0
    x = 0.3 + a * np.sin(2 * math.pi * F * t)
    w = 2 * math.pi * F
    # rms jerk of a sine of amplitude a: a w / sqrt(2)
    jerk = np.gradient(x, t)
    assert float(np.sqrt(np.mean(jerk ** 2))) == pytest.approx(a * w / math.sqrt(2), rel=1e-3)
    assert sth.jerk_index(x, t, F) == pytest.approx(1.0, rel=1e-3)
    assert sth.peak_rate_index(x, t, F) == pytest.approx(1.0, rel=1e-3)
    assert sth.hf_share(x, t) < 1e-6
    assert sth.step_share(x, t, F) == 0.0
    rise, fall = sth.rise_fall_index(x, t, F)
    assert rise == pytest.approx(1.0, rel=1e-3) and fall == pytest.approx(1.0, rel=1e-3)


def test_a_harmonic_adds_k_squared_to_the_jerk_index_and_shows_above_the_cut():
    t = _t()
    w = 2 * math.pi * F
    e = 0.1
    x = np.sin(w * t) + e * np.sin(5 * w * t)       # 7.5 Hz: above the 5 Hz cut
    assert sth.jerk_index(x, t, F) == pytest.approx(math.sqrt((1 + 25 * e ** 2) / (1 + e ** 2)),
                                                    rel=1e-3)
    assert sth.hf_share(x, t) == pytest.approx(e / math.sqrt(1 + e ** 2), rel=1e-3)


def test_a_step_has_a_large_max_rate_and_a_rising_not_falling_edge():
    t = _t()
    x = np.where(t >= t[len(t) // 2], 1.0, 0.0)
    d = 1.0 / (t[1] - t[0])
    # the centred gradient spreads the unit jump over two samples: 0.5 / dt
    assert sth.peak_rate_index(x, t, F) == pytest.approx(0.5 * d / (2 * math.pi * F * 0.5))
    assert sth.peak_rate_index(x, t, F) > 50
    rise, fall = sth.rise_fall_index(x, t, F)
    assert rise > 50 and fall == pytest.approx(0.0, abs=1e-9)
    assert 0 < sth.step_share(x, t, F) < 0.01
    assert sth.floor_share(x, t, F) == pytest.approx(0.5, abs=1e-3)


def test_a_rectified_sine_sits_at_its_floor_half_the_time():
    t = _t()
    x = np.maximum(np.sin(2 * math.pi * F * t), 0.0)
    assert sth.floor_share(x, t, F) == pytest.approx(0.5, abs=0.01)
    assert sth.floor_share(np.sin(2 * math.pi * F * t), t, F) < 0.02


# ============================================================================ study + report
@pytest.fixture(scope='module')
def results(tmp_path_factory):
    tmp = tmp_path_factory.mktemp('th')
    out = {}
    for n in ('thesis-time-histories', 'thesis-transmissibility'):
        text = io.StringIO()
        out[n] = studies.run_study(n, out=str(tmp / n), jobs=1, quick=True, progress=False,
                                   text=text)
        assert text.getvalue().strip()
        json.dumps(out[n], allow_nan=False)
    return out, tmp


def test_registered_and_in_the_thesis_run():
    assert 'thesis-time-histories' in studies.STUDIES
    assert 'thesis-time-histories' in tr.SUBSTUDIES


def test_layout_and_files(results):
    res, tmp = results
    d = res['thesis-time-histories']
    assert set(d['normal_force']) == {'b=2.5,z1=0,z2=0', 'b=2.5,z1=0.2,z2=0',
                                      'b=2.5,z1=0,z2=0.2', 'b=2.5,z1=0.2,z2=0.2'}
    assert set(d['random']) == {'passive', 'b=2.5,z1=0,z2=0'}
    assert set(d['full_car']) == {'road', 'roll'}
    for name in d['files']:
        assert (tmp / 'thesis-time-histories' / name).exists()
    assert d['freq_hz'] == sth.TREND_FREQ and d['hf_cut_hz'] == sth.HF_CUT


def test_report_lists_the_three_items_as_checked(results):
    res, tmp = results
    findings = tr.evaluate(res)
    mine = [f for f in findings if f.check in (tr.c57_10, tr.c513_16, tr.c79_12)]
    assert len(mine) == 3
    for f in mine:
        assert not f.reason
        assert 'check failed' not in f.detail, (f.items, f.detail)
        assert f.status in (tr.HOLDS, tr.FAILS)
    items = {i for f in mine for i in f.items}
    assert items == set(tr.expand('Figure 5.7-5.10') + tr.expand('Figure 5.13-5.16')
                        + tr.expand('Figure 7.9-7.12'))
    path = tr.write_report(str(tmp / 'r.md'), findings, {'x': 1.0}, True)
    text = open(path, encoding='utf-8').read()
    assert 'fig5_7-10_normal_force.png' in text and 'fig7_9-12_time_histories.png' in text
    assert tr._TIME not in text
