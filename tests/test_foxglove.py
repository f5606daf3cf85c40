"""The Foxglove live view as a user starts it: ``fdsim run --foxglove`` and ``fdsim replay
--foxglove``, watched by a WebSocket client speaking the Foxglove protocol.

The client reads the channel advertisements, subscribes and decodes what it receives with the
advertised ``ros2msg`` schema alone (a fresh rosbags typestore built from it). Every wait
ends as soon as what it waits for is there; :data:`CAP` only bounds a hung run.
"""

from __future__ import annotations

import asyncio
import json
import os
import signal
import socket
import struct
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
from fd_bringup.procs import REPO

websockets = pytest.importorskip('websockets')
pytest.importorskip('foxglove')

FDSIM = str(REPO / 'ros2_ws' / 'fdsim')
#: the app's subprotocol; foxglove-sdk 0.30 servers accept only its successor foxglove.sdk.v1
SUBPROTOCOLS = ['foxglove.websocket.v1', 'foxglove.sdk.v1']
CAP = 120.0
DATA_TOPICS = {'/road/profile', '/plant/working_space', '/plant/state', '/controller/status',
               '/fl/friction_force', '/rr/friction_force', '/fl/valve_current',
               '/rr/valve_current', '/fl/damper_motion', '/viz/car'}


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        return s.getsockname()[1]


def _decoder(ch: dict):
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore
    ts = get_typestore(Stores.EMPTY)
    ts.register(get_types_from_msg(ch['schema'], ch['schemaName']))
    return lambda payload: ts.deserialize_cdr(payload, ch['schemaName'])


async def _watch(port: int, want_adverts: set[str], subscribe: list[str],
                 alive) -> tuple[dict[str, dict], dict[str, object]]:
    """Connect (retrying while the server comes up), wait for ``want_adverts``, subscribe to
    ``subscribe`` and return (channels, first decoded message per subscribed topic)."""
    t0 = time.monotonic()
    while True:
        assert alive(), 'the run ended before its live view was up'
        assert time.monotonic() - t0 < CAP, 'the live view never accepted a connection'
        try:
            ws = await websockets.connect(f'ws://127.0.0.1:{port}', subprotocols=SUBPROTOCOLS,
                                          open_timeout=CAP)
            break
        except OSError:
            await asyncio.sleep(0.25)
    async with ws:
        assert ws.subprotocol in SUBPROTOCOLS
        chans: dict[str, dict] = {}
        while not want_adverts <= set(chans):
            assert alive(), 'the run ended'
            assert time.monotonic() - t0 < CAP, \
                f'not advertised: {sorted(want_adverts - set(chans))}'
            try:
                m = await asyncio.wait_for(ws.recv(), 1.0)
            except asyncio.TimeoutError:
                continue
            if isinstance(m, str):
                m = json.loads(m)
                if m.get('op') == 'advertise':
                    chans.update({c['topic']: c for c in m['channels']})
        subs = {i + 1: chans[t] for i, t in enumerate(subscribe)}
        request = json.dumps({'op': 'subscribe', 'subscriptions': [
            {'id': sid, 'channelId': ch['id']} for sid, ch in subs.items()]})
        await ws.send(request)
        decoders = {sid: _decoder(ch) for sid, ch in subs.items()}
        got: dict[str, object] = {}
        while len(got) < len(subs):
            assert alive(), 'the run ended'
            assert time.monotonic() - t0 < CAP, f'no message on {sorted(set(subscribe) - set(got))}'
            try:
                m = await asyncio.wait_for(ws.recv(), 1.0)
            except asyncio.TimeoutError:
                continue
            if isinstance(m, str) and 'unknown channel' in m:
                # foxglove-sdk 0.30: a channel added while this client connected can be
                # advertised to it yet unknown to its session; if the server says so, ask again
                await asyncio.sleep(0.5)
                await ws.send(request)
                continue
            if isinstance(m, bytes) and m[0] == 0x01:
                sid = struct.unpack_from('<I', m, 1)[0]
                topic = subs[sid]['topic']
                got.setdefault(topic, decoders[sid](m[13:]))
        return chans, got


def _watched(proc: subprocess.Popen, port: int, adverts: set[str], subscribe: list[str]):
    """:func:`_watch` against the server of ``proc``, then stop ``proc``; a failure names
    what ``proc`` said."""
    try:
        chans, got = asyncio.run(_watch(port, adverts, subscribe, lambda: proc.poll() is None))
    except BaseException as e:
        listen = subprocess.run(['ss', '-ltnp'], capture_output=True, text=True).stdout
        listen = '\n'.join(ln for ln in listen.splitlines() if f':{port} ' in ln)
        if proc.poll() is None:     # faulthandler (PYTHONFAULTHANDLER): where it hangs
            os.killpg(proc.pid, signal.SIGABRT)
        err = _stop(proc)
        raise AssertionError(f'{e}\n--- listening on {port}:\n{listen}\n--- stderr of '
                             f'{proc.args[1]}:\n{err[-6000:]}') from e
    return chans, got, _stop(proc)


