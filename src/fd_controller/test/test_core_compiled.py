"""Compiled controller == Python controller, bit for bit.

:class:`fd_controller.core.kernel.CompiledController` (the compiled sample the batch engine
runs) against :class:`fd_controller.core.Controller` (the controller node's core) on random
inputs and time histories, for every law and the options of the signal chain: each output
compared by its bytes (so -0.0 and 0.0 differ, and NaN payloads count). The same check with
numba disabled (the plain-Python fallback of the same source) in a subprocess.
"""

from __future__ import annotations

import dataclasses
import json
import os
import subprocess
import sys

import numpy as np
import pytest
from fd_controller.core import LAWS, Controller, ControllerExtras, ControllerParams
from fd_controller.core import kernel as ck
from fd_controller.core.params import FULL_CAR
from fd_drive.core.params import DriveParams

DRIVE = DriveParams()
DRIVE_B = dataclasses.replace(DRIVE, pad_area=0.9 * DRIVE.pad_area, leakage=False,
                              tank_pressure=2e5)

#: (name, params changes, drives): the options of the chain besides the law
VARIANTS = [
    ('default', {}, DRIVE),
    ('full_car', dataclasses.asdict(FULL_CAR), DRIVE),
    ('first_order', {'velocity_filter': 'first_order', 'filter_cutoff': 15.0}, DRIVE),
    ('butterworth2_deadband', {'velocity_filter': 'butterworth2', 'filter_cutoff': 20.0,
                               'dead_band_x': 0.004, 'dead_band_v': 0.02}, DRIVE),
    ('deadband_or_dither', {'dead_band_x': 0.003, 'dead_band_v': 0.01,
                            'dead_band_logic': 'or', 'dither_amplitude': 0.05,
                            'dither_frequency': 40.0}, DRIVE),
    ('linear_map', {'use_inverse_map': False, 'current_saturation': 0.8,
                    'z_scaling': 'friction', 'z1': 0.3, 'z2': 0.1}, DRIVE),
    ('thesis_chain', {'signal_chain': 'thesis', 'smc_surface': 'conventional', 'c1': 8.0,
                      'ft_reference': 'signed'}, DRIVE),
    ('plant_velocity', {'velocity_source': 'plant', 'velocity_filter': 'first_order',
                        'filter_cutoff': 15.0}, DRIVE),
    ('thesis_map_differentiator', {'signal_chain': 'thesis',
                                   'velocity_source': 'differentiator'}, DRIVE),
    ('corner_drives_mask', {'corners': (1.0, 0.0, 1.0, 1.0), 'fn_max': 1500.0},
     [DRIVE, DRIVE_B, DRIVE, DRIVE_B]),
]


def _history(seed: int, n: int = 160):
    """Random sample times (jitter, repeated stamps, gaps), working spaces with invalid and
    non-finite corners, and extras (some absent, some NaN)."""
    rng = np.random.default_rng(seed)
    dt = np.full(n, 0.01) + rng.normal(0.0, 0.001, n)
    dt[rng.random(n) < 0.05] = 0.0              # repeated time stamp
    dt[rng.random(n) < 0.03] = 0.2              # a gap longer than max_gap
    t = np.cumsum(dt)
    x = 0.02 * np.sin(2.0 * np.pi * 1.7 * t[:, None] + np.array([0.0, 0.8, 1.9, 2.7]))
    x = x + rng.normal(0.0, 0.004, (n, 4))
    x[rng.random((n, 4)) < 0.02] = np.nan
    x[rng.random((n, 4)) < 0.01] = np.inf
    x[rng.random((n, 4)) < 0.03] = 0.0
    valid = rng.random((n, 4)) > 0.05
    steps = []
    for k in range(n):
        r = rng.random()
        if r < 0.1:
            extras = None
        else:
            def sig(scale):
                v = rng.normal(0.0, scale, 4)
                v[rng.random(4) < 0.05] = np.nan
                return v
            extras = ControllerExtras(
                pressure=None if r < 0.15 else np.abs(sig(8e5)),
                body_acc=sig(3.0), body_vel=sig(0.2), wheel_vel=sig(0.4),
                ws_rate=None if r < 0.2 else sig(0.15))
        steps.append((float(t[k]), x[k], None if rng.random() < 0.2 else valid[k], extras))
    return steps


