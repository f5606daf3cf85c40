"""Watchdog, fault, fuzz and bad-input trials with counts and outcomes (the command line is
``ros2_ws/fdsim reliability``, :mod:`fd_bringup.commands.reliability`).

Trials (each prints its counts and a PASS/FAIL outcome; ``--json`` prints one object):

``stale``
    one drive process in realtime fed by this process at the command rate; the commands
    stop; the time from the last command sent to the first ``drive_state`` in the safe state
    (its header stamp, same system clock) must be within ``stale_timeout`` (the QoS deadline
    with ``qos_watchdog``) plus one drive period; the drive must leave the safe state after
    ``recover_count`` fresh commands. N trials.
``kill``
    the whole graph in realtime; ``/rr/drive`` is SIGKILLed mid-run and restarted after 1 s
    (:mod:`fd_bringup.faults.injector`): the plant must report the stale corner and apply 0 N there,
    and the restarted drive must rejoin (plant sees fresh friction forces) within 2 s.
``fuzz``
    every parameter of every node (road, plant, four drives, controller, recorder, lockstep
    master in one composed process, the fault relay in its own) through the parameter
    service: out of range, NaN, +-inf, wrong type, NOT_SET, read-only: 100 % must be refused
    with a one-line reason, the values unchanged, the nodes alive; and the same values
    through a parameters YAML (``load_scenario(..., params_file=...)``).
``nan``
    NaN / +-inf in every float field of every input message of plant, drive and controller
    (realtime, in this process): each refused and counted exactly once, the plant state,
    the drive state and the published commands stay finite.

``--quick`` runs few trials of each (about a minute); ``scripts/watchdog_trials.py`` runs
the stale-command trials alone with more options.
"""

from __future__ import annotations

import json
import math
import os
import statistics
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import rclpy
import yaml
from diagnostic_msgs.msg import DiagnosticArray
from fd_common.params import node_schema
from fd_common.qos import QOS_STREAM, watched_qos
from fd_common.schema import ParamSpec
from rcl_interfaces.msg import Parameter as PMsg
from rcl_interfaces.msg import ParameterType, ParameterValue
from rcl_interfaces.srv import DescribeParameters, GetParameters, ListParameters, SetParameters
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter, parameter_value_to_python
from rclpy.serialization import deserialize_message, serialize_message

from fd_bringup import procs
from fd_bringup.faults.injector import run_with_faults
from fd_bringup.faults.relay import RELAY_SPECS
from fd_bringup.graph import describe
from fd_bringup.master import master_specs
from fd_bringup.probe import Probe, seconds
from fd_bringup.registry import MODEL_NODES, node_specs
from fd_bringup.scenario import ScenarioError, load_scenario
from fd_common import sched
from fd_msgs.msg import (
    DamperMotion,
    DriveState,
    FrictionForce,
    RoadProfile,
    ValveCommand,
    VehicleState,
    WorkingSpace,
)

# --------------------------------------------------------------------------------------------
# Stale command -> safe state
# --------------------------------------------------------------------------------------------

