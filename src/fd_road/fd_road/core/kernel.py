"""Compiled numerics of the road: the two-track sum of sines of the random modes.

For the pseudo_random and iso8608 modes ``z(t) = sum_i a_i sin(w_i t + phi_i)`` per track is
evaluated as ``sum_i [sin(w_i t) A_i + cos(w_i t) B_i]`` with the coefficient matrix of
:class:`~fd_road.core.model.RoadModel` (``A = a cos phi``, ``B = a sin phi``; for the rate
``A' = -a w sin phi``, ``B' = a w cos phi``), front corners at ``t``, rear corners at
``t - T``. Explicit loops (lines summed in order ``i = 0, 1, ...``), compiled with numba when
it is installed and plain Python otherwise (:func:`fd_common.jit.compile_kernel`): the road
node's :meth:`RoadModel.sample` and the batch engine's :meth:`RoadModel.sample_each` both call
the same ``*_one`` kernel, so they give the same bits.

Two evaluations of the same sums:

direct (:func:`harmonic_one`, :func:`harmonic_each`)
    ``sin(w_i t)`` and ``cos(w_i t)`` of every line: N transcendental pairs per track. Any
    frequencies.
rotation (:func:`rotation_one`, :func:`rotation_each`)
    For harmonic lines ``w_i = (k0 + i) w1``, i = 0..N-1 (the roads' lines ``f_i = i df``, or
    ``k dn V`` with the lowest lines omitted), from the exact pair of the first line,
    ``sin(w_0 t), cos(w_0 t)``, and of the spacing, ``s1 = sin(w1 t), c1 = cos(w1 t)``, by the
    angle-addition recurrence ``s_(i+1) = s_i c1 + c_i s1``, ``c_(i+1) = c_i c1 - s_i s1``:
    one transcendental pair per track when ``k0 = 1`` (``w_0 = w1``), two otherwise. Stateless
    in time (every evaluation starts again from the exact pairs at ``t``), so there is no drift
    in time and node and batch still agree bit for bit.

    Error against the direct evaluation (``u = 2^-53``): each rotation adds at most a few ``u``
    to the error of the pair ``(s_i, c_i)`` (it is a product of unit complex numbers), and the
    angles ``w_0 t + i w1 t`` and ``w_i t`` differ by the rounding of the arguments and of the
    frequencies, a few ``u |w_i t|``. Since ``|s A + c B| <= |(s, c)| |a|``,

        ``|z_rot - z_direct| <= 8 u sum_i |a_i| (i + 1 + |w_i t|)``

    and the same with ``|a_i w_i|`` for ``zd`` (tested in ``test_core_kernel.py``; the
    observed differences stay below a third of it). The ``|w_i t|`` term is rounding of the
    angles that the direct sum has too: against the exact sum at the stored frequencies both
    evaluations err by a few ``1e-13 sum|a|`` for chapter 7's 100 lines (25 Hz) at t = 300 s,
    far below anything physical.

Coefficient matrix ``m`` (float64, ``(2N, 4)``): rows ``0..N-1`` multiply ``sin(w t)``, rows
``N..2N-1`` multiply ``cos(w t)``; columns ``zL, zR, zdL, zdR`` [m, m, m/s, m/s].
"""

from __future__ import annotations

import math

from fd_common.jit import compile_kernel

__all__ = ['harmonic_one', 'harmonic_each', 'rotation_one', 'rotation_each']


def _track(t, omega, m):
    """``(zL, zR, zdL, zdR)`` of one axle at time ``t`` [s] [m, m, m/s, m/s] (direct)."""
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


def _track_rotation(t, w_first, w_step, m):
    """:func:`_track` of the harmonic lines ``w_first + i w_step`` [rad/s] by the recurrence."""
    n = m.shape[0] // 2
    th = w_first * t
    s = math.sin(th)
    c = math.cos(th)
    if w_step == w_first:   # lines k w1, k = 1..N: the first pair is the step
        s1 = s
        c1 = c
    else:
        th = w_step * t
        s1 = math.sin(th)
        c1 = math.cos(th)
    zl = 0.0
    zr = 0.0
    dl = 0.0
    dr = 0.0
    for i in range(n):
        zl += s * m[i, 0] + c * m[n + i, 0]
        zr += s * m[i, 1] + c * m[n + i, 1]
        dl += s * m[i, 2] + c * m[n + i, 2]
        dr += s * m[i, 3] + c * m[n + i, 3]
        s, c = s * c1 + c * s1, c * c1 - s * s1
    return zl, zr, dl, dr


def _put_axle(z, zd, j, zl, zr, dl, dr):
    """One axle's heights and rates into ``z[j:j+2]`` [m] and ``zd[j:j+2]`` [m/s]."""
    z[j] = zl
    z[j + 1] = zr
    zd[j] = dl
    zd[j + 1] = dr


def _harmonic_one(t, omega, m, delay, rear_zero, z, zd):
    """Road at the four corners at time ``t`` [s] into ``z`` [m] and ``zd`` [m/s] (4,),
    FL, FR, RL, RR; the rear axle at ``t - delay``, zero before ``delay`` if ``rear_zero``."""
    zl, zr, dl, dr = track(t, omega, m)
    put_axle(z, zd, 0, zl, zr, dl, dr)
    if rear_zero and t < delay:
        put_axle(z, zd, 2, 0.0, 0.0, 0.0, 0.0)
    else:
        zl, zr, dl, dr = track(t - delay, omega, m)
        put_axle(z, zd, 2, zl, zr, dl, dr)


def _harmonic_each(ts, omega, m, delay, rear_zero, z, zd):
    """:func:`harmonic_one` at each time ``ts[k]`` [s] into the rows ``z[k]``, ``zd[k]``."""
    for k in range(ts.shape[0]):
        harmonic_one(ts[k], omega, m, delay, rear_zero, z[k], zd[k])


def _rotation_one(t, w_first, w_step, m, delay, rear_zero, z, zd):
    """:func:`harmonic_one` for the harmonic lines ``w_first + i w_step`` [rad/s], by the
    rotation recurrence (one or two transcendental pairs per axle instead of N)."""
    zl, zr, dl, dr = track_rotation(t, w_first, w_step, m)
    put_axle(z, zd, 0, zl, zr, dl, dr)
    if rear_zero and t < delay:
        put_axle(z, zd, 2, 0.0, 0.0, 0.0, 0.0)
    else:
        zl, zr, dl, dr = track_rotation(t - delay, w_first, w_step, m)
        put_axle(z, zd, 2, zl, zr, dl, dr)


def _rotation_each(ts, w_first, w_step, m, delay, rear_zero, z, zd):
    """:func:`rotation_one` at each time ``ts[k]`` [s] into the rows ``z[k]``, ``zd[k]``."""
    for k in range(ts.shape[0]):
        rotation_one(ts[k], w_first, w_step, m, delay, rear_zero, z[k], zd[k])


put_axle = compile_kernel(_put_axle)
track = compile_kernel(_track)
harmonic_one = compile_kernel(_harmonic_one)
harmonic_each = compile_kernel(_harmonic_each)
track_rotation = compile_kernel(_track_rotation)
rotation_one = compile_kernel(_rotation_one)
rotation_each = compile_kernel(_rotation_each)
