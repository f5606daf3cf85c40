"""The compiled inner loop of the batch engine: exchange steps between two controller samples.

:func:`run_steps` advances the coupled plant and drives over the exchange steps
``k0 <= k < k1`` with the valve currents held (one controller period), in exactly the order of
the lockstep graph (:mod:`fd_bringup.batch.engine`, steps 2, 4 and 5; the road (step 1) is sampled
beforehand with :meth:`~fd_road.core.RoadModel.sample_each` and the controller (step 3) runs
in Python between two calls). For each step ``k``:

1. plant outputs ``y = [C D] v`` (:func:`fd_plant.core.kernel.matvec`);
2. every active drive ``j``: ``fd, fn =`` :func:`fd_drive.core.kernel.drive_output` at the
   working-space rate ``y[wsr + j]``; ``fd = 0`` where friction is disabled; then the drives
   over the exchange period with the spool targets ``kz_j * i_j`` held:
   :func:`fd_drive.core.kernel.drives_advance` (their substeps interleaved, each drive with
   the bits of its own :func:`fd_drive.core.kernel.drive_advance`) when two or more drives
   share one substep count and length, else :func:`~fd_drive.core.kernel.drive_advance` per
   drive;
3. plant inputs ``[z0_k; z0_dot_k; fd]`` and the plant step
   :func:`fd_plant.core.kernel.advance`.

These are the very kernels that :class:`~fd_drive.core.Drive` and
:class:`~fd_plant.core.Plant` call in the drive and plant nodes, so a batch run stays
bit-identical to the lockstep graph. Every exchange step whose index is a multiple of
``record_every`` is written to the record arrays (row ``k // record_every``: the plant outputs
``rec_y`` and the planes of the record block ``rs``, :data:`RS_SIGNALS`), with the same
meaning as in :func:`fd_bringup.batch.engine.simulate`.

:func:`run_periods` is the same loop with the controller inside: on the controller steps
the compiled controller sample (:func:`fd_controller.core.kernel.sample`, bit for bit
:meth:`fd_controller.core.Controller.update`) on the working spaces of the step, then the
currents the drives apply (the drive node's clip and stuck-valve fault), so that one call
advances many controller periods (ideal sensor, laws that read no plant state; the batch
engine takes :func:`run_steps` otherwise).

Compiled with numba when it is installed (:func:`fd_common.jit.compile_kernel`), plain
Python otherwise. Both loops share the two halves of an exchange step around the controller
(``_begin_step``: history room and plant outputs; ``_end_step``: record row, drives, plant
step), which numba inlines into the loops (as the drive kernels that take arrays are inlined
into them: a compiled call updates the reference count of every array argument, a locked
instruction each, and calls with more than 30 arguments go through a tuple; together that was
about a third of a full-car step). Per-drive values travel as the columns of ``dv``
(``DV_*``), the record signals as the planes of ``rs``, to keep the calls short. numba's disk
cache is keyed on this file only, so every compiled function here is a closure over a
fingerprint of the kernel modules it calls: an edit of those gives a new cache key and a
recompilation, never a stale inlined copy.
"""

from __future__ import annotations

import hashlib
import math
from pathlib import Path

import numpy as np
from fd_common.jit import COMPILED, compile_kernel
from fd_controller.core import kernel as ck
from fd_controller.core import laws as claws
from fd_drive.core import kernel as dk
from fd_plant.core import kernel as pk

__all__ = ['run_steps', 'run_periods', 'clock', 'FINGERPRINT', 'RS_SIGNALS', 'N_RS', 'N_DV',
           'DV_KZ', 'DV_TAU', 'DV_QP', 'DV_FRIC', 'DV_H', 'DV_RATED', 'DV_STUCK',
           'DV_STUCK_I', 'DV_ZT']

#: the record block ``rs`` (N_RS, rows, 4): its signals in order (the run dict's names, and
#: ``held``, the road rate of step k-1)
RS_SIGNALS = ('road', 'road_rate', 'friction_force', 'normal_force', 'current', 'fn_demand',
              'actuator_pressure', 'supply_pressure', 'hydraulic_power',
              'working_space_measured', 'held')