def stale_command_trials(n: int, *, domain: int | None = None, log_dir: Path | None = None,
                         stale_timeout: float = 0.05, command_rate: float = 100.0,
                         on_time: float = 0.2, log: Callable[[str], None] = print,
                         qos_watchdog: bool = True, warmup: bool = True) -> dict[str, Any]:
    """``n`` stale-command trials against one realtime drive process (see module doc); with
    ``warmup`` a first trial right after the drive's start-up (its first publications and
    compiled calls) is run and reported apart (``warmup``), not counted; with
    ``qos_watchdog`` (the nodes' default) the drive watches its commands with the QoS
    deadline and liveliness as well as by their age (the commands are always published with
    that QoS: it connects either way)."""
    own = domain is None
    if own:
        domain = procs.allocate_domain()
    log_dir = Path(log_dir or tempfile.mkdtemp(prefix='fd_wd_'))
    rate = 500.0
    recover = 5
    QUIET = 0.3     # [s] the drive's own time in the safe state before a trial starts
    proc = procs.NodeProcess('/wd/drive', 'fd_drive', 'drive', [
        '-p', 'time_mode:=realtime', '-p', f'stale_timeout:={stale_timeout}',
        '-p', f'recover_count:={recover}', '-p', f'command_rate:={command_rate}',
        '-p', f'qos_watchdog:={str(qos_watchdog).lower()}',
        '-r', '__ns:=/wd', '-r', '__node:=drive'], env=procs.ros_env(domain), log_dir=log_dir)
    probe = Probe(domain, name='fd_watchdog_trials')
    trials: list[dict[str, Any]] = []
    # this process is the drive's command source: it runs at the priority of a realtime node
    # for the trials (the drive does too), so that a busy machine delays it no more
    nice_before = os.getpriority(os.PRIO_PROCESS, 0)
    sched.realtime_priority()
    try:
        proc.start()
        pub = probe.node.create_publisher(ValveCommand, '/wd/valve_current',
                                          watched_qos(stale_timeout, stale_timeout))
        states = probe.subscribe(DriveState, '/wd/drive_state', QOS_STREAM)
        diags = probe.subscribe(DiagnosticArray, '/diagnostics')
        if not probe.spin_until(lambda: len(states) > 0 and pub.get_subscription_count() > 0,
                                60.0):
            raise RuntimeError(f'drive did not come up: {proc.last_error()}')
        period = 1.0 / command_rate

        def settle(t_last: float) -> None:
            """Wait until the drive is in the safe state by its own newest report, stamped
            ``QUIET`` s past the timeout of the last command sent (``t_last``): a command a
            loaded machine still had in flight would otherwise end the next trial's stale
            spell before its own commands, or find the drive already fresh. States come
            in order from the drive's one writer, so the newest received is the newest
            sent. Bounded by the drive's progress: it gives up when no state comes for 5 s
            (or after 60 s of states that never settle: the trial then says why)."""
            def quiet() -> bool:
                if not states:
                    return False
                s = states[-1][1]
                return s.safe_state and seconds(s.header.stamp) > t_last + stale_timeout + QUIET
            for _ in range(30):
                if probe.spin_until(quiet, 2.0 + stale_timeout + QUIET):
                    return
                n_before = len(states)
                if not probe.spin_until(lambda n=n_before: len(states) > n, 5.0):
                    return      # the drive stopped reporting: the trial will say so

        step = 0
        k = -1 if warmup else 0
        disturbed = 0
        while k < n:
            # fresh commands until the drive has left the safe state
            sent: list[float] = []
            steps: list[int] = []
            n0 = len(states)
            nd0 = len(diags)
            t_end = time.monotonic() + max(on_time, 2.0 * recover * period) + 2.0
            next_pub = time.monotonic()
            recovered_at = None
            while time.monotonic() < t_end:
                now = time.monotonic()
                if now >= next_pub:
                    step += 5
                    msg = ValveCommand(step=step, current=0.3)
                    stamp = probe.node.get_clock().now()
                    msg.header.stamp = stamp.to_msg()
                    pub.publish(msg)
                    # the command's own stamp (what the drive's age check reads), not the
                    # time after publish() returned, which a loaded machine can delay
                    sent.append(stamp.nanoseconds * 1e-9)
                    steps.append(step)
                    next_pub += period
                probe.executor.spin_once(timeout_sec=max(0.0, min(0.002, next_pub - now)))
                if recovered_at is None:
                    for _, s in states[n0:]:
                        if not s.safe_state:
                            recovered_at = seconds(s.header.stamp)
                            break
                if recovered_at is not None and len(sent) * period >= on_time:
                    break
            if recovered_at is None:
                trials.append({'trial': k, 'ok': False, 'why': 'never left the safe state'})
                k += 1
                continue
            # this process is the command source: on a loaded machine it can itself be late
            # by more than the deadline, and then the drive rightly vents during the
            # on-phase; such a trial says nothing about the drive and is repeated
            late = max((b - a for a, b in zip(sent, sent[1:])), default=0.0)
            # the same when the commands reached the drive later than its timeout although
            # they were sent in time (a loaded machine delays the delivery): the drive vented
            # while commands were still flowing
            early = [seconds(s.header.stamp) for _, s in states[n0:]
                     if s.safe_state and recovered_at < seconds(s.header.stamp) < sent[-1]]
            if (late > 0.5 * stale_timeout or early) and disturbed < 3 * n:
                disturbed += 1
                log(f'trial {k}: the command source was {late * 1e3:.0f} ms late; repeated'
                    if not early else
                    f'trial {k}: the commands reached the drive too late (it vented '
                    f'{sent[-1] - early[0]:.3f} s before the last one); repeated')
                settle(sent[-1])    # back to the safe state first: the trial starts from it
                continue
            t_last = sent[-1]
            # the first safe state after the recovery: the drive's reaction to the stop
            def vented(n0=n0, recovered_at=recovered_at):
                return next((s for _, s in states[n0:]
                             if s.safe_state and seconds(s.header.stamp) > recovered_at), None)
            if not probe.spin_until(lambda: vented() is not None, 2.0 + stale_timeout):
                trials.append({'trial': k, 'ok': False, 'why': 'no safe state after the stop'})
                k += 1
                continue
            first = vented()
            t_safe = seconds(first.header.stamp)

            def reports(nd0=nd0, first_step=steps[0]):
                """From the drive's command reports since the trial began (the periodic
                ones repeat the status of the moment): the steps of the first and the last
                command of the run of fresh ones that ended the stale spell (so the
                commands the recovery took are counted, not timed; a deadline event in
                the run restarts it, and it then begins later), then the reason and the
                drive's own age of its newest command when it went stale again. A recovery
                report that names a step before this trial's first command belongs to an
                earlier (repeated) attempt whose report a loaded machine delivered late,
                and is skipped."""
                run = None
                for _, arr in diags[nd0:]:
                    for st in arr.status:
                        if not st.name.endswith(': command'):
                            continue
                        kv = {v.key: v.value for v in st.values}
                        if run is None:
                            if st.level == b'\x00' and 'recovered_at_step' in kv and \
                                    int(kv['recovered_at_step']) >= first_step:
                                end = int(kv['recovered_at_step'])
                                run = (int(kv.get('recovered_from_step', first_step)), end)
                        elif st.level != b'\x00':
                            return run, (kv.get('reason', ''), float(kv.get('age', 'nan')))
                return run, None
            # the reports are sparse: a sample lost on a loaded machine is sent again only
            # after the writer's next heartbeat (seconds), so the wait is long; it ends when
            # the report is in
            probe.spin_until(lambda: reports()[1] is not None, 15.0)
            run, stale = reports()
            reason, age = stale or ('', None)
            recovery_cmds = (sum(1 for st in steps if run[0] <= st <= run[1])
                             if run is not None else None)
            lat = t_safe - t_last
            bound = stale_timeout + 1.0 / rate
            trials.append({'trial': k, 'ok': (lat <= bound and first.current < 0
                                              and recovery_cmds == recover),
                           'latency': lat, 'bound': bound, 'detected_by': reason,
                           'age_at_detection': age, 'recovery_commands': recovery_cmds,
                           'safe_current': first.current})
            k += 1
            # a quiet spell before the next trial: a command still in flight (a loaded
            # machine delivers late) must not count towards the next recovery
            settle(t_last)
    finally:
        sched.set_nice(nice_before, all_threads=True)
        probe.close()
        proc.stop(timeout=5.0)
        if own:
            procs.release_domain(domain)
    warm = [t for t in trials if t['trial'] < 0]
    trials = [t for t in trials if t['trial'] >= 0]
    lats = [t['latency'] for t in trials if 'latency' in t]
    out: dict[str, Any] = {'trials': len(trials), 'passed': sum(t['ok'] for t in trials),
                           'stale_timeout': stale_timeout, 'drive_period': 1.0 / rate,
                           'bound': stale_timeout + 1.0 / rate, 'per_trial': trials,
                           'repeated_late_source': disturbed, 'warmup': warm}
    if lats:
        out.update(latency_min=min(lats), latency_median=statistics.median(lats),
                   latency_max=max(lats),
                   recovery_commands=sorted({t['recovery_commands'] for t in trials
                                             if t.get('recovery_commands') is not None}),
                   detected_by=sorted({t['detected_by'] for t in trials if t.get('detected_by')}))
    return out


