"""Fault injection for a running graph: the injector, the processes it kills and restarts,
and a run with faults (``ros2_ws/fdsim faults``: :mod:`fd_bringup.commands.faults`).

The schedule comes from :mod:`fd_bringup.faults.schedule`; the monitor
(:mod:`fd_bringup.faults.monitor`) decides from each fault's expectations
(:mod:`fd_bringup.faults.expectations`) when it was detected and made safe; the report and its
table are :mod:`fd_bringup.faults.report`; topic faults go through the relay node
(:mod:`fd_bringup.faults.relay`).

Timing
------
Realtime: ``at`` is wall time in seconds after the graph is up (every watchdog of the
plant, controller and drives reports fresh inputs on /diagnostics); the run's ``duration``
counts from the same moment. Lockstep: ``at`` is sim time; the injector watches ``/clock``
and sets the parameters when it has passed ``at``, so the injection lands a few exchange
steps late (the report gives the sim time seen just before and after the parameter call).
Step-exact injection would need the master to hold the clock; it is not implemented.
"""

from __future__ import annotations

import copy
import json
import signal
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from fd_common.corners import CORNERS

from fd_bringup import procs
from fd_bringup.faults.expectations import expectation
from fd_bringup.faults.monitor import Monitor
from fd_bringup.faults.report import FaultRecord, fault_report, report_table
from fd_bringup.faults.schedule import Fault, FaultError, parse_faults, topic_table
from fd_bringup.graph import run_graph
from fd_bringup.probe import Probe, set_parameters
from fd_bringup.scenario import Scenario

RELAY_PREFIX = '/fault'


# --------------------------------------------------------------------------------------------
# Processes the injector kills and restarts
# --------------------------------------------------------------------------------------------

class ManagedProcess:
    """Stands in for a :class:`~fd_bringup.procs.NodeProcess` in ``run_graph``'s table: a
    planned kill is not a failure of the run, and a restart swaps in a new process."""

    def __init__(self, proc: procs.NodeProcess) -> None:
        self.current = proc
        self.name = proc.name
        self.down = False
        self.restarts = 0
        self._old: list[procs.NodeProcess] = []

    def poll(self) -> int | None:
        return None if self.down else self.current.poll()

    def alive(self) -> bool:
        return not self.down and self.current.alive()

    @property
    def pid(self) -> int | None:
        return self.current.pid

    def signal(self, sig: int) -> None:
        self.current.signal(sig)

    def kill(self) -> None:
        self.down = True
        self.current.signal(signal.SIGKILL)
        self.current.stop(timeout=2.0)
        self._old.append(self.current)

    def restart(self) -> None:
        """Start the node again. It joins over UDP alone (``procs.DDS_PROFILE_UDP``): the
        running participants still hold the killed one's shared-memory port, whose number the
        new process would reuse, and Fast DDS 2.14 can go on writing to that stale port."""
        new = copy.copy(self.current)
        self.restarts += 1
        new.name = f'{self.name}#restart{self.restarts}'
        new.proc = None
        new._log = None
        new.env = dict(self.current.env,
                       FASTRTPS_DEFAULT_PROFILES_FILE=str(procs.DDS_PROFILE_UDP),
                       FASTDDS_DEFAULT_PROFILES_FILE=str(procs.DDS_PROFILE_UDP))
        self.current = new.start(boost=True)   # into a busy graph: see NodeProcess.start
        self.down = False

    def stop(self, timeout: float = 10.0) -> int | None:
        if self.down:
            return None
        return self.current.stop(timeout)

    def log_text(self) -> str:
        return ''.join(p.log_text() for p in self._old + [self.current])

    def last_error(self) -> str:
        return self.current.last_error()


# --------------------------------------------------------------------------------------------
# Injector
# --------------------------------------------------------------------------------------------

