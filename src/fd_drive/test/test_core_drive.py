"""Dynamic drive model against analytic limits, linearisation and conservation laws."""

import dataclasses
import math

import numpy as np
import pytest
from fd_drive.core import (
    Drive,
    DriveError,
    DriveParams,
    SharedSupplyDrives,
    linear_gains,
    min_pressure_closed_form,
    split_supply,
    static_supply_pressure,
)

P = DriveParams()
U = P.underlap
PHYS = dataclasses.replace(P, ideal_supply=False)   # the pump/relief/hose circuit (N27-N32)


def n40(z, ps, u):
    return ps * (u * u + z * z + 2 * u * z) / (2 * (u * u + z * z))


def settle(drive, current, steps=3000, dt=1e-2):
    for _ in range(steps):
        drive.advance(current, 0.0, dt)


def test_steady_state_equals_n40_without_leakage():
    """Run the dynamic model to rest at several z: PA = N40(Ps) and Ps = static supply."""
    p = dataclasses.replace(P, leakage=False, max_substep=1e-2)
    d = Drive(p)
    for z in np.linspace(-0.9 * U, 0.9 * U, 7):
        i = z / p.kz
        settle(d, i)
        s = d.state()
        assert s.z == pytest.approx(z, rel=1e-9, abs=1e-15)
        assert s.pa == pytest.approx(n40(z, s.ps, U), rel=1e-6)
        assert s.ps == pytest.approx(static_supply_pressure(z, p), rel=1e-6)


def test_minimum_pressure_with_leakage():
    p = dataclasses.replace(P, max_substep=1e-2)
    d = Drive(p, current=0.0)
    settle(d, -p.rated_current)
    s = d.state()
    assert s.z == -U
    assert s.pa == pytest.approx(s.ps / (1 + 4 * (1 + p.leakage_coefficient) ** 2), rel=1e-6)
    assert s.pa == pytest.approx(min_pressure_closed_form(p, s.ps), rel=1e-6)


def test_spool_step_is_105hz_second_order():
    p = dataclasses.replace(P, ideal_supply=True)
    d = Drive(p, current=0.0)
    di = 0.2
    wn, zt = 2 * math.pi * 105.0, 0.6
    wd = wn * math.sqrt(1 - zt * zt)
    dt = 2e-4
    for k in range(1, 200):
        d.advance(di, 0.0, dt)
        t = k * dt
        y = 1 - math.exp(-zt * wn * t) * (math.cos(wd * t) + zt / math.sqrt(1 - zt * zt)
                                          * math.sin(wd * t))
        assert d.z == pytest.approx(p.kz * di * y, abs=1e-9 * U)


def test_spool_resonance_gain_and_phase():
    """Sine at f_v: |z/(kz*i)| = 1/(2*zeta) and phase -90 deg."""
    p = dataclasses.replace(P, ideal_supply=True)
    d = Drive(p, current=0.0)
    f = 105.0
    w = 2 * math.pi * f
    dt = 1.0 / (f * 200)
    amp = 0.1
    ts, zs = [], []
    for k in range(200 * 30):
        t = k * dt
        d.advance(amp * math.sin(w * (t + 0.5 * dt)), 0.0, dt)   # centred ZOH sample
        if k >= 200 * 20:
            ts.append(t + dt)
            zs.append(d.z)
    ts, zs = np.array(ts), np.array(zs)
    m = np.column_stack([np.ones_like(ts), np.sin(w * ts), np.cos(w * ts)])
    c = np.linalg.lstsq(m, zs, rcond=None)[0]
    gain = math.hypot(c[1], c[2]) / (p.kz * amp)
    phase = math.degrees(math.atan2(c[2], c[1]))
    assert gain == pytest.approx(1 / (2 * 0.6), rel=5e-3)
    assert phase == pytest.approx(-90.0, abs=1.0)