# --------------------------------------------------------------------------------------------
# Kill and restart a drive in realtime
# --------------------------------------------------------------------------------------------

def kill_restart_trials(n: int, *, out_dir: Path, duration: float = 8.0, kill_at: float = 2.0,
                        restart_after: float = 1.0, rejoin_bound: float = 2.0,
                        log: Callable[[str], None] = print) -> dict[str, Any]:
    """``n`` runs of the realtime graph with ``/rr/drive`` killed and restarted."""
    runs = []
    for k in range(n):
        scn = load_scenario('full_car_random_50', duration=duration, mode='realtime')
        faults = [{'at': kill_at, 'kill': '/rr/drive', 'restart_after': restart_after}]
        try:
            _, rep = run_with_faults(scn, faults, mode='realtime', out_dir=Path(out_dir) /
                                     f'kill{k}', log=lambda s: None, print_table=False)
        except Exception as e:
            runs.append({'trial': k, 'ok': False, 'why': str(e).splitlines()[0]})
            continue
        r = rep['faults'][0]
        ok = (r['detected'] is not None and r['safe'] is not None
              and r['rejoin_latency'] is not None and r['rejoin_latency'] <= rejoin_bound)
        runs.append({'trial': k, 'ok': ok, 'detection_latency': r['detection_latency'],
                     'safe_latency': r['safe_latency'], 'rejoin_latency': r['rejoin_latency'],
                     'startup_latency': r['startup_latency'], 'detected_by': r['detected_by'],
                     'safe_by': r['safe_by']})
    rj = [r['rejoin_latency'] for r in runs if r.get('rejoin_latency') is not None]
    sl = [r['safe_latency'] for r in runs if r.get('safe_latency') is not None]
    su = [r['startup_latency'] for r in runs if r.get('startup_latency') is not None]
    return {'trials': len(runs), 'passed': sum(r['ok'] for r in runs),
            'rejoin_bound': rejoin_bound, 'rejoin_max': max(rj) if rj else None,
            'rejoin_median': statistics.median(rj) if rj else None,
            'startup_median': statistics.median(su) if su else None,
            'safe_latency_max': max(sl) if sl else None, 'per_trial': runs}