class FaultInjector:
    """Applies a fault schedule to a graph started by :func:`fd_bringup.graph.run_graph`.

    ``extra_ros_args()`` gives the remaps for the relays; ``on_started`` (the run_graph hook)
    starts the relays, waits until the graph is up, and starts the schedule; ``report()``
    after the run.
    """

    READY_LIMIT_FACTOR = 10.0
    STUCK_FACTOR = 2.0

    def __init__(self, scn: Scenario, faults: list[Fault], *, mode: str, domain: int,
                 out_dir: Path, log: Callable[[str], None] = print,
                 ready_timeout: float = 60.0) -> None:
        self.scn = scn
        self.faults = faults
        self.mode = mode
        self.domain = domain
        self.out_dir = Path(out_dir)
        self.log = log
        self.ready_timeout = ready_timeout
        self.records = [FaultRecord(index=f.index, label=f.label, kind=f.kind, target=f.target,
                                    at=f.at) for f in faults]
        self.expects = [expectation(f, scn) for f in faults]
        self.relays: dict[str, str] = {}   # topic -> relay node fqn
        for f in faults:
            if f.kind == 'topic' and f.target not in self.relays:
                self.relays[f.target] = '/fault_relay' + f.target.replace('/', '_')
        self.monitor: Monitor | None = None
        self.svc = None
        self._thread: threading.Thread | None = None
        self._stop = threading.Event()
        self.errors: list[str] = []
        self.t_ready: float | None = None

    # graph hooks ------------------------------------------------------------------------
    def extra_ros_args(self) -> dict[str, list[str]]:
        out: dict[str, list[str]] = {}
        table = topic_table()
        for topic in self.relays:
            sub = table[topic][1]
            out.setdefault(sub, []).extend(['-r', f'{topic}:={RELAY_PREFIX}{topic}'])
        return out

    def on_started(self, running: dict[str, Any]) -> None:
        table = topic_table()
        env = procs.ros_env(self.domain)
        for topic, fqn in self.relays.items():
            msg_type, sub = table[topic]
            st = self.scn.nodes[sub]['stale_timeout']
            name = fqn.strip('/')
            p = procs.NodeProcess(fqn, 'fd_bringup', 'fault_relay', [
                '-r', f'__node:={name}', '-p', f'time_mode:={self.mode}',
                '-p', f'input:={topic}', '-p', f'output:={RELAY_PREFIX}{topic}',
                '-p', f'msg_type:={msg_type}', '-p', f'stale_timeout:={st}',
                '-p', f'seed:={self.scn.seed}'], env=env, log_dir=self.out_dir / 'logs')
            running[fqn] = p.start()
        for f in self.faults:
            if f.kind == 'kill' and not isinstance(running.get(f.target), ManagedProcess):
                if f.target not in running:
                    raise FaultError(f'kill {f.target}: no such process in this run')
                running[f.target] = ManagedProcess(running[f.target])
        topics: set[str] = set()
        for e in self.expects:
            topics.update(e.topics)
        self.monitor = Monitor(self.domain, self.mode == 'lockstep', topics)
        self.svc = Probe(self.domain, name='fd_fault_injector')
        self._wait_ready(running)
        self._thread = threading.Thread(target=self._schedule, args=(running,), daemon=True,
                                        name='fd-fault-schedule')
        self._thread.start()

    def _wait_ready(self, running: dict[str, Any]) -> None:
        """Waits for the graph to carry traffic, bounded by progress: it gives up when the
        processes have used no CPU for ``ready_timeout`` seconds (a hung start-up), and in any
        case after ``READY_LIMIT_FACTOR * ready_timeout`` (nodes that run but never publish),
        so a loaded machine's slow start-up cannot eat the window. A graph that came partly
        up and then stopped advancing (no stream turned fresh for ``STUCK_FACTOR *
        ready_timeout`` while others are) is reported at once with the streams that never
        came: an incomplete match is named, not waited out."""
        mon = self.monitor
        assert mon is not None
        names = [f'/plant: {c}_friction' for c in CORNERS] + ['/controller: working_space'] + \
            [f'/{c}/drive: command' for c in CORNERS]
        t0 = since = grown = time.monotonic()
        cpu_seen = -1.0
        seen: set[str] = set()
        while True:
            for n, p in running.items():
                if p.poll() is not None:
                    raise FaultError(f'node {n} died before the faults started: '
                                     f'{p.last_error()}')
            if self.mode == 'lockstep':
                if mon.sim > 0.0:
                    break
            elif all(mon.level(n) == 0 for n in names):
                break
            now = time.monotonic()
            fresh = {n for n in names if mon.level(n) == 0}
            if not fresh <= seen:
                seen |= fresh
                grown = now
            if seen and self.mode != 'lockstep' and \
                    now - grown > self.STUCK_FACTOR * self.ready_timeout:
                missing = [n for n in names if n not in fresh]
                raise FaultError(
                    f'graph partly up: {", ".join(missing)} never fresh in '
                    f'{now - grown:.0f} s while {len(seen)} other stream(s) were (a '
                    f'publisher and subscriber that never matched, or a node that never '
                    f'publishes)')
            cpu = sum(c for c in (procs.cpu_seconds(p.pid) for p in running.values()
                                  if getattr(p, 'pid', None) is not None) if c == c)
            if cpu > cpu_seen + 0.02:
                cpu_seen, since = cpu, now
            stalled = now - since > self.ready_timeout
            if stalled or now - t0 > self.READY_LIMIT_FACTOR * self.ready_timeout:
                missing = [n for n in names if mon.level(n) != 0]
                why = (f'no progress (no CPU used) for {self.ready_timeout:g} s' if stalled
                       else f'not up after {self.READY_LIMIT_FACTOR * self.ready_timeout:g} s')
                raise FaultError(f'graph {why} (not fresh: '
                                 f'{", ".join(missing) or "/clock"})')
            time.sleep(0.02)
        mon.t0 = time.monotonic()
        self.t_ready = mon.t0
        self.log(f'faults: graph up, {len(self.faults)} fault(s) scheduled')

    # schedule ---------------------------------------------------------------------------
    def _clock(self) -> float:
        assert self.monitor is not None
        return self.monitor.now()

    def _wait_until(self, t: float) -> bool:
        while not self._stop.is_set():
            if self._clock() >= t:
                return True
            time.sleep(0.002 if self.mode == 'lockstep' else 0.005)
        return False

    def _schedule(self, running: dict[str, Any]) -> None:
        events: list[tuple[float, int, str]] = []
        for k, f in enumerate(self.faults):
            events.append((f.at, k, 'inject'))
            if f.duration is not None and f.kind in ('set', 'topic'):
                events.append((f.at + f.duration, k, 'clear'))
            if f.kind == 'kill' and f.restart_after is not None:
                events.append((f.at + f.restart_after, k, 'restart'))
        events.sort()
        for t, k, what in events:
            if not self._wait_until(t):
                return
            try:
                self._do(k, what, running)
            except Exception as e:  # report, never kill the run
                msg = f'fault {k} ({self.faults[k].label}) {what}: {e}'.splitlines()[0]
                self.errors.append(msg)
                self.records[k].notes = (self.records[k].notes + ' ' + msg).strip()
                self.log('faults: ' + msg)
        # stay alive until the run ends: a restarted node gets SIGTERM when the thread that
        # started it exits (PR_SET_PDEATHSIG follows the parent thread, see procs)
        self._stop.wait()

    def _set(self, fqn: str, values: dict[str, Any]) -> tuple[bool, str]:
        plain = {k: list(v) if isinstance(v, tuple) else v for k, v in values.items()}
        res = set_parameters(self.svc, fqn, plain, atomic=True)
        ok = all(r.successful for r in res)
        return ok, '; '.join(r.reason for r in res if r.reason)

    def _do(self, k: int, what: str, running: dict[str, Any]) -> None:
        f, rec, exp = self.faults[k], self.records[k], self.expects[k]
        mon = self.monitor
        assert mon is not None
        if what == 'inject':
            t_call, sim0 = mon.now(), mon.sim
            if f.kind == 'set':
                mon.arm(rec, exp)
                rec.injected = t_call
                ok, reason = self._set(f.target, f.values)
                rec.result = 'applied' if ok else f'refused: {reason}'
            elif f.kind == 'topic':
                mon.arm(rec, exp)
                rec.injected = t_call
                ok, reason = self._set(self.relays[f.target],
                                       {'drop_rate': f.drop_rate, 'latency': f.latency})
                rec.result = 'applied' if ok else f'refused: {reason}'
            else:
                mon.arm(rec, exp)
                rec.injected = t_call
                running[f.target].kill()
                rec.result = 'killed (SIGKILL)'
            rec.apply_s = mon.now() - t_call
            if self.mode == 'lockstep':
                rec.injected_sim = (sim0, mon.sim)
            if exp.note:
                rec.notes = exp.note
            self.log(f'faults: t={rec.injected:.3f} s {rec.label}: {rec.result}')
        elif what == 'clear':
            if f.kind == 'set':
                base = self.scn.nodes[f.target]
                self._set(f.target, {n: base[n] for n in f.values})
            else:
                self._set(self.relays[f.target], {'drop_rate': 0.0, 'latency': 0.0})
            rec.cleared = mon.now()
            self.log(f'faults: t={rec.cleared:.3f} s cleared {rec.label}')
        elif what == 'restart':
            mon.arm_rejoin(rec, exp)
            rec.restarted = mon.now()
            running[f.target].restart()
            self.log(f'faults: t={rec.restarted:.3f} s restarted {f.target}')

    # end --------------------------------------------------------------------------------
    def close(self) -> None:
        self._stop.set()
        busy = False
        if self._thread is not None:
            # the schedule thread spins ``svc`` for its parameter calls: never destroy it
            # under that thread (see BackgroundProbe.close); it ends at its next check
            self._thread.join(60.0)
            busy = self._thread.is_alive()
        if self.monitor is not None:
            self.monitor.close()
        if self.svc is not None and not busy:
            self.svc.close()
            self.svc = None

    def report(self) -> dict[str, Any]:
        mon = self.monitor
        return fault_report(self.scn.name, self.mode, self.records, self.errors,
                            mon.diag_log if mon is not None else [],
                            mon.t0 if mon is not None else None)


