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

import rclpy
from fd_common.node import close_nodes, make_executor, spin
from fd_common.schema import FdError
from rclpy.executors import ExternalShutdownException
from rclpy.parameter import Parameter

from fd_common import sched


def overrides(values: dict[str, Any]) -> list[Parameter]:
    out = []
    for k, v in values.items():
        if isinstance(v, tuple):
            v = [float(x) for x in v]
        out.append(Parameter(k, value=v))
    return out


def node_classes() -> dict[str, Any]:
    from fd_controller.node import ControllerNode
    from fd_drive.node import DriveNode
    from fd_plant.node import PlantNode
    from fd_road.node import RoadNode
    return {'road': RoadNode, 'plant': PlantNode, 'drive': DriveNode,
            'controller': ControllerNode}


def build_nodes(graph: dict[str, Any], context=None, *, intra_process: bool = True
                ) -> list[Any]:
    """Instantiate the nodes of a graph description (see :func:`fd_bringup.graph.describe`).

    ``intra_process``: in lockstep, let the nodes deliver to each other without DDS (sets
    the ``intra_process`` parameter of every node; False leaves the parameters as they are).
    """
    classes = node_classes()
    nodes = []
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
        if kind == 'master':
            from fd_bringup.master import LockstepMaster
            nodes.append(LockstepMaster(**kw))
        elif kind == 'recorder':
            from fd_bringup.bag.recorder import RecorderNode
            nodes.append(RecorderNode(**kw))
        else:
            nodes.append(classes[kind](**kw))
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
    from fd_common.node import (
        check_discoverable,
        check_security_env,
        ensure_security_capable,
        init_rclpy,
        one_line,
        stop_signals,
    )
    from fd_common.startup import mark_ready
    try:
        check_security_env()        # fail closed: never run insecure when security is asked
        ensure_security_capable()
        init_rclpy([sys.argv[0]] + ros_args)
    except FdError as e:
        print(f'error: composed: {e}', file=sys.stderr)
        return 2
    except Exception as e:
        print(f'error: composed: cannot start: {one_line(e)}', file=sys.stderr)
        return 2
    nodes: list[Any] = []
    code = 0
    with stop_signals() as signals:
        try:
            nodes = build_nodes(graph, intra_process=not args.no_intra_process)
            check_discoverable()
            mark_ready('composed')
            ex = make_executor(args.executor)
            for n in nodes:
                ex.add_node(n)
            if any(not getattr(n, 'lockstep', True) for n in nodes):
                sched.realtime_priority()   # realtime: hold the rates against other work
            sched.freeze_startup_heap()
            spin(ex, *nodes, signals=signals)
            code = max([int(getattr(n, 'exit_code', 0) or 0) for n in nodes] + [0])
        except (KeyboardInterrupt, ExternalShutdownException):
            pass
        except FdError as e:
            print(f'error: composed: {e}', file=sys.stderr)
            code = 2
        finally:
            close_nodes(nodes)
            rclpy.try_shutdown()
    return code


if __name__ == '__main__':
    raise SystemExit(main())
