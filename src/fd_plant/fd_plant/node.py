"""ROS node ``plant``: the 1-DOF rig, the quarter car or the 7-DOF ride model.

Subscribes ``road/profile`` and ``<corner>/friction_force`` (corners fl, fr, rl, rr);
publishes ``<corner>/damper_motion`` (true relative motion, for the drives, every step),
``plant/working_space`` (measured, through the sensor model, at ``ws_publish_rate``: every
step, or in lockstep scenarios at the controller's samples) and ``plant/state``.

The model starts at its static equilibrium at rest, or with the sprung mass displaced by
``initial_body_displacement`` (a free response, thesis §4.4/§4.5); the first published
outputs (step 0) are of that state.

Sign convention (stated once, in ``fd_plant.core``): a corner's friction force acts on the
body corner, positive up, with the reaction on the wheel below.

Realtime mode: a timer at ``rate`` steps the model by 1/rate with the latest inputs held; a
corner whose friction force is older than ``stale_timeout`` is taken as zero (one warning,
a diagnostic, ``friction_stale`` in the state) until ``recover_count`` fresh samples arrive.
Lockstep mode: step k is integrated once the road profile and the four friction forces of
step k are in; the outputs are stamped k+1.

Realtime watchdog: the four ``friction_force`` inputs are watched streams (age checked every
step; with ``qos_watchdog``, the default, also QoS deadline and MANUAL_BY_TOPIC liveliness,
``fd_common.qos.watched_qos``): a killed or hung drive makes its corner stale within
``stale_timeout`` plus one step (zero force there, ``<corner>_friction`` WARN on
/diagnostics); a restarted drive (its step counter starts again) rejoins after
``recover_count`` samples. ``plant/working_space`` is published with the same profile for
the controller's watchdog.

Malformed inputs (a NaN or inf in any float field) are refused and counted (``inputs`` on
/diagnostics, ``bad_inputs``): a road profile is replaced by the last good one, a friction
force by 0 and, in realtime, does not count as fresh; the model state never sees them.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from fd_common.capture import RowLayout
from fd_common.corners import CORNERS
from fd_common.lockstep import StepInbox
from fd_common.main import run_node
from fd_common.node import FdNode
from fd_common.qos import QOS_CLOCK, stream_qos
from fd_common.schema import ParameterError
from fd_common.watchdog import InputWatch
from rosgraph_msgs.msg import Clock

from fd_msgs.msg import DamperMotion, FrictionForce, RoadProfile, VehicleState, WorkingSpace
from fd_plant.core import WorkingSpaceSensor, make_plant
from fd_plant.params import (
    apply_initial_state,
    apply_sensor_faults,
    build_model_params,
    build_sensor_params,
    plant_specs,
    ws_decimation,
)

_FAULTS = ('fault.ws_bias', 'fault.ws_noise', 'fault.ws_freeze', 'fault.ws_dropout')


class PlantNode(FdNode):
    """See the module docstring."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__('plant', plant_specs(), default_rate=500.0, **kwargs)
        self.qos = stream_qos(self.lockstep)
        self.plant = make_plant(self.values['model'],
                                build_model_params(self.values))
        apply_initial_state(self.plant, self.values)    # once, at start (read-only)
        self.sensor = WorkingSpaceSensor(build_sensor_params(self.values),
                                         seed=self.values['seed'])
        self._apply_faults(self.values)
        self._velocity_maps()
        self.dt = 1.0 / self.rate
        self.ws_decim = ws_decimation(self.values)
        self.fd = np.zeros(4)
        self.road = np.zeros(4)
        self.road_dot = np.zeros(4)
        self.step_k = 0
        self.pub_motion = [self.fd_publisher(DamperMotion, f'{c}/damper_motion', self.qos)
                           for c in CORNERS]
        self.pub_ws = self.watched_publisher(WorkingSpace, 'plant/working_space')
        self.pub_state = self.fd_publisher(VehicleState, 'plant/state', self.qos)
        self._state_rows: dict[tuple[int, str], RowLayout] = {}
        self.fd_subscription(RoadProfile, 'road/profile', self._on_road, self.qos)
        self.watch = [InputWatch(f'{c}/friction_force', self.values['stale_timeout'],
                                 self.values['recover_count']) for c in CORNERS]
        for i, c in enumerate(CORNERS):
            self.watched_subscription(FrictionForce, f'{c}/friction_force',
                                      lambda m, i=i: self._on_friction(i, m), self.watch[i])
        self.inbox = StepInbox(('road',) + CORNERS)
        self.started = False
        self._clock_sub = None
        if self.lockstep:
            self._clock_sub = self.fd_subscription(Clock, '/clock', self._on_clock,
                                                       QOS_CLOCK)
        else:
            self.start_realtime(self._on_timer)
        self.get_logger().info(f'plant: {self.plant.model_name}, {self.rate:g} Hz, {self.mode}')

    # parameters -------------------------------------------------------------------------
    def check_values(self, values: dict[str, Any]) -> None:
        ws_decimation(values)
        build_model_params(values)
        build_sensor_params(values)

    def apply_values(self, values: dict[str, Any], changed: set[str]) -> None:
        if changed & set(_FAULTS):
            self._apply_faults(values)
            self.get_logger().warning('sensor faults now: ' + ', '.join(
                f'{k}={list(values[k])}' for k in _FAULTS if any(values[k])))
        if any(k.startswith(self.values['model'] + '.') for k in changed):
            # runtime change of model constants: rebuild, keep the state
            state = self.plant.state.copy()
            t = self.plant.time
            self.plant = make_plant(values['model'], build_model_params(values))
            self.plant.reset(state, time=t)
            self._velocity_maps()
        if any(k.startswith('sensor.') for k in changed):
            self.sensor = WorkingSpaceSensor(build_sensor_params(values), seed=values['seed'])
            self._apply_faults(values)

    def _velocity_maps(self) -> None:
        # unsprung displacement = C_u X + D_u u is linear in q (and z0 for the 1-DOF base),
        # so its rate is C_u[:, :n] q_dot + D_u[:, :4] z0_dot
        m = self.plant.model
        sl = m.slices['unsprung_disp']
        self._cu = m.c[sl, :m.n_q].copy()
        self._du = m.d[sl, :4].copy()

    def _apply_faults(self, values: dict[str, Any]) -> None:
        apply_sensor_faults(self.sensor, values)

    # inputs -----------------------------------------------------------------------------
    def _on_road(self, msg: RoadProfile) -> None:
        z0 = np.asarray(msg.z0, dtype=float)
        zd = np.asarray(msg.z0_dot, dtype=float)
        if not (np.all(np.isfinite(z0)) and np.all(np.isfinite(zd))):
            self.refuse_input('road/profile with non-finite values (previous profile held)')
            z0, zd = self.road.copy(), self.road_dot.copy()
        if self.lockstep:
            self.inbox.put('road', int(msg.step), (z0, zd))
            self._try_step()
        else:
            self.road, self.road_dot = z0, zd

    def _on_friction(self, i: int, msg: FrictionForce) -> None:
        f = float(msg.friction_force)
        ok = math.isfinite(f) and math.isfinite(float(msg.normal_force))
        if not ok:
            self.refuse_input(f'{CORNERS[i]}/friction_force not finite (taken as 0)')
            f = 0.0
        if self.lockstep:
            self.inbox.put(CORNERS[i], int(msg.step), f)
            self._try_step()
        elif not ok:
            self.fd[i] = 0.0    # refused: not fresh, zero force at once
        elif self.watch[i].fresh(self._now(), int(msg.step)):
            self.fd[i] = f

    def _now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    # stepping ---------------------------------------------------------------------------
    def _on_clock(self, msg: Clock) -> None:
        if not self.started:
            self.started = True
            self.step_k = 0
            self.publish_outputs(0)
            self._try_step()
        if self._clock_sub is not None:   # only the first tick matters: stop the deliveries
            sub, self._clock_sub = self._clock_sub, None
            self.fd_destroy_subscription(sub)

    def _try_step(self) -> None:
        if not self.started:
            return
        got = self.inbox.take(self.step_k)
        if got is None:
            return
        z0, zd = got['road']
        self.road, self.road_dot = z0, zd
        self.fd = np.array([got[c] for c in CORNERS])
        self.plant.step(z0, zd, self.fd, self.dt)
        self.step_k += 1
        self.publish_outputs(self.step_k)

    def _on_timer(self) -> None:
        now = self._now()
        fd = self.fd.copy()
        for i, w in enumerate(self.watch):
            if self.report_watch(w, f'{CORNERS[i]}_friction', now, 'friction force taken as 0',
                                 'friction force applied'):
                fd[i] = 0.0
        self.plant.step(self.road, self.road_dot, fd, self.dt)
        self.step_k += 1
        self.publish_outputs(self.step_k, fd)

    def publish_outputs(self, step: int, fd_applied: np.ndarray | None = None) -> None:
        out = self.plant.outputs()
        stamp = self.stamp_for_step(step)
        ws = out.working_space
        wsr = out.working_space_rate
        for i in range(4):
            m = DamperMotion()
            m.header.stamp = stamp
            m.header.frame_id = CORNERS[i]
            m.step = step
            m.x = float(ws[i])
            m.x_dot = float(wsr[i])
            self.pub_motion[i].publish(m)
        if step % self.ws_decim == 0:    # the sensor is read at the publishing rate
            x_meas, valid = self.sensor.measure(out.time, ws)
            w = WorkingSpace()
            w.header.stamp = stamp
            w.header.frame_id = 'base_link'
            w.step = step
            w.x = [float(v) for v in x_meas]
            w.valid = [bool(v) for v in valid]
            self.pub_ws.publish(w)
        if step % self.values['state_decimation'] == 0 and self.wanted(self.pub_state):
            rows = self.row_capture(self.pub_state)
            if rows is not None:    # recorded, nobody subscribed: the numbers only
                key = (len(out.q), self.plant.model_name)
                layout = self._state_rows.get(key)
                if layout is None:
                    layout = self._state_rows[key] = _state_layout(*key)
                rows.capture_row(stamp.sec * 1_000_000_000 + stamp.nanosec, layout,
                                 self._state_row(step, out, fd_applied).tobytes())
            else:
                self.pub_state.publish(self._state_msg(step, stamp, out, fd_applied))

    def _state_values(self, out, fd_applied) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        uv = self._cu @ out.q_dot + self._du @ self.road_dot
        fd = self.fd if fd_applied is None else fd_applied
        stale = _NONE_STALE if self.lockstep else np.array([bool(w.stale) for w in self.watch])
        return uv, fd, stale

    def _state_row(self, step: int, out, fd_applied) -> np.ndarray:
        """The fields of :func:`_state_layout` in its order."""
        uv, fd, stale = self._state_values(out, fd_applied)
        return np.concatenate((
            (step,), out.q, out.q_dot, out.q_ddot, out.working_space,
            out.working_space_rate, out.corner_acc, out.unsprung_disp,
            uv + out.working_space_rate, uv, out.tyre_force, fd, self.road,
            (out.cg_disp, out.cg_acc, out.pitch, out.roll, out.pitch_acc, out.roll_acc),
            stale), dtype=float)

    def _state_msg(self, step: int, stamp, out, fd_applied) -> VehicleState:
        uv, fd, stale = self._state_values(out, fd_applied)
        s = VehicleState()
        s.header.stamp = stamp
        s.header.frame_id = 'base_link'
        s.step = step
        s.model = self.plant.model_name
        s.q = [float(v) for v in out.q]
        s.q_dot = [float(v) for v in out.q_dot]
        s.q_ddot = [float(v) for v in out.q_ddot]
        s.working_space = [float(v) for v in out.working_space]
        s.working_space_rate = [float(v) for v in out.working_space_rate]
        s.corner_acc = [float(v) for v in out.corner_acc]
        s.unsprung_disp = [float(v) for v in out.unsprung_disp]
        s.tyre_force = [float(v) for v in out.tyre_force]
        s.unsprung_vel = [float(v) for v in uv]
        s.corner_vel = [float(v) for v in uv + out.working_space_rate]
        s.friction_force = [float(v) for v in fd]
        s.road = [float(v) for v in self.road]
        s.cg_disp = float(out.cg_disp)
        s.cg_acc = float(out.cg_acc)
        s.pitch = float(out.pitch)
        s.roll = float(out.roll)
        s.pitch_acc = float(out.pitch_acc)
        s.roll_acc = float(out.roll_acc)
        s.friction_stale = [bool(v) for v in stale]
        return s


#: lockstep has no stale inputs (the barrier waits for every one)
_NONE_STALE = np.zeros(4, dtype=bool)


def _state_layout(n_q: int, model: str) -> RowLayout:
    """A captured plant/state as a row (fd_common.capture), in the order of
    :meth:`PlantNode._state_row`."""
    four = ('working_space', 'working_space_rate', 'corner_acc', 'unsprung_disp', 'corner_vel',
            'unsprung_vel', 'tyre_force', 'friction_force', 'road')
    one = ('cg_disp', 'cg_acc', 'pitch', 'roll', 'pitch_acc', 'roll_acc')
    return RowLayout(
        (('step', 'u8', 1), ('q', 'f8[]', n_q), ('q_dot', 'f8[]', n_q), ('q_ddot', 'f8[]', n_q))
        + tuple((f, 'f8[]', 4) for f in four) + tuple((f, 'f8', 1) for f in one)
        + (('friction_stale', 'bool[]', 4),),
        (('header.frame_id', 'base_link'), ('model', model)))


def main(args: list[str] | None = None) -> int:
    return run_node(PlantNode, args, name='plant')


if __name__ == '__main__':
    raise SystemExit(main())


__all__ = ['PlantNode', 'main', 'ParameterError']
