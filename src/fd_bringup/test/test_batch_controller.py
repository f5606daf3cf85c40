"""The batch engine's compiled controller against its Python controller (the controller node's
core, once per period): the same run bit for bit, on the bench scenarios and on the options
that take either compiled path (many controller periods in one compiled call,
``batch_kernel.run_periods``, or one compiled sample per period). No timing assertions."""

import numpy as np
import pytest
from fd_bringup.batch import engine as batch
from fd_bringup.batch import kernel as batch_kernel
from fd_drive.core import friction

SHORT = 0.4   # s of simulated time per run


def _load(name, variant=None, overrides=None, duration=SHORT):
    return batch.load(name, variant, overrides, duration=duration)


def _assert_same(a, b):
    assert a.keys() == b.keys()
    for key, v in a.items():
        if key != 'meta':
            assert np.asarray(v).tobytes() == np.asarray(b[key]).tobytes(), key


def _counting(monkeypatch):
    calls = []
    real = batch_kernel.run_periods

    def run_periods(*a):
        calls.append(a[0])
        return real(*a)
    monkeypatch.setattr(batch_kernel, 'run_periods', run_periods)
    return calls


@pytest.mark.parametrize('name, variant, overrides, kw, periods', [
    ('full_car_random_50', None, None, {}, True),
    ('quarter_car_random_50', None, None, {}, True),
    ('quarter_car_random_50', None, None, {'record_every': 3, 'all_drives': True}, True),
    ('quarter_car_bump_20', 'passive', None, {}, True),
    ('full_car_bump_rr_20', None, {'controller': {'law': 'relay_smc',
                                                  'velocity_filter': 'butterworth2'}}, {},
     True),
    ('full_car_random_50', None, {'controller': {'law': 'anti_roll_pitch',
                                                 'dither_amplitude': 0.05,
                                                 'dead_band_x': 0.001}}, {}, True),
    ('quarter_car_random_50', None, {'controller': {'law': 'force_tracking_smc'}}, {}, True),
    ('full_car_random_50', None, {'controller': {'law': 'lyapunov_force_tracking',
                                                 'use_inverse_map': False}}, {}, True),
    ('full_car_random_50', None, {'/rl/drive': {'fault.stuck': True,
                                                'fault.stuck_position': 0.3}}, {}, True),
    ('full_car_roll_sine_2cm', None,
     {'plant': {'sensor.enabled': True, 'sensor.noise_std': 2e-4}}, {'record_every': 2},
     False),
    ('full_car_random_50', None, {'plant': {'fault.ws_dropout': [0.0, 1.0, 0.0, 0.0]}},
     {}, False),
    ('full_car_random_50', None, {'controller': {'law': 'skyhook_continuous'}}, {}, False),
    ('full_car_random_50', None, {'controller': {'law': 'groundhook_on_off'}}, {}, False),
    ('quarter_car_random_50', None, {'controller': {'law': 'spring_friction_switching'}}, {},
     False),
    ('full_car_random_50', None, {'controller': {'signal_chain': 'thesis'}}, {}, False),
    ('full_car_random_50', None, {'controller': {'velocity_source': 'plant'}}, {}, False),
])
def test_compiled_controller_equals_the_python_controller(monkeypatch, name, variant,
                                                          overrides, kw, periods):
    scn = _load(name, variant, overrides)
    calls = _counting(monkeypatch)
    c = batch.simulate(scn, controller='compiled', **kw)
    assert bool(calls) == periods
    p = batch.simulate(scn, controller='python', **kw)
    assert c['meta']['loop'] == p['meta']['loop'] == 'compiled'
    _assert_same(c, p)
    _assert_same(c, batch.simulate(scn, fast=False, **kw))


def test_small_history_buffers_grow_inside_the_controller_loop(monkeypatch):
    scn = _load('full_car_random_50', duration=0.2)
    ref = batch.simulate(scn, controller='python')
    monkeypatch.setattr(friction, '_MIN_CAPACITY', 16)
    monkeypatch.setattr(friction, '_MAX_PREALLOC', 16)
    calls = _counting(monkeypatch)
    _assert_same(ref, batch.simulate(scn, controller='compiled'))
    assert len(calls) > 1


def test_progress_from_the_controller_loop():
    seen = []
    batch.simulate(_load('full_car_random_50', duration=1.2), progress=seen.append,
                   controller='compiled')
    assert seen == [0.0, 250 / 600, 500 / 600]


def test_controller_option_is_checked():
    with pytest.raises(batch.BatchError):
        batch.simulate(_load('quarter_car_random_50', duration=0.02), controller='numba')
