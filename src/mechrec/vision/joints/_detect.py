"""Joint detection: pyramid heat map, mean-shift maxima, ground strengths (§3.1.1).

Every pyramid level is scored densely (:func:`score_level`); the levels are resampled
onto one grid of the input image (spacing ``config.stride`` px) and combined by a
maximum, which also records the winning level's pin radius. Mean shift on that heat
map, started from its local maxima with a flat kernel as wide as the local pin
radius, isolates the maxima (§3.1.1); modes closer than a radius are merged, and
those with strength below zero are dropped (the paper's rule). Each joint's ground
strength is the ground-pivot classifier's score at the joint's level and position.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mechrec.model import Detections
from mechrec.vision._image import ink_gray, paper_normalize, rescale
from mechrec.vision._model import DetectorModel, default_model
from mechrec.vision.joints._dense import Level, pyramid_scales, resample, score_level
from mechrec.vision.joints._repeats import REPEATS, RepeatSettings

_FLOOR = -10.0  # heat outside every level's reach


@dataclass(frozen=True)
class HeatMap:
    """Combined heat map on a grid of the input image.

    Attributes
    ----------
    ys : (R,) ndarray
    xs : (C,) ndarray
        Grid coordinates, input pixels.
    strength : (R, C) float32 ndarray
        Best joint score over the pyramid.
    level : (R, C) int ndarray
        Index of the level that gave it.
    radius : (L,) ndarray
        Pin radius (input px) of each level.
    """

    ys: np.ndarray
    xs: np.ndarray
    strength: np.ndarray
    level: np.ndarray
    radius: np.ndarray


@dataclass(frozen=True)
class JointDetections:
    """Detected joints (input-image pixels), strongest first."""

    xy: np.ndarray  # (n, 2)
    strength: np.ndarray  # (n,)
    ground_strength: np.ndarray  # (n,)
    radius: np.ndarray  # (n,)
    repeated: np.ndarray | None = None
    """(n,) bool: found at a repeat of another detection's glyph (:mod:`mechrec.vision.joints._repeats`),
    which takes only the places the others leave (:func:`~mechrec.vision.links._classifier.select_detections`);
    None: none was looked for."""

    def __len__(self) -> int:
        return len(self.strength)

    @property
    def ground(self) -> np.ndarray:
        """The detector's ground-pivot classification of each joint, ``(n,)`` bool (:func:`ground_pivots`)."""
        return ground_pivots(self.strength, self.ground_strength)

    def to_detections(self) -> Detections:
        return Detections(self.xy, self.strength, self.ground_strength)

    def to_dict(self) -> dict:
        """The ``detections`` object of the recognition format, with ``radius`` and the
        detector's ``ground`` classification per joint."""
        out = self.to_detections().to_dict()
        for item, r, g in zip(out["joints"], self.radius, self.ground, strict=True):
            item["radius"] = float(r)
            item["ground"] = bool(g)
        return out


TWO_PIVOT_FLOOR = -3.0
"""Ground strength above which one of a figure's two most ground-like joints is ground (:func:`ground_pivots`)."""


def ground_pivots(strength: np.ndarray, ground_strength: np.ndarray, *, floor: float = TWO_PIVOT_FLOOR) -> np.ndarray:
    """Which joints the detector calls ground pivots, ``(n,)`` bool.

    A joint is ground when its ground strength (log-odds) is above 0, and also when it
    is one of the two most ground-like joints (ground strength, among those of
    strength above 0) with a ground strength above ``floor``: a linkage's frame holds
    at least two pivots, and a figure's pivots that the ground trees doubt (a
    hatching blurred to grey on a scan) are still its most ground-like joints
    (measured in ``docs/detector/README.md``). Recognition reads the ground strengths
    and its own rules instead.
    """
    strength = np.asarray(strength, float)
    g = np.asarray(ground_strength, float)
    out = g > 0
    joints = np.flatnonzero(strength > 0)
    top = joints[np.argsort(-g[joints], kind="stable")[:2]]
    out[top[g[top] > floor]] = True
    return out


