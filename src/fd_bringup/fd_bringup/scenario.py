"""Scenarios: one per thesis test, validated before anything starts (no rclpy).

A scenario is two files. ``NAME.params.yaml`` is an rcl parameter file holding the node
sections, keyed as rcl reads them, so that it works as it is with
``--ros-args --params-file``::

    /road:
      ros__parameters: {mode: pseudo_random, speed: 13.889}
    /plant:
      ros__parameters: {model: full_car}
    /**/drive:                # every drive; /rr/drive addresses one corner
      ros__parameters: {mu: 0.4}
    /controller:
      ros__parameters: {law: multivariable}

``NAME.yaml`` holds what is not a node parameter, in its ``fdsim`` section::

    fdsim:
      parameters: NAME.params.yaml   # relative to this file
      description: full car, random road at 50 km/h, multivariable balance logic
      duration: 10.0          # simulated time [s]
      seed: 1
      exchange_rate: 500.0    # plant / drive / road exchange rate [Hz]
      controller_rate: 100.0  # [Hz]
      variants:               # named overrides, keyed like the node sections
        passive:
          /controller: {law: passive}
          /**/drive: {friction_enabled: false}

A node section's key matches node names as rcl's does: a fully qualified name (``/plant``,
``/rr/drive``; a name without the leading slash is in the root namespace), ``*`` for one
name token and ``/**`` for any number of them (``/**`` alone: every node). The more
specific section wins. A key that matches no node of the graph is an error (``drive`` is
the node ``/drive``: every drive is ``/**/drive``). Values are checked against each node's
schema, so a typo or an out-of-range value is an error naming the scenario, the node and
the parameter. A ``--params`` file is an rcl parameter file with the same keys; a scenario
file may also hold node sections itself, beside its ``fdsim`` section.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any

import yaml
from ament_index_python.packages import get_package_share_directory
from fd_common.corners import CORNERS
from fd_common.lockstep import decimation
from fd_common.schema import (
    FdError,
    ParameterError,
    flatten,
    nest,
    specs_of,
    validate_mapping,
)

from fd_bringup.registry import MODEL_NODES, node_specs

#: the rcl parameter file beside a scenario file
PARAMS_SUFFIX = '.params.yaml'



class ScenarioError(FdError):
    """A scenario file is missing, malformed or has invalid values."""


def scenario_dir() -> Path:
    here = Path(__file__).resolve().parent.parent / 'config' / 'scenarios'
    if here.is_dir():
        return here
    try:
        return Path(get_package_share_directory('fd_bringup')) / 'config' / 'scenarios'
    except Exception:  # pragma: no cover
        return here


def list_scenarios() -> list[tuple[str, str, list[str]]]:
    """(name, description, variants) of every shipped scenario."""
    out = []
    for p in sorted(scenario_dir().glob('*.yaml')):
        if p.name.endswith(PARAMS_SUFFIX):
            continue
        try:
            data = _read_yaml(p)
        except ScenarioError as e:
            out.append((p.stem, f'(broken: {e})', []))
            continue
        meta = data.get('fdsim', {}) or {}
        out.append((p.stem, str(meta.get('description', '')),
                    ['default'] + sorted((meta.get('variants') or {}).keys())))
    return out


def _read_yaml(path: Path) -> dict[str, Any]:
    try:
        text = Path(path).read_text()
    except OSError as e:
        raise ScenarioError(f'{path}: cannot read ({e.strerror})') from None
    except UnicodeDecodeError as e:
        raise ScenarioError(f'{path}: malformed YAML (not UTF-8 text: byte {e.start})') from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as e:
        mark = getattr(e, 'problem_mark', None)
        where = f' line {mark.line + 1}' if mark is not None else ''
        why = ' '.join(str(getattr(e, 'problem', None) or e).split())   # one line
        raise ScenarioError(f'{path}:{where} malformed YAML ({why})') from None
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ScenarioError(f'{path}: expected a mapping at the top level')
    return data


def _node_sections(data: dict[str, Any], where: str) -> dict[str, dict[str, Any]]:
    out: dict[str, dict[str, Any]] = {}
    for key, sec in data.items():
        if key == 'fdsim':
            continue
        if not isinstance(sec, dict):
            raise ScenarioError(f'{where}: section {key!r} is not a mapping')
        params = sec.get('ros__parameters', sec)
        if not isinstance(params, dict):
            raise ScenarioError(f'{where}: {key}: ros__parameters is not a mapping')
        out[str(key)] = flatten(params)
    return out




@lru_cache(maxsize=256)
def _key_regex(key: str) -> re.Pattern[str]:
    """rcl's reading of a parameter-file node key: ``/**`` any number of name tokens, ``*``
    one token, a key without a leading slash in the root namespace."""
    k = key if key.startswith('/') else '/' + key
    out = ''
    for part in k.split('/')[1:]:
        if part == '**':
            out += r'(/[^/]+)*'
        else:
            out += '/' + ''.join(r'[^/]+' if ch == '*' else re.escape(ch) for ch in part)
    return re.compile(out + '$')


def _matches(key: str, fqn: str) -> bool:
    return bool(_key_regex(key).match(fqn))


def _specificity(key: str) -> int:
    """Order of the sections applied to one node: ``/**``, then other wildcards, then the
    exact name, each overriding the ones before."""
    if key in ('/**', '**'):
        return 0
    return 1 if '*' in key else 2


def _no_match_hint(key: str) -> str:
    name = key.rsplit('/', 1)[-1]
    every = [f for f in MODEL_NODES if f.rsplit('/', 1)[-1] == name]
    if len(every) > 1 and '*' not in key:
        return f' (rcl reads {key!r} as the node /{key.lstrip("/")}; every {name} is /**/{name})'
    return ''


