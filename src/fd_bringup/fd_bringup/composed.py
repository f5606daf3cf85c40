"""The composed process model: every node of a scenario in one process and one executor
(like a component container), plus the lockstep master and optionally the recorder.

In lockstep the nodes hand messages to each other intra-process (``intra_process: true``,
:mod:`fd_common.intra`, the rclpy counterpart of rclcpp's intra-process communication) while
no subscriber outside the process is matched on a topic; ``--no-intra-process`` sends every
message through DDS as separate processes would.

``composed --scenario-json FILE`` is what ``fdsim run --process-model composed`` starts.
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from fd_common.main import run_nodes
from rclpy.parameter import Parameter

from fd_bringup.registry import node_class


def overrides(values: dict[str, Any]) -> list[Parameter]:
    out = []
    for k, v in values.items():
        if isinstance(v, tuple):
            v = [float(x) for x in v]
        out.append(Parameter(k, value=v))
    return out


def build_nodes(graph: dict[str, Any], context=None, *, intra_process: bool = True,
                into: list[Any] | None = None) -> list[Any]:
    """Instantiate the nodes of a graph description (see :func:`fd_bringup.graph.describe`).

    ``intra_process``: in lockstep, let the nodes deliver to each other without DDS (sets
    the ``intra_process`` parameter of every node; False leaves the parameters as they are).
    """
    nodes = [] if into is None else into
    lockstep = graph.get('mode') == 'lockstep'
    for fqn, spec in graph['nodes'].items():
        ns, _, _name = fqn.rpartition('/')
        kind = spec['kind']
        params = dict(spec['params'])
        if lockstep and intra_process:
            params['intra_process'] = True
        kw: dict[str, Any] = dict(parameter_overrides=overrides(params),
                                  namespace=ns or '/')
        if context is not None:
            kw['context'] = context
        nodes.append(node_class(kind)(**kw))
    return nodes


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog='composed', description=__doc__)
    ap.add_argument('--graph-json', required=True, help='graph description written by fdsim')
    ap.add_argument('--executor', default='events', choices=('events', 'single'))
    ap.add_argument('--no-intra-process', action='store_true',
                    help='send every message through DDS (lockstep composed graphs otherwise '
                         'deliver between their nodes intra-process)')
    args, ros_args = ap.parse_known_args(argv if argv is not None else sys.argv[1:])
    with open(args.graph_json) as f:
        graph = json.load(f)
    return run_nodes(
        lambda out: build_nodes(graph, intra_process=not args.no_intra_process, into=out),
        [sys.argv[0]] + ros_args, 'composed', executor=args.executor, ready_name='composed')


if __name__ == '__main__':
    raise SystemExit(main())
