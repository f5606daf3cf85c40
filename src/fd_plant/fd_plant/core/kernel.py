"""Compiled numerics of the plant: the exact-discretisation step and the output map.

Both are explicit loops over float64 arrays (no BLAS: a BLAS product sums in an order that
depends on the library and the vector width, an explicit loop sums ``j = 0, 1, ...`` in
order), compiled with numba when it is installed and plain Python otherwise
(:func:`fd_common.jit.compile_kernel`). :class:`~fd_plant.core.plant.Plant` steps and
evaluates its outputs through them, and so does the batch engine's compiled loop, so the plant
node and the batch engine give the same bits.

Buffer layout (see :class:`~fd_plant.core.plant.Plant`): ``v = [X; z0; z0_dot; fd]`` of length
``nx + 12`` [m, rad, m/s, rad/s; m; m/s; N]; the transition ``f`` is ``(nx + 4, nx + 12)``: its
first ``nx`` rows are ``[Phi Gamma]``, the last four ramp the road ``z0 <- z0 + h z0_dot``.
"""

from __future__ import annotations

from fd_common.jit import compile_kernel

__all__ = ['matvec', 'advance']


def _matvec(a, x, out):
    """``out[i] = sum_j a[i, j] x[j]``, summed in the order ``j = 0, 1, ...``.

    Four rows at a time (four independent sums, each still in the order ``j = 0, 1, ...``:
    the same bits as one row at a time, with the processor overlapping the four additions).
    """
    m, n = a.shape
    i = 0
    while i + 4 <= m:
        s0 = 0.0
        s1 = 0.0
        s2 = 0.0
        s3 = 0.0
        for j in range(n):
            xj = x[j]
            s0 += a[i, j] * xj
            s1 += a[i + 1, j] * xj
            s2 += a[i + 2, j] * xj
            s3 += a[i + 3, j] * xj
        out[i] = s0
        out[i + 1] = s1
        out[i + 2] = s2
        out[i + 3] = s3
        i += 4
    while i < m:
        s = 0.0
        for j in range(n):
            s += a[i, j] * x[j]
        out[i] = s
        i += 1


def _advance(f, v, tmp, substeps):
    """``substeps`` times ``v[:nx + 4] <- f v`` (the exact step with the inputs held)."""
    m = f.shape[0]
    for _ in range(substeps):
        matvec(f, v, tmp)
        for i in range(m):
            v[i] = tmp[i]


matvec = compile_kernel(_matvec)
advance = compile_kernel(_advance)
