"""§5.4 pilot-rig lock-up and transient, §5.2 power: the lock-up measure and the overshoots on
analytic signals, the passive transient against linear theory, limits of the studies, and
the report items that check the thesis's statements."""

import io
import json
import math

import numpy as np
import pytest
from fd_bringup.studies import catalog as studies
from fd_bringup.studies import pilot_rig as st
from fd_bringup.studies import thesis_report as tr


# ============================================================================ lock-up measure
def _t(n=5000, dt=2e-3):
    return np.arange(n) * dt


def test_sliding_sine_never_counts_as_locked():
    """A relative velocity that passes through zero (sliding reversals) is not lock-up: its
    time below the threshold, 2*v_th/(V*w), is far shorter than t_min."""
    t = _t()
    w = 2 * math.pi * 1.5
    v = 0.05 * np.sin(w * t)
    assert 2 * st.LOCK_V / (0.05 * w) < st.LOCK_T
    assert not st.lockup_mask(t, v, np.ones_like(t)).any()


def test_a_stuck_stretch_is_counted_for_its_length():
    t = _t()
    v = np.full_like(t, 0.02)
    v[1000:1050] = 0.0          # 50 samples = 0.1 s at rest relative to the table
    v[3000:3005] = 0.0          # 10 ms: shorter than t_min, a reversal not a lock
    table = np.full_like(t, 0.05)
    m = st.lockup_mask(t, v, table)
    assert m.sum() == 50 and m[1000:1050].all()
    assert m.mean() == pytest.approx(0.1 / (len(t) * 2e-3))
    # both at rest (table not moving): nothing is carried, not a lock-up
    assert not st.lockup_mask(t, v, np.zeros_like(t)).any()
    # exactly t_min long counts
    v2 = np.full_like(t, 0.02)
    n = int(round(st.LOCK_T / 2e-3))
    v2[10:10 + n] = 0.0
    assert st.lockup_mask(t, v2, table).sum() == n


def test_overshoots_of_a_damped_oscillation():
    """Linear free vibration: successive extremes fall by exp(-zeta*pi/sqrt(1-zeta^2))."""
    zeta, wn = 0.2, 2 * math.pi * 1.35
    wd = wn * math.sqrt(1 - zeta ** 2)
    t = np.linspace(0.0, 5.0, 200001)
    x = np.exp(-zeta * wn * t) * np.sin(wd * t)
    pos, neg = st.overshoots(x)
    assert neg / pos == pytest.approx(math.exp(-zeta * math.pi / math.sqrt(1 - zeta ** 2)),
                                      rel=1e-4)


# ============================================================================ studies
def _run(name, tmp_path):
    text = io.StringIO()
    res = studies.run_study(name, out=str(tmp_path / name), jobs=1, quick=True,
                            progress=False, text=text)
    assert text.getvalue().strip()
    json.dumps(res, allow_nan=False)
    return res


@pytest.fixture(scope='module')
def results(tmp_path_factory):
    tmp = tmp_path_factory.mktemp('pilot')
    return {n: _run(n, tmp) for n in ('pilot-rig-lockup', 'pilot-rig-transient',
                                      'thesis-power')}, tmp


def test_registered_and_in_the_thesis_run():
    for n in ('pilot-rig-lockup', 'pilot-rig-transient', 'thesis-power'):
        assert n in studies.STUDIES and n in tr.SUBSTUDIES


def test_lockup_layout_and_no_stiction_means_static_equals_dynamic(results):
    res, tmp = results
    d = res['pilot-rig-lockup']
    assert d['mu_static']['no_stiction'] == d['mu']
    assert d['mu_static']['stiction'] > d['mu']
    for c in ('stiction', 'no_stiction'):
        for f in d[c].values():
            assert len(f['lockup_fraction']) == len(d['b'])
            assert all(0.0 <= v <= 1.0 for v in f['lockup_fraction'])
    for name in d['files']:
        assert (tmp / 'pilot-rig-lockup' / name).exists()