def pyramid(gray: np.ndarray, model: DetectorModel, *, dense=("joint",), keep_blocks: bool = True) -> list[Level]:
    """Score the ``dense`` classifiers at every grid point of every pyramid level."""
    cfg = model.config
    levels = []
    for s in pyramid_scales(cfg.radius, cfg.min_radius, cfg.max_radius, cfg.scale_step):
        if min(gray.shape) * s < cfg.side("ground") / 2:
            break  # the image is smaller than a window at this scale
        levels.append(score_level(gray, float(s), model.windows(), hog=cfg.hog, radius=cfg.radius,
                                  dense=dense, keep_blocks=keep_blocks))
    return levels


def combine(levels: list[Level], shape: tuple[int, int], stride: int) -> HeatMap:
    """Resample every level onto a ``stride``-px grid and take the maximum."""
    h, w = shape
    ys = np.arange(stride / 2 - 0.5, h, stride)
    xs = np.arange(stride / 2 - 0.5, w, stride)
    stack = np.stack([resample(lv, "joint", ys[:, None], xs[None, :], fill=_FLOOR) for lv in levels])
    best = stack.argmax(axis=0)
    strength = np.take_along_axis(stack, best[None], axis=0)[0].astype(np.float32)
    return HeatMap(ys, xs, strength, best, np.array([lv.radius for lv in levels]))


MAX_SEEDS = 300
"""Mean shift starts from at most this many local maxima of a heat map, the strongest:
the merge of converged modes costs memory quadratic in their number and the climb time
linear in it, and a permissive model (one calibrated for recall on figures with
undrawn pins) can put tens of thousands of maxima above a low threshold. The second
stage reads the 60 strongest modes."""


