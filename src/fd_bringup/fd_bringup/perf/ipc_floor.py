"""The floor of a per-node lockstep exchange on this machine: rclpy processes that do nothing
but exchange the graph's messages in the graph's pattern.

A hub process (the plant's place) publishes one ``<c>/damper_motion`` per corner, each echo
process (a drive's place) answers at once with a ``<c>/friction_force`` of the same step, and
the hub starts the next step when it has all answers: the two inter-process hops of every
exchange step of the per-node lockstep graph, with the graph's types, QoS (lockstep streams)
and executor (EventsExecutor), and no model work at all. The steps per second it reaches is
the highest exchange rate a per-node lockstep graph of rclpy processes can run at here;
``fdsim bench``'s ``lockstep_rtf_per_node_1khz`` is to be read against it (floor / 1000).

    python -m fd_bringup.perf.ipc_floor [--corners 4] [--steps 3000] [--json]
                                   [--best-effort] [--volatile]

``--graph`` carries the graph's whole exchange instead: eight processes in the places of
the road, the plant, four drives, the controller and the lockstep master, exchanging what the
per-node lockstep graph exchanges per step (the road profile published ahead of the clock,
four damper motions, four friction forces; at the controller's samples the working spaces to
the controller and the master, four valve currents and the ``/clock`` tick to every node's
ROS clock), with the graph's types, QoS, executor, sessions and start rule, and no model
work. ``fdsim bench`` runs both just before each per-node 1 kHz run
(``lockstep_floor_per_node_1khz``, ``lockstep_floor_graph_exchange_1khz``). ``--best-effort`` and
``--volatile`` show what the lockstep streams' QoS (RELIABLE, TRANSIENT_LOCAL) costs; the graph
keeps it, because a lockstep barrier must never lose a sample (at start-up, before every
writer has matched its readers, only the durable history guarantees that).

``--realtime`` measures the same floor for the realtime graph: seven processes in the
graph's places (road, plant, four drives, controller), each on a wall-clock timer at the
graph's default rate (500 Hz; controller 100 Hz) publishing the graph's messages with its
realtime QoS (the watched streams with their deadline and MANUAL_BY_TOPIC liveliness;
``--no-qos-watchdog``: without, as the graph with ``qos_watchdog:=false``) and doing
nothing else; it prints their CPU over a window (``realtime_floor_cpu_cores``), the least
CPU in which rclpy processes can run that pattern here, to be read against
``realtime_cpu_cores`` (target: under 1.2 cores).

Figures, not assertions. The processes get their DDS environment from the caller
(``fdsim env`` or :func:`fd_bringup.procs.ros_env`).
"""

from __future__ import annotations

import argparse
import copy
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import rclpy
from fd_common.corners import CORNERS
from fd_common.lockstep import StepInbox, decimation
from fd_common.lockstep import dt_ns as step_ns
from fd_common.main import make_executor, spin
from fd_common.qos import QOS_STREAM, stream_qos, watched_qos
from fd_common.startup import READY_DIR_ENV, mark_ready
from rclpy.executors import ExternalShutdownException
from rclpy.qos import DurabilityPolicy, ReliabilityPolicy
from rclpy.task import Future
from rosgraph_msgs.msg import Clock

from fd_bringup.graph import StartupWatch
from fd_bringup.procs import cpu_seconds
from fd_msgs.msg import DamperMotion, FrictionForce, RoadProfile, ValveCommand, WorkingSpace


def _qos():
    """The lockstep stream QoS, or the variant named in ``FD_FLOOR_QOS`` (set by the
    options, inherited by the echo processes)."""
    q = copy.copy(stream_qos(True))     # a copy: the shared constant stays as it is
    v = os.environ.get('FD_FLOOR_QOS', '').split(',')
    if 'best_effort' in v:
        q.reliability = ReliabilityPolicy.BEST_EFFORT
    if 'volatile' in v:
        q.durability = DurabilityPolicy.VOLATILE
    return q


