"""Dense HOG (Dalal & Triggs), computed once per image and sliced per window.

The features are those of :func:`skimage.feature.hog` with ``block_norm='L2-Hys'``
and 2x2-cell blocks (hard orientation binning, central-difference gradients): a test
checks the two agree. scikit-image normalises the blocks in a Python double loop,
about 0.5 s for one 800x600 image; this module vectorises the same computation
(``benchmarks/bench_detect.py`` measures both), which is what lets a whole pyramid
be scored in well under a second.

A detection window of ``w`` x ``w`` cells owns the ``(w-1) x (w-1)`` blocks inside
it, so its feature vector is a slice of the block map and a linear classifier scores
every window at once by correlating the block map with its weight tensor
(:func:`mechrec.vision.score_map`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view


@dataclass(frozen=True)
class HOGParams:
    """HOG layout shared by training and dense detection.

    Attributes
    ----------
    cell : int
        Pixels per (square) cell; also the stride of the dense heat map at each
        pyramid level.
    orientations : int
        Unsigned orientation bins over [0, 180) degrees.
    block : int
        Cells per (square) block.
    eps : float
        Regulariser of the L2-Hys block norm, ``v / sqrt(|v|^2 + eps^2)``, in units
        of mean gradient magnitude per pixel (ink on paper gives about 0.25 per
        cell). scikit-image's 1e-5 blows paper noise up to full-contrast blocks;
        the detector uses a larger value so that blank paper stays blank.
    """

    cell: int = 4
    orientations: int = 9
    block: int = 2
    eps: float = 1e-5

    def block_len(self) -> int:
        return self.block * self.block * self.orientations

    def n_features(self, window: int) -> int:
        """Length of the feature vector of a ``window`` x ``window``-cell window."""
        return (window - self.block + 1) ** 2 * self.block_len()


def _gradients(gray: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Central differences, zero on the border rows/columns (as scikit-image)."""
    g_row = np.empty_like(gray)
    g_col = np.empty_like(gray)
    g_row[[0, -1], :] = 0
    g_col[:, [0, -1]] = 0
    np.subtract(gray[2:, :], gray[:-2, :], out=g_row[1:-1, :])
    np.subtract(gray[:, 2:], gray[:, :-2], out=g_col[:, 1:-1])
    return g_row, g_col


