"""controller.velocity_source in the bring-up (no ROS): the scenario check, the lockstep
master's readiness conditions and the batch engine's extras follow needs_state with the
velocity source; an unknown source is refused by the scenario's validation."""

import numpy as np
import pytest
from fd_bringup.batch import engine as batch
from fd_bringup.graph import ready_topics
from fd_bringup.scenario import ScenarioError


def test_ready_topics_wait_for_plant_state_with_the_plant_velocity():
    assert 'plant/state' not in ready_topics(False, 'balance_logic')
    assert 'plant/state' not in ready_topics(False, 'balance_logic', 'project', 'auto')
    assert 'plant/state:1:1' in ready_topics(False, 'balance_logic', 'project', 'plant')
    assert 'plant/state:1:1' in ready_topics(False, 'balance_logic', 'thesis')
    assert 'plant/state' not in ready_topics(False, 'balance_logic', 'thesis',
                                             'differentiator')
    assert 'plant/state' not in ready_topics(False, 'passive', 'project', 'plant')


def test_the_plant_velocity_needs_plant_state_at_every_step():
    ov = {'controller': {'velocity_source': 'plant'}, 'plant': {'state_decimation': 2}}
    with pytest.raises(ScenarioError, match='state_decimation'):
        batch.load('quarter_car_random_50', None, ov, duration=0.1)
    batch.load('quarter_car_random_50', None,
               {'controller': {'velocity_source': 'differentiator'},
                'plant': {'state_decimation': 2}}, duration=0.1)


def test_an_unknown_velocity_source_is_refused():
    with pytest.raises(Exception, match='velocity_source'):
        batch.load('quarter_car_random_50', None,
                   {'controller': {'velocity_source': 'transducer'}}, duration=0.1)


def test_the_plant_velocity_changes_the_run_and_auto_does_not():
    def run(ctrl):
        scn = batch.load('quarter_car_random_50', None,
                         {'controller': ctrl, 'plant': {'sensor.enabled': True,
                                                        'sensor.noise_std': 2e-4}},
                         duration=0.3)
        return batch.simulate(scn)
    ref = run({})
    auto = run({'velocity_source': 'auto'})
    diff = run({'velocity_source': 'differentiator'})
    plant = run({'velocity_source': 'plant'})
    for key in ('working_space', 'friction_force', 'fn_demand'):
        assert np.array_equal(ref[key], auto[key], equal_nan=True), key
        assert np.array_equal(ref[key], diff[key], equal_nan=True), key
    assert not np.array_equal(ref['fn_demand'], plant['fn_demand'], equal_nan=True)
