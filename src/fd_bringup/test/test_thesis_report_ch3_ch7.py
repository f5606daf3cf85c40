"""The chapter-3 four-poster rows (figs 3.9-3.11) and the chapter-7 rows of
``thesis-report.md``: their checks on synthetic results with known answers, and the set-up
the two studies run (input patterns, frequency grid, settling before the RMS window)."""

import numpy as np
import pytest
from fd_bringup.batch import engine as batch
from fd_bringup.studies import car_tests as ct
from fd_bringup.studies import four_poster as fp
from fd_bringup.studies import full_car as fc
from fd_bringup.studies import thesis_report as tr
from fd_plant.core.models import linear_model
from fd_plant.core.params import params_from_flat
from fd_road.core.params import PATTERN_SIGNS

#: the model's undamped modes as model_frequencies() names them (literal a/b, App. D)
MODES = {'freq_hz': [1.17, 1.44, 2.38, 13.0, 17.4, 17.4, 29.1],
         'dominant': ['bounce', 'roll', 'pitch', 'axle_bounce', 'wheel_fl', 'wheel_fr',
                      'axle_roll']}


def _resonances(freqs, peaks, zeta=0.06):
    """Sum of 1-DOF magnification curves with natural frequencies ``peaks``: interior local
    maxima just below each of them."""
    f = np.asarray(freqs, float)
    return list(sum(1.0 / np.sqrt((1 - (f / p) ** 2) ** 2 + (2 * zeta * f / p) ** 2)
                    for p in peaks))


def _fp_res(key, peaks, corner='rr'):
    freqs = fp.modes_grid()
    return {'thesis-four-poster': {'model_modes': MODES, key: {
        'freq_hz': freqs, f'{corner}_body_wheel': _resonances(freqs, peaks)}}}


# ============================================================================ chapter 3
def test_four_poster_patterns_follow_section_3_6_4():
    """Bounce "applied to all four wheels" in phase; pitch front against rear; roll left
    against right (corner order FL, FR, RL, RR)."""
    assert PATTERN_SIGNS['bounce'] == (1.0, 1.0, 1.0, 1.0)
    fl, fr, rl, rr = PATTERN_SIGNS['pitch']
    assert fl == fr == -rl == -rr
    fl, fr, rl, rr = PATTERN_SIGNS['roll']
    assert fl == rl == -fr == -rr


def test_modes_grid_spans_the_thesis_range_and_resolves_the_body_modes():
    g = fp.modes_grid()
    assert g[0] == tr.FP_RANGE_HZ[0] == 1.0 and g[-1] == tr.FP_RANGE_HZ[1] == 6.0  # "6 Hz"
    assert max(np.diff([f for f in g if f <= 3.0])) <= 0.1 + 1e-9
    assert all(b > a for a, b in zip(g, g[1:]))


def test_two_resonances_counts_the_bounce_mode_at_1_1_hz():
    """Bounce and pitch modes at 1.17 and 2.38 Hz: two maxima in 1-6 Hz, named bounce and
    pitch (the old 1.5-6 Hz window on a 0.5 Hz grid found only the pitch one)."""
    res = _fp_res('bounce', (1.17, 2.38))
    ok, detail = tr._two_res('bounce', 'rr', ('bounce', 'pitch'), '2.3 and 3.8 Hz')(res)
    assert ok and 'bounce 1.17 Hz' in detail and 'pitch 2.38 Hz' in detail
    assert '2.3 and 3.8 Hz' in detail and '§7.5' in detail
    # the pitch row needs the pitch mode among the two
    res = _fp_res('pitch', (1.17, 2.38), 'rl')
    assert tr._two_res('pitch', 'rl', ('pitch',), '')(res)[0]
    res = _fp_res('pitch', (1.17, 1.44), 'rl')
    assert not tr._two_res('pitch', 'rl', ('pitch',), '')(res)[0]


def test_two_resonances_fails_with_one_mode():
    """Pure roll on a symmetric car: the roll mode alone, one maximum."""
    res = _fp_res('roll_2.74mm', (1.44,))
    ok, detail = tr._two_res('roll_2.74mm', 'rr', ('roll',), '2.3 and 6 Hz')(res)
    assert not ok and 'roll 1.44 Hz' in detail


