"""The `ros2_ws/fdsim` entry point as a user calls it."""

from __future__ import annotations

import os
import subprocess

import pytest
from fd_bringup.procs import REPO

FDSIM = str(REPO / 'ros2_ws' / 'fdsim')


def _run(*args: str, timeout: float = 300.0, env: dict | None = None):
    return subprocess.run([FDSIM, *args], cwd=REPO, capture_output=True, text=True,
                          timeout=timeout, env=env)


def test_setup_is_idempotent_and_says_so():
    out = _run('setup')
    assert out.returncode == 0, out.stderr
    assert 'up to date' in out.stdout


@pytest.mark.parametrize('cmd', ['setup', 'env', 'test', 'demo', 'run', 'replay', 'regress',
                                 'report', 'study', 'bench', 'reliability', 'faults'])
def test_every_command_has_help(cmd):
    out = _run(cmd, '--help', timeout=120)
    assert out.returncode == 0, (cmd, out.stderr[-500:])
    assert 'usage' in (out.stdout + out.stderr).lower()


def test_every_verb_is_one_module_of_commands():
    import importlib

    from fd_bringup.cli import COMMANDS
    for cmd, (module, _) in COMMANDS.items():
        assert module == f'fd_bringup.commands.{cmd}', (cmd, module)
        assert callable(importlib.import_module(module).main)


def test_faults_verb_refuses_a_bad_schedule_in_one_line(tmp_path):
    bad = tmp_path / 'f.yaml'
    bad.write_text('- {at: 1.0, kind: kill, target: /nobody}\n')
    out = _run('faults', '--scenario', 'full_car_random_50', '--faults', str(bad), timeout=120)
    assert out.returncode == 2, out.stderr[-500:]
    err = out.stderr.strip().splitlines()
    assert err and err[-1].startswith('error: fdsim faults:'), out.stderr[-500:]
    assert 'Traceback' not in out.stderr


def test_top_level_help_comes_from_python_and_lists_every_command():
    from fd_bringup.cli import COMMANDS, SHELL_COMMANDS
    out = _run('--help', timeout=120)
    assert out.returncode == 0, out.stderr[-500:]
    for cmd in (*SHELL_COMMANDS, *COMMANDS):
        assert f'  {cmd} ' in out.stdout, cmd


def test_env_makes_rclpy_and_the_executables_work_by_hand():
    env = dict(os.environ)
    for k in ('PYTHONPATH', 'AMENT_PREFIX_PATH', 'VIRTUAL_ENV', '_ROS_WHEELS_BOOTSTRAP_COMPLETE',
              'LD_LIBRARY_PATH'):
        env.pop(k, None)
    script = (f'eval "$({FDSIM} env)" && python -c "import rclpy, fd_msgs.msg, fd_road.core; '
              f'print(\'ok\')" && test -x "$(dirname {FDSIM})/install/fd_road/lib/fd_road/road" '
              '&& echo $ROS_AUTOMATIC_DISCOVERY_RANGE $FASTRTPS_DEFAULT_PROFILES_FILE')
    out = subprocess.run(['bash', '-c', script], capture_output=True, text=True, timeout=300,
                         env=env, cwd='/')
    assert out.returncode == 0, out.stderr[-2000:]
    assert 'ok' in out.stdout and 'LOCALHOST' in out.stdout
    assert 'fastdds_localhost.xml' in out.stdout


def test_run_list_shows_every_scenario():
    out = _run('run', '--list')
    assert out.returncode == 0, out.stderr
    for name in ('quarter_car_random_50', 'quarter_car_bump_20', 'full_car_random_50',
                 'full_car_bump_rr_20', 'full_car_road_sine_2cm', 'full_car_roll_sine_2cm',
                 'car_rr_sine_7mm'):
        assert name in out.stdout


