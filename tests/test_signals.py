"""A node process ends on one SIGINT or SIGTERM with exit code 0, in either time mode.

The nodes handle both signals themselves (``fd_common.main.run_nodes``: rclpy without its
handlers): the signal ends the spin loop and the node closes in order. The waits end on the
process's exit; their caps only bound a hang.
"""

from __future__ import annotations

import signal

import pytest

pytestmark = pytest.mark.graph


def _up(probe, fqn: str) -> bool:
    names = {ns.rstrip('/') + '/' + n for n, ns in probe.node.get_node_names_and_namespaces()}
    return fqn in names


@pytest.mark.parametrize('mode', ['lockstep', 'realtime'])
@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM], ids=['SIGINT', 'SIGTERM'])
def test_a_node_ends_on_one_signal(launch, probe, mode, sig):
    p = launch('/sg/drive', 'fd_drive', 'drive', [
        '-p', f'time_mode:={mode}', '-r', '__ns:=/sg', '-r', '__node:=drive'])
    assert probe.spin_until(lambda: _up(probe, '/sg/drive') or not p.alive(), 120.0)
    assert p.alive(), p.last_error()
    probe.spin_for(0.5)            # spinning (a lockstep node waits for its graph)
    p.signal(sig)
    assert probe.spin_until(lambda: not p.alive(), 60.0), 'the drive did not end'
    assert p.poll() == 0, p.last_error()
