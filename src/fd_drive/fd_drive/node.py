"""ROS node ``drive``: one corner's valve, pump/relief, actuator and friction pad.

Run one per corner in its namespace: ``ros2 run fd_drive drive --ros-args -r __ns:=/rr``.
Subscribes ``valve_current`` and ``damper_motion``; publishes ``friction_force`` and
``drive_state`` at the exchange rate.

Order within exchange step k (the batch engine does the same): the friction force of step k
comes from the present hydraulic state and the motion of step k; then the hydraulics are
integrated over [t_k, t_k+1] with the current of step k held.

Safe state: when valve commands are stale (realtime: older than ``stale_timeout``) the drive
commands the vent position (``-rated_current``: spool at -u, the actuator pressure falls to
the back-pressure level), flags ``safe_state`` and reports on /diagnostics; it leaves the
safe state after ``recover_count`` fresh commands. Lockstep runs have no staleness: the
barrier waits for every command.

Realtime watchdog: ``valve_current`` is a watched stream: a command older than
``stale_timeout`` (checked every exchange period) puts the drive into the safe state; with
``qos_watchdog`` (the default) a missed QoS deadline or a lost publisher (MANUAL_BY_TOPIC
liveliness, see ``fd_common.qos.watched_qos``) does so at once as well. ``friction_force``
is published with the same profile for the plant's watchdog. A refused (non-finite) command
is not fresh and selects the safe current at once.

Runtime read-only (safety): ``rated_current`` (it sets the spool gain kz and the safe vent
current), ``underlap`` (kz) and ``pad_area`` (force per pressure) must agree with the
controller's inverse map (``drive.*`` there), so they can only be set at start-up.
"""

from __future__ import annotations

import math
import struct
from typing import Any

from fd_common.capture import RowLayout
from fd_common.lockstep import StepInbox, decimation
from fd_common.main import run_node
from fd_common.node import FdNode
from fd_common.qos import stream_qos
from fd_common.schema import ParameterError
from fd_common.watchdog import InputWatch

from fd_drive.core.drive import Drive
from fd_drive.params import (
    RUNTIME_READ_ONLY,
    command_current,
    drive_node_specs,
    effective_drive_params,
)
from fd_msgs.msg import DamperMotion, DriveState, FrictionForce, ValveCommand

#: a captured drive_state as a row (fd_common.capture.RowLayout), in the order of _STATE_ROW
_STATE_FIELDS = (('step', 'u8', 1), ('supply_pressure', 'f8', 1),
                 ('actuator_pressure', 'f8', 1), ('spool_position', 'f8', 1),
                 ('current', 'f8', 1), ('flow_supply', 'f8', 1), ('flow_tank', 'f8', 1),
                 ('flow_relief', 'f8', 1), ('hydraulic_power', 'f8', 1),
                 ('safe_state', 'bool', 1))
_STATE_ROW = struct.Struct(f'<{len(_STATE_FIELDS)}d')


