"""Dense sliding-window scores: a linear SVM correlated with a HOG block map.

A window of ``w`` x ``w`` cells whose top-left cell is (i, j) has the feature vector
``blocks[i:i+w-1, j:j+w-1].ravel()``, so its linear score is
``sum_{a,b} blocks[i+a, j+b] . W[a, b] + bias`` — a correlation of the block map
with the weight tensor ``W`` (shape ``(w-1, w-1, block, block, orientations)``).
It is computed as one matrix product (every block against every tensor offset)
followed by shifted sums, so the cost is that of one HOG map plus a few array
additions, whatever the number of windows.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mechrec.vision._image import rescale
from mechrec.vision.joints._hog import HOGParams, hog_map


def score_map(blocks: np.ndarray, weights: np.ndarray, bias: float = 0.0) -> np.ndarray:
    """Linear-SVM decision value of every cell-aligned window.

    Parameters
    ----------
    blocks : (n_br, n_bc, block, block, orientations) ndarray
        From :func:`mechrec.vision.hog_map`.
    weights : (k, k, block, block, orientations) ndarray
        The classifier's coefficients reshaped to the window's blocks.
    bias : float

    Returns
    -------
    scores : (n_br - k + 1, n_bc - k + 1) float32 ndarray
        ``scores[i, j]`` belongs to the window whose top-left cell is (i, j).
    """
    k = weights.shape[0]
    n_br, n_bc = blocks.shape[:2]
    if n_br < k or n_bc < k:
        return np.zeros((max(n_br - k + 1, 0), max(n_bc - k + 1, 0)), np.float32)
    flat = blocks.reshape(n_br * n_bc, -1)
    wflat = weights.reshape(k * k, -1).astype(np.float32)
    # (k*k, N) so that each offset's map is contiguous for the shifted sums
    per_offset = (wflat @ flat.T).reshape(k, k, n_br, n_bc)
    out = np.full((n_br - k + 1, n_bc - k + 1), bias, dtype=np.float32)
    for a in range(k):  # loop over the tensor's offsets, not over pixels
        for b in range(k):
            out += per_offset[a, b, a : a + n_br - k + 1, b : b + n_bc - k + 1]
    return out


@dataclass(frozen=True)
class Level:
    """One pyramid level's scores, on the cell grid of window centres.

    ``ys``/``xs`` give window centres in input-image pixels; ``radius`` is the pin
    radius (input pixels) this level is tuned to. Grid point (r, c) is the centre of
    the largest window (``big`` cells) whose top-left cell is (r, c); a window of
    ``w`` cells centred there starts at block (r + (big - w) // 2, c + same).
    """

    scale: float
    radius: float
    ys: np.ndarray  # (R,)
    xs: np.ndarray  # (C,)
    scores: dict[str, np.ndarray]  # name -> (R, C)
    big: int
    blocks: np.ndarray | None = None

    def window_blocks(self, rows: np.ndarray, cols: np.ndarray, window: int) -> np.ndarray:
        """Feature vectors (n, n_features) of ``window``-cell windows centred on grid points."""
        if self.blocks is None:
            raise ValueError("level kept no block map")
        k = window - self.blocks.shape[2] + 1
        off = (self.big - window) // 2
        rows = np.asarray(rows, int) + off
        cols = np.asarray(cols, int) + off
        ii = rows[:, None, None] + np.arange(k)[None, :, None]
        jj = cols[:, None, None] + np.arange(k)[None, None, :]
        return self.blocks[ii, jj].reshape(len(rows), k * k * int(np.prod(self.blocks.shape[2:])))


def pyramid_scales(radius: float, min_radius: float, max_radius: float, step: float) -> np.ndarray:
    """Scales that bring pins of ``min_radius``..``max_radius`` px to ``radius`` px.

    Consecutive scales differ by ``step``; the last one covers ``max_radius``.
    """
    n = int(np.ceil(np.log(max_radius / min_radius) / np.log(step) - 1e-9)) + 1
    radii = min_radius * step ** np.arange(n)
    return radius / radii


def score_level(gray: np.ndarray, scale: float, windows: dict[str, tuple[np.ndarray, float]], *,
                hog: HOGParams, radius: float, dense=None, keep_blocks: bool = False) -> Level:
    """Score classifiers densely at one scale.

    Parameters
    ----------
    gray : (H, W) ndarray
        Input image (ink dark).
    scale : float
        Resize factor of this level.
    windows : dict name -> (weights, bias)
        Classifiers; ``weights`` has shape (k, k, block, block, orientations). All
        are centred on the same points (their windows may differ in size).
    hog : HOGParams
    radius : float
        Canonical pin radius (level pixels) the classifiers were trained at.
    dense : iterable of str, optional
        Which classifiers to score at every grid point (default all); the others
        can be scored at chosen points with :meth:`Level.window_blocks`.
    keep_blocks : bool
        Keep the block map in the result.

    Returns
    -------
    Level
    """
    c = hog.cell
    sides = {name: (w.shape[0] + hog.block - 1) for name, (w, _) in windows.items()}  # window sides, cells
    big = max(sides.values())
    level = rescale(gray, scale)
    sy, sx = level.shape[0] / gray.shape[0], level.shape[1] / gray.shape[1]  # exact, after size rounding
    # pad with paper so that windows centred on the image border are scored too
    pad = (big // 2 + 1) * c
    padded = np.full((level.shape[0] + 2 * pad, level.shape[1] + 2 * pad), 1.0, np.float32)  # np.pad, faster
    padded[pad : pad + level.shape[0], pad : pad + level.shape[1]] = level
    blocks = hog_map(padded, hog)
    rows = blocks.shape[0] - (big - hog.block)
    cols = blocks.shape[1] - (big - hog.block)
    maps = {}
    for name in windows if dense is None else dense:
        w, b = windows[name]
        shift = (big - sides[name]) // 2  # align smaller windows on the big one's centres
        maps[name] = score_map(blocks[shift : shift + rows + w.shape[0] - 1, shift : shift + cols + w.shape[0] - 1],
                               w, b)
    centre = big * c / 2 - 0.5 - pad  # window centre relative to the level image, pixel-centre convention
    ys = ((np.arange(rows) * c + centre) + 0.5) / sy - 0.5
    xs = ((np.arange(cols) * c + centre) + 0.5) / sx - 0.5
    return Level(scale, radius / scale, ys, xs, maps, big, blocks if keep_blocks else None)


def resample(level: Level, name: str, ys: np.ndarray, xs: np.ndarray, *, fill: float = -10.0) -> np.ndarray:
    """Bilinear samples of one level's score map at input-pixel points (broadcast)."""
    from mechrec.vision._bilinear import bilinear

    step_y = level.ys[1] - level.ys[0] if len(level.ys) > 1 else 1.0
    step_x = level.xs[1] - level.xs[0] if len(level.xs) > 1 else 1.0
    fy = (np.asarray(ys, float) - level.ys[0]) / step_y
    fx = (np.asarray(xs, float) - level.xs[0]) / step_x
    fy, fx = np.broadcast_arrays(fy, fx)
    out = bilinear(level.scores[name], fy, fx, mode="constant", cval=fill)
    return out.reshape(fy.shape)
