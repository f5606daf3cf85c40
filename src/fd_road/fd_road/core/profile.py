"""CSV road profiles: loading and linear interpolation with the interpolant's slope."""

from __future__ import annotations

import bisect
import math
import os
from dataclasses import dataclass, field

import numpy as np

from .params import RoadError


@dataclass(frozen=True)
class Profile:
    """A piecewise-linear profile.

    Attributes
    ----------
    x : numpy.ndarray, shape (M,)
        Abscissa, strictly increasing: time [s] or distance [m].
    z : numpy.ndarray, shape (M, k)
        Ordinates [m], k = 1, 2 or 4 columns.
    slope : numpy.ndarray, shape (M - 1, k)
        Segment slopes dz/dx [m/s or m/m].
    """

    x: np.ndarray
    z: np.ndarray
    slope: np.ndarray
    _xl: list[float] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, '_xl', [float(v) for v in self.x])

    @property
    def columns(self) -> int:
        """Number of ordinate columns."""
        return int(self.z.shape[1])

    def at(self, q: float) -> tuple[np.ndarray, np.ndarray]:
        """Value and slope at one abscissa (ends held, slope 0 outside the range)."""
        x = self.x
        if q <= x[0]:
            return self.z[0].copy(), np.zeros(self.columns)
        if q >= x[-1]:
            return self.z[-1].copy(), np.zeros(self.columns)
        i = bisect.bisect_right(self._xl, q) - 1
        s = self.slope[i]
        return self.z[i] + s * (q - x[i]), s.copy()

    def many(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Values and slopes at many abscissae, shapes (K, k)."""
        x = self.x
        qc = np.clip(q, x[0], x[-1])
        i = np.clip(np.searchsorted(x, qc, side='right') - 1, 0, len(x) - 2)
        s = self.slope[i]
        z = self.z[i] + s * (qc - x[i])[:, None]
        inside = (q > x[0]) & (q < x[-1])
        return z, np.where(inside[:, None], s, 0.0)


def _floats(parts: list[str]) -> list[float] | None:
    try:
        return [float(p) for p in parts]
    except ValueError:
        return None


def load_profile(path: str, *, allowed_columns: tuple[int, ...] = (2, 3, 5)) -> Profile:
    """Read a CSV profile: first column the abscissa, the others heights [m].

    Blank lines and lines starting with ``#`` are skipped; one non-numeric header line before
    the data is allowed. Separators are commas (surrounding spaces allowed).

    Parameters
    ----------
    path : str
        File name.
    allowed_columns : tuple of int
        Accepted total column counts.

    Raises
    ------
    RoadError
        Missing or unreadable file, malformed or non-finite value, inconsistent column count,
        fewer than two rows, or an abscissa that is not strictly increasing.
    """
    name = os.path.basename(path) or path
    try:
        with open(path, encoding='utf-8') as fh:
            lines = fh.readlines()
    except OSError as exc:
        raise RoadError(f'csv_path: cannot read {path!r} ({exc.strerror or exc})') from None
    except UnicodeDecodeError:
        raise RoadError(f'csv_path: {path!r} is not a text file') from None
    rows: list[list[float]] = []
    header_seen = False
    width = None
    for lineno, raw in enumerate(lines, start=1):
        text = raw.strip()
        if not text or text.startswith('#'):
            continue
        parts = [p.strip() for p in text.split(',')]
        vals = _floats(parts)
        if vals is None:
            if not rows and not header_seen:
                header_seen = True
                continue
            raise RoadError(f'csv {name}: line {lineno} is not numeric: {text[:40]!r}')
        if width is None:
            if len(vals) not in allowed_columns:
                raise RoadError(f'csv {name}: line {lineno} has {len(vals)} columns, expected '
                                f'{" or ".join(str(c) for c in allowed_columns)}')
            width = len(vals)
        elif len(vals) != width:
            raise RoadError(f'csv {name}: line {lineno} has {len(vals)} columns, expected '
                            f'{width}')
        if not all(math.isfinite(v) for v in vals):
            raise RoadError(f'csv {name}: line {lineno} has a non-finite value')
        rows.append(vals)
    if len(rows) < 2:
        raise RoadError(f'csv {name}: needs at least 2 data rows, found {len(rows)}')
    data = np.asarray(rows, dtype=float)
    x = data[:, 0].copy()
    dx = np.diff(x)
    if np.any(dx <= 0.0):
        k = int(np.argmax(dx <= 0.0))
        raise RoadError(f'csv {name}: first column not strictly increasing at row {k + 2} '
                        f'({x[k]!r} then {x[k + 1]!r})')
    z = data[:, 1:].copy()
    slope = np.diff(z, axis=0) / dx[:, None]
    return Profile(x=x, z=z, slope=slope)