def mean_shift_maxima(heat: HeatMap, *, min_strength: float = 0.0, max_iter: int = 50,
                      tol: float = 0.05, max_seeds: int = MAX_SEEDS) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Modes of the positive part of a heat map (mean shift, flat kernel).

    Seeds are the heat map's local maxima above ``min_strength`` (the ``max_seeds``
    strongest, default :data:`MAX_SEEDS`); each climbs with a
    flat kernel of radius equal to the pin radius of the level that won at the seed
    (at least the grid spacing), weighting grid points by their strength above
    ``min_strength``. Converged modes closer than the kernel radius are merged,
    strongest first.

    The kernel only ever covers a few grid points, so each mode gathers the grid
    points of a fixed window around it (``(2k + 1)**2`` offsets, ``k`` kernel radii
    in grid steps) instead of measuring its distance to every positive point: the
    same result as the all-pairs form, at a cost that grows with the number of
    modes only.

    Returns
    -------
    xy : (n, 2) ndarray
    strength : (n,) ndarray
        Highest heat within the kernel around each mode.
    radius : (n,) ndarray
    """
    from mechrec.vision._filters import maximum_filter3

    hm = heat.strength
    empty = (np.zeros((0, 2)), np.zeros(0), np.zeros(0))
    positive = hm > min_strength
    if not positive.any():
        return empty
    peaks = positive & (hm == maximum_filter3(hm, _FLOOR))
    py, px = np.nonzero(peaks)
    if len(py) > max_seeds:
        top = np.sort(np.argsort(-hm[py, px], kind="stable")[:max_seeds])
        py, px = py[top], px[top]
    modes = np.column_stack([heat.xs[px], heat.ys[py]])  # (M, 2)
    spacing = float(heat.xs[1] - heat.xs[0]) if len(heat.xs) > 1 else 1.0
    band = np.maximum(heat.radius[heat.level[py, px]], spacing * 1.01)  # (M,)
    k = int(np.ceil(band.max() / spacing)) + 1
    off = np.arange(-k, k + 1)
    weight_map = np.where(positive, hm.astype(np.float64) - min_strength, 0.0)
    x0, y0 = float(heat.xs[0]), float(heat.ys[0])
    n_r, n_c = hm.shape

    def window(modes, heat: bool = False):
        """Grid points (x, y) and weights (or, with ``heat``, the heat) around each mode,
        masked to its kernel. The row and column terms are computed on their own axes
        and broadcast (the same values); the weights need no test of ``positive``, as
        ``weight_map`` is 0 wherever it fails."""
        r = np.rint((modes[:, 1] - y0) / spacing).astype(int)[:, None, None] + off[None, :, None]
        c = np.rint((modes[:, 0] - x0) / spacing).astype(int)[:, None, None] + off[None, None, :]
        inside = ((r >= 0) & (r < n_r)) & ((c >= 0) & (c < n_c))
        r, c = np.clip(r, 0, n_r - 1), np.clip(c, 0, n_c - 1)
        gx, gy = x0 + c * spacing, y0 + r * spacing
        near = inside & ((gx - modes[:, 0, None, None]) ** 2 + (gy - modes[:, 1, None, None]) ** 2
                         <= band[:, None, None] ** 2)
        gx, gy = np.broadcast_to(gx, inside.shape), np.broadcast_to(gy, inside.shape)
        if heat:
            return np.where(near & positive[r, c], hm[r, c], -np.inf)
        return gx, gy, np.where(near, weight_map[r, c], 0.0)

    for _ in range(max_iter):
        gx, gy, w = window(modes)
        total = w.sum(axis=(1, 2))
        mean = np.column_stack([(w * gx).sum(axis=(1, 2)), (w * gy).sum(axis=(1, 2))])
        mean /= np.maximum(total, 1e-12)[:, None]
        new = np.where(total[:, None] > 0, mean, modes)
        moved = np.abs(new - modes).max()
        modes = new
        if moved < tol:
            break
    strength = window(modes, heat=True).max(axis=(1, 2))
    order = np.argsort(-strength, kind="stable")
    modes, strength, band = modes[order], strength[order], band[order]
    dist = np.hypot(*(modes[:, None, :] - modes[None, :, :]).transpose(2, 0, 1))
    reach = np.maximum(band[:, None], band[None, :])
    suppressed = np.zeros(len(modes), bool)
    keep: list[int] = []
    for m in range(len(modes)):  # greedy merge, strongest first (a loop over kept joints)
        if not suppressed[m]:
            keep.append(m)
            suppressed |= dist[m] <= reach[m]
    keep_arr = np.array(keep, dtype=int)
    strength = strength[keep_arr]
    ok = strength >= min_strength
    return modes[keep_arr][ok], strength[ok].astype(float), band[keep_arr][ok].astype(float)


def _ground_strengths(levels: list[Level], heat: HeatMap, xy: np.ndarray, model: DetectorModel) -> np.ndarray:
    """Ground classifier score at each joint, at the level that detected it.

    The ground window is scored only there (not densely): the best of the grid
    points of that level within one cell of the joint.
    """
    if len(xy) == 0:
        return np.zeros(0)
    iy = np.clip(np.searchsorted(heat.ys, xy[:, 1]), 0, len(heat.ys) - 1)
    ix = np.clip(np.searchsorted(heat.xs, xy[:, 0]), 0, len(heat.xs) - 1)
    lev = heat.level[iy, ix]
    w, b = model.ground_weights.ravel(), model.ground_bias
    out = np.full(len(xy), _FLOOR)
    for k, lv in enumerate(levels):  # loop over pyramid levels
        sel = np.nonzero(lev == k)[0]
        if not len(sel):
            continue
        r0 = np.searchsorted(lv.ys, xy[sel, 1]) - 1
        c0 = np.searchsorted(lv.xs, xy[sel, 0]) - 1
        for dr in (0, 1):
            for dc in (0, 1):
                r = np.clip(r0 + dr, 0, len(lv.ys) - 1)
                c = np.clip(c0 + dc, 0, len(lv.xs) - 1)
                score = lv.window_blocks(r, c, model.config.ground_window) @ w + b
                out[sel] = np.maximum(out[sel], score)
    return out


def first_stage(gray: np.ndarray, model: DetectorModel, min_strength: float):
    """The HOG-SVM stage on a working image: heat map, mean-shift maxima and a ground scorer.

    Returns
    -------
    None when the image is smaller than one window, else
    ``(heat, xy, strength, radius, ground_at)`` where ``ground_at(xy) -> (n,)``
    scores the ground window at any points (:func:`_ground_strengths`).
    """
    levels = pyramid(gray, model)
    if not levels:
        return None
    heat = combine(levels, gray.shape, model.config.stride)
    xy, strength, radius = mean_shift_maxima(heat, min_strength=min_strength)
    return heat, xy, strength, radius, lambda at: _ground_strengths(levels, heat, np.asarray(at, float).reshape(-1, 2),
                                                                    model)


def detect(image: np.ndarray, model: DetectorModel | None = None, *, min_strength: float = 0.0,
           return_heat: bool = False, second_stage: bool = True, normalized: bool = False,
           repeats: RepeatSettings | None = REPEATS):
    """Find the joints of a linkage image.

    Parameters
    ----------
    image : (H, W) or (H, W, 3) ndarray
        Values in [0, 1], white paper (e.g. from :func:`load_image`).
    model : DetectorModel, optional
        Defaults to the shipped model.
    min_strength : float
        Maxima weaker than this are dropped (the paper's rule: 0).
    return_heat : bool
        Also return the :class:`HeatMap` (input-image coordinates).
    second_stage : bool
        Verify and re-centre the candidates with the model's second stage
        (:mod:`mechrec.vision.joints._verify`), when it has one; the strengths are then
        the second stage's.
    normalized : bool
        ``image`` is already the stretched ink gray of :func:`paper_normalize`
        (as a :class:`TrainingImage`'s ``gray``): it is not stretched again, which
        on faint pages would not be the identity.
    repeats : RepeatSettings or None
        With the second stage, also verify the places that repeat a probable
        detection's glyph (:mod:`mechrec.vision.joints._repeats`); None: only the
        first stage's candidates.

    Returns
    -------
    detections : JointDetections
    heat : HeatMap
        Only with ``return_heat``.
    """
    model = default_model() if model is None else model
    cfg = model.config
    gray = image if normalized else paper_normalize(ink_gray(image))
    shrink = min(1.0, cfg.max_side / max(gray.shape))
    work = rescale(gray, shrink) if shrink < 1 else gray
    verifier = model.verifier if second_stage else None
    stage = first_stage(work, model, min_strength if verifier is None else verifier.candidate_threshold)
    if stage is None:
        det = JointDetections(np.zeros((0, 2)), np.zeros(0), np.zeros(0), np.zeros(0))
        heat = HeatMap(np.zeros(0), np.zeros(0), np.zeros((0, 0), np.float32), np.zeros((0, 0), int), np.zeros(0))
        return (det, heat) if return_heat else det
    heat, xy, strength, radius, ground_at = stage
    repeated = None
    if verifier is None:
        ground = ground_at(xy)
    else:
        from mechrec.vision.joints._verify import verify

        first = (xy, strength, radius)
        xy, strength, ground, radius = verify(work, xy, strength, radius, verifier, ground_at)
        if repeats is not None:
            from mechrec.vision.joints._repeats import with_repeats

            xy, strength, ground, radius, repeated = with_repeats(work, first, (xy, strength, ground, radius),
                                                                  verifier, ground_at, model.joint_calibration,
                                                                  repeats)
        ok = strength >= min_strength
        xy, strength, ground, radius = xy[ok], strength[ok], ground[ok], radius[ok]
        repeated = None if repeated is None else repeated[ok]
    if shrink < 1:  # report in the caller's pixels (pixel-centre convention)
        xy = (xy + 0.5) / shrink - 0.5
        radius = radius / shrink
        heat = HeatMap((heat.ys + 0.5) / shrink - 0.5, (heat.xs + 0.5) / shrink - 0.5, heat.strength, heat.level,
                       heat.radius / shrink)
    det = JointDetections(xy.reshape(-1, 2), strength, ground, radius, repeated)
    return (det, heat) if return_heat else det
