"""ROS node ``controller``: every control law of the thesis behind one interface.

Subscribes ``plant/working_space`` (and, only for the laws that need them,
``<corner>/drive_state`` for the actuator pressures or ``plant/state`` for accelerations,
absolute velocities and, with ``velocity_source`` plant or ``signal_chain`` thesis, the ideal
working-space rate); publishes ``<corner>/valve_current`` at ``rate`` (default 100 Hz) and
``controller/status``.

Law and gains are parameters, changeable at runtime and validated; a change is bumpless
(the differentiator and filter state is kept). Realtime mode: working spaces older than
``stale_timeout`` give zero demand (the passive-safe floor current) and a diagnostic until
``recover_count`` fresh samples arrive. Lockstep mode: the sample of step k is computed once
the working spaces of step k (and the extras the law needs: plant state of step k, drive
states of step k-1) are in.

Realtime watchdog: ``plant/working_space`` is a watched stream (age checked every sample;
with ``qos_watchdog``, the default, also QoS deadline and MANUAL_BY_TOPIC liveliness,
``fd_common.qos.watched_qos``): working spaces older than ``stale_timeout`` or a lost plant
give zero demand at the next sample; the valve commands are published with the same profile
for the drives' watchdogs.

Malformed inputs (NaN or inf in any float field) are refused and counted (``inputs`` on
/diagnostics): working-space corners become invalid (zero demand there), a plant state is
replaced by the last good one, a non-finite pressure is passed on as unknown (NaN); no
non-finite value reaches the differentiator or the published currents.

Runtime read-only (safety): ``current_saturation`` and the drive constants the inverse map
mirrors (``drive.rated_current``, ``drive.underlap``, ``drive.pad_area``) are start-up only.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from fd_common.capture import RowLayout
from fd_common.corners import CORNERS
from fd_common.lockstep import StepInbox, decimation
from fd_common.main import run_node
from fd_common.node import FdNode
from fd_common.qos import stream_qos
from fd_common.schema import ParameterError
from fd_common.watchdog import InputWatch

from fd_controller.core import Controller, ControllerExtras
from fd_controller.params import (
    DRIVE_PREFIX,
    RUNTIME_READ_ONLY,
    build_controller,
    controller_node_specs,
    needs_plant_state,
    needs_pressure,
)
from fd_msgs.msg import ControllerStatus, DriveState, ValveCommand, VehicleState, WorkingSpace

_STATE_FLOATS = ('q', 'q_dot', 'q_ddot', 'working_space', 'working_space_rate', 'corner_acc',
                 'unsprung_disp', 'corner_vel', 'unsprung_vel', 'tyre_force', 'friction_force',
                 'road', 'cg_disp', 'cg_acc', 'pitch', 'roll', 'pitch_acc', 'roll_acc')
_DRIVE_STATE_FLOATS = ('supply_pressure', 'actuator_pressure', 'spool_position', 'current',
                       'flow_supply', 'flow_tank', 'flow_relief', 'hydraulic_power')


def message_finite(msg: Any, fields: tuple[str, ...]) -> bool:
    """True when every listed float (or float array) field of ``msg`` is finite."""
    for f in fields:
        v = getattr(msg, f)
        if isinstance(v, float):
            if not math.isfinite(v):
                return False
        elif not all(math.isfinite(x) for x in v):
            return False
    return True


class ControllerNode(FdNode):
    """See the module docstring."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__('controller', controller_node_specs(), default_rate=100.0,
                         runtime_read_only=RUNTIME_READ_ONLY, **kwargs)
        self.qos = stream_qos(self.lockstep)
        cp, dp = build_controller(self.values)
        self.ctrl = Controller(cp, dp)
        self.decim = decimation(self.values['exchange_rate'], self.rate)
        self.dt_sample = 1.0 / self.rate
        self.pub_cmd = [self.watched_publisher(ValveCommand, f'{c}/valve_current')
                        for c in CORNERS]
        self.pub_status = self.fd_publisher(ControllerStatus, 'controller/status',
                                                self.qos)
        self._status_rows: dict[str, RowLayout] = {}
        self._state_sub = None
        self._pressure_subs: list[Any] = []
        self.latest_state: VehicleState | None = None
        self._good_state: VehicleState | None = None
        self.pressure = np.full(4, np.nan)
        self.x = np.zeros(4)
        self.valid = np.zeros(4, dtype=bool)
        self.sample_k = 0
        self.ws_watch = InputWatch('plant/working_space', self.values['stale_timeout'],
                                   self.values['recover_count'])
        self.watched_subscription(WorkingSpace, 'plant/working_space', self._on_ws,
                                  self.ws_watch)
        self.inbox = StepInbox(('ws',))
        self._first_step: dict[str, int] = {'ws': 0}   # first step each input came for
        self._pending: tuple[Any, Any, bool] | None = None   # lockstep: law awaiting inputs
        self._ensure_inputs(cp)
        if not self.lockstep:
            self.start_realtime(self._on_timer)
        self.get_logger().info(f'controller: {cp.law}, {self.rate:g} Hz, {self.mode}')

    # inputs the law needs ---------------------------------------------------------------
    def _ensure_inputs(self, cp: Any) -> None:
        law = cp.law
        if needs_plant_state(law, cp.signal_chain, cp.velocity_source) and \
                self._state_sub is None:
            self._state_sub = self.fd_subscription(VehicleState, 'plant/state',
                                                       self._on_state, self.qos)
        if needs_pressure(law) and not self._pressure_subs:
            self._pressure_subs = [
                self.fd_subscription(DriveState, f'{c}/drive_state',
                                         lambda m, i=i: self._on_drive_state(i, m), self.qos)
                for i, c in enumerate(CORNERS)]

    @staticmethod
    def _needs_of(cp: Any) -> tuple[str, ...]:
        law = cp.law
        names: tuple[str, ...] = ('ws',)
        if needs_plant_state(law, cp.signal_chain, cp.velocity_source):
            names += ('state',)
        if needs_pressure(law):
            names += tuple(f'p_{c}' for c in CORNERS)
        return names

    def _needs(self) -> tuple[str, ...]:
        return self._needs_of(self.ctrl.params)

    def _seen(self, name: str, step: int) -> None:
        if name not in self._first_step:
            self._first_step[name] = step

    # parameters -------------------------------------------------------------------------
    def check_values(self, values: dict[str, Any]) -> None:
        cp, dp = build_controller(values)
        Controller(cp, dp)

    def apply_values(self, values: dict[str, Any], changed: set[str]) -> None:
        cp, dp = build_controller(values)
        rebuild = any(k.startswith(DRIVE_PREFIX) for k in changed)
        self._ensure_inputs(cp)
        missing = [n for n in self._needs_of(cp) if n not in self._first_step]
        if self.lockstep and missing:
            # the new law reads inputs that are not flowing yet (a subscription just made:
            # their publishers match it after discovery, and only publish what someone
            # subscribes to): keep the present law until a sample has them all
            if self._pending is not None:
                rebuild = rebuild or self._pending[2]
            self._pending = (cp, dp, rebuild)
            self.get_logger().info(f'controller switches to {cp.law} at the first sample '
                                   f'with its inputs ({", ".join(sorted(changed))})')
            return
        self._pending = None
        self._switch(cp, dp, rebuild)
        self.get_logger().info(f'controller now {cp.law} ({", ".join(sorted(changed))})')

    def _switch(self, cp: Any, dp: Any, rebuild: bool) -> None:
        if rebuild:
            old = self.ctrl
            self.ctrl = Controller(cp, dp)
            self.ctrl._est = old._est  # keep the differentiator: bumpless
        else:
            self.ctrl.set_params(cp)

    # callbacks --------------------------------------------------------------------------
    def _on_ws(self, msg: WorkingSpace) -> None:
        step = int(msg.step)
        if self.lockstep and step % self.decim:
            return                       # not a controller sample: nothing to do
        x = np.asarray(msg.x, dtype=float)
        valid = np.asarray(msg.valid, dtype=bool) & np.isfinite(x)
        if not np.all(np.isfinite(x)):
            self.refuse_input('plant/working_space with non-finite values (corners set invalid)')
            x = np.where(np.isfinite(x), x, 0.0)
        if self.lockstep:
            self.inbox.put('ws', step, (x, valid))
            self._try_sample()
        elif self.ws_watch.fresh(self._now(), step):
            self.x, self.valid = x, valid
            self.ws_step = step

    def _on_state(self, msg: VehicleState) -> None:
        step = int(msg.step)
        if not message_finite(msg, _STATE_FLOATS):
            self.refuse_input('plant/state with non-finite values (previous state held)')
            msg = self._good_state if self._good_state is not None else VehicleState(
                corner_acc=[0.0] * 4, corner_vel=[0.0] * 4, unsprung_vel=[0.0] * 4)
        else:
            self._good_state = msg
        if self.lockstep:
            if step % self.decim == 0:
                self._seen('state', step)
                self.inbox.put('state', step, msg)
                self._try_sample()
        else:
            self.latest_state = msg

    def _on_drive_state(self, i: int, msg: DriveState) -> None:
        pa = float(msg.actuator_pressure)
        if not message_finite(msg, _DRIVE_STATE_FLOATS):
            self.refuse_input(f'{CORNERS[i]}/drive_state with non-finite values (pressure unknown)')
            pa = float('nan')
        if self.lockstep:
            nxt = int(msg.step) + 1    # the state after step j is the input of step j+1
            if nxt % self.decim == 0:
                self._seen(f'p_{CORNERS[i]}', nxt)
                self.inbox.put(f'p_{CORNERS[i]}', nxt, pa)
                self._try_sample()
        else:
            self.pressure[i] = pa

    def _now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    # sampling ---------------------------------------------------------------------------
    def _extras(self, state: VehicleState | None, pressure: np.ndarray | None):
        if state is None and pressure is None:
            return None
        kw: dict[str, Any] = {}
        if pressure is not None:
            kw['pressure'] = pressure
        if state is not None:
            kw['body_acc'] = np.asarray(state.corner_acc, dtype=float)
            kw['body_vel'] = np.asarray(state.corner_vel, dtype=float)
            kw['wheel_vel'] = np.asarray(state.unsprung_vel, dtype=float)
            kw['ws_rate'] = np.asarray(state.working_space_rate, dtype=float)
        return ControllerExtras(**kw)

    def _try_sample(self) -> None:
        k = self.sample_k * self.decim
        names = self._needs()
        pend = None
        if self._pending is not None:
            # wait at this sample for the pending law's inputs that flow from it on
            pend = self._needs_of(self._pending[0])
            names += tuple(n for n in pend if n not in names
                           and self._first_step.get(n, k + 1) <= k)
        if k == 0:   # no drive state exists before step 0: use the drives' initial pressure
            names = tuple(n for n in names if not n.startswith('p_'))
        got = self.inbox.take(k, names)
        if got is None:
            return
        if pend is not None and all(n in got or (k == 0 and n.startswith('p_'))
                                    for n in pend):
            cp, dp, rebuild = self._pending
            self._pending = None
            self._switch(cp, dp, rebuild)
            self.get_logger().info(f'controller now {cp.law} (from step {k})')
        x, valid = got['ws']
        pressure = None
        if needs_pressure(self.ctrl.params.law):
            pressure = np.array([got.get(f'p_{c}', np.nan) for c in CORNERS])
        out = self.ctrl.update(k * self.exchange_dt_ns * 1e-9, x, valid,
                               self._extras(got.get('state'), pressure))
        self._publish(k, out, stale=False)
        self.sample_k += 1

    def _on_timer(self) -> None:
        now = self._now()
        stale = self.report_watch(self.ws_watch, 'working_space', now,
                                  'zero demand (passive-safe)', 'control on')
        if stale:
            out = self.ctrl.stale()
        else:
            cp = self.ctrl.params
            law = cp.law
            state = needs_plant_state(law, cp.signal_chain, cp.velocity_source)
            extras = self._extras(self.latest_state if state else None,
                                  self.pressure.copy() if needs_pressure(law) else None)
            out = self.ctrl.update(now, self.x, self.valid, extras)
        self._publish(getattr(self, 'ws_step', 0), out, stale=stale)
        self.sample_k += 1

    def _publish(self, step: int, out, stale: bool) -> None:
        stamp = self.stamp_for_step(step)
        for i in range(4):
            m = ValveCommand()
            m.header.stamp = stamp
            m.header.frame_id = CORNERS[i]
            m.step = step
            m.current = float(out.current[i])
            m.normal_force_demand = float(out.fn_demand[i])
            self.pub_cmd[i].publish(m)
        if not self.wanted(self.pub_status):   # analysis only: nobody listens
            return
        rows = self.row_capture(self.pub_status)
        if rows is not None:    # recorded, nobody subscribed: the numbers only
            law = str(out.law)
            layout = self._status_rows.get(law)
            if layout is None:
                layout = self._status_rows[law] = RowLayout(_STATUS_FIELDS, (
                    ('header.frame_id', ''), ('law', law)))
            surface = np.asarray(out.surface, dtype=float)
            rows.capture_row(stamp.sec * 1_000_000_000 + stamp.nanosec, layout, np.concatenate((
                (step,), out.active, np.where(np.isfinite(surface), surface, 0.0),
                out.fn_demand, out.current, out.x, out.x_dot, (stale,)),
                dtype=float).tobytes())
            return
        s = ControllerStatus()
        s.header.stamp = stamp
        s.step = step
        s.law = str(out.law)
        s.active = [bool(v) for v in out.active]
        s.surface = [float(v) if math.isfinite(v) else 0.0 for v in out.surface]
        s.normal_force_demand = [float(v) for v in out.fn_demand]
        s.current = [float(v) for v in out.current]
        s.x = [float(v) for v in out.x]
        s.x_dot = [float(v) for v in out.x_dot]
        s.inputs_stale = bool(stale)
        self.pub_status.publish(s)


#: a captured controller/status as a row (fd_common.capture.RowLayout), in the order
#: :meth:`ControllerNode._publish` writes it
_STATUS_FIELDS = (('step', 'u8', 1), ('active', 'bool[]', 4), ('surface', 'f8[]', 4),
                  ('normal_force_demand', 'f8[]', 4), ('current', 'f8[]', 4),
                  ('x', 'f8[]', 4), ('x_dot', 'f8[]', 4), ('inputs_stale', 'bool', 1))


def main(args: list[str] | None = None) -> int:
    return run_node(ControllerNode, args, name='controller')


if __name__ == '__main__':
    raise SystemExit(main())


__all__ = ['ControllerNode', 'main', 'ParameterError']
