"""Processes and ROS environments for bring-up, tools and tests (no rclpy).

* :func:`allocate_domain` hands out a ROS_DOMAIN_ID that no other run on this machine holds
  (an ``flock`` per domain), so parallel test runs and CI never see each other;
* :func:`ros_env` is the environment every fd process gets: localhost-only discovery and the
  Fast DDS profile that limits UDP to 127.0.0.1 plus shared memory (a held domain's
  stale shared-memory ports are removed first: :func:`allocate_domain`);
* :class:`NodeProcess` starts a node executable exactly as ``ros2 run`` would
  (``<install>/lib/<pkg>/<exe>``) in its own process group and always cleans it up.
"""

from __future__ import annotations

import ctypes
import fcntl
import functools
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from fd_common.ddsports import PRIVATE_DOMAINS, checkout_domain
from fd_common.repo import find_repo
from fd_common.schema import FdError

from fd_common import ddsports, sched

#: the fd checkout (``fd_common.repo.find_repo``; the source tree's root as a last resort)
REPO = find_repo() or Path(__file__).resolve().parents[3]
WS = REPO / 'ros2_ws'
DDS_PROFILE = WS / 'fastdds_localhost.xml'
#: the same without shared memory: for a node restarted into a running graph
DDS_PROFILE_UDP = WS / 'fastdds_localhost_udp.xml'


class LaunchError(FdError):
    """A node could not be started or died; the message names it."""


def install_prefix() -> Path:
    """The colcon install folder of this workspace."""
    env = os.environ.get('FD_INSTALL')
    return Path(env) if env else WS / 'install'


def executable(pkg: str, exe: str) -> Path:
    """Path that ``ros2 run pkg exe`` resolves to (ament_python layout)."""
    prefixes = [install_prefix() / pkg]
    prefixes += [Path(p) for p in os.environ.get('AMENT_PREFIX_PATH', '').split(':') if p]
    for pre in prefixes:
        cand = pre / 'lib' / pkg / exe
        if cand.is_file() and os.access(cand, os.X_OK):
            return cand
    raise LaunchError(f'{pkg}/{exe}: executable not found (run ros2_ws/fdsim setup)')


_held_locks: dict[int, int] = {}