def test_bad_scenario_and_bad_yaml_are_one_line_errors(tmp_path):
    out = _run('run', '--scenario', 'no_such_scenario')
    assert out.returncode == 2 and 'unknown scenario' in out.stderr
    assert 'Traceback' not in out.stderr
    bad = tmp_path / 'bad.yaml'
    bad.write_text('road: {ros__parameters: {speed: [unclosed\n')
    out = _run('run', '--params', str(bad))
    assert out.returncode == 2 and 'malformed YAML' in out.stderr and 'Traceback' not in out.stderr
    worse = tmp_path / 'worse.yaml'
    worse.write_text('road:\n  ros__parameters: {speed: -5.0}\n')
    out = _run('run', '--params', str(worse))
    assert out.returncode == 2 and 'speed' in out.stderr and 'Traceback' not in out.stderr


def test_run_records_a_bag_that_regresses_and_reports(tmp_path):
    """The user's path: fdsim run (lockstep, recorded) → fdsim regress → fdsim report."""
    out = _run('run', '--scenario', 'quarter_car_bump_20', '--duration', '1.0', '--out',
               str(tmp_path / 'r'), '--private-domain', timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    bag = tmp_path / 'r' / 'bag'
    assert (bag / 'metadata.yaml').exists() and (bag / 'run_metadata.json').exists()
    out = _run('regress', str(bag), timeout=300)
    assert out.returncode == 0 and 'PASS' in out.stdout + out.stderr, out.stderr[-2000:]
    out = _run('report', str(tmp_path / 'r'), timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    assert (tmp_path / 'r' / 'report' / 'report.md').exists()
    assert list((tmp_path / 'r' / 'report').glob('*.png'))


@pytest.mark.graph
def test_bench_smoke_exits_cleanly_and_reports_an_unmeasured_window(tmp_path):
    """`fdsim bench --smoke`: exit code 0 after success, no abort at interpreter shutdown,
    and the realtime run (too short for its 8 s window) reported as unmeasured (null and
    the reason), never as a figure of 0."""
    import json
    out = _run('bench', '--smoke', '--json', '--out', str(tmp_path / 'b'), timeout=900)
    assert out.returncode == 0, (out.returncode, out.stderr[-2000:])
    assert 'terminate called' not in out.stderr
    fig = json.loads(out.stdout)
    assert fig == json.loads((tmp_path / 'b' / 'bench.json').read_text())
    assert fig['lockstep_rtf_composed_500hz'] > 0
    assert fig['realtime_cpu_cores'] is None and fig['realtime_min_rate_ratio'] is None
    assert 'window' in fig['realtime_unmeasured']
    assert fig['batch_rtf_full_car'] > 0


def test_bench_summary_of_a_window_that_was_not_measured():
    from fd_bringup.perf.bench import realtime_summary
    targets = {'/road': 500.0, '/plant': 500.0}
    fig = realtime_summary({'unmeasured': 'the run ended before the measuring window opened'},
                           [], {'plant/working_space': [], '/fl/valve_current': [],
                                '/fl/drive_state': []}, targets)
    assert fig['realtime_cpu_cores'] is None and fig['realtime_min_rate_ratio'] is None
    assert fig['realtime_period_error_ms'] is None
    assert fig['realtime_unmeasured'] == 'the run ended before the measuring window opened'
    # a window measured while one node reported nothing: no minimum over the others
    fig = realtime_summary({'cpu': {'/road': 0.1, '/plant': 0.2}, 'diag_window': (0, 0)}, [],
                           {'plant/working_space': [], '/fl/valve_current': [],
                            '/fl/drive_state': []}, targets)
    assert fig['realtime_cpu_cores'] == pytest.approx(0.3)
    assert fig['realtime_min_rate_ratio'] is None
    assert '/plant' in fig['realtime_unmeasured'] and '/road' in fig['realtime_unmeasured']


@pytest.mark.graph
def test_emitted_ros2_run_script_runs_the_same_graph(tmp_path, domain):
    """`fdsim run --emit DIR`: the rcl parameter files and a `ros2 run` script (here the
    same executables from the ament prefix path: no ros2 CLI) that runs the lockstep graph
    to its end and records it."""
    from fd_bringup.analysis.run_arrays import load_run_arrays
    from fd_bringup.procs import ros_env
    out = _run('run', '--scenario', 'quarter_car_bump_20', '--duration', '0.5', '--emit',
               str(tmp_path / 'e'))
    assert out.returncode == 0, out.stderr[-2000:]
    script = tmp_path / 'e' / 'run_graph.sh'
    files = sorted(p.name for p in (tmp_path / 'e' / 'params').glob('*.yaml'))
    assert 'rr_drive.yaml' in files and 'lockstep_master.yaml' in files and \
        'recorder.yaml' in files
    env = ros_env(domain)
    env.pop('ROS2_CLI', None)
    run = subprocess.run(['bash', str(script)], cwd=tmp_path, capture_output=True, text=True,
                         timeout=600, env={**env, 'PATH': env['PATH']})
    assert run.returncode == 0, (run.stdout[-1500:], run.stderr[-1500:])
    # every node ended on the script's one SIGINT after the lockstep run (the SIGTERM and
    # SIGKILL of its stop() are for a node that does not)
    assert 'did not stop' not in run.stderr, run.stderr[-1500:]
    arrays = load_run_arrays(tmp_path / 'e' / 'bag')
    assert arrays['t'][0] == 0.0 and arrays['t'][-1] >= 0.5 - 1e-9


_ATTACH = """
import sys, time, rclpy
from rclpy.node import Node
from fd_msgs.msg import WorkingSpace
rclpy.init()
node = Node('fd_attach_check')
got = []
node.create_subscription(WorkingSpace, '/plant/working_space', got.append, 10)
names = set()
want = {'/road', '/plant', '/controller', '/fl/drive', '/fr/drive', '/rl/drive', '/rr/drive'}
while not got or not want <= names:      # bounded by the test's timeout
    rclpy.spin_once(node, timeout_sec=0.1)
    names = {ns.rstrip('/') + '/' + n for n, ns in node.get_node_names_and_namespaces()}
print(' '.join(sorted(names)))
print('step', got[0].step, flush=True)
node.destroy_node()
rclpy.try_shutdown()
"""


@pytest.mark.graph
def test_a_realtime_run_is_visible_in_the_exported_domain(tmp_path):
    """`fdsim run` runs in the exported ROS_DOMAIN_ID: a separate process in that domain
    (as `ros2 node list` / `ros2 topic echo` would be) sees the nodes and a message."""
    import signal
    import sys

    from fd_bringup import procs
    d = procs.allocate_domain()
    procs.release_domain(d)          # the run claims it for itself
    env = procs.ros_env(d)
    run = subprocess.Popen([FDSIM, 'run', '--mode', 'realtime', '--duration', '600',
                            '--no-record', '--out', str(tmp_path / 'rt')], cwd=REPO, env=env,
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                           start_new_session=True)
    try:
        probe = subprocess.run([sys.executable, '-c', _ATTACH], env=env, capture_output=True,
                               text=True, timeout=300)
        assert probe.returncode == 0, probe.stderr[-1500:]
        names, step = probe.stdout.strip().splitlines()[-2:]
        assert {'/road', '/plant', '/controller', '/fl/drive', '/rr/drive'} <= set(
            names.split()), names
        assert step.startswith('step ')
    finally:
        # SIGTERM (fdsim takes it as Ctrl-C): a run started from a backgrounded shell
        # inherits SIGINT ignored; never leave the run behind
        os.killpg(run.pid, signal.SIGTERM)
        try:
            _, err = run.communicate(timeout=120)
        except subprocess.TimeoutExpired:
            os.killpg(run.pid, signal.SIGKILL)
            raise
    assert f'ROS_DOMAIN_ID={d}' in err


def test_bench_refuses_an_output_directory_that_holds_an_earlier_bench(tmp_path):
    """`fdsim bench --out DIR` with DIR not empty: a one-line error and exit code 2 before any
    run, nothing in DIR touched (bags are never overwritten, so the run would stop half-way)."""
    out = tmp_path / 'b'
    (out / 'round1').mkdir(parents=True)
    keep = out / 'round1' / 'bench.json'
    keep.write_text('{}')
    res = _run('bench', '--smoke', '--out', str(out), timeout=300)
    assert res.returncode == 2, res.stderr
    assert 'not an empty directory' in res.stderr
    assert 'Traceback' not in res.stderr
    assert keep.read_text() == '{}' and sorted(p.name for p in out.rglob('*')) == [
        'bench.json', 'round1']
