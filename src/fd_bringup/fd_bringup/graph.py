"""Bring-up of the whole graph (there is no ``ros2 launch`` in the wheels environment).

``run_graph`` starts road, plant, four namespaced drives, controller, the recorder and (in
lockstep) the master from one resolved :class:`~fd_bringup.scenario.Scenario`, either

* ``per-node``: each node its own process, exactly as ``ros2 run`` would start it
  (``<install>/lib/<pkg>/<exe> --ros-args --params-file F -r __ns:=/fl``), or
* ``composed``: all nodes in one process and one executor (``fd_bringup.composed``),

waits for the run to end, stops every node cleanly, and raises :class:`GraphError` naming the
node if any node fails.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml
from fd_common.corners import CORNERS
from fd_common.lockstep import decimation
from fd_common.schema import FdError
from fd_common.security import ensure_security_capable
from fd_common.startup import READY_DIR_ENV, read_progress, read_result, ready_file

from fd_bringup import procs
from fd_bringup.registry import MASTER_FQN, MODEL_NODES, RECORDER_FQN, entry
from fd_bringup.scenario import Scenario, nest


class GraphError(FdError):
    """A node of the graph failed; the message names it and says why."""


@dataclass
class RunResult:
    out_dir: Path
    bag: Path | None
    wall_time: float
    sim_time: float
    mode: str
    process_model: str
    logs: dict[str, str] = field(default_factory=dict)
    lockstep_wall: float | None = None   # master's wall time from t_0 to the last step
    #: nodes that did not stop cleanly (each with its exit code and last error line)
    failures: list[str] = field(default_factory=list)
    #: wall time from the end of the run to the last process gone (the nodes stopping, the
    #: recorder writing and closing the bag)
    stop_wall: float | None = None

    @property
    def rtf(self) -> float:
        """Sim time over wall time (lockstep: from t_0 to the last step, start-up excluded)."""
        wall = self.lockstep_wall if self.lockstep_wall else self.wall_time
        return self.sim_time / wall if wall > 0 else float('inf')


def ready_topics(record: bool, law: str = '', signal_chain: str = 'project',
                 velocity_source: str = 'auto') -> str:
    """Readiness conditions of a lockstep graph (``law``: the controller's, whose extra
    inputs must be matched before t_0: their publishers skip messages nobody subscribes)."""
    from fd_controller.params import needs_plant_state, needs_pressure  # noqa: PLC0415 (model package: numba+scipy, +1 s on fdsim run --help)
    extra = 1 if record else 0
    items = [('road/profile', 1, 1 + extra), ('/clock', 1, 2),
             ('plant/working_space', 1, 2 + extra)]
    for c in CORNERS:
        items += [(f'/{c}/damper_motion', 1, 1 + extra), (f'/{c}/valve_current', 1, 1 + extra),
                  (f'/{c}/friction_force', 1, 1 + extra)]
    n_state = extra + (1 if law and needs_plant_state(law, signal_chain, velocity_source)
                       else 0)
    n_press = extra + (1 if law and needs_pressure(law) else 0)
    if record:
        items += [('controller/status', 1, 1)]
    if n_state:
        items += [('plant/state', 1, n_state)]
    if n_press:
        items += [(f'/{c}/drive_state', 1, n_press) for c in CORNERS]
    return ','.join(f'{t}:{p}:{s}' for t, p, s in items)


def merge_ready(base: str, extra: str) -> str:
    """``base`` readiness conditions plus ``extra`` observers: an extra ``topic:p:s`` on a
    topic of ``base`` adds ``s`` subscribers to the graph's own (publishers: the larger)."""
    out: dict[str, list[int]] = {}
    for text, add in ((base, False), (extra, True)):
        for item in [t.strip() for t in text.split(',') if t.strip()]:
            parts = item.split(':')
            if len(parts) != 3:
                raise GraphError(f'ready condition {item!r} is not topic:publishers:subscribers')
            try:
                p, s = int(parts[1]), int(parts[2])
            except ValueError:
                raise GraphError(f'ready condition {item!r} has non-integer counts') from None
            name = '/' + parts[0].lstrip('/')     # the master lives in the root namespace
            cur = out.get(name)
            if cur is None:
                out[name] = [p, s]
            else:
                cur[0] = max(cur[0], p)
                cur[1] = cur[1] + s if add else max(cur[1], s)
    return ','.join(f'{t}:{p}:{s}' for t, (p, s) in out.items())


