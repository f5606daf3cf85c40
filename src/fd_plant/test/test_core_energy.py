"""Energy: conservation without damping, and the dissipation bound with dry friction."""

import math

import numpy as np
import pytest
from fd_plant.core import FullCarParams, OneDofParams, QuarterCarParams, make_plant

UNDAMPED = {
    'one_dof': OneDofParams(zeta=0.0),
    'quarter_car': QuarterCarParams(zeta=0.0, c0=0.0),
    'full_car': FullCarParams(c_corner=(0.0,) * 4, c0=0.0),
}


@pytest.mark.parametrize('model', list(UNDAMPED))
def test_energy_conserved_without_damping_or_input(model):
    plant = make_plant(model, UNDAMPED[model])
    rng = np.random.default_rng(7)
    plant.reset(rng.normal(size=plant.n_x) * 0.01)
    e0 = plant.energy()
    zero = np.zeros(4)
    dt = 1e-3
    worst = 0.0
    for k in range(10_000):   # 10 s
        plant.step(zero, zero, zero, dt)
        if k % 50 == 0:
            worst = max(worst, abs(plant.energy() - e0))
    assert worst <= 1e-6 * e0
    assert plant.time == pytest.approx(10.0)


def test_energy_matches_hand_formula_quarter_car():
    p = QuarterCarParams()
    plant = make_plant('quarter_car', p)
    x = np.array([0.01, -0.002, 0.3, -0.1])
    z0 = np.array([0.0, 0.0, 0.0, 0.004])
    plant.reset(x, z0=z0)
    want = (0.5 * p.m1 * x[2] ** 2 + 0.5 * p.m2 * x[3] ** 2 + 0.5 * p.ks * (x[0] - x[1]) ** 2
            + 0.5 * p.kt * (x[1] - z0[3]) ** 2)
    assert plant.energy() == pytest.approx(want, rel=1e-14)


def _friction_run(model: str, params, force: float, dt: float, t_end: float):
    """Sine road at the rr corner (all corners for the full car), dry friction at every
    corner opposing the working-space rate, no viscous or tyre damping."""
    plant = make_plant(model, params)
    w, amp = 2 * math.pi * 1.8, 0.02
    phase = np.array([0.0, 0.4, 1.1, 1.7])
    mask = np.ones(4) if model == 'full_car' else np.array([0.0, 0.0, 0.0, 1.0])

    def road(t):
        # Secant rate: the held ramp ends on the next sample, so the plant's road is the
        # continuous piecewise-linear interpolant and no energy enters through road jumps.
        z_now = mask * amp * np.sin(w * t + phase)
        z_next = mask * amp * np.sin(w * (t + dt) + phase)
        return z_now, (z_next - z_now) / dt

    plant.reset(z0=road(0.0)[0])       # start at rest on the road
    e0 = plant.energy()
    tyre_start = plant.outputs().tyre_force
    work_road = w_fric = 0.0
    excess = []
    for k in range(int(round(t_end / dt))):
        z0, z0d = road(k * dt)
        o = plant.outputs()
        fd = -force * np.sign(o.working_space_rate)
        ws0 = o.working_space
        plant.step(z0, z0d, fd, dt)
        o = plant.outputs()
        w_fric += float(fd @ (o.working_space - ws0))   # exact: fd is held over the step
        # The road pushes the tyre with -tyre_force (c0 = 0); its power is that . z0_dot,
        # integrated by the trapezoidal rule (z0_dot is held over the step).
        work_road += 0.5 * dt * float(-(tyre_start + o.tyre_force) @ z0d)
        tyre_start = o.tyre_force
        excess.append(plant.energy() - (e0 + work_road))
    return np.array(excess), work_road, w_fric, plant.energy() - e0


@pytest.mark.parametrize('model,params', [
    ('quarter_car', QuarterCarParams(zeta=0.0, c0=0.0)),
    ('full_car', FullCarParams(c_corner=(0.0,) * 4, c0=0.0)),
])
def test_friction_never_adds_energy(model, params):
    excess, work_road, w_fric, d_energy = _friction_run(model, params, 60.0, 2e-4, 3.0)
    scale = abs(work_road) + abs(w_fric)
    assert w_fric < -0.05 * scale              # friction does dissipate noticeably
    assert np.all(excess <= 1e-4 * scale)      # E(t) <= E0 + W_road(t) (quadrature slack)
    # Bookkeeping closes: the only other work is the friction's.
    assert d_energy == pytest.approx(work_road + w_fric, abs=1e-5 * scale)
