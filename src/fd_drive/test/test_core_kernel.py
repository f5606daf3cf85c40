"""Compiled drive kernels: the pad's normal-force history against its reference semantics
(a list with a moving start, bisection, linear interpolation), buffer compaction and growth,
the compiled pad law against the Python law, and the Python fallback against the compiled
code (bit for bit)."""

import bisect
import dataclasses
import json
import os
import subprocess
import sys

import numpy as np
import pytest
from fd_drive.core import Drive, DriveParams, kernel
from fd_drive.core.friction import FrictionPad

P = DriveParams()


class RefHistory:
    """The reference semantics: the list-based history of the pad before the kernels."""

    def __init__(self, t, fn):
        self.ts, self.vs, self.i0 = [t], [fn], 0

    def push(self, t, fn):
        self.ts.append(t)
        self.vs.append(fn)

    def trim(self, tq):
        i = bisect.bisect_right(self.ts, tq, self.i0) - 1
        i = min(i, len(self.ts) - 2)
        if i > self.i0:
            self.i0 = i

    def value(self, tq):
        ts, vs, i0 = self.ts, self.vs, self.i0
        t0 = ts[i0]
        if tq <= t0 or len(ts) - i0 == 1:
            return vs[i0]
        t1 = ts[i0 + 1]
        if tq >= t1:
            return vs[i0 + 1]
        return vs[i0] + (vs[i0 + 1] - vs[i0]) * (tq - t0) / (t1 - t0)


@pytest.mark.parametrize('seed', [0, 1, 2])
def test_history_kernels_equal_the_reference_semantics(seed):
    rng = np.random.default_rng(seed)
    ht, hv = np.zeros(8), np.zeros(8)          # tiny buffers: compaction and growth happen
    hidx = np.array([0, 1], dtype=np.int64)
    ht[0], hv[0] = 0.0, 5.0
    ref = RefHistory(0.0, 5.0)
    t, tq = 0.0, -0.01
    grown = compacted = 0
    for _ in range(3000):
        m = int(rng.integers(1, 12))
        if not kernel.hist_reserve(ht, hv, hidx, m):
            live = int(hidx[1] - hidx[0])
            new_t, new_v = np.zeros(2 * (live + m)), np.zeros(2 * (live + m))
            new_t[:live], new_v[:live] = ht[hidx[0]:hidx[1]], hv[hidx[0]:hidx[1]]
            ht, hv, hidx[:] = new_t, new_v, (0, live)
            grown += 1
        elif hidx[0] == 0 and hidx[1] + m <= ht.shape[0]:
            compacted += 1
        for _ in range(m):
            t += float(rng.choice([1e-4, rng.uniform(1e-7, 3e-3)]))
            fn = float(rng.uniform(0.0, 2000.0))
            n = hidx[1]
            ht[n], hv[n] = t, fn
            hidx[1] = n + 1
            ref.push(t, fn)
        # queries: mostly forward, sometimes repeated, some before the history start
        tq = max(tq, t - float(rng.uniform(0.0, 0.05)))
        if rng.random() < 0.2:
            tq = float(ref.ts[ref.i0]) - 1e-3   # before the live start: held
        kernel.hist_trim(ht, hidx, tq)
        ref.trim(tq)
        got = kernel.hist_value(ht, hv, hidx, tq)
        assert got == ref.value(tq)
        assert ht[hidx[0]] == ref.ts[ref.i0]
        assert int(hidx[1] - hidx[0]) == len(ref.ts) - ref.i0
        assert np.array_equal(hv[hidx[0]:hidx[1]], ref.vs[ref.i0:])
    assert grown > 0


def _pads(p):
    """A pad on the compiled law and one forced onto the Python law, same history."""
    a, b = FrictionPad(p), FrictionPad(p)
    b.compiled = False
    return a, b


