"""``fdsim run``'s exit status names every node that did not stop cleanly."""

from __future__ import annotations

from pathlib import Path

from fd_bringup.commands.run import stop_status
from fd_bringup.graph import RunResult


def _result(failures: list[str]) -> RunResult:
    return RunResult(out_dir=Path('.'), bag=None, wall_time=1.0, sim_time=1.0, mode='lockstep',
                     process_model='per-node', failures=failures)


def test_clean_stop_is_exit_0(capsys) -> None:
    assert stop_status(_result([]), 'fdsim run') == 0
    assert capsys.readouterr().err == ''


def test_each_node_that_did_not_stop_is_named_and_the_exit_is_1(capsys) -> None:
    bad = ['/plant exit code -9: killed', '/rr/drive exit code 1: boom']
    assert stop_status(_result(bad), 'fdsim run') == 1
    err = capsys.readouterr().err
    assert '/plant exit code -9' in err and '/rr/drive exit code 1' in err
