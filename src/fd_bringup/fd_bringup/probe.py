"""An observer in a private rclpy Context: subscribe, spin with bounded timeouts, close.

Used by the tests, the demo and the benchmarks to watch a graph from another process.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import rclpy
from fd_common.node import QOS_STREAM
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import QoSProfile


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

    def subscribe(self, msg_type: Any, topic: str, qos: QoSProfile = QOS_STREAM,
                  raw: bool = False) -> list[tuple[float, Any]]:
        """Collect (monotonic receive time, message) of ``topic``; returns the live list."""
        box: list[tuple[float, Any]] = self.received.setdefault(topic, [])

        def cb(msg: Any) -> None:
            box.append((time.monotonic(), msg))

        self.node.create_subscription(msg_type, topic, cb, qos, raw=raw)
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
