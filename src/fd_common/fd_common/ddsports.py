"""The UDP ports of a Fast DDS participant, and a start-up check that they were bound (no rclpy).

The RTPS specification (9.6.1.1) gives every participant of domain ``d`` well-known ports:
``PB + DG*d + d1 + PG*k`` for its discovery (metatraffic) unicast and ``... + d3 + PG*k``
for its user unicast, ``k`` being its participant id (PB 7400, DG 250, PG 2, d1 10, d3 11).
A participant takes the first id whose ports it can bind. Peers on this machine find it
(``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``) only by sending to the ports of ids
``0 .. MAX_INITIAL_PEERS-1``: a participant whose id is beyond that range, because other
sockets hold the ports below it, is not found by peers that are beyond it as well, and one
that bound no well-known port is found by nobody.

For domains from about 102 to 214 these ports lie in Linux's ephemeral port range
(32768-60999), where the kernel hands ports out to any socket of any process (DDS's own send
sockets among them): private domains are taken from :data:`PRIVATE_DOMAINS`, below it.

A participant killed without closing leaves its shared-memory port behind under the same
number: :func:`clean_stale_shm_ports` removes a domain's before a run uses the domain.
"""

from __future__ import annotations

import fcntl
import os
import re
import time
from collections.abc import Iterable
from pathlib import Path

PORT_BASE = 7400
DOMAIN_GAIN = 250
PARTICIPANT_GAIN = 2
OFFSET_DISCOVERY_UNICAST = 10
OFFSET_USER_UNICAST = 11
#: participant ids that localhost discovery reaches (rmw_fastrtps, LOCALHOST range)
MAX_INITIAL_PEERS = 32
#: participant ids whose ports lie inside one domain's block of 250
MAX_PARTICIPANT_ID = (DOMAIN_GAIN - OFFSET_USER_UNICAST) // PARTICIPANT_GAIN
#: Linux's default ephemeral port range (net.ipv4.ip_local_port_range)
EPHEMERAL_PORTS = (32768, 60999)
#: the domains whose every well-known port lies below the ephemeral range
PRIVATE_DOMAINS = range(1, 102)


def posix_cksum(data: bytes) -> int:
    """The CRC of POSIX ``cksum`` (CRC-32, polynomial 0x04C11DB7, MSB first, the length
    appended, the result inverted)."""
    crc = 0
    def feed(byte: int) -> None:
        nonlocal crc
        crc ^= byte << 24
        for _ in range(8):
            crc = ((crc << 1) ^ 0x04C11DB7) if crc & 0x80000000 else (crc << 1)
            crc &= 0xFFFFFFFF
    for b in data:
        feed(b)
    n = len(data)
    while n:
        feed(n & 0xFF)
        n >>= 8
    return ~crc & 0xFFFFFFFF


def checkout_domain(repo: str | os.PathLike) -> int:
    """The ROS domain a checkout uses when ``ROS_DOMAIN_ID`` is not exported: a stable
    value in 1-99 from its path, so that two checkouts on one machine do not meet (the same
    rule as ``ros2_ws/fdsim env``: ``cksum`` of the path, modulo 99, plus 1)."""
    return posix_cksum(os.fspath(repo).encode()) % 99 + 1


def discovery_port(domain: int, participant_id: int) -> int:
    """The discovery (metatraffic) unicast port of participant ``participant_id``."""
    return (PORT_BASE + DOMAIN_GAIN * domain + OFFSET_DISCOVERY_UNICAST
            + PARTICIPANT_GAIN * participant_id)


def domain_ports(domain: int) -> tuple[int, int]:
    """First and last port of the block of 250 that domain ``domain`` uses."""
    lo = PORT_BASE + DOMAIN_GAIN * domain
    return lo, lo + DOMAIN_GAIN - 1


def in_ephemeral_range(domain: int, ephemeral: tuple[int, int] = EPHEMERAL_PORTS) -> bool:
    """Whether any well-known port of ``domain`` (ids up to :data:`MAX_INITIAL_PEERS`) can be
    handed out by the kernel to an unrelated socket."""
    lo = PORT_BASE + DOMAIN_GAIN * domain
    hi = discovery_port(domain, MAX_INITIAL_PEERS) + 1
    return lo <= ephemeral[1] and hi >= ephemeral[0]


def participant_id(domain: int, port: int) -> int | None:
    """The participant id whose discovery unicast port is ``port``, else None."""
    k, r = divmod(port - discovery_port(domain, 0), PARTICIPANT_GAIN)
    return k if r == 0 and 0 <= k <= MAX_PARTICIPANT_ID else None


def parse_proc_net_udp(text: str) -> dict[int, int]:
    """``/proc/net/udp`` (or ``udp6``) as {socket inode: local port}."""
    out: dict[int, int] = {}
    for line in text.splitlines()[1:]:
        parts = line.split()
        if len(parts) < 10:
            continue
        try:
            port = int(parts[1].rsplit(':', 1)[1], 16)
            out[int(parts[9])] = port
        except (ValueError, IndexError):
            continue
    return out


def process_udp_ports(pid: int | str = 'self', proc: Path = Path('/proc')) -> list[int]:
    """The local ports of the UDP sockets that process ``pid`` holds (sorted; empty where
    ``/proc`` cannot be read)."""
    inodes: set[int] = set()
    fd_dir = proc / str(pid) / 'fd'
    try:
        names = os.listdir(fd_dir)
    except OSError:
        return []
    for name in names:
        try:
            target = os.readlink(fd_dir / name)
        except OSError:
            continue
        if target.startswith('socket:['):
            inodes.add(int(target[8:-1]))
    ports: set[int] = set()
    for table in ('udp', 'udp6'):
        try:
            text = (proc / 'net' / table).read_text()
        except OSError:
            continue
        ports.update(p for ino, p in parse_proc_net_udp(text).items() if ino in inodes)
    return sorted(ports)


