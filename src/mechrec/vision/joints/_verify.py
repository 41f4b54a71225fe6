"""The second detection stage: verify and re-centre the first stage's candidates.

The HOG-SVM heat map (first stage, the paper's) finds nearly every pin, among many
marks that are not pins, and its mean-shift modes can sit a pin radius or more off
the pin when a ground symbol or a label shares the window. The second stage looks
again at each of the strongest candidates with the pin-shape features of
:mod:`mechrec.vision.joints._features` and a gradient-boosted tree classifier:

1. **Re-centring.** The classifier is evaluated on a coarse grid of positions
   around the candidate (up to one pin radius away, half a radius apart), then on
   a fine grid (a quarter radius apart) around the best of those; the candidate
   moves to the best position and takes its score (a wider search lets candidates
   jump to a neighbouring pin and be merged there: ``docs/detector/README.md``). A
   candidate from a coarse pyramid level also starts from a grid across its level's
   window (:func:`seeds`), and the best of those starts is kept where
   it beats the candidates' own results near it: such a mode can sit beyond one
   radius of a small pin drawn on a ground symbol. The classifier is trained to score only
   positions within ``positive_within`` radii of a pin centre as pins, so the
   argmax is a centre.
2. **Verification.** The score (a log-odds, shifted so that a chosen recall of
   held-back training joints scores above zero) becomes the joint's strength.
   Every candidate is described at the figure's pin radius, measured on the
   image at its strongest candidates (:func:`measured_radius`; older models: the
   median level radius, :func:`typical_radius`), not at the radius of the pyramid
   level that found it.
3. **Merging.** Re-centred candidates that landed on one pin are merged,
   strongest first.
4. **Ground pivots.** A second tree classifier, trained on true joints only, gives
   each joint its ground strength (log-odds of a frame symbol at the pin).

The trees are scikit-learn's :class:`~sklearn.ensemble.HistGradientBoostingClassifier`
at training time, stored as flat arrays (:class:`Trees`) in the model file and
evaluated with numpy, so detection needs neither scikit-learn nor pickles.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from mechrec.vision.joints._features import N_CONTEXT, candidate_features, context_features, ground_features


def grid(half: int, step: float) -> np.ndarray:
    """Offsets ``(k, 2)`` of a square grid, ``2 * half + 1`` points a side, ``step`` apart."""
    g = np.arange(-half, half + 1) * step
    return np.stack(np.meshgrid(g, g), axis=-1).reshape(-1, 2)


COARSE_OFFSETS = grid(2, 0.5)  # (25, 2), in pin radii: up to one radius away
FINE_OFFSETS = grid(1, 0.25)  # (9, 2)


TREE_CHUNK = 65536
"""Elements (samples x trees) per chunk of :meth:`Trees.decision_function` (default
65536): its six buffers (a few MB in all) then stay in the processor's cache, a
third faster on the second stage's thousands of positions than one chunk of all."""


