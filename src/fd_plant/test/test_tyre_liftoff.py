"""Unilateral tyre (tyre_model: unilateral): static loads, free flight of a lifted wheel, and
identity with the linear tyre while the wheels stay on the road."""

import math

import numpy as np
import pytest
from fd_plant.core import FullCarParams, QuarterCarParams, make_plant, static_tyre_loads
from fd_plant.core.params import GRAVITY

DT = 2e-3


def test_static_tyre_loads_carry_the_weight():
    q = QuarterCarParams()
    w = static_tyre_loads(q)
    assert w[q.corner] == pytest.approx((q.m1 + q.m2) * GRAVITY)
    assert all(math.isinf(v) for j, v in enumerate(w) if j != q.corner)
    p = FullCarParams()
    w = static_tyre_loads(p)
    assert sum(w) == pytest.approx((p.m + 2 * p.m1 + p.m2) * GRAVITY)
    # moment balance of the body about its CG: front axle share * a = rear share * b
    front = w[0] + w[1] - 2 * p.m1 * GRAVITY
    rear = w[2] + w[3] - p.m2 * GRAVITY
    assert front * p.a == pytest.approx(rear * p.b)


def test_lifted_quarter_car_falls_freely_until_it_lands():
    """The road drops by 5 cm (4x the static tyre deflection) under a car at rest: the tyre
    unloads at once, and while it is off the road the only external force change is the
    lost static load, so the total momentum falls at (M1 + M2)*g (the suspension force is
    internal). The linear tyre instead pulls the wheel down with kt*5 cm."""
    q = QuarterCarParams(tyre_model='unilateral')
    j = q.corner
    w = (q.m1 + q.m2) * GRAVITY
    plant = make_plant('quarter_car', q)
    z0 = np.zeros(4)
    z0[j] = -0.05
    zero = np.zeros(4)
    p0 = 0.0
    t_air = 0.0
    lifted_before = 0
    landed = False
    dt = 5e-4       # the switch is explicit: the road ramp misses the wheel's kt*a*dt^2/2
    for _ in range(1000):
        plant.step(z0, zero, zero, dt)
        if plant.liftoff_steps[j] == lifted_before:
            landed = True
            break
        lifted_before = int(plant.liftoff_steps[j])
        t_air += dt
        out = plant.outputs()
        qd = out.q_dot
        momentum = q.m1 * qd[0] + q.m2 * qd[1]
        assert momentum == pytest.approx(p0 - w * t_air, rel=5e-3)
        assert out.tyre_force[j] <= w * (1 + 0.02)   # contact force >= -2 % of the load
    # the wheel must fall the gap 5 cm - W/kt; the extending suspension spring only slows
    # it, so its acceleration is at most W/M2 and the flight lasts at least this long
    gap = 0.05 - w / q.kt
    assert landed and t_air >= math.sqrt(2 * gap * q.m2 / w) - dt
    lin = make_plant('quarter_car', QuarterCarParams())
    lin.step(z0, zero, zero, DT)
    assert lin.outputs().tyre_force[j] > 2 * w       # the bilateral tyre pulls
    assert lin.liftoff_steps[j] == 0


def test_unilateral_equals_linear_while_the_wheels_stay_on_the_road():
    rng = np.random.default_rng(0)
    lin = make_plant('full_car', FullCarParams())
    uni = make_plant('full_car', FullCarParams(tyre_model='unilateral'))
    for k in range(500):
        z0 = 1e-3 * np.sin(2 * np.pi * 1.5 * k * DT + np.arange(4))
        zd = 1e-3 * 2 * np.pi * 1.5 * np.cos(2 * np.pi * 1.5 * k * DT + np.arange(4))
        fd = rng.normal(scale=50.0, size=4)
        lin.step(z0, zd, fd, DT)
        uni.step(z0, zd, fd, DT)
    assert np.array_equal(lin.state, uni.state)
    assert not uni.liftoff_steps.any()


def test_batch_engine_steps_the_unilateral_plant_and_reports_liftoff():
    batch = pytest.importorskip('fd_bringup.batch.engine')
    from fd_bringup.analysis import metrics as mt
    ov = {'plant': {'quarter_car.tyre_model': 'unilateral'}}
    run = batch.simulate(batch.load('quarter_car_bump_20', overrides=ov, duration=1.0))
    meta = run['meta']
    assert meta['loop'] == 'python' and meta['tyre_model'] == 'unilateral'
    w = meta['static_tyre_load'][3]
    assert w == pytest.approx((165.0 + 20.0) * GRAVITY)
    # the unilateral contact force stays (within the explicit switch) compressive
    assert np.max(run['tyre_force'][:, 3]) <= 1.05 * w
    lin = batch.simulate(batch.load('quarter_car_bump_20', duration=1.0))
    m = mt.comfort_metrics(lin['t'], lin, static_tyre_load=lin['meta']['static_tyre_load'])
    assert lin['meta']['loop'] == 'compiled' and 'liftoff_count_rr' in m