@dataclass
class Scenario:
    """A resolved scenario: validated parameters per node instance."""

    name: str
    description: str
    duration: float
    seed: int
    exchange_rate: float
    controller_rate: float
    variant: str
    nodes: dict[str, dict[str, Any]] = field(default_factory=dict)
    source: str = ''
    meta: dict[str, Any] = field(default_factory=dict)

    def node_kind(self, fqn: str) -> str:
        return MODEL_NODES[fqn]

    def ros_params_yaml(self, fqn: str) -> str:
        """A ROS 2 parameters file for one node instance (fully qualified key)."""
        return yaml.safe_dump({fqn: {'ros__parameters': nest(self.nodes[fqn])}},
                              sort_keys=True)

    def as_dict(self) -> dict[str, Any]:
        return {'name': self.name, 'variant': self.variant, 'description': self.description,
                'duration': self.duration, 'seed': self.seed,
                'exchange_rate': self.exchange_rate, 'controller_rate': self.controller_rate,
                'source': self.source, 'nodes': {k: _plain(v) for k, v in self.nodes.items()}}


def _plain(values: dict[str, Any]) -> dict[str, Any]:
    return {k: list(v) if isinstance(v, tuple) else v for k, v in values.items()}


def _check_lockstep_consistency(nodes: dict[str, dict[str, Any]], where: str,
                                exchange_rate: float, controller_rate: float) -> None:
    """Refuse settings with which the lockstep barrier would wait for ever."""
    for fqn in ('/road', '/plant', *[f'/{c}/drive' for c in CORNERS]):
        if abs(nodes[fqn]['rate'] - exchange_rate) > 1e-9:
            raise ScenarioError(f'{where}: {fqn}: rate {nodes[fqn]["rate"]} Hz must equal the '
                                f'exchange rate {exchange_rate} Hz')
    ctrl = nodes['/controller']
    if abs(ctrl['rate'] - controller_rate) > 1e-9:
        raise ScenarioError(f'{where}: /controller: rate {ctrl["rate"]} Hz must equal '
                            f'fdsim.controller_rate {controller_rate} Hz')
    for c in CORNERS:
        d = nodes[f'/{c}/drive']
        if abs(d['command_rate'] - controller_rate) > 1e-9:
            raise ScenarioError(f'{where}: /{c}/drive: command_rate {d["command_rate"]} Hz must '
                                f'equal the controller rate {controller_rate} Hz')
    from fd_plant.params import ws_decimation  # noqa: PLC0415 (model package: numba+scipy, +1 s on fdsim run --help)
    try:
        ws_decim = ws_decimation(nodes['/plant'])
    except ParameterError as e:
        raise ScenarioError(f'{where}: /plant {e}') from None
    if decimation(exchange_rate, controller_rate) % ws_decim:
        raise ScenarioError(f'{where}: /plant: ws_publish_rate '
                            f'{nodes["/plant"]["ws_publish_rate"]:g} Hz must give a sample at '
                            f'every controller step ({controller_rate:g} Hz)')
    from fd_controller.params import needs_plant_state, needs_pressure  # noqa: PLC0415 (model package: numba+scipy, +1 s on fdsim run --help)
    law = ctrl['law']
    if needs_plant_state(law, str(ctrl.get('signal_chain', 'project')),
                         str(ctrl.get('velocity_source', 'auto'))) and \
            nodes['/plant']['state_decimation'] != 1:
        raise ScenarioError(f'{where}: law {law} needs plant/state at every step: '
                            '/plant state_decimation must be 1')
    if needs_pressure(law) and any(nodes[f'/{c}/drive']['state_decimation'] != 1
                                   for c in CORNERS):
        raise ScenarioError(f'{where}: law {law} needs the drive pressures at every step: '
                            'drive state_decimation must be 1')


