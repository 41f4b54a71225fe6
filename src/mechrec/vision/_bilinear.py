"""Bilinear samples of an image at many points: ``map_coordinates(order=1)``, faster.

The second detection stage samples the working image at millions of points per
figure (polar profiles, pin coverage). :func:`bilinear` gives exactly the values of
:func:`scipy.ndimage.map_coordinates` with ``order=1``, in scipy's arithmetic (in
float64, the weights ``1 - t`` and ``t`` of ``t = c - floor(c)``, the four corners
summed from 0 in scipy's order, the sum cast to the image's type), in chunks whose
arrays stay in the processor's cache. Points whose four neighbours lie inside the
image are interpolated directly; the others (on or beyond the last row or column,
or not finite) take scipy's boundary rule for the modes recognition uses:
``constant`` gives ``cval`` outside ``[0, n - 1]`` (and for a non-finite coordinate),
``nearest`` clamps the corners' indices but keeps their weights (and gives NaN for a
non-finite coordinate). Other modes and integer images are left to
``map_coordinates`` itself. About twice as fast as one ``map_coordinates`` call on a
million points, and a one-figure recognition need not import :mod:`scipy.ndimage`
(:mod:`mechrec.vision._filters`); a test pins the equality.
"""

from __future__ import annotations

import numpy as np

CHUNK = 32768
"""Points per chunk (their float64 temporaries, a few hundred kB, stay in cache)."""


def bilinear(image: np.ndarray, ys: np.ndarray, xs: np.ndarray, *, mode: str = "constant",
             cval: float = 0.0) -> np.ndarray:
    """``map_coordinates(image, [ys, xs], order=1, mode=mode, cval=cval)``, the same values.

    Parameters
    ----------
    image : (H, W) float ndarray
    ys, xs : (n,) float ndarray
        Row and column coordinates (any shape; flattened).
    mode, cval
        As :func:`scipy.ndimage.map_coordinates`; they decide only the points near or
        beyond the border, which scipy samples.

    Returns
    -------
    (n,) ndarray of the image's dtype
    """
    image = np.ascontiguousarray(image)
    ys = np.asarray(ys, float).ravel()
    xs = np.asarray(xs, float).ravel()
    if not np.issubdtype(image.dtype, np.floating) or mode not in ("constant", "nearest"):
        from scipy.ndimage import map_coordinates  # scipy rounds into integer types: its own business

        return map_coordinates(image, [ys, xs], order=1, mode=mode, cval=cval)
    h, w = image.shape
    out = np.empty(len(ys), image.dtype)
    flat = image.ravel()
    from mechrec.vision import _compiled

    if _compiled.available():  # the same arithmetic point by point, compiled: no temporaries
        edge = np.zeros(len(ys), dtype=bool)
        _compiled.kernel("_bilinear_inside")(flat, h, w, ys, xs, out, edge)
        if edge.any():
            out[edge] = _border(image, ys[edge], xs[edge], mode, cval)
        return out
    for s in range(0, len(ys), CHUNK):
        y, x = ys[s : s + CHUNK], xs[s : s + CHUNK]
        fy, fx = np.floor(y), np.floor(x)
        inside = (fy >= 0) & (fy <= h - 2) & (fx >= 0) & (fx <= w - 2)  # False for NaN too
        with np.errstate(invalid="ignore"):  # inf - inf at points left to scipy
            ty, tx = y - fy, x - fx
        # fmax/fmin take NaN to the bound: every index is valid, the edge points are resampled below
        corner = (np.fmin(np.fmax(fy, 0.0), max(h - 2, 0)).astype(np.intp) * w
                  + np.fmin(np.fmax(fx, 0.0), max(w - 2, 0)).astype(np.intp))
        part = out[s : s + CHUNK]
        part[:] = _corner_sum(*(np.take(flat, corner + k, mode="clip") for k in (0, 1, w, w + 1)), ty, tx)
        edge = ~inside
        if edge.any():
            part[edge] = _border(image, y[edge], x[edge], mode, cval)
    return out


def _corner_sum(c00, c01, c10, c11, ty, tx) -> np.ndarray:
    """Scipy's ``order=1`` sum of four corners: float64, weights ``1 - t`` and ``t``, from 0 in its order."""
    wy0, wx0 = 1.0 - ty, 1.0 - tx
    total = 0.0 + (c00.astype(float) * wy0) * wx0
    total += (c01.astype(float) * wy0) * tx
    total += (c10.astype(float) * ty) * wx0
    total += (c11.astype(float) * ty) * tx
    return total


def _border(image: np.ndarray, y: np.ndarray, x: np.ndarray, mode: str, cval: float) -> np.ndarray:
    """Scipy's ``order=1`` values at points on or beyond the last row or column (``constant`` or ``nearest``)."""
    h, w = image.shape
    finite = np.isfinite(y) & np.isfinite(x)
    if mode == "constant":
        off = ~((y >= 0) & (y <= h - 1) & (x >= 0) & (x <= w - 1))  # NaN too
    else:
        off = ~finite
    y, x = np.where(off, 0.0, y), np.where(off, 0.0, x)
    fy, fx = np.floor(y), np.floor(x)
    ty, tx = y - fy, x - fx
    y0, y1 = (np.clip(v, 0, h - 1).astype(np.intp) for v in (fy, fy + 1))
    x0, x1 = (np.clip(v, 0, w - 1).astype(np.intp) for v in (fx, fx + 1))
    out = _corner_sum(image[y0, x0], image[y0, x1], image[y1, x0], image[y1, x1], ty, tx).astype(image.dtype)
    out[off] = cval if mode == "constant" else np.nan
    return out
