"""Parallel sweeps of batch-engine runs (no rclpy), locally or on a Dask cluster.

A sweep is a list of :class:`Job` (scenario, variant, parameter overrides, duration, and
an optional reduction applied in the worker so that only small results travel back).
:func:`run_jobs` runs them with a plain-text progress bar on stderr and returns the
results in input order. Backends (``backend=``, or the environment variable
``FD_SWEEP_BACKEND``):

``dask`` (the default for more than one job process)
    The jobs are submitted to a ``distributed`` client: a ``LocalCluster`` on this machine
    (``jobs_n`` worker processes, one thread each, scheduler bound to 127.0.0.1, no
    dashboard; started on first use and kept for the rest of the process), or, with
    ``scheduler='tcp://HOST:8786'`` (``fdsim study --scheduler``), an existing cluster. The
    bar ticks as the futures complete.
``processes``
    A ``multiprocessing`` pool with the ``spawn`` start method (safe from any caller,
    threads included).
``serial``
    In this process (what ``jobs_n=1`` does without a scheduler).

Every backend runs :func:`run_job` on the same picklable :class:`Job`, so the results are
the same bit for bit (``test_sweep_dask.py``).

>>> from fd_bringup.batch.sweep import Job, run_jobs
>>> jobs = [Job('quarter_car_random_50', v, duration=4.0, reduce='fd_bringup.batch.sweep:rms_of')
...         for v in ('passive', 'default')]
>>> results = run_jobs(jobs, jobs_n=2)          # doctest: +SKIP

Running on a cluster
--------------------
Start a scheduler and workers (``dask scheduler``; ``dask worker tcp://HOST:8786
--nthreads 1`` on each machine, with the same numpy/scipy/numba as the client and this
workspace importable: ``eval "$(ros2_ws/fdsim env)"`` before starting the worker sets
``PYTHONPATH``) and pass the address::

    ros2_ws/fdsim study monte-carlo --scheduler tcp://HOST:8786 --n 1000

Workers import the reductions by name (``'module:function'`` or a module-level function),
so they need the same version of the workspace as the client. Local workers inherit this
process's environment (``PYTHONPATH`` of ``fdsim env``) and ``sys.path``. Give each job a
``reduce`` so that workers return metrics, not whole time histories. Start-up and
connection waits are capped generously (:data:`DASK_TIMEOUT`), as a loaded machine can take
long to start worker processes.
"""

from __future__ import annotations

import atexit
import importlib
import logging
import multiprocessing as mp
import os
import sys
import threading
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, TextIO

from fd_bringup.batch import engine as batch

__all__ = ['Job', 'run_job', 'run_jobs', 'map_parallel', 'Progress', 'default_jobs', 'rms_of',
           'BACKENDS', 'DASK_TIMEOUT', 'dask_client', 'close_clusters']

#: Sweep backends (see the module docstring).
BACKENDS = ('dask', 'processes', 'serial')
#: Cap of every Dask start-up and connection wait [s]: worker processes starting, the client
#: connecting to a scheduler, comm timeouts. Generous on purpose: on a loaded 2-core machine
#: starting two workers that import numpy, scipy and numba can take tens of seconds.
DASK_TIMEOUT = 300.0


@dataclass
class Job:
    """One batch run of a sweep (picklable).

    Attributes
    ----------
    scenario : str or Scenario
        Shipped scenario name / YAML path, or a resolved scenario (then ``variant``,
        ``overrides``, ``duration`` and ``seed`` must be left empty).
    variant : str, optional
    overrides : mapping, optional
        ``{section: {param: value}}`` as :func:`fd_bringup.batch.engine.load`.
    duration : float, optional
        Simulated time [s].
    seed : int, optional
    sim : mapping
        Keyword arguments of :func:`fd_bringup.batch.engine.simulate` (``record_every``,
        ``faults``, ``all_drives``, ``supply``).
    reduce : str or callable, optional
        ``'module:function'`` (or a module-level function) called in the worker as
        ``reduce(run, **reduce_args)``; its return value is the job's result. Without it
        the whole run dict is returned.
    reduce_args : mapping
    label : str
        Free text for the caller.
    """

    scenario: Any
    variant: str | None = None
    overrides: Mapping[str, Mapping[str, Any]] | None = None
    duration: float | None = None
    seed: int | None = None
    sim: Mapping[str, Any] = field(default_factory=dict)
    reduce: str | Callable[..., Any] | None = None
    reduce_args: Mapping[str, Any] = field(default_factory=dict)
    label: str = ''

    def scenario_obj(self) -> Any:
        """The resolved scenario of this job."""
        if isinstance(self.scenario, str):
            return batch.load(self.scenario, self.variant, self.overrides,
                              duration=self.duration, seed=self.seed)
        if self.overrides:
            raise batch.BatchError('Job: overrides need a scenario name, not a Scenario')
        return self.scenario


def _resolve(fn: str | Callable[..., Any]) -> Callable[..., Any]:
    if callable(fn):
        return fn
    mod, _, name = str(fn).partition(':')
    if not name:
        raise batch.BatchError(f'reduce: {fn!r} is not "module:function"')
    return getattr(importlib.import_module(mod), name)


