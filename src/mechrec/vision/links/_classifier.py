"""Learned connection strengths: which detected joints share a rigid body.

Beyond the paper. The paper's connection strength (§3.1.2) is one number, the
normalised geodesic time between two joints; :mod:`mechrec.vision.links._connections`
computes it and a straight-segment ink coverage. Both fail on the same drawings:
links drawn as two thin parallel outlines (the straight segment between their pins
runs over the paper inside the outline), outlined plates (their edges run a pin
radius or more outside the pins), and pairs of neighbouring bodies whose strokes
touch at the shared pin (the geodesic path runs along both). What tells them apart
is the combination of cues, so this module describes each pair with 23
of them (:func:`pair_features`) and a boosted-tree classifier trained on rendered
figures (:func:`mechrec.vision.links._train.train_links`) turns them into the
probability that the two joints are on one body. That probability is the
connection strength the optimizer sees (:class:`LinkModel`).

Features of a pair (i, j), lengths in the figure's typical pin radius ``R``:

* the paper's normalised geodesic time ``tau`` and its strength ``exp(-tau/0.08)``;
* mean ink along the straight segment between the two free discs on four maps
  (raw ink; thin enclosed strips filled; filled and widened by R/2; every enclosed
  region filled, which makes the inside of an outlined plate or bar ink), and the
  longest stretch of paper on the filled map;
* the best mean ink along segments offset sideways by ±1, ±2 and ±3 R (the edges
  of outlined bars and plates), and whether both sides have one;
* the pair's distance and how many other detections (weighted by their
  probability) lie near the segment (a third pin in the way);
* relational cues: the pair's geodesic strength and coverage relative to the best
  of each joint's other pairs;
* at the image's own resolution (the maps above are min-pooled to a working scale,
  which closes the gaps of a dashed line): the ink fraction along the segment and
  how many gaps interrupt its ink, per pin radius of length. A dashed line (the
  θ-reference lines and coupler curves textbooks draw) has one every few radii, a
  drawn link none.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mechrec.vision._filters import filled_holes, square_dilation
from mechrec.vision.links._connections import (
    ConnectionSettings,
    _frame,
    _lighten,
    _min_pool,
    cost_image,
    geodesic_times,
)

OFFSETS = (1.0, 2.0, 3.0)
FEATURE_NAMES = (
    "tau", "geodesic", "ink_raw", "ink_filled", "ink_band", "ink_enclosed", "gap_filled",
    *(f"side_{o:g}_best" for o in OFFSETS), *(f"side_{o:g}_both" for o in OFFSETS),
    "distance", "between", "near",
    "geodesic_rel_i", "geodesic_rel_j", "band_rel_i", "band_rel_j", "ink_band_x_geodesic",
    "dash_gaps", "ink_full",
)
N_LINK_FEATURES = len(FEATURE_NAMES)


def _segment(a: np.ndarray, b: np.ndarray, k: int) -> np.ndarray:
    """``k`` points (x, y) evenly from ``a`` to ``b``, shape (k, 2)."""
    t = np.linspace(0.0, 1.0, k)
    return a + t[:, None] * (b - a)


def _sample_many(ink: np.ndarray, lines: list[np.ndarray]) -> list[np.ndarray]:
    """Values of ``ink`` (bilinear) at each of ``lines`` (each ``(k, 2)`` points x, y), one
    interpolation call for all: the same values as one call per line, without the
    call's overhead for each of a figure's hundreds of segments."""
    from mechrec.vision._bilinear import bilinear

    if not lines:
        return []
    pts = np.concatenate(lines)
    vals = bilinear(ink, pts[:, 1], pts[:, 0], mode="nearest")
    return np.split(vals, np.cumsum([len(line) for line in lines])[:-1])


def _longest_run(below: np.ndarray) -> int:
    """Length of the longest run of True in a 1-D bool array."""
    if not below.any():
        return 0
    d = np.diff(np.concatenate([[0], below.astype(np.int8), [0]]))
    starts, ends = np.nonzero(d == 1)[0], np.nonzero(d == -1)[0]
    return int((ends - starts).max())


def _interior_gaps(ink: np.ndarray) -> int:
    """How many runs of paper lie between ink on both sides in a 1-D bool array."""
    idx = np.nonzero(ink)[0]
    if len(idx) < 2:
        return 0
    return int(np.count_nonzero(np.diff(idx) > 1))


def pair_features(
    gray: np.ndarray,
    xy: np.ndarray,
    probability: np.ndarray,
    radius: np.ndarray | float,
    *,
    settings: ConnectionSettings | None = None,
) -> np.ndarray:
    """Features of every pair ``i < j`` in ``np.triu_indices(N, 1)`` order, (N(N-1)/2, F).

    Parameters as :func:`mechrec.vision.connection_strengths`, with ``probability``
    (N,), the probability that each detection is a joint, in place of the strength
    (it lightens the joints' patches, as in §3.1.2); columns :data:`FEATURE_NAMES`.
    """
    settings = ConnectionSettings() if settings is None else settings
    xy = np.asarray(xy, float).reshape(-1, 2)
    n = len(xy)
    iu = np.triu_indices(n, 1)
    out = np.zeros((len(iu[0]), N_LINK_FEATURES))
    if n < 2:
        return out
    prob = np.clip(np.asarray(probability, float), 0.0, 1.0)
    # cost_image(gray, gamma=1) is the clipped contrast itself, so the geodesic cost is
    # its power (the same values, without the image's medians a second time)
    cost_full = cost_image(gray, gamma=1.0)
    tau = geodesic_times(gray, xy, prob, radius, settings=settings, cost=cost_full ** settings.gamma)
    geo = np.exp(-tau / settings.tau_scale)

    f, pts, rd, r = _frame(gray, xy, radius, settings)
    cost = _min_pool(cost_full, f)
    ink0 = cost < 0.5
    filled, enclosed = filled_holes(ink0, settings.fill_width * r)
    band = max(1, round(0.5 * r))
    maps = {
        "raw": 1.0 - cost,
        "filled": filled.astype(float),
        "band": square_dilation(filled.astype(float), band),
        "enclosed": enclosed.astype(float),
    }
    for name in maps:
        maps[name] = 1.0 - _lighten(1.0 - maps[name], pts, rd, prob, settings.light_gain)
    everyone = np.arange(n)

    # the segments of every pair first, then every map sampled along all of them at once
    segments = []  # per pair: None (discs overlap) or (index of its main, offset and full-resolution lines)
    main, side, full = [], [], []
    for i, j in zip(*iu, strict=True):
        v = pts[j] - pts[i]
        d = float(np.hypot(*v))
        free = d - rd[i] - rd[j]
        if free <= 1.0:
            segments.append(None)
            continue
        u = v / d
        a, b = pts[i] + u * rd[i], pts[j] - u * rd[j]
        k = max(4, int(free))
        normal = np.array([-u[1], u[0]])
        segments.append((len(main), len(side), len(full)))
        main.append(_segment(a, b, k))
        for o in OFFSETS:
            for sign in (1.0, -1.0):
                side.append(_segment(a + sign * o * r * normal, b + sign * o * r * normal, k))
        a0, b0 = a * f, b * f  # the same segment at the image's resolution, one sample a pixel
        full.append(_segment(a0, b0, max(4, int(free * f))))
    on_main = {name: _sample_many(m, main) for name, m in maps.items()}
    on_side = _sample_many(maps["band"], side)
    on_full = _sample_many(cost_full, full)

    for row, (i, j) in enumerate(zip(*iu, strict=True)):
        v = pts[j] - pts[i]
        d = float(np.hypot(*v))
        feats = out[row]
        feats[0], feats[1] = tau[i, j], geo[i, j]
        feats[13] = d / max(r, 1e-9)
        free = d - rd[i] - rd[j]
        if segments[row] is None:
            feats[2:6] = 1.0
            feats[7:13] = 1.0
            feats[22] = 1.0
        else:
            m0, s0, f0 = segments[row]
            vals = {name: on_main[name][m0] for name in maps}
            feats[2:6] = [float(vals[m].mean()) for m in ("raw", "filled", "band", "enclosed")]
            feats[6] = _longest_run(vals["filled"] < 0.5) / max(r, 1e-9)
            for q in range(len(OFFSETS)):
                s = [float(on_side[s0 + 2 * q + h].mean()) for h in (0, 1)]
                feats[7 + q], feats[10 + q] = max(s), min(s)
            ink_full = on_full[f0] < 0.5
            feats[21] = _interior_gaps(ink_full) / max(free / max(r, 1e-9), 1.0)
            feats[22] = float(ink_full.mean())
        # other detections near the segment's interior
        others = everyone[(everyone != i) & (everyone != j)]
        if len(others) and d > 0:
            w = pts[others] - pts[i]
            t = (w @ v) / (d * d)
            perp = np.abs(w @ np.array([-v[1], v[0]])) / d
            inside = (t > 0.05) & (t < 0.95)
            feats[14] = float(np.sum((inside & (perp < 1.5 * r)) * prob[others]))
            feats[15] = float(np.sum((inside & (perp < 4.0 * r)) * prob[others]))
    i, j = iu
    geo_off, band_cov = np.zeros((n, n)), np.zeros((n, n))  # symmetric, zero diagonal
    geo_off[i, j] = geo_off[j, i] = geo[i, j]
    band_cov[i, j] = band_cov[j, i] = out[:, 4]
    best_geo = geo_off.max(axis=1)
    best_band = band_cov.max(axis=1)
    out[:, 16] = geo[i, j] / np.maximum(best_geo[i], 1e-6)
    out[:, 17] = geo[i, j] / np.maximum(best_geo[j], 1e-6)
    out[:, 18] = band_cov[i, j] / np.maximum(best_band[i], 1e-6)
    out[:, 19] = band_cov[i, j] / np.maximum(best_band[j], 1e-6)
    out[:, 20] = out[:, 4] * out[:, 1]
    return out


def connection_matrix(gray: np.ndarray, xy: np.ndarray, light: np.ndarray, radius: np.ndarray | float, *,
                      links: LinkModel | None = None, normalized: np.ndarray | None = None) -> np.ndarray:
    """Connection strengths (N, N) of detections: the classifier's, or the paper's without one.

    ``gray`` is the ink-dark grayscale figure (:func:`mechrec.vision.ink_gray`);
    ``light`` the per-joint strengths that lighten other joints' patches (the
    classifier expects the probability that each detection is a joint). With
    ``links`` the strengths are :meth:`LinkModel.strengths` on the paper-normalised
    image, else :func:`mechrec.vision.connection_strengths`. ``normalized`` is
    ``paper_normalize(gray)`` when the caller has it already (default None: computed
    here), so that recognition stretches the image once for both stages.
    """
    from mechrec.vision._image import paper_normalize
    from mechrec.vision.links._connections import connection_strengths

    if links is None:
        return connection_strengths(gray, xy, light, radius)
    return links.strengths(paper_normalize(gray) if normalized is None else normalized, xy, light, radius)


@dataclass(frozen=True)
class LinkModel:
    """Boosted trees mapping :func:`pair_features` to the log-odds of a shared body."""

    trees: object  # mechrec.vision.joints._verify.Trees
    n_features: int = N_LINK_FEATURES
    """How many of :data:`FEATURE_NAMES` (the first ones) the trees read: models
    trained before a cue was added read fewer, and keep working."""

    def strengths(self, gray, xy, probability, radius) -> np.ndarray:
        """Symmetric (N, N) connection strengths in [0, 1] (probabilities), zero diagonal."""
        n = len(np.asarray(xy).reshape(-1, 2))
        s = np.zeros((n, n))
        if n < 2:
            return s
        z = self.trees.decision_function(pair_features(gray, xy, probability, radius)[:, :self.n_features])
        iu = np.triu_indices(n, 1)
        s[iu] = 1.0 / (1.0 + np.exp(-z))
        return s + s.T

    def to_arrays(self) -> dict[str, np.ndarray]:
        return {**self.trees.to_arrays("link"), "link_features": np.array(self.n_features)}

    @classmethod
    def from_arrays(cls, z) -> LinkModel:
        from mechrec.vision.joints._verify import Trees

        return cls(Trees.from_arrays(z, "link"), int(z["link_features"]))


JOINT_CALIBRATION = (0.217, 5.612, -3.250)
"""Platt scaling of a two-stage detection into the probability that it is a joint:
``p = sigmoid(a * strength + b * strength / max strength + c)``, for models trained
before each model carried its own (``DetectorModel.joint_calibration``, fitted at
training time by :func:`mechrec.vision.joints._train_verifier.fit_calibration`). Fitted by
logistic regression to shipped model 6's detections of the ``mech130`` training images
(``docs/recognition/settings.md``); a calibration fitted to another model reads its strengths
wrongly."""


def calibration_features(strength: np.ndarray) -> np.ndarray:
    """What the calibration reads of a figure's detections, (N, 2): each strength and
    its ratio to the figure's strongest."""
    strength = np.asarray(strength, float)
    smax = max(float(strength.max()), 1e-9) if len(strength) else 1.0
    return np.stack([strength, strength / smax], axis=1)


