"""The few :mod:`scipy.ndimage` operations of a one-figure recognition, in NumPy, the same values.

Importing :mod:`scipy.ndimage` costs a process 0.15-0.23 s (SciPy 1.17 builds its
array-API wrappers at import: ``python -X importtime``), a quarter of a whole
``mechrec recognize`` command; recognition itself needs only square maximum and
minimum filters, hole filling and the depth of enclosed paper regions, which NumPy
does at least as fast on the working images here (``benchmarks/bench_filters.py``).
Each function names the SciPy call it equals; ``tests/vision/test_filters.py``
compares them bit for bit on random images. Training and image degradation still
use SciPy.
"""

from __future__ import annotations

import numpy as np


def _window(a: np.ndarray, half: int, axis: int, reduce, pad_mode: str, cval=None) -> np.ndarray:
    """``reduce`` (``np.maximum`` or ``np.minimum``) over the window ``[i - half, i + half]`` along ``axis``."""
    if half <= 0:
        return a.copy()
    width = [(0, 0)] * a.ndim
    width[axis] = (half, half)
    padded = np.pad(a, width, mode=pad_mode, **({"constant_values": cval} if pad_mode == "constant" else {}))
    n = a.shape[axis]
    lead = (slice(None),) * axis
    out = padded[lead + (slice(0, n),)].copy()
    for k in range(1, 2 * half + 1):
        reduce(out, padded[lead + (slice(k, k + n),)], out=out)
    return out


def _square(a: np.ndarray, half: int, reduce, pad_mode: str = "symmetric", cval=None) -> np.ndarray:
    """``reduce`` over the ``(2 * half + 1)``-square window of a 2-D array: rows, then columns."""
    return _window(_window(a, half, 0, reduce, pad_mode, cval), half, 1, reduce, pad_mode, cval)


def maximum_filter3(a: np.ndarray, cval: float) -> np.ndarray:
    """``scipy.ndimage.maximum_filter(a, size=3, mode="constant", cval=cval)`` of a 2-D array."""
    a = np.asarray(a)
    return _square(a, 1, np.maximum, "constant", a.dtype.type(cval))