def run_job(job: Job) -> Any:
    """Run one job in this process and return its (reduced) result."""
    scn = job.scenario_obj()
    kw = dict(job.sim)
    if not isinstance(job.scenario, str) and job.duration is not None:
        kw.setdefault('duration', job.duration)
    run = batch.simulate(scn, **kw)
    if job.reduce is None:
        return run
    return _resolve(job.reduce)(run, **dict(job.reduce_args))


def rms_of(run: Mapping[str, Any], t_start: float = 0.0) -> dict[str, float]:
    """A ready-made reduction: :func:`fd_bringup.batch.engine.rms_summary`."""
    return batch.rms_summary(run, t_start)


def default_jobs() -> int:
    """Worker processes by default: the CPUs this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


class Progress:
    """Plain-text progress bar on a stream (stderr by default), redrawn at most 5 times a
    second; silent when ``enabled`` is false."""

    def __init__(self, total: int, label: str = 'sweep', stream: TextIO | None = None,
                 enabled: bool = True, width: int = 30) -> None:
        self.total = max(0, int(total))
        self.label = label
        self.stream = sys.stderr if stream is None else stream
        self.enabled = enabled and self.total > 0
        self.width = width
        self.done = 0
        self.t0 = time.monotonic()
        self._last = 0.0

    def update(self, n: int = 1) -> None:
        self.done += n
        now = time.monotonic()
        if self.enabled and (now - self._last >= 0.2 or self.done >= self.total):
            self._last = now
            frac = self.done / self.total
            bar = '#' * int(round(frac * self.width))
            el = now - self.t0
            eta = el / frac - el if frac > 0 else 0.0
            self.stream.write(f'\r{self.label} [{bar:<{self.width}}] {self.done}/{self.total}'
                              f' {el:5.1f} s (eta {eta:4.0f} s)')
            if self.done >= self.total:
                self.stream.write('\n')
            self.stream.flush()


def run_jobs(jobs: Sequence[Job] | Iterable[Job], jobs_n: int | None = None, *,
             progress: bool = True, label: str = 'sweep',
             stream: TextIO | None = None, backend: str | None = None,
             scheduler: str | None = None) -> list[Any]:
    """Run jobs in parallel; results in input order.

    Parameters
    ----------
    jobs : sequence of Job
    jobs_n : int, optional
        Worker processes (default: all CPUs available, see :func:`default_jobs`); 1 runs
        in this process (unless ``scheduler`` is given). Ignored with ``scheduler``: the
        cluster's workers run the jobs.
    progress : bool
        Show the progress bar on ``stream`` (default stderr).
    label : str
        Text in front of the bar.
    backend : {'dask', 'processes', 'serial'}, optional
        Default ``FD_SWEEP_BACKEND`` or else ``'dask'`` (``'serial'`` for one process).
    scheduler : str, optional
        Address of an existing Dask scheduler (``tcp://HOST:8786``); implies ``'dask'``.

    Returns
    -------
    list
        ``run_job(job)`` of every job, in the order of ``jobs``. An exception in a job is
        raised here (the jobs not yet run are cancelled).
    """
    return map_parallel(run_job, list(jobs), jobs_n, progress=progress, label=label,
                        stream=stream, backend=backend, scheduler=scheduler)


def map_parallel(fn: Callable[[Any], Any], items: Sequence[Any], jobs_n: int | None = None,
                 *, progress: bool = True, label: str = 'sweep',
                 stream: TextIO | None = None, backend: str | None = None,
                 scheduler: str | None = None) -> list[Any]:
    """``[fn(x) for x in items]`` on the chosen backend (``fn`` a module-level function and
    ``items`` picklable); results in input order, progress bar on ``stream``.

    Parameters and backends as :func:`run_jobs`.
    """
    items = list(items)
    n_req = default_jobs() if jobs_n is None else max(1, int(jobs_n))
    n = min(n_req, max(1, len(items)))
    kind = _backend(backend, scheduler, n)
    bar = Progress(len(items), label, stream, progress)
    if not items:
        return []
    if kind in ('dask', 'processes') and scheduler is None and not _spawn_can_import_main():
        print('sweep: the main program is not an importable file (stdin / -c): running '
              'serially (spawned workers could not re-import it)', file=sys.stderr)
        kind = 'serial'
    if kind == 'serial':
        out = []
        for x in items:
            out.append(fn(x))
            bar.update()
        return out
    if kind == 'dask':
        # the cluster of the requested size (re-used by the next sweep), even if this one
        # has fewer items
        return _map_dask(fn, items, n_req, scheduler, bar)
    ctx = mp.get_context('spawn')
    results: list[Any] = [None] * len(items)
    with ctx.Pool(processes=n) as pool:
        for i, res in pool.imap_unordered(_indexed, [(fn, i, x) for i, x in enumerate(items)],
                                          chunksize=1):
            results[i] = res
            bar.update()
    return results


def _backend(backend: str | None, scheduler: str | None, n: int) -> str:
    """The backend a sweep of ``n`` processes runs on."""
    if scheduler:
        if backend not in (None, 'dask'):
            raise batch.BatchError(f'sweep: a scheduler address needs the dask backend, not '
                                   f'{backend!r}')
        return 'dask'
    kind = backend or os.environ.get('FD_SWEEP_BACKEND', '').strip() or 'dask'
    if kind not in BACKENDS:
        raise batch.BatchError(f'sweep: unknown backend {kind!r} (backends: '
                               f'{", ".join(BACKENDS)})')
    return 'serial' if n == 1 else kind


def _spawn_can_import_main() -> bool:
    """True if spawned workers can prepare this program's ``__main__`` (a module run with
    ``-m``, a script file, or an interactive session without a file)."""
    main = sys.modules.get('__main__')
    if main is None or getattr(getattr(main, '__spec__', None), 'name', None):
        return True
    path = getattr(main, '__file__', None)
    return path is None or os.path.isfile(path)


def _indexed(item: tuple[Callable[[Any], Any], int, Any]) -> tuple[int, Any]:
    fn, i, x = item
    return i, fn(x)


# ------------------------------------------------------------------------------ Dask
_LOCK = threading.Lock()
#: key -> (client, cluster or None): one client per local cluster size / scheduler address
_CLIENTS: dict[tuple[str, Any], tuple[Any, Any]] = {}


def _dask_config() -> dict[str, Any]:
    t = f'{DASK_TIMEOUT:g}s'
    return {'distributed.comm.timeouts.connect': t, 'distributed.comm.timeouts.tcp': t}


def dask_client(jobs_n: int | None = None, scheduler: str | None = None) -> Any:
    """The ``distributed.Client`` a sweep submits to (created on first use, then re-used).

    Parameters
    ----------
    jobs_n : int, optional
        Worker processes of the local cluster (default :func:`default_jobs`).
    scheduler : str, optional
        Address of an existing scheduler; then no local cluster is started.

    Returns
    -------
    distributed.Client
        Not the default client of the process (``set_as_default=False``); closed, with its
        local cluster, by :func:`close_clusters` (also at interpreter exit).
    """
    import dask  # noqa: PLC0415 (dask: about 1 s to import, only the Dask runner needs it)
    from distributed import (  # noqa: PLC0415 (as dask)
        Client,
        LocalCluster,
    )
    key: tuple[str, Any] = (('scheduler', scheduler) if scheduler else
                            ('local', default_jobs() if jobs_n is None else max(1, int(jobs_n))))
    with _LOCK:
        hit = _CLIENTS.get(key)
        if hit is not None and hit[0].status == 'running':
            return hit[0]
        if hit is not None:
            _close(*hit)
        if not _CLIENTS:
            # registered after distributed's own exit handlers, so it runs before them
            atexit.unregister(close_clusters)
            atexit.register(close_clusters)
        # process-wide, so that the comms opened later (and the workers, which get the
        # client's configuration) keep the generous caps too
        dask.config.set(_dask_config())
        if scheduler:
            cluster = None
            client = Client(scheduler, timeout=DASK_TIMEOUT, set_as_default=False)
        else:
            cluster = LocalCluster(
                n_workers=key[1], threads_per_worker=1, processes=True, host='127.0.0.1',
                scheduler_port=0, dashboard_address=None, silence_logs=logging.ERROR,
                death_timeout=DASK_TIMEOUT,
                # no dashboard; the scheduler's plain HTTP endpoints (health, metrics) on a
                # free loopback port instead of 8787
                scheduler_kwargs={'dashboard_address': '127.0.0.1:0'})
            try:
                client = Client(cluster, timeout=DASK_TIMEOUT, set_as_default=False)
                client.wait_for_workers(key[1], timeout=DASK_TIMEOUT)
            except BaseException:
                cluster.close(timeout=60)
                raise
        _CLIENTS[key] = (client, cluster)
        return client


def close_clusters() -> None:
    """Close every client of :func:`dask_client` and the local clusters it started (an
    external scheduler and its workers keep running)."""
    with _LOCK:
        items = list(_CLIENTS.values())
        _CLIENTS.clear()
    for client, cluster in items:
        _close(client, cluster)


def _close(client: Any, cluster: Any) -> None:
    try:
        client.close(timeout=30)
    except Exception:  # noqa: BLE001 - best effort (also at shutdown)
        pass
    if cluster is not None:
        try:
            cluster.close(timeout=60)
        except Exception:  # noqa: BLE001 - best effort (also at shutdown)
            pass


def _map_dask(fn: Callable[[Any], Any], items: list[Any], n: int, scheduler: str | None,
              bar: Progress) -> list[Any]:
    from distributed import as_completed  # noqa: PLC0415 (as dask: only this runner)
    bar.update(0)      # the empty bar while the cluster starts (tens of seconds when loaded)
    client = dask_client(n, scheduler)
    futures = client.map(fn, items, pure=False)
    index = {f.key: i for i, f in enumerate(futures)}
    results: list[Any] = [None] * len(items)
    try:
        for fut in as_completed(futures, loop=client.loop):
            results[index[fut.key]] = fut.result()
            bar.update()
    except BaseException:
        client.cancel(futures)
        raise
    return results
