"""The batch engine's fused step loop: the interleaved substeps of several drives
(``fd_drive.core.kernel.drives_advance``) give each drive the bits of its own
``drive_advance``; the plant's four-rows-at-a-time product gives the bits of one row at a
time; a run whose drives cannot be interleaved (different substeps) equals the Python loop.
No timing assertions."""

import dataclasses

import numpy as np
import pytest
from fd_bringup.batch import engine as batch
from fd_drive.core import Drive, DriveParams
from fd_drive.core import kernel as dk
from fd_plant.core import kernel as pk

P = DriveParams()
VARIANTS = {
    'default': P,
    'no_leakage': dataclasses.replace(P, leakage=False),
    'ideal_supply': dataclasses.replace(P, ideal_supply=True),
    'dissolving_air': dataclasses.replace(P, bulk_model='dissolving_air'),
    'static_spool': dataclasses.replace(P, spool_model='static'),
}


def _rows(params, rng):
    """Kernel rows of four drives (the given params) in random states."""
    n = len(params)
    st = np.zeros((n, dk.N_STATE))
    c = np.zeros((n, len(dk.constants(params[0]))))
    sp = np.zeros((n, 4))
    ht = np.zeros((n, 1024))           # 400 live samples at tau_l = 0.04 s: compactions
    hv = np.zeros((n, 1024))
    hidx = np.zeros((n, 2), dtype=np.int64)
    for j, p in enumerate(params):
        d = Drive(p)
        d.advance(rng.uniform(-p.rated_current, p.rated_current), 0.0, 0.002)
        s0, c[j] = d.kernel_arrays()
        st[j] = s0
        st[j, 0] *= rng.uniform(0.9, 1.1)
        st[j, 1] = rng.uniform(0.0, 1.2) * st[j, 0]
        st[j, 3] = rng.normal(0.0, 1e-3)
        b_t, b_v, b_i, _ = d.pad.history_buffers()
        live = int(b_i[1])
        ht[j, :live], hv[j, :live], hidx[j] = b_t[:live], b_v[:live], b_i
        sp[j] = d.spool_coefficients(1e-4)
    return st, c, sp, ht, hv, hidx


@pytest.mark.parametrize('variant', sorted(VARIANTS))
def test_interleaved_drives_have_the_bits_of_one_drive_each(variant):
    rng = np.random.default_rng(7)
    params = [VARIANTS[variant], P, VARIANTS[variant], dataclasses.replace(P, tau_l=0.0)]
    st, c, sp, ht, hv, hidx = _rows(params, rng)
    tau = np.array([p.tau_l for p in params])
    kz = np.array([p.kz for p in params])
    act = np.array([0, 1, 3, 2], dtype=np.int64)     # any order
    a = [x.copy() for x in (st, ht, hv, hidx)]
    b = [x.copy() for x in (st, ht, hv, hidx)]
    w = np.zeros((4, 6))
    for step in range(120):                          # past compactions of the histories
        i = rng.uniform(-1.0, 1.0, 4) * np.array([p.rated_current for p in params])
        zt = kz * i
        n = 20 if step % 7 else 3
        assert dk.drives_advance(act, a[0], c, sp, zt, n, 1e-4, a[1], a[2], a[3], tau, w)
        for j in act:
            assert dk.drive_advance(b[0][j], c[j], sp[j], zt[j], n, 1e-4, b[1][j], b[2][j],
                                    b[3][j], tau[j])
        for x, y in zip(a, b):
            assert x.tobytes() == y.tobytes(), (variant, step)


def test_interleaved_drives_without_room_change_nothing():
    rng = np.random.default_rng(3)
    st, c, sp, ht, hv, hidx = _rows([P, P], rng)
    act = np.array([0, 1], dtype=np.int64)
    hidx[1] = (0, ht.shape[1] - 5)                  # drive 1: no room for 20 samples
    before = [x.copy() for x in (st, ht, hv, hidx)]
    assert not dk.drives_advance(act, st, c, sp, np.zeros(2), 20, 1e-4, ht, hv, hidx,
                                 np.array([P.tau_l, P.tau_l]), np.zeros((2, 6)))
    for x, y in zip(before, (st, ht, hv, hidx)):
        assert x.tobytes() == y.tobytes()


@pytest.mark.parametrize('m, n', [(1, 3), (4, 26), (18, 26), (51, 26), (7, 5)])
def test_plant_product_sums_each_row_in_order(m, n):
    rng = np.random.default_rng(m * 100 + n)
    a = rng.normal(size=(m, n)) * 10.0 ** rng.integers(-6, 6, size=(m, n))
    x = rng.normal(size=n) * 10.0 ** rng.integers(-6, 6, size=n)
    out = np.empty(m)
    pk.matvec(a, x, out)
    ref = np.empty(m)
    for i in range(m):
        s = 0.0
        for j in range(n):
            s += float(a[i, j]) * float(x[j])
        ref[i] = s
    assert out.tobytes() == ref.tobytes()


def _same(a, b):
    assert a.keys() == b.keys()
    for key, v in a.items():
        if key != 'meta':
            assert np.asarray(v).tobytes() == np.asarray(b[key]).tobytes(), key


@pytest.mark.parametrize('overrides', [
    None,                                                        # four drives interleaved
    {'/rl/drive': {'max_substep': 5e-5}},                        # not: substeps differ
])
def test_full_car_fused_loop_equals_the_python_loop(overrides):
    scn = batch.load('full_car_random_50', None, overrides, duration=0.3)
    fused = batch.simulate(scn)
    assert fused['meta']['loop'] == 'compiled'
    _same(fused, batch.simulate(scn, fast=False))


def test_record_signals_are_planes_of_one_block():
    run = batch.simulate(batch.load('quarter_car_random_50', duration=0.1), record_every=3)
    for key in ('road', 'current', 'friction_force', 'working_space_measured'):
        assert run[key].shape == (run['t'].shape[0], 4)
        assert run[key].flags.c_contiguous
