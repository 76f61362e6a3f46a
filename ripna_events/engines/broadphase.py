"""The broad phase both engines share: which aircraft are close enough to look at.

Given positions (mi) at one instant, :func:`close_pairs` returns every pair closer than a
radius and their distances. The stepped engine samples separations with it at each step
boundary (radius ``max(r_sen, near_miss + near_miss_hysteresis)``); the event engine
finds with it, every ``broadphase_period`` seconds, the pairs that could come within
range before the next broad phase (radius: that watch radius plus 2 V_max times the
period).
"""

from __future__ import annotations

import numpy as np

__all__ = ["DENSE_MAX", "close_pairs", "near_point"]

DENSE_MAX = 128  # up to this many aircraft all pairs are compared; beyond, a sweep on x


def close_pairs(xs: np.ndarray, ys: np.ndarray,
                radius: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Index pairs (i < j) of the points (xs, ys) closer than ``radius``, and their distances.

    Few points: all pairs at once. Many: sort on x and compare each point with its k-th
    successor for k = 1, 2, ... until no successor is within ``radius`` in x (sweep and
    prune), which costs about n times the number of points in a strip of width ``radius``.

    >>> i, j, d = close_pairs(np.array([0.0, 3.0, 20.0]), np.array([0.0, 4.0, 0.0]), 10.0)
    >>> i.tolist(), j.tolist(), d.tolist()
    ([0], [1], [5.0])
    """
    n = len(xs)
    r2 = radius * radius
    if n < 2:
        empty = np.zeros(0, dtype=np.intp)
        return empty, empty, np.zeros(0)
    if n <= DENSE_MAX:
        ii, jj = _triu(n)
        dx = xs[jj] - xs[ii]
        dy = ys[jj] - ys[ii]
        d2 = dx * dx + dy * dy
        keep = d2 < r2
        return ii[keep], jj[keep], np.sqrt(d2[keep])
    order = np.argsort(xs, kind="stable")
    sx, sy = xs[order], ys[order]
    parts_i, parts_j, parts_d = [], [], []
    for k in range(1, n):
        dx = sx[k:] - sx[:-k]  # >= 0 and non-decreasing in k: stop at the first empty strip
        idx = np.flatnonzero(dx < radius)
        if idx.size == 0:
            break
        dy = sy[idx + k] - sy[idx]
        d2 = dx[idx] * dx[idx] + dy * dy
        keep = d2 < r2
        a, b = order[idx[keep]], order[idx[keep] + k]
        parts_i.append(np.minimum(a, b))
        parts_j.append(np.maximum(a, b))
        parts_d.append(np.sqrt(d2[keep]))
    if not parts_i:
        empty = np.zeros(0, dtype=np.intp)
        return empty, empty, np.zeros(0)
    i_all, j_all, d_all = np.concatenate(parts_i), np.concatenate(parts_j), np.concatenate(parts_d)
    o = np.lexsort((j_all, i_all))
    return i_all[o], j_all[o], d_all[o]


def near_point(xs: np.ndarray, ys: np.ndarray, x: float, y: float,
               radius: float) -> np.ndarray:
    """Return the indices, increasing, of the points (xs, ys) closer than ``radius`` to (x, y).

    >>> near_point(np.array([0.0, 3.0, 20.0]), np.array([0.0, 4.0, 0.0]), 0.0, 0.0, 6.0)
    array([0, 1])
    """
    dx = xs - x
    dy = ys - y
    return np.flatnonzero(dx * dx + dy * dy < radius * radius)


_TRIU: dict[int, tuple[np.ndarray, np.ndarray]] = {}


def _triu(n: int) -> tuple[np.ndarray, np.ndarray]:
    if n not in _TRIU:
        _TRIU[n] = np.triu_indices(n, 1)
    return _TRIU[n]
