"""``ros2_ws/fdsim`` commands after the shell front has prepared the environment."""

from __future__ import annotations

import importlib
import sys
import textwrap

from fd_common.schema import FdError

from fd_bringup.procs import install_sigterm_as_interrupt

#: command -> (module with ``main(argv) -> int``, one-line description)
COMMANDS = {
    'demo': ('fd_bringup.commands.demo', 'the main job: the default scenario and its passive twin, '
             'lockstep, recorded, with a report'),
    'run': ('fd_bringup.commands.run', 'bring up the node graph for one scenario (--list shows '
            'them), in your ROS domain'),
    'replay': ('fd_bringup.commands.replay', 'republish a recorded bag (with its /clock)'),
    'regress': ('fd_bringup.commands.regress', 'replay-driven regression of the controller '
                'against a recorded bag'),
    'report': ('fd_bringup.commands.report', 'comfort metrics, plots and report.md for a run '
               'directory or a bag'),
    'study': ('fd_bringup.commands.study', 'reproduce a thesis study with the batch engine '
              '(--list shows them)'),
    'bench': ('fd_bringup.commands.bench', 'benchmarks (lockstep/realtime graph, batch engine); '
              '--json for one object'),
    'reliability': ('fd_bringup.commands.reliability', 'watchdog, fault-injection, fuzz and '
                    'bag-durability trials'),
    'faults': ('fd_bringup.commands.faults', 'run one scenario with a fault schedule (its own '
               'or --faults FILE) and write the fault report'),
}

#: what the shell front does itself (before Python can run)
SHELL_COMMANDS = {
    'setup': 'create ros2_ws/.venv, install the pinned ROS 2 Jazzy wheels and Python '
             'dependencies (ros2_ws/requirements.lock) and colcon-build the workspace '
             '(seconds when nothing changed; --force redoes it)',
    'env': 'print the lines that make ros2 run and the node executables work in this shell '
           '(eval "$(ros2_ws/fdsim env)")',
    'test': 'set up if needed and run the test suite (pytest); extra arguments go to pytest',
}

ENVIRONMENT = """\
Environment: ROS_DOMAIN_ID (exported, else one derived from the checkout path, 1-99),
ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST and a Fast DDS profile limiting traffic to
127.0.0.1 and shared memory are always set (ros2_ws/fastdds_localhost.xml)."""


def usage() -> str:
    """The text of ``ros2_ws/fdsim --help``."""

    def rows(table: dict[str, str]) -> list[str]:
        out = []
        for name, text in table.items():
            lines = textwrap.wrap(text, 76)
            out.append(f'  {name:12s} {lines[0]}')
            out.extend(f'  {"":12s} {x}' for x in lines[1:])
        return out
    return '\n'.join([
        'usage: ros2_ws/fdsim <command> [options]', '',
        'Set-up and environment:', *rows(SHELL_COMMANDS), '',
        'Running the graph and the studies (each sets up first if needed):',
        *rows({k: v[1] for k, v in COMMANDS.items()}), '',
        "'ros2_ws/fdsim <command> --help' describes each command and its options.", '',
        ENVIRONMENT])


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] in ('-h', '--help', 'help'):
        print(usage())
        return 0
    cmd, rest = argv[0], argv[1:]
    if cmd not in COMMANDS:
        print(f'error: fdsim: unknown command {cmd!r} (commands: {", ".join(COMMANDS)})',
              file=sys.stderr)
        return 2
    install_sigterm_as_interrupt()
    try:
        mod = importlib.import_module(COMMANDS[cmd][0])
        return int(mod.main(rest) or 0)
    except FdError as e:
        print(f'error: fdsim {cmd}: {e}', file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f'fdsim {cmd}: interrupted', file=sys.stderr)
        return 130


if __name__ == '__main__':
    raise SystemExit(main())
