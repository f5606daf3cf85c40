"""``ros2_ws/fdsim regress BAG``: replay-driven regression of the controller.

A fresh ``ControllerNode`` is started in this process (private rclpy Context in a domain of
its own, lockstep mode, parameters = the controller parameters stored with the bag). The
recorded ``plant/working_space`` of every controller sample — and the extras its law needs:
``plant/state`` of the same step, ``<c>/drive_state`` of the step before — are fed to it one
sample at a time, exactly as recorded (serialised), and its ``<c>/valve_current`` are compared
with the recorded ones. A lockstep recording must be reproduced bit for bit (``--atol 0``).

Exit code 0 when every compared sample matches, 1 on a mismatch, 2 on a bad bag.
"""

from __future__ import annotations

import math
import sys
import time
from typing import Any

import rclpy
from fd_common.corners import CORNERS
from fd_common.main import make_executor
from fd_common.qos import stream_qos
from fd_common.schema import FdError
from fd_controller.node import ControllerNode
from fd_controller.params import needs_plant_state, needs_pressure

from fd_bringup import procs
from fd_bringup.analysis.run_arrays import run_meta
from fd_bringup.bag import bagio
from fd_bringup.commands import parser
from fd_bringup.composed import overrides
from fd_msgs.msg import DriveState, ValveCommand, VehicleState, WorkingSpace


class RegressError(FdError):
    """The regression could not run (bag without what it needs, controller silent)."""


def _args(argv: list[str]):
    ap = parser('regress', __doc__)
    ap.add_argument('bag', help='recorded run (bag directory, segment or run directory)')
    ap.add_argument('--atol', type=float, default=0.0,
                    help='tolerance on currents [A] and normal-force demands [N] (default 0: '
                    'identical, right for lockstep recordings)')
    ap.add_argument('--timeout', type=float, default=5.0,
                    help='longest wait for the controller output of one sample [s]')
    ap.add_argument('--show', type=int, default=5, help='mismatches listed (default 5)')
    return ap.parse_args(argv)


def _by_step(records) -> dict[int, bytes]:
    out: dict[int, bytes] = {}
    for rec in records:
        out.setdefault(bagio.header_step(rec.data), rec.data)
    return out


def load_inputs(bag: str) -> dict[str, Any]:
    """Everything the regression needs from a bag (pure: no ROS)."""
    doc = bagio.read_run_metadata(bag)
    params = run_meta(doc).get('params', {}).get('/controller')
    if not params:
        raise RegressError(f'{bag}: no controller parameters stored with the bag (record with '
                           'fdsim run, or pass metadata_json to the recorder)')
    counts = bagio.topic_counts(bag)
    law = str(params.get('law', ''))
    need = ['/plant/working_space'] + [f'/{c}/valve_current' for c in CORNERS]
    if needs_plant_state(law, str(params.get('signal_chain', 'project')),
                         str(params.get('velocity_source', 'auto'))):
        need.append('/plant/state')
    if needs_pressure(law):
        need += [f'/{c}/drive_state' for c in CORNERS]
    for t in need:
        if counts.get(t, ('', 0))[1] == 0:
            raise RegressError(f'{bag}: topic {t} has no messages (law {law} needs it)')
    raw: dict[str, list] = {t: [] for t in need}
    for rec in bagio.iterate(bag, need, require=False):
        raw[rec.topic].append(rec)
    cmds: dict[int, list[tuple[float, float] | None]] = {}
    for i, c in enumerate(CORNERS):
        for rec in raw[f'/{c}/valve_current']:
            m = bagio.decode(rec)
            slot = cmds.setdefault(int(m.step), [None] * 4)
            if slot[i] is None:
                slot[i] = (float(m.current), float(m.normal_force_demand))
    return {
        'params': params, 'law': law, 'mode': doc.get('mode', params.get('time_mode')),
        'ws': _by_step(raw['/plant/working_space']),
        'state': _by_step(raw['/plant/state']) if '/plant/state' in raw else None,
        'drive': ({c: _by_step(raw[f'/{c}/drive_state']) for c in CORNERS}
                  if f'/{CORNERS[0]}/drive_state' in raw else None),
        'cmds': cmds,
    }


def compare(recorded: dict[int, list], replayed: dict[int, list], atol: float
            ) -> tuple[int, list[tuple[int, int, str, float, float]]]:
    """Compare per step and corner; returns (samples compared, mismatches as
    (step, corner, quantity, recorded, replayed))."""
    bad = []
    n = 0
    for step in sorted(recorded):
        rec = recorded[step]
        new = replayed.get(step)
        if new is None or any(v is None for v in rec):
            continue
        n += 1
        for i in range(4):
            for j, what in enumerate(('current', 'fn_demand')):
                a, b = rec[i][j], new[i][j]
                same = (a == b) or (math.isnan(a) and math.isnan(b)) or abs(a - b) <= atol
                if not same:
                    bad.append((step, i, what, a, b))
    return n, bad


