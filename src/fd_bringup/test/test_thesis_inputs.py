"""The shipped thesis scenarios against the thesis's own passive results (model-notes §10).

The passive systems are linear and fully specified by Appendix D, so their responses measure
the road inputs whose equations the OCR lost: the pseudo-random road (th. 5.12) and the bump
(§5.3) were calibrated to them, and these tests hold the calibration on the batch engine (the
same bits as the graph). The targets below are the thesis's printed numbers, not numbers from
a run of this code. The residual viscous damping of the controlled runs is checked on the
scenarios' plant matrices.
"""

import math

import numpy as np
import pytest
from fd_bringup.batch import engine as batch
from fd_plant.core.models import linear_model
from fd_plant.core.params import (
    FULL_C_PASSIVE,
    FULL_C_RESIDUAL,
    QUARTER_ZETA_PASSIVE,
    QUARTER_ZETA_RESIDUAL,
    RESIDUAL_DAMPING_FRACTION,
)

RL, RR = 2, 3
PERIOD = 4.0          # s, one period 1/df of the pseudo-random road
RANDOM_RUN = 2 * PERIOD   # the studies' run: one period of run-in, statistics over the next


def _rms(x):
    x = np.asarray(x, dtype=float)
    return float(np.sqrt(np.mean(x * x)))


def _run(name, variant='passive', overrides=None, duration=RANDOM_RUN):
    return batch.simulate(batch.load(name, variant, overrides, duration=duration))


def _last_period(run):
    return np.asarray(run['t']) >= RANDOM_RUN - PERIOD - 1e-9


# ------------------------------------------------------------------ pseudo-random roads
def test_passive_quarter_car_on_the_chapter_5_road():
    """Tables 5.1-5.2: input RMS 1.88 cm; passive body acceleration 1.59 m/s^2 and working
    space 1.67 cm RMS (within 5 %)."""
    run = _run('quarter_car_random_50')
    m = _last_period(run)
    assert _rms(run['road'][m, RR]) == pytest.approx(0.0188, rel=0.005)
    assert _rms(run['cg_acc'][m]) == pytest.approx(1.59, rel=0.05)
    assert _rms(run['working_space'][m, RR]) == pytest.approx(0.0167, rel=0.05)


def test_passive_full_car_on_the_chapter_7_road():
    """Table 7.1: input RMS 0.71 cm (front wheels; the rear take it 4.229 m / V later);
    passive CG acceleration 0.78 m/s^2 and CG displacement 0.96 cm RMS (within 10 %)."""
    run = _run('full_car_random_50')
    m = _last_period(run)
    road = np.asarray(run['road'])[m]
    assert _rms(road[:, 0]) == pytest.approx(0.0071, rel=0.005)
    assert np.array_equal(road[:, 0], road[:, 1])                    # left = right
    assert _rms(run['cg_acc'][m]) == pytest.approx(0.78, rel=0.10)
    assert _rms(run['cg_disp'][m]) == pytest.approx(0.0096, rel=0.10)


def test_the_two_chapters_have_their_own_road_levels():
    qc = batch.load('quarter_car_random_50').nodes['/road']
    fc = batch.load('full_car_random_50').nodes['/road']
    assert qc['roughness_n'] == fc['roughness_n']              # one spectral exponent
    assert qc['harmonic_df'] == fc['harmonic_df'] == 0.25       # th. 5.12, legible
    assert qc['roughness_c'] != fc['roughness_c']


# --------------------------------------------------------------------------- bump
def _peaks(x):
    return float(np.max(x)), float(np.min(x))


def test_passive_quarter_car_bump_peaks():
    """Table 5.3, passive: body acceleration peaks 13.77 / -17.39 m/s^2 (within 10 %)."""
    run = _run('quarter_car_bump_20', duration=3.0)
    hi, lo = _peaks(run['cg_acc'])
    assert hi == pytest.approx(13.77, rel=0.10)
    assert lo == pytest.approx(-17.39, rel=0.10)


def test_the_bump_peaks_decide_for_the_literal_reading():
    """The geometric reading (0.09 s) misses Table 5.3's passive peaks by far more."""
    lit = _peaks(_run('quarter_car_bump_20', duration=3.0)['cg_acc'])
    geo = _peaks(_run('quarter_car_bump_20', overrides={'road': {'bump_reading': 'geometric'}},
                      duration=3.0)['cg_acc'])
    target = (13.77, -17.39)

    def err(p):
        return max(abs(a / b - 1.0) for a, b in zip(p, target))
    assert err(lit) < 0.10 < 0.2 < err(geo)