@pytest.mark.parametrize('v_eps', [0.0, 0.02])
@pytest.mark.parametrize('model', ['coulomb', 'stribeck'])
def test_compiled_pad_law_equals_the_python_law(model, v_eps):
    p = dataclasses.replace(P, friction_model=model, v_eps=v_eps, viscous_coefficient=40.0,
                            stribeck_exponent=1.7)
    a, b = _pads(p)
    assert a.compiled
    rng = np.random.default_rng(3)
    t = 0.0
    for k in range(2000):
        fn = float(rng.uniform(0.0, 1500.0)) if k % 50 else 0.0
        for pad in (a, b):
            pad.push(t, fn)
        t += 1e-4
        if k % 20 == 19:
            v = 0.0 if k % 7 == 0 else float(rng.normal(scale=0.3))
            fn_now = float(rng.uniform(0.0, 1500.0))
            fa, fb = a.force(t, 0.0, v, fn_now), b.force(t, 0.0, v, fn_now)
            assert fa == fb
            assert fa * v <= 0.0 or model == 'stribeck' and p.viscous_coefficient > 0
            for pad in (a, b):
                pad.trim(t)


def test_pad_reports_the_paths_it_compiles():
    assert FrictionPad(P).compiled
    assert FrictionPad(dataclasses.replace(P, friction_model='stribeck')).compiled
    assert not FrictionPad(dataclasses.replace(P, friction_memory='velocity_sign')).compiled
    assert not FrictionPad(dataclasses.replace(P, friction_memory='both')).compiled
    assert not FrictionPad(dataclasses.replace(P, friction_model='seven_parameter')).compiled


def _drive_run(p, steps=700, dt=2e-3, seed=0, pre_grow=0):
    rng = np.random.default_rng(seed)
    d = Drive(p, current=0.0)
    if pre_grow:
        d.pad.reserve(pre_grow)
    out = []
    for k in range(steps):
        v = 0.0 if k % 37 == 0 else float(rng.normal(scale=0.2))
        fd, fn = d.output(0.0, v)
        d.advance(float(rng.uniform(-1.5, 1.5)), v, dt)
        out.append((fd, fn, d.ps, d.pa, d.z, d.t))
    return np.array(out)


def test_history_growth_does_not_change_a_drive_run():
    # a 1 s memory at 1e-5 s substeps: 1e5 live samples, more than the preallocated buffer
    p = dataclasses.replace(P, tau_l=1.0, max_substep=1e-5)
    cap0 = FrictionPad(p).history_buffers()[0].shape[0]
    a = _drive_run(p)
    b = _drive_run(p, pre_grow=300_000)
    assert cap0 < 100_000
    assert np.array_equal(a, b)
    m = 500                                              # 1 s at 2 ms
    sliding = a[m:, 0] != 0.0                            # v = 0 every 37th step: no force
    assert sliding.mean() > 0.9
    np.testing.assert_allclose(np.abs(a[m:, 0])[sliding], P.mu * a[:-m, 1][sliding],
                               rtol=1e-6, atol=1e-6)


_FALLBACK_SCRIPT = r'''
import dataclasses, json, sys
import numpy as np
sys.path[:0] = json.loads(sys.argv[1])
from fd_drive.core import DriveParams, kernel
import test_core_kernel as t
P = DriveParams()
cases = {'coulomb': P,
         'stribeck': dataclasses.replace(P, friction_model='stribeck', v_eps=0.01,
                                         viscous_coefficient=30.0),
         'air': dataclasses.replace(P, bulk_model='dissolving_air', spool_model='static')}
print(json.dumps({'compiled': bool(type(kernel.drive_advance).__name__ != 'function'),
                  'runs': {k: [x.hex() for x in t._drive_run(p, steps=300).ravel()]
                           for k, p in cases.items()}}))
'''


def _run_fallback(disable_jit: bool) -> dict:
    env = dict(os.environ, NUMBA_DISABLE_JIT='1' if disable_jit else '0')
    here = os.path.dirname(os.path.abspath(__file__))
    out = subprocess.run([sys.executable, '-c', _FALLBACK_SCRIPT, json.dumps([here])],
                         env=env, capture_output=True, text=True, timeout=300, check=True)
    return json.loads(out.stdout)


def test_python_fallback_equals_the_compiled_kernels():
    pytest.importorskip('numba')
    py = _run_fallback(True)
    jit = _run_fallback(False)
    assert not py['compiled'] and jit['compiled']
    for case, values in jit['runs'].items():
        assert py['runs'][case] == values, case