def check_discovery_ports(domain: int, ports: Iterable[int],
                          max_initial_peers: int = MAX_INITIAL_PEERS) -> str | None:
    """Why a participant holding the UDP ``ports`` in ``domain`` cannot be discovered on
    this machine, or None when it can (it holds the discovery port of an id that localhost
    discovery reaches)."""
    ids = sorted(k for k in (participant_id(domain, p) for p in ports) if k is not None)
    lo, hi = domain_ports(domain)
    hint = ''
    if in_ephemeral_range(domain):
        hint = (f'; the ports of domain {domain} ({lo}-{hi}) lie in the kernel\'s ephemeral '
                f'range {EPHEMERAL_PORTS[0]}-{EPHEMERAL_PORTS[1]}, where any socket may hold '
                f'them: use a ROS_DOMAIN_ID from {PRIVATE_DOMAINS.start} to '
                f'{PRIVATE_DOMAINS.stop - 1}')
    if not ids:
        return (f'the DDS participant bound no discovery port of domain {domain} '
                f'({discovery_port(domain, 0)}, {discovery_port(domain, 1)}, ...): peers '
                'on this machine cannot discover it' + hint)
    if ids[0] >= max_initial_peers:
        return (f'the DDS participant has id {ids[0]} (discovery port '
                f'{discovery_port(domain, ids[0])}): the ports of the ids below '
                f'{max_initial_peers}, which localhost discovery reaches, are all held by '
                'other sockets, so peers on this machine may not discover it' + hint)
    return None


def check_own_participant(domain: int | None = None) -> str | None:
    """:func:`check_discovery_ports` for this process (``ROS_DOMAIN_ID``, default 0); None
    also where ``/proc`` shows no sockets (not Linux)."""
    if domain is None:
        try:
            domain = int(os.environ.get('ROS_DOMAIN_ID', '0') or 0)
        except ValueError:
            return None
    ports = process_udp_ports()
    if not ports:
        return None
    return check_discovery_ports(domain, ports)


# --------------------------------------------------------------------------------------------
# Shared-memory ports left behind by killed participants
# --------------------------------------------------------------------------------------------

#: where Fast DDS keeps its shared-memory segments on Linux
SHM_DIR = Path('/dev/shm')
_SHM_PORT = re.compile(r'(?:sem\.)?fastrtps_port(\d+)(_el|_sl|_mutex)?')


def shm_port_files(domain: int, shm_dir: Path = SHM_DIR) -> dict[int, list[Path]]:
    """The Fast DDS shared-memory port files of ``domain`` (port -> its segment
    ``fastrtps_port<N>``, lock file ``..._el``/``..._sl`` and mutex ``sem.fastrtps_port<N>_mutex``):
    a participant's shared-memory port has the number of one of its UDP ports, so those of
    the domain's block are the domain's."""
    lo, hi = domain_ports(domain)
    out: dict[int, list[Path]] = {}
    try:
        names = os.listdir(shm_dir)
    except OSError:
        return out
    for name in names:
        m = _SHM_PORT.fullmatch(name)
        if m and lo <= int(m.group(1)) <= hi:
            out.setdefault(int(m.group(1)), []).append(shm_dir / name)
    return out


def _lock_held(path: Path) -> bool:
    """Whether a live process holds ``path``'s lock (Fast DDS keeps an exclusive ``flock`` on
    a port's lock file while the port is open), tested without creating the file."""
    try:
        fd = os.open(path, os.O_RDWR)
    except OSError:
        return False
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        return True
    finally:
        os.close(fd)     # closing drops a lock this test took
    return False


def clean_stale_shm_ports(domain: int, shm_dir: Path = SHM_DIR, min_age: float = 5.0,
                          now: float | None = None) -> list[int]:
    """Remove the shared-memory ports of ``domain`` that no live participant holds, and
    return their numbers.

    A live port holds the lock on its ``_el``/``_sl`` file. A port whose lock file is
    unlocked, or gone while its segment is older than ``min_age`` seconds, belongs to a
    participant that died without closing it (SIGKILL: the fault schedules do it on
    purpose). The port's number is fixed by the domain and the participant id, so the next
    participant with that id reopens it, and Fast DDS 2.14 can then match its endpoints and
    never deliver to it (eProsima/Fast-DDS #5053, #5469, #2811: here a drive matched its
    controller and received nothing for 600 s). ``fastdds shm clean`` does the same for
    every domain, but misses ports whose lock file is gone."""
    now = time.time() if now is None else now
    removed = []
    for port, files in sorted(shm_port_files(domain, shm_dir).items()):
        locks = [f for f in files if f.name.endswith(('_el', '_sl'))]
        if any(_lock_held(f) for f in locks):
            continue
        if not locks:
            seg = [f for f in files if f.name == f'fastrtps_port{port}']
            try:
                if not seg or now - seg[0].stat().st_mtime < min_age:
                    continue      # being set up right now (its lock file comes next)
            except OSError:
                continue
        for f in files:
            try:
                f.unlink()
            except OSError:
                pass
        removed.append(port)
    return removed