def test_passive_full_car_bump_peaks():
    """Table 7.2, passive, bump under the rear-right wheel: rear-left 10.87 / -15.18 m/s^2
    (within 10 %); the rear-right corner, which takes the bump, is within 15 %."""
    a = np.asarray(_run('full_car_bump_rr_20', duration=3.0)['corner_acc'])
    rl_hi, rl_lo = _peaks(a[:, RL])
    assert rl_hi == pytest.approx(10.87, rel=0.10)
    assert rl_lo == pytest.approx(-15.18, rel=0.10)
    rr_hi, rr_lo = _peaks(a[:, RR])
    assert rr_hi == pytest.approx(14.36, rel=0.15)
    assert rr_lo == pytest.approx(-15.61, rel=0.15)


#: Why the rear-right corner misses Table 7.2 by more than 10 % (measured on the batch engine,
#: passive, 3 s; STUDIES.md "Table 7.2" lists every reading tried). Rear-left and the
#: chapter 7 random road stay within 10 % under every reading below that keeps them.
RR_BUMP_XFAIL = (
    'rear-right peaks 12.31 / -14.05 m/s^2 against Table 7.2 14.36 / -15.61 (-14 % / -10.0 %; '
    'rear-left 11.31 / -15.03, +4 % / -1 %). The gap is in the rear-axle model, not the input '
    '(the literal bump is fixed by Table 5.3; the geometric one gives 10.57 / -12.15; peaks '
    'converge to 12.28 / -14.00 at 10 us): the rigid axle with J_beta_ax = 5.343 kg m^2 as '
    'printed in App. D (a 30 kg rod of length E), the body corner at +-E/2 above the axle '
    'ends (P, eq. A.5, lost in the OCR) and literal a/b. No reading the thesis supports '
    'closes it: J_beta_ax = m2 E^2/12 = 8.906 gives 13.17 / -13.89 (-8 % / -11 %), reading A '
    'of a/b 5.27 / -3.96, the unilateral tyre 12.31 / -12.73, c0 = 0 12.36 / -14.24, the '
    'bump on FR then RR 12.16 / -14.20, corners swapped 11.31 / -15.03, rear springs inboard '
    'of the tyres 11.5-12.0 / -14.0 to -14.3, and an independent model gives the shipped '
    'peaks; only J_beta_ax tuned to about 10 kg m^2 (not a thesis value), an axle mass of '
    '30 kg (the one that makes the printed J_beta_ax a rod of length E; App. D prints 50 kg) '
    'or the front and rear spring rates swapped (against Table 3.1) brings all four peaks '
    'within 10 %')


@pytest.mark.xfail(strict=True, reason=RR_BUMP_XFAIL)
def test_passive_full_car_bump_rear_right_within_10_percent():
    a = np.asarray(_run('full_car_bump_rr_20', duration=3.0)['corner_acc'])
    rr_hi, rr_lo = _peaks(a[:, RR])
    assert rr_hi == pytest.approx(14.36, rel=0.10)
    assert rr_lo == pytest.approx(-15.61, rel=0.10)


#: The readings of the rear axle, the input and the tyre that the thesis text leaves open
#: (model-notes §2.5, §3.4; App. D), as batch overrides: none brings both rear-right peaks
#: within 10 % of Table 7.2 (the reason of the xfail above).
RR_READINGS = {
    'J_beta_ax = m2 E^2/12': {'plant': {'full_car': {'j_beta_ax': 50.0 * 1.462 ** 2 / 12}}},
    'a/b reading A (wheelbase 2.5 m)': {'plant': {'full_car': {'b': 1.475,
                                                               'wheelbase_for_delay': 2.5}}},
    'geometric bump': {'road': {'bump_reading': 'geometric'}},
    'unilateral tyre': {'plant': {'full_car': {'tyre_model': 'unilateral'}}},
    'no tyre damping': {'plant': {'full_car': {'c0': 0.0}}},
    'bump on FR, then RR': {'road': {'bump_corners': 'fr', 'bump_follow': True}},
}


