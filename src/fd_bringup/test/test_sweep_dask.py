"""Sweeps on Dask distributed and the Monte Carlo study.

The Dask path (a two-worker ``LocalCluster``, and the same cluster reached through its
scheduler address as ``--scheduler`` does) returns the in-process results bit for bit and in
input order; a short Monte Carlo run ranks every controller with well-formed statistics.
Every wait is Dask's own, capped at ``sweep.DASK_TIMEOUT``; no wall-clock assertion.
"""

import io
import json
import math
import os

import numpy as np
import pytest
from fd_bringup.batch import sweep
from fd_bringup.batch.sweep import Job, run_jobs
from fd_bringup.commands import study as study_cmd
from fd_bringup.studies import catalog as studies
from fd_bringup.studies import monte_carlo as studies_mc


@pytest.fixture(scope='module')
def cluster():
    """The two-worker local cluster of the sweeps (started once, closed at the end)."""
    client = sweep.dask_client(2)
    yield client
    sweep.close_clusters()


def _jobs():
    return [Job('quarter_car_random_50', v, duration=0.3, reduce='fd_bringup.batch.sweep:rms_of')
            for v in ('passive', None, 'z1')]


def test_dask_local_cluster_equals_in_process(cluster):
    serial = run_jobs(_jobs(), 1, progress=False)
    bar = io.StringIO()
    dask = run_jobs(_jobs(), 2, backend='dask', stream=bar, label='dask')
    assert dask == serial                       # floats compared exactly: bit for bit
    assert '3/3' in bar.getvalue()              # the same bar, ticked as futures complete
    assert serial[0]['rms_friction_force_rr'] == 0.0 < serial[1]['rms_friction_force_rr']
    # the local cluster is the one of the fixture: two single-threaded workers
    workers = cluster.scheduler_info()['workers']
    assert len(workers) == 2 and all(w['nthreads'] == 1 for w in workers.values())
    # the workers inherit this process's environment (the workspace on PYTHONPATH)
    seen = cluster.run(os.environ.get, 'PYTHONPATH')
    assert set(seen.values()) == {os.environ.get('PYTHONPATH')}


def test_dask_scheduler_address_and_whole_runs(cluster):
    """``scheduler=`` (``--scheduler``) reaches an existing cluster; whole run dicts (no
    reduction) travel back unchanged."""
    addr = cluster.scheduler.address
    assert addr.startswith('tcp://127.0.0.1:')
    jobs = [Job('full_car_random_50', v, duration=0.2) for v in ('passive', None)]
    serial = run_jobs(jobs, 1, progress=False)
    remote = run_jobs(jobs, 1, progress=False, scheduler=addr)
    for a, b in zip(serial, remote):
        for key in ('t', 'cg_acc', 'working_space', 'tyre_force', 'friction_force'):
            np.testing.assert_array_equal(a[key], b[key])


def test_dask_job_error_is_raised(cluster):
    jobs = [Job('quarter_car_random_50', 'passive', duration=0.1),
            Job('no_such_scenario', duration=0.1)]
    with pytest.raises(Exception, match='no_such_scenario'):
        run_jobs(jobs, 2, progress=False)


def test_processes_backend_still_equal():
    serial = run_jobs(_jobs()[:2], 1, progress=False)
    assert run_jobs(_jobs()[:2], 2, progress=False, backend='processes') == serial


def test_backend_choice(monkeypatch):
    monkeypatch.delenv('FD_SWEEP_BACKEND', raising=False)
    assert sweep._backend(None, None, 1) == 'serial'
    assert sweep._backend(None, None, 2) == 'dask'
    assert sweep._backend(None, 'tcp://h:8786', 1) == 'dask'
    assert sweep._backend('processes', None, 2) == 'processes'
    with pytest.raises(Exception, match='backend'):
        sweep._backend('nope', None, 2)
    with pytest.raises(Exception, match='dask'):
        sweep._backend('processes', 'tcp://h:8786', 2)
    monkeypatch.setenv('FD_SWEEP_BACKEND', 'processes')
    assert sweep._backend(None, None, 2) == 'processes'
    assert sweep._backend('dask', None, 2) == 'dask'


