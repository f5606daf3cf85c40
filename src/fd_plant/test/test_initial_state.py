"""Plant parameter ``initial_body_displacement``: the free response of a displaced sprung mass
(thesis §4.4 1-DOF, §4.5 2-DOF: the body displaced, the wheel at its equilibrium, at rest).

Physics checks, not stored numbers."""

import math

import numpy as np
import pytest
from fd_common.schema import ParameterError, validate_mapping
from fd_plant.core import QuarterCarParams, make_plant
from fd_plant.params import (
    apply_initial_state,
    build_model_params,
    initial_state,
    node_specs,
    plant_specs,
)

D = 0.2   # m, the thesis's initial displacement (§4.4, §4.5)


def _values(model, **extra):
    vals = validate_mapping(node_specs(), {'model': model, **extra}, strict=True)
    return vals


def _plant(model, **extra):
    vals = _values(model, **extra)
    plant = make_plant(model, build_model_params(vals))
    apply_initial_state(plant, vals)
    return plant, vals


def test_spec_is_a_read_only_si_float_with_a_default_of_equilibrium():
    spec = {s.name: s for s in plant_specs()}['initial_body_displacement']
    assert spec.kind == 'float' and spec.default == 0.0 and spec.unit == 'm'
    assert spec.read_only
    assert '§4.5' in spec.description and 'equilibrium' in spec.description


@pytest.mark.parametrize('bad', [math.nan, math.inf, -math.inf, 1.5, -1.5, 'up', [0.2], True])
def test_bad_values_refused_with_the_parameter_named(bad):
    with pytest.raises(ParameterError) as e:
        _values('quarter_car', initial_body_displacement=bad)
    msg = str(e.value)
    assert msg.startswith('initial_body_displacement:') and '\n' not in msg


@pytest.mark.parametrize('model', ['one_dof', 'quarter_car', 'full_car'])
def test_default_start_is_the_static_equilibrium_bit_for_bit(model):
    """Default: no reset at all, so the plant is the one make_plant builds (bits unchanged)."""
    plant, vals = _plant(model)
    assert initial_state(vals, plant.n_x) is None
    ref = make_plant(model, build_model_params(vals))
    assert np.array_equal(plant.state, np.zeros(plant.n_x))
    rng = np.random.default_rng(3)
    for _ in range(200):
        z0 = rng.normal(size=4) * 0.01
        zd = rng.normal(size=4) * 0.1
        fd = rng.normal(size=4) * 50.0
        plant.step(z0, zd, fd, 2e-3)
        ref.step(z0, zd, fd, 2e-3)
    assert np.array_equal(plant.state, ref.state)
    assert np.array_equal(plant.output_vector(), ref.output_vector())


@pytest.mark.parametrize('model', ['one_dof', 'quarter_car', 'full_car'])
def test_sprung_mass_starts_displaced_everything_else_at_rest_and_at_equilibrium(model):
    plant, _ = _plant(model, initial_body_displacement=D)
    out = plant.outputs()
    assert out.q[0] == D and np.all(out.q[1:] == 0.0) and np.all(out.q_dot == 0.0)
    assert out.cg_disp == pytest.approx(D) and out.pitch == 0.0 and out.roll == 0.0
    assert plant.time == 0.0
    # the wheels (the 1-DOF base) are at their equilibrium: no tyre force, no rate anywhere
    assert np.all(out.unsprung_disp == 0.0) and np.all(out.tyre_force == 0.0)
    assert np.all(out.working_space_rate == 0.0)
    if model != 'full_car':   # single corner: the working space is the body displacement
        corner = plant.params.corner
        assert out.working_space[corner] == pytest.approx(D)


def test_quarter_car_initial_forces_are_the_suspension_spring_only():
    """x1 = d, x2 = 0 at rest: (N1) gives M1 x1'' = -ks d, (N2) M2 x2'' = +ks d (the tyre
    spring is unloaded: the wheel is at its equilibrium)."""
    plant, _ = _plant('quarter_car', initial_body_displacement=D)
    p = plant.params
    out = plant.outputs()
    assert out.q_ddot[0] == pytest.approx(-p.ks * D / p.m1, rel=1e-12)
    assert out.q_ddot[1] == pytest.approx(p.ks * D / p.m2, rel=1e-12)
    assert plant.energy() == pytest.approx(0.5 * p.ks * D ** 2, rel=1e-12)


def test_passive_2dof_free_response_dissipates_and_decays_to_equilibrium():
    """Body displaced, no friction, passive damping (zeta 0.25, level road): the mechanical
    energy never increases and the response decays to the static equilibrium."""
    plant, _ = _plant('quarter_car', initial_body_displacement=D)
    zero = np.zeros(4)
    e = [plant.energy()]
    for _ in range(5000):   # 10 s at 500 Hz
        plant.step(zero, zero, zero, 2e-3)
        e.append(plant.energy())
    e = np.array(e)
    assert np.all(np.diff(e) <= 1e-12 * e[0])
    assert e[-1] < 1e-6 * e[0]
    assert np.max(np.abs(plant.state)) < 1e-3 * D


def test_undamped_2dof_free_response_conserves_energy():
    vals = _values('quarter_car', initial_body_displacement=D)
    plant = make_plant('quarter_car', QuarterCarParams(zeta=0.0, c0=0.0))
    apply_initial_state(plant, vals)
    e0 = plant.energy()
    zero = np.zeros(4)
    worst = 0.0
    for _ in range(2500):
        plant.step(zero, zero, zero, 2e-3)
        worst = max(worst, abs(plant.energy() - e0))
    assert worst <= 1e-9 * e0
    assert e0 == pytest.approx(0.5 * plant.params.ks * D ** 2, rel=1e-12)