# --------------------------------------------------------------------------------------------
# Parameter fuzz
# --------------------------------------------------------------------------------------------

NOT_SET = object()   # a ParameterValue of type NOT_SET (would undeclare the parameter)


def _below(spec) -> float:
    return spec.lo - max(1.0, abs(spec.lo))


def _above(spec) -> float:
    return spec.hi + max(1.0, abs(spec.hi))


def fuzz_cases(spec, *, read_only: bool, service: bool) -> list[tuple[str, Any]]:
    """Bad values for one parameter: (category, value). ``service``: values only the
    parameter service can carry (ints for doubles, NOT_SET); YAML gets the rest."""
    k = spec.kind
    if read_only and service:
        return [('read-only', spec.default if k != 'float_array' else list(spec.default))]
    cases: list[tuple[str, Any]] = []
    if k == 'float':
        cases += [('nan', math.nan), ('+inf', math.inf), ('-inf', -math.inf),
                  ('type', 'text'), ('type', True), ('type', [1.0, 2.0])]
        if spec.lo is not None:
            cases.append(('range', _below(spec)))
        if spec.hi is not None:
            cases.append(('range', _above(spec)))
        if service:
            cases.append(('type', 1))
    elif k == 'int':
        cases += [('type', 1.5), ('type', math.nan), ('type', 'text'), ('type', True),
                  ('type', [1, 2])]
        if spec.lo is not None:
            cases.append(('range', int(spec.lo) - 1))
        if spec.hi is not None:
            cases.append(('range', int(spec.hi) + 1))
    elif k == 'bool':
        cases += [('type', 'true'), ('type', 1), ('type', 0.0), ('type', [True])]
    elif k == 'str':
        cases += [('type', 5), ('type', 1.5), ('type', True), ('type', ['a'])]
        if spec.choices:
            cases.append(('choice', 'no_such_' + spec.choices[0]))
    elif k == 'float_array':
        n = spec.length or max(1, len(spec.default))
        good = [float(v) for v in spec.default] or [0.0] * n
        for label, bad in (('nan', math.nan), ('+inf', math.inf), ('-inf', -math.inf)):
            cases.append((label, [bad] + good[1:]))
        if spec.length is not None:
            cases.append(('length', good + [good[-1]]))
        if not spec.allow_empty:
            cases.append(('length', []))
        if spec.lo is not None:
            cases.append(('range', [_below(spec)] + good[1:]))
        if spec.hi is not None:
            cases.append(('range', [_above(spec)] + good[1:]))
        cases += [('type', 'text'), ('type', [True] * n)]
        if service:
            cases.append(('type', [1] * n))
    if service:
        cases.append(('unset', NOT_SET))
    if read_only:   # YAML at start-up may set read-only values; the bad values stay bad
        cases = [c for c in cases if c[0] != 'read-only']
    return cases


