"""Batch engine: the cores coupled as the lockstep graph couples them.

Tested against physics and against the cores run by hand, never against stored numbers.
"""

import math

import numpy as np
import pytest
from fd_bringup.batch import engine as batch
from fd_common.lockstep import dt_ns
from fd_plant.core import make_plant

SHORT = 0.6   # s of simulated time per run: fast tests


def _load(name, variant=None, overrides=None, duration=SHORT):
    return batch.load(name, variant, overrides, duration=duration)


def _plant_only(scn, x0=None):
    """The road and the plant cores stepped by hand with zero damper force (from the state
    ``x0`` set by hand with ``Plant.reset``, else from the plant's own start)."""
    vals = scn.nodes['/plant']
    road = batch.road_model(scn.nodes['/road'])
    plant = make_plant(vals['model'], batch.plant_model_params(vals))
    if x0 is not None:
        plant.reset(np.asarray(x0, dtype=float))
    n = int(round(scn.duration * scn.exchange_rate))
    step = dt_ns(scn.exchange_rate)
    ws, acc = [], []
    for k in range(n):
        z0, zd = road.sample(k * step * 1e-9)
        out = plant.outputs()
        ws.append(out.working_space.copy())
        acc.append(out.cg_acc)
        plant.step(z0, zd, np.zeros(4), 1.0 / vals['rate'])
    return np.array(ws), np.array(acc)


@pytest.mark.parametrize('name', ['quarter_car_random_50', 'full_car_bump_rr_20'])
def test_passive_batch_equals_plant_core_with_zero_friction(name):
    scn = _load(name, 'passive')
    run = batch.simulate(scn)
    ws, acc = _plant_only(scn)
    assert np.array_equal(run['working_space'], ws)
    assert np.array_equal(run['cg_acc'], acc)
    assert np.all(run['friction_force'] == 0.0)
    assert run['t'].shape == (int(round(SHORT * scn.exchange_rate)),)


FREE = {'road': {'mode': 'zero'}, 'plant': {'initial_body_displacement': 0.2}}


def test_initial_body_displacement_is_the_first_record_and_the_core_run_by_hand():
    """§4.5 free response: body 0.2 m above its equilibrium, wheel at equilibrium, at rest,
    level road. The batch run starts there and is the plant core reset by hand to
    [x1, x2, x1_dot, x2_dot] = [0.2, 0, 0, 0] and stepped without friction, bit for bit."""
    scn = _load('quarter_car_random_50', 'passive', FREE)
    assert scn.nodes['/plant']['initial_body_displacement'] == 0.2
    run = batch.simulate(scn)
    assert np.array_equal(run['q'][0], [0.2, 0.0])
    assert run['working_space'][0, 3] == pytest.approx(0.2)
    assert run['tyre_force'][0, 3] == 0.0 and np.all(run['road'] == 0.0)
    ws, acc = _plant_only(scn, [0.2, 0.0, 0.0, 0.0])
    assert np.array_equal(run['working_space'], ws)
    assert np.array_equal(run['cg_acc'], acc)
    # the default (0) is the static equilibrium, the plant's own start
    ref = batch.simulate(_load('quarter_car_random_50', 'passive', {'road': {'mode': 'zero'}}))
    assert np.all(ref['q'] == 0.0) and np.all(ref['working_space'] == 0.0)


def test_initial_body_displacement_with_the_pad_and_the_full_car():
    # controlled quarter car (compiled loop, friction on): starts displaced, only dissipates
    run = batch.simulate(_load('quarter_car_random_50', None, FREE))
    assert np.array_equal(run['q'][0], [0.2, 0.0])
    assert np.all(run['friction_force'] * run['working_space_rate'] <= 0.0)
    assert np.any(run['friction_force'] != 0.0)
    # 7-DOF: the body bounce z only; wheels, axle, pitch and roll at equilibrium
    car = batch.simulate(_load('full_car_random_50', 'passive', FREE, duration=0.1))
    assert car['q'][0, 0] == 0.2 and np.all(car['q'][0, 1:] == 0.0)
    assert car['cg_disp'][0] == pytest.approx(0.2)


def test_pruned_drives_do_not_change_the_plant():
    # quarter car: the three corners the plant ignores have zero input columns, so not
    # integrating their drives must leave every plant signal bit-identical
    scn = _load('quarter_car_random_50')
    a = batch.simulate(scn)
    b = batch.simulate(scn, all_drives=True)
    assert a['meta']['drives_integrated'] == ['rr']
    assert b['meta']['drives_integrated'] == ['fl', 'fr', 'rl', 'rr']
    for key in ('working_space', 'cg_acc', 'tyre_force', 'current', 'fn_demand'):
        assert np.array_equal(a[key], b[key]), key
    assert np.array_equal(a['friction_force'][:, 3], b['friction_force'][:, 3])
    assert np.all(np.isnan(a['normal_force'][:, :3]))


