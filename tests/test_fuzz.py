"""Bad input: every parameter of every node (service and YAML), malformed YAML and parameter
files, malformed messages, and the runtime read-only safety parameters."""

from __future__ import annotations

import math
import time
from pathlib import Path

import pytest
import yaml
from fd_bringup.faults.reliability import fuzz_graph_service, fuzz_yaml, message_fuzz
from fd_bringup.faults.schedule import FaultError, load_fault_file
from fd_bringup.scenario import ScenarioError, load_scenario

from fd_bringup import procs


@pytest.mark.graph
def test_every_parameter_refused_through_the_parameter_service(domain, tmp_path: Path):
    """Road, plant, four drives, controller, recorder, master (one composed process) and the
    fault relay: every live parameter gets out-of-range, NaN, +-inf, wrong-type, NOT_SET or
    (read-only ones) a valid value: 100 % refused with a one-line reason, values unchanged,
    processes alive."""
    r = fuzz_graph_service(domain=domain, work=tmp_path, log=lambda s: None)
    assert r['failures'] == [], r['failures'][:20]
    assert r['nodes'] == 10 and r['alive']
    assert r['cases'] == r['refused'] and r['refused_percent'] == 100.0
    cats = set()
    for n in r['per_node']:
        cats |= set(n['by_category'])
    assert {'nan', '+inf', '-inf', 'range', 'type', 'read-only', 'unset'} <= cats


def test_every_parameter_refused_through_yaml(tmp_path: Path):
    r = fuzz_yaml(work=tmp_path)
    assert r['failures'] == [], r['failures'][:20]
    assert r['cases'] > 1000 and r['refused_percent'] == 100.0


BAD_FILES = [
    ('syntax', 'road:\n  ros__parameters: {speed: [1, 2\n', 'malformed YAML'),
    ('tabs', 'road:\n\tros__parameters: {}\n', 'malformed YAML'),
    ('top-level list', '- 1\n- 2\n', 'mapping at the top level'),
    ('section not a mapping', 'road: 3\n', "section 'road' is not a mapping"),
    ('ros__parameters not a mapping', 'road:\n  ros__parameters: [1]\n',
     'ros__parameters is not a mapping'),
    ('unknown node', 'wheel:\n  ros__parameters: {x: 1}\n', 'matches no node'),
    ('unknown parameter', 'plant:\n  ros__parameters: {modle: full_car}\n',
     'modle: unknown parameter'),
    ('nan', '/**/drive:\n  ros__parameters: {mu: .nan}\n', 'not a finite number'),
    ('bare kind key', 'drive:\n  ros__parameters: {mu: 0.3}\n', 'every drive is /**/drive'),
    ('inf in array', 'plant:\n  ros__parameters: {fault: {ws_bias: [0, .inf, 0, 0]}}\n',
     'not a finite number'),
    ('wrong type', 'controller:\n  ros__parameters: {law: 3}\n', 'expected a string'),
    ('control characters', '\x00\x01\x02', 'malformed YAML'),
    ('not UTF-8', b'\xff\xfe\x00abc', 'not UTF-8'),
]


@pytest.mark.parametrize('label,text,needle', BAD_FILES, ids=[b[0] for b in BAD_FILES])
def test_malformed_parameter_files_are_one_line_errors(label, text, needle, tmp_path: Path):
    pf = tmp_path / 'p.yaml'
    pf.write_bytes(text.encode() if isinstance(text, str) else text)
    with pytest.raises(ScenarioError) as ei:
        load_scenario('full_car_random_50', params_file=str(pf))
    msg = str(ei.value)
    assert needle in msg and '\n' not in msg, msg


def test_malformed_scenario_and_fault_files(tmp_path: Path):
    cases = {
        'missing.yaml': None,
        'broken.yaml': 'fdsim: {duration: 2\nroad: {}\n',
        'negative.yaml': 'fdsim: {duration: -1}\n',
        'text_rate.yaml': 'fdsim: {exchange_rate: fast}\n',
    }
    for name, text in cases.items():
        p = tmp_path / name
        if text is not None:
            p.write_text(text)
        with pytest.raises(ScenarioError) as ei:
            load_scenario(str(p))
        assert '\n' not in str(ei.value) and Path(name).stem in str(ei.value), str(ei.value)
    bad = tmp_path / 'faults.yaml'
    bad.write_text('faults: [{at: 1.0, kill: /rr/drive\n')
    with pytest.raises((FaultError, ScenarioError)) as ei:
        load_fault_file(bad)
    assert 'malformed YAML' in str(ei.value) and '\n' not in str(ei.value)
    with pytest.raises(FaultError, match='cannot read'):
        load_fault_file(tmp_path / 'none.yaml')


