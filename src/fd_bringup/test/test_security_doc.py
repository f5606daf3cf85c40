"""SECURITY.md §3 lists exactly the parameters each node refuses to change at runtime.

The table is read as a user reads it: a row names a node (or "every node") and parameters in
backquotes; "all but ..." means every parameter of the node except the ones named. The read-only
sets come from the node schemas (the single source the nodes, the scenario validator and
docs/parameters.md use).
"""

from __future__ import annotations

import re

import pytest
from fd_bringup.master import master_specs
from fd_bringup.procs import REPO
from fd_bringup.registry import node_specs
from fd_common.params import common_specs

#: the table's node names -> the schema of that node
NODES = {
    'road': lambda: node_specs('road'),
    'plant': lambda: node_specs('plant'),
    'drive': lambda: node_specs('drive'),
    'controller': lambda: node_specs('controller'),
    'recorder': lambda: node_specs('recorder'),
    'lockstep master': master_specs,
    'fault relay': lambda: _relay_specs(),
}


def _relay_specs():
    from fd_bringup.faults.relay import RELAY_SPECS  # noqa: PLC0415 (rclpy node module)
    from fd_common.params import node_schema  # noqa: PLC0415
    return node_schema(1000.0, RELAY_SPECS)


def _table() -> list[tuple[list[str], str]]:
    """(node names, parameter cell) of every row of the §3 table."""
    text = (REPO / 'SECURITY.md').read_text()
    sec = text.split('## 3.', 1)[1].split('\n## ', 1)[0]
    rows = []
    for line in sec.splitlines():
        cells = [c.strip() for c in line.strip().strip('|').split('|')]
        if len(cells) != 3 or cells[0] in ('node', '') or set(cells[0]) <= {'-'}:
            continue
        rows.append(([n.strip() for n in cells[0].split(',')], cells[1]))
    return rows


def _documented(node: str, names: set[str]) -> set[str]:
    out: set[str] = set()
    for nodes, cell in _table():
        if node not in nodes and 'every node' not in nodes:
            continue
        listed = set(re.findall(r'`([^`]+)`', cell))
        out |= (names - listed) if cell.startswith('all') else listed
    return out


def test_the_table_has_a_row_for_every_node():
    named = {n for nodes, _ in _table() for n in nodes}
    assert named == set(NODES) | {'every node'}


@pytest.mark.parametrize('node', list(NODES))
def test_the_read_only_parameters_are_the_documented_ones(node):
    specs = NODES[node]()
    names = {s.name for s in specs}
    read_only = {s.name for s in specs if s.read_only}
    assert _documented(node, names) == read_only


def test_every_common_read_only_parameter_is_in_the_every_node_rows():
    common = {s.name for s in common_specs(500.0) if s.read_only}
    every = set()
    for nodes, cell in _table():
        if 'every node' in nodes:
            every |= set(re.findall(r'`([^`]+)`', cell))
    assert every == common