@pytest.mark.parametrize('zfrac', [-0.4, 0.0, 0.3])
def test_pressure_pole_matches_tau_h(zfrac):
    """Small step in z with the spool static and Ps held: time constant = tau_h within 5 %."""
    p = dataclasses.replace(P, leakage=False, ideal_supply=True, spool_model='static',
                            max_substep=2e-5)
    z0 = zfrac * U
    g = linear_gains(p, z0)
    d = Drive(p, current=z0 / p.kz)
    dz = 0.01 * U
    pa_start = d.pa
    pa_end = n40(z0 + dz, p.cracking_pressure, U)
    dt = g.tau_h / 50
    t, y = [], []
    for k in range(1, 150):
        d.advance((z0 + dz) / p.kz, 0.0, dt)
        t.append(k * dt)
        y.append((pa_end - d.pa) / (pa_end - pa_start))
    t, y = np.array(t), np.array(y)
    sel = (y > 0.05) & (y < 0.9)
    tau = -1.0 / np.polyfit(t[sel], np.log(y[sel]), 1)[0]
    assert tau == pytest.approx(g.tau_h, rel=0.05)


def test_volume_conservation():
    """B/Vt * integral(Q1 - Q3) = delta PA and B/Vhose * integral(Qp - Q1 - Qrv) = delta Ps."""
    rng = np.random.default_rng(1)
    p = PHYS
    d = Drive(p, current=0.0)
    dt = 1e-3
    s0 = d.state()
    v_a = v_s = 0.0
    trap = 0.0
    prev = s0.q1 - s0.q3
    for _ in range(400):
        d.advance(rng.uniform(-1, 1), 0.0, dt)
        s = d.state()
        v_a += (s.q1_mean - s.q3_mean) * dt
        v_s += (p.pump_flow - s.q1_mean - s.qrv_mean) * dt
        now = s.q1 - s.q3
        trap += 0.5 * (prev + now) * dt
        prev = now
    s1 = d.state()
    b = p.bulk_modulus
    assert b / p.actuator_volume * v_a == pytest.approx(s1.pa - s0.pa, rel=1e-9, abs=1e-3)
    assert b / p.hose_volume * v_s == pytest.approx(s1.ps - s0.ps, rel=1e-9, abs=1e-3)
    # the instantaneous flows integrate to the same chamber volume change
    dv = (s1.pa - s0.pa) * p.actuator_volume / b
    scale = abs(v_a) + 1e-3 * p.actuator_volume * 1e5 / b
    assert abs(trap - dv) < 0.05 * scale + 2e-2 * abs(dv)


def test_hydraulic_power_is_qp_ps():
    d = Drive(P, current=0.3)
    d.advance(0.3, 0.0, 1e-3)
    s = d.state()
    assert s.hydraulic_power == pytest.approx(P.pump_flow * s.ps, rel=1e-15)


def test_normal_force_nonnegative_and_zero_below_zero_pressure():
    p = dataclasses.replace(P, leakage=False, tank_pressure=-5e4, max_substep=1e-2)
    d = Drive(p, current=0.0)
    settle(d, -p.rated_current, steps=500)
    assert d.pa < 0.0
    fd, fn = d.output(0.0, 0.3)
    assert fn == 0.0 and d.state().normal_force == 0.0
    settle(d, -p.rated_current, steps=int(p.tau_l / 1e-2) + 2)
    fd, fn = d.output(0.0, 0.3)
    assert fd == 0.0


def _random_params(rng):
    p = DriveParams()
    return dataclasses.replace(
        p,
        pump_flow=10 ** rng.uniform(-6, -3),
        cracking_pressure=10 ** rng.uniform(5.5, 7.3),
        relief_gain=10 ** rng.uniform(6, 12),
        hose_volume=10 ** rng.uniform(-6, -2),
        actuator_volume=10 ** rng.uniform(-9, -3),
        bulk_model=str(rng.choice(['constant', 'entrained_air', 'dissolving_air'])),
        bulk_modulus=10 ** rng.uniform(6, 9.3),
        underlap=10 ** rng.uniform(-5, -3),
        leakage=bool(rng.integers(2)),
        leakage_coefficient=rng.uniform(0, 3),
        laminar_pressure=10 ** rng.uniform(0, 5),
        spool_model=str(rng.choice(['second_order', 'static'])),
        spool_frequency=rng.uniform(20, 500),
        spool_damping=rng.uniform(0.1, 2.0),
        ideal_supply=bool(rng.integers(2)),
        tau_l=rng.uniform(0, 0.1),
        max_substep=10 ** rng.uniform(-5, -2.5),
    )


