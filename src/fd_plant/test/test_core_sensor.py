"""Working-space sensor: quantisation, sample-and-hold, noise, determinism, faults."""

import numpy as np
import pytest
from fd_common.schema import ParameterError
from fd_plant.core import SensorParams, WorkingSpaceSensor

ON = SensorParams(enabled=True)


def test_ideal_sensor_passes_through():
    s = WorkingSpaceSensor()
    x = np.array([0.01234567, -0.2, 0.0, 1e-9])
    for t in (0.0, 0.001, 0.0015):
        meas, valid = s.measure(t, x * (1 + t))
        np.testing.assert_array_equal(meas, x * (1 + t))
        assert valid.all()


def test_quantisation_step_and_clipping():
    s = WorkingSpaceSensor(SensorParams(enabled=True, sample_rate=0.0))
    lsb = 0.1 / 4096
    assert ON.lsb == pytest.approx(lsb)
    x = np.array([0.0123456, -0.0007, 0.2, -0.2])
    meas, _ = s.measure(0.0, x)
    codes = meas / lsb
    np.testing.assert_allclose(codes, np.round(codes), atol=1e-9)
    assert np.all(np.abs(meas[:2] - x[:2]) <= lsb / 2 + 1e-15)
    assert meas[2] == pytest.approx(0.05 - lsb) and meas[3] == pytest.approx(-0.05)


def test_sample_and_hold_at_100_hz():
    s = WorkingSpaceSensor(ON)
    dt = 1e-3
    values = []
    for k in range(35):
        meas, _ = s.measure(k * dt, np.full(4, 1e-3 * k))   # a ramp, 1 mm per ms
        values.append(meas[0])
    values = np.array(values)
    # New samples at k = 0, 10, 20, 30 only; held in between.
    changes = np.flatnonzero(np.diff(values)) + 1
    assert list(changes) == [10, 20, 30]
    assert values[15] == pytest.approx(0.010, abs=ON.lsb)


def test_noise_statistics_and_determinism():
    p = SensorParams(enabled=True, noise_std=5e-4, sample_rate=0.0)
    a = WorkingSpaceSensor(p, seed=11)
    b = WorkingSpaceSensor(p, seed=11)
    c = WorkingSpaceSensor(p, seed=12)
    ra = np.array([a.measure(k, np.zeros(4))[0] for k in range(4000)])
    rb = np.array([b.measure(k, np.zeros(4))[0] for k in range(4000)])
    rc = np.array([c.measure(k, np.zeros(4))[0] for k in range(4000)])
    np.testing.assert_array_equal(ra, rb)
    assert not np.array_equal(ra, rc)
    assert ra.std() == pytest.approx(5e-4, rel=0.05)   # 16000 samples: ~1 % sampling error
    assert abs(ra.mean()) < 3 * 5e-4 / np.sqrt(ra.size) + ON.lsb
    a.reset()
    np.testing.assert_array_equal(a.measure(0, np.zeros(4))[0], ra[0])


def test_faults():
    s = WorkingSpaceSensor()
    x = np.array([0.01, 0.02, 0.03, 0.04])
    s.measure(0.0, x)
    s.set_bias(0, 0.005)
    s.set_freeze(1)
    s.set_dropout(2)
    s.set_noise_burst(3, 1e-3)
    meas, valid = s.measure(0.1, 2 * x)
    assert meas[0] == pytest.approx(0.025)
    assert meas[1] == pytest.approx(0.02) and valid[1]          # frozen: held, valid
    assert meas[2] == pytest.approx(0.03) and not valid[2]      # dropout: held, invalid
    assert meas[3] != 0.08 and abs(meas[3] - 0.08) < 6e-3       # noisy
    s.clear_faults()
    meas, valid = s.measure(0.2, 2 * x)
    np.testing.assert_allclose(meas, 2 * x)
    assert valid.all()
    with pytest.raises(ParameterError):
        s.set_noise_burst(0, -1.0)
    with pytest.raises(ParameterError):
        WorkingSpaceSensor(SensorParams(full_scale=0.0))
