"""Short cross-validation: the lockstep graph (composed, recorded) and the batch engine give
the same run, step for step (the long version is scripts/cross_validate.py)."""

import json

import numpy as np
import pytest

pytestmark = pytest.mark.graph


@pytest.mark.parametrize('overrides', [
    None,
    # reading (b) of the frictional memory (Python pad) and the thesis's signal chain (ideal
    # rate from plant/state, linear demand map)
    {'drive': {'friction_memory': 'velocity_sign'}, 'controller': {'signal_chain': 'thesis'}},
    # the plant velocity with the project's demand map (controller.velocity_source plant, the
    # pilot rig's velocity transducer of §5.4): the controller subscribes plant/state
    {'controller': {'velocity_source': 'plant'}},
], ids=['default', 'memory_b_thesis_chain', 'plant_velocity'])
def test_lockstep_graph_equals_batch_engine(tmp_path, overrides):
    run_arrays = pytest.importorskip('fd_bringup.analysis.run_arrays')
    pytest.importorskip('rclpy')
    pytest.importorskip('fd_bringup.bag.recorder')
    from fd_bringup.batch import engine as batch
    from fd_bringup.graph import run_graph
    from fd_bringup.scenario import load_scenario

    scn = (load_scenario('quarter_car_random_50', duration=0.6) if overrides is None
           else batch.load('quarter_car_random_50', None, overrides, duration=0.6))
    record = {'output': str(tmp_path / 'bag'), 'storage': 'mcap',
              'metadata_json': json.dumps({'scenario': scn.as_dict(), 'mode': 'lockstep'},
                                          default=list)}
    res = run_graph(scn, mode='lockstep', process_model='composed', out_dir=tmp_path / 'r',
                    record=record, log=lambda s: None)
    g = run_arrays.load_run_arrays(res.bag)
    b = batch.simulate(scn)
    steps = np.intersect1d(b['step'], g['step'])
    assert steps.size >= 290
    ib = np.isin(b['step'], steps)
    ig = np.isin(g['step'], steps)
    for key in ('cg_acc', 'working_space', 'tyre_force'):
        assert np.array_equal(b[key][ib], g[key][ig]), key
    assert np.array_equal(b['friction_force'][ib, 3], g['friction_force'][ig, 3])
    rb = batch.rms_summary({k: (v[ib] if isinstance(v, np.ndarray) else v) for k, v in b.items()})
    assert rb['rms_friction_force_rr'] > 0.0