def test_no_nan_over_random_admissible_parameters():
    rng = np.random.default_rng(7)
    for trial in range(25):
        p = _random_params(rng)
        if trial < 3:
            p = dataclasses.replace(p, actuator_volume=1e-6, hose_volume=1e-6,
                                    bulk_model='constant', bulk_modulus=1.6e9)
        d = Drive(p, current=rng.uniform(-1, 1))
        dt = 10 ** rng.uniform(-4, -2)
        pmax = p.cracking_pressure + p.relief_gain * p.pump_flow
        for _ in range(60):
            d.output(0.0, rng.normal())
            d.advance(rng.uniform(-2, 2) * p.rated_current, rng.normal(), dt)
            s = d.state()
            vals = (s.ps, s.pa, s.z, s.z_dot, s.q1, s.q3, s.qrv, s.hydraulic_power)
            assert all(math.isfinite(v) for v in vals), (trial, p)
            assert -1e5 - 1.0 < s.pa < 1.5 * pmax + 1e5, (trial, s)
            assert abs(s.z) <= p.underlap


def test_bad_dt_and_current_raise():
    d = Drive(P)
    for dt in (0.0, -1e-3, float('nan')):
        with pytest.raises(DriveError, match='dt'):
            d.advance(0.0, 0.0, dt)
    with pytest.raises(DriveError, match='current'):
        d.advance(float('inf'), 0.0, 1e-3)


def test_shared_supply_equals_split_supply_when_valves_draw_alike():
    p = PHYS
    shared = SharedSupplyDrives([p] * 4, currents=[0.2] * 4)
    single = Drive(split_supply(p, 4), current=0.2)
    assert shared.ps == pytest.approx(single.ps, rel=1e-6)
    rng = np.random.default_rng(3)
    for _ in range(100):
        i = rng.uniform(-1, 1)
        shared.advance([i] * 4, [0.0] * 4, 2e-3)
        single.advance(i, 0.0, 2e-3)
    st = shared.state()
    for s in st:
        assert s.pa == pytest.approx(single.pa, rel=1e-9)
        assert s.ps == pytest.approx(single.ps, rel=1e-9)
    assert sum(s.hydraulic_power for s in st) == pytest.approx(shared.supply_power)


def test_shared_supply_with_one_valve_equals_drive():
    p = DriveParams(bulk_model='dissolving_air', ideal_supply=False)
    shared = SharedSupplyDrives([p], currents=[-0.3])
    single = Drive(p, current=-0.3)
    rng = np.random.default_rng(4)
    for _ in range(100):
        i = rng.uniform(-1, 1)
        v = rng.normal()
        f1, n1 = shared.output([0.0], [v])
        f2, n2 = single.output(0.0, v)
        assert f1[0] == pytest.approx(f2, rel=1e-9, abs=1e-9)
        shared.advance([i], [v], 1e-3)
        single.advance(i, v, 1e-3)
    assert shared.state()[0].pa == pytest.approx(single.pa, rel=1e-9)


def test_shared_supply_sums_the_valve_flows():
    """At rest the pump flow equals the four valves' Q1 plus the relief flow."""
    p = dataclasses.replace(PHYS, max_substep=1e-2)
    cur = [-1.0, -0.5, 0.3, 1.0]
    shared = SharedSupplyDrives([p] * 4, currents=cur)
    for _ in range(2000):
        shared.advance(cur, [0.0] * 4, 1e-2)
    st = shared.state()
    total = sum(s.q1 for s in st) + sum(s.qrv for s in st)
    assert total == pytest.approx(p.pump_flow, rel=1e-6)
    for s in st:
        assert s.q1 == pytest.approx(s.q3, rel=1e-6)


def test_set_params_keeps_state_and_memory():
    d = Drive(P, current=-1.0)
    for _ in range(30):
        d.output(0.0, 0.1)
        d.advance(1.0, 0.1, 1e-3)
    before = d.state()
    fn_hist = list(d.pad.fn_v)
    d.set_params(dataclasses.replace(P, mu=0.2, friction_memory='velocity_sign'))
    after = d.state()
    assert (after.ps, after.pa, after.z, after.t) == (before.ps, before.pa, before.z, before.t)
    assert list(d.pad.fn_v) == fn_hist
    fd, fn = d.output(0.0, 0.1)
    assert fd == pytest.approx(-0.2 * fn)          # undelayed Fn under reading (b)
