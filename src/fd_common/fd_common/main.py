"""The process main of every fd node process (one node or a composed graph): executors, rclpy
without its signal handlers, SIGINT/SIGTERM handling, the spin loop, the discovery check and
the ordered close (:func:`run_nodes`, :func:`run_node`).
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
from collections.abc import Callable, Iterator, Sequence
from typing import Any

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions
from rclpy.task import Future

from fd_common import sched
from fd_common.ddsports import check_own_participant
from fd_common.schema import FdError
from fd_common.security import (
    check_security_env,
    ensure_security_capable,
    one_line,
    security_failure,
    security_requested,
)
from fd_common.startup import mark_ready


def make_executor(kind: str, context=None):
    """``events`` → rclpy.experimental.EventsExecutor (2-4x cheaper here); ``single`` →
    SingleThreadedExecutor. The multi-threaded executor is deliberately not offered (it loses
    messages and adds ~18 ms latency on these machines)."""
    if kind == 'events':
        return EventsExecutor(context=context)
    return SingleThreadedExecutor(context=context)


def init_rclpy(args: list[str] | None = None, **kw: Any) -> None:
    """``rclpy.init`` without rclpy's own SIGINT/SIGTERM handlers: the process handles them
    itself (:func:`stop_signals`) and ends its spin loop, then closes in order.

    rclpy's handler shuts the context down under a spinning EventsExecutor; on these wheels
    that left a node busy at a full core and deaf to further SIGINTs after some lockstep
    runs, so a process that must stop cleanly never lets it run."""
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO, **kw)


class Signals(list):
    """The SIGINT/SIGTERM numbers a process received (:func:`stop_signals`); once
    ``deferred`` (set by :func:`spin` when the node spins) they only end the spin loop,
    before that they interrupt (a start-up stops at once) as Python's default does."""
    deferred: bool = False


@contextlib.contextmanager
def stop_signals() -> Iterator[Signals]:
    """While the block runs SIGINT and SIGTERM are recorded in the yielded :class:`Signals`
    (raising KeyboardInterrupt until it is deferred); the handlers before it are restored
    after. A signal during the close that follows the spin is recorded, not raised: the
    close (a bag's flush, a drive's last state) completes."""
    got = Signals()

    def on_signal(signum: int, frame: Any) -> None:  # noqa: ARG001
        got.append(signum)
        if not got.deferred:
            raise KeyboardInterrupt

    old = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield got
    finally:
        for s, h in old.items():
            signal.signal(s, h)


def spin(executor, *nodes: Node, context=None, signals: Sequence[int] = ()) -> None:
    """Spin until shutdown, until a node calls :meth:`fd_common.node.FdNode.finish` or until
    ``signals`` (the list of :func:`stop_signals`) is not empty.

    ``executor.spin()`` of the EventsExecutor busy-waits a core and ignores SIGINT on these
    wheels (measured: 100 % CPU, no exit); ``spin_until_future_complete`` with a timeout does
    neither and, unlike ``spin_once``, serves many events per call. The timeout (0.2 s)
    bounds the time from a signal to the end of the loop: Python runs the handler when the
    call returns.
    """
    stop = Future()
    for n in nodes:
        n._fd_stop = stop
        if getattr(n, 'finished', False):
            stop.set_result(True)
    if isinstance(signals, Signals):
        signals.deferred = True
    while rclpy.ok(context=context) and not stop.done() and not signals:
        executor.spin_until_future_complete(stop, timeout_sec=0.2)


def check_discoverable() -> None:
    """Raise :class:`FdError` when this process's DDS participant holds no discovery port
    that peers on this machine reach (:mod:`fd_common.ddsports`): a node that nobody can
    discover would otherwise wait silently. Fast DDS only (other RMWs use other ports)."""
    if not os.environ.get('RMW_IMPLEMENTATION', 'rmw_fastrtps_cpp').startswith('rmw_fastrtps'):
        return
    why = check_own_participant()
    if why:
        raise FdError(why)


def close_nodes(nodes: Sequence[Node]) -> None:
    """``close()`` (flush, finalise) then destroy every node, last created first; a failing
    close is reported in one line and does not stop the others. Every node's capture file
    (:mod:`fd_common.capture`) is closed first, so that a recorder in the same process finds
    them complete."""
    for n in nodes:
        closer = getattr(n, 'close_capture', None)
        if closer is not None:
            try:
                closer()
            except Exception as e:  # pragma: no cover
                print(f'error while closing the capture of {n.get_name()}: {e}',
                      file=sys.stderr)
    for n in reversed(list(nodes)):
        closer = getattr(n, 'close', None)
        if closer is not None:
            try:
                closer()
            except Exception as e:  # pragma: no cover
                print(f'error while closing {n.get_name()}: {e}', file=sys.stderr)
        n.destroy_node()


def run_nodes(build: Callable[[list[Node]], None], args: list[str] | None = None,
              name: str = 'node', *, executor: str | None = None,
              ready_name: str | None = None) -> int:
    """The process main of every node process (one node, or a composed graph): init rclpy
    without its signal handlers, ``build(nodes)`` (it appends each node as it is made, so a
    start-up that fails half-way still closes what it made), spin until a signal, a node's
    :meth:`fd_common.node.FdNode.finish` or shutdown, then close in order; returns the exit code.

    Start-up failures (a malformed ``--params-file``, security requested but unavailable, an
    invalid parameter) print ``error: <node>: <reason>`` and return 2 without a traceback.
    The executor is ``executor`` or the first node's ``executor`` parameter; the readiness
    file is written under ``ready_name`` or the first node's name; a graph with a realtime
    node runs at the realtime priority (:mod:`fd_common.sched`). The code is the highest
    ``exit_code`` of the nodes.
    """
    nodes: list[Node] = []
    code = 0

    def label() -> str:
        return nodes[0].get_name() if len(nodes) == 1 else name

    with stop_signals() as signals:
        try:
            try:
                check_security_env()
                ensure_security_capable()   # fail closed before any participant exists
                init_rclpy(args)
            except FdError:
                raise
            except Exception as e:
                if security_requested():
                    raise security_failure(e) from None
                raise FdError(f'cannot start: {one_line(e)}') from None
            build(nodes)
            check_discoverable()
            mark_ready(ready_name or nodes[0].get_fully_qualified_name())
            first = getattr(nodes[0], 'values', {}) if nodes else {}
            ex = make_executor(executor or first.get('executor', 'events'))
            for n in nodes:
                ex.add_node(n)
            sched.end_startup_boost()   # the nodes are up (kernels loaded, entities created)
            if any(not getattr(n, 'lockstep', True) for n in nodes):
                sched.realtime_priority()   # realtime: hold the rates against other work
            sched.freeze_startup_heap()
            spin(ex, *nodes, signals=signals)
        except (KeyboardInterrupt, ExternalShutdownException):
            pass
        except FdError as e:
            print(f'error: {label()}: {e}', file=sys.stderr)
            code = 2
        except Exception as e:
            if not security_requested() or nodes:
                raise
            print(f'error: {name}: {security_failure(e)}', file=sys.stderr)
            code = 2
        else:
            code = max([int(getattr(n, 'exit_code', 0) or 0) for n in nodes] + [0])
        finally:
            close_nodes(nodes)
            rclpy.try_shutdown()
    return code


def run_node(factory: Callable[..., Node], args: list[str] | None = None,
             name: str = 'node') -> int:
    """The Jazzy ``main()`` of one node: :func:`run_nodes` with ``factory()``."""
    return run_nodes(lambda out: out.append(factory()), args, name)
