"""Pure core, thin node: no model, analysis or batch module imports rclpy.

The physics, control and signal code (every ``core`` subpackage), the analysis, the batch
engine with its sweeps and studies, the bag library and the pure helpers of ``fd_common`` are
imported together in a fresh interpreter, which must end without ``rclpy`` loaded; on a
failure each module is tried alone to name the one that pulls rclpy in.
"""

from __future__ import annotations

import pkgutil
import subprocess
import sys
from importlib import import_module

PACKAGES = ('fd_common', 'fd_road', 'fd_plant', 'fd_drive', 'fd_controller', 'fd_bringup')

#: modules outside a ``core``/``analysis`` subpackage that must stay free of rclpy
PURE = {
    'fd_common': ('corners', 'ddsports', 'jit', 'lockstep', 'msgtypes', 'params', 'repo',
                  'sched', 'schema', 'startup', 'watchdog'),
    'fd_bringup': ('bag.bagio', 'live.liveview', 'live.viz_geometry', 'scenario'),
}
#: subpackages that are pure as a whole, besides every ``core`` and ``analysis``
PURE_SUBPACKAGES = ('fd_bringup.batch', 'fd_bringup.studies')


def pure_modules() -> list[str]:
    out: list[str] = []
    for pkg in PACKAGES:
        mod = import_module(pkg)
        for info in pkgutil.walk_packages(mod.__path__, pkg + '.'):
            parts = info.name.split('.')
            if 'core' in parts or 'analysis' in parts or \
                    info.name.startswith(PURE_SUBPACKAGES):
                out.append(info.name)
        out.extend(f'{pkg}.{m}' for m in PURE.get(pkg, ()))
    return sorted(set(out))


def _loads_rclpy(modules: list[str]) -> bool:
    code = ('import importlib, sys\n'
            f'for m in {modules!r}:\n'
            '    importlib.import_module(m)\n'
            "print('rclpy' in sys.modules)\n")
    r = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                       check=False)
    assert r.returncode == 0, r.stderr[-2000:]
    return r.stdout.strip().splitlines()[-1] == 'True'


def test_every_core_subpackage_is_listed() -> None:
    mods = pure_modules()
    for pkg in PACKAGES[1:5]:
        assert f'{pkg}.core' in mods
    assert 'fd_bringup.analysis' in mods
    assert {'fd_bringup.batch.engine', 'fd_bringup.studies.catalog'} <= set(mods)


def test_pure_modules_never_import_rclpy() -> None:
    mods = pure_modules()
    if _loads_rclpy(mods):
        culprits = [m for m in mods if _loads_rclpy([m])]
        raise AssertionError(f'these modules import rclpy: {", ".join(culprits)}')
