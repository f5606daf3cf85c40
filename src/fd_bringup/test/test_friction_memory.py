"""Both readings of the frictional memory (model-notes §4/§10) on every shipped scenario, in
the batch engine: the runs stay bounded, the damper is a net energy sink at every corner, and
under reading (b) the friction power is positive only within tauL of a velocity reversal."""

import numpy as np
import pytest
from fd_bringup.batch import engine as batch
from fd_bringup.scenario import list_scenarios
from fd_drive.core import DriveParams

CASES = [(name, var) for name, _, variants in list_scenarios() for var in variants]
MEMORIES = ('normal_force', 'velocity_sign')
TAU_L = DriveParams().tau_l
#: a diverging run leaves this quickly (the transport-delay reading reached 8 cm RMS in the
#: full car with no viscous damping at the corners); a car's suspension travel is about this
WS_LIMIT = 0.15   # m


def _run(name, var, memory):
    scn = batch.load(name, None if var == 'default' else var,
                     {'drive': {'friction_memory': memory}})
    return batch.simulate(scn), scn


@pytest.mark.parametrize('memory', MEMORIES)
@pytest.mark.parametrize('name,var', CASES, ids=[f'{n}-{v}' for n, v in CASES])
def test_every_scenario_bounded_and_dissipative_under_both_readings(name, var, memory):
    run, scn = _run(name, var, memory)
    ws = run['working_space']
    assert np.all(np.isfinite(ws)) and np.all(np.isfinite(run['cg_acc']))
    assert np.max(np.abs(ws)) < WS_LIMIT
    # a semi-active damper is never a net energy source: the friction work over the run
    # (exchange steps, force and rate of the same step) is <= 0 at every corner
    fd = np.nan_to_num(run['friction_force'])
    work = np.sum(fd * run['working_space_rate'], axis=0) / scn.exchange_rate
    assert np.all(work <= 1e-9), work


@pytest.mark.parametrize('name', ['full_car_random_50', 'quarter_car_random_50',
                                  'full_car_roll_sine_2cm'])
def test_reading_b_positive_power_only_within_tau_l_of_a_reversal(name):
    """Under (b) the friction force lags the velocity, so Fd*x_dot > 0 occurs, but only for
    at most tauL after the last reversal of x_dot at that corner (the lag form bounds it by
    tauL*ln 2)."""
    run, _ = _run(name, 'default', 'velocity_sign')
    t = run['t']
    fd = run['friction_force']
    v = run['working_space_rate']
    n_pos = 0
    for j in range(4):
        if not np.any(np.isfinite(fd[:, j]) & (fd[:, j] != 0.0)):
            continue                          # corner without a pad (quarter car)
        s = np.sign(v[:, j])
        rev = np.concatenate(([True], (s[1:] != s[:-1]) & (s[1:] != 0.0)))
        t_rev = np.maximum.accumulate(np.where(rev, t, -np.inf))
        pos = fd[:, j] * v[:, j] > 0.0
        n_pos += int(pos.sum())
        assert np.all(t[pos] - t_rev[pos] <= TAU_L + 1e-9), name
    assert n_pos > 0                          # the memory does show