def _stop(proc: subprocess.Popen) -> str:
    try:
        os.killpg(proc.pid, signal.SIGTERM)
    except ProcessLookupError:      # already gone
        pass
    try:
        _, err = proc.communicate(timeout=120)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        raise
    return err


@pytest.mark.parametrize('cmd', [['run', '--no-record', '--duration', '1'],
                                 ['replay', '/nonexistent/bag']])
@pytest.mark.parametrize('host', ['0.0.0.0', '192.168.1.10'])
def test_a_non_local_bind_is_refused_in_one_line(cmd, host):
    out = subprocess.run([FDSIM, *cmd, '--foxglove', '--foxglove-host', host], cwd=REPO,
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 2, out.stderr
    assert 'Traceback' not in out.stderr
    assert 'not a loopback address' in out.stderr and '--foxglove-allow-remote' in out.stderr
    errors = [ln for ln in out.stderr.splitlines() if ln.startswith('error:')]
    assert len(errors) == 1, out.stderr


@pytest.mark.graph
def test_a_realtime_run_is_served_live_and_decodes_with_the_advertised_schema(tmp_path):
    port = _free_port()
    run = subprocess.Popen([FDSIM, 'run', '--mode', 'realtime', '--duration', '600',
                            '--no-record', '--private-domain', '--out', str(tmp_path / 'rt'),
                            '--foxglove', '--foxglove-port', str(port)], cwd=REPO,
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                           start_new_session=True)
    chans, got, err = _watched(run, port, DATA_TOPICS, ['/plant/working_space', '/viz/car'])
    for t in DATA_TOPICS:
        assert (chans[t]['encoding'], chans[t]['schemaEncoding']) == ('cdr', 'ros2msg'), t
    assert chans['/plant/working_space']['schemaName'] == 'fd_msgs/msg/WorkingSpace'
    ws = got['/plant/working_space']
    assert len(ws.x) == 4 and ws.step >= 0 and np.all(np.isfinite(ws.x))
    markers = got['/viz/car'].markers
    assert {m.ns for m in markers} == {'body', 'wheel', 'pad', 'strut', 'axle'}
    assert 'Foxglove live view on ws://127.0.0.1:' in err, err[-2000:]
    log = (tmp_path / 'rt' / 'logs' / 'foxglove_bridge.log').read_text()
    assert 'serving on ws://127.0.0.1:' in log


def _small_bag(path: Path) -> Path:
    from fd_bringup.bag import bagio
    ts = bagio.typestore()
    T = ts.types
    recs = []
    for k in range(200):
        stamp = k * 2_000_000
        hdr = T['std_msgs/msg/Header'](stamp=T['builtin_interfaces/msg/Time'](
            sec=stamp // 1_000_000_000, nanosec=stamp % 1_000_000_000), frame_id='')
        recs.append(('/plant/working_space', 'fd_msgs/msg/WorkingSpace', stamp,
                     T['fd_msgs/msg/WorkingSpace'](header=hdr, step=k,
                                                   x=np.full(4, 1e-4 * k),
                                                   valid=np.ones(4, bool))))
    meta = {'scenario': {'name': 'synthetic', 'seed': 1, 'variant': 'default'},
            'mode': 'lockstep', 'nodes': {'/plant': {'params': {'model': 'full_car',
                                                                'full_car.a': 1.2}}}}
    return bagio.write_bag(path, recs, metadata=meta, merge=True)


@pytest.mark.graph
def test_a_replayed_bag_is_served_with_its_stored_definitions(tmp_path, domain):
    from fd_bringup import procs
    bag = _small_bag(tmp_path / 'bag')
    port = _free_port()
    rep = subprocess.Popen([FDSIM, 'replay', str(bag), '--loop', '--quiet', '--foxglove',
                            '--foxglove-port', str(port)], cwd=REPO,
                           env={**procs.ros_env(domain), 'PYTHONFAULTHANDLER': '1'},
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                           start_new_session=True)
    chans, got, err = _watched(rep, port, {'/plant/working_space'}, ['/plant/working_space'])
    ws = got['/plant/working_space']
    assert 0 <= ws.step < 200 and np.allclose(ws.x, 1e-4 * ws.step)
    assert 'replay: Foxglove live view on ws://127.0.0.1:' in err
