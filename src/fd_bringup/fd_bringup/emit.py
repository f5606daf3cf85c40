"""``fdsim run --emit DIR``: the graph of a scenario as parameter files and ``ros2 run`` lines.

What :func:`fd_bringup.graph.run_graph` would start, written out for a user who starts the
nodes by hand or from another tool: one rcl parameter file per node, keyed by the node's
fully qualified name (rcl applies it to that node only), and ``run_graph.sh``, which starts
every node with ``ros2 run`` (or, where the ``ros2`` CLI is not installed, the same
executable from the ament prefix path), waits for the run to end and stops them all.
"""

from __future__ import annotations

import shlex
from pathlib import Path
from typing import Any

import yaml

from fd_bringup.graph import describe
from fd_bringup.registry import MASTER_FQN
from fd_bringup.scenario import Scenario, nest

_HEAD = '''#!/usr/bin/env bash
# The fd graph of scenario {name} ({variant}), {mode}, {duration:g} s, one process per node.
# Written by `fdsim run --emit`; start it in a shell where the workspace is sourced
# (e.g. eval "$(ros2_ws/fdsim env)"). Ctrl-C stops every node.
set -u
HERE="$(cd "$(dirname "${{BASH_SOURCE[0]}}")" && pwd)"
pids=()
run() {{   # ros2 run PKG EXE ARGS...; the same executable from AMENT_PREFIX_PATH without the CLI
  local pkg=$1 exe=$2; shift 2
  if command -v ros2 >/dev/null 2>&1; then ros2 run "$pkg" "$exe" "$@" & pids+=($!); return; fi
  local p
  for p in ${{AMENT_PREFIX_PATH//:/ }}; do
    if [ -x "$p/lib/$pkg/$exe" ]; then "$p/lib/$pkg/$exe" "$@" & pids+=($!); return; fi
  done
  echo "run_graph.sh: $pkg/$exe not found (is the workspace sourced?)" >&2; stop; exit 1
}}
stop() {{   # SIGINT to every node; a node still running after 10 s gets SIGTERM, then SIGKILL
  local p t
  for p in "${{pids[@]}}"; do kill -INT "$p" 2>/dev/null; done
  for sig in TERM KILL; do
    for t in $(seq 100); do [ -z "$(jobs -pr)" ] && break; sleep 0.1; done
    [ -z "$(jobs -pr)" ] && break
    for p in $(jobs -pr); do
      echo "run_graph.sh: process $p did not stop; sending SIG$sig" >&2; kill -$sig "$p" 2>/dev/null
    done
  done
  wait
}}
trap 'stop; exit 130' INT TERM
'''


def _node_line(fqn: str, spec: dict[str, Any], param_file: str) -> str:
    ns, _, name = fqn.rpartition('/')
    args = ['--ros-args', '--params-file', f'"$HERE/{param_file}"', '-r', f'__node:={name}']
    if ns:
        args += ['-r', f'__ns:={ns}']
    return f'run {spec["pkg"]} {spec["exe"]} ' + ' '.join(args)


def emit_graph(scn: Scenario, out_dir: Path, *, mode: str = 'lockstep',
               record: dict[str, Any] | None = None) -> Path:
    """Write the parameter files and ``run_graph.sh`` of ``scn`` into ``out_dir``; returns
    the script's path. ``record``: recorder parameters (``{}``: record to ``out_dir/bag``),
    None for no recorder."""
    out_dir = Path(out_dir)
    (out_dir / 'params').mkdir(parents=True, exist_ok=True)
    rec = None
    if record is not None:
        rec = {'output': str((out_dir / 'bag').resolve()), **record}
    graph = describe(scn, mode=mode, record=rec)
    order = [f for f in graph['nodes'] if f != MASTER_FQN]
    lines = [_HEAD.format(name=scn.name, variant=scn.variant, mode=mode,
                          duration=scn.duration)]
    for fqn in order + ([MASTER_FQN] if MASTER_FQN in graph['nodes'] else []):
        spec = graph['nodes'][fqn]
        rel = 'params/' + fqn.strip('/').replace('/', '_') + '.yaml'
        params = {k: list(v) if isinstance(v, tuple) else v for k, v in spec['params'].items()}
        (out_dir / rel).write_text(yaml.safe_dump({fqn: {'ros__parameters': nest(params)}}))
        if fqn == MASTER_FQN:
            lines.append(_node_line(fqn, spec, rel) + '\nmaster=${pids[-1]}')
        else:
            lines.append(_node_line(fqn, spec, rel))
    if mode == 'lockstep':
        lines.append('wait "$master"; code=$?   # the master ends the run after its duration\n'
                     'stop\nexit $code')
    else:
        lines.append(f'sleep {shlex.quote(f"{scn.duration:g}")}\nstop\nexit 0')
    script = out_dir / 'run_graph.sh'
    script.write_text('\n'.join(lines) + '\n')
    script.chmod(0o755)
    return script
