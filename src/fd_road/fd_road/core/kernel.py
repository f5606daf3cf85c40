"""Compiled numerics of the road: the two-track sum of sines of the random modes.

For the pseudo_random and iso8608 modes ``z(t) = sum_i a_i sin(w_i t + phi_i)`` per track is
evaluated as ``sum_i [sin(w_i t) A_i + cos(w_i t) B_i]`` with the coefficient matrix of
:class:`~fd_road.core.model.RoadModel` (``A = a cos phi``, ``B = a sin phi``; for the rate
``A' = -a w sin phi``, ``B' = a w cos phi``), front corners at ``t``, rear corners at
``t - T``. Explicit loops (lines summed in order ``i = 0, 1, ...``), compiled with numba when
it is installed and plain Python otherwise (:func:`fd_common.jit.compile_kernel`): the road
node's :meth:`RoadModel.sample` and the batch engine's :meth:`RoadModel.sample_each` both call
:func:`harmonic_one`, so they give the same bits.

Coefficient matrix ``m`` (float64, ``(2N, 4)``): rows ``0..N-1`` multiply ``sin(w t)``, rows
``N..2N-1`` multiply ``cos(w t)``; columns ``zL, zR, zdL, zdR`` [m, m, m/s, m/s].
"""

from __future__ import annotations

import math

from fd_common.jit import compile_kernel

__all__ = ['harmonic_one', 'harmonic_each']


def _track(t, omega, m):
    """``(zL, zR, zdL, zdR)`` of one axle at time ``t`` [s] [m, m, m/s, m/s]."""
    n = omega.shape[0]
    zl = 0.0
    zr = 0.0
    dl = 0.0
    dr = 0.0
    for i in range(n):
        th = omega[i] * t
        s = math.sin(th)
        c = math.cos(th)
        zl += s * m[i, 0] + c * m[n + i, 0]
        zr += s * m[i, 1] + c * m[n + i, 1]
        dl += s * m[i, 2] + c * m[n + i, 2]
        dr += s * m[i, 3] + c * m[n + i, 3]
    return zl, zr, dl, dr


def _harmonic_one(t, omega, m, delay, rear_zero, z, zd):
    """Road at the four corners at time ``t`` [s] into ``z`` [m] and ``zd`` [m/s] (4,),
    FL, FR, RL, RR; the rear axle at ``t - delay``, zero before ``delay`` if ``rear_zero``."""
    zl, zr, dl, dr = track(t, omega, m)
    z[0] = zl
    z[1] = zr
    zd[0] = dl
    zd[1] = dr
    if rear_zero and t < delay:
        z[2] = 0.0
        z[3] = 0.0
        zd[2] = 0.0
        zd[3] = 0.0
    else:
        zl, zr, dl, dr = track(t - delay, omega, m)
        z[2] = zl
        z[3] = zr
        zd[2] = dl
        zd[3] = dr


def _harmonic_each(ts, omega, m, delay, rear_zero, z, zd):
    """:func:`harmonic_one` at each time ``ts[k]`` [s] into the rows ``z[k]``, ``zd[k]``."""
    for k in range(ts.shape[0]):
        harmonic_one(ts[k], omega, m, delay, rear_zero, z[k], zd[k])


track = compile_kernel(_track)
harmonic_one = compile_kernel(_harmonic_one)
harmonic_each = compile_kernel(_harmonic_each)
