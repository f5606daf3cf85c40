"""The fault monitor: a probe spun in a background thread (rclpy) that records /diagnostics,
/rosout and the streams the faults' expectations need, and sets the detection, safe, up
and rejoin times of the armed faults' records.
"""

from __future__ import annotations

import threading
import time
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray
from fd_common.corners import CORNERS
from fd_common.qos import QOS_CLOCK, stream_qos
from rcl_interfaces.msg import Log
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock

from fd_bringup.faults.expectations import Expect
from fd_bringup.faults.report import FaultRecord
from fd_bringup.probe import BackgroundProbe, seconds
from fd_msgs.msg import ControllerStatus, DriveState, VehicleState, WorkingSpace


class Monitor:
    """A probe in a background thread that records /diagnostics and the streams the faults
    need, and decides detection / safe / rejoin times."""

    def __init__(self, domain: int, lockstep: bool, topics: set[str]) -> None:


        types = {'plant/state': VehicleState, 'plant/working_space': WorkingSpace,
                 'controller/status': ControllerStatus}
        types.update({f'/{c}/drive_state': DriveState for c in CORNERS})
        self.lock = threading.Lock()
        # spun in its own thread once the subscriptions below exist
        self._bg = BackgroundProbe(domain, {}, lockstep, name='fd_fault_monitor', start=False)
        self.probe = self._bg.probe
        self.t0: float | None = None
        self.sim: float = 0.0
        self.lockstep = lockstep
        self.diag_level: dict[str, int] = {}
        self.diag_log: list[tuple[float, float, str, int, str]] = []
        self.active: list[tuple[FaultRecord, Expect, dict[str, int]]] = []
        self.rejoining: list[tuple[FaultRecord, Expect]] = []
        self.starting: dict[str, FaultRecord] = {}     # logger name -> restarted record
        n = self.probe.node
        # TRANSIENT_LOCAL like the nodes' rosout writers: the first records of a restarted
        # node, logged before discovery matched it with this reader, still arrive
        n.create_subscription(Log, '/rosout', self._on_log,
                              QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE,
                                         durability=DurabilityPolicy.TRANSIENT_LOCAL))
        n.create_subscription(DiagnosticArray, '/diagnostics', self._on_diag,
                              QoSProfile(depth=200, reliability=ReliabilityPolicy.RELIABLE))
        if lockstep:
            n.create_subscription(Clock, '/clock', self._on_clock, QOS_CLOCK)
        q = stream_qos(lockstep)
        for t in sorted(topics):
            n.create_subscription(types[t], t, lambda m, t=t: self._on_msg(t, m), q)
        self._bg.start()

    def now(self) -> float:
        """Time base of the report: sim time in lockstep, wall time after t0 in realtime."""
        if self.lockstep:
            return self.sim
        return time.monotonic() - (self.t0 if self.t0 is not None else time.monotonic())

    def _on_clock(self, msg: Any) -> None:
        self.sim = seconds(msg.clock)

    def level(self, name: str) -> int | None:
        return self.diag_level.get(name)

    def _on_diag(self, arr: Any) -> None:
        with self.lock:
            now = self.now()
            for st in arr.status:
                lvl = st.level[0] if isinstance(st.level, bytes) else int(st.level)
                prev = self.diag_level.get(st.name)
                self.diag_level[st.name] = lvl
                if prev != lvl:
                    self.diag_log.append((time.monotonic(), now, st.name, lvl, st.message))
                if lvl == 0 or prev == lvl:
                    continue
                for rec, exp, snap in self.active:
                    if rec.detected is None and exp.diag is not None and exp.diag(st.name) \
                            and snap.get(st.name, 0) == 0 and rec.injected is not None:
                        rec.detected = now
                        rec.detected_by = f'/diagnostics {st.name}: {st.message}'

    def _on_msg(self, topic: str, msg: Any) -> None:
        with self.lock:
            now = self.now()
            for rec, exp, _snap in self.active:
                if rec.injected is None:
                    continue
                if rec.detected is None and exp.detect is not None and exp.detect(topic, msg):
                    rec.detected = now
                    rec.detected_by = exp.detect_text
                if rec.safe is None and exp.safe is not None and exp.safe(topic, msg):
                    rec.safe = now
                    rec.safe_by = exp.safe_text
            for rec, exp in list(self.rejoining):
                if rec.restarted is not None and rec.rejoined is None and exp.rejoin is not None \
                        and exp.rejoin(topic, msg):
                    rec.rejoined = now
                    self.rejoining.remove((rec, exp))

    def _on_log(self, msg: Any) -> None:
        with self.lock:
            rec = self.starting.pop(msg.name, None)
            if rec is None or rec.up is not None:
                return
            now = self.now()
            if not self.lockstep:
                # when the node logged it (its clock is the system clock in realtime), not
                # when this reader was matched with the node's rosout writer and got it
                age = time.time() - seconds(msg.stamp)
                now -= min(max(age, 0.0), now - (rec.restarted or 0.0))
            rec.up = now

    def arm(self, rec: FaultRecord, exp: Expect) -> None:
        with self.lock:
            self.active.append((rec, exp, dict(self.diag_level)))

    def arm_rejoin(self, rec: FaultRecord, exp: Expect) -> None:
        with self.lock:
            if exp.rejoin is not None:
                self.rejoining.append((rec, exp))
            # the logger name of node /rr/drive is rr.drive
            self.starting[rec.target.strip('/').replace('/', '.')] = rec

    def close(self) -> None:
        self._bg.close()
