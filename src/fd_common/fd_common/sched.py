"""Process priority of a node's start-up (no rclpy): the start-up boost of a restarted node,
and the heap frozen once a node is up (:func:`freeze_startup_heap`).

A launcher that restarts a node into a running graph (``fd_bringup.procs.NodeProcess.start``
with ``boost=True``) gives the new process a higher priority for its start-up, and the node
drops it once it is up (:func:`end_startup_boost`, called by ``fd_common.main.run_node``).

Every node runs in a session of its own, and with the kernel's autogroup scheduling
(``/proc/sys/kernel/sched_autogroup_enabled``) a session competes with the others as one
group whatever its threads' nice values; so the priority is set on both: the process's
autogroup and its threads (the latter for kernels without autogroup). Lowering a nice value
needs CAP_SYS_NICE (without it the start-up runs unboosted); raising one is always permitted.
"""

from __future__ import annotations

import gc
import os

#: Nice value of a boosted start-up.
STARTUP_NICE = -10

#: Environment variable through which a boosted node learns the priority to return to:
#: ``<thread nice>,<autogroup nice>``.
ENV = 'FD_STARTUP_NICE'


def set_nice(value: int, all_threads: bool = False) -> None:
    """Nice value of this process's autogroup and of this thread (or of every thread)."""
    try:
        with open('/proc/self/autogroup', 'w') as f:
            f.write(str(value))
    except OSError:
        pass
    tids = [0]
    if all_threads:
        try:
            tids = [int(t) for t in os.listdir('/proc/self/task')]
        except OSError:
            pass
    for tid in tids:
        try:
            os.setpriority(os.PRIO_PROCESS, tid, value)
        except OSError:
            pass


def boost_env(env: dict[str, str]) -> dict[str, str]:
    """``env`` plus what a boosted child needs to return to the launcher's thread nice value
    and to nice 0 for its new autogroup (what a session started without the boost has)."""
    return dict(env, **{ENV: f'{os.getpriority(os.PRIO_PROCESS, 0)},0'})


def end_startup_boost() -> None:
    """Drop the start-up boost, if this process was started with one: the autogroup and
    every thread (Linux keeps a nice value per thread, and the DDS threads created during
    the start-up inherited the boost)."""
    value = os.environ.pop(ENV, None)
    if value is None:
        return
    try:
        thread_nice, group_nice = (int(v) for v in value.split(','))
    except ValueError:
        return
    set_nice(group_nice)
    set_nice(thread_nice, all_threads=True)


#: Nice value of a realtime node once it is up: a realtime graph holds its rates against
#: other work on the machine (CPU-bound jobs at nice 0 or above), where permitted.
REALTIME_NICE = -5
#: Environment variable that overrides :data:`REALTIME_NICE` (e.g. 0 to run as any other
#: process).
REALTIME_ENV = 'FD_REALTIME_NICE'


def realtime_priority() -> int | None:
    """Give this process (its autogroup and every thread) the realtime nice value
    (:data:`REALTIME_NICE`, or ``$FD_REALTIME_NICE``); returns the value set, None when it
    was not permitted (no CAP_SYS_NICE) or is 0 (left as it is)."""
    try:
        value = int(os.environ.get(REALTIME_ENV, REALTIME_NICE))
    except ValueError:
        value = REALTIME_NICE
    if value == 0:
        return None
    before = os.getpriority(os.PRIO_PROCESS, 0)
    set_nice(value, all_threads=True)
    return value if os.getpriority(os.PRIO_PROCESS, 0) == value or before == value else None


def freeze_startup_heap() -> None:
    """Move every object alive now (modules, compiled kernels, entities) out of the garbage
    collector's reach (:func:`gc.freeze`), once a node is up.

    A node's heap after start-up is large (rclpy, numpy, numba, scipy) and lives until the
    end; a full collection walks all of it. Measured on the per-node realtime graph: each
    node paused once for 74-237 ms in its first 20 s (the first full collection), longer than
    ``stale_timeout``, so its consumers took its stream for stale. Frozen, a full collection
    walks only what was allocated since.
    """
    gc.collect()
    gc.freeze()