def joint_probability(strength: np.ndarray, *, calibration=JOINT_CALIBRATION) -> np.ndarray:
    """Probability that each detection is a joint, (N,), from the figure's strengths (N,)."""
    if not len(strength):
        return np.zeros(0)
    a, b, c = calibration
    x = calibration_features(strength)
    return 1.0 / (1.0 + np.exp(-np.clip(a * x[:, 0] + b * x[:, 1] + c, -50.0, 50.0)))


DETECTION_FLOOR = -3.0
MAX_JOINTS = 14
MIN_PROBABILITY = 0.04
MIN_JOINTS = 5
"""How recognition selects a two-stage model's detections, and so how the connection
classifier's training and the calibration's fit must see them: the ones scoring at
least ``DETECTION_FLOOR``, of those the ``MAX_JOINTS`` most probable with probability
at least ``MIN_PROBABILITY``, and never fewer than ``MIN_JOINTS``. One definition for
``RecognitionSettings``, ``LinkSettings`` and ``VerifierSettings``; the evidence for
each value is in ``RecognitionSettings``' docstrings."""


def select_detections(strength: np.ndarray, *, calibration=JOINT_CALIBRATION, max_joints: int = 12,
                      min_probability: float = 0.08, min_joints: int = 0,
                      reserve: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Which detections reach the optimizer: indices (most probable first) and probabilities.

    The probability is :data:`JOINT_CALIBRATION`'s; at most ``max_joints`` detections
    with probability at least ``min_probability`` are kept, and never fewer than
    ``min_joints`` (the most probable, however improbable) while there are detections.
    ``reserve`` ((n,) bool, e.g. :attr:`JointDetections.repeated`) marks detections that
    take only the places the others leave free, most probable first and at least
    ``min_probability``: a glyph repeat never displaces a detection of the stages.
    """
    strength = np.asarray(strength, float)
    if not len(strength):
        return np.zeros(0, int), np.zeros(0)
    if reserve is not None and np.any(reserve):
        reserve = np.asarray(reserve, bool)
        main, extra = np.flatnonzero(~reserve), np.flatnonzero(reserve)
        first, _ = select_detections(strength[main], calibration=calibration, max_joints=max_joints,
                                     min_probability=min_probability, min_joints=min_joints)
        prob = joint_probability(strength, calibration=calibration)
        extra = extra[np.argsort(-prob[extra], kind="stable")]
        extra = extra[prob[extra] >= min_probability][:max(max_joints - len(first), 0)]
        keep = np.concatenate([main[first], extra])
        keep = keep[np.argsort(-prob[keep], kind="stable")]
        return keep, prob[keep]
    prob = joint_probability(strength, calibration=calibration)
    order = np.argsort(-prob, kind="stable")[:max_joints]
    n = max(int(np.count_nonzero(prob[order] >= min_probability)), min(min_joints, len(order)))
    keep = order[:n]
    return keep, prob[keep]