def describe(scn: Scenario, *, mode: str, record: dict[str, Any] | None,
             ready_timeout: float = 60.0, ready_extra: str = '') -> dict[str, Any]:
    """Graph description: node fqn -> kind, package, executable, parameters."""
    nodes: dict[str, Any] = {}
    for fqn, kind in MODEL_NODES.items():
        params = dict(scn.nodes[fqn])
        params['time_mode'] = mode
        if mode == 'lockstep':
            params['use_sim_time'] = True
        nodes[fqn] = entry(kind, params)
    capture = None
    if record is not None:
        rp = dict(record)
        capture = capture_folder(rp, mode)
        rp.setdefault('time_mode', mode)
        nodes[RECORDER_FQN] = entry('recorder', rp)
    if mode == 'lockstep':
        clock_rate = float(scn.controller_rate)
        road = scn.nodes['/road']
        span = int(road['lookahead']) * decimation(scn.exchange_rate, road['rate'])
        if span < decimation(scn.exchange_rate, clock_rate):
            raise GraphError(f'/road: lookahead {road["lookahead"]} covers {span} exchange '
                             f'steps, less than one /clock tick ({clock_rate:g} Hz, the '
                             'controller rate): the plant would wait for the road')
        nodes[MASTER_FQN] = entry('master', {
            'duration': float(scn.duration), 'exchange_rate': scn.exchange_rate,
            'clock_rate': clock_rate,
            'ready_topics': merge_ready(ready_topics(
                record is not None and capture is None, str(scn.nodes['/controller']['law']),
                str(scn.nodes['/controller'].get('signal_chain', 'project')),
                str(scn.nodes['/controller'].get('velocity_source', 'auto'))),
                ready_extra),
            'ready_nodes': ','.join(nodes),
            'ready_timeout': float(ready_timeout),
            'wait_recorder': record is not None and capture is None,
            'time_mode': 'lockstep'})
    if capture is not None:
        topics = str(record.get('topics', '') if record else '')
        for spec in nodes.values():
            spec['params']['capture_dir'] = capture
            spec['params']['capture_topics'] = topics
        nodes[RECORDER_FQN]['params']['capture_nodes'] = ','.join(
            f for f in nodes if f != RECORDER_FQN)
    return {'scenario': scn.as_dict(), 'mode': mode, 'nodes': nodes}


def capture_folder(record: dict[str, Any], mode: str) -> str | None:
    """Where the nodes of a recorded run keep what they publish (``<bag>.capture``), or None
    when the recorder takes the topics through subscriptions. ``record['capture']`` (taken
    out of ``record``, it is no recorder parameter): ``auto`` (the default) captures a
    lockstep run with a named bag, ``subscribe`` never captures, ``capture`` requires
    it."""
    how = str(record.pop('capture', 'auto'))
    if how not in CAPTURE_CHOICES:
        raise GraphError(f'capture: {how!r} is not one of {", ".join(CAPTURE_CHOICES)}')
    if how == 'subscribe':
        return None
    ok = mode == 'lockstep' and bool(record.get('output'))
    if how == 'capture' and not ok:
        raise GraphError('capture: a captured recording needs lockstep mode and a bag folder '
                         '(realtime bags take receive times through subscriptions)')
    return str(Path(record['output']).expanduser().resolve()) + '.capture' if ok else None


#: how a recorded run reaches its bag (``fdsim run --recording``)
CAPTURE_CHOICES = ('auto', 'capture', 'subscribe')


def _plain(v: Any) -> Any:
    return list(v) if isinstance(v, tuple) else v


def _write_params(path: Path, fqn: str, params: dict[str, Any]) -> None:
    path.write_text(yaml.safe_dump({fqn: {'ros__parameters': nest(params)}}))