# ============================================================================ Monte Carlo
def test_cases_are_seeded_and_in_range():
    a = studies_mc.draw_cases(5, 7)
    assert a == studies_mc.draw_cases(5, 7)
    assert studies_mc.draw_cases(3, 7) == a[:3]          # case i does not depend on N
    assert a != studies_mc.draw_cases(5, 8)
    lo, hi = studies_mc.SPEED_RANGE
    for c in a:
        assert c.iso_class in studies_mc.ISO_CLASSES
        assert lo <= c.speed <= hi
        assert abs(c.mu / studies_mc.MU_NOMINAL - 1.0) <= studies_mc.MU_SPREAD
    ov = studies_mc.case_overrides(a[0], 10.0)
    road = ov['road']
    assert road['mode'] == 'iso8608' and road['iso_n_max'] * a[0].speed <= 25.0 + 1e-9


def test_summary_statistics():
    values = {'passive': {'f': [1.0, 2.0, 4.0]}, 'a': {'f': [0.5, 2.0, 5.0]},
              'b': {'f': [0.5, 3.0, 2.0]}}
    s = studies_mc.summarise(values)
    r = s['results']
    # case 0: a and b tie (half a win each), case 1: passive and a tie, case 2: b
    assert r['a']['f']['wins'] == pytest.approx(1 / 3)
    assert r['b']['f']['wins'] == pytest.approx(0.5)
    assert r['passive']['f']['wins'] == pytest.approx(1 / 6)
    assert r['passive']['f']['ratio_to_passive'] == {'mean': 1.0, 'ci95': [1.0, 1.0]}
    from scipy import stats
    lo, hi = stats.t.interval(0.95, 2, loc=np.mean([1, 2, 4]), scale=stats.sem([1, 2, 4]))
    assert r['passive']['f']['ci95'] == pytest.approx([lo, hi])
    assert sorted(e['f']['rank'] for e in r.values()) == [1, 2, 3]
    assert s['ranking']['f'] == ['b', 'a', 'passive']   # mean ratios 0.83, 0.92, 1


def _check_result(res, n):
    names = [c[0] for c in studies_mc.CONTROLLERS]
    assert res['controllers'] == names and len(res['cases']) == n
    for fig in studies_mc.FIGURES:
        assert sorted(res['ranking'][fig]) == sorted(names)
        assert sorted(res['results'][c][fig]['rank'] for c in names) == list(
            range(1, len(names) + 1))
        assert math.fsum(res['results'][c][fig]['wins'] for c in names) == pytest.approx(1.0)
        for c in names:
            e = res['results'][c][fig]
            assert all(math.isfinite(v) and v > 0.0 for v in res['values'][c][fig])
            assert e['ci95'][0] <= e['mean'] <= e['ci95'][1]
            rr = e['ratio_to_passive']
            assert rr['ci95'][0] <= rr['mean'] <= rr['ci95'][1]
        assert res['results']['passive'][fig]['ratio_to_passive']['mean'] == 1.0


def test_monte_carlo_short_run_on_the_cluster(cluster, tmp_path):
    text = io.StringIO()
    res = studies.run_study('monte-carlo', out=str(tmp_path), jobs=2, progress=False,
                            text=text, options={'n': 3, 'duration': 1.0, 'seed': 3})
    _check_result(res, 3)
    json.dumps(res, allow_nan=False)
    assert 'comfort' in text.getvalue() and 'rank' in text.getvalue()
    for f in ('monte_carlo.png', 'monte_carlo_cases.csv', 'monte-carlo.json'):
        assert (tmp_path / f).stat().st_size > 0
    # the same cases in this process give the same figures (bit for bit)
    again = studies.run_study('monte-carlo', out=str(tmp_path / 'serial'), jobs=1,
                              progress=False, text=io.StringIO(),
                              options={'n': 3, 'duration': 1.0, 'seed': 3})
    assert again['values'] == res['values']


def test_monte_carlo_cli_json(tmp_path, capsys):
    rc = study_cmd.main(['monte-carlo', '--n', '2', '--duration', '0.6', '--seed', '5',
                       '--jobs', '1', '--json', '--no-progress', '--out', str(tmp_path)])
    assert rc == 0
    cap = capsys.readouterr()
    res = json.loads(cap.out)
    _check_result(res, 2)
    assert res['seed'] == 5 and res['duration_s'] == 0.6
    assert 'road_holding' in cap.err                # the tables go to stderr with --json