def maximum_filter1d(a: np.ndarray, size: int, axis: int = -1) -> np.ndarray:
    """``scipy.ndimage.maximum_filter1d(a, size, axis)`` for an odd ``size`` (mode ``reflect``)."""
    if size % 2 != 1:
        raise ValueError(f"window size {size} is not odd")
    return _window(np.asarray(a), size // 2, axis % np.ndim(a), np.maximum, "symmetric")


def square_erosion(a: np.ndarray, half: int) -> np.ndarray:
    """``scipy.ndimage.grey_erosion(a, footprint=np.ones((2 * half + 1,) * 2, bool))`` (mode ``reflect``)."""
    return _square(np.asarray(a), half, np.minimum)


def square_dilation(a: np.ndarray, half: int) -> np.ndarray:
    """``scipy.ndimage.grey_dilation(a, footprint=np.ones((2 * half + 1,) * 2, bool))`` (mode ``reflect``)."""
    return _square(np.asarray(a), half, np.maximum)


def label4(mask: np.ndarray) -> tuple[np.ndarray, int]:
    """The 4-connected components of ``mask`` (2-D bool): ``(labels, n)`` as :func:`scipy.ndimage.label`.

    Labels run from 1 in the raster order of each component's first pixel, 0 off the
    mask, as SciPy numbers them. The components are found on the mask's row runs: two
    runs of neighbouring rows that share a column are joined, and the run graph's
    components come from hooking every run to the least root among its neighbours
    and halving paths until nothing changes (a few passes over ~10^4 runs).
    """
    mask = np.asarray(mask, bool)
    h, w = mask.shape
    labels = np.zeros((h, w), np.int32)
    if not mask.any():
        return labels, 0
    step = np.diff(np.pad(mask, ((0, 0), (1, 1))).view(np.int8), axis=1)
    row, start = np.nonzero(step == 1)
    _, stop = np.nonzero(step == -1)  # exclusive; runs sorted by row, then column
    stride = w + 1
    key_start, key_stop = row * stride + start, row * stride + stop
    # runs of the row above that overlap run b: stop > start_b and start < stop_b
    lo = np.searchsorted(key_stop, (row - 1) * stride + start, side="right")
    hi = np.searchsorted(key_start, (row - 1) * stride + stop, side="left")
    count = np.maximum(hi - lo, 0)
    below = np.repeat(np.arange(len(row)), count)
    above = (np.repeat(lo - np.cumsum(count) + count, count) + np.arange(count.sum()))
    root = np.arange(len(row))
    while True:
        low = np.minimum(root[above], root[below])
        new = root.copy()
        np.minimum.at(new, root[above], low)
        np.minimum.at(new, root[below], low)
        while True:
            jumped = new[new]
            if np.array_equal(jumped, new):
                break
            new = jumped
        if np.array_equal(new, root):
            break
        root = new
    # number the components in the order of their first run (raster order)
    first = np.unique(root)
    number = np.zeros(len(row), np.int32)
    number[first] = np.arange(1, len(first) + 1, dtype=np.int32)
    run_label = number[root]
    lengths = stop - start
    flat = (np.repeat(row * w + start - np.cumsum(lengths) + lengths, lengths) + np.arange(lengths.sum()))
    labels.ravel()[flat] = np.repeat(run_label, lengths)
    return labels, len(first)


def _enclosed_paper(ink: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The paper components of ``ink`` and which of them the border cannot reach: ``(labels, enclosed)``."""
    labels, n = label4(~ink)
    touches = np.zeros(n + 1, bool)
    for edge in (labels[0], labels[-1], labels[:, 0], labels[:, -1]):
        touches[edge] = True
    enclosed = ~touches
    enclosed[0] = False
    return labels, enclosed


def fill_thin_holes(ink: np.ndarray, max_half_width: float) -> np.ndarray:
    """``ink`` with every enclosed paper region whose deepest pixel is at most ``max_half_width`` from its edge."""
    return filled_holes(ink, max_half_width)[0]


def filled_holes(ink: np.ndarray, max_half_width: float | None) -> tuple[np.ndarray, np.ndarray]:
    """``(thin, every)``: ``ink`` with its thin enclosed paper filled, and with all of it (one labelling for both;
    ``every`` is ``scipy.ndimage.binary_fill_holes(ink)``, 4-connected paper).

    ``thin`` fills every enclosed paper region whose deepest pixel is at most
    ``max_half_width`` from its edge (``ink`` itself when that is None).

    The depth is SciPy's: the Euclidean distance (pixels) from a region's pixel to the
    nearest pixel outside it, ``distance_transform_edt``. A region is deep when some
    pixel has no outside pixel within that distance, that is when it survives an
    erosion by the disc of radius ``max_half_width``; that erosion is done row by row
    on running sums, with the disc's rows decided by the same ``sqrt`` of integer
    squared distances that SciPy's transform takes.
    """
    ink = np.asarray(ink, bool)
    labels, enclosed = _enclosed_paper(ink)
    holes = enclosed[labels]
    if max_half_width is None or not holes.any():
        return ink, ink | holes
    h, w = ink.shape
    reach = int(np.floor(max_half_width)) + 1
    dy = np.arange(-reach, reach + 1)
    dx = np.arange(0, reach + 1)
    inside = np.sqrt((dy[:, None] ** 2 + dx[None, :] ** 2).astype(float)) <= max_half_width
    halves = np.where(inside.any(axis=1), inside.sum(axis=1) - 1, -1)  # widest dx per dy, -1: none
    outside = np.pad(~holes, reach, constant_values=True)  # beyond the image counts as outside
    run = np.zeros((h + 2 * reach, w + 2 * reach + 1), np.int32)
    np.cumsum(outside, axis=1, out=run[:, 1:])
    deep = holes.copy()
    for d, half in zip(dy, halves, strict=True):
        if half < 0:
            continue
        rows = run[reach + d: reach + d + h]
        cols = np.arange(w) + reach
        deep &= (rows[:, cols + half + 1] - rows[:, cols - half]) == 0
    thick = np.zeros(len(enclosed), bool)
    thick[labels[deep]] = True
    return ink | (holes & ~thick[labels]), ink | holes