class DriveNode(FdNode):
    """See the module docstring."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__('drive', drive_node_specs(), default_rate=500.0,
                         runtime_read_only=RUNTIME_READ_ONLY, **kwargs)
        self.qos = stream_qos(self.lockstep)
        self.p = effective_drive_params(self.values)
        self.drive = Drive(self.p)
        self.dt = 1.0 / self.rate
        self.cmd_decim = decimation(self.values['exchange_rate'], self.values['command_rate'],
                                    'command_rate')
        self.safe_current = -self.p.rated_current
        self.current_cmd = self.safe_current
        self.x = 0.0
        self.x_dot = 0.0
        self.step_k = 0
        self.safe = not self.lockstep
        self.frame_id = self.get_namespace().strip('/') or 'corner'
        self.pub_force = self.watched_publisher(FrictionForce, 'friction_force')
        self.pub_state = self.fd_publisher(DriveState, 'drive_state', self.qos)
        self._state_row = RowLayout(_STATE_FIELDS, (('header.frame_id', self.frame_id),))
        self.cmd_watch = InputWatch('valve_current', self.values['stale_timeout'],
                                    self.values['recover_count'])
        self.watched_subscription(ValveCommand, 'valve_current', self._on_command,
                                  self.cmd_watch)
        self.fd_subscription(DamperMotion, 'damper_motion', self._on_motion, self.qos)
        self.inbox = StepInbox(('motion', 'current'))
        if not self.lockstep:
            self.start_realtime(self._on_timer)
            self.report_watch(self.cmd_watch, 'command', self.now_s(), 'safe state (vent)',
                              'normal')
        self.get_logger().info(
            f'drive {self.get_namespace()}: mu={self.p.mu:g}, supply '
            f'{self.values["supply_mode"]}'
            f'{" (ideal, Ps = Pc)" if self.p.ideal_supply else " (pump/relief model)"}, '
            f'{self.rate:g} Hz, {self.mode}')
        for w in self.drive.take_new_warnings():
            self.get_logger().warning(w)

    # parameters -------------------------------------------------------------------------
    def check_values(self, values: dict[str, Any]) -> None:
        effective_drive_params(values).check()

    def apply_values(self, values: dict[str, Any], changed: set[str]) -> None:
        new = effective_drive_params(values)
        if new != self.p:
            self.p = new
            self.drive.set_params(new)   # keeps the hydraulic state and the pad's memory
            self.safe_current = -new.rated_current
            self.get_logger().warning(f'drive parameters changed ({", ".join(sorted(changed))})'
                                      f'; state kept at PA={self.drive.pa:.4g} Pa')
        if 'fault.stuck' in changed or 'fault.stuck_position' in changed:
            self.get_logger().warning(
                f'valve stuck fault {"on" if values["fault.stuck"] else "off"}')

    # inputs -----------------------------------------------------------------------------
    def _on_command(self, msg: ValveCommand) -> None:
        i = float(msg.current)
        ok = math.isfinite(i) and math.isfinite(float(msg.normal_force_demand))
        if not ok:
            self.refuse_input('valve_current with non-finite fields (safe current used)')
            i = self.safe_current
        i = max(-self.p.rated_current, min(self.p.rated_current, i))
        if self.lockstep:
            self.inbox.put('current', int(msg.step), i)
            self._try_step()
        elif not ok:
            self.current_cmd = self.safe_current   # refused: not fresh, safe at once
        elif self.cmd_watch.fresh(self._now(), int(msg.step)):
            self.current_cmd = i

    def _on_motion(self, msg: DamperMotion) -> None:
        x, xd = float(msg.x), float(msg.x_dot)
        if not (math.isfinite(x) and math.isfinite(xd)):
            self.refuse_input('damper_motion not finite (previous motion held)')
            x, xd = self.x, self.x_dot
        if self.lockstep:
            self.inbox.put('motion', int(msg.step), (x, xd))
            self._try_step()
        else:
            self.x, self.x_dot = x, xd

    def _now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    # stepping ---------------------------------------------------------------------------
    def _try_step(self) -> None:
        k = self.step_k
        need = ('motion', 'current') if k % self.cmd_decim == 0 else ('motion',)
        got = self.inbox.take(k, need)
        if got is None:
            return
        self.x, self.x_dot = got['motion']
        if 'current' in got:
            self.current_cmd = got['current']
        self._exchange(self.current_cmd)

    def _on_timer(self) -> None:
        self.safe = self.report_watch(self.cmd_watch, 'command', self._now(),
                                      'safe state (vent)', 'normal')
        self._exchange(self.safe_current if self.safe else self.current_cmd)

    def _exchange(self, current: float) -> None:
        k = self.step_k
        stamp = self.stamp_for_step(k)
        fd, fn = self.drive.output(self.x, self.x_dot)
        if not self.values['friction_enabled']:
            fd = 0.0
        f = FrictionForce()
        f.header.stamp = stamp
        f.header.frame_id = self.frame_id
        f.step = k
        f.friction_force = float(fd)
        f.normal_force = float(fn)
        self.pub_force.publish(f)
        applied = command_current(self.values, self.p, current)
        self.drive.advance(applied, self.x_dot, self.dt)
        for w in self.drive.take_new_warnings():    # once: a physical supply's relief closing
            self.get_logger().warning(w)
        if k % self.values['state_decimation'] == 0 and self.wanted(self.pub_state):
            ps, pa, z, q1, q3, qrv, hp = self.drive.report()
            if not self.values['friction_enabled']:
                hp = 0.0   # a corner without a friction damper (the passive car) draws none
            rows = self.row_capture(self.pub_state)
            if rows is not None:    # recorded, nobody subscribed: the numbers only
                rows.capture_row(k * self.exchange_dt_ns, self._state_row, _STATE_ROW.pack(
                    k, ps, pa, z, applied, q1, q3, qrv, hp, self.safe))
            else:
                s = DriveState()
                s.header.stamp = stamp
                s.header.frame_id = f.header.frame_id
                s.step = k
                s.supply_pressure = float(ps)
                s.actuator_pressure = float(pa)
                s.spool_position = float(z)
                s.current = float(applied)
                s.flow_supply = float(q1)
                s.flow_tank = float(q3)
                s.flow_relief = float(qrv)
                s.hydraulic_power = float(hp)
                s.safe_state = bool(self.safe)
                self.pub_state.publish(s)
        self.step_k = k + 1


def main(args: list[str] | None = None) -> int:
    return run_node(DriveNode, args, name='drive')


if __name__ == '__main__':
    raise SystemExit(main())


__all__ = ['DriveNode', 'main', 'ParameterError']