N_RS = len(RS_SIGNALS)
(RS_ROAD, RS_ROAD_RATE, RS_FD, RS_FN, RS_CUR, RS_DEM, RS_PA, RS_PS, RS_PW, RS_MEAS,
 RS_HELD) = range(N_RS)
#: the per-drive values ``dv`` (4, N_DV): spool gain kz [m/A], pad delay tau_l [s], pump
#: flow [m^3/s], friction enabled (1.0/0.0), substep h [s], rated current [A], stuck valve
#: (1.0/0.0) and its current [A]; DV_ZT is scratch (the spool target of the step [m])
(DV_KZ, DV_TAU, DV_QP, DV_FRIC, DV_H, DV_RATED, DV_STUCK, DV_STUCK_I, DV_ZT) = range(9)
N_DV = 9


def _fingerprint() -> int:
    """63-bit hash of the sources of the kernel modules :func:`run_steps` calls."""
    h = hashlib.sha256()
    for mod in (dk, pk, ck, claws):
        h.update(Path(mod.__file__).read_bytes())
    return int.from_bytes(h.digest()[:8], 'little') >> 1


FINGERPRINT = _fingerprint()


def _inline(fn):
    # inlined into the loops by numba (its IR: the same operations, no call per step); a
    # function called per step takes at most 30 arguments, since Python passes more through
    # a tuple, which numba neither inlines nor passes cheaply
    if not COMPILED:
        return fn
    from numba import njit  # noqa: PLC0415 (numba optional: imported only when compiling)
    return njit(cache=True, nogil=True, inline='always')(fn)


def _make_parts(fingerprint: int):
    # the two halves of an exchange step that both loops share, closures over the
    # fingerprint like the loops (their own cache must not outlive an edit of the kernels
    # they call); the loops call them as module globals, so the loops' cache keys stay the
    # fingerprint alone
    def _begin_step(act, ht, hv, hidx, nsub, cd, v, y):
        """Reserve the normal-force history of every active drive (False, and nothing done,
        when one has no room), then the plant outputs ``y = [C D] v``."""
        if fingerprint < 0:      # never: the fingerprint only keys the compiled cache
            return False
        for a in range(act.shape[0]):
            j = act[a]
            if not dk.hist_reserve(ht[j], hv[j], hidx[j], nsub[j]):
                return False
        pk.matvec(cd, v, y)
        return True

    def _end_step(k, record_every, f, v, tmp, y, plant_substeps, wsr0, z_road, zd_road,
                  k_road, act, st, c, sp, nsub, ht, hv, hidx, fp, dv, w, uniform,
                  applied, fn_dem, held, fd, rec_y, rs):
        """The rest of step ``k`` with the currents ``applied`` held: the record row (when
        ``k % record_every == 0``), the drives, the plant inputs and the plant step.

        ``w`` (4, 6) is scratch; ``uniform``: the active drives share one substep count and
        length and are two or more, so their substeps run interleaved
        (:func:`fd_drive.core.kernel.drives_advance`, the same bits as one
        :func:`fd_drive.core.kernel.drive_advance` per drive)."""
        if fingerprint < 0:      # never: the fingerprint only keys the compiled cache
            return
        nx = v.shape[0] - 12
        rec = k % record_every == 0
        i = k // record_every
        r = k - k_road
        if rec:
            for m in range(y.shape[0]):
                rec_y[i, m] = y[m]
            for j in range(4):
                rs[RS_ROAD, i, j] = z_road[r, j]
                rs[RS_ROAD_RATE, i, j] = zd_road[r, j]
                rs[RS_HELD, i, j] = held[j]
                rs[RS_CUR, i, j] = applied[j]
                rs[RS_DEM, i, j] = fn_dem[j]
        na = act.shape[0]
        for a in range(na):
            j = act[a]
            f_j, fn_j = dk.drive_output(st[j], c[j], ht[j], hv[j], hidx[j], fp[j],
                                         y[wsr0 + j])
            fd[j] = f_j if dv[j, DV_FRIC] != 0.0 else 0.0
            dv[j, DV_ZT] = dv[j, DV_KZ] * applied[j]
            if rec:
                rs[RS_FD, i, j] = fd[j]
                rs[RS_FN, i, j] = fn_j
        if uniform:                 # the drives' substeps interleaved (room reserved)
            j0 = act[0]
            dk.drives_advance(act, st, c, sp, dv[:, DV_ZT], nsub[j0], dv[j0, DV_H], ht, hv,
                              hidx, dv[:, DV_TAU], w)
        else:
            for a in range(na):
                j = act[a]
                dk.drive_advance(st[j], c[j], sp[j], dv[j, DV_ZT], nsub[j], dv[j, DV_H],
                                 ht[j], hv[j], hidx[j], dv[j, DV_TAU])
        if rec:
            for a in range(na):
                j = act[a]
                rs[RS_PA, i, j] = st[j, 1]
                rs[RS_PS, i, j] = st[j, 0]
                rs[RS_PW, i, j] = dv[j, DV_QP] * st[j, 0]
        for j in range(4):
            v[nx + j] = z_road[r, j]
            v[nx + 4 + j] = zd_road[r, j]
            v[nx + 8 + j] = fd[j]
            held[j] = zd_road[r, j]
        pk.advance(f, v, tmp, plant_substeps)

    def _uniform(act, nsub, dv):
        """Two or more active drives, all with the same substep count and length."""
        if fingerprint < 0:      # never: the fingerprint only keys the compiled cache
            return False
        if act.shape[0] < 2:
            return False
        for a in range(1, act.shape[0]):
            if nsub[act[a]] != nsub[act[0]] or dv[act[a], DV_H] != dv[act[0], DV_H]:
                return False
        return True

    return _inline(_begin_step), _inline(_end_step), compile_kernel(_uniform)