def _serve(node, on_exit=None) -> None:
    """Serve a floor process as the graph's nodes are served (``fd_common.main.spin`` on the
    EventsExecutor: many events per call) until SIGINT or SIGTERM, then shut down."""
    ex = make_executor('events')
    ex.add_node(node)
    try:
        spin(ex, node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if on_exit is not None:
            on_exit()
        node.destroy_node()
        rclpy.try_shutdown()


def _echo(corner: str) -> None:

    rclpy.init()
    node = rclpy.create_node(f'echo_{corner}')
    q = _qos()
    pub = node.create_publisher(FrictionForce, f'/{corner}/friction_force', q)
    out = FrictionForce()

    def on_motion(m):
        out.header = m.header
        out.step = m.step
        out.friction_force = -m.x_dot
        pub.publish(out)
    node.create_subscription(DamperMotion, f'/{corner}/damper_motion', on_motion, q)
    _serve(node)


def _rt_role(role: str) -> None:
    """One process of the realtime skeleton (see the module docstring)."""

    rclpy.init()
    name, _, corner = role.partition(':')
    node = rclpy.create_node(f'rt_{name}_{corner}' if corner else f'rt_{name}')
    # the watched streams (valve currents, working spaces, friction) with the realtime graph's
    # QoS: the DDS deadline and liveliness, or with --no-qos-watchdog the plain stream QoS
    w = QOS_STREAM if os.environ.get('FD_FLOOR_NO_QOS_WATCHDOG') else watched_qos(0.05, 0.05)
    # what each place of the graph publishes on its timer and subscribes to
    motion = [(DamperMotion, f'/{c}/damper_motion', QOS_STREAM) for c in CORNERS]
    friction = [(FrictionForce, f'/{c}/friction_force', w) for c in CORNERS]
    currents = [(ValveCommand, f'/{c}/valve_current', w) for c in CORNERS]
    road = (RoadProfile, 'road/profile', QOS_STREAM)
    ws = (WorkingSpace, 'plant/working_space', w)
    rate, pubs, subs = {
        'road': (500.0, [road], []),
        'plant': (500.0, [*motion, ws], [road, *friction]),
        'drive': (500.0, [(FrictionForce, f'/{corner}/friction_force', w)],
                  [(DamperMotion, f'/{corner}/damper_motion', QOS_STREAM),
                   (ValveCommand, f'/{corner}/valve_current', w)]),
        'controller': (100.0, currents, [ws]),
    }[name]
    writers = [(ty, node.create_publisher(ty, topic, q)) for ty, topic, q in pubs]
    for ty, topic, q in subs:
        node.create_subscription(ty, topic, lambda m: None, q)
    ticks = [0]

    def tick():
        stamp = node.get_clock().now().to_msg()
        for ty, pub in writers:
            m = ty()
            m.header.stamp = stamp
            m.step = ticks[0]
            pub.publish(m)

    def on_timer():
        try:
            tick()
        except Exception:           # publish raced the shutdown (SIGTERM)
            if node.context.ok():
                raise
            return
        ticks[0] += 1
    node.create_timer(1.0 / rate, on_timer)
    t0 = time.monotonic()
    mark_ready(role)
    _serve(node, on_exit=lambda: print(json.dumps(
        {'role': role, 'rate': ticks[0] / (time.monotonic() - t0), 'set_rate': rate}),
        flush=True))


def realtime_floor(window: float = 8.0, warmup: float = 4.0) -> dict[str, object]:
    """CPU of the seven-process realtime skeleton over ``window`` seconds."""


    roles = ['road', 'plant', *[f'drive:{c}' for c in CORNERS], 'controller']
    ready = Path(tempfile.mkdtemp(prefix='fd_floor_ready_'))
    env = {**os.environ, READY_DIR_ENV: str(ready)}
    kids = {r: subprocess.Popen([sys.executable, '-m', 'fd_bringup.perf.ipc_floor', '--role', r],
                                env=env, stdout=subprocess.PIPE, text=True)
            for r in roles}
    try:
        # the warm-up counts from the moment every role is up, however long start-up took
        watch = StartupWatch(kids, ready, 60.0)
        while not watch.up(time.monotonic()):
            time.sleep(0.05)
        time.sleep(warmup)
        c0 = {r: cpu_seconds(k.pid) for r, k in kids.items()}
        t0 = time.monotonic()
        time.sleep(window)
        dt = time.monotonic() - t0
        cpu = {r: (cpu_seconds(k.pid) - c0[r]) / dt for r, k in kids.items()}
    finally:
        for k in kids.values():
            k.terminate()
        shutil.rmtree(ready, ignore_errors=True)
    rates = {}
    for r, k in kids.items():
        try:
            out, _ = k.communicate(timeout=15)
            rec = json.loads(out.strip().splitlines()[-1])
            rates[r] = rec['rate'] / rec['set_rate']
        except (subprocess.TimeoutExpired, ValueError, IndexError):
            k.kill()
            rates[r] = float('nan')
    return {'realtime_floor_cpu_cores': sum(cpu.values()), 'realtime_floor_cpu_per_role': cpu,
            # a role that reported nothing makes the lowest rate unknown (NaN), not skipped
            'realtime_floor_min_rate_ratio': float('nan') if any(
                v != v for v in rates.values()) else min(rates.values()),
            'realtime_floor_rate_ratio_per_role': rates, 'window_s': window}


def _hub(corners: tuple[str, ...], steps: int, kids: list[int]) -> dict[str, float]:

    rclpy.init()
    node = rclpy.create_node('hub')
    q = _qos()
    pubs = {c: node.create_publisher(DamperMotion, f'/{c}/damper_motion', q) for c in corners}
    state = {'step': 0, 'got': set(), 't_first': None, 't_last': None}
    finished = Future()
    msg = DamperMotion()

    def send(k: int) -> None:
        msg.step = k
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(k * 1_000_000, 1_000_000_000)
        msg.x_dot = 0.1
        for c in corners:
            pubs[c].publish(msg)

    def on_force(c: str, m) -> None:
        if m.step != state['step']:
            return
        state['got'].add(c)
        if len(state['got']) == len(corners):
            state['got'] = set()
            now = time.monotonic()
            if state['step'] == 100:          # warm-up excluded
                state['t_first'] = now
            state['t_last'] = now
            state['step'] += 1
            if state['step'] <= steps + 100:
                send(state['step'])
            else:
                finished.set_result(True)
    for c in corners:
        node.create_subscription(FrictionForce, f'/{c}/friction_force',
                                 lambda m, c=c: on_force(c, m), q)
    ex = make_executor('events')
    ex.add_node(node)
    # wait until every echo is matched both ways
    t_end = time.monotonic() + 60
    while time.monotonic() < t_end and not all(
            p.get_subscription_count() >= 1 for p in pubs.values()):
        ex.spin_once(timeout_sec=0.05)
    time.sleep(0.5)
    ex.spin_once(timeout_sec=0.05)
    c0 = time.process_time()
    k0 = sum(cpu_seconds(p) for p in kids)
    send(0)
    t_end = time.monotonic() + 120
    while not finished.done() and time.monotonic() < t_end:   # served as the graph's nodes
        ex.spin_until_future_complete(finished, timeout_sec=0.5)
    cpu = time.process_time() - c0
    kcpu = sum(cpu_seconds(p) for p in kids) - k0
    node.destroy_node()
    rclpy.try_shutdown()
    done = state['step'] - 101
    wall = (state['t_last'] - state['t_first']) if state['t_first'] else float('nan')
    return {'corners': len(corners), 'steps': done, 'steps_per_s': done / wall if wall else 0.0,
            'step_ms': 1e3 * wall / done if done else float('nan'),
            'hub_cpu_ms_per_step': 1e3 * cpu / (done + 101),
            'echo_cpu_ms_per_step': 1e3 * kcpu / (done + 101)}


# -- the graph's whole exchange -------------------------------------------------------------
#
# What the per-node lockstep graph sends per exchange step, between processes that do nothing
# else: the road profile (published ahead of the clock), four damper motions and four friction
# forces; at the controller's samples the working spaces (to the controller and the master),
# four valve currents and the /clock tick (to every node's ROS clock: use_sim_time). Eight
# processes in the graph's places, the graph's types, QoS, executor and start rule.

GRAPH_ROLES = ('road', 'plant', *[f'drive:{c}' for c in CORNERS], 'controller')


def _graph_config() -> tuple[float, int, int]:
    """(exchange rate [Hz], steps per controller sample, road lookahead [steps]) from the
    environment the parent sets."""
    rate = float(os.environ.get('FD_FLOOR_RATE', '1000'))
    return rate, int(os.environ.get('FD_FLOOR_DECIM', '10')), \
        int(os.environ.get('FD_FLOOR_LOOKAHEAD', '20'))


def _stamp(msg, k: int, dt_ns: int) -> None:
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(k * dt_ns, 1_000_000_000)
    msg.step = k


def _clock_step(msg, dt_ns: int) -> int:
    return int(round((msg.clock.sec * 1_000_000_000 + msg.clock.nanosec) / dt_ns))


def _graph_role(role: str) -> None:
    """One process of the graph-exchange floor (see :func:`graph_floor`)."""
    from fd_common.qos import QOS_CLOCK  # noqa: PLC0415
    from rclpy.parameter import Parameter  # noqa: PLC0415 (only the floor's kids)

    rclpy.init()
    name, _, corner = role.partition(':')
    node = rclpy.create_node(f'floor_{name}_{corner}' if corner else f'floor_{name}',
                             parameter_overrides=[Parameter('use_sim_time', value=True)])
    rate, decim, lookahead = _graph_config()
    dt_ns = step_ns(rate)
    q = _qos()
    expect: list[tuple[Any, int]] = []      # (publisher, subscribers it must match)
    sent = [0]                              # messages published (reported at exit)

    def count(pub):
        plain = pub.publish

        def publish(msg) -> None:
            sent[0] += 1
            plain(msg)
        pub.publish = publish
        return pub

    if name == 'road':
        pub = count(node.create_publisher(RoadProfile, 'road/profile', q))
        expect.append((pub, 1))
        done = [-1]

        def on_clock(m) -> None:
            last = _clock_step(m, dt_ns) + lookahead
            for k in range(done[0] + 1, last + 1):
                r = RoadProfile()
                _stamp(r, k, dt_ns)
                r.header.frame_id = 'road'
                pub.publish(r)
            done[0] = max(done[0], last)
        node.create_subscription(Clock, '/clock', on_clock, QOS_CLOCK)

    elif name == 'plant':
        motion = [count(node.create_publisher(DamperMotion, f'/{c}/damper_motion', q))
                  for c in CORNERS]
        ws_pub = count(node.create_publisher(WorkingSpace, 'plant/working_space', q))
        expect += [(m, 1) for m in motion] + [(ws_pub, 2)]
        st = {'k': 0, 'started': False}
        inbox = StepInbox(('road', *CORNERS))     # the plant's own barrier

        def publish(k: int) -> None:
            for i, pub in enumerate(motion):
                m = DamperMotion()
                _stamp(m, k, dt_ns)
                m.header.frame_id = CORNERS[i]
                pub.publish(m)
            if k % decim == 0:
                w = WorkingSpace()
                _stamp(w, k, dt_ns)
                w.header.frame_id = 'base_link'
                ws_pub.publish(w)

        def try_step() -> None:
            if st['started'] and inbox.take(st['k']) is not None:
                st['k'] += 1
                publish(st['k'])

        def put(key: str, m) -> None:
            inbox.put(key, int(m.step), None)
            try_step()
        clock_sub = []

        def on_clock(m) -> None:
            if not st['started']:
                st['started'] = True
                publish(0)
                try_step()
            if clock_sub:                 # as the plant: only the first tick matters
                node.destroy_subscription(clock_sub.pop())
        clock_sub.append(node.create_subscription(Clock, '/clock', on_clock, QOS_CLOCK))
        node.create_subscription(RoadProfile, 'road/profile', lambda m: put('road', m), q)
        for c in CORNERS:
            node.create_subscription(FrictionForce, f'/{c}/friction_force',
                                     lambda m, c=c: put(c, m), q)

    elif name == 'drive':
        pub = count(node.create_publisher(FrictionForce, f'/{corner}/friction_force', q))
        expect.append((pub, 1))
        st = {'k': 0}
        inbox = StepInbox(('motion', 'current'))   # the drive's own barrier

        def try_step() -> None:
            k = st['k']
            if inbox.take(k, None if k % decim == 0 else ('motion',)) is None:
                return
            f = FrictionForce()
            _stamp(f, k, dt_ns)
            f.header.frame_id = corner
            pub.publish(f)
            st['k'] = k + 1

        def on_motion(m) -> None:
            inbox.put('motion', int(m.step), m.x_dot)
            try_step()

        def on_current(m) -> None:
            inbox.put('current', int(m.step), m.current)
            try_step()
        node.create_subscription(DamperMotion, f'/{corner}/damper_motion', on_motion, q)
        node.create_subscription(ValveCommand, f'/{corner}/valve_current', on_current, q)

    elif name == 'controller':
        cmd = [count(node.create_publisher(ValveCommand, f'/{c}/valve_current', q))
               for c in CORNERS]
        expect += [(c, 1) for c in cmd]

        def on_ws(m) -> None:
            for i, pub in enumerate(cmd):
                v = ValveCommand()
                _stamp(v, int(m.step), dt_ns)
                v.header.frame_id = CORNERS[i]
                pub.publish(v)
        node.create_subscription(WorkingSpace, 'plant/working_space', on_ws, q)
    else:
        raise SystemExit(f'unknown role {role!r}')

    ex = make_executor('events')
    ex.add_node(node)
    t_end = time.monotonic() + 120
    while time.monotonic() < t_end and not all(p.get_subscription_count() >= n
                                                  for p, n in expect):
        ex.spin_once(timeout_sec=0.05)
    ex.remove_node(node)
    mark_ready(role)
    _serve(node, on_exit=lambda: print(json.dumps({'role': role, 'sent': sent[0]}),
                                       flush=True))


def graph_floor(steps: int = 3000, rate: float = 1000.0, controller_rate: float = 100.0,
                lookahead: int = 20) -> dict[str, Any]:
    """The graph-exchange floor: this process is the lockstep master (``/clock`` at the
    controller rate, each tick once the plant's working space of that step is in), seven
    children are road, plant, four drives and controller (:func:`_graph_role`). Returns the
    exchange steps per second after a 100-step warm-up and the CPU of all eight per step."""
    from fd_common.qos import QOS_CLOCK  # noqa: PLC0415

    decim = decimation(rate, controller_rate, 'controller_rate')
    ready = Path(tempfile.mkdtemp(prefix='fd_floor_ready_'))
    env = {**os.environ, READY_DIR_ENV: str(ready), 'FD_FLOOR_RATE': repr(rate),
           'FD_FLOOR_DECIM': str(decim), 'FD_FLOOR_LOOKAHEAD': str(lookahead)}
    kids = {r: subprocess.Popen([sys.executable, '-m', 'fd_bringup.perf.ipc_floor',
                                 '--graph-role', r], env=env, stdout=subprocess.PIPE,
                                text=True, start_new_session=True)   # as the bring-up does
            for r in GRAPH_ROLES}
    rclpy.init()
    node = rclpy.create_node('floor_master')
    try:
        dt_ns = step_ns(rate)
        clock = node.create_publisher(Clock, '/clock', QOS_CLOCK)
        n_steps = steps + 100
        st = {'tick': -1, 'plant': -1, 't_first': None, 't_last': None}
        finished = Future()

        def tick(k: int) -> None:
            st['tick'] = k
            st['ticks'] = st.get('ticks', 0) + 1
            m = Clock()
            m.clock.sec, m.clock.nanosec = divmod(k * dt_ns, 1_000_000_000)
            clock.publish(m)

        def on_ws(m) -> None:
            k = int(m.step)
            st['plant'] = max(st['plant'], k)
            now = time.monotonic()
            if k >= 100 and st['t_first'] is None:      # warm-up excluded
                st['t_first'], st['k_first'] = now, k
            st['t_last'], st['k_last'] = now, k
            nxt = min(st['tick'] + decim, n_steps)
            if st['plant'] >= nxt > st['tick']:
                tick(nxt)
            if k >= n_steps and not finished.done():
                finished.set_result(True)
        node.create_subscription(WorkingSpace, 'plant/working_space', on_ws, _qos())
        ex = make_executor('events')
        ex.add_node(node)
        watch = StartupWatch(kids, ready, 60.0)
        while not watch.up(time.monotonic()):
            ex.spin_once(timeout_sec=0.05)
        t_end = time.monotonic() + 60       # the road, the plant and every drive's clock
        while time.monotonic() < t_end and clock.get_subscription_count() < 8:
            ex.spin_once(timeout_sec=0.05)
        time.sleep(0.5)
        ex.spin_once(timeout_sec=0.05)
        c0 = time.process_time()
        k0 = {r: cpu_seconds(k.pid) for r, k in kids.items()}
        tick(0)
        t_end = time.monotonic() + 300
        while not finished.done() and time.monotonic() < t_end:
            ex.spin_until_future_complete(finished, timeout_sec=0.5)
        cpu = {'master': time.process_time() - c0}
        cpu.update({r: cpu_seconds(k.pid) - k0[r] for r, k in kids.items()})
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        for k in kids.values():
            k.terminate()
        sent = {'master': st.get('ticks', 0)}
        for r, k in kids.items():
            try:
                out, _ = k.communicate(timeout=15)
                sent[r] = json.loads(out.strip().splitlines()[-1])['sent']
            except (subprocess.TimeoutExpired, ValueError, IndexError, KeyError):
                k.kill()
        shutil.rmtree(ready, ignore_errors=True)
    if st['t_first'] is None or st['t_last'] <= st['t_first']:
        raise RuntimeError('the graph-exchange floor made no progress')
    done = st['k_last'] - st['k_first']
    wall = st['t_last'] - st['t_first']
    ran = st['plant'] + 1
    return {'processes': 1 + len(kids), 'steps': done, 'steps_per_s': done / wall,
            'step_ms': 1e3 * wall / done,
            'cpu_ms_per_step': 1e3 * sum(cpu.values()) / ran,
            'cpu_ms_per_step_per_role': {r: 1e3 * c / ran for r, c in cpu.items()},
            # what each place published per exchange step (the graph's pattern)
            'sent_per_step': {r: n / ran for r, n in sent.items()}}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--corners', type=int, default=4, choices=range(1, 5))
    ap.add_argument('--steps', type=int, default=3000)
    ap.add_argument('--json', action='store_true')
    ap.add_argument('--best-effort', action='store_true', help='BEST_EFFORT instead of RELIABLE')
    ap.add_argument('--volatile', action='store_true', help='VOLATILE instead of TRANSIENT_LOCAL')
    ap.add_argument('--realtime', action='store_true',
                    help='the realtime skeleton: CPU of seven timer-driven processes')
    ap.add_argument('--window', type=float, default=8.0, help='realtime: CPU window [s]')
    ap.add_argument('--no-qos-watchdog', action='store_true',
                    help='realtime: the watched streams without QoS deadline and liveliness '
                         '(the graph with qos_watchdog:=false)')
    ap.add_argument('--graph', action='store_true',
                    help="the graph's whole exchange (road, plant, four drives, controller, "
                         'master) instead of the motion/force hops alone')
    ap.add_argument('--echo', help=argparse.SUPPRESS)
    ap.add_argument('--role', help=argparse.SUPPRESS)
    ap.add_argument('--graph-role', help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    if a.echo:
        _echo(a.echo)
        return 0
    if a.graph_role:
        _graph_role(a.graph_role)
        return 0
    if a.graph:
        res = graph_floor(a.steps)
        if a.json:
            print(json.dumps(res))
        else:
            per = ', '.join(f'{r} {v:.3f}' for r, v in res['cpu_ms_per_step_per_role'].items())
            print(f'graph exchange, {res["processes"]} processes: {res["steps_per_s"]:.0f} '
                  f'exchange steps/s ({res["step_ms"]:.3f} ms per step, {res["steps"]} steps;'
                  f' CPU {res["cpu_ms_per_step"]:.3f} ms per step: {per}); a per-node '
                  f'lockstep graph at 1 kHz can reach at most {res["steps_per_s"] / 1000:.2f}x'
                  ' real time here')
        return 0
    if a.role:
        _rt_role(a.role)
        return 0
    if a.realtime:
        if a.no_qos_watchdog:
            os.environ['FD_FLOOR_NO_QOS_WATCHDOG'] = '1'
        res = realtime_floor(a.window)
        res['qos_watchdog'] = not a.no_qos_watchdog
        if a.json:
            print(json.dumps(res))
        else:
            per = ', '.join(f'{r} {v:.2f}' for r, v in res['realtime_floor_cpu_per_role'].items())
            print(f'realtime skeleton, seven processes: {res["realtime_floor_cpu_cores"]:.2f} '
                  f'cores ({per}); lowest rate {res["realtime_floor_min_rate_ratio"]:.4f} of '
                  'the set rate')
        return 0
    variant = [n for n, on in (('best_effort', a.best_effort), ('volatile', a.volatile)) if on]
    os.environ['FD_FLOOR_QOS'] = ','.join(variant)
    corners = CORNERS[:a.corners]
    kids = [subprocess.Popen([sys.executable, '-m', 'fd_bringup.perf.ipc_floor', '--echo', c],
                             env=os.environ) for c in corners]
    try:
        res = _hub(corners, a.steps, [k.pid for k in kids])
    finally:
        for k in kids:
            k.terminate()
        for k in kids:
            try:
                k.wait(10)
            except subprocess.TimeoutExpired:
                k.kill()
    res['qos'] = ','.join(variant) or 'lockstep streams (RELIABLE, TRANSIENT_LOCAL)'
    if a.json:
        print(json.dumps(res))
    else:
        print(f'{res["corners"]} echo process(es): {res["steps_per_s"]:.0f} exchange steps/s '
              f'({res["step_ms"]:.3f} ms per step, {res["steps"]} steps; CPU per step: hub '
              f'{res["hub_cpu_ms_per_step"]:.3f} ms, echoes {res["echo_cpu_ms_per_step"]:.3f} '
              f'ms); a per-node lockstep graph at 1 kHz can reach at most '
              f'{res["steps_per_s"] / 1000:.2f}x real time here')
    return 0


if __name__ == '__main__':
    sys.exit(main())
