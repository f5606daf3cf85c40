"""Quarter car and 1-DOF rig against closed-form physics."""

import math

import numpy as np
import pytest
from fd_plant.core import OneDofParams, QuarterCarParams, make_plant

RR = 3


def _analytic_quarter(p: QuarterCarParams, w: float) -> dict[str, complex]:
    """Complex amplitudes per unit road amplitude, solved by hand from (N1)-(N2)."""
    c = 2.0 * p.zeta * math.sqrt(p.ks * p.m1)
    s = 1j * w
    a11 = p.m1 * s * s + c * s + p.ks
    a12 = -(c * s + p.ks)
    a22 = p.m2 * s * s + c * s + p.ks + p.kt
    det = a11 * a22 - a12 * a12
    x1 = -a12 * p.kt / det
    x2 = a11 * p.kt / det
    return {'body_acc': s * s * x1, 'working_space': x1 - x2, 'tyre_force': p.kt * (x2 - 1.0)}


def _fit(t: np.ndarray, y: np.ndarray, w: float) -> complex:
    """Least-squares phasor of y over t (y ~ Re(Y exp(jwt)) + offset)."""
    basis = np.column_stack([np.cos(w * t), -np.sin(w * t), np.ones_like(t)])
    coef, *_ = np.linalg.lstsq(basis, y, rcond=None)
    return complex(coef[0], coef[1])


@pytest.mark.parametrize('freq', [1.0, 2.0, 3.0, 4.0, 5.0])
def test_transmissibility_matches_transfer_function(freq):
    p = QuarterCarParams()
    plant = make_plant('quarter_car', p)
    dt, amp, w = 1e-3, 0.01, 2.0 * math.pi * freq
    t_end, t_fit = 8.0, 3.0            # decay time 1/(zeta w1) ~ 0.5 s: transients gone
    n = int(round(t_end / dt))
    z0, z0d, fd = np.zeros(4), np.zeros(4), np.zeros(4)
    rec = {'body_acc': [], 'working_space': [], 'tyre_force': []}
    times = []
    for k in range(n):
        t = k * dt
        z0[RR] = amp * math.sin(w * t)
        z0d[RR] = amp * w * math.cos(w * t)
        plant.step(z0, z0d, fd, dt)
        if plant.time > t_end - t_fit:
            o = plant.outputs()
            times.append(plant.time)
            rec['body_acc'].append(o.corner_acc[RR])
            rec['working_space'].append(o.working_space[RR])
            rec['tyre_force'].append(o.tyre_force[RR])
            assert o.corner_acc[0] == 0.0 and o.working_space[1] == 0.0
    t_arr = np.array(times)
    # The road phasor is amp * exp(j(wt - pi/2)) for amp*sin(wt).
    ref = amp * np.exp(-0.5j * math.pi)
    h = _analytic_quarter(p, w)
    for name, values in rec.items():
        got = _fit(t_arr, np.array(values), w)
        want = ref * h[name]
        assert abs(got) == pytest.approx(abs(want), rel=0.01), name
        assert abs(np.angle(got / want)) < 0.02, name


def test_constant_damper_force_gives_static_deflection():
    p = QuarterCarParams(zeta=1.0, c0=50.0)
    plant = make_plant('quarter_car', p)
    f = 120.0
    fd = np.zeros(4)
    fd[RR] = f
    for _ in range(20):
        plant.step(np.zeros(4), np.zeros(4), fd, 0.5)
    o = plant.outputs()
    # Internal force pair: the spring balances it (extension f/ks); the wheel load and
    # the tyre force do not change, the body rises by f/ks.
    assert o.working_space[RR] == pytest.approx(f / p.ks, rel=1e-9)
    assert o.cg_disp == pytest.approx(f / p.ks, rel=1e-9)
    assert abs(o.unsprung_disp[RR]) < 1e-15
    assert abs(o.tyre_force[RR]) < 1e-9 and abs(o.road_force[RR]) < 1e-9
    assert abs(o.corner_acc[RR]) < 1e-9


def test_ramp_road_is_exact_for_any_step():
    """FOH: a road linear in time gives the same state whatever the exchange period."""
    p = QuarterCarParams(corner=0)
    v = 0.03  # m/s road rise
    results = []
    for dt in (0.05, 1e-3):
        plant = make_plant('quarter_car', p)
        n = int(round(0.5 / dt))
        for k in range(n):
            plant.step(np.full(4, v * k * dt), np.full(4, v), np.zeros(4), dt)
        results.append(plant.state)
    np.testing.assert_allclose(results[0], results[1], rtol=0, atol=1e-13)


def test_one_dof_free_response_matches_damped_oscillation():
    p = OneDofParams()
    plant = make_plant('one_dof', p)
    x0 = 0.2
    plant.reset(np.array([x0, 0.0]))
    wn = math.sqrt(p.k / p.m)
    z = p.zeta
    wd = wn * math.sqrt(1.0 - z * z)
    dt = 1e-3
    for k in range(1, 3001):
        plant.step(np.zeros(4), np.zeros(4), np.zeros(4), dt)
        if k % 100 == 0:
            t = k * dt
            want = x0 * math.exp(-z * wn * t) * (math.cos(wd * t)
                                                 + z * wn / wd * math.sin(wd * t))
            o = plant.outputs()
            assert o.working_space[3] == pytest.approx(want, abs=1e-12)
            # Acceleration from the equation of motion with the same state.
            acc = -(p.k * o.q[0] + p.c * o.q_dot[0]) / p.m
            assert o.corner_acc[3] == pytest.approx(acc, abs=1e-10)


def test_one_dof_base_motion_moves_everything_together():
    """A constant base offset is a rigid translation: no spring force, no acceleration."""
    plant = make_plant('one_dof', 'pilot_rig')
    plant.reset(np.array([0.02, 0.0]), z0=np.full(4, 0.02))
    plant.step(np.full(4, 0.02), np.zeros(4), np.zeros(4), 0.01)
    o = plant.outputs()
    assert o.working_space[3] == pytest.approx(0.0, abs=1e-15)
    assert o.unsprung_disp[3] == pytest.approx(0.02)
    assert o.corner_acc[3] == pytest.approx(0.0, abs=1e-12)