_begin_step, _end_step, _uniform = _make_parts(FINGERPRINT)


def _make(fingerprint: int):
    # the closure holds the fingerprint only (numba keys its cache on the closure's cell
    # contents); the kernels are module attributes, resolved when compiling
    def _run_steps(k0, k1, record_every, f, cd, v, tmp, y, plant_substeps, wsr0,
                   z_road, zd_road, k_road, act, st, c, sp, nsub, ht, hv, hidx, fp, dv,
                   applied, fn_dem, held, fd, rec_y, rs, ws_steps, ws0):
        """Run the exchange steps ``k0 <= k < k1``; returns the first step not run.

        The return value is less than ``k1`` only when the normal-force history of a drive
        has no room for the step's substeps: grow the buffers (``ht``, ``hv``) and call again
        from there (nothing of that step has been done).

        Parameters (SI units; ``j`` is the corner, FL, FR, RL, RR)
        ----------------------------------------------------------
        f, cd, v, tmp : plant transition ``(nx+4, nx+12)``, output map ``(ny, nx+12)``,
            buffer ``[X; z0; z0_dot; fd]`` and its scratch (:mod:`fd_plant.core.kernel`);
        y : (ny,) output buffer; ``y[wsr0 + j]`` is the working-space rate,
            ``y[ws0 + j]`` the working space;
        plant_substeps : int, substeps of one plant step;
        z_road, zd_road : road rows of steps ``k_road, k_road + 1, ...`` [m, m/s];
        act : int64 indices of the integrated drives;
        st, c, sp, ht, hv, hidx, fp : per-drive rows of the kernel arrays of
            :mod:`fd_drive.core.kernel`; nsub (4,) int64 substeps per step;
        dv : (4, N_DV) per-drive values (columns ``DV_*``: kz, tau, pump flow, friction
            enabled, substep h, ...; the column DV_ZT is written);
        applied, fn_dem : (4,) currents [A] held and demands [N] of this controller period;
        held : (4,) road rate of the previous step [m/s] (updated); fd : (4,) scratch;
        rec_y : (rows, ny) plant outputs; rs : (N_RS, rows, 4) the record block (``RS_*``);
        ws_steps : (k1 - k0, 4) receives the working space of every step (sensor input).
        """
        if fingerprint < 0:      # never: the fingerprint only keys the compiled cache
            return k0
        w = np.zeros((4, 6))
        uniform = _uniform(act, nsub, dv)
        for k in range(k0, k1):
            if not _begin_step(act, ht, hv, hidx, nsub, cd, v, y):
                return k
            for j in range(4):
                ws_steps[k - k0, j] = y[ws0 + j]
            _end_step(k, record_every, f, v, tmp, y, plant_substeps, wsr0, z_road, zd_road,
                      k_road, act, st, c, sp, nsub, ht, hv, hidx, fp, dv, w, uniform,
                      applied, fn_dem, held, fd, rec_y, rs)
        return k1

    return compile_kernel(_run_steps)