@pytest.mark.parametrize('reading', list(RR_READINGS))
def test_no_open_reading_brings_the_rear_right_bump_within_10_percent(reading):
    scn = batch.load('full_car_bump_rr_20', 'passive', RR_READINGS[reading], duration=3.0)
    a = np.asarray(batch.simulate(scn)['corner_acc'])
    hi, lo = _peaks(a[:, RR])
    assert max(abs(hi / 14.36 - 1.0), abs(lo / -15.61 - 1.0)) > 0.10


def _independent_bump_peaks(spring_lever=None, dt=2e-5):
    """Passive RR/RL corner-acceleration peaks (max, min, max, min) of the literal bump under
    the rear-right wheel, from a 7-DOF model written here from model-notes §2 (Appendix D
    values, literal a/b, corners and axle ends at +-E/2) and integrated by scipy's ``lsim``
    at ``dt``: nothing of the plant package. ``spring_lever`` [m] puts the rear springs,
    dampers and body corners at +-spring_lever while the tyres stay at the axle ends (+-E/2),
    a geometry the 8-point P of eq. A.5 cannot express (the rear springs inboard)."""
    from scipy.signal import lsim
    m, m1, m2, ja, jb, jax = 1020.0, 14.17, 50.0, 1859.0, 471.0, 5.343
    k1, k2, k0, c, c0, a, b, e = 22000.0, 19000.0, 148000.0, 400.0, 20.0, 1.025, 3.204, 1.462
    h = e / 2
    s = h if spring_lever is None else float(spring_lever)
    # q = z, z5, z6, z_ax, alpha, beta, beta_ax; body points above the springs, spring
    # bottoms, tyre tops
    body = np.array([[1, 0, 0, 0, a, h, 0], [1, 0, 0, 0, a, -h, 0],
                     [1, 0, 0, 0, -b, s, 0], [1, 0, 0, 0, -b, -s, 0]], float)
    low = np.array([[0, 1, 0, 0, 0, 0, 0], [0, 0, 1, 0, 0, 0, 0],
                    [0, 0, 0, 1, 0, 0, s], [0, 0, 0, 1, 0, 0, -s]], float)
    tyre = np.array([[0, 1, 0, 0, 0, 0, 0], [0, 0, 1, 0, 0, 0, 0],
                     [0, 0, 0, 1, 0, 0, h], [0, 0, 0, 1, 0, 0, -h]], float)
    d = body - low
    kk = d.T @ np.diag([k1, k1, k2, k2]) @ d + k0 * tyre.T @ tyre
    cc = c * d.T @ d + c0 * tyre.T @ tyre
    mi = np.linalg.inv(np.diag([m, m1, m1, m2, ja, jb, jax]))
    a_ss = np.block([[np.zeros((7, 7)), np.eye(7)], [-mi @ kk, -mi @ cc]])
    b_ss = np.block([[np.zeros((7, 8))], [mi @ (k0 * tyre.T), mi @ (c0 * tyre.T)]])
    t = np.arange(0.0, 3.0, dt)
    tb, hb = 0.5 / (2 * 20 / 3.6), 0.05          # literal bump: L_b / (2 V), 5 cm
    on = (t >= 0.1) & (t <= 0.1 + tb)
    u = np.zeros((len(t), 8))
    u[:, 3] = np.where(on, hb * np.sin(np.pi * (t - 0.1) / tb), 0.0)
    u[:, 7] = np.where(on, hb * np.pi / tb * np.cos(np.pi * (t - 0.1) / tb), 0.0)
    _, y, _ = lsim((a_ss, b_ss, body @ a_ss[7:], body @ b_ss[7:]), u, t)
    return (*_peaks(y[:, RR]), *_peaks(y[:, RL]))


def test_the_rear_right_gap_is_not_in_the_implementation():
    """The shipped passive bump peaks are those of a 7-DOF model built independently of the
    plant package (within 1 %): the gap to Table 7.2 lies in the thesis's model as printed,
    not in the code."""
    a = np.asarray(_run('full_car_bump_rr_20', duration=3.0)['corner_acc'])
    shipped = (*_peaks(a[:, RR]), *_peaks(a[:, RL]))
    assert shipped == pytest.approx(_independent_bump_peaks(), rel=0.01)


@pytest.mark.parametrize('lever', [0.4, 0.5, 0.6, 0.65])
def test_rear_springs_inboard_of_the_tyres_do_not_close_the_gap(lever):
    """Neither does a rear axle whose springs (and the body corners above them) sit inboard
    of the tyres, which the 8-point P cannot express: the rear-right peaks move further from
    Table 7.2."""
    hi, lo, _, _ = _independent_bump_peaks(lever, dt=5e-5)
    assert max(abs(hi / 14.36 - 1.0), abs(lo / -15.61 - 1.0)) > 0.10