def _damped_time_constants(scenario, variant='passive'):
    flat = batch.load(scenario, variant).nodes['/plant']
    lm = linear_model(params_from_flat(str(flat['model']), flat))
    m, k, c = lm.mass, lm.stiffness, lm.damping
    n = m.shape[0]
    a = np.block([[np.zeros((n, n)), np.eye(n)],
                  [-np.linalg.solve(m, k), -np.linalg.solve(m, c)]])
    ev = np.linalg.eigvals(a)
    return sorted(-1.0 / ev.real, reverse=True)


def test_settling_lets_the_passive_start_transient_decay():
    """The RMS windows follow the settling: the passive body modes (bounce zeta ~0.06, time
    constant ~2.3 s) must have decayed. Four-poster bounce/pitch/roll: below 10 %; full-car
    sweeps (figs 7.1-7.8): below 2 %."""
    tau = _damped_time_constants(fp.CAR)[0]
    assert 2.0 < tau < 2.6
    assert np.exp(-fp.MODES_SETTLE_S / tau) < 0.10
    for scn in ('full_car_road_sine_2cm', 'full_car_roll_sine_2cm'):
        tau = _damped_time_constants(scn)[0]
        assert np.exp(-fc.SINE_SETTLE_S / tau) < 0.02


# ============================================================================ chapter 7
def _sweeps(ws_p, ws_s, tf_p, tf_s):
    f = [1.0 + 0.5 * i for i in range(len(ws_p))]
    return {'_full_car_sweeps': {'roll': {
        'freq_hz': f, 'passive': {'rr_ws': ws_p, 'rr_tyre_force': tf_p},
        'semi_active': {'rr_ws': ws_s, 'rr_tyre_force': tf_s}}}}


