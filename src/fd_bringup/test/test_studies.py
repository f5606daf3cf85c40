"""Study machinery on the --quick variants: JSON layout of the issue, finite values, files."""

import io
import json
import math

import pytest
from fd_bringup.commands import study as study_cmd
from fd_bringup.studies import catalog as studies
from fd_bringup.studies import common

QC_KEYS = ('passive', 'b=2.5,z1=0,z2=0', 'b=2.5,z1=0.2,z2=0', 'b=2.5,z1=0,z2=0.2',
           'b=2.5,z1=0.2,z2=0.2')
STATS = ('rms_acc', 'max_acc', 'min_acc', 'rms_ws', 'max_ws', 'min_ws')
FC = ('rms_cg_acc', 'max_cg_acc', 'min_cg_acc', 'rms_cg_disp', 'max_cg_disp', 'min_cg_disp')


def _finite(obj):
    if isinstance(obj, dict):
        return all(_finite(v) for v in obj.values())
    if isinstance(obj, list):
        return all(_finite(v) for v in obj)
    if isinstance(obj, float):
        return math.isfinite(obj)
    return True


def _run(name, tmp_path):
    text = io.StringIO()
    res = studies.run_study(name, out=str(tmp_path / name), jobs=1, quick=True,
                            progress=False, text=text)
    assert text.getvalue().strip()            # a table was printed
    json.dumps(res, allow_nan=False)
    assert (tmp_path / name / f'{name}.json').exists()
    return res


def test_quarter_car_layout(tmp_path):
    res = _run('thesis-quarter-car', tmp_path)
    assert set(res) == {'pseudo_random', 'bump'}
    for road in res.values():
        assert set(road) == {'input', *QC_KEYS}
        assert set(road['input']) == {'rms_ws', 'max_ws', 'min_ws'}
        for k in QC_KEYS:
            assert set(road[k]) == set(STATS)
            e = road[k]
            assert 0.0 <= e['rms_acc'] <= max(e['max_acc'], -e['min_acc'])
            assert 0.0 <= e['rms_ws'] <= max(e['max_ws'], -e['min_ws'])
    assert _finite(res)
    assert (tmp_path / 'thesis-quarter-car' / 'quarter_car_tables.csv').exists()


def test_transmissibility_layout(tmp_path):
    res = _run('thesis-transmissibility', tmp_path)
    nf = len(res['freq_hz'])
    assert set(res['controllers']) == set(QC_KEYS)
    assert set(res['mu']) == {'0.3', '0.4', '0.5'}
    for c in list(res['controllers'].values()) + list(res['mu'].values()):
        assert all(len(c[k]) == nf for k in ('acc', 'ws', 'tyre_force'))
    assert _finite(res)
    out = tmp_path / 'thesis-transmissibility'
    assert (out / 'transmissibility.csv').exists() and (out / 'fig5_4_acc.png').exists()


def test_full_car_layout(tmp_path):
    res = _run('thesis-full-car', tmp_path)
    assert set(res['random']) == {'input', 'passive', 'semi_active'}
    for e in res['random'].values():
        assert set(e) == set(FC)
    assert set(res['bump']) == {'passive', 'semi_active'}
    for e in res['bump'].values():
        # the Table 7.2 keys, plus the half-oscillation counts of §7.7 ("the number of
        # oscillations is the same")
        assert set(e) == {'rr_max_acc', 'rr_min_acc', 'rl_max_acc', 'rl_min_acc', 'rr_osc',
                          'rl_osc'}
        assert e['rr_max_acc'] > 0 > e['rr_min_acc']
        assert isinstance(e['rr_osc'], int) and e['rr_osc'] >= 1
    assert _finite(res)
    assert (tmp_path / 'thesis-full-car' / 'fig7_5-8_roll.png').exists()
    # the rear-axle map of the passive bump: its printed (Appendix D) point is the shipped
    # passive run, so it has the shipped run's deviation from Table 7.2
    from fd_bringup.studies.full_car import table_7_2_error
    am = res['axle_map']
    assert am['printed'] == [50.0, 5.343]
    err = am['worst_error']
    assert len(err) == len(am['m2']) and all(len(r) == len(am['j_beta_ax']) for r in err)
    i, k = am['m2'].index(50.0), am['j_beta_ax'].index(5.343)
    assert err[i][k] == pytest.approx(table_7_2_error(res['bump']['passive']), abs=1e-12)
    assert am['within_10_percent'] == [[m, j] for a, m in enumerate(am['m2'])
                                       for b, j in enumerate(am['j_beta_ax']) if err[a][b] <= 0.1]
    for f in ('fig7_15_axle_map.png', 'fig7_15_axle_map.csv'):
        assert (tmp_path / 'thesis-full-car' / f).exists()