def run_graph(scn: Scenario, *, mode: str = 'lockstep', process_model: str = 'per-node',
              out_dir: Path, record: dict[str, Any] | None = None, domain: int | None = None,
              wall_timeout: float | None = None, log: Callable[[str], None] | None = None,
              on_started: Callable[[dict[str, procs.NodeProcess]], None] | None = None,
              ready_extra: str = '',
              extra_ros_args: dict[str, list[str]] | None = None,
              startup_timeout: float = 60.0,
              progress: Callable[[float, float, float], None] | None = None) -> RunResult:
    """Run one scenario through the ROS graph; see the module docstring.

    Start-up is waited for as long as it makes progress (:class:`StartupWatch`): every
    node marks itself up (:mod:`fd_common.startup`), and a realtime run's ``duration`` and
    the ``wall_timeout`` count from the moment they all are.

    ``progress(sim_time, duration, wall)`` is called about once a second while the run goes
    (lockstep: the master's simulated time; realtime: the time since every node was up).

    ``ready_extra`` adds ``topic:publishers:subscribers`` conditions to the lockstep start
    (observers in other processes that must see the run from t_0): ``s`` subscribers on top
    of the graph's own on that topic (:func:`merge_ready`). ``extra_ros_args``
    appends ROS arguments to named per-node processes (e.g. the remaps of the fault relays,
    ``fd_bringup.faults.injector``). With ``ROS_SECURITY_ENABLE`` set the run fails closed
    before any node starts when DDS-Security is unavailable
    (``fd_common.security.ensure_security_capable``).
    """
    if log is None:
        def log(text: str) -> None:   # progress goes to stderr: stdout may carry --json
            print(text, file=sys.stderr)
    ensure_security_capable()   # raises SecurityError (one line) instead of running insecure
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    own_domain = domain is None
    if own_domain:
        domain = procs.allocate_domain()
    env = procs.ros_env(domain)
    ready_dir = out_dir / 'ready'
    shutil.rmtree(ready_dir, ignore_errors=True)
    ready_dir.mkdir()
    env[READY_DIR_ENV] = str(ready_dir)
    graph = describe(scn, mode=mode, record=record, ready_extra=ready_extra)
    cap = graph['nodes'].get(RECORDER_FQN, {}).get('params', {}).get('capture_dir')
    if cap:     # a folder left by an earlier run into the same bag path must not be merged
        shutil.rmtree(cap, ignore_errors=True)
    (out_dir / 'graph.json').write_text(json.dumps(graph, indent=1, default=_plain))
    pdir = out_dir / 'params'
    pdir.mkdir(exist_ok=True)
    logdir = out_dir / 'logs'
    running: dict[str, procs.NodeProcess] = {}
    if wall_timeout is None:
        wall_timeout = 120.0 + (scn.duration * (60.0 if mode == 'lockstep' else 1.5))
    t0 = time.monotonic()
    try:
        if process_model == 'composed':
            p = procs.NodeProcess('composed', 'fd_bringup', 'composed', env=env, log_dir=logdir,
                                  extra_args=['--graph-json', str(out_dir / 'graph.json')])
            running['composed'] = p.start()
        else:
            order = [f for f in graph['nodes'] if f != MASTER_FQN]
            if MASTER_FQN in graph['nodes']:
                order.append(MASTER_FQN)
            for fqn in order:
                spec = graph['nodes'][fqn]
                pf = pdir / (fqn.strip('/').replace('/', '_') + '.yaml')
                _write_params(pf, fqn, spec['params'])
                ns, _, name = fqn.rpartition('/')
                ros_args = ['--params-file', str(pf), '-r', f'__node:={name}']
                if ns:
                    ros_args += ['-r', f'__ns:={ns}']
                ros_args += list((extra_ros_args or {}).get(fqn, ()))
                p = procs.NodeProcess(fqn, spec['pkg'], spec['exe'], ros_args, env=env,
                                      log_dir=logdir)
                running[fqn] = p.start()
        # the processes started here mark themselves up (what on_started adds is its own)
        startup = StartupWatch(dict(running), ready_dir, startup_timeout)
        if on_started is not None:
            on_started(running)
        finisher = 'composed' if process_model == 'composed' else MASTER_FQN
        t_start = None      # every node up: a realtime run's duration counts from here
        t_progress = 0.0
        while True:
            time.sleep(0.05)
            for name, p in running.items():
                rc = p.poll()
                if rc is None:
                    continue
                if mode == 'lockstep' and name == finisher and rc == 0:
                    break
                why = p.last_error() or f'exit code {rc}'
                raise GraphError(f'node {name} died (exit code {rc}): {why}')
            else:
                now = time.monotonic()
                if t_start is None:
                    if startup.up(now):
                        t_start = now
                        log(f'graph up after {now - t0:.1f} s')
                    continue
                if mode == 'realtime' and now - t_start >= scn.duration:
                    break
                if progress is not None and now - t_progress >= 1.0:
                    t_progress = now
                    done = (read_progress(ready_dir) or (0.0, scn.duration))[0] \
                        if mode == 'lockstep' else now - t_start
                    progress(done, scn.duration, now - t_start)
                if now - t_start > wall_timeout:
                    raise GraphError(f'run did not finish within {wall_timeout:.0f} s wall '
                                     'time after start-up (a node hung?)')
                continue
            break
        if t_start is None:
            t_start = t0
        wall = time.monotonic() - t_start
    finally:
        t_stopping = time.monotonic()
        # stop the recorder last so it records what the others publish while stopping
        names = [n for n in running if n != RECORDER_FQN] + ([RECORDER_FQN] if RECORDER_FQN in
                                                           running else [])
        failures = []
        # every node at once (SIGINT to all, then wait): a loaded machine takes seconds per
        # node to shut down, and one after the other would add them up; the recorder after
        # them (it merges its segments into one file when it stops: give it time)
        nodes = [n for n in names if n != RECORDER_FQN]
        for n in nodes:
            running[n].signal(signal.SIGINT)
        t_stop = time.monotonic() + 10.0
        while any(running[n].poll() is None for n in nodes) and time.monotonic() < t_stop:
            time.sleep(0.05)
        # what is still running gets the escalation (SIGINT again, SIGTERM, SIGKILL)
        codes = {n: running[n].stop(timeout=5.0) for n in nodes}
        if RECORDER_FQN in running:
            codes[RECORDER_FQN] = running[RECORDER_FQN].stop(timeout=60.0)
        for n, rc in codes.items():
            if rc not in (0, None, -2, -15, 130, 143) and n != finisher_name(process_model):
                failures.append(f'{n} exit code {rc}: {running[n].last_error()}')
        stop_wall = time.monotonic() - t_stopping
        if own_domain:
            procs.release_domain(domain)
        for f in failures:
            log(f'warning: did not stop cleanly: {f}')
    bag = None
    if record is not None and record.get('output'):
        bag = Path(record['output'])
    logs = {n: p.log_text() for n, p in running.items()}
    summary = read_result(ready_dir) if mode == 'lockstep' else None
    lock_wall = float(summary['wall_time']) if summary and 'wall_time' in summary else None
    return RunResult(out_dir=out_dir, bag=bag, wall_time=wall, sim_time=scn.duration,
                     mode=mode, process_model=process_model,
                     logs={n: t[-2000:] for n, t in logs.items()}, lockstep_wall=lock_wall,
                     failures=failures, stop_wall=stop_wall)


