"""Which detections reach the optimizer when the calibrated probability alone would lose a pin.

:func:`mechrec.vision.links._classifier.select_detections` keeps the ``max_joints``
most probable detections above ``min_probability``. On real figures the calibration,
fitted on synthetic drawings, can rank a pin of an unfamiliar glyph below the letters
of a label, the cells of a table or the dots of a grid, which then take its place.
What tells them apart is what the figure draws between them: a joint is where a
link's stroke ends, so an ink segment runs from it to another probable joint, while a
letter, a table cell or a dot is linked by ink to no such joint.

:func:`supported_selection` looks at the next ``reserve`` detections as well, measures
the straight-segment ink coverage between all of them (:func:`line_coverage`) and
lets a detection outside the selection that an ink segment links to a probable joint
(its *support*) take a free place, or the place of a selected detection that no ink
segment links to any (the least probable first). A detection lying on a covered
segment between two others is a mark on that link, not its end, and has no support.
The settings and their measurement are in ``docs/recognition/settings.md``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class SupportSettings:
    """The supported selection's thresholds."""

    reserve: int = 6
    """Detections beyond ``max_joints`` (most probable first) that may take a place."""
    min_probability: float = 0.002
    """Reserve detections less probable than this are never considered."""
    anchor_probability: float = 0.5
    """A detection this probable anchors support: an ink segment to it supports the other end."""
    linked: float = 0.9
    """Straight-segment ink coverage above which two detections are linked."""
    isolated: float = 0.5
    """A selected detection whose best coverage to any anchor is below this is isolated."""
    min_separation: float = 3.0
    """Pin radii between two detections for a segment between them to count."""
    on_link: float = 1.5
    """Pin radii from a linked segment within which a detection is a mark on that link."""


def support(xy: np.ndarray, probability: np.ndarray, radius: np.ndarray, coverage: np.ndarray,
            settings: SupportSettings = SupportSettings()) -> np.ndarray:
    """Each detection's best ink coverage to an anchor, 0 for marks on a linked segment, ``(n,)``.

    ``coverage`` is ``(n, n)`` straight-segment ink coverage, ``radius`` the pin radii (px).
    """
    xy = np.asarray(xy, float).reshape(-1, 2)
    n = len(xy)
    if n < 2:
        return np.zeros(n)
    r = float(np.median(radius))
    d = np.linalg.norm(xy[:, None] - xy[None], axis=-1)
    far = d >= settings.min_separation * r
    anchor = np.asarray(probability, float) >= settings.anchor_probability
    best = np.where(far & anchor[None, :], coverage, 0.0)
    np.fill_diagonal(best, 0.0)
    score = best.max(axis=1)
    # a detection on the segment between two linked detections is a mark on that link
    a, b = np.nonzero(np.triu((coverage >= settings.linked) & far, 1))
    if len(a):
        seg = xy[b] - xy[a]  # (m, 2)
        length2 = np.maximum((seg ** 2).sum(axis=1), 1e-9)
        t = ((xy[:, None] - xy[a][None]) * seg[None]).sum(axis=-1) / length2[None]  # (n, m)
        foot = xy[a][None] + np.clip(t, 0.0, 1.0)[..., None] * seg[None]
        off = np.linalg.norm(xy[:, None] - foot, axis=-1)
        between = (t > 0) & (t < 1) & (off <= settings.on_link * r)
        between &= (d[:, a] >= settings.min_separation * r) & (d[:, b] >= settings.min_separation * r)
        score[between.any(axis=1)] = 0.0
    return score


def supported_selection(keep: np.ndarray, probability: np.ndarray, xy: np.ndarray, radius: np.ndarray, coverage_of,
                        *, max_joints: int, settings: SupportSettings = SupportSettings()) -> np.ndarray:
    """The selection ``keep`` with supported reserve detections in the places of free or isolated ones.

    Parameters
    ----------
    keep : (k,) int ndarray
        Indices of the probability-selected detections, most probable first.
    probability, xy, radius : arrays over every detection above the floor
    coverage_of : callable
        ``coverage_of(indices) -> (m, m)`` straight-segment ink coverage among those detections.
    max_joints : int
        The selection's size limit.

    Returns
    -------
    (k',) int ndarray of indices, most probable first; ``keep`` itself when nothing changes.
    """
    keep = np.asarray(keep, int)
    probability = np.asarray(probability, float)
    order = np.argsort(-probability, kind="stable")
    chosen = set(keep.tolist())
    reserve = [int(i) for i in order if int(i) not in chosen and probability[i] >= settings.min_probability]
    reserve = reserve[: settings.reserve]
    if not reserve:
        return keep
    pool = np.array(keep.tolist() + reserve, int)
    s = support(xy[pool], probability[pool], radius[pool], coverage_of(pool), settings)
    s_of = dict(zip(pool.tolist(), s.tolist(), strict=True))
    joiners = sorted((i for i in reserve if s_of[i] >= settings.linked), key=lambda i: (-s_of[i], -probability[i]))
    if not joiners:
        return keep
    leavers = sorted((i for i in keep.tolist() if s_of[i] < settings.isolated), key=lambda i: probability[i])
    out = keep.tolist()
    for i in joiners:
        if len(out) < max_joints:
            out.append(i)
        elif leavers:
            out.remove(leavers.pop(0))
            out.append(i)
        else:
            break
    if out == keep.tolist():  # no place was free or freed
        return keep
    out = np.array(out, int)
    return out[np.argsort(-probability[out], kind="stable")]
