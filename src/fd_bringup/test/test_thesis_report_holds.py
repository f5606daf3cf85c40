"""Checks of ``thesis-report.md`` rows that used to hold too easily, on synthetic inputs with
known answers: the chassis resonance of fig 3.4 ("about 3 Hz", against the usual 1.5 Hz),
"much smaller"/"much reduced" (Table 5.3, fig 5.23), the chattering amplitude of figs
4.22/4.27, and the "true by construction" notes of the rows a linear model or a law's own
definition decides."""

import math

import numpy as np
import pytest
from fd_bringup.studies import thesis_report as tr


def _fp_peak(f_peak, width=0.2):
    """A four-poster single-wheel result whose RR body/wheel ratio (1 Hz grid, 1-25 Hz) is a
    resonance curve peaking at ``f_peak``."""
    f = np.arange(1.0, 26.0)
    y = 1.0 / np.sqrt((1.0 - (f / f_peak) ** 2) ** 2 + (width * f / f_peak) ** 2)
    return {'thesis-four-poster': {'single_3mm': {'freq_hz': f.tolist(),
                                                  'rr_body_wheel': y.tolist()}}}


@pytest.mark.parametrize('f_peak, ok', [(1.5, False), (1.9, False), (2.1, False),
                                        (2.6, True), (3.0, True), (3.5, True)])
def test_c34_body_needs_the_peak_nearer_3_than_1p5_hz(f_peak, ok):
    # the grid alone (1 Hz steps) would put 1.9-2.4 Hz peaks at 2 Hz, which the old 2-4 Hz
    # window passed; the parabola through the neighbours refines it
    got, detail = tr.c34_body(_fp_peak(f_peak))
    assert got is ok, detail
    assert 'above 2.25 Hz' in detail


def test_refined_peak_of_a_parabola_is_exact():
    f = np.arange(0.0, 6.0)
    y = -(f - 2.3) ** 2
    assert tr._refined_peak(f, y, int(np.argmax(y))) == pytest.approx(2.3)
    assert tr._refined_peak(f, f, 5) == 5.0          # at the end of the grid: the grid value


def _bump(passive, *ctrl):
    q = {'input': {}, 'passive': {'max_acc': passive[0], 'min_acc': passive[1]}}
    for i, (a, b) in enumerate(ctrl):
        q[f'c{i}'] = {'max_acc': a, 'min_acc': b}
    return {'thesis-quarter-car': {'bump': q}}


def test_t53_needs_much_smaller_peaks():
    assert tr.t53(_bump((15.0, -18.0), (9.0, -11.0), (10.0, -12.0)))[0]   # 1.5x and more
    # smaller, but not "much": 10 % below passive
    ok, detail = tr.t53(_bump((15.0, -18.0), (13.5, -16.2)))
    assert not ok and '1.5 x' in detail
    # one of the two peaks only
    assert not tr.t53(_bump((15.0, -18.0), (9.0, -16.0)))[0]


def test_c523_needs_much_reduced():
    def rig(bl, ps):
        return {'pilot-rig': {'freq_hz': [1.0, 1.5, 2.0], 'balance_logic': [1.0, bl, 1.0],
                              'passive': [1.0, ps, 1.0]}}
    assert tr.c523(rig(1.2, 2.2))[0]
    assert not tr.c523(rig(2.0, 2.2))[0]             # 10 % reduced: not "much"


def _sm(rate1, rate2, ch1, ch2_after, ch2_before):
    def case(after, before):
        return {'acc_chatter_rms_after': after, 'acc_chatter_rms_before': before}
    return {'thesis-sliding-mode': {
        'free_1dof_smc': {'switch_rate': rate1}, 'free_2dof_smc': {'switch_rate': rate2},
        'phase_plane': {'cases': {'free_1dof_smc': case(ch1, 1.0),
                                  'free_2dof_smc': case(ch2_after, ch2_before)}}}}


def test_c422_needs_a_larger_chatter_amplitude_not_only_a_faster_one():
    assert tr.c422(_sm(45.0, 70.0, 4.0, 5.0, 1.0))[0]
    # faster switching but a smaller chatter: the amplitude is what the thesis says
    ok, detail = tr.c422(_sm(45.0, 70.0, 4.0, 3.0, 9.0))
    assert not ok and 'from C 3' in detail
    # no window from C in the 2-DOF run (JSON null): the stretch from the first reach to it
    ok, detail = tr.c422(_sm(45.0, 70.0, 4.0, None, 4.5))
    assert ok and 'first reach' in detail
    assert not tr.c422(_sm(45.0, 70.0, 4.0, None, 3.5))[0]
    assert not tr.c422(_sm(45.0, 70.0, 4.0, None, None))[0]
    assert not tr.c422(_sm(70.0, 45.0, 4.0, 5.0, 1.0))[0]     # the rate still counts


def test_linearity_rows_say_they_are_true_by_construction():
    f = [1.0, 2.0, 3.0, 3.3, 4.0]
    one = {'freq_hz': f, 'rr_body_wheel': [1.0, 1.2, 1.0, 0.9, 0.4],
           'thd_body': [0.001] * 5, 'thd_ws': [0.001] * 5}
    r = {'thesis-four-poster': {'single_3mm': one, 'single_5mm': one, 'single_7mm': one,
                                'roll_2.74mm': one, 'roll_4.11mm': one, 'roll_5.48mm': one,
                                'c_400': one}}
    for chk in (tr.c36_lin, tr.c311_lin, tr.c37_sine, tr.c315):
        ok, detail = chk(r)
        assert ok and 'true by construction' in detail, chk.__name__


def test_c413_phase_on_an_exact_logarithmic_decay_is_marked():
    theory = math.exp(-math.pi * 0.25 / math.sqrt(1.0 - 0.25 ** 2))
    r = {'thesis-sliding-mode': {'phase_plane': {'cases': {'free_1dof_passive': {
        'extrema_ratios': [theory] * 6, 'holds': False, 'reaches_before_slide': 4}}}}}
    ok, detail = tr.c413_phase(r)
    assert ok and 'true by construction' in detail
