"""Every shipped parameter file means what it says to rcl itself: loaded with
``--params-file`` into nodes of the graph's names, each section reaches the nodes it claims
and no other; the scenarios' node sections are rcl files, their fdsim sections apart."""

from __future__ import annotations

from pathlib import Path

import pytest
import rclpy
import yaml
from fd_bringup.procs import REPO
from fd_bringup.registry import MODEL_NODES
from fd_bringup.scenario import (
    PARAMS_SUFFIX,
    ScenarioError,
    _matches,
    load_scenario,
    scenario_dir,
)
from rclpy.node import Node

GRAPH = list(MODEL_NODES) + ['/lockstep_master', '/recorder']
NODE_FILES = sorted((REPO / 'src').glob('fd_*/config/*.yaml'))
SCENARIO_PARAMS = sorted(scenario_dir().glob('*' + PARAMS_SUFFIX))


def _rcl_overrides(path: Path) -> dict[str, set[str]]:
    """fqn -> the parameter names rcl hands to a node of that name from ``path``."""
    ctx = rclpy.Context()
    rclpy.init(context=ctx, args=['fd_test', '--ros-args', '--params-file', str(path)])
    out = {}
    try:
        for fqn in GRAPH:
            ns, _, name = fqn.rpartition('/')
            node = Node(name, namespace=ns or '/', context=ctx, start_parameter_services=False,
                        enable_rosout=False)
            out[fqn] = set(node._parameter_overrides) - {'use_sim_time'}
            node.destroy_node()
    finally:
        rclpy.try_shutdown(context=ctx)
    return out


def _claims(path: Path) -> dict[str, set[str]]:
    """fqn -> the parameter names the file's sections claim for it (their keys read as rcl
    reads them)."""
    data = yaml.safe_load(path.read_text())
    want: dict[str, set[str]] = {f: set() for f in GRAPH}

    def names(d, prefix=''):
        for k, v in d.items():
            if isinstance(v, dict):
                yield from names(v, f'{prefix}{k}.')
            else:
                yield f'{prefix}{k}'
    for key, sec in data.items():
        for fqn in GRAPH:
            if _matches(key, fqn):
                want[fqn] |= set(names(sec['ros__parameters']))
    return want


@pytest.mark.parametrize('path', NODE_FILES + SCENARIO_PARAMS, ids=lambda p: p.name)
def test_rcl_applies_each_section_to_the_nodes_it_claims(path):
    got = _rcl_overrides(path)
    want = _claims(path)
    assert got == want
    assert any(got.values()), f'{path.name} applies to no node of the graph'


def test_the_drive_example_reaches_every_drive():
    got = _rcl_overrides(REPO / 'src' / 'fd_drive' / 'config' / 'drive.yaml')
    drives = [f for f in GRAPH if f.endswith('/drive')]
    assert len(drives) == 4 and all('mu' in got[f] for f in drives)
    assert not got['/plant'] and not got['/controller']


@pytest.mark.parametrize('path', sorted(p for p in scenario_dir().glob('*.yaml')
                                        if not p.name.endswith(PARAMS_SUFFIX)),
                         ids=lambda p: p.stem)
def test_scenario_files_keep_fdsim_apart(path):
    data = yaml.safe_load(path.read_text())
    assert set(data) == {'fdsim'}, set(data)
    params = path.parent / data['fdsim']['parameters']
    assert params.is_file()
    load_scenario(path.stem)        # and the pair loads


def test_a_bare_kind_key_is_refused_with_the_rcl_reading(tmp_path):
    pf = tmp_path / 'p.yaml'
    pf.write_text(yaml.safe_dump({'drive': {'ros__parameters': {'mu': 0.3}}}))
    with pytest.raises(ScenarioError, match=r'/\*\*/drive'):
        load_scenario('full_car_random_50', params_file=str(pf))
    pf.write_text(yaml.safe_dump({'/*/drive': {'ros__parameters': {'mu': 0.3}},
                                  '/rr/drive': {'ros__parameters': {'mu': 0.2}}}))
    scn = load_scenario('full_car_random_50', params_file=str(pf))
    assert scn.nodes['/fl/drive']['mu'] == 0.3 and scn.nodes['/rr/drive']['mu'] == 0.2
