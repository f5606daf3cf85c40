"""The node table a launch file starts: the same graph as ``fdsim run`` (no launch imports).

:func:`launch_nodes` resolves a scenario exactly as :func:`fd_bringup.graph.run_graph` does
(:func:`fd_bringup.graph.describe`) and returns one entry per process, which
``launch/fd_graph.launch.py`` turns into ``launch_ros`` actions.
"""

from __future__ import annotations

import json
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from fd_bringup.graph import describe
from fd_bringup.registry import MASTER_FQN
from fd_bringup.scenario import ScenarioError, load_scenario, nest

MODES = ('lockstep', 'realtime')
PROCESS_MODELS = ('per-node', 'composed')


@dataclass
class LaunchEntry:
    """One process: ``ros2 run pkg exe`` with ``name``/``namespace`` and its parameters
    (nested as in a parameter file); ``arguments`` are plain command-line arguments."""
    pkg: str
    exe: str
    name: str
    namespace: str
    parameters: dict[str, Any] = field(default_factory=dict)
    arguments: list[str] = field(default_factory=list)
    ends_run: bool = False     # the run is over when this process exits


def launch_nodes(scenario: str, *, variant: str = '', mode: str = 'lockstep',
                 process_model: str = 'per-node', duration: float | None = None,
                 bag: str = '', work_dir: str | None = None) -> list[LaunchEntry]:
    """Processes of the graph of ``scenario`` (name or YAML path). ``bag``: record into this
    folder (empty: no recorder). ``work_dir``: where the composed process's graph description
    goes (default: a new temporary folder)."""
    if mode not in MODES:
        raise ScenarioError(f'mode: {mode!r} is not one of {", ".join(MODES)}')
    if process_model not in PROCESS_MODELS:
        raise ScenarioError(f'process_model: {process_model!r} is not one of '
                            f'{", ".join(PROCESS_MODELS)}')
    scn = load_scenario(scenario, variant=variant or None, duration=duration, mode=mode)
    record = {'output': bag} if bag else None
    graph = describe(scn, mode=mode, record=record)
    if process_model == 'composed':
        d = Path(work_dir or tempfile.mkdtemp(prefix='fd_launch_'))
        d.mkdir(parents=True, exist_ok=True)
        path = d / 'graph.json'
        path.write_text(json.dumps(graph, indent=1, default=list))
        return [LaunchEntry('fd_bringup', 'composed', 'composed', '/',
                            arguments=['--graph-json', str(path)], ends_run=True)]
    out = []
    for fqn, spec in graph['nodes'].items():
        ns, _, name = fqn.rpartition('/')
        params = {k: list(v) if isinstance(v, tuple) else v for k, v in spec['params'].items()}
        out.append(LaunchEntry(spec['pkg'], spec['exe'], name, ns or '/', nest(params),
                               ends_run=fqn == MASTER_FQN))
    # the master last: it waits for the others anyway, and starts the clock
    return sorted(out, key=lambda e: e.ends_run)