def test_no_lockup_without_control(tmp_path):
    """b = 0: no demand, no normal force, no friction, so nothing can hold the mass to the
    table, with or without stiction (the limit of the sweep)."""
    job = st._lockup_job(1.5, 0.0, 0.8, 0.5, 2, 1.0)
    from fd_bringup.batch.sweep import run_jobs
    r = run_jobs([job], 1, progress=False)[0]
    assert r['lockup_fraction'] == 0.0 and r['on_fraction'] == 0.0


def test_passive_transient_is_linear_and_control_changes_the_asymmetry(results):
    d = results[0]['pilot-rig-transient']
    p, c = d['passive'], d['balance_logic']
    # the passive rig is linear: after the pulse it swings by the free-vibration ratio
    assert p['ratio'] == pytest.approx(d['passive_ratio_theory'], rel=0.02)
    assert p['structure_changes'] == 0
    # balance logic: off while moving away, on while returning -> a smaller negative swing
    assert c['ratio'] < p['ratio']
    assert c['structure_changes'] >= 2


def test_power_layout_and_dissipation_grows_with_underlap(results):
    d = results[0]['thesis-power']
    for s in d['valve'].values():
        assert np.all(np.diff(s['dissipation_w']) > 0)
        assert np.all(np.diff(s['leakage_flow']) > 0)
    e = d['estimate']['thesis_15bar']
    assert e['electrical_w'] > e['mechanical_w'] > 0


def test_report_items_check_the_new_studies(results):
    res, tmp = results
    findings = tr.evaluate(res)
    checks = (tr.c524_lockup, tr.c522, tr.c52_power, tr.c52_underlap)
    mine = [f for f in findings if f.check in checks]
    assert len(mine) == 4
    for f in mine:
        assert 'check failed' not in f.detail, (f.items, f.detail)
        assert f.status in (tr.HOLDS, tr.FAILS)
    under = next(f for f in mine if 'underlap' in f.quote)
    assert under.status == tr.HOLDS
    power = next(f for f in mine if '150 W' in f.quote)
    assert power.status == tr.HOLDS
    path = tr.write_report(str(tmp / 'r.md'), findings, {'x': 1.0}, True)
    text = open(path, encoding='utf-8').read()
    assert 'Eq. 5.10' in text and 'Figure 5.22' in text


def test_pad_stuck_tells_the_pre_sliding_spring_from_sliding():
    k = 2e5
    x = 1e-5 * np.sin(np.linspace(0, 6, 200))
    fn = np.full_like(x, 50.0)
    assert st.pad_stuck(x, -k * (x - 2e-6), fn, k)[1:].all()
    # sliding: the force follows Fn and the sign of the motion, not the displacement
    assert not st.pad_stuck(x, -0.4 * fn * np.sign(np.cos(np.linspace(0, 6, 200))), fn, k).any()
    # an unloaded pad holds nothing
    assert not st.pad_stuck(x, -k * x, np.zeros_like(x), k).any()


def test_seven_parameter_pad_below_breakaway_stays_stuck():
    """The seven-parameter law: a pre-sliding displacement whose spring force stays below
    mu*Fn never breaks away, so the whole record is 'stuck' (the analytic limit)."""
    from fd_drive.core import DriveParams, FrictionPad
    p = DriveParams(friction_model='seven_parameter', mu_static=0.6)
    pad = FrictionPad(p)
    fn = 50.0
    amp = 0.5 * p.mu * fn / p.tangential_stiffness    # spring force at most mu*Fn/2
    t = np.arange(400) * 2e-3
    x = amp * np.sin(2 * math.pi * 2.0 * t)
    v = amp * 2 * math.pi * 2.0 * np.cos(2 * math.pi * 2.0 * t)
    fd = np.array([pad.force(ti, xi, vi, fn) for ti, xi, vi in zip(t, x, v)])
    assert np.max(np.abs(fd)) <= p.mu * fn
    assert st.pad_stuck(x, fd, np.full_like(x, fn), p.tangential_stiffness)[1:].all()
