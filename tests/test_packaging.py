"""Packaging a system install relies on: every package.xml names what its code imports
(``rosdep install`` then leaves nothing missing) and the licence it declares ships."""

from __future__ import annotations

import ast
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
from fd_bringup.procs import REPO

PYTHON_PACKAGES = ('fd_common', 'fd_road', 'fd_plant', 'fd_drive', 'fd_controller', 'fd_bringup')
#: import name -> rosdep key, for the non-ROS libraries the packages use
SYSTEM_KEYS = {'numpy': 'python3-numpy', 'scipy': 'python3-scipy', 'yaml': 'python3-yaml',
               'matplotlib': 'python3-matplotlib', 'numba': 'python3-numba',
               'rosbags': 'python3-rosbags-pip'}
#: imports that are optional tools, each imported inside the function that needs it and
#: reported as missing there (not dependencies of an installed package)
OPTIONAL = {'dask', 'distributed', 'ray', 'launch', 'launch_ros', 'foxglove', 'websockets'}


def _imports(pkg: str) -> set[str]:
    names: set[str] = set()
    for f in (REPO / 'src' / pkg / pkg).rglob('*.py'):
        for node in ast.walk(ast.parse(f.read_text())):
            if isinstance(node, ast.Import):
                names.update(a.name.split('.')[0] for a in node.names)
            elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                names.add(node.module.split('.')[0])
    return names


def _ros_packages() -> set[str]:
    """Every ROS package importable here (an ament resource index entry) or in src/."""
    import os
    out = {p.name for p in (REPO / 'src').iterdir() if (p / 'package.xml').is_file()}
    for prefix in os.environ.get('AMENT_PREFIX_PATH', '').split(':'):
        idx = Path(prefix) / 'share' / 'ament_index' / 'resource_index' / 'packages'
        if idx.is_dir():
            out.update(p.name for p in idx.iterdir())
    return out


@pytest.mark.parametrize('pkg', PYTHON_PACKAGES)
def test_package_xml_names_every_import(pkg):
    root = ET.parse(REPO / 'src' / pkg / 'package.xml').getroot()
    deps = {e.text for tag in ('depend', 'exec_depend') for e in root.iter(tag)}
    ros = _ros_packages()
    need = set()
    for name in _imports(pkg) - {pkg} - OPTIONAL:
        if name in SYSTEM_KEYS:
            need.add(SYSTEM_KEYS[name])
        elif name in ros:
            need.add(name)
    assert not need - deps, f'{pkg}/package.xml misses {sorted(need - deps)}'


def test_the_declared_licence_ships():
    licences = {ET.parse(p).getroot().findtext('license') for p in (REPO / 'src').glob(
        '*/package.xml')}
    assert licences == {'Apache-2.0'}
    text = (REPO / 'LICENSE').read_text()
    assert 'Apache License' in text and 'Version 2.0, January 2004' in text
