"""Lockstep determinism: identical payloads run to run and composed == per-node; and the
lockstep graph against the cores run directly (the batch engine, no ROS)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from fd_bringup.graph import run_graph
from fd_bringup.scenario import load_scenario

from fd_msgs.msg import FrictionForce, ValveCommand, VehicleState, WorkingSpace

pytestmark = pytest.mark.graph

TOPICS = {'plant/state': VehicleState, 'plant/working_space': WorkingSpace,
          '/rr/valve_current': ValveCommand, '/fl/friction_force': FrictionForce}


def canonical(msg):
    """Field values of a message as bytes/str (the wire form has uninitialised CDR padding,
    so equal messages need not be byte-equal on the wire)."""
    if hasattr(msg, 'get_fields_and_field_types'):
        return tuple((f, canonical(getattr(msg, f))) for f in msg.get_fields_and_field_types())
    if isinstance(msg, np.ndarray):
        return msg.tobytes()
    if isinstance(msg, (list, tuple)):
        return tuple(canonical(v) for v in msg)
    if isinstance(msg, float):
        return np.float64(msg).tobytes()
    return msg


def _payloads(domain: int, tmp: Path, process_model: str, name: str,
              scenario: str = 'full_car_random_50', duration: float = 2.0):
    """Every step's payload of the compared topics, from the run's own bag: the nodes
    capture what they publish (fd_common.capture), so the bag holds every sample however
    loaded the machine is (an observer in another process may miss samples when a composed
    graph outruns it)."""
    from fd_bringup.bag import bagio
    from rclpy.serialization import deserialize_message

    from fd_bringup import procs
    scn = load_scenario(scenario, duration=duration)
    # a domain of its own per run: the participants of the run before, closed but still in
    # discovery until their leases end, must not stand in this run's matching count
    domain = procs.allocate_domain()
    try:
        run_graph(scn, mode='lockstep', process_model=process_model, out_dir=tmp / name,
                  domain=domain,
                  record={'output': str(tmp / name / 'bag')})
    finally:
        procs.release_domain(domain)
    n_steps = int(round(duration * scn.exchange_rate))
    out: dict[str, dict] = {t: {} for t in TOPICS}
    names = {'/' + t.lstrip('/'): t for t in TOPICS}
    for rec in bagio.iterate(tmp / name / 'bag', list(names)):
        t = names[rec.topic]
        m = deserialize_message(rec.data, TOPICS[t])
        # header stamps are sim time (step * dt), so whole payloads must match; steps past
        # the end are cut (nodes may run a few lookahead steps while stopping)
        if m.step <= n_steps:
            out[t][int(m.step)] = canonical(m)
    return out


def _same(a: dict, b: dict, n_min: int) -> bool:
    """Equal payloads on every step of both runs (at least ``n_min`` of them)."""
    common = sorted(set(a) & set(b))
    assert len(common) >= n_min, (len(a), len(b), len(common))
    return all(a[k] == b[k] for k in common)


def test_two_lockstep_runs_identical_and_composed_equals_per_node(domain, tmp_path):
    a = _payloads(domain, tmp_path, 'per-node', 'a')
    b = _payloads(domain, tmp_path, 'per-node', 'b')
    c = _payloads(domain, tmp_path, 'composed', 'c')
    for t in TOPICS:
        # the controller's commands and its input (the measured working spaces) come at
        # the controller rate in lockstep, the rest every exchange step
        n_min = 150 if ('valve_current' in t or 'working_space' in t) else 500
        assert _same(a[t], b[t], n_min), f'{t}: per-node runs differ'
        assert _same(a[t], c[t], n_min), f'{t}: composed differs from per-node'


def _graph_states(scn, domain: int, tmp_path: Path) -> dict[int, VehicleState]:
    """``scn`` through the composed lockstep graph with its own bag: the recorded
    plant/state of every step (captured by the plant), however loaded."""
    from fd_bringup.bag import bagio
    from rclpy.serialization import deserialize_message
    run_graph(scn, mode='lockstep', process_model='composed', out_dir=tmp_path / 'g',
              domain=domain, record={'output': str(tmp_path / 'g' / 'bag')})
    states = {}
    for rec in bagio.iterate(tmp_path / 'g' / 'bag', ['/plant/state']):
        m = deserialize_message(rec.data, VehicleState)
        states[int(m.step)] = m
    return states


def test_lockstep_graph_matches_batch_engine(domain, tmp_path):
    """Same scenario through the ROS graph and through the cores directly (batch engine):
    RMS accelerations within 1 % (they are in fact bit-identical)."""
    from fd_bringup.batch.engine import simulate
    scn = load_scenario('full_car_random_50', duration=3.0)
    states = _graph_states(scn, domain, tmp_path)
    run = simulate(scn)
    batch_acc = np.asarray(run['cg_acc'])
    steps = [k for k in sorted(states) if k < len(batch_acc)]
    assert len(steps) >= 1500, len(steps)
    graph_acc = np.array([states[k].cg_acc for k in steps])
    rms_g = float(np.sqrt(np.mean(graph_acc ** 2)))
    rms_b = float(np.sqrt(np.mean(batch_acc[steps] ** 2)))
    assert np.array_equal(graph_acc, batch_acc[steps])   # bit-identical: same cores, order
    assert rms_g > 0
    assert abs(rms_g - rms_b) <= 0.01 * rms_b, (rms_g, rms_b)


def test_lockstep_graph_starts_from_the_initial_state_like_the_batch_engine(domain, tmp_path):
    """Plant ``initial_body_displacement`` (the §4.5 free response: body 0.2 m above its
    equilibrium, wheel at equilibrium, level road, relay SMC at the pad): the graph's first
    plant/state is that state, and graph and batch engine agree bit for bit."""
    from fd_bringup.batch import engine as batch
    from fd_bringup.studies import sliding_mode as sm
    variant, ov = sm._smc_ov('quarter_car', 'relay_smc', sm.FREE_ROAD_2DOF, body_x0=0.2)
    scn = batch.load('quarter_car_random_50', variant, ov, duration=1.0)
    states = _graph_states(scn, domain, tmp_path)
    assert list(states[0].q) == [0.2, 0.0] and list(states[0].q_dot) == [0.0, 0.0]
    run = batch.simulate(scn)
    steps = [k for k in sorted(states) if k < len(run['t'])]
    assert len(steps) >= 450, len(steps)
    assert np.array_equal(np.array([states[k].q for k in steps]), run['q'][steps])
    assert np.array_equal(np.array([states[k].cg_acc for k in steps]), run['cg_acc'][steps])
    assert np.any(np.array([states[k].friction_force[3] for k in steps]) != 0.0)
