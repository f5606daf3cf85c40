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
"""

from __future__ import annotations

import os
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
