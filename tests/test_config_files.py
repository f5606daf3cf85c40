"""Every shipped parameters file loads: the package examples validate against their node's
schema, and each one starts its node as a real process (`--params-file`)."""

from __future__ import annotations

import time
from pathlib import Path

import pytest
import yaml
from fd_bringup.procs import REPO
from fd_bringup.registry import node_specs
from fd_bringup.scenario import flatten
from fd_common.schema import validate_mapping

FILES = sorted((REPO / 'src').glob('fd_*/config/*.yaml'))
KIND = {'fd_road': ('road', 'fd_road', 'road'), 'fd_plant': ('plant', 'fd_plant', 'plant'),
        'fd_drive': ('drive', 'fd_drive', 'drive'),
        'fd_controller': ('controller', 'fd_controller', 'controller')}


def _package(path: Path) -> str:
    return path.parts[len(REPO.parts) + 1]


@pytest.mark.parametrize('path', [f for f in FILES if _package(f) in KIND], ids=lambda p: p.name)
def test_example_validates(path):
    kind = KIND[_package(path)][0]
    data = yaml.safe_load(path.read_text())
    assert data, path
    for _key, sec in data.items():
        params = flatten(sec['ros__parameters'])
        validate_mapping(node_specs(kind), params, strict=True)


@pytest.mark.parametrize('path', [f for f in FILES if _package(f) in KIND], ids=lambda p: p.name)
def test_example_starts_its_node(path, launch):
    _kind, pkg, exe = KIND[_package(path)]
    key = next(iter(yaml.safe_load(path.read_text())))
    name = key.strip('/').split('/')[-1]
    args = ['--params-file', str(path), '-p', 'time_mode:=realtime', '-r', f'__node:={name}']
    p = launch(name, pkg, exe, args)
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline and 'road:' not in p.log_text() and p.alive():
        if any(w in p.log_text() for w in ('plant:', 'drive ', 'controller:')):
            break
        time.sleep(0.2)
    assert p.alive(), p.log_text()[-1000:]
    assert 'Traceback' not in p.log_text()