@pytest.mark.graph
def test_node_parameter_file_errors_are_one_line(launch, tmp_path: Path):
    """A node started with a broken --params-file exits 2 with one 'error:' line, no
    traceback (rcl's parse error, a wrong type, NaN, a missing file)."""
    files = {
        'syntax': 'road:\n  ros__parameters: {speed: [1, 2\n',
        'type': 'road:\n  ros__parameters: {speed: "fast"}\n',
        'nan': 'road:\n  ros__parameters: {speed: .nan}\n',
        'missing': None,
    }
    started = []
    for label, text in files.items():
        pf = tmp_path / f'{label}.yaml'
        if text is not None:
            pf.write_text(text)
        started.append((label, launch(f'road_{label}', 'fd_road', 'road',
                                      ['--params-file', str(pf)])))
    for label, p in started:
        end = time.monotonic() + 60
        while p.alive() and time.monotonic() < end:
            time.sleep(0.05)
        assert p.poll() == 2, (label, p.log_text())
        text = p.log_text()
        errs = [ln for ln in text.splitlines() if ln.startswith('error:')]
        assert 'Traceback' not in text and len(errs) == 1, (label, text)
        assert ('params file' in errs[0]) if label in ('syntax', 'missing') else \
            ('speed' in errs[0]), errs[0]


def test_malformed_messages_refused_counted_never_in_a_state(domain):
    """NaN, +inf and -inf in every float field of every input message (road profile,
    friction force, valve command, damper motion, working space, plant state, drive state):
    each refused and counted exactly once; plant state, drive state, controller estimates and
    published commands stay finite."""
    r = message_fuzz(domain=domain)
    assert r['failures'] == [], r['failures']
    assert r['cases'] >= 100 and r['refused'] == r['cases']
    assert all(r['finite'].values()), r['finite']
    assert r['counted']['plant'] == 12 and r['counted']['drive'] == 12


def test_safety_parameters_read_only_at_runtime_settable_at_start(domain):
    """rated_current / underlap / pad_area (drive), current_saturation and the mirrored
    drive constants (controller), stale_timeout / recover_count (all): refused at runtime,
    accepted from YAML at start-up."""
    import rclpy
    from fd_controller.node import ControllerNode
    from fd_drive.node import DriveNode
    from rclpy.parameter import Parameter

    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain)
    try:
        d = DriveNode(context=ctx, parameter_overrides=[Parameter('rated_current', value=2.0)])
        c = ControllerNode(context=ctx)
        assert d.values['rated_current'] == 2.0 and d.safe_current == -2.0
        for node, names in ((d, ('rated_current', 'underlap', 'pad_area', 'stale_timeout',
                                 'recover_count')),
                            (c, ('current_saturation', 'drive.rated_current',
                                 'drive.pad_area', 'stale_timeout'))):
            for n in names:
                assert node.describe_parameter(n).read_only, n
                v = node.get_parameter(n).value
                new = v * 2 if not isinstance(v, bool) else v
                if n == 'current_saturation':
                    new = 0.5
                res = node.set_parameters([Parameter(n, value=new)])
                assert not res[0].successful and 'read-only' in res[0].reason.lower(), n
                assert node.get_parameter(n).value == v
        ok = d.set_parameters([Parameter('fault.mu_factor', value=0.375)])
        assert ok[0].successful and math.isclose(d.p.mu, 0.4 * 0.375)
        d.destroy_node()
        c.destroy_node()
    finally:
        rclpy.try_shutdown(context=ctx)
    scn = load_scenario('full_car_random_50', params_file=None)
    assert scn.nodes['/rr/drive']['rated_current'] == 1.0


def test_yaml_can_still_set_start_up_values(tmp_path: Path):
    pf = tmp_path / 'ok.yaml'
    pf.write_text(yaml.safe_dump({'/**/drive': {'ros__parameters': {'rated_current': 2.0,
                                                                'stale_timeout': 0.1}}}))
    scn = load_scenario('full_car_random_50', params_file=str(pf))
    assert scn.nodes['/fl/drive']['rated_current'] == 2.0
    assert scn.nodes['/controller']['drive.rated_current'] == 2.0
    assert scn.nodes['/fl/drive']['stale_timeout'] == 0.1


def test_relay_rejects_bad_types_at_start(tmp_path: Path):
    from fd_common.msgtypes import message_class
    from fd_common.schema import ParameterError
    assert message_class('fd_msgs/msg/ValveCommand').__name__ == 'ValveCommand'
    for bad in ('fd_msgs/ValveCommand', 'fd_msgs/msg/Nope', 'nopkg/msg/X', ''):
        with pytest.raises(ParameterError):
            message_class(bad)
    assert procs.executable('fd_bringup', 'fault_relay').is_file()