def resolve_path(name_or_path: str) -> Path:
    p = Path(name_or_path)
    if p.suffix in ('.yaml', '.yml') or p.exists():
        return p
    cand = scenario_dir() / f'{name_or_path}.yaml'
    if not cand.exists():
        names = ', '.join(n for n, _, _ in list_scenarios())
        raise ScenarioError(f'unknown scenario {name_or_path!r} (known: {names})')
    return cand


def load_scenario(name_or_path: str, *, variant: str | None = None,
                  params_file: str | None = None, seed: int | None = None,
                  duration: float | None = None, mode: str = 'lockstep',
                  exchange_rate: float | None = None) -> Scenario:
    """Read, merge (file < variant < --params file < command line) and validate."""
    path = resolve_path(name_or_path)
    data = _read_yaml(path)
    meta = data.get('fdsim') or {}
    if not isinstance(meta, dict):
        raise ScenarioError(f'{path}: fdsim section is not a mapping')
    where = path.stem
    layers = []
    if meta.get('parameters'):
        pfile = path.parent / str(meta['parameters'])
        layers.append(_node_sections(_read_yaml(pfile), f'{where} ({pfile.name})'))
    layers.append(_node_sections(data, where))
    variants = meta.get('variants') or {}
    if variant and variant != 'default':
        if variant not in variants:
            raise ScenarioError(f'{where}: unknown variant {variant!r} (known: default, '
                                f'{", ".join(sorted(variants))})')
        layers.append(_node_sections(variants[variant] or {}, f'{where}/{variant}'))
    if params_file:
        layers.append(_node_sections(_read_yaml(Path(params_file)), params_file))
    try:
        exchange_rate = float(exchange_rate if exchange_rate is not None
                              else meta.get('exchange_rate', 500.0))
        controller_rate = float(meta.get('controller_rate', 100.0))
        dur = float(duration if duration is not None else meta.get('duration', 10.0))
        sd = int(seed if seed is not None else meta.get('seed', 1))
    except (TypeError, ValueError) as e:
        raise ScenarioError(f'{where}: fdsim section: {e}') from None
    if not (dur > 0):
        raise ScenarioError(f'{where}: duration must be positive, got {dur}')
    try:
        decimation(exchange_rate, controller_rate, 'controller_rate')
    except ParameterError as e:
        raise ScenarioError(f'{where}: {e}') from None
    for layer in layers:
        for key in layer:
            if not any(_matches(key, fqn) for fqn in MODEL_NODES):
                raise ScenarioError(f'{where}: section {key!r} matches no node '
                                    f'(nodes: {", ".join(MODEL_NODES)}){_no_match_hint(key)}')
    nodes: dict[str, dict[str, Any]] = {}
    drive_values: dict[str, Any] = {}
    for fqn, kind in MODEL_NODES.items():
        specs = node_specs(kind)
        names = {s.name for s in specs}
        merged: dict[str, Any] = {}
        for layer in layers:
            for key in sorted(layer, key=_specificity):
                if _matches(key, fqn):
                    merged.update(layer[key])
        merged['time_mode'] = mode
        merged['exchange_rate'] = exchange_rate
        merged.setdefault('rate', controller_rate if kind == 'controller' else exchange_rate)
        if kind == 'drive':
            merged.setdefault('command_rate', controller_rate)
        if kind == 'plant' and mode == 'lockstep':
            # the controller reads the measured working spaces at its samples only: in
            # lockstep the plant publishes (and reads the sensor) just then
            if not merged.get('ws_publish_rate'):
                merged['ws_publish_rate'] = controller_rate
        if 'seed' in names:
            merged['seed'] = sd
        merged.pop('use_sim_time', None)
        if fqn == '/fl/drive':
            drive_values = dict(merged)
        if kind == 'controller':
            # the inverse static map must use the drives' parameters: mirror the ones the
            # scenario sets for the drives unless the controller section sets them itself
            from fd_drive.core.params import DriveParams  # noqa: PLC0415 (model package: numba+scipy, +1 s on fdsim run --help)
            for s in specs_of(DriveParams):
                if s.name in drive_values:
                    merged.setdefault('drive.' + s.name, drive_values[s.name])
        try:
            nodes[fqn] = validate_mapping(specs, merged, strict=True)
        except ParameterError as e:
            raise ScenarioError(f'{where}: {fqn}: {e}') from None
        try:
            decimation(exchange_rate, nodes[fqn]['rate'], f'{fqn} rate')
        except ParameterError as e:
            raise ScenarioError(f'{where}: {e}') from None
    _check_lockstep_consistency(nodes, where, exchange_rate, controller_rate)
    return Scenario(name=path.stem, description=str(meta.get('description', '')),
                    duration=dur, seed=sd, exchange_rate=exchange_rate,
                    controller_rate=controller_rate, variant=variant or 'default', nodes=nodes,
                    source=str(path), meta={k: v for k, v in meta.items() if k != 'variants'})