def _param_msg(name: str, value: Any):
    v = ParameterValue()
    if value is NOT_SET:
        v.type = ParameterType.PARAMETER_NOT_SET
    elif isinstance(value, bool):
        v.type, v.bool_value = ParameterType.PARAMETER_BOOL, value
    elif isinstance(value, int):
        v.type, v.integer_value = ParameterType.PARAMETER_INTEGER, value
    elif isinstance(value, float):
        v.type, v.double_value = ParameterType.PARAMETER_DOUBLE, value
    elif isinstance(value, str):
        v.type, v.string_value = ParameterType.PARAMETER_STRING, value
    elif isinstance(value, list):
        if value and all(isinstance(x, bool) for x in value):
            v.type, v.bool_array_value = ParameterType.PARAMETER_BOOL_ARRAY, value
        elif value and all(isinstance(x, int) for x in value):
            v.type, v.integer_array_value = ParameterType.PARAMETER_INTEGER_ARRAY, value
        elif value and all(isinstance(x, str) for x in value):
            v.type, v.string_array_value = ParameterType.PARAMETER_STRING_ARRAY, value
        else:
            v.type = ParameterType.PARAMETER_DOUBLE_ARRAY
            v.double_array_value = [float(x) for x in value]
    else:
        raise TypeError(f'no parameter type for {value!r}')
    return PMsg(name=name, value=v)


def _call(probe, srv, name: str, req, timeout: float = 20.0):
    cli = probe.node.create_client(srv, name)
    try:
        if not probe.spin_until(cli.service_is_ready, timeout):
            raise TimeoutError(f'{name} not available')
        fut = cli.call_async(req)
        if not probe.spin_until(fut.done, timeout):
            raise TimeoutError(f'{name} did not answer')
        return fut.result()
    finally:
        probe.node.destroy_client(cli)


def _live_params(probe, fqn: str) -> dict[str, Any]:
    """name -> (descriptor, python value) of every parameter of a running node."""
    names = list(_call(probe, ListParameters, f'{fqn}/list_parameters',
                       ListParameters.Request()).result.names)
    desc = _call(probe, DescribeParameters, f'{fqn}/describe_parameters',
                 DescribeParameters.Request(names=names)).descriptors
    vals = _call(probe, GetParameters, f'{fqn}/get_parameters',
                 GetParameters.Request(names=names)).values
    return {n: (d, parameter_value_to_python(v)) for n, d, v in zip(names, desc, vals)}


def _builtin_spec(name: str, value: Any):
    kind = {bool: 'bool', int: 'int', float: 'float', str: 'str'}.get(type(value), 'str')
    return ParamSpec(name, kind, value)


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    return a == b


def fuzz_node_service(probe, fqn: str, specs: list) -> dict[str, Any]:
    """Every bad value for every live parameter of ``fqn`` through ``set_parameters``."""
    by_name = {s.name: s for s in specs}
    live = _live_params(probe, fqn)
    cases: list[tuple[str, str, Any]] = []
    for name, (d, value) in live.items():
        spec = by_name.get(name) or _builtin_spec(name, value)
        for cat, bad in fuzz_cases(spec, read_only=d.read_only, service=True):
            cases.append((name, cat, bad))
    failures: list[str] = []
    results = []
    chunk = 200
    for i in range(0, len(cases), chunk):
        part = cases[i:i + chunk]
        req = SetParameters.Request(parameters=[_param_msg(n, v) for n, _, v in part])
        res = _call(probe, SetParameters, f'{fqn}/set_parameters', req).results
        results += list(res)
    by_cat: dict[str, int] = {}
    for (name, cat, bad), r in zip(cases, results):
        by_cat[cat] = by_cat.get(cat, 0) + 1
        if r.successful:
            failures.append(f'{fqn} {name}={bad!r} ({cat}): accepted')
        elif not r.reason or '\n' in r.reason:
            failures.append(f'{fqn} {name}={bad!r} ({cat}): reason {r.reason!r} not one line')
    after = _live_params(probe, fqn)
    for name, (_d, value) in live.items():
        if not _same(after[name][1], value):
            failures.append(f'{fqn} {name}: changed from {value!r} to {after[name][1]!r}')
    reasons = sorted({r.reason for r in results if not r.successful})
    return {'node': fqn, 'parameters': len(live), 'cases': len(cases),
            'refused': sum(not r.successful for r in results), 'by_category': by_cat,
            'failures': failures, 'sample_reasons': reasons[:3]}


