"""The start-up handshake between a node process and its bring-up (no rclpy).

A bring-up that sets ``FD_READY_DIR`` learns that a node is up (its entities created, its
DDS ports checked) from an empty file the node writes there (:func:`mark_ready`). Start-up
takes one second on a quiet machine and many on a loaded one: the bring-up waits for the
files as long as the starting processes make progress (use CPU), and counts a realtime run's
duration from the moment every node is up.
"""

from __future__ import annotations

import json
import os
import sys

#: environment variable naming the folder in which a started node marks itself up
READY_DIR_ENV = 'FD_READY_DIR'


def ready_file(ready_dir: str | os.PathLike, name: str) -> str:
    """The file that marks node (or process) ``name`` up in ``ready_dir``."""
    return os.path.join(ready_dir, name.strip('/').replace('/', '_') + '.ready')


def mark_ready(name: str) -> None:
    """Mark ``name`` up: an empty file in ``$FD_READY_DIR`` when that is set."""
    d = os.environ.get(READY_DIR_ENV)
    if d:
        try:
            open(ready_file(d, name), 'w').close()
        except OSError as e:  # pragma: no cover - the bring-up then waits and says so
            print(f'warning: {name}: cannot mark the node up in {d}: {e}', file=sys.stderr)


PROGRESS_FILE = 'progress'


def write_progress(sim_time: float, duration: float) -> None:
    """Tell the bring-up how far a run is (the lockstep master, once a second): simulated
    seconds done and to do, in ``$FD_READY_DIR/progress``."""
    d = os.environ.get(READY_DIR_ENV)
    if not d:
        return
    try:
        _replace(d, PROGRESS_FILE, f'{sim_time:.6f} {duration:.6f}\n')
    except OSError:  # pragma: no cover - progress is a courtesy
        pass


def _replace(d: str, name: str, text: str) -> None:
    """Write ``d/name`` atomically (a reader sees the old or the new file, never half)."""
    tmp = os.path.join(d, name + '.tmp')
    with open(tmp, 'w') as f:
        f.write(text)
    os.replace(tmp, os.path.join(d, name))


def read_progress(ready_dir: str | os.PathLike) -> tuple[float, float] | None:
    """``(sim_time, duration)`` last written by :func:`write_progress`, else None."""
    try:
        with open(os.path.join(ready_dir, PROGRESS_FILE)) as f:
            a, b = f.read().split()
        return float(a), float(b)
    except (OSError, ValueError):
        return None


RESULT_FILE = 'result.json'


def write_result(result: dict) -> None:
    """The lockstep master's summary when a run is done (steps, simulated and wall seconds
    from t_0 to the last step, its own CPU seconds), in ``$FD_READY_DIR/result.json``, so
    the bring-up reads the figures instead of parsing a log line."""
    d = os.environ.get(READY_DIR_ENV)
    if not d:
        return
    try:
        _replace(d, RESULT_FILE, json.dumps(result))
    except OSError as e:  # pragma: no cover - the run itself is complete
        print(f'warning: cannot write the run summary in {d}: {e}', file=sys.stderr)


def read_result(ready_dir: str | os.PathLike) -> dict | None:
    """What :func:`write_result` wrote, else None."""
    try:
        with open(os.path.join(ready_dir, RESULT_FILE)) as f:
            out = json.load(f)
        return out if isinstance(out, dict) else None
    except (OSError, ValueError):
        return None
