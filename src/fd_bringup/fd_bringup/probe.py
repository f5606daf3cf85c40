"""An observer in a private rclpy Context: subscribe, spin with bounded timeouts, close.

Used by the tests, the demo and the benchmarks to watch a graph from another process.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from typing import Any

import rclpy
from fd_common.qos import QOS_STREAM, stream_qos
from rcl_interfaces.srv import GetParameters, SetParameters, SetParametersAtomically
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter, parameter_value_to_python
from rclpy.qos import QoSProfile


def seconds(t: Any) -> float:
    """A ``builtin_interfaces/Time`` (a header stamp, a /clock tick) in seconds."""
    return t.sec + t.nanosec * 1e-9


class Probe:
    """Private Context + node + executor; everything it creates is torn down by close()."""

    def __init__(self, domain: int | None = None, name: str = 'fd_probe') -> None:
        self.ctx = rclpy.Context()
        kw = {} if domain is None else {'domain_id': domain}
        rclpy.init(context=self.ctx, **kw)
        self.node = rclpy.create_node(name, context=self.ctx)
        self.executor = SingleThreadedExecutor(context=self.ctx)
        self.executor.add_node(self.node)
        self.received: dict[str, list[tuple[float, Any]]] = {}
        self.source_times: dict[str, list[float]] = {}
        self.subs: dict[str, Any] = {}

    def subscribe(self, msg_type: Any, topic: str, qos: QoSProfile = QOS_STREAM,
                  raw: bool = False, source_times: bool = False) -> list[tuple[float, Any]]:
        """Collect (monotonic receive time, message) of ``topic``; returns the live list.

        With ``source_times`` the time each sample was written, by the publisher's clock
        (DDS's source timestamp, seconds), is kept in ``self.source_times[topic]``: the
        publisher's schedule, which a receiver that is itself late does not change."""
        box: list[tuple[float, Any]] = self.received.setdefault(topic, [])
        if source_times:
            src: list[float] = self.source_times.setdefault(topic, [])

            def cb_info(msg: Any, info: Any) -> None:
                box.append((time.monotonic(), msg))
                src.append(info['source_timestamp'] * 1e-9)
            cb: Callable[..., None] = cb_info
        else:
            def cb(msg: Any) -> None:
                box.append((time.monotonic(), msg))

        self.subs[topic] = self.node.create_subscription(msg_type, topic, cb, qos, raw=raw)
        return box

    def spin_until(self, pred: Callable[[], bool], timeout: float) -> bool:
        """Spin until ``pred()`` is true or ``timeout`` seconds pass; returns pred()."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if pred():
                return True
            self.executor.spin_once(timeout_sec=0.05)
        return pred()

    def spin_for(self, seconds: float) -> None:
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=min(0.05, max(0.0, deadline - time.monotonic())))

    def close(self) -> None:
        try:
            self.executor.shutdown()
            self.node.destroy_node()
        finally:
            rclpy.try_shutdown(context=self.ctx)


def set_parameters(probe: Probe, node_fqn: str, values: dict[str, Any],
                   timeout: float = 10.0, atomic: bool = False) -> list[Any]:
    """Set parameters of a running node through its parameter service; returns the
    SetParametersResult list (successful, reason), or raises TimeoutError. ``atomic`` uses
    set_parameters_atomically (one result for all)."""

    srv = SetParametersAtomically if atomic else SetParameters
    name = 'set_parameters_atomically' if atomic else 'set_parameters'
    cli = probe.node.create_client(srv, f'{node_fqn}/{name}')
    try:
        if not probe.spin_until(cli.service_is_ready, timeout):
            raise TimeoutError(f'{node_fqn}/set_parameters not available')
        req = srv.Request()
        req.parameters = [Parameter(k, value=v).to_parameter_msg() for k, v in values.items()]
        fut = cli.call_async(req)
        if not probe.spin_until(fut.done, timeout):
            raise TimeoutError(f'{node_fqn}/{name} did not answer')
        res = fut.result()
        return [res.result] if atomic else list(res.results)
    finally:
        probe.node.destroy_client(cli)


def get_parameters(probe: Probe, node_fqn: str, names: list[str],
                   timeout: float = 10.0) -> list[Any]:
    """Current values of parameters of a running node (python values)."""

    cli = probe.node.create_client(GetParameters, f'{node_fqn}/get_parameters')
    try:
        if not probe.spin_until(cli.service_is_ready, timeout):
            raise TimeoutError(f'{node_fqn}/get_parameters not available')
        fut = cli.call_async(GetParameters.Request(names=names))
        if not probe.spin_until(fut.done, timeout):
            raise TimeoutError(f'{node_fqn}/get_parameters did not answer')
        return [parameter_value_to_python(v) for v in fut.result().values]
    finally:
        probe.node.destroy_client(cli)


def observer_qos(lockstep: bool, depth: int = 20000) -> QoSProfile:
    """The graph's stream QoS with a reader queue of ``depth`` samples: an observer in a
    Python thread may fall far behind a lockstep graph running several times faster than
    real time, and what DDS has received waits in the reader's queue (the queue's depth is
    the reader's own; it does not have to match the writers')."""
    base = stream_qos(lockstep)
    return QoSProfile(history=base.history, depth=max(base.depth, depth),
                      reliability=base.reliability, durability=base.durability)


class BackgroundProbe:
    """A :class:`Probe` spinning in a thread, for observing a graph while the calling thread
    blocks (e.g. in :func:`fd_bringup.graph.run_graph`); its subscriptions have the stream
    QoS with a deep reader queue (:func:`observer_qos`)."""

    def __init__(self, domain: int, topics: dict[str, Any], lockstep: bool,
                 name: str = 'fd_probe', start: bool = True) -> None:
        self.probe = Probe(domain, name=name)
        self.boxes = {t: self.probe.subscribe(ty, t, observer_qos(lockstep))
                      for t, ty in topics.items()}
        self._stop = False
        self._th = threading.Thread(target=self._run, daemon=True, name=f'{name}-spin')
        if start:
            self._th.start()

    def start(self) -> None:
        """Start spinning (for ``start=False``: after adding subscriptions of one's own to
        ``probe.node``)."""
        self._th.start()

    def _run(self) -> None:
        try:
            while not self._stop:
                self.probe.executor.spin_once(timeout_sec=0.05)
        except Exception:     # the context shut down under it (close): the thread just ends
            if not self._stop:
                raise

    def close(self) -> None:
        """Stop the spin thread, then tear the probe down. The thread ends within one
        ``spin_once`` (0.05 s plus one callback) unless a loaded machine starves it, so the
        wait is long; the probe's node is destroyed only once the thread has ended:
        destroying entities while another thread is inside the executor can block rclpy for
        good (seen under load: a ``destroy_publisher`` that never returned)."""
        self._stop = True
        self._th.join(60.0)
        if self._th.is_alive():
            # wake it (its wait returns on the context's shutdown) and leave the node to the
            # garbage collector rather than destroy it under the running executor
            rclpy.try_shutdown(context=self.probe.ctx)
            self._th.join(10.0)
            return
        self.probe.close()
