"""The node-kind table (:mod:`fd_bringup.registry`) against the packages it names."""

import ast
from pathlib import Path

import pytest
from fd_common.schema import ParamSpec

from fd_bringup import registry

SRC = Path(__file__).resolve().parents[2]


def _console_scripts(package: str) -> dict[str, str]:
    """``name -> module:function`` from the package's setup.py (read, not run)."""
    tree = ast.parse((SRC / package / 'setup.py').read_text())
    out = {}
    for node in ast.walk(tree):
        if isinstance(node, ast.Constant) and isinstance(node.value, str) and ' = ' in node.value:
            name, _, target = node.value.partition(' = ')
            out[name.strip()] = target.strip()
    return out


@pytest.mark.parametrize('kind', sorted(registry.KINDS))
def test_every_kind_names_its_executable_schema_and_class(kind):
    k = registry.KINDS[kind]
    scripts = _console_scripts(k.package)
    assert k.executable in scripts, (kind, sorted(scripts))
    # the executable's module is the node class's module: `ros2 run` starts that class
    assert scripts[k.executable].split(':')[0] == k.node_class.split(':')[0]
    specs = registry.node_specs(kind)
    assert specs and all(isinstance(s, ParamSpec) for s in specs)
    assert len({s.name for s in specs}) == len(specs)
    cls = registry.node_class(kind)
    assert cls.__name__ == k.node_class.split(':')[1]


def test_the_model_graph_is_one_road_plant_controller_and_a_drive_per_corner():
    kinds = list(registry.MODEL_NODES.values())
    assert kinds.count('drive') == 4 and len(kinds) == 7
    assert set(kinds) <= set(registry.KINDS)
    assert [f for f, k in registry.MODEL_NODES.items() if k == 'drive'] == [
        '/fl/drive', '/fr/drive', '/rl/drive', '/rr/drive']
