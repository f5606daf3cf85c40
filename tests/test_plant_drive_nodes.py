"""fd_plant and fd_drive nodes as processes in the graph, checked against their cores."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from fd_bringup.graph import run_graph
from fd_bringup.probe import BackgroundProbe
from fd_bringup.scenario import load_scenario
from fd_common.corners import CORNERS

from fd_msgs.msg import DamperMotion, FrictionForce, WorkingSpace

pytestmark = pytest.mark.graph


def _bounce_params(tmp: Path) -> str:
    p = tmp / 'bounce.yaml'
    p.write_text(yaml.safe_dump({
        'road': {'ros__parameters': {'mode': 'four_poster', 'pattern': 'bounce',
                                     'amplitude': 0.01, 'frequency': 2.0}}}))
    return str(p)


def test_plant_answers_2hz_bounce_with_the_core_amplitude(domain, tmp_path):
    scn = load_scenario('full_car_random_50', variant='passive', duration=6.0,
                        params_file=_bounce_params(tmp_path))
    bp = BackgroundProbe(domain, {'plant/working_space': WorkingSpace}, lockstep=True)
    try:
        run_graph(scn, mode='lockstep', process_model='per-node', out_dir=tmp_path / 'g',
                  domain=domain, ready_extra='plant/working_space:1:1')
        time.sleep(0.3)
    finally:
        bp.close()
    ws = {int(m.step): np.array(m.x) for _, m in bp.boxes['plant/working_space']}
    # the same plant core in-process with the same road samples and zero corner forces
    from fd_common.schema import build
    from fd_plant.core import make_plant, params_from_flat
    from fd_road.core import RoadModel, RoadParams
    vals = scn.nodes['/plant']
    plant = make_plant('full_car', params_from_flat(
        'full_car', {k: v for k, v in vals.items() if k.startswith('full_car.')}))
    road = RoadModel(build(RoadParams, {k: v for k, v in scn.nodes['/road'].items()
                                        if k in RoadParams.__dataclass_fields__}))
    dt = 1.0 / scn.exchange_rate
    ref = [plant.outputs().working_space.copy()]
    for k in range(3000):
        z0, zd = road.sample(k * dt)
        plant.step(z0, zd, np.zeros(4), dt)
        ref.append(plant.outputs().working_space.copy())
    steps = [k for k in sorted(ws) if 2000 <= k <= 3000]      # last 2 s: steady state
    assert len(steps) > 150      # lockstep: published at the controller's samples (100 Hz)
    got = np.array([ws[k] for k in steps])
    want = np.array([ref[k] for k in steps])
    amp_got = (got.max(axis=0) - got.min(axis=0)) / 2
    amp_want = (want.max(axis=0) - want.min(axis=0)) / 2
    assert np.all(amp_want > 1e-4)
    np.testing.assert_allclose(amp_got, amp_want, rtol=1e-6)
    # bounce is symmetric left/right
    assert abs(amp_got[0] - amp_got[1]) < 1e-9 and abs(amp_got[2] - amp_got[3]) < 1e-9


def test_four_drives_beside_the_plant_are_dissipative(domain, tmp_path):
    scn = load_scenario('full_car_random_50', duration=3.0)
    topics = {}
    for c in CORNERS:
        topics[f'/{c}/friction_force'] = FrictionForce
        topics[f'/{c}/damper_motion'] = DamperMotion
    bp = BackgroundProbe(domain, topics, lockstep=True)
    try:
        run_graph(scn, mode='lockstep', process_model='per-node', out_dir=tmp_path / 'd',
                  domain=domain)
        time.sleep(0.3)
    finally:
        bp.close()
    for c in CORNERS:
        f = {int(m.step): m for _, m in bp.boxes[f'/{c}/friction_force']}
        mo = {int(m.step): m for _, m in bp.boxes[f'/{c}/damper_motion']}
        common = sorted(set(f) & set(mo))
        assert len(common) > 500, c
        power = np.array([f[k].friction_force * mo[k].x_dot for k in common])
        fn = np.array([f[k].normal_force for k in common])
        assert np.all(fn >= 0.0)
        assert np.all(power <= 1e-12), (c, power.max())     # friction never injects energy
        assert np.abs([f[k].friction_force for k in common]).max() > 50.0, c