def fuzz_graph_service(*, domain: int | None = None, work: Path | None = None,
                       log: Callable[[str], None] = print) -> dict[str, Any]:
    """The service fuzz of every node: road, plant, four drives, controller, recorder and
    lockstep master in one composed process (lockstep, idle: no clock), the fault relay in
    its own process."""
    own = domain is None
    if own:
        domain = procs.allocate_domain()
    work = Path(work or tempfile.mkdtemp(prefix='fd_fuzz_'))
    work.mkdir(parents=True, exist_ok=True)
    scn = load_scenario('full_car_random_50', mode='lockstep', duration=1.0)
    graph = describe(scn, mode='lockstep', record={'output': str(work / 'bag')})
    graph['nodes']['/lockstep_master']['params'].update(ready_topics='/never:1:1',
                                                        ready_timeout=3600.0)
    (work / 'graph.json').write_text(json.dumps(graph, default=list))
    env = procs.ros_env(domain)
    comp = procs.NodeProcess('composed', 'fd_bringup', 'composed', env=env,
                             log_dir=work / 'logs',
                             extra_args=['--graph-json', str(work / 'graph.json')])
    relay = procs.NodeProcess('/fault_relay', 'fd_bringup', 'fault_relay', [
        '-p', 'input:=/x', '-p', 'output:=/y', '-p', 'msg_type:=fd_msgs/msg/ValveCommand',
        '-p', 'time_mode:=realtime'], env=env, log_dir=work / 'logs')
    specs = {fqn: node_specs(kind) for fqn, kind in MODEL_NODES.items()}
    specs['/recorder'] = node_specs('recorder')
    specs['/lockstep_master'] = master_specs()
    specs['/fault_relay'] = node_schema(1000.0, RELAY_SPECS)
    probe = Probe(domain, name='fd_param_fuzz')
    nodes: list[dict[str, Any]] = []
    alive = True
    try:
        comp.start()
        relay.start()
        for fqn, sp in specs.items():
            nodes.append(fuzz_node_service(probe, fqn, sp))
            log(f'  fuzz {fqn}: {nodes[-1]["refused"]}/{nodes[-1]["cases"]} refused')
        for fqn in specs:   # still answering after the fuzz
            _call(probe, ListParameters, f'{fqn}/list_parameters', ListParameters.Request())
        alive = comp.alive() and relay.alive()
    finally:
        probe.close()
        for p in (comp, relay):
            p.stop(timeout=5.0)
        if own:
            procs.release_domain(domain)
    failures = [f for n in nodes for f in n['failures']]
    if not alive:
        failures.append('a node process died during the fuzz')
    cases = sum(n['cases'] for n in nodes)
    refused = sum(n['refused'] for n in nodes)
    return {'nodes': len(nodes), 'parameters': sum(n['parameters'] for n in nodes),
            'cases': cases, 'refused': refused, 'alive': alive,
            'refused_percent': 100.0 * refused / cases if cases else 0.0,
            'failures': failures, 'per_node': nodes}


