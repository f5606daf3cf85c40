"""Optional compilation of the numeric kernels of the cores (numba, when it is installed).

:func:`compile_kernel` wraps a plain Python function with ``numba.njit(cache=True,
nogil=True)`` (no fastmath: numba keeps the IEEE order of every operation, so a kernel gives
the same bits whether it is called from Python or from another compiled kernel, and the same
bits as the plain Python function on the same machine); without numba it returns the function
unchanged, so the kernels always run from one source. Kernels take only floats, ints, bools and
numpy arrays.

Caching note: numba's on-disk cache of a kernel is keyed on the kernel's own source file, not on
the kernels it calls. A kernel that calls kernels of another file must therefore not be cached
(``compile_kernel(fn, cache=False)``), or its cached code could outlive an edit of its callees.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TypeVar

F = TypeVar('F', bound=Callable)

try:  # numba is optional: without it the kernels run as plain Python (same source)
    from numba import njit as _njit
    COMPILED = True
except ImportError:  # pragma: no cover - depends on the environment
    _njit = None
    COMPILED = False

__all__ = ['COMPILED', 'compile_kernel']


def compile_kernel(fn: F, *, cache: bool = True) -> F:
    """``fn`` compiled lazily by numba (``njit``, no fastmath), or ``fn`` itself without it."""
    if _njit is None:
        return fn
    return _njit(cache=cache, nogil=True)(fn)
