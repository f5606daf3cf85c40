"""Residual viscous damping at the friction corners: one reading for both car models.

The thesis keeps a viscous term beside the friction forces (eq 3.3, §8.2.1) and gives one
value for it, §4.4's zeta 0.1 against the passive 0.25. Read as a fraction (0.4) of the passive
damper, it is zeta 0.1 in the quarter car and 160 N*s/m per corner in the 7-DOF car. Checked
here on the damping ratios of the wheel modes, from the eigenvalues of the model matrices.
"""

import dataclasses
import math

import numpy as np
import pytest
from fd_plant.core.models import linear_model
from fd_plant.core.params import (
    FULL_C_PASSIVE,
    FULL_C_RESIDUAL,
    PRESETS,
    QUARTER_ZETA_PASSIVE,
    QUARTER_ZETA_RESIDUAL,
    RESIDUAL_DAMPING_FRACTION,
    FullCarParams,
    QuarterCarParams,
)

WHEEL_MODES_ABOVE_HZ = 10.0   # body modes are below 3 Hz, wheel/axle modes above 12 Hz


def wheel_modes(params):
    """(frequency [Hz], damping ratio -Re/|lambda|) of the modes above 10 Hz, by frequency."""
    lam = np.linalg.eigvals(linear_model(params).a)
    lam = lam[lam.imag > 0.0]
    out = sorted((abs(v) / (2 * math.pi), -v.real / abs(v)) for v in lam)
    return [m for m in out if m[0] > WHEEL_MODES_ABOVE_HZ]


def test_one_fraction_for_both_models():
    assert RESIDUAL_DAMPING_FRACTION == pytest.approx(0.1 / 0.25)            # §4.4
    assert QUARTER_ZETA_RESIDUAL == pytest.approx(0.1)
    assert FULL_C_RESIDUAL == pytest.approx(RESIDUAL_DAMPING_FRACTION * FULL_C_PASSIVE)
    qp, qc = PRESETS['quarter_appendix_d'], PRESETS['quarter_appendix_d_controlled']
    assert qp.zeta == QUARTER_ZETA_PASSIVE and qc.zeta == QUARTER_ZETA_RESIDUAL
    assert qc.c / qp.c == pytest.approx(RESIDUAL_DAMPING_FRACTION)
    fp, fc = PRESETS['orion_literal'], PRESETS['orion_literal_controlled']
    assert fp.c_corner == (FULL_C_PASSIVE,) * 4
    assert fc.c_corner == (FULL_C_RESIDUAL,) * 4


def test_quarter_car_wheel_hop_damping_ratio():
    """Light damping, wheel on ks + kt: zeta_hop = c_v / (2 sqrt((ks + kt) M2)), c0 = 0."""
    for p in (PRESETS['quarter_appendix_d'], PRESETS['quarter_appendix_d_controlled']):
        (f, zeta), = wheel_modes(p)
        assert f == pytest.approx(math.sqrt((p.ks + p.kt) / p.m2) / (2 * math.pi), rel=0.02)
        assert zeta == pytest.approx(p.c / (2 * math.sqrt((p.ks + p.kt) * p.m2)), rel=0.03)
    (_, zp), = wheel_modes(PRESETS['quarter_appendix_d'])
    (_, zc), = wheel_modes(PRESETS['quarter_appendix_d_controlled'])
    assert zc == pytest.approx(0.08, abs=0.002)
    assert zc / zp == pytest.approx(RESIDUAL_DAMPING_FRACTION, rel=0.02)


def test_full_car_front_wheel_hop_damping_ratio():
    """Front wheel on k1 + k0 with c + c0: zeta = (c + c0) / (2 sqrt((k1 + k0) m1))."""
    p = PRESETS['orion_literal_controlled']
    front = [m for m in wheel_modes(p) if 16.0 < m[0] < 19.0]
    assert len(front) == 2
    expect = (FULL_C_RESIDUAL + p.c0) / (2 * math.sqrt((p.k1 + p.k0) * p.m1))
    for _, zeta in front:
        assert zeta == pytest.approx(expect, rel=0.03)
        assert zeta == pytest.approx(0.058, abs=0.002)


@pytest.mark.parametrize('model', ['quarter_car', 'full_car'])
def test_suspension_share_of_wheel_damping_is_the_residual_fraction(model):
    """Damping ratios are linear in the dampers to first order: the suspension's share of
    each wheel mode's damping (total minus the tyre's c0 share) scales by the fraction."""
    if model == 'quarter_car':
        base = QuarterCarParams()
        passive, residual, none = (dataclasses.replace(base, zeta=z) for z in (
            QUARTER_ZETA_PASSIVE, QUARTER_ZETA_RESIDUAL, 0.0))
    else:
        base = FullCarParams()
        passive, residual, none = (dataclasses.replace(base, c_corner=(c,) * 4) for c in (
            FULL_C_PASSIVE, FULL_C_RESIDUAL, 0.0))
    mp, mr, m0 = wheel_modes(passive), wheel_modes(residual), wheel_modes(none)
    assert len(mp) == len(mr) == len(m0) == (1 if model == 'quarter_car' else 4)
    for (_, zp), (_, zr), (_, z0) in zip(mp, mr, m0):
        assert (zr - z0) / (zp - z0) == pytest.approx(RESIDUAL_DAMPING_FRACTION, rel=0.02)
    if model == 'full_car':
        # without the residual term only the tyre's 20 N*s/m damps the wheels
        assert max(z for _, z in m0) < 0.012
        assert min(z for _, z in mr) > 0.04
