"""The launch file and the node table it starts (launch itself is absent from the wheels
environment: the test that loads the file with it is skipped there)."""

from __future__ import annotations

import ast
import importlib.util
import json

import pytest
from fd_bringup.graph import describe
from fd_bringup.launch_table import launch_nodes
from fd_bringup.procs import REPO
from fd_bringup.scenario import ScenarioError, load_scenario

LAUNCH_FILE = REPO / 'src' / 'fd_bringup' / 'launch' / 'fd_graph.launch.py'


def test_the_table_is_the_graph_fdsim_runs():
    entries = launch_nodes('quarter_car_bump_20', bag='bag')
    fqns = {(e.namespace.rstrip('/') + '/' + e.name) for e in entries}
    graph = describe(load_scenario('quarter_car_bump_20'), mode='lockstep',
                     record={'output': 'bag'})
    assert fqns == set(graph['nodes'])
    assert {'/road', '/plant', '/fl/drive', '/fr/drive', '/rl/drive', '/rr/drive',
            '/controller', '/recorder', '/lockstep_master'} <= fqns
    assert entries[-1].name == 'lockstep_master' and entries[-1].ends_run
    rr = next(e for e in entries if e.namespace == '/rr')
    assert rr.parameters['time_mode'] == 'lockstep' and rr.parameters['use_sim_time'] is True
    rt = launch_nodes('quarter_car_bump_20', mode='realtime')
    assert not any(e.ends_run for e in rt) and all(e.name != 'recorder' for e in rt)


def test_composed_entry_carries_the_graph(tmp_path):
    (e,) = launch_nodes('full_car_random_50', process_model='composed', work_dir=str(tmp_path))
    assert (e.pkg, e.exe) == ('fd_bringup', 'composed') and e.ends_run
    graph = json.loads((tmp_path / 'graph.json').read_text())
    assert '/lockstep_master' in graph['nodes'] and graph['mode'] == 'lockstep'


def test_bad_arguments_are_named():
    with pytest.raises(ScenarioError, match='mode'):
        launch_nodes('quarter_car_bump_20', mode='fast')
    with pytest.raises(ScenarioError, match='process_model'):
        launch_nodes('quarter_car_bump_20', process_model='threads')


def test_the_launch_file_imports_launch_only_inside_itself():
    tree = ast.parse(LAUNCH_FILE.read_text())
    top = [n for n in tree.body if isinstance(n, (ast.Import, ast.ImportFrom))]
    assert all(isinstance(n, ast.ImportFrom) and n.module == '__future__' for n in top)
    spec = importlib.util.spec_from_file_location('fd_graph_launch', LAUNCH_FILE)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)            # importable without launch installed
    assert callable(mod.generate_launch_description)


def test_the_launch_file_with_launch():
    pytest.importorskip('launch_ros')     # first: a folder named launch can shadow 'launch'
    if not hasattr(pytest.importorskip('launch'), 'LaunchDescription'):
        pytest.skip('launch is not installed')
    from launch import LaunchContext
    from launch.actions import OpaqueFunction
    from launch.launch_description_sources import PythonLaunchDescriptionSource
    from launch_ros.actions import Node

    ld = PythonLaunchDescriptionSource(str(LAUNCH_FILE)).get_launch_description(
        LaunchContext())
    ctx = LaunchContext()
    for a in ld.entities:
        if hasattr(a, 'default_value') and hasattr(a, 'name'):
            ctx.launch_configurations[a.name] = ''.join(
                s.perform(ctx) for s in a.default_value)
    ctx.launch_configurations['scenario'] = 'quarter_car_bump_20'
    opaque = next(a for a in ld.entities if isinstance(a, OpaqueFunction))
    actions = opaque.execute(ctx)
    nodes = [a for a in actions if isinstance(a, Node)]
    assert len(nodes) == 8          # road, plant, four drives, controller, master
