"""``ros2_ws/fdsim`` commands after the shell front has prepared the environment."""

from __future__ import annotations

import argparse
import importlib
import sys

from fd_common.schema import FdError

#: command -> module with ``main(argv) -> int``
COMMANDS = {
    'demo': 'fd_bringup.demo',
    'run': 'fd_bringup.run_cmd',
    'replay': 'fd_bringup.replay',
    'regress': 'fd_bringup.regress',
    'report': 'fd_bringup.report_cmd',
    'study': 'fd_bringup.studies',
    'bench': 'fd_bringup.bench',
    'reliability': 'fd_bringup.reliability',
}


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] in ('-h', '--help'):
        print('usage: fdsim {' + ','.join(COMMANDS) + '} [--help]')
        return 0
    cmd, rest = argv[0], argv[1:]
    if cmd not in COMMANDS:
        print(f'error: fdsim: unknown command {cmd!r} (commands: {", ".join(COMMANDS)})',
              file=sys.stderr)
        return 2
    from fd_bringup.procs import install_sigterm_as_interrupt
    install_sigterm_as_interrupt()
    try:
        mod = importlib.import_module(COMMANDS[cmd])
        return int(mod.main(rest) or 0)
    except FdError as e:
        print(f'error: fdsim {cmd}: {e}', file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f'fdsim {cmd}: interrupted', file=sys.stderr)
        return 130


def parser(prog: str, description: str) -> argparse.ArgumentParser:
    return argparse.ArgumentParser(prog=f'ros2_ws/fdsim {prog}', description=description,
                                   formatter_class=argparse.RawDescriptionHelpFormatter)


if __name__ == '__main__':
    raise SystemExit(main())