def fuzz_yaml(*, work: Path | None = None, scenario: str = 'full_car_random_50'
              ) -> dict[str, Any]:
    """Every bad value of every node's schema through a parameters YAML → ScenarioError."""
    from fd_bringup.batch.engine import KIND_KEYS  # noqa: PLC0415 (batch engine: numba+scipy, +1 s on fdsim reliability --help)
    work = Path(work or tempfile.mkdtemp(prefix='fd_fuzz_yaml_'))
    work.mkdir(parents=True, exist_ok=True)
    pf = work / 'bad.yaml'
    kinds = sorted(set(MODEL_NODES.values()))
    computed = {'time_mode', 'exchange_rate', 'seed'}   # set by the scenario loader itself
    cases = refused = 0
    failures: list[str] = []
    by_cat: dict[str, int] = {}
    for kind in kinds:
        for spec in node_specs(kind):
            if spec.name in computed:
                continue
            for cat, bad in fuzz_cases(spec, read_only=spec.read_only, service=False):
                cases += 1
                by_cat[cat] = by_cat.get(cat, 0) + 1
                pf.write_text(yaml.safe_dump({KIND_KEYS[kind]: {'ros__parameters': {
                    spec.name: bad}}}))
                try:
                    load_scenario(scenario, params_file=str(pf))
                except ScenarioError as e:
                    msg = str(e)
                    if '\n' in msg or spec.name not in msg:
                        failures.append(f'{kind} {spec.name}={bad!r}: message {msg!r}')
                    else:
                        refused += 1
                    continue
                except Exception as e:
                    failures.append(f'{kind} {spec.name}={bad!r}: {type(e).__name__}: {e}')
                    continue
                failures.append(f'{kind} {spec.name}={bad!r} ({cat}): accepted')
    return {'cases': cases, 'refused': refused, 'by_category': by_cat,
            'refused_percent': 100.0 * refused / cases if cases else 0.0,
            'failures': failures}


# --------------------------------------------------------------------------------------------
# Malformed messages
# --------------------------------------------------------------------------------------------

def _float_fields(msg_cls) -> list[tuple[str, int | None]]:
    """(field, element index or None) of every float field of a message type."""
    out = []
    for name, typ in msg_cls.get_fields_and_field_types().items():
        if typ == 'double':
            out.append((name, None))
        elif typ.startswith('double[') or typ == 'sequence<double>':
            out.append((name, 0))
    return out


