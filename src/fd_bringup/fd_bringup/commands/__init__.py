"""One module per ``fdsim`` verb (like ros2bag's ``verb/``): each parses its options with
:func:`parser` and calls into the library that does the work (``fd_bringup.graph``,
``bag``, ``analysis``, ``studies``, ``perf``, ``faults``).

``demo``, ``run``, ``report``, ``regress``, ``replay``, ``study``, ``bench``, ``reliability``
and ``faults``; :mod:`fd_bringup.cli` maps the verb names to these modules.
"""

from __future__ import annotations

import argparse

__all__ = ['parser']


def parser(prog: str, description: str) -> argparse.ArgumentParser:
    """The argument parser of verb ``prog`` (``ros2_ws/fdsim PROG``), its help text from
    ``description`` as written (the module docstring)."""
    return argparse.ArgumentParser(prog=f'ros2_ws/fdsim {prog}', description=description,
                                   formatter_class=argparse.RawDescriptionHelpFormatter)
