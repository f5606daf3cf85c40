"""Discretisation: exact vs RK4 convergence, sub-steps, dt changes, API errors."""

import dataclasses
import math

import numpy as np
import pytest
from fd_plant.core import (
    PRESETS,
    FullCarParams,
    PlantError,
    QuarterCarParams,
    discretise,
    make_plant,
    state_space,
)


def _drive(plant, dt: float, t_end: float) -> np.ndarray:
    """Sine road, constant-per-step friction-like force; returns the final state."""
    w = 2 * math.pi * 3.0
    for k in range(int(round(t_end / dt))):
        t = k * dt
        z0 = 0.01 * np.sin(w * t + np.arange(4))
        z0d = 0.01 * w * np.cos(w * t + np.arange(4))
        fd = np.array([80.0, -40.0, 20.0, -100.0]) * math.cos(2 * math.pi * t)
        plant.step(z0, z0d, fd, dt)
    return plant.state


@pytest.mark.parametrize('model,preset', [('full_car', 'orion_literal'),
                                          ('quarter_car', 'quarter_appendix_d')])
def test_rk4_converges_to_exact_at_fourth_order(model, preset):
    p = PRESETS[preset]
    rk = dataclasses.replace(p, integrator='rk4')
    dts = [2e-3, 1e-3, 5e-4]
    errors = []
    for dt in dts:
        exact = _drive(make_plant(model, p), dt, 0.4)
        approx = _drive(make_plant(model, rk), dt, 0.4)
        errors.append(np.linalg.norm(approx - exact) / np.linalg.norm(exact))
    orders = [math.log2(errors[i] / errors[i + 1]) for i in range(len(errors) - 1)]
    assert errors[-1] < 1e-5
    for order in orders:
        assert 3.5 < order < 4.5, (errors, orders)


def test_rk4_substeps_converge_too():
    p = dataclasses.replace(PRESETS['orion_literal'], integrator='rk4')
    exact = _drive(make_plant('full_car'), 5e-3, 0.2)
    errs = []
    for sub in (1, 2, 4):
        plant = make_plant('full_car', dataclasses.replace(p, substeps=sub))
        errs.append(np.linalg.norm(_drive(plant, 5e-3, 0.2) - exact))
    assert errs[0] / errs[1] > 12 and errs[1] / errs[2] > 12


def test_exact_substeps_change_nothing():
    a = _drive(make_plant('full_car'), 2e-3, 0.3)
    b = _drive(make_plant('full_car', FullCarParams(substeps=7)), 2e-3, 0.3)
    np.testing.assert_allclose(a, b, rtol=1e-10, atol=1e-14)


def test_discretise_matches_fine_rk4_on_held_inputs():
    a, b, _, _ = state_space(QuarterCarParams())
    phi, gamma = discretise(a, b, 0.01)
    x0 = np.array([0.01, 0.0, 0.0, 0.1])
    u = np.concatenate([[0, 0, 0, 0.002], [0, 0, 0, 0.05], [0, 0, 0, 30.0]])
    x = x0.copy()
    n = 2000
    h = 0.01 / n
    for i in range(n):        # fine RK4 with the road ramp z0 + z0_dot t
        t = i * h

        def f(tt, xx):
            uu = u.copy()
            uu[:4] += uu[4:8] * tt
            return a @ xx + b @ uu
        k1 = f(t, x)
        k2 = f(t + h / 2, x + h / 2 * k1)
        k3 = f(t + h / 2, x + h / 2 * k2)
        k4 = f(t + h, x + h * k3)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    np.testing.assert_allclose(phi @ x0 + gamma @ u, x, rtol=1e-10, atol=1e-15)


def test_changing_dt_is_exact_and_time_advances():
    p1 = make_plant('quarter_car')
    p2 = make_plant('quarter_car')
    p1.reset(np.array([0.01, 0.0, 0.0, 0.0]))
    p2.reset(np.array([0.01, 0.0, 0.0, 0.0]))
    zero = np.zeros(4)
    for dt in (1e-3, 2e-3, 1e-3, 5e-4, 5e-4):
        p1.step(zero, zero, zero, dt)
    p2.step(zero, zero, zero, 5e-3)
    np.testing.assert_allclose(p1.state, p2.state, rtol=1e-12, atol=1e-16)
    assert p1.time == pytest.approx(5e-3)


def test_reset_and_bad_arguments():
    plant = make_plant('full_car', 'orion_wheelbase')
    with pytest.raises(PlantError, match='dt'):
        plant.step(np.zeros(4), np.zeros(4), np.zeros(4), 0.0)
    with pytest.raises(PlantError, match='x0'):
        plant.reset(np.zeros(3))
    with pytest.raises(PlantError, match='model'):
        make_plant('half_car')
    with pytest.raises(PlantError, match='params'):
        make_plant('quarter_car', PRESETS['orion_literal'])
    plant.reset(np.ones(14) * 1e-3, time=2.0)
    assert plant.time == 2.0 and plant.state[0] == 1e-3
    assert plant.model_name == 'full_car'