def message_fuzz(*, domain: int | None = None, timeout: float = 5.0) -> dict[str, Any]:
    """NaN, +inf and -inf in every float field of every input message of the plant, a drive
    and two controllers (one law reading plant/state, one reading drive pressures), in
    realtime in this process; see the module docstring."""
    from fd_controller.node import ControllerNode  # noqa: PLC0415 (model packages: numba+scipy, +0.9 s on fdsim reliability --help)
    from fd_drive.node import DriveNode  # noqa: PLC0415 (model packages: numba+scipy, +0.9 s on fdsim reliability --help)
    from fd_plant.node import PlantNode  # noqa: PLC0415 (model packages: numba+scipy, +0.9 s on fdsim reliability --help)

    own = domain is None
    if own:
        domain = procs.allocate_domain()
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain)
    rt = [Parameter('time_mode', value='realtime')]
    out: dict[str, Any] = {'cases': 0, 'refused': 0, 'failures': [], 'per_topic': {}}
    try:
        plant = PlantNode(context=ctx, parameter_overrides=rt + [
            Parameter('model', value='full_car')])
        # the drive in a namespace of its own: in /rr its 500 Hz friction forces would share
        # the plant's KEEP_LAST(100) reader with the fuzzed ones (and the plant's damper
        # motions the drive's), and a fuzzed sample could be pushed out of that history by
        # 100 regular ones while this one executor is slow (a loaded machine)
        drive = DriveNode(context=ctx, namespace='/fz', parameter_overrides=rt)
        ctl_sky = ControllerNode(context=ctx, namespace='/sky', parameter_overrides=rt + [
            Parameter('law', value='skyhook_on_off')])
        ctl_ft = ControllerNode(context=ctx, namespace='/ft', parameter_overrides=rt + [
            Parameter('law', value='force_tracking_smc')])
        src = rclpy.create_node('fd_msg_fuzz', context=ctx)
        cmds: list[Any] = []
        for ns in ('/sky', '/ft'):
            src.create_subscription(ValveCommand, f'{ns}/rr/valve_current', cmds.append,
                                    QOS_STREAM)
        ex = SingleThreadedExecutor(context=ctx)
        for n in (plant, drive, ctl_sky, ctl_ft, src):
            ex.add_node(n)
        w = watched_qos(0.05, 0.05)
        # (topic, type, receiving nodes, QoS, base message factory)
        feeds = [
            ('road/profile', RoadProfile, [plant], QOS_STREAM,
             lambda: RoadProfile(z0=[0.0] * 4, z0_dot=[0.0] * 4)),
            ('rr/friction_force', FrictionForce, [plant], w,
             lambda: FrictionForce(friction_force=1.0, normal_force=2.0)),
            ('/fz/valve_current', ValveCommand, [drive], w,
             lambda: ValveCommand(current=0.1, normal_force_demand=10.0)),
            ('/fz/damper_motion', DamperMotion, [drive], QOS_STREAM,
             lambda: DamperMotion(x=0.0, x_dot=0.0)),
            ('/sky/plant/working_space', WorkingSpace, [ctl_sky], w,
             lambda: WorkingSpace(x=[0.0] * 4, valid=[True] * 4)),
            ('/sky/plant/state', VehicleState, [ctl_sky], QOS_STREAM,
             lambda: VehicleState(q=[0.0] * 7, q_dot=[0.0] * 7, q_ddot=[0.0] * 7)),
            ('/ft/rr/drive_state', DriveState, [ctl_ft], QOS_STREAM,
             lambda: DriveState(supply_pressure=6e6, actuator_pressure=1e5)),
        ]
        pubs = {t: src.create_publisher(ty, t, q) for t, ty, _n, q, _b in feeds}

        def spin_until(pred, limit=timeout) -> bool:
            end = time.monotonic() + limit
            while time.monotonic() < end:
                if pred():
                    return True
                ex.spin_once(timeout_sec=0.01)
            return pred()

        spin_until(lambda: all(p.get_subscription_count() > 0 for p in pubs.values()), 20.0)
        # wrong array sizes: the typed message accepts a short fixed-size array and the
        # Python typesupport serializes it without a check (reading past its end: measured);
        # the wire format of a fixed array has no length, so a receiver always gets exactly
        # 4 values and can only check them for finiteness (done above for every field)
        back = deserialize_message(serialize_message(WorkingSpace(x=[0.0] * 3)), WorkingSpace)
        out['wrong_size'] = (f'a 3-element WorkingSpace.x is published without error and '
                             f'arrives with {len(back.x)} elements')
        for topic, ty, receivers, _q, base in feeds:
            n_ok = 0
            fields = _float_fields(ty)
            for fname, idx in fields:
                for bad in (math.nan, math.inf, -math.inf):
                    msg = base()
                    if idx is None:
                        setattr(msg, fname, bad)
                    else:
                        arr = list(getattr(msg, fname)) or [0.0] * 4
                        arr[idx] = bad
                        setattr(msg, fname, arr)
                    before = [r.bad_inputs for r in receivers]
                    pubs[topic].publish(msg)
                    out['cases'] += 1
                    got = spin_until(lambda b=before, rs=receivers: all(
                        r.bad_inputs >= x + 1 for r, x in zip(rs, b)))
                    if got and all(r.bad_inputs == x + 1 for r, x in zip(receivers, before)):
                        n_ok += 1
                        out['refused'] += 1
                    else:
                        out['failures'].append(f'{topic} {fname}={bad}: not refused/counted '
                                               'exactly once')
            out['per_topic'][topic] = f'{n_ok}/{3 * len(fields)}'
        ex.spin_once(timeout_sec=0.05)
        spin_until(lambda: False, 0.2)   # let the timers integrate with the held inputs
        st = plant.plant.state
        ds = drive.drive.state()
        finite = {
            'plant_state': bool(np.all(np.isfinite(st))),
            'drive_state': all(math.isfinite(float(getattr(ds, f)))
                               for f in ('ps', 'pa', 'z')),
            'commands': bool(cmds) and all(math.isfinite(m.current) and
                                           math.isfinite(m.normal_force_demand)
                                           for m in cmds),
            'controllers': all(bool(np.all(np.isfinite(c.x))) for c in (ctl_sky, ctl_ft)),
        }
        out['finite'] = finite
        for k, v in finite.items():
            if not v:
                out['failures'].append(f'non-finite value reached the {k}')
        out['counted'] = {'plant': plant.bad_inputs, 'drive': drive.bad_inputs,
                          'controller_sky': ctl_sky.bad_inputs,
                          'controller_ft': ctl_ft.bad_inputs}
        ex.shutdown()
        for n in (plant, drive, ctl_sky, ctl_ft, src):
            n.destroy_node()
    finally:
        rclpy.try_shutdown(context=ctx)
        if own:
            procs.release_domain(domain)
    return out