def _bytes(out) -> dict[str, bytes]:
    return {f: np.asarray(getattr(out, f)).astype(float).tobytes()
            for f in ('current', 'fn_demand', 'active', 'surface', 'x', 'x_dot', 'valid')}


def compare(law: str, variant: str, seed: int) -> int:
    """Run both controllers over one history; assert equal outputs; return the samples with
    a positive demand (so that a test can check it exercised the law)."""
    _, changes, drives = next(v for v in VARIANTS if v[0] == variant)
    p = dataclasses.replace(ControllerParams(**changes), law=law)
    py = Controller(p, drives)
    cc = ck.CompiledController(Controller(p, drives))
    n_active = 0
    for k, (t, x, valid, extras) in enumerate(_history(seed)):
        a, b = py.update(t, x, valid, extras), cc.update(t, x, valid, extras)
        assert _bytes(a) == _bytes(b), (law, variant, seed, k)
        assert a.law == b.law
        n_active += int(np.any(a.fn_demand > 0.0))
    # the estimator state too
    assert np.array_equal(ck.arrays(py)[-1], cc.es, equal_nan=True)
    return n_active


@pytest.mark.parametrize('law', LAWS)
@pytest.mark.parametrize('variant', [v[0] for v in VARIANTS])
def test_compiled_controller_equals_python_controller_bit_for_bit(law, variant):
    n_active = sum(compare(law, variant, seed) for seed in (1, 2))
    if law != 'passive':
        assert n_active > 0


def test_the_shared_map_is_numpy_interp_and_per_corner_maps_the_scalar_table():
    """Both demand -> current paths of the Python map, exercised over the whole range."""
    for drives in (DRIVE, [DRIVE, DRIVE_B, DRIVE_B, DRIVE]):
        p = ControllerParams(law='balance_logic', b=40.0)
        py = Controller(p, drives)
        cc = ck.CompiledController(Controller(p, drives))
        for k, xv in enumerate(np.linspace(-0.05, 0.05, 400)):
            x = np.array([xv, -xv, 0.5 * xv, -0.3 * xv])
            t = 0.01 * k
            a, b = py.update(t, x), cc.update(t, x)
            assert _bytes(a) == _bytes(b)


_FALLBACK = r'''
import json, sys
sys.path.insert(0, {here!r})
import test_core_compiled as m
from fd_controller.core import kernel
n = 0
for law in {laws!r}:
    for variant in {variants!r}:
        n += m.compare(law, variant, 3)
print(json.dumps({{'jit': type(kernel.sample).__name__ != 'function', 'active': n}}))
'''


def test_plain_python_fallback_equals_the_python_controller():
    """numba disabled: the kernel's source run as plain Python gives the same bits."""
    pytest.importorskip('numba')
    script = _FALLBACK.format(here=os.path.dirname(__file__), laws=list(LAWS),
                              variants=[v[0] for v in VARIANTS])
    env = dict(os.environ, NUMBA_DISABLE_JIT='1')
    r = subprocess.run([sys.executable, '-c', script], env=env, capture_output=True,
                       text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    res = json.loads(r.stdout)
    assert not res['jit'] and res['active'] > 0


@pytest.mark.parametrize('chain, source, ideal', [
    ('project', 'auto', 0.0), ('thesis', 'auto', 1.0), ('project', 'differentiator', 0.0),
    ('thesis', 'differentiator', 0.0), ('project', 'plant', 1.0), ('thesis', 'plant', 1.0)])
def test_velocity_source_sets_the_compiled_ideal_rate_flag(chain, source, ideal):
    """auto keeps the flag of the chain (the arrays of every existing run unchanged); the
    other sources set it whatever the chain; the rest of the arrays follow the chain only."""
    p = ControllerParams(law='balance_logic', signal_chain=chain, velocity_source=source)
    pc = ck.arrays(Controller(p, DRIVE))[0]
    assert pc[ck.P_IDEAL] == ideal
    ref = ck.arrays(Controller(ControllerParams(law='balance_logic', signal_chain=chain),
                               DRIVE))
    pc_ref = ref[0].copy()
    pc_ref[ck.P_IDEAL] = ideal
    assert pc.tobytes() == pc_ref.tobytes()
    for a, b in zip(ck.arrays(Controller(p, DRIVE))[1:], ref[1:]):
        assert a.tobytes() == b.tobytes()