def test_runs_are_deterministic():
    scn = _load('full_car_random_50', duration=0.4)
    a = batch.simulate(scn)
    b = batch.simulate(scn)
    for key, v in a.items():
        if key != 'meta':
            assert np.array_equal(v, b[key], equal_nan=True), key


def test_friction_damper_only_dissipates():
    # reading (a) of th. 4.3: Fd * x_dot <= 0 at every exchange instant and corner
    run = batch.simulate(_load('full_car_random_50', duration=1.0))
    p = run['friction_force'] * run['working_space_rate']
    assert np.all(p <= 0.0)
    assert np.any(p < 0.0)
    # and the pad force never exceeds mu times the normal force
    assert np.all(np.abs(run['friction_force']) <= 0.4 * np.nanmax(run['normal_force']) + 1e-9)


def test_currents_are_held_between_controller_samples():
    scn = _load('quarter_car_random_50')
    run = batch.simulate(scn)
    decim = int(round(scn.exchange_rate / scn.controller_rate))
    cur = run['current'][:, 3]
    blocks = cur.reshape(-1, decim)
    assert np.all(blocks == blocks[:, :1])
    assert np.unique(blocks[:, 0]).size > 1       # the controller does act


def test_semi_active_reduces_resonant_body_motion():
    # balance logic at the 1.5 Hz body resonance of the quarter car: the RMS acceleration
    # must fall below the passive one (the physics the thesis's figure 5.4 shows)
    ov = {'road': {'mode': 'four_poster', 'pattern': 'single', 'single_corner': 'rr',
                   'amplitude': 0.02, 'frequency': 1.4}}
    pas = batch.simulate(_load('quarter_car_random_50', 'passive', ov, duration=4.0))
    sem = batch.simulate(_load('quarter_car_random_50', None, ov, duration=4.0))
    m = pas['t'] >= 2.0
    assert np.std(sem['cg_acc'][m]) < np.std(pas['cg_acc'][m])


def test_fault_schedule_bias_reaches_the_controller_input():
    scn = _load('quarter_car_random_50')
    run = batch.simulate(scn, faults=[(0.3, 'plant', {'fault.ws_bias': [0.0, 0.0, 0.0, 0.004]})])
    # the sensor is read on the steps the plant publishes plant/working_space (in lockstep
    # scenarios: the controller's samples) and held in between
    ws_rate = scn.nodes['/plant']['ws_publish_rate']
    assert ws_rate == scn.controller_rate
    read = run['step'] % int(round(scn.exchange_rate / ws_rate)) == 0
    err = run['working_space_measured'][:, 3] - run['working_space'][:, 3]
    t = run['t']
    assert np.all(err[read & (t < 0.3 - 1e-9)] == 0.0)
    assert np.allclose(err[read & (t >= 0.3 - 1e-9)], 0.004, atol=1e-12)
    held = np.flatnonzero(~read)
    meas = run['working_space_measured']
    assert np.array_equal(meas[held], meas[held - 1])


def test_stuck_valve_fault_holds_the_current():
    scn = _load('quarter_car_random_50')
    run = batch.simulate(scn, faults=[(0.2, '/rr/drive', {'fault.stuck': True,
                                                           'fault.stuck_position': 0.5})])
    t = run['t']
    assert np.all(run['current'][t >= 0.2 - 1e-9, 3] == pytest.approx(0.5))


def test_overrides_are_validated_and_mirrored_to_the_controller_map():
    scn = _load('quarter_car_random_50', None, {'drive': {'cracking_pressure': 4.0e6}})
    assert scn.nodes['/rr/drive']['cracking_pressure'] == 4.0e6
    assert scn.nodes['/controller']['drive.cracking_pressure'] == 4.0e6
    with pytest.raises(Exception, match='mu'):
        _load('quarter_car_random_50', None, {'drive': {'mu': -1.0}})


def test_shared_supply_option_runs_and_dissipates():
    run = batch.simulate(_load('full_car_random_50', duration=0.4), supply='shared')
    assert run['meta']['supply'] == 'shared'
    ps = run['supply_pressure']
    assert np.all(ps == ps[:, :1])                  # one supply pressure for all four
    assert np.all(run['friction_force'] * run['working_space_rate'] <= 0.0)


def test_record_every_decimates_the_record():
    scn = _load('quarter_car_random_50', 'passive')
    full = batch.simulate(scn)
    dec = batch.simulate(scn, record_every=5)
    assert np.array_equal(dec['working_space'], full['working_space'][::5])
    assert np.allclose(dec['t'], full['t'][::5])


def test_rms_summary_and_benchmark_helpers():
    run = batch.simulate(_load('quarter_car_random_50', duration=0.4))
    s = batch.rms_summary(run)
    assert s['rms_cg_acc'] > 0.0 and all(math.isfinite(v) for v in s.values())
    assert batch.batch_rtf('quarter_car', 0.1) > 0.0
