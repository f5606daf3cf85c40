"""The batch engine's compiled step loop against its Python step loop (the cores stepped one
exchange step at a time, as the nodes step them): bit for bit, on the bench scenarios and on
the options the compiled loop covers; and its Python fallback (numba disabled) against the
compiled code. No timing assertions."""

import json
import os
import subprocess
import sys

import numpy as np
import pytest
from fd_bringup.batch import engine as batch
from fd_drive.core import friction

SHORT = 0.4   # s of simulated time per run


def _load(name, variant=None, overrides=None, duration=SHORT):
    return batch.load(name, variant, overrides, duration=duration)


def _assert_same(a, b):
    assert a.keys() == b.keys()
    for key, v in a.items():
        if key != 'meta':
            assert np.array_equal(v, b[key], equal_nan=True), key


def _both(scn, **kw):
    c = batch.simulate(scn, **kw)
    p = batch.simulate(scn, fast=False, **kw)
    assert c['meta']['loop'] == 'compiled'
    assert p['meta']['loop'] == 'python'
    _assert_same(c, p)
    return c


@pytest.mark.parametrize('name', ['full_car_random_50', 'quarter_car_random_50'])
def test_bench_scenarios_take_the_compiled_loop_and_equal_the_python_loop(name):
    run = _both(_load(name))
    assert np.all(np.isfinite(run['friction_force']))
    assert np.any(run['friction_force'] != 0.0)


@pytest.mark.parametrize('name, variant, overrides, kw', [
    ('quarter_car_random_50', None, None, {'record_every': 3, 'all_drives': True}),
    ('quarter_car_bump_20', 'passive', None, {}),
    ('full_car_bump_rr_20', None, {'plant': {'full_car.substeps': 2}}, {}),
    ('full_car_roll_sine_2cm', None,
     {'plant': {'sensor.enabled': True, 'sensor.noise_std': 2e-4}}, {'record_every': 2}),
    ('full_car_random_50', None, {'controller': {'law': 'skyhook_on_off'}}, {}),
    ('quarter_car_random_50', None, {'controller': {'law': 'force_tracking_smc'}}, {}),
    ('full_car_random_50', None, {'controller': {'signal_chain': 'thesis'}}, {}),
    ('quarter_car_random_50', None, {'controller': {'velocity_source': 'plant'}}, {}),
    ('car_rr_sine_7mm', 'lubricated', {'drive': {'friction_model': 'stribeck', 'v_eps': 0.01,
                                                 'bulk_model': 'dissolving_air'}}, {}),
])
def test_compiled_loop_equals_the_python_loop(name, variant, overrides, kw):
    _both(_load(name, variant, overrides), **kw)


def test_small_history_buffers_grow_without_changing_the_run(monkeypatch):
    scn = _load('full_car_random_50', duration=0.2)
    ref = batch.simulate(scn)
    monkeypatch.setattr(friction, '_MIN_CAPACITY', 16)
    monkeypatch.setattr(friction, '_MAX_PREALLOC', 16)
    _assert_same(ref, _both(scn))


def test_python_loop_for_what_the_compiled_loop_does_not_cover():
    scn = _load('full_car_random_50', duration=0.1)
    vsign = _load('full_car_random_50', overrides={'drive': {'friction_memory': 'velocity_sign'}},
                  duration=0.1)
    assert batch.simulate(vsign)['meta']['loop'] == 'python'
    assert batch.simulate(scn, supply='shared')['meta']['loop'] == 'python'
    bias = [(0.05, 'plant', {'fault.ws_bias': [0.0, 0.0, 0.0, 0.004]})]
    assert batch.simulate(scn, faults=bias)['meta']['loop'] == 'python'
    for kw in ({'supply': 'shared'}, {'faults': bias}):
        with pytest.raises(batch.BatchError):
            batch.simulate(scn, fast=True, **kw)
    with pytest.raises(batch.BatchError):
        batch.simulate(vsign, fast=True)


def test_progress_is_reported_from_the_compiled_loop():
    seen = []
    run = batch.simulate(_load('quarter_car_random_50', duration=1.2), progress=seen.append)
    assert run['meta']['loop'] == 'compiled'
    assert seen == [0.0, 250 / 600, 500 / 600]


_FALLBACK_SCRIPT = r'''
import json
from fd_bringup.batch import engine as batch
from fd_bringup.batch import kernel as batch_kernel
out = {}
for name, ov in (('full_car_random_50', None),
                 ('quarter_car_random_50', {'plant': {'sensor.enabled': True,
                                                      'sensor.noise_std': 1e-4}})):
    run = batch.simulate(batch.load(name, None, ov, duration=0.1))
    out[name] = {k: [float(x).hex() for x in v.ravel()]
                 for k, v in run.items() if k != 'meta'}
    out[name]['loop'] = run['meta']['loop']
print(json.dumps({'jit': type(batch_kernel.run_steps).__name__ != 'function', 'runs': out}))
'''


def _fallback(disable_jit):
    env = dict(os.environ, NUMBA_DISABLE_JIT='1' if disable_jit else '0')
    r = subprocess.run([sys.executable, '-c', _FALLBACK_SCRIPT], env=env, capture_output=True,
                       text=True, timeout=600, check=True)
    return json.loads(r.stdout)


def test_python_fallback_equals_the_compiled_loop():
    pytest.importorskip('numba')
    py, jit = _fallback(True), _fallback(False)
    assert jit['jit'] and not py['jit']
    assert py['runs'] == jit['runs']
    assert {r['loop'] for r in jit['runs'].values()} == {'compiled'}
