"""DDS port arithmetic, the discoverability check and the private domain range."""

from __future__ import annotations

import socket
import time

import pytest
from fd_common.ddsports import (
    EPHEMERAL_PORTS,
    MAX_INITIAL_PEERS,
    PRIVATE_DOMAINS,
    check_discovery_ports,
    discovery_port,
    domain_ports,
    in_ephemeral_range,
    parse_proc_net_udp,
    participant_id,
    process_udp_ports,
)


def test_port_formula_of_the_rtps_specification():
    assert discovery_port(0, 0) == 7410          # the well-known values of domain 0
    assert discovery_port(0, 1) == 7412
    assert domain_ports(1) == (7650, 7899)
    for d in (0, 7, 101):
        for k in (0, 1, 31):
            assert participant_id(d, discovery_port(d, k)) == k
        assert participant_id(d, discovery_port(d, 0) + 1) is None   # a user port
        assert participant_id(d, discovery_port(d, 0) - 2) is None


def test_private_domains_stay_below_the_ephemeral_range():
    assert max(PRIVATE_DOMAINS) == 101
    assert not any(in_ephemeral_range(d) for d in PRIVATE_DOMAINS)
    # the domains the old range 100-230 drew: most of them collide
    assert in_ephemeral_range(102) and in_ephemeral_range(214)
    assert not in_ephemeral_range(215)
    assert discovery_port(101, MAX_INITIAL_PEERS) < EPHEMERAL_PORTS[0]


def test_check_names_what_is_wrong():
    assert check_discovery_ports(5, [discovery_port(5, 0), discovery_port(5, 0) + 1]) is None
    assert check_discovery_ports(5, [discovery_port(5, 31)]) is None
    why = check_discovery_ports(5, [40000, 41000])
    assert why and 'bound no discovery port of domain 5' in why
    why = check_discovery_ports(5, [discovery_port(5, 40)])
    assert why and 'id 40' in why and 'below 32' in why
    why = check_discovery_ports(150, [])
    assert why and 'ephemeral' in why and 'from 1 to 101' in why


def test_proc_net_udp_parsing_and_own_sockets():
    text = ('  sl  local_address rem_address   st tx_queue rx_queue tr tm->when retrnsmt   uid  '
            'timeout inode ref pointer drops\n'
            '  12: 0100007F:1CF2 00000000:0000 07 00000000:00000000 00:00000000 00000000     0'
            '        0 4242 2 0000000000000000 0\n')
    assert parse_proc_net_udp(text) == {4242: 0x1CF2}
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        s.bind(('127.0.0.1', 0))
        assert s.getsockname()[1] in process_udp_ports()
    finally:
        s.close()


def test_allocated_domains_are_private_and_skip_the_exported_one(monkeypatch, tmp_path):
    from fd_bringup import procs
    monkeypatch.setenv('FD_LOCK_DIR', str(tmp_path))
    monkeypatch.setenv('ROS_DOMAIN_ID', '42')
    got = []
    try:
        while True:
            try:
                got.append(procs.allocate_domain())
            except procs.LaunchError:
                break
        assert got and max(got) <= 101 and min(got) >= 1
        assert 42 not in got
        assert len(set(got)) == len(got) == len(PRIVATE_DOMAINS) - 1
    finally:
        for d in got:
            procs.release_domain(d)
    with pytest.raises(procs.LaunchError, match='not within'):
        procs.allocate_domain(150, 300)


def _own_participant_check(domain: int, others: frozenset[int] = frozenset()) -> str | None:
    """Create a participant in ``domain`` in a private Context and run the check on this
    process's sockets in that domain's block, less the ports ``others`` (sockets of this
    process that stand for another process's)."""
    import rclpy
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain)
    try:
        node = rclpy.create_node('fd_port_check', context=ctx)
        lo, hi = domain_ports(domain)
        ports = [p for p in process_udp_ports() if lo <= p <= hi and p not in others]
        node.destroy_node()
        return check_discovery_ports(domain, ports)
    finally:
        rclpy.try_shutdown(context=ctx)


def test_a_real_participant_passes_and_one_whose_ports_are_taken_is_named(tmp_path,
                                                                         monkeypatch):
    from fd_bringup import procs
    monkeypatch.setenv('FD_LOCK_DIR', str(tmp_path))   # a domain no other test holds here
    d = procs.allocate_domain(60, 101)
    monkeypatch.setenv('ROS_DOMAIN_ID', str(d))
    try:
        assert _own_participant_check(d) is None
        # other sockets hold the discovery ports of every id that localhost discovery reaches
        held = []
        try:
            for k in range(MAX_INITIAL_PEERS + 1):
                s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
                s.bind(('127.0.0.1', discovery_port(d, k)))
                held.append(s)
        except OSError:
            pytest.skip('another process holds a port of the test domain')
        try:
            why = _own_participant_check(d, frozenset(s.getsockname()[1] for s in held))
        finally:
            for s in held:
                s.close()
        assert why is not None and 'may not discover it' in why, why
    finally:
        procs.release_domain(d)