def allocate_domain(lo: int = PRIVATE_DOMAINS.start, hi: int = PRIVATE_DOMAINS.stop - 1) -> int:
    """Reserve a free ROS_DOMAIN_ID in [lo, hi] for the life of this process.

    The default range (:data:`fd_common.ddsports.PRIVATE_DOMAINS`, 1-101) keeps every DDS
    port below Linux's ephemeral range, where unrelated sockets could hold them; the domain
    exported in ``ROS_DOMAIN_ID`` (the user's, e.g. from ``fdsim env``) is never handed out.
    """
    if lo < 0 or hi > 232 or lo > hi:
        raise LaunchError(f'domain range {lo}..{hi} is not within 0..232')
    lockdir = Path(os.environ.get('FD_LOCK_DIR', '/tmp'))
    try:
        exported = int(os.environ.get('ROS_DOMAIN_ID', ''))
    except ValueError:
        exported = None
    start = (os.getpid() * 7919 + int(time.monotonic_ns() // 1000)) % (hi - lo + 1)
    for i in range(hi - lo + 1):
        d = lo + (start + i) % (hi - lo + 1)
        if d in _held_locks or d == exported:
            continue
        fd = os.open(lockdir / f'fd-ros-domain-{d}.lock', os.O_CREAT | os.O_RDWR, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            os.close(fd)
            continue
        _held_locks[d] = fd
        _clean_shm(d)
        return d
    raise LaunchError(f'no free ROS_DOMAIN_ID in {lo}..{hi}')


def _clean_shm(d: int) -> None:
    """Remove the shared-memory ports that killed participants of domain ``d`` left behind
    (:func:`fd_common.ddsports.clean_stale_shm_ports`), once the domain is held."""
    gone = ddsports.clean_stale_shm_ports(d)
    if gone:
        print(f'fd: removed {len(gone)} stale Fast DDS shared-memory port(s) of domain {d} '
              f'(left by killed participants)', file=sys.stderr)


def claim_domain(d: int) -> None:
    """Hold domain ``d`` (a user's, e.g. the exported one) for the life of this process, so
    that no private allocation and no second ``fdsim run`` uses it at the same time."""
    if d in _held_locks:
        return
    lockdir = Path(os.environ.get('FD_LOCK_DIR', '/tmp'))
    fd = os.open(lockdir / f'fd-ros-domain-{d}.lock', os.O_CREAT | os.O_RDWR, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        os.close(fd)
        raise LaunchError(f'ROS_DOMAIN_ID {d} is in use by another fdsim run or test on this '
                          'machine: wait for it, pass --domain N, or --private-domain') from None
    _held_locks[d] = fd
    _clean_shm(d)


def release_domain(d: int) -> None:
    fd = _held_locks.pop(d, None)
    if fd is not None:
        os.close(fd)


def ros_env(domain: int | None = None, base: dict[str, str] | None = None) -> dict[str, str]:
    """Environment for an fd process: localhost-only DDS in ``domain`` (None: the exported
    ``ROS_DOMAIN_ID``, else the checkout's own domain, the same rule as ``fdsim env``)."""
    env = dict(os.environ if base is None else base)
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    if domain is not None:
        env['ROS_DOMAIN_ID'] = str(domain)
    if not env.get('ROS_DOMAIN_ID'):
        # the checkout's own domain, as ``ros2_ws/fdsim env`` exports it
        env['ROS_DOMAIN_ID'] = str(checkout_domain(REPO))
    env['FASTRTPS_DEFAULT_PROFILES_FILE'] = str(DDS_PROFILE)
    env['FASTDDS_DEFAULT_PROFILES_FILE'] = str(DDS_PROFILE)
    env.setdefault('RMW_IMPLEMENTATION', 'rmw_fastrtps_cpp')
    env['PYTHONUNBUFFERED'] = '1'
    env['FD_REPO'] = str(REPO)
    return env


def apply_ros_env(domain: int) -> None:
    """Set :func:`ros_env` in this process (before rclpy creates a participant)."""
    os.environ.update(ros_env(domain))


def _die_with_parent() -> None:
    """In the child before exec: SIGTERM when the launching process dies (even by SIGKILL),
    so a killed bring-up never leaves orphan nodes (PR_SET_PDEATHSIG survives the exec)."""
    try:
        libc = ctypes.CDLL('libc.so.6', use_errno=True)
        libc.prctl(1, signal.SIGTERM, 0, 0, 0)   # PR_SET_PDEATHSIG = 1
    except OSError:  # pragma: no cover - not Linux
        pass


#: Nice value of a (re)started node's start-up with ``NodeProcess.start(boost=True)``.
STARTUP_NICE = sched.STARTUP_NICE


def _boosted_start(nice: int) -> None:
    """In the child: PDEATHSIG, then the start-up boost (:mod:`fd_common.sched`)."""
    _die_with_parent()
    sched.set_nice(nice)


def cpu_seconds(pid: int) -> float:
    """User + system CPU time [s] a process has used so far (``/proc``), NaN if it is gone."""
    try:
        with open(f'/proc/{pid}/stat') as f:
            parts = f.read().rsplit(')', 1)[1].split()
        return (int(parts[11]) + int(parts[12])) / os.sysconf('SC_CLK_TCK')
    except (OSError, IndexError, ValueError):
        return float('nan')


def install_sigterm_as_interrupt() -> None:
    """Let SIGTERM unwind like Ctrl-C, so ``finally`` blocks stop the nodes."""
    def handler(signum, frame):  # noqa: ARG001
        raise KeyboardInterrupt
    signal.signal(signal.SIGTERM, handler)


class NodeProcess:
    """One node executable as its own process (process group), logs to ``log_dir``."""

    def __init__(self, name: str, pkg: str, exe: str, ros_args: list[str] | None = None, *,
                 env: dict[str, str] | None = None, log_dir: Path | None = None,
                 extra_args: list[str] | None = None) -> None:
        self.name = name
        self.cmd = [str(executable(pkg, exe))] + list(extra_args or [])
        if ros_args:
            self.cmd += ['--ros-args'] + list(ros_args)
        self.env = env or ros_env()
        self.log_dir = Path(log_dir) if log_dir else None
        self.proc: subprocess.Popen | None = None
        self._log = None

    def start(self, boost: bool = False) -> NodeProcess:
        """Start the process. ``boost``: its start-up (interpreter, imports, compiled
        kernels, node creation: about 1 s of CPU) runs at :data:`STARTUP_NICE`, so that a
        node restarted into a running graph that keeps the cores busy is up in about that
        time (measured: 0.95 s against 5.9 s for the imports alone) and not in several
        seconds; the node returns to the normal priority itself once it is up."""
        env = self.env
        pre = _die_with_parent
        if boost:
            env = sched.boost_env(env)
            pre = functools.partial(_boosted_start, STARTUP_NICE)
        if self.log_dir is not None:
            self.log_dir.mkdir(parents=True, exist_ok=True)
            self._log = open(self.log_dir / f'{self.name.strip("/").replace("/", "_")}.log',
                             'wb')
            out = self._log
        else:
            out = subprocess.DEVNULL
        self.proc = subprocess.Popen(self.cmd, env=env, stdout=out, stderr=subprocess.STDOUT,
                                     stdin=subprocess.DEVNULL, start_new_session=True,
                                     preexec_fn=pre)
        return self

    @property
    def pid(self) -> int | None:
        return self.proc.pid if self.proc else None

    def poll(self) -> int | None:
        return None if self.proc is None else self.proc.poll()

    def alive(self) -> bool:
        return self.proc is not None and self.proc.poll() is None

    def signal(self, sig: int) -> None:
        if self.alive():
            try:
                os.killpg(self.proc.pid, sig)
            except ProcessLookupError:
                pass

    def stop(self, timeout: float = 10.0) -> int | None:
        """SIGINT, then SIGTERM, then SIGKILL; returns the exit code."""
        if self.proc is None:
            return None
        for sig, wait in ((signal.SIGINT, timeout), (signal.SIGTERM, 3.0),
                          (signal.SIGKILL, 3.0)):
            if self.proc.poll() is not None:
                break
            self.signal(sig)
            try:
                self.proc.wait(wait)
            except subprocess.TimeoutExpired:
                continue
        # the process group may still hold children (the bootstrap re-exec keeps the pid)
        try:
            os.killpg(self.proc.pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass
        if self._log is not None:
            self._log.close()
            self._log = None
        return self.proc.returncode

    def log_text(self) -> str:
        if self.log_dir is None:
            return ''
        p = self.log_dir / f'{self.name.strip("/").replace("/", "_")}.log'
        try:
            return p.read_text(errors='replace')
        except OSError:
            return ''

    def last_error(self) -> str:
        """The most telling line of the log (an 'error:' line, else the last line)."""
        lines = [ln for ln in self.log_text().splitlines() if ln.strip()]
        for ln in reversed(lines):
            if 'error' in ln.lower():
                return ln.strip()
        return lines[-1].strip() if lines else ''
