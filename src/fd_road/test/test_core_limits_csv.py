"""Rig limits and CSV profile playback."""

from __future__ import annotations

import math

import numpy as np
import pytest
from fd_common.schema import FdError
from fd_road.core import THESIS_CH7_ROAD, RoadError, RoadModel, RoadParams, load_profile

# ----------------------------------------------------------------------------- limits


def test_displacement_clipped_with_one_warning():
    m = RoadModel(RoadParams(mode='four_poster', pattern='bounce', amplitude=0.2,
                             frequency=1.0))
    t = np.linspace(0.0, 2.0, 2001)
    z, zd = m.sample_many(t)
    assert math.isclose(np.abs(z).max(), 0.125)
    clipped = np.abs(z) >= 0.125
    assert np.any(clipped) and np.all(zd[clipped] == 0.0)
    z1, zd1 = m.sample(0.25)
    assert np.all(z1 == 0.125) and np.all(zd1 == 0.0)
    m.sample(1.25)
    assert len(m.warnings) == 1 and '0.125' in m.warnings[0]
    assert m.take_new_warnings() == m.warnings
    assert m.take_new_warnings() == []


def test_displacement_not_clipped_when_limits_off():
    m = RoadModel(RoadParams(mode='four_poster', amplitude=0.2, frequency=1.0,
                             enforce_limits=False))
    z, _ = m.sample(0.25)
    assert math.isclose(z[3], 0.2)
    m.sample(1.25)
    assert len(m.warnings) == 1


def test_random_lines_above_rig_limit():
    p = RoadParams(mode='iso8608', iso_harmonics=200, limit_frequency=10.0)
    m = RoadModel(p)
    assert m.lines is not None and m.lines.frequency.max() <= 10.0
    assert len(m.warnings) == 1 and 'dropped' in m.warnings[0]
    m2 = RoadModel(RoadParams(mode='iso8608', iso_harmonics=200, limit_frequency=10.0,
                              enforce_limits=False))
    assert m2.lines is not None and m2.lines.frequency.max() > 10.0
    assert len(m2.warnings) == 1
    # chapter 7's pseudo-random road ends exactly at the 25 Hz limit: nothing dropped
    m3 = RoadModel(RoadParams(mode='pseudo_random', **THESIS_CH7_ROAD))
    assert m3.warnings == [] and m3.lines is not None and m3.lines.frequency.size == 100


# ----------------------------------------------------------------------------- csv


def _write(tmp_path, text: str, name: str = 'p.csv') -> str:
    path = tmp_path / name
    path.write_text(text)
    return str(path)


def test_time_csv_per_wheel(tmp_path):
    path = _write(tmp_path, '# test profile\nt,z_fl,z_fr,z_rl,z_rr\n'
                            '0,0,0,0,0\n1,0.01,0.02,0.03,0.04\n3,0.01,0,-0.01,0.08\n')
    m = RoadModel(RoadParams(mode='csv', csv_path=path))
    z, zd = m.sample(1.0)
    np.testing.assert_allclose(z, [0.01, 0.02, 0.03, 0.04])
    z, zd = m.sample(2.0)
    np.testing.assert_allclose(z, [0.01, 0.01, 0.01, 0.06], atol=1e-15)
    np.testing.assert_allclose(zd, [0.0, -0.01, -0.02, 0.02], atol=1e-15)
    z, zd = m.sample(0.5)
    np.testing.assert_allclose(zd, [0.01, 0.02, 0.03, 0.04])
    z, zd = m.sample(10.0)  # held after the end
    np.testing.assert_allclose(z, [0.01, 0.0, -0.01, 0.08])
    assert np.all(zd == 0.0)
    z, zd = m.sample(-1.0)
    assert np.all(z == 0.0) and np.all(zd == 0.0)
    t = np.linspace(-0.5, 3.5, 81)
    zz, zzd = m.sample_many(t)
    for i, ti in enumerate(t):
        a, b = m.sample(float(ti))
        np.testing.assert_allclose(a, zz[i], atol=1e-15)
        np.testing.assert_allclose(b, zzd[i], atol=1e-15)


def test_time_csv_single_column_follows_pattern(tmp_path):
    path = _write(tmp_path, '0, 0\n1, 0.01\n2, 0\n')
    m = RoadModel(RoadParams(mode='csv', csv_path=path, pattern='pitch'))
    z, zd = m.sample(0.5)
    np.testing.assert_allclose(z, [0.005, 0.005, -0.005, -0.005])
    np.testing.assert_allclose(zd, [0.01, 0.01, -0.01, -0.01])


def test_distance_csv_two_tracks_rear_delayed(tmp_path):
    s = np.linspace(-10.0, 100.0, 1101)
    rows = '\n'.join(f'{x},{0.01 * math.sin(0.3 * x)},{0.01 * math.cos(0.2 * x)}' for x in s)
    path = _write(tmp_path, rows)
    v, wb = 8.0, 2.4
    m = RoadModel(RoadParams(mode='csv', csv_kind='distance', csv_path=path, speed=v,
                             wheelbase=wb))
    T = wb / v
    t = np.linspace(0.0, 10.0, 501)
    z, zd = m.sample_many(t)
    prof = load_profile(path)
    zl, sl = prof.many(v * t)
    np.testing.assert_allclose(z[:, :2], zl, atol=1e-15)
    np.testing.assert_allclose(zd[:, :2], v * sl, atol=1e-15)
    tz, _ = m.sample_many(t + T)
    np.testing.assert_allclose(tz[:, 2:], z[:, :2], atol=1e-15)
    # the interpolant slope approximates the true derivative of the sampled profile
    dz_true = 0.01 * 0.3 * np.cos(0.3 * v * t) * v
    assert np.max(np.abs(zd[:, 0] - dz_true)) < 0.02 * np.max(np.abs(dz_true))


@pytest.mark.parametrize('text, words', [
    ('0,0\n1,x\n', 'not numeric'),
    ('0,0\n1,0,0\n', 'columns'),
    ('0,0,0,0\n1,0,0,0\n', 'columns'),
    ('0,0\n', 'at least 2'),
    ('0,0\n0,1\n', 'increasing'),
    ('0,0\n1,nan\n', 'non-finite'),
    ('', 'at least 2'),
])
def test_malformed_csv_is_a_road_error(tmp_path, text, words):
    path = _write(tmp_path, text)
    with pytest.raises(RoadError) as e:
        RoadModel(RoadParams(mode='csv', csv_path=path))
    msg = str(e.value)
    assert words in msg and '\n' not in msg
    assert isinstance(e.value, FdError)


def test_missing_csv_is_a_road_error(tmp_path):
    with pytest.raises(RoadError) as e:
        RoadModel(RoadParams(mode='csv', csv_path=str(tmp_path / 'nope.csv')))
    assert 'nope.csv' in str(e.value) and '\n' not in str(e.value)


def test_time_csv_refuses_three_columns(tmp_path):
    path = _write(tmp_path, '0,0,0\n1,0,0\n')
    with pytest.raises(RoadError):
        RoadModel(RoadParams(mode='csv', csv_path=path))
    RoadModel(RoadParams(mode='csv', csv_path=path, csv_kind='distance'))