class StartupWatch:
    """Waits for every started process to mark itself up, bounded by progress: it fails when
    the processes still starting have used no CPU for ``timeout`` seconds (a hung start-up),
    however long a loaded machine takes to import and build the nodes, and in any case after
    ``STARTUP_LIMIT_FACTOR * timeout`` (a process that runs but never marks itself up)."""

    STARTUP_LIMIT_FACTOR = 10.0

    def __init__(self, running: dict[str, procs.NodeProcess], ready_dir: Path,
                 timeout: float) -> None:
        self.running = running
        self.ready_dir = ready_dir
        self.timeout = timeout
        self._cpu = -1.0
        self._t0 = self._since = time.monotonic()

    def pending(self) -> list[str]:
        return [n for n in self.running
                if not os.path.exists(ready_file(self.ready_dir, n))]

    def up(self, now: float) -> bool:
        pending = self.pending()
        if not pending:
            return True
        cpu = sum(c for c in (procs.cpu_seconds(self.running[n].pid) for n in pending)
                  if c == c)
        if cpu > self._cpu + 0.02:
            self._cpu, self._since = cpu, now
        elif now - self._since > self.timeout:
            raise GraphError(f'start-up made no progress for {self.timeout:g} s (no CPU used): '
                             f'not up: {", ".join(pending)}')
        limit = self.STARTUP_LIMIT_FACTOR * self.timeout
        if now - self._t0 > limit:
            raise GraphError(f'not up after {limit:g} s although running: '
                             f'{", ".join(pending)} (a node that never marks itself up: '
                             'fd_common.startup.mark_ready)')
        return False


def finisher_name(process_model: str) -> str:
    return 'composed' if process_model == 'composed' else MASTER_FQN