def run_controller(inp: dict[str, Any], timeout: float) -> tuple[dict[int, list], int]:
    """Feed the recorded inputs to a fresh lockstep ControllerNode; returns its commands by
    step and the decimation."""
    values = {k: v for k, v in inp['params'].items() if k != 'use_sim_time'}
    values['time_mode'] = 'lockstep'
    domain = procs.allocate_domain()
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain)
    nodes: list[Any] = []
    ex = None
    got: dict[int, list] = {}
    try:
        ctrl = ControllerNode(context=ctx, parameter_overrides=overrides(values),
                              namespace='/')
        nodes.append(ctrl)
        feed = rclpy.create_node('fd_regress_feed', context=ctx)
        nodes.append(feed)
        q = stream_qos(True)
        pub_ws = feed.create_publisher(WorkingSpace, '/plant/working_space', q)
        pub_state = (feed.create_publisher(VehicleState, '/plant/state', q)
                     if inp['state'] is not None else None)
        pub_drive = ({c: feed.create_publisher(DriveState, f'/{c}/drive_state', q)
                      for c in CORNERS} if inp['drive'] is not None else None)

        def on_cmd(i: int, m: Any) -> None:
            slot = got.setdefault(int(m.step), [None] * 4)
            if slot[i] is None:
                slot[i] = (float(m.current), float(m.normal_force_demand))

        for i, c in enumerate(CORNERS):
            feed.create_subscription(ValveCommand, f'/{c}/valve_current',
                                     lambda m, i=i: on_cmd(i, m), q)
        ex = make_executor('single', ctx)
        for n in nodes:
            ex.add_node(n)
        pubs = [pub_ws] + ([pub_state] if pub_state else []) + \
            (list(pub_drive.values()) if pub_drive else [])
        deadline = time.monotonic() + 10.0
        while not (all(p.get_subscription_count() >= 1 for p in pubs) and all(
                feed.count_publishers(f'/{c}/valve_current') >= 1 for c in CORNERS)):
            if time.monotonic() > deadline:
                raise RegressError('the fresh controller did not connect within 10 s')
            ex.spin_once(timeout_sec=0.02)
        decim = ctrl.decim
        last = max(inp['cmds'])
        for k in range(0, last + 1, decim):
            if k not in inp['ws']:
                why = '' if inp['mode'] == 'lockstep' else \
                    ' (a realtime recording may start late: regress a lockstep recording)'
                raise RegressError(f'the recording lacks plant/working_space of step {k}{why}')
            if pub_drive is not None and k > 0:
                for c in CORNERS:
                    data = inp['drive'][c].get(k - 1)
                    if data is None:
                        raise RegressError(f'the recording lacks /{c}/drive_state of step '
                                           f'{k - 1}')
                    pub_drive[c].publish(data)
            if pub_state is not None:
                data = inp['state'].get(k)
                if data is None:
                    raise RegressError(f'the recording lacks plant/state of step {k}')
                pub_state.publish(data)
            pub_ws.publish(inp['ws'][k])
            t_end = time.monotonic() + timeout
            while not (k in got and all(v is not None for v in got[k])):
                if time.monotonic() > t_end:
                    raise RegressError(f'the fresh controller gave no output for step {k} '
                                       f'within {timeout:g} s')
                ex.spin_once(timeout_sec=0.01)
        return got, decim
    finally:
        if ex is not None:
            ex.shutdown()
        for n in reversed(nodes):
            n.destroy_node()
        rclpy.try_shutdown(context=ctx)
        procs.release_domain(domain)


def main(argv: list[str] | None = None) -> int:
    args = _args(list(sys.argv[1:] if argv is None else argv))
    t0 = time.monotonic()
    inp = load_inputs(args.bag)
    replayed, decim = run_controller(inp, args.timeout)
    n, bad = compare(inp['cmds'], replayed, args.atol)
    extras = ['plant/working_space'] + (['plant/state'] if inp['state'] is not None else []) \
        + (['<c>/drive_state'] if inp['drive'] is not None else [])
    print(f'regress: {args.bag}: law {inp["law"]}, {inp["mode"]} recording, inputs '
          f'{", ".join(extras)}; {n} samples x 4 corners compared in '
          f'{time.monotonic() - t0:.1f} s')
    if n == 0:
        print('regress: FAIL: no recorded sample to compare', file=sys.stderr)
        return 1
    if bad:
        steps = sorted({b[0] for b in bad})
        worst = max(bad, key=lambda b: abs(b[3] - b[4]) if math.isfinite(b[3] - b[4])
                    else math.inf)
        print(f'regress: FAIL: {len(steps)} of {n} samples differ (first at step {steps[0]}, '
              f'largest |diff| {abs(worst[3] - worst[4]):.6g} in {worst[2]} at step '
              f'{worst[0]} {CORNERS[worst[1]]})')
        for step, i, what, a, b in bad[:max(0, args.show)]:
            print(f'  step {step} {CORNERS[i]} {what}: recorded {a!r}, replayed {b!r}')
        if inp['mode'] != 'lockstep' and args.atol == 0:
            print('  (a realtime recording is not reproducible bit for bit; see --atol)')
        return 1
    print(f'regress: PASS: all {n} samples identical' if args.atol == 0 else
          f'regress: PASS: all {n} samples within {args.atol:g}')
    return 0


if __name__ == '__main__':
    from fd_bringup.cli import main as cli_main
    raise SystemExit(cli_main(['regress'] + sys.argv[1:]))