def test_the_axle_mass_implied_by_the_printed_axle_inertia_closes_the_gap():
    """Not a thesis reading, a consistency hypothesis (STUDIES.md, Table 7.2): with the
    30 kg axle for which the printed J_beta_ax = 5.343 kg m^2 is m2 E^2/12 (App. D prints
    m2 = 50 kg), all four passive bump peaks fall within 10 % of Table 7.2."""
    assert abs(30.0 * 1.462 ** 2 / 12 - 5.343) < 1e-3
    scn = batch.load('full_car_bump_rr_20', 'passive', {'plant': {'full_car': {'m2': 30.0}}},
                     duration=3.0)
    a = np.asarray(batch.simulate(scn)['corner_acc'])
    for col, (t_hi, t_lo) in ((RR, (14.36, -15.61)), (RL, (10.87, -15.18))):
        hi, lo = _peaks(a[:, col])
        assert abs(hi / t_hi - 1.0) < 0.10 and abs(lo / t_lo - 1.0) < 0.10, (col, hi, lo)


# ------------------------------------------------------- residual viscous damping
def _wheel_zetas(plant_values):
    lm = linear_model(batch.plant_model_params(plant_values))
    lam = np.linalg.eigvals(lm.a)
    lam = lam[lam.imag > 0.0]
    return sorted(-v.real / abs(v) for v in lam if abs(v) > 2 * math.pi * 10.0)


@pytest.mark.parametrize('name', ['quarter_car_random_50', 'quarter_car_bump_20'])
def test_quarter_car_scenarios_residual_damping(name):
    ctrl = batch.load(name).nodes['/plant']
    pas = batch.load(name, 'passive').nodes['/plant']
    assert ctrl['quarter_car.zeta'] == pytest.approx(QUARTER_ZETA_RESIDUAL)
    assert pas['quarter_car.zeta'] == pytest.approx(QUARTER_ZETA_PASSIVE)
    (zc,), (zp,) = _wheel_zetas(ctrl), _wheel_zetas(pas)
    assert zc / zp == pytest.approx(RESIDUAL_DAMPING_FRACTION, rel=0.02)


@pytest.mark.parametrize('name', ['full_car_random_50', 'full_car_bump_rr_20',
                                  'full_car_road_sine_2cm', 'full_car_roll_sine_2cm',
                                  'car_rr_sine_7mm'])
def test_full_car_scenarios_residual_damping(name):
    """Every friction corner keeps 0.4 of the passive damper (the quarter car's fraction),
    every corner without a pad the passive 400 N*s/m."""
    scn = batch.load(name)
    c = scn.nodes['/plant']['full_car.c_corner']
    for j, fqn in enumerate(batch.DRIVE_FQNS):
        pad = scn.nodes[fqn]['friction_enabled']
        assert c[j] == pytest.approx(FULL_C_RESIDUAL if pad else FULL_C_PASSIVE), (name, j)
    pas = batch.load(name, 'passive').nodes['/plant']
    assert tuple(pas['full_car.c_corner']) == (FULL_C_PASSIVE,) * 4
    if all(scn.nodes[f]['friction_enabled'] for f in batch.DRIVE_FQNS):
        c0 = dict(scn.nodes['/plant'], **{'full_car.c_corner': [0.0] * 4})
        for zc, zp, z0 in zip(_wheel_zetas(scn.nodes['/plant']), _wheel_zetas(pas),
                              _wheel_zetas(c0)):
            assert (zc - z0) / (zp - z0) == pytest.approx(RESIDUAL_DAMPING_FRACTION, rel=0.02)


# --------------------------------------------------------------------------- supply
@pytest.mark.parametrize('supply', ['per_node', 'shared'])
def test_supply_holds_the_cracking_pressure_in_a_controlled_run(supply):
    """§4.2.2's relief valve always open, also with one pump for four valves (§7.2)."""
    scn = batch.load('full_car_random_50', duration=0.6)
    pc = scn.nodes['/rr/drive']['cracking_pressure']
    run = batch.simulate(scn, supply=supply)
    ps = np.asarray(run['supply_pressure'])
    assert np.all(np.abs(ps - pc) <= 1e5)
    assert np.any(np.asarray(run['normal_force']) > 0.0)
