"""The realtime priority of a node process (the start-up boost is tested with the graph)."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

_PROBE = ('import os; from fd_common import sched; v = sched.realtime_priority(); '
          'print(v, os.getpriority(os.PRIO_PROCESS, 0))')


def _child(env_value: str | None) -> tuple[str, int]:
    env = dict(os.environ)
    env.pop('FD_REALTIME_NICE', None)
    if env_value is not None:
        env['FD_REALTIME_NICE'] = env_value
    out = subprocess.run([sys.executable, '-c', _PROBE], env=env, capture_output=True,
                         text=True, timeout=120, start_new_session=True)
    assert out.returncode == 0, out.stderr[-1000:]
    got, nice = out.stdout.split()
    return got, int(nice)


@pytest.mark.skipif(os.geteuid() != 0, reason='lowering a nice value needs CAP_SYS_NICE')
def test_realtime_priority_is_set_and_can_be_turned_off():
    assert _child(None) == ('-5', -5)
    assert _child('-3') == ('-3', -3)
    got, nice = _child('0')
    assert got == 'None' and nice == os.getpriority(os.PRIO_PROCESS, 0)