def test_c77_78_compares_frequency_by_frequency_and_both_quantities():
    # passive resonance at 1.5 Hz, the controlled one flat and larger everywhere else:
    # the sweep mean is lower (the old check's "decrease"), at 8 of 9 frequencies it is higher
    ws_p = [1.0, 9.0, 1.0, 0.8, 0.7, 0.6, 0.5, 0.5, 0.5]
    ws_s = [1.2, 3.0, 1.2, 1.0, 0.9, 0.8, 0.7, 0.7, 0.7]
    assert np.mean(ws_s) < np.mean(ws_p)
    ok, detail = tr.c77_78(_sweeps(ws_p, ws_s, ws_p, ws_s))
    assert ok and '89%' in detail and 'tyre force' in detail
    # fig 7.8: the tyre force must increase too
    tf_s = [0.9 * v for v in ws_p]
    assert not tr.c77_78(_sweeps(ws_p, ws_s, ws_p, tf_s))[0]
    # half the points is not "an increase"
    n = len(ws_p)
    half = [v * (1.1 if i < n // 2 else 0.9) for i, v in enumerate(ws_p)]
    assert not tr.c77_78(_sweeps(ws_p, half, ws_p, ws_s))[0]


def _bump(s_max, s_min, s_osc, p_max=12.0, p_min=-14.0, p_osc=6):
    def one(mx, mn, n):
        return {'rr_max_acc': mx, 'rr_min_acc': mn, 'rl_max_acc': 0.8 * mx,
                'rl_min_acc': 0.9 * mn, 'rr_osc': n, 'rl_osc': n}
    return {'thesis-full-car': {'bump': {'passive': one(p_max, p_min, p_osc),
                                         'semi_active': one(s_max, s_min, s_osc)}}}


def test_t72_needs_the_overshoot_undershoot_and_oscillation_count():
    ok, detail = tr.t72(_bump(11.0, -15.0, 6))
    assert ok and 'half-oscillations 6 vs 6' in detail and 'RL' in detail
    assert not tr.t72(_bump(11.0, -15.0, 4))[0]      # fewer oscillations
    assert not tr.t72(_bump(11.0, -13.0, 6))[0]      # undershoot smaller
    assert not tr.t72(_bump(8.0, -15.0, 6))[0]       # overshoot much smaller, not "slightly"
    assert not tr.t72(_bump(12.5, -15.0, 6))[0]      # overshoot larger


def test_t72_passive_holds_within_10_percent_and_reads_the_axle_map():
    t = dict(fc.TABLE_7_2_PASSIVE)
    near = {k: 1.05 * v for k, v in t.items()}
    far = dict(near, rr_max_acc=0.85 * t['rr_max_acc'])
    amap = {'m2': [30.0, 50.0], 'j_beta_ax': [5.343, 10.0], 'printed': [50.0, 5.343],
            'worst_error': [[0.05, 0.2], [0.15, 0.09]],
            'within_10_percent': [[30.0, 5.343], [50.0, 10.0]], 'targets': t}
    ok, detail = tr.t72_passive({'thesis-full-car': {'bump': {'passive': near},
                                                     'axle_map': amap}})
    assert ok
    assert '30 kg with J_beta_ax 5.343; 50 kg with J_beta_ax 10' in detail
    assert detail.endswith('is outside')
    assert not tr.t72_passive({'thesis-full-car': {'bump': {'passive': far}}})[0]
    inside = dict(amap, within_10_percent=[[50.0, 5.343]])
    assert tr._axle_map_note({'axle_map': inside}).endswith('is inside')
    assert tr._axle_map_note({}) == ''                 # a run from before the map


def test_red_full_bump_counts_the_half_oscillations():
    t = np.arange(0.0, 2.0, 1e-3)
    decay = np.exp(-t) * np.cos(2 * np.pi * 2 * t)   # nine half-oscillations (see
    acc = np.zeros((len(t), 4))                       # test_helpers_on_known_signals)
    acc[:, 3] = decay
    acc[:, 2] = 0.5 * decay
    out = fc.red_full_bump({'t': t, 'corner_acc': acc})
    assert out['rr_osc'] == out['rl_osc'] == ct.count_oscillations(decay, 1e-3) == 9
    assert out['rr_max_acc'] == pytest.approx(1.0) and out['rl_max_acc'] == pytest.approx(0.5)


@pytest.mark.parametrize('scn', ['full_car_road_sine_2cm', 'full_car_roll_sine_2cm',
                                 'full_car_bump_rr_20'])
def test_full_car_setup_follows_section_7_4(scn):
    """Four friction dampers under a = diag(k1|x1|, k1|x2|, k2|x3|, k2|x4|) (k1, k2 the App. D
    springs); the passive benchmark c = 400 N s/m at every corner, no pads."""
    s = batch.load(scn)
    assert all(s.nodes[f'/{c}/drive']['friction_enabled'] for c in ('fl', 'fr', 'rl', 'rr'))
    c = s.nodes['/controller']
    assert c['law'] == 'multivariable' and tuple(c['corners']) == (1.0,) * 4
    assert tuple(c['k_corner']) == (22000.0, 22000.0, 19000.0, 19000.0)
    p = batch.load(scn, 'passive')
    assert not any(p.nodes[f'/{c}/drive']['friction_enabled'] for c in ('fl', 'fr', 'rl', 'rr'))
    assert tuple(p.nodes['/plant']['full_car.c_corner']) == (400.0,) * 4


def test_full_car_sine_inputs_follow_eq_7_9_and_the_roll_text():
    """Road-following: 2 cm, left = right, the rear delayed by T = (a+b)/V (eq 7.9-7.10);
    roll: 2 cm, left against right, front = rear."""
    s = batch.load('full_car_road_sine_2cm')
    r, pl = s.nodes['/road'], s.nodes['/plant']
    assert r['mode'] == 'road_sine' and r['amplitude'] == 0.02
    assert r['wheelbase'] == pytest.approx(pl['full_car.a'] + pl['full_car.b'])
    r = batch.load('full_car_roll_sine_2cm').nodes['/road']
    assert (r['mode'], r['pattern'], r['amplitude']) == ('four_poster', 'roll', 0.02)