def run_with_faults(scn: Scenario, faults: list[Fault] | Any = None, *, mode: str = 'realtime',
                    process_model: str = 'per-node', out_dir: Path,
                    record: dict[str, Any] | None = None, domain: int | None = None,
                    log: Callable[[str], None] = print, print_table: bool = True,
                    ready_extra: str = '') -> tuple[Any, dict[str, Any]]:
    """Run ``scn`` with its fault schedule (``faults`` or ``scn.meta['faults']``); returns
    (RunResult, report) and writes ``faults.json`` into ``out_dir``. ``ready_extra``: as
    :func:`fd_bringup.graph.run_graph` (observers that must see the run from t_0)."""
    if faults is None:
        faults = scn.meta.get('faults')
    if not (isinstance(faults, list) and all(isinstance(f, Fault) for f in faults)):
        faults = parse_faults(faults, scn, mode=mode, process_model=process_model,
                              where=f'{scn.name}: fdsim.faults')
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    if record is not None and record.get('capture', 'auto') == 'auto':
        # recorded through subscriptions: a killed node's capture would lose its last second
        record = {**record, 'capture': 'subscribe'}
    own = domain is None
    if own:
        domain = procs.allocate_domain()
    inj = FaultInjector(scn, faults, mode=mode, domain=domain, out_dir=out_dir, log=log)
    try:
        res = run_graph(scn, mode=mode, process_model=process_model, out_dir=out_dir,
                        record=record, domain=domain, log=log, on_started=inj.on_started,
                        extra_ros_args=inj.extra_ros_args(), ready_extra=ready_extra)
    finally:
        inj.close()
        if own:
            procs.release_domain(domain)
    rep = inj.report()
    (out_dir / 'faults.json').write_text(json.dumps(rep, indent=1, default=list))
    if print_table:
        log(report_table(rep))
    return res, rep
