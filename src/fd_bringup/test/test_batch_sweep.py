"""Parallel sweeps: results in input order and identical to a serial run."""

import io

from fd_bringup.batch.sweep import Job, Progress, run_jobs


def _jobs():
    return [Job('quarter_car_random_50', v, duration=0.3, reduce='fd_bringup.batch.sweep:rms_of')
            for v in ('passive', None, 'z1')]


def test_parallel_sweep_equals_serial_and_keeps_order():
    serial = run_jobs(_jobs(), 1, progress=False)
    parallel = run_jobs(_jobs(), 2, progress=False)
    assert parallel == serial
    # the passive job (first) has no friction force, the controlled ones do
    assert 'rms_friction_force_rr' in serial[1]
    assert serial[0]['rms_friction_force_rr'] == 0.0 < serial[1]['rms_friction_force_rr']


def test_progress_bar_is_plain_text():
    s = io.StringIO()
    bar = Progress(3, 'x', s)
    for _ in range(3):
        bar.update()
    text = s.getvalue()
    assert '3/3' in text and text.endswith('\n')