def test_stale_shared_memory_ports_are_told_from_live_ones(tmp_path):
    """A port whose lock file is unlocked, or gone while its segment is old, is stale and is
    removed with its mutex; a locked one, a fresh one being set up, and another domain's stay."""
    import fcntl
    import os

    from fd_common.ddsports import clean_stale_shm_ports, discovery_port, shm_port_files

    d = 7
    port = discovery_port(d, 0) + 1            # a user port of participant 0 (SHM mirrors it)

    def make(n: int, lock: bool = True) -> None:
        for name in (f'fastrtps_port{n}', f'sem.fastrtps_port{n}_mutex') + \
                ((f'fastrtps_port{n}_el',) if lock else ()):
            (tmp_path / name).write_bytes(b'x')

    make(port)                 # killed: unlocked lock file
    make(port + 2)             # alive: this test holds its lock
    make(port + 4, lock=False)  # lock file gone, old segment
    make(port + 6, lock=False)  # lock file not written yet: being set up right now
    make(discovery_port(8, 0) + 1)   # another domain's
    old = time.time() - 60.0
    os.utime(tmp_path / f'fastrtps_port{port + 4}', (old, old))
    held = os.open(tmp_path / f'fastrtps_port{port + 2}_el', os.O_RDWR)
    fcntl.flock(held, fcntl.LOCK_EX)
    try:
        assert sorted(shm_port_files(d, tmp_path)) == [port, port + 2, port + 4, port + 6]
        assert clean_stale_shm_ports(d, tmp_path) == [port, port + 4]
        left = sorted(f.name for f in tmp_path.iterdir())
        assert not any(str(port) in n for n in left)
        assert not any(str(port + 4) in n for n in left)
        assert sum(str(port + 2) in n for n in left) == 3
        assert sum(str(port + 6) in n for n in left) == 2
        assert len(left) == 3 + 2 + 3          # and the other domain's three
    finally:
        os.close(held)


def test_a_killed_participants_shared_memory_port_is_removed_and_a_live_one_kept(tmp_path,
                                                                              monkeypatch):
    """A real participant with the project's profile holds a shared-memory port of its domain;
    while it lives the clean keeps it, once it is SIGKILLed the clean removes it (a port the
    next participant with that id would otherwise reopen)."""
    import signal
    import subprocess
    import sys

    from fd_common.ddsports import SHM_DIR, clean_stale_shm_ports, shm_port_files

    from fd_bringup import procs
    if not SHM_DIR.is_dir():
        pytest.skip('no /dev/shm here')
    monkeypatch.setenv('FD_LOCK_DIR', str(tmp_path))
    d = procs.allocate_domain(60, 101)
    child = None
    try:
        env = procs.ros_env(d)
        code = ('import rclpy, sys, time\n'
                'rclpy.init()\n'
                'n = rclpy.create_node("fd_shm_owner")\n'
                'print("up", flush=True)\n'
                'time.sleep(600)\n')
        child = subprocess.Popen([sys.executable, '-c', code], env=env,
                                 stdout=subprocess.PIPE, text=True)
        assert child.stdout is not None and child.stdout.readline().strip() == 'up'
        ports = set(shm_port_files(d))
        assert ports, 'the participant opened no shared-memory port (profile without SHM?)'
        assert clean_stale_shm_ports(d) == []          # alive: kept
        assert set(shm_port_files(d)) == ports
        child.send_signal(signal.SIGKILL)
        child.wait()
        assert set(clean_stale_shm_ports(d)) == ports  # killed: its ports go
        assert shm_port_files(d) == {}
    finally:
        if child is not None and child.poll() is None:
            child.kill()
            child.wait()
        procs.release_domain(d)


def test_posix_cksum_matches_the_standard_check_values():
    from fd_common.ddsports import posix_cksum
    # the POSIX cksum of the empty input and of "123456789" (CRC-32/CKSUM check value is
    # for the message without its length; cksum appends the length)
    assert posix_cksum(b'') == 4294967295
    assert posix_cksum(b'123456789') == 930766865


def test_checkout_domain_is_the_one_fdsim_env_exports(tmp_path):
    import os
    import subprocess

    from fd_bringup.procs import REPO, ros_env
    from fd_common.ddsports import checkout_domain
    env = {k: v for k, v in os.environ.items() if k != 'ROS_DOMAIN_ID'}
    out = subprocess.run(['bash', str(REPO / 'ros2_ws' / 'fdsim'), 'env'], env=env,
                         capture_output=True, text=True, check=True).stdout
    line = [x for x in out.splitlines() if x.startswith('export ROS_DOMAIN_ID=')][0]
    assert int(line.split('=', 1)[1]) == checkout_domain(REPO)
    assert 1 <= checkout_domain(REPO) <= 99
    assert ros_env(None, base=env)['ROS_DOMAIN_ID'] == str(checkout_domain(REPO))