def test_pilot_rig_layout(tmp_path):
    res = _run('pilot-rig', tmp_path)
    assert set(res) == {'freq_hz', 'passive', 'balance_logic', 'b_sweep'}
    assert len(res['passive']) == len(res['balance_logic']) == len(res['freq_hz'])
    assert set(res['b_sweep']) == {'b', 'ratio_at_1p5hz'}
    assert len(res['b_sweep']['b']) == len(res['b_sweep']['ratio_at_1p5hz'])
    assert _finite(res)


def test_drive_response_and_tuning(tmp_path):
    res = _run('drive-response', tmp_path)
    assert set(res['bode']) == {'10bar', '60bar'}
    for b in res['bode'].values():
        assert len(b['gain_db']) == len(b['freq_hz']) and b['gain_db'][0] == 0.0
    pa = res['static']['appendix_d_60bar']['pressure_pa']
    assert all(p1 >= p0 for p0, p1 in zip(pa, pa[1:]))     # pressure rises with current
    res = _run('controller-tuning', tmp_path)
    for per_mu in res.values():
        for e in per_mu.values():
            assert 0.0 <= e['b'] <= 6.0 and e['J_rel'] <= e['J_rel_benchmark'] + 1e-12
    assert _finite(res)


def test_cli_json_and_list(tmp_path, capsys):
    assert study_cmd.main(['--list']) == 0
    assert 'pilot-rig' in capsys.readouterr().out
    rc = study_cmd.main(['pilot-rig', '--quick', '--json', '--jobs', '1', '--no-progress',
                       '--out', str(tmp_path / 'p')])
    assert rc == 0
    cap = capsys.readouterr()
    obj = json.loads(cap.out)              # stdout is exactly one JSON object
    assert 'b_sweep' in obj and 'Pilot rig' in cap.err


def test_unknown_study_is_an_error():
    with pytest.raises(Exception, match='unknown study'):
        studies.run_study('nope', quick=True)


@pytest.fixture
def seen(monkeypatch):
    """The jobs the studies of a test run, in order (``common.run_jobs`` spied on)."""
    jobs = []
    real = common.run_jobs

    def spy(batch, *a, **kw):
        jobs.extend(batch)
        return real(batch, *a, **kw)
    monkeypatch.setattr(common, 'run_jobs', spy)
    return jobs


def test_set_overrides_reach_every_job_and_keep_the_keys(tmp_path, seen):
    """--set adds an override to every run (a job's own value of the same parameter wins);
    the JSON keys stay those of the study."""
    assert studies.parse_set(['drive.friction_memory=velocity_sign',
                              'plant.full_car.c_corner=[1, 2, 3, 4]']) == {
        'drive': {'friction_memory': 'velocity_sign'},
        'plant': {'full_car.c_corner': [1, 2, 3, 4]}}
    with pytest.raises(Exception, match='SECTION.PARAM=VALUE'):
        studies.parse_set(['friction_memory=velocity_sign'])
    text = io.StringIO()
    res = studies.run_study('pilot-rig', out=str(tmp_path / 'p'), jobs=1, quick=True,
                            progress=False, text=text,
                            overrides={'drive': {'friction_memory': 'velocity_sign',
                                                 'leakage': True}})
    assert set(res) == {'freq_hz', 'passive', 'balance_logic', 'b_sweep'}
    assert seen and all(j.overrides['drive']['friction_memory'] == 'velocity_sign'
                        for j in seen)
    # the pilot rig's own drive setting wins over the study-wide one
    assert all(j.overrides['drive']['leakage'] is False for j in seen)


@pytest.mark.parametrize('study', ['pilot-rig', 'pilot-rig-lockup', 'pilot-rig-transient'])
@pytest.mark.parametrize('overrides, source', [
    (None, 'plant'), ({'controller': {'velocity_source': 'differentiator'}}, 'differentiator')])
def test_pilot_rig_runs_take_the_transducer_velocity(tmp_path, seen, study, overrides, source):
    """§5.4: the rig measured the relative velocity with a velocity transducer, so the
    controlled runs of every pilot-rig study take the plant rate (controller.velocity_source
    plant) with the project's demand map; a study-wide --set controller.velocity_source
    replaces it."""
    from fd_bringup.studies import pilot_rig
    assert pilot_rig.PILOT_VELOCITY_SOURCE == 'plant'
    res = studies.run_study(study, out=str(tmp_path / 'p'), jobs=1, quick=True,
                            progress=False, text=io.StringIO(), overrides=overrides)
    if study == 'pilot-rig':
        assert set(res) == {'freq_hz', 'passive', 'balance_logic', 'b_sweep'}
    controlled = [j for j in seen if j.variant != 'passive']
    assert controlled    # and beside them the passive runs (the lock-up sweep has none)
    assert len(controlled) < len(seen) or study == 'pilot-rig-lockup'
    for j in controlled:
        c = j.overrides['controller']
        assert c['velocity_source'] == source
        assert c.get('signal_chain', 'project') == 'project'
