"""Compiled kernels of the vision stages (Numba), used when :func:`mechrec.model._compiled.available`.

Each returns exactly what the code it replaces returns (the tests compare them): the
least-cost search adds and multiplies the same float64 numbers as
``skimage.graph.MCP_Geometric`` and, like any Dijkstra search, settles each pixel at
the least of its neighbours' settled costs plus the step, so the order in which ties
are settled changes no value; the bilinear kernel does the arithmetic of
:func:`mechrec.vision._bilinear.bilinear` point by point instead of array by array.
"""

from __future__ import annotations

import math

import numpy as np

from mechrec.model import _compiled

_jitted: dict = {}


def kernel(name: str):
    """The compiled form of this module's function ``name`` (compiled on first use); only when :func:`available`."""
    if name not in _jitted:
        import numba

        _jitted[name] = numba.njit(cache=True, nogil=True)(globals()[name])
    return _jitted[name]


def available() -> bool:
    return _compiled.available()


def _rim_search(cost, start, owner_start, owners, pending, times):
    """Least cumulative cost from pixel ``start`` over ``cost`` ``(H, W)``, stopping once every rim is reached.

    8-connected steps cost ``length * 0.5 * (cost[a] + cost[b])`` (``MCP_Geometric``;
    the start costs 0). Pixel ``p`` (flat, C order) lies on the rims
    ``owners[owner_start[p]:owner_start[p + 1]]``; ``pending`` (bool, one per rim) marks
    the rims not yet reached, and the search stops when none is left. ``times``
    ``(H * W,)``, filled with inf by the caller, gets the cost of every settled pixel.
    """
    h, w = cost.shape
    flat = cost.ravel()
    diagonal = math.sqrt(2.0)
    left = 0
    for k in range(len(pending)):
        if pending[k]:
            left += 1
    best = np.full(h * w, np.inf)
    cap = 1024
    heap_value = np.empty(cap)
    heap_index = np.empty(cap, np.int64)
    heap_value[0], heap_index[0] = 0.0, start
    size = 1
    best[start] = 0.0
    while size > 0:
        value, index = heap_value[0], heap_index[0]
        size -= 1
        if size > 0:  # sift the last entry down from the root
            v, i = heap_value[size], heap_index[size]
            at = 0
            while True:
                child = 2 * at + 1
                if child >= size:
                    break
                if child + 1 < size and heap_value[child + 1] < heap_value[child]:
                    child += 1
                if heap_value[child] < v:
                    heap_value[at], heap_index[at] = heap_value[child], heap_index[child]
                    at = child
                else:
                    break
            heap_value[at], heap_index[at] = v, i
        if times[index] != np.inf:  # settled already (a stale entry)
            continue
        times[index] = value
        if left > 0:
            for k in range(owner_start[index], owner_start[index + 1]):
                rim = owners[k]
                if pending[rim]:
                    pending[rim] = False
                    left -= 1
            if left == 0:
                break
        r, c = index // w, index % w
        here = flat[index]
        for dr in range(-1, 2):
            rr = r + dr
            if rr < 0 or rr >= h:
                continue
            for dc in range(-1, 2):
                cc = c + dc
                if (dr == 0 and dc == 0) or cc < 0 or cc >= w:
                    continue
                target = rr * w + cc
                if times[target] != np.inf:
                    continue
                there = flat[target]
                if there < 0 or there == np.inf:
                    continue
                length = diagonal if dr != 0 and dc != 0 else 1.0
                total = value + length * 0.5 * (here + there)
                if total < best[target]:
                    best[target] = total
                    if size == cap:
                        cap *= 2
                        grown_value = np.empty(cap)
                        grown_index = np.empty(cap, np.int64)
                        grown_value[:size] = heap_value[:size]
                        grown_index[:size] = heap_index[:size]
                        heap_value, heap_index = grown_value, grown_index
                    at = size  # sift up
                    size += 1
                    while at > 0:
                        parent = (at - 1) // 2
                        if heap_value[parent] > total:
                            heap_value[at], heap_index[at] = heap_value[parent], heap_index[parent]
                            at = parent
                        else:
                            break
                    heap_value[at], heap_index[at] = total, target


def rim_times(cost: np.ndarray, start: tuple[int, int], rims: list[tuple[np.ndarray, np.ndarray]]) -> np.ndarray:
    """The least cumulative cost ``(H, W)`` from ``start`` (row, column) as far as the search went (inf beyond).

    The search stops once each non-empty rim ``(rows, cols)`` of ``rims`` has a settled
    pixel, as :class:`mechrec.vision.links._connections._RimSearch` does.
    """
    cost = np.ascontiguousarray(cost, dtype=np.float64)
    h, w = cost.shape
    flat = [ys * w + xs for ys, xs in rims]
    pixels = np.concatenate(flat).astype(np.int64) if flat else np.zeros(0, np.int64)
    owner = np.concatenate([np.full(len(f), k, np.int64) for k, f in enumerate(flat)]) if flat else pixels
    order = np.argsort(pixels, kind="stable")
    owner_start = np.zeros(h * w + 1, np.int64)
    np.cumsum(np.bincount(pixels, minlength=h * w), out=owner_start[1:])
    pending = np.array([len(f) > 0 for f in flat], dtype=np.bool_)
    times = np.full(h * w, np.inf)
    kernel("_rim_search")(cost, int(start[0]) * w + int(start[1]), owner_start, owner[order], pending, times)
    return times.reshape(h, w)


def _bilinear_inside(flat, h, w, ys, xs, out, edge):
    """Bilinear samples of the image ``flat`` ``(H * W,)`` at the points whose four neighbours lie inside it.

    :func:`mechrec.vision._bilinear.bilinear`'s arithmetic point by point (float64
    weights ``1 - t`` and ``t``, the four corners summed from 0 in scipy's order, cast
    to ``out``'s type); ``edge`` gets True, and ``out`` nothing, at the other points
    (on or beyond the last row or column, or NaN).
    """
    for k in range(len(ys)):
        y, x = ys[k], xs[k]
        fy, fx = np.floor(y), np.floor(x)
        if not (fy >= 0 and fy <= h - 2 and fx >= 0 and fx <= w - 2):
            edge[k] = True
            continue
        ty, tx = y - fy, x - fx
        wy0, wx0 = 1.0 - ty, 1.0 - tx
        corner = int(fy) * w + int(fx)
        total = 0.0 + (np.float64(flat[corner]) * wy0) * wx0
        total += (np.float64(flat[corner + 1]) * wy0) * tx
        total += (np.float64(flat[corner + w]) * ty) * wx0
        total += (np.float64(flat[corner + w + 1]) * ty) * tx
        out[k] = total
