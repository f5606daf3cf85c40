"""Chapter 4 phase planes (``thesis-sliding-mode``): the sliding line is the relay law's own,
and the free 1-DOF SMC response reaches it, leaves it (B), reaches it again (C) and slides
along it towards the origin with a first-order decay (§4.4, figs 4.13-4.15)."""

import io
import json
import math
import os

import numpy as np
import pytest
from fd_bringup.batch import engine as batch
from fd_bringup.studies import catalog as studies
from fd_bringup.studies import sliding_mode as st
from fd_controller.core.laws import relay_smc


@pytest.mark.parametrize('surface,c1', [('thesis', 0.2), ('conventional', 5.0),
                                        ('thesis', 0.05)])
def test_the_drawn_line_is_where_the_relay_switches(surface, c1):
    k = st.sliding_line_slope(c1, surface)
    sigma = st.sliding_surface(c1, surface)
    x = np.linspace(-0.2, 0.2, 9)
    assert np.allclose(sigma(x, k * x), 0.0, atol=1e-12)
    # above and below the line the law is on and off as relay_smc decides
    for xi in x:
        for dv in (1e-3, -1e-3):
            fn, s = relay_smc(xi, k * xi + dv, c1, 1.0, surface)
            assert s == pytest.approx(float(sigma(xi, k * xi + dv)))
            assert fn == (1.0 if s > 0 else 0.0)
    if surface == 'thesis':
        assert k == pytest.approx(-1.0 / c1)     # x + c1 v = 0: first order, tau = c1


def test_sliding_regime_of_synthetic_trajectories():
    t = np.linspace(0.0, 2.0, 2001)
    k = -5.0
    # reaching arc that crosses the line at t = 0.1 (B), leaves it, then slides from t = 0.5
    x = np.where(t < 0.5, 0.2 * np.cos(6.0 * t), 0.2 * np.cos(3.0) * np.exp(k * (t - 0.5)))
    v = np.gradient(x, t)
    sigma = st.sliding_surface(0.2)(x, v)
    reg = st.sliding_regime(t, x, sigma, band=0.01, x_tol=1e-3)
    assert reg['holds']
    assert reg['first_reach_s'] < reg['slide_start_s'] <= 0.5 + 1e-3
    assert reg['tau_s'] == pytest.approx(0.2, rel=0.05)
    # a lightly damped spiral crosses the line again and again and never slides
    xs = 0.2 * np.exp(-t) * np.cos(8.0 * t)
    rs = st.sliding_regime(t, xs, st.sliding_surface(0.2)(xs, np.gradient(xs, t)), 0.01, 1e-3)
    assert not rs['holds']


def _free_run(law, chapter4=True, duration=1.0, tmp='/tmp'):
    path = st._step_csv(os.path.join(tmp, 'step.csv'), st.X0_SMC)
    road = {'mode': 'csv', 'csv_path': path, 'csv_kind': 'time', 'pattern': 'single',
            'single_corner': 'rr', 'enforce_limits': False}
    variant, ov = st._smc_ov('one_dof', law, road, chapter4)
    scn = batch.load('quarter_car_random_50', variant, ov, duration=duration)
    c = scn.nodes['/controller']
    c1, surface = float(c['c1']), str(c['smc_surface'])
    band = st.PHASE_BAND * abs(float(st.sliding_surface(c1, surface)(st.X0_SMC, 0.0)))
    res = st.red_phase(batch.simulate(scn), x0=st.X0_SMC, c1=c1, surface=surface, band=band,
                       x_tol=st.PHASE_X_TOL * st.X0_SMC)
    return res['phase']


@pytest.mark.parametrize('law', [None, 'relay_smc'], ids=['passive', 'smc'])
def test_free_2dof_starts_as_section_4_5_body_displaced_wheel_at_equilibrium(law):
    """§4.5: "a non-zero initial condition for the displacement of the sprung mass": the
    study's 2-DOF free response starts with the body X0_SMC above its equilibrium, the wheel
    at its own (no tyre force), both at rest, over a level road (no road step); passive, the
    response then decays towards the static equilibrium."""
    variant, ov = st._smc_ov('quarter_car', law, st.FREE_ROAD_2DOF, body_x0=st.X0_SMC)
    scn = batch.load('quarter_car_random_50', variant, ov, duration=3.0)
    assert scn.nodes['/road']['mode'] == 'zero'
    assert scn.nodes['/plant']['initial_body_displacement'] == st.X0_SMC
    run = batch.simulate(scn)
    assert np.array_equal(run['q'][0], [st.X0_SMC, 0.0])
    assert run['working_space'][0, 3] == pytest.approx(st.X0_SMC)
    assert run['tyre_force'][0, 3] == 0.0 and np.all(run['road'] == 0.0)
    if law is None:
        late = run['t'] >= 2.0
        assert np.max(np.abs(run['q'][late])) < 0.05 * st.X0_SMC


@pytest.mark.parametrize('chapter4', [True, False], ids=['chapter4', 'default_drive'])
def test_free_1dof_smc_slides_towards_the_origin(chapter4, tmp_path):
    """§4.4: reaching phase with a first reach (B) that does not slide, then from C on the
    state stays within the band and |x| decays without oscillation (1 s run), with the
    chapter-4 set-up (no back-pressure floor, ideal velocity) and the project defaults."""
    p = _free_run('relay_smc', chapter4, tmp=str(tmp_path))
    assert p['holds'], p
    assert p['first_reach_s'] < p['slide_start_s']
    assert p['sigma_max_after'] <= p['band']
    assert p['x_sign_changes_after'] == 0 and p['decay'] < 1.0
    assert abs(p['x_slide']) > p['x_tol']
    if chapter4:   # no back-pressure floor: first order with a time constant of the order of c1
        assert 0.5 * p['c1'] <= p['tau_s'] <= 2.0 * p['c1']


def test_free_1dof_passive_spirals(tmp_path):
    """Fig 4.13: the passive trajectory crosses the line and decays logarithmically."""
    p = _free_run(None, tmp=str(tmp_path), duration=1.5)
    assert not p['holds']
    zeta = 0.25
    r = np.asarray(p['extrema_ratios'])
    assert len(r) >= 2
    assert np.allclose(r, math.exp(-math.pi * zeta / math.sqrt(1 - zeta ** 2)), rtol=0.02)


def test_quick_study_writes_the_phase_planes(tmp_path):
    out = tmp_path / 'sm'
    res = studies.run_study('thesis-sliding-mode', out=str(out), jobs=1, quick=True,
                            progress=False, text=io.StringIO())
    json.dumps(res, allow_nan=False)
    pp = res['phase_plane']
    assert pp['line_slope'] == pytest.approx(st.sliding_line_slope(pp['c1'], pp['surface']))
    assert set(pp['cases']) == {c for _, cs in st.PHASE_FIGURES.values() for c, _ in cs}
    for stem in st.PHASE_FIGURES:
        assert stem + '.png' in res['files'] and (out / (stem + '.png')).stat().st_size > 0
    assert 'trace' not in pp['cases']['free_1dof_smc']
    assert pp['cases']['free_1dof_smc']['holds']
    assert pp['cases']['free_1dof_smc_default_drive']['holds']
    rows = (out / 'fig4_phase_plane.csv').read_text().splitlines()
    assert rows[0].startswith('case,t_s,x_m,v_m_s,sigma_')
    assert {r.split(',')[0] for r in rows[1:]} == set(pp['cases'])