@dataclass(frozen=True)
class Trees:
    """Boosted binary trees as flat arrays, padded to one node count.

    ``decision_function(X) = baseline + sum_t value[t, leaf_t(X)]``, where a sample
    goes left at node ``m`` of tree ``t`` when ``X[:, feature[t, m]] <= threshold[t, m]``.
    """

    feature: np.ndarray  # (T, M) int16
    threshold: np.ndarray  # (T, M) float32
    left: np.ndarray  # (T, M) int16
    right: np.ndarray  # (T, M) int16
    value: np.ndarray  # (T, M) float32
    leaf: np.ndarray  # (T, M) bool
    baseline: float
    depth: int

    @classmethod
    def from_sklearn(cls, clf) -> Trees:
        """Export a fitted binary :class:`~sklearn.ensemble.HistGradientBoostingClassifier`."""
        trees = [p[0].nodes for p in clf._predictors]
        m = max(len(t) for t in trees)

        def pad(field, dtype, fill=0):
            out = np.full((len(trees), m), fill, dtype)
            for k, t in enumerate(trees):
                out[k, : len(t)] = t[field]
            return out

        return cls(pad("feature_idx", np.int16), pad("num_threshold", np.float32), pad("left", np.int16),
                   pad("right", np.int16), pad("value", np.float32), pad("is_leaf", bool, True),
                   float(np.ravel(clf._baseline_prediction)[0]), int(max(t["depth"].max() for t in trees)))

    def decision_function(self, X: np.ndarray) -> np.ndarray:
        """Log-odds of the positive class, ``(n,)`` float64.

        All trees descend together on flat arrays in which a leaf is its own
        child, so ``depth`` steps of a few gathers reach every leaf. Samples go
        through in chunks of :data:`TREE_CHUNK` elements (samples x trees) whose
        buffers stay in the processor's cache: each sample's sum is its own, so the
        chunks change no value.
        """
        X = np.asarray(X, np.float32)
        n, n_trees = len(X), self.feature.shape[0]
        if n and X.shape[1] <= self._max_feature:
            raise IndexError(f"the trees read feature {self._max_feature}, X has {X.shape[1]} columns")
        rows = max(1, TREE_CHUNK // max(n_trees, 1))
        out = np.empty(n)
        for s in range(0, n, rows):
            out[s : s + rows] = self._descend(X[s : s + rows])
        return out

    def _descend(self, X: np.ndarray) -> np.ndarray:
        """:meth:`decision_function` of one chunk of samples, into buffers allocated once."""
        n, (n_trees, m) = len(X), self.feature.shape
        feature, threshold, children = self._flat
        node = np.empty((n, n_trees), np.intp)  # flat node index
        node[:] = np.arange(n_trees) * m
        base = (np.arange(n, dtype=np.intp) * X.shape[1])[:, None]
        flat_x = X.ravel()
        index, nxt = np.empty_like(node), np.empty_like(node)
        x, thr = np.empty(node.shape, np.float32), np.empty(node.shape, np.float32)
        go_left = np.empty(node.shape, bool)
        for _ in range(self.depth):  # one step down every tree at once
            np.take(feature, node, out=index, mode="clip")  # every index is in range (checked above)
            index += base
            np.take(flat_x, index, out=x, mode="clip")
            np.take(threshold, node, out=thr, mode="clip")
            np.less_equal(x, thr, out=go_left)
            node <<= 1  # children[2 * node] is the right child, children[2 * node + 1] the left
            node += go_left
            np.take(children, node, out=nxt, mode="clip")
            node, nxt = nxt, node
        return self.baseline + self.value.ravel()[node].sum(axis=1, dtype=np.float64)

    @cached_property
    def _max_feature(self) -> int:
        """The largest feature index any split reads (-1 for trees of leaves only)."""
        split = ~self.leaf
        return int(self.feature[split].max()) if split.any() else -1

    @cached_property
    def _flat(self):
        """Flat ``feature, threshold`` and ``children`` (right, left per node) with leaves looping to themselves."""
        n_trees, m = self.feature.shape
        offset = (np.arange(n_trees) * m)[:, None]
        own = offset + np.arange(m)[None, :]
        left = np.where(self.leaf, own, offset + self.left).ravel()
        right = np.where(self.leaf, own, offset + self.right).ravel()
        feature = np.where(self.leaf, 0, self.feature).astype(np.intp).ravel()
        children = np.stack([right, left], axis=1).astype(np.intp).ravel()
        return feature, self.threshold.ravel(), children

    def to_arrays(self, prefix: str) -> dict[str, np.ndarray]:
        return {f"{prefix}_{k}": np.asarray(getattr(self, k)) for k in
                ("feature", "threshold", "left", "right", "value", "leaf", "baseline", "depth")}

    @classmethod
    def from_arrays(cls, z, prefix: str) -> Trees:
        g = {k: z[f"{prefix}_{k}"] for k in ("feature", "threshold", "left", "right", "value", "leaf",
                                              "baseline", "depth")}
        return cls(g["feature"].astype(np.int16), g["threshold"].astype(np.float32), g["left"].astype(np.int16),
                   g["right"].astype(np.int16), g["value"].astype(np.float32), g["leaf"].astype(bool),
                   float(g["baseline"]), int(g["depth"]))


@dataclass(frozen=True)
class Verifier:
    """The second stage: joint trees (with their score shift) and ground trees."""

    joint: Trees
    ground: Trees
    shift: float = 0.0
    max_candidates: int = 60
    candidate_threshold: float = -0.3
    merge_radii: float = 1.5
    calibration: tuple[float, float, float] | None = None
    """Platt scaling ``(a, b, c)`` of the shifted scores into joint probabilities
    (:func:`mechrec.vision.links._classifier.joint_probability`), fitted with the shift on the
    training images the joint trees did not see; None in models trained before it."""
    radius_rule: str = "typical"
    """How the figure's pin radius is found (:func:`figure_radius`), as stored in the
    model file: ``"measured-half"`` or ``"measured"`` in models that store a rule,
    ``"typical"`` (the default) for older files, which do not."""

    def to_arrays(self) -> dict[str, np.ndarray]:
        out = {**self.joint.to_arrays("verifier_joint"), **self.ground.to_arrays("verifier_ground")}
        out["verifier_settings"] = np.array([self.shift, self.max_candidates, self.candidate_threshold,
                                             self.merge_radii], np.float64)
        if self.calibration is not None:
            out["verifier_calibration"] = np.array(self.calibration, np.float64)
        out["verifier_radius_rule"] = np.array(self.radius_rule)
        return out

    @classmethod
    def from_arrays(cls, z) -> Verifier:
        shift, max_c, thr, merge = (float(v) for v in z["verifier_settings"])
        cal = tuple(float(v) for v in z["verifier_calibration"]) if "verifier_calibration" in z.files else None
        rule = str(z["verifier_radius_rule"]) if "verifier_radius_rule" in z.files else "typical"
        return cls(Trees.from_arrays(z, "verifier_joint"), Trees.from_arrays(z, "verifier_ground"), shift,
                   int(max_c), thr, merge, cal, rule)


def typical_radius(strength: np.ndarray, radius: np.ndarray) -> float:
    """The pin radius of a figure: the median level radius of its strongest candidates.

    The level that wins a candidate's heat is a poor guide to its own pin size (a
    small pin inside a ground symbol wins at a coarse level), while the pins of one
    figure share one size; the second stage describes every candidate at this one
    radius. (On the 115 training images of ``mech130``, every joint of 97 % of the
    images was found this way, against 90 % at each candidate's own level radius.)
    """
    top = np.argsort(-np.asarray(strength), kind="stable")[:N_CONTEXT]
    return float(np.median(np.asarray(radius)[top])) if len(top) else 1.0


PIN_COVERAGE = 0.75
"""Share of directions that must find ink for a round mark to reach a radius (:func:`pin_extent`)."""


def _coverage(gray: np.ndarray, pts: np.ndarray, scale: float, step: float = 0.5, angles: int = 48):
    """Radii ``(m,)`` up to ``3 * scale`` and, per point and radius, the share of
    ``angles`` directions that find ink (gray below one half) within half a pixel, ``(n, m)``."""
    from mechrec.vision._bilinear import bilinear
    from mechrec.vision._filters import maximum_filter1d

    pts = np.asarray(pts, float).reshape(-1, 2)
    rho = np.arange(0.0, 3.0 * scale + step, step)
    theta = np.arange(angles) * (2 * np.pi / angles)
    x = pts[:, 0, None, None] + rho * np.cos(theta)[:, None]  # (n, angles, rho)
    y = pts[:, 1, None, None] + rho * np.sin(theta)[:, None]
    gray = np.asarray(gray, np.float32)
    ink = bilinear(gray, y, x, mode="constant", cval=1.0).reshape(x.shape) < 0.5
    near = maximum_filter1d(ink.astype(np.uint8), max(1, round(1.0 / step)) | 1, axis=2)
    return rho, near.mean(axis=1)


def _extent(rho: np.ndarray, cover: np.ndarray, coverage: float) -> np.ndarray:
    reached = cover >= coverage
    last = reached.shape[1] - 1 - np.argmax(reached[:, ::-1], axis=1)
    return np.where(reached.any(axis=1), rho[last], np.nan)


def pin_extent(gray: np.ndarray, pts: np.ndarray, scale: float, *, coverage: float = PIN_COVERAGE) -> np.ndarray:
    """Radius of the round mark centred at each point, ``(n,)`` pixels, NaN where none.

    The largest radius (searched up to ``3 * scale``) at which ``coverage`` of 48
    directions find ink (gray below one half) within half a pixel: the outer edge
    of a filled pin, a ring or a double ring, which links leaving the pin (a
    minority of directions) do not extend. Off-centre, a ring is not covered at
    any one radius and a disc only to a smaller one.
    """
    return _extent(*_coverage(gray, pts, scale), coverage)


def measured_radius(gray: np.ndarray, xy: np.ndarray, strength: np.ndarray, radius: np.ndarray, *,
                    least: float = 0.5) -> float:
    """The figure's pin radius measured on the image at its strongest candidates.

    :func:`typical_radius` (the pyramid levels' guess, often wrong by a factor of
    two on blurred small pins) sets the search scale ``r0``. Each of the
    :data:`N_CONTEXT` strongest candidates moves, on a coarse grid within ``r0``
    and then ever finer ones down to half a pixel, to where a round mark is most
    complete: the best share of directions finding ink at one radius between
    ``least * r0`` and ``3 r0`` (which falls off smoothly as a ring's centre is
    missed), ties going to the larger :func:`pin_extent` (a disc's centre). The
    median of the candidates' extents there is the radius (``r0`` when none has a
    round mark). The radii searched start at ``least * r0`` (default a half; the
    ``"measured"`` rule of older models starts at a third, where a point inside a
    blurred stroke is covered all round and wins over a ring's centre). No classifier
    is involved, so training describes its samples exactly as detection does. How
    close it comes to the drawn pin radius: ``docs/detector/README.md``.
    """
    top = np.argsort(-np.asarray(strength), kind="stable")[:N_CONTEXT]
    if not len(top):
        return 1.0
    r0 = float(np.median(np.asarray(radius)[top]))
    k = len(top)
    centres = np.asarray(xy, float).reshape(-1, 2)[top]
    best = np.full(k, -np.inf)
    extent = np.full(k, np.nan)
    steps = [COARSE_OFFSETS * r0, FINE_OFFSETS * r0]
    while steps[-1].max() > 0.6:  # halve the fine grid down to about half a pixel
        steps.append(steps[-1] / 2)
    for offsets in steps:
        pts = centres[:, None, :] + offsets[None]  # (k, m, 2)
        rho, cover = _coverage(gray, pts.reshape(-1, 2), r0)
        ext = _extent(rho, cover, PIN_COVERAGE)
        score = cover[:, rho >= least * r0].max(axis=1) + 0.1 * np.nan_to_num(ext, nan=0.0) / (3 * r0)
        score, ext = score.reshape(k, -1), ext.reshape(k, -1)
        pick = score.argmax(axis=1)
        better = score[np.arange(k), pick] > best
        best = np.where(better, score[np.arange(k), pick], best)
        extent = np.where(better, ext[np.arange(k), pick], extent)
        centres = np.where(better[:, None], pts[np.arange(k), pick], centres)
    found = extent[np.isfinite(extent)]
    return float(np.clip(np.median(found), r0 / 3.0, 3.0 * r0)) if len(found) else r0


def figure_radius(rule: str, gray: np.ndarray, xy: np.ndarray, strength: np.ndarray, radius: np.ndarray) -> float:
    """The pin radius every candidate of a figure is described at, by the model's ``rule``
    (``"typical"``: :func:`typical_radius`; ``"measured-half"``: :func:`measured_radius`;
    ``"measured"``: the same from a third of the level radius, as in older models)."""
    if rule in ("measured", "measured-half"):
        return measured_radius(gray, xy, strength, radius, least=1 / 3 if rule == "measured" else 0.5)
    if rule == "typical":
        return typical_radius(strength, radius)
    raise ValueError(f"unknown pin-radius rule {rule!r}")


def offsets_features(gray, xy, radius, context, offsets):
    """Features at ``xy + offsets * radius`` for every candidate: positions ``(n, K, 2)``, features ``(n*K, F)``."""
    pos = np.asarray(xy, float)[:, None, :] + offsets[None, :, :] * np.asarray(radius, float)[:, None, None]
    k = len(offsets)
    feats = candidate_features(gray, pos.reshape(-1, 2), np.repeat(radius, k), np.repeat(context, k, axis=0))
    return pos, feats


def recentre(gray: np.ndarray, xy: np.ndarray, radius: np.ndarray, context: np.ndarray,
             trees: Trees) -> tuple[np.ndarray, np.ndarray]:
    """Move each candidate to its best-scoring position (coarse, then fine grid).

    Returns
    -------
    xy : (n, 2) ndarray
    score : (n,) ndarray
        The joint trees' log-odds at the new position (unshifted).
    """
    n = len(xy)
    pos, feats = offsets_features(gray, xy, radius, context, COARSE_OFFSETS)
    s = trees.decision_function(feats).reshape(n, len(COARSE_OFFSETS))
    best = s.argmax(axis=1)
    xy, score = pos[np.arange(n), best], s[np.arange(n), best]
    # the fine grid's centre is the coarse winner itself, already scored
    centre = np.flatnonzero(~FINE_OFFSETS.any(axis=1))
    ring = np.flatnonzero(FINE_OFFSETS.any(axis=1))
    pos = np.empty((n, len(FINE_OFFSETS), 2))
    pos[:, centre] = xy[:, None, :]
    pos[:, ring], feats = offsets_features(gray, xy, radius, context, FINE_OFFSETS[ring])
    s = np.empty((n, len(FINE_OFFSETS)))
    s[:, centre] = score[:, None]
    s[:, ring] = trees.decision_function(feats).reshape(n, len(ring))
    best = s.argmax(axis=1)
    return pos[np.arange(n), best], s[np.arange(n), best]


SEED_LEVELS = 1.5
"""A candidate whose pyramid level's pin radius exceeds this many figure radii is
also re-centred from :func:`seeds` across its window."""


SEED_APART = 3.0
"""An extra start's result is kept only where it is stronger than every candidate's
own result within this many figure radii (:func:`verify`)."""


def seeds(xy: np.ndarray, level_radius: np.ndarray, pin: float) -> tuple[np.ndarray, np.ndarray]:
    """Start positions for :func:`recentre`: every candidate, and more around the coarse-level ones.

    A coarse pyramid level fires on a small pin together with what surrounds it (a
    ground symbol, a label), and its mean-shift mode can sit further from the pin
    than re-centring reaches (one figure radius ``pin``). Such a candidate, found at
    a level radius ``r > SEED_LEVELS * pin``, also starts from a square grid of
    points ``2 * pin`` apart across ``r`` of it, so that re-centring covers its
    window; the starts that land on one pin are merged afterwards.

    Returns
    -------
    start : (m, 2) ndarray
        The candidates first, in order, then the extra starts.
    owner : (m,) int ndarray
        The candidate each start comes from.
    """
    xy = np.asarray(xy, float).reshape(-1, 2)
    level_radius = np.asarray(level_radius, float)
    start, owner = [xy], [np.arange(len(xy))]
    for k in np.nonzero(level_radius > SEED_LEVELS * pin)[0]:  # loop over coarse-level candidates
        half = int(np.ceil((level_radius[k] - pin) / (2 * pin)))
        g = grid(half, 2 * pin)
        g = g[np.any(g != 0, axis=1)]
        start.append(xy[k] + g)
        owner.append(np.full(len(g), k))
    return np.concatenate(start), np.concatenate(owner)


def _with_extra(xy, score, radius, context, owner, own: int, pin: float):
    """The candidates' own results (the first ``own`` starts) and, of each candidate's
    extra starts, the best one where it beats every own result within
    :data:`SEED_APART` figure radii ``pin``."""
    extra = np.arange(own, len(xy))
    order = extra[np.lexsort((-score[extra], owner[extra]))]
    best = order[np.r_[True, owner[order][1:] != owner[order][:-1]]]
    near = np.hypot(*(xy[best][:, None, :] - xy[None, :own, :]).transpose(2, 0, 1)) <= SEED_APART * pin
    beats = score[best][:, None] > score[None, :own]
    take = np.r_[np.arange(own), best[~np.any(near & ~beats, axis=1)]]
    return xy[take], score[take], radius[take], context[take]


def merge(xy: np.ndarray, score: np.ndarray, radius: np.ndarray, reach: float) -> np.ndarray:
    """Indices of the candidates kept, strongest first; a candidate within
    ``reach`` x the larger radius of a stronger kept one is merged into it."""
    order = np.argsort(-score, kind="stable")
    xy, radius = xy[order], radius[order]
    dist = np.hypot(*(xy[:, None, :] - xy[None, :, :]).transpose(2, 0, 1))
    near = dist <= reach * np.maximum(radius[:, None], radius[None, :])
    suppressed = np.zeros(len(order), bool)
    keep = []
    for m in range(len(order)):  # loop over kept joints
        if not suppressed[m]:
            keep.append(m)
            suppressed |= near[m]
    return order[np.array(keep, dtype=int)]


def verify(gray: np.ndarray, xy: np.ndarray, strength: np.ndarray, radius: np.ndarray, verifier: Verifier,
           ground_at, *, only: np.ndarray | None = None):
    """Run the second stage on one image's first-stage candidates.

    Parameters
    ----------
    gray : (H, W) ndarray
        Working image (ink dark).
    xy, strength, radius : first-stage candidates (working pixels).
    verifier : Verifier
    ground_at : callable
        ``ground_at(xy) -> (n,)`` first-stage ground scores at any points; called
        only for the candidates the second stage looks at.
    only : (k,) int ndarray, optional
        Indices of the candidates to verify; the others (among those the second stage
        reads) only set the figure's context and pin radius, as they would beside them.

    Returns
    -------
    xy, strength, ground_strength, radius : arrays of the kept joints, strongest first
    """
    keep = np.argsort(-strength, kind="stable")
    keep = keep[strength[keep] > verifier.candidate_threshold][: verifier.max_candidates]
    xy, strength, radius = xy[keep], strength[keep], radius[keep]
    if not len(xy):
        return xy.reshape(0, 2), strength, np.zeros(0), radius
    context = context_features(strength, ground_at(xy), radius)
    pin = figure_radius(verifier.radius_rule, gray, xy, strength, radius)
    if only is not None:
        chosen = np.isin(keep, only)
        xy, radius, context = xy[chosen], radius[chosen], context[chosen]
        if not len(xy):
            return xy.reshape(0, 2), np.zeros(0), np.zeros(0), radius
    own = len(xy)
    start, owner = seeds(xy, radius, pin)
    xy, context = start, context[owner]
    radius = np.full(len(xy), pin)
    xy, score = recentre(gray, xy, radius, context, verifier.joint)
    if len(xy) > own:
        xy, score, radius, context = _with_extra(xy, score, radius, context, owner, own, pin)
    score = score + verifier.shift
    kept = merge(xy, score, radius, verifier.merge_radii)
    xy, score, radius, context = xy[kept], score[kept], radius[kept], context[kept].copy()
    context[:, 1] = ground_at(xy)
    ground = verifier.ground.decision_function(ground_features(gray, xy, radius, context))
    return xy, score, ground, radius