def _cell_histograms(g_row: np.ndarray, g_col: np.ndarray, params: HOGParams) -> np.ndarray:
    """Mean gradient magnitude per cell and orientation bin, (n_cr, n_cc, orientations)."""
    c, nb = params.cell, params.orientations
    n_cr, n_cc = g_row.shape[0] // c, g_row.shape[1] // c
    g_row = g_row[: n_cr * c, : n_cc * c]
    g_col = g_col[: n_cr * c, : n_cc * c]
    mag = g_row * g_row
    mag += g_col * g_col
    np.sqrt(mag, out=mag)
    # unsigned orientation bin, floor(((atan2 in degrees) mod 180) / (180 / nb)); the
    # modulo is done on integers, a float modulo costs more than the rest together
    t = np.arctan2(g_row, g_col)
    t *= np.float32(nb / np.pi)
    t += np.float32(2 * nb)
    bins = t.astype(np.int32)
    bins %= nb
    # flat (cell, bin) index, built in the platform integer that bincount counts in
    index = np.empty(bins.shape, np.intp)
    np.add((np.arange(n_cr * c, dtype=np.intp) // c * (n_cc * nb))[:, None],
           (np.arange(n_cc * c, dtype=np.intp) // c * nb)[None, :], out=index)
    index += bins
    hist = np.bincount(index.ravel(), weights=mag.ravel(), minlength=n_cr * n_cc * nb)
    hist /= c * c
    return hist.reshape(n_cr, n_cc, nb).astype(np.float32)


def _normalize_blocks(hist: np.ndarray, params: HOGParams) -> np.ndarray:
    """L2-Hys normalisation of every block: (..., n_cr, n_cc, nb) -> (..., n_br, n_bc, block, block, nb)."""
    b = params.block
    blocks = sliding_window_view(hist, (b, b), axis=(-3, -2))  # (..., n_br, n_bc, nb, b, b)
    blocks = np.moveaxis(blocks, -3, -1)  # (..., n_br, n_bc, b, b, nb)
    eps2 = np.float32(params.eps**2)
    axes = (-3, -2, -1)
    out = blocks / np.sqrt((blocks * blocks).sum(axis=axes, keepdims=True) + eps2)
    # L2-Hys: clip and renormalise; a block weaker than eps keeps its (small) norm, so
    # the clipping threshold and the target norm scale with it (the usual L2-Hys when
    # eps is negligible)
    nu = np.sqrt((out * out).sum(axis=axes, keepdims=True))
    np.minimum(out, np.float32(0.2) * nu, out=out)  # in place: the same memory layout, so the same sums
    out *= nu / np.maximum(np.sqrt((out * out).sum(axis=axes, keepdims=True)), np.float32(1e-12))
    return out.astype(np.float32, copy=False)


def hog_map(gray: np.ndarray, params: HOGParams = HOGParams()) -> np.ndarray:
    """Block map of a whole image.

    Parameters
    ----------
    gray : (H, W) ndarray
        Grayscale image, ink dark.
    params : HOGParams

    Returns
    -------
    blocks : (H // cell - block + 1, W // cell - block + 1, block, block, orientations) float32 ndarray
        Block (i, j) covers cells i..i+block-1, j..j+block-1.

    Examples
    --------
    >>> hog_map(np.ones((40, 48))).shape
    (9, 11, 2, 2, 9)
    """
    gray = np.asarray(gray, dtype=np.float32)
    if gray.ndim != 2:
        raise ValueError(f"expected a (H, W) grayscale image, got shape {gray.shape}")
    need = params.cell * params.block
    if min(gray.shape) < need:
        raise ValueError(f"image {gray.shape} smaller than one block ({need} px)")
    return _normalize_blocks(_cell_histograms(*_gradients(gray), params), params)


def window_features(gray: np.ndarray, top: int, left: int, window: int, params: HOGParams = HOGParams()) -> np.ndarray:
    """Feature vector of one window, computed from its own pixels only.

    The window spans ``window * cell`` pixels from (top, left); its gradients use one
    pixel of context on each side (read from ``gray``, white beyond its edge), so the
    result equals the matching slice of :func:`hog_map` wherever the window lies on
    the cell grid and inside the image.

    Parameters
    ----------
    gray : (H, W) ndarray
    top, left : int
        Pixel position of the window's top-left corner.
    window : int
        Window side in cells.

    Returns
    -------
    features : (params.n_features(window),) float32 ndarray
    """
    side = window * params.cell
    patch = crop(gray, top - 1, left - 1, side + 2, side + 2)
    return patch_features(patch, window, params)


def patch_features(patches: np.ndarray, window: int, params: HOGParams = HOGParams()) -> np.ndarray:
    """Feature vectors of patches that carry one pixel of context on each side.

    Parameters
    ----------
    patches : (side + 2, side + 2) or (n, side + 2, side + 2) ndarray
        ``side = window * cell``.

    Returns
    -------
    features : (n_features,) or (n, n_features) float32 ndarray
    """
    patches = np.asarray(patches, dtype=np.float32)
    single = patches.ndim == 2
    stack = patches[None] if single else patches
    side = window * params.cell
    if stack.shape[1:] != (side + 2, side + 2):
        raise ValueError(f"patches must be {(side + 2, side + 2)}, got {stack.shape[1:]}")
    if not len(stack):  # no patch (a small image with no room for a window): no rows, the usual width
        return patch_features(np.ones((1, side + 2, side + 2), np.float32), window, params)[:0]
    g_row = stack[:, 2:, 1:-1] - stack[:, :-2, 1:-1]
    g_col = stack[:, 1:-1, 2:] - stack[:, 1:-1, :-2]
    # all patches side by side: cells never straddle two patches since side % cell == 0
    n = len(stack)
    g_row = g_row.transpose(1, 0, 2).reshape(side, n * side)
    g_col = g_col.transpose(1, 0, 2).reshape(side, n * side)
    hist = _cell_histograms(g_row, g_col, params)  # (window, n * window, nb)
    hist = hist.reshape(window, n, window, -1).transpose(1, 0, 2, 3)
    feats = _normalize_blocks(hist, params).reshape(n, -1)
    return feats[0] if single else feats


def crop(gray: np.ndarray, top: int, left: int, height: int, width: int, *, fill: float = 1.0) -> np.ndarray:
    """A (height, width) crop, padded with ``fill`` (white paper) where it leaves the image."""
    out = np.full((height, width), fill, dtype=np.asarray(gray).dtype)
    h, w = gray.shape
    t0, l0 = max(top, 0), max(left, 0)
    t1, l1 = min(top + height, h), min(left + width, w)
    if t1 > t0 and l1 > l0:
        out[t0 - top : t1 - top, l0 - left : l1 - left] = gray[t0:t1, l0:l1]
    return out
