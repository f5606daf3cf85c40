"""Parallel sweeps of batch-engine runs (no rclpy).

A sweep is a list of :class:`Job` (scenario, variant, parameter overrides, duration, and
an optional reduction applied in the worker so that only small results travel back).
:func:`run_jobs` runs them on a ``multiprocessing`` pool (``spawn`` start method, so it is
safe from any caller, threads included) with a plain-text progress bar on stderr and
returns the results in input order; ``jobs=1`` runs in-process.

>>> from fd_bringup.sweep import Job, run_jobs
>>> jobs = [Job('quarter_car_random_50', v, duration=4.0, reduce='fd_bringup.sweep:rms_of')
...         for v in ('passive', 'default')]
>>> results = run_jobs(jobs, jobs_n=2)          # doctest: +SKIP

Scaling past one machine (Dask or Ray)
--------------------------------------
:func:`run_job` is a plain module-level function of one picklable :class:`Job`, so a
cluster scheduler can run the same jobs unchanged. With ``dask.distributed`` (not a
dependency of this project; install it on the client and the workers, together with this
workspace on every worker's ``PYTHONPATH``)::

    from dask.distributed import Client, progress
    from fd_bringup.sweep import Job, run_job

    client = Client('tcp://scheduler:8786')       # or Client() for a local cluster
    futures = client.map(run_job, jobs, pure=False)
    progress(futures)
    results = client.gather(futures)              # same order as ``jobs``

With Ray the equivalent is ``ray.get([ray.remote(run_job).remote(j) for j in jobs])``.
Give each job a ``reduce`` so that workers return metrics, not whole time histories.
"""

from __future__ import annotations

import importlib
import multiprocessing as mp
import os
import sys
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, TextIO

from fd_bringup import batch

__all__ = ['Job', 'run_job', 'run_jobs', 'map_parallel', 'Progress', 'default_jobs', 'rms_of']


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
        ``{section: {param: value}}`` as :func:`fd_bringup.batch.load`.
    duration : float, optional
        Simulated time [s].
    seed : int, optional
    sim : mapping
        Keyword arguments of :func:`fd_bringup.batch.simulate` (``record_every``,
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
    """A ready-made reduction: :func:`fd_bringup.batch.rms_summary`."""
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
             stream: TextIO | None = None) -> list[Any]:
    """Run jobs in parallel; results in input order.

    Parameters
    ----------
    jobs : sequence of Job
    jobs_n : int, optional
        Worker processes (default: all CPUs available, see :func:`default_jobs`); 1 runs
        in this process.
    progress : bool
        Show the progress bar on ``stream`` (default stderr).
    label : str
        Text in front of the bar.

    Returns
    -------
    list
        ``run_job(job)`` of every job, in the order of ``jobs``. An exception in a job is
        raised here (the pool is stopped).
    """
    return map_parallel(run_job, list(jobs), jobs_n, progress=progress, label=label,
                        stream=stream)


def map_parallel(fn: Callable[[Any], Any], items: Sequence[Any], jobs_n: int | None = None,
                 *, progress: bool = True, label: str = 'sweep',
                 stream: TextIO | None = None) -> list[Any]:
    """``[fn(x) for x in items]`` on a spawn pool (``fn`` must be a module-level function
    and ``items`` picklable); results in input order, progress bar on ``stream``."""
    items = list(items)
    n = default_jobs() if jobs_n is None else max(1, int(jobs_n))
    n = min(n, max(1, len(items)))
    bar = Progress(len(items), label, stream, progress)
    if n > 1 and not _spawn_can_import_main():
        print('sweep: the main program is not an importable file (stdin / -c): running '
              'serially (spawned workers could not re-import it)', file=sys.stderr)
        n = 1
    if n == 1:
        out = []
        for x in items:
            out.append(fn(x))
            bar.update()
        return out
    ctx = mp.get_context('spawn')
    results: list[Any] = [None] * len(items)
    with ctx.Pool(processes=n) as pool:
        for i, res in pool.imap_unordered(_indexed, [(fn, i, x) for i, x in enumerate(items)],
                                          chunksize=1):
            results[i] = res
            bar.update()
    return results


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
