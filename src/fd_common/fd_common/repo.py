"""Where the fd checkout is, and which revision of it is running (pure: no rclpy).

The checkout is ``$FD_REPO`` when set (``ros2_ws/fdsim env`` exports it), else the first
folder above this file, or above the working directory, that holds ``ros2_ws/fdsim``; that
covers both a symlink install and a copied install run from inside the checkout.
"""

from __future__ import annotations

import os
import re
import subprocess
from pathlib import Path

__all__ = ['find_repo', 'git_revision']

_MARKER = Path('ros2_ws') / 'fdsim'


def find_repo() -> Path | None:
    """The fd checkout, or None when this code runs outside one (an installed copy)."""
    env = os.environ.get('FD_REPO')
    if env:
        return Path(env)
    for start in (Path(__file__).resolve(), Path.cwd().resolve()):
        for d in (start, *start.parents):
            if (d / _MARKER).is_file():
                return d
    return None


def git_revision(repo: str | os.PathLike | None = None) -> str:
    """``git rev-parse HEAD`` of ``repo`` (the fd checkout by default), with ``-dirty``
    appended when tracked files have uncommitted changes; ``'unknown'`` outside a git
    checkout or without git."""
    if repo is None:
        repo = find_repo()
        if repo is None:
            return 'unknown'
    try:
        r = subprocess.run(['git', '-C', os.fspath(repo), 'rev-parse', 'HEAD'],
                           capture_output=True, text=True, timeout=10)
        rev = r.stdout.strip()
        if r.returncode != 0 or not re.fullmatch(r'[0-9a-f]{7,64}', rev):
            return 'unknown'
        st = subprocess.run(['git', '-C', os.fspath(repo), 'status', '--porcelain',
                             '--untracked-files=no'], capture_output=True, text=True,
                            timeout=10)
    except (OSError, subprocess.SubprocessError):
        return 'unknown'
    return rev + ('-dirty' if st.returncode == 0 and st.stdout.strip() else '')