def _make_periods(fingerprint: int):
    # as _make: a closure over the fingerprint of every kernel module it calls
    def _run_periods(k0, k1, record_every, step_ns, decim, ws_decim, all_four,
                     f, cd, v, tmp, y, plant_substeps, wsr0, ws0,
                     z_road, zd_road, k_road, act, st, c, sp, nsub, ht, hv, hidx, fp, dv,
                     applied, fn_dem, held, fd, x_last, rec_meas, ctrl_valid, nan4,
                     pc, cc, tp, tz, fb, fa, es, ctrl_out, rec_y, rs, pressure):
        """Run the exchange steps ``k0 <= k < k1``, the controller included; returns the
        first step not run (less than ``k1`` only when a drive's normal-force history is
        full: grow ``ht``, ``hv`` and call again from there; nothing of that step is done).

        The steps of :func:`run_steps`, and on the controller steps (``k % decim == 0``)
        the controller sample (:func:`fd_controller.core.kernel.sample`) on the working
        spaces of step ``k`` (ideal sensor: ``x_last``, the reading of the last step with
        ``k % ws_decim == 0``) at ``t = k * step_ns * 1e-9``, the actuator pressures of
        step k-1 (NaN at k = 0 or unless ``all_four`` drives run) and no other extra; the
        commanded currents clipped to +-rated (``dv[:, DV_RATED]``; non-finite: -rated) or
        the stuck-valve current (``DV_STUCK``, ``DV_STUCK_I``) become ``applied``, the
        demands ``fn_dem``. ``rec_meas``: record ``x_last`` in ``rs[RS_MEAS]``.
        """
        if fingerprint < 0:      # never: the fingerprint only keys the compiled cache
            return k0
        w = np.zeros((4, 6))
        uniform = _uniform(act, nsub, dv)
        for k in range(k0, k1):
            if not _begin_step(act, ht, hv, hidx, nsub, cd, v, y):
                return k
            if k % ws_decim == 0:
                for j in range(4):
                    x_last[j] = y[ws0 + j]
            if k % decim == 0:
                t = k * step_ns * 1e-9
                for j in range(4):
                    pressure[j] = st[j, 1] if (k != 0 and all_four) else nan4[j]
                ck.sample(t, x_last, ctrl_valid, pressure, nan4, nan4, nan4, nan4,
                          pc, cc, tp, tz, fb, fa, es, ctrl_out)
                for j in range(4):
                    i_j = ctrl_out[0, j]
                    rc = dv[j, DV_RATED]
                    if not math.isfinite(i_j):
                        i_j = -rc
                    i_j = i_j if i_j < rc else rc        # max(-rc, min(rc, i))
                    i_j = i_j if i_j > -rc else -rc
                    if dv[j, DV_STUCK] != 0.0:
                        i_j = dv[j, DV_STUCK_I]
                    applied[j] = i_j
                    fn_dem[j] = ctrl_out[1, j]
            if rec_meas and k % record_every == 0:
                for j in range(4):
                    rs[RS_MEAS, k // record_every, j] = x_last[j]
            _end_step(k, record_every, f, v, tmp, y, plant_substeps, wsr0, z_road, zd_road,
                      k_road, act, st, c, sp, nsub, ht, hv, hidx, fp, dv, w, uniform,
                      applied, fn_dem, held, fd, rec_y, rs)
        return k1

    return compile_kernel(_run_periods)


def _clock(t, dt, n):
    """``t`` [s] after ``n`` additions of ``dt`` [s], one by one (the plant's clock after
    ``n`` steps, the bits of ``n`` times ``plant.time += dt``)."""
    for _ in range(n):
        t += dt
    return t


run_steps = _make(FINGERPRINT)
run_periods = _make_periods(FINGERPRINT)
clock = compile_kernel(_clock)
