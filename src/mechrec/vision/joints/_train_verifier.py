"""Training the second detection stage (:mod:`mechrec.vision.joints._verify`).

For every training image the first stage runs as at detection time; around each of
its strongest candidates the features are taken on a grid of ``TRAIN_OFFSETS``, and
around each labelled joint at a few jittered positions.
A position within ``positive_within`` pin radii of a labelled joint is a positive,
one farther than ``negative_beyond`` radii from every joint and every pin-like
distractor a negative, the ones between are left out (they are neither a centre
nor clearly off it). A random ``negative_fraction`` of the negatives is kept.

The joint trees are fitted on a random ``1 - calibration_fraction`` of the
images; on the rest the whole second stage runs, the score shift is chosen so
that ``target_recall`` of their joints get a matched detection scoring above zero,
and the Platt scaling of the shifted scores into joint probabilities is fitted
(:func:`fit_calibration`): each model carries its own, since a retrained model's
scores are on a different scale.
The ground trees are fitted on jittered positions of the labelled joints of all
training images.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mechrec.vision.joints._features import (
    N_FEATURES,
    N_GROUND_FEATURES,
    candidate_features,
    context_features,
    ground_features,
)
from mechrec.vision.joints._verify import Trees, Verifier, figure_radius, grid, offsets_features, verify
from mechrec.vision.links._classifier import DETECTION_FLOOR

TRAIN_OFFSETS = np.concatenate([grid(2, 1.0), grid(1, 0.5)])
"""Where the features are sampled around each candidate, in pin radii: wider than the
re-centring search, so that positions near a pin but off its centre are seen as negatives."""


@dataclass(frozen=True)
class VerifierSettings:
    """Sampling and fitting settings of the second stage (defaults: the shipped model's)."""

    max_candidates: int = 60
    candidate_threshold: float = -0.3
    positive_within: float = 0.6
    negative_beyond: float = 1.25
    negative_fraction: float = 0.25
    jitter_samples: int = 4
    calibration_fraction: float = 0.2
    target_recall: float = 0.98
    """Share of the calibration images' joints the score shift puts above zero
    (default 0.98, the project's recall target). Recognition reads detections down to
    -3 and their calibrated probabilities, so the operating point at > 0 is what
    ``mechrec detect`` shows; measured in ``docs/detector/README.md``."""
    calibration_floor: float = DETECTION_FLOOR
    """The joint probabilities are fitted on the calibration images' detections
    scoring at least this (recognition's ``detection_floor``)."""
    max_iter: int = 200
    max_leaf_nodes: int = 31
    max_depth: int = 8
    learning_rate: float = 0.1
    l2_regularization: float = 1.0
    radius_rule: str = "measured-half"
    """How each figure's pin radius is found (:func:`mechrec.vision.joints._verify.figure_radius`),
    default ``"measured-half"``: measured on the image, the round mark looked for from
    half the level radius so that a point inside a blurred stroke is not taken for a
    small pin. The rules compared: ``docs/detector/README.md``."""


def _first_stage(gray: np.ndarray, model, threshold: float):
    """``(xy, strength, radius, ground_at)`` of ``first_stage`` (empty when it has none)."""
    from mechrec.vision.joints._detect import first_stage

    stage = first_stage(gray, model, threshold)
    if stage is None:
        return np.zeros((0, 2)), np.zeros(0), np.zeros(0), lambda at: np.zeros(len(at))
    return stage[1:]


def _jittered(joints: np.ndarray, radius: float, k: int, rng: np.random.Generator) -> np.ndarray:
    """``k`` positions per joint uniformly within 0.4 pin radii, ``(n*k, 2)``."""
    ang = rng.uniform(0, 2 * np.pi, (len(joints), k))
    rho = 0.4 * radius * np.sqrt(rng.uniform(0, 1, (len(joints), k)))
    return (joints[:, None, :] + np.stack([rho * np.cos(ang), rho * np.sin(ang)], -1)).reshape(-1, 2)


def image_samples(img, model, settings: VerifierSettings, rng: np.random.Generator):
    """Joint-verifier ``(X, y)`` and ground-verifier ``(Xg, yg)`` samples of one training image."""
    xy, s, r, ground_at = _first_stage(img.gray, model, settings.candidate_threshold)
    order = np.argsort(-s, kind="stable")[: settings.max_candidates]
    xy, s, r = xy[order], s[order], r[order]
    if not len(xy) or not len(img.joints):
        return ((np.zeros((0, N_FEATURES), np.float32), np.zeros(0, bool)),
                (np.zeros((0, N_GROUND_FEATURES), np.float32), np.zeros(0, bool)))
    context = context_features(s, ground_at(xy), r)
    r = np.full(len(r), figure_radius(settings.radius_rule, img.gray, xy, s, r))  # as in verify()
    pos, feats = offsets_features(img.gray, xy, r, context, TRAIN_OFFSETS)
    pos = pos.reshape(-1, 2)
    # jittered true centres, described with the context of the nearest candidate
    near = np.argmin(np.hypot(*(img.joints[:, None, :] - xy[None, :, :]).transpose(2, 0, 1)), axis=1)
    jit = _jittered(img.joints, img.radius, settings.jitter_samples, rng)
    owner = np.repeat(near, settings.jitter_samples)
    jf = candidate_features(img.gray, jit, r[owner], context[owner])
    pos, feats = np.concatenate([pos, jit]), np.concatenate([feats, jf])
    d = np.hypot(*(pos[:, None, :] - img.joints[None, :, :]).transpose(2, 0, 1)).min(axis=1)
    pos_label = d <= settings.positive_within * img.radius
    neg = d > settings.negative_beyond * img.radius
    if len(img.ignore):
        neg &= np.hypot(*(pos[:, None, :] - img.ignore[None, :, :]).transpose(2, 0, 1)).min(axis=1) > \
            settings.negative_beyond * img.radius
    neg &= rng.random(len(neg)) < settings.negative_fraction
    take = pos_label | neg
    # ground samples: jittered centres of the labelled joints, with the ground score there
    gctx = context[owner].copy()
    gctx[:, 1] = ground_at(jit)
    gfeats = ground_features(img.gray, jit, r[owner], gctx)
    return (feats[take], pos_label[take]), (gfeats, np.repeat(img.ground, settings.jitter_samples))


def fit_trees(X, y, settings, seed: int, sample_weight=None) -> Trees:
    """Boosted trees (scikit-learn HGB, no early stopping) fitted to ``(X, y)``, as flat arrays.

    ``sample_weight`` (None: all 1) weighs the samples (:attr:`TrainingImage.weight`).

    ``settings`` supplies ``max_iter``, ``max_leaf_nodes``, ``max_depth``,
    ``learning_rate`` and ``l2_regularization`` (:class:`VerifierSettings`,
    :class:`mechrec.vision.links._train.LinkSettings`).
    """
    from sklearn.ensemble import HistGradientBoostingClassifier

    clf = HistGradientBoostingClassifier(max_iter=settings.max_iter, max_leaf_nodes=settings.max_leaf_nodes,
                                         max_depth=settings.max_depth,
                                         learning_rate=settings.learning_rate,
                                         l2_regularization=settings.l2_regularization, early_stopping=False,
                                         random_state=seed)
    if sample_weight is not None and (np.asarray(sample_weight) == 1.0).all():
        sample_weight = None
    return Trees.from_sklearn(clf.fit(X, y, sample_weight=sample_weight))


def calibration_runs(images, model, verifier: Verifier) -> list[tuple[np.ndarray, np.ndarray, int]]:
    """The second stage run on each image: ``(scores, match, n_joints)``.

    ``scores`` are the verified detections' unshifted scores, ``match`` each one's
    annotated joint (or -1) by the success metric's greedy matching.
    """
    from mechrec.vision.joints._evaluate import greedy_match, tolerance

    runs = []
    for img in images:  # loop over images
        xy, s, r, ground_at = _first_stage(img.gray, model, verifier.candidate_threshold)
        vxy, vs, _, _ = verify(img.gray, xy, s, r, verifier, ground_at)
        runs.append((vs, greedy_match(vxy, vs, img.joints, tolerance(img.joints)), len(img.joints)))
    return runs


def calibration_shift(runs, target_recall: float) -> float:
    """Score shift that puts ``target_recall`` of the runs' joints above zero."""
    best = []
    for vs, match, n in runs:
        got = np.full(n, -np.inf)
        got[match[match >= 0]] = vs[match >= 0]
        best.append(got)
    scores = np.concatenate(best) if best else np.zeros(0)
    finite = scores[np.isfinite(scores)]
    if not len(finite):
        return 0.0
    with np.errstate(invalid="ignore"):  # more than 1 - target_recall missed: -inf - -inf in the interpolation
        q = np.quantile(scores, 1.0 - target_recall)
    return -float(q if np.isfinite(q) else finite.min())


def fit_calibration(runs, shift: float, floor: float) -> tuple[float, float, float] | None:
    """Platt scaling ``(a, b, c)`` of :func:`mechrec.vision.links._classifier.joint_probability`.

    Logistic regression of "matched to a joint" on each detection's shifted score
    and its ratio to the strongest of its image, over the detections scoring at
    least ``floor`` (those recognition considers). None when the runs give fewer
    than 20 detections or only one class.
    """
    from sklearn.linear_model import LogisticRegression

    from mechrec.vision.links._classifier import calibration_features

    X, y = [], []
    for vs, match, _ in runs:
        s = vs + shift
        ok = s >= floor
        if ok.any():
            X.append(calibration_features(s[ok]))
            y.append(match[ok] >= 0)
    if not X:
        return None
    X, y = np.concatenate(X), np.concatenate(y)
    if len(y) < 20 or y.all() or not y.any():
        return None
    lr = LogisticRegression(C=10.0).fit(X, y)
    a, b = (float(v) for v in lr.coef_[0])
    return a, b, float(lr.intercept_[0])


def train_verifier(images, model, settings: VerifierSettings | None = None, *, rng=None,
                   progress: bool = False) -> Verifier:
    """Fit the second stage on annotated images, for the first stage of ``model``.

    Parameters
    ----------
    images : list of TrainingImage
    model : DetectorModel
        Its first stage (HOG-SVM) produces the candidates.
    settings : VerifierSettings, optional
    rng : int, Generator or None
    progress : bool

    Returns
    -------
    Verifier
    """
    from tqdm import tqdm

    settings = VerifierSettings() if settings is None else settings
    rng = np.random.default_rng(rng)
    seed = int(rng.integers(2**31 - 1))
    n_cal = round(settings.calibration_fraction * len(images)) if len(images) > 4 else 0
    perm = rng.permutation(len(images))
    cal_idx = set(perm[:n_cal].tolist())
    X, y, w, Xg, yg, wg = [], [], [], [], [], []
    for k, img in enumerate(tqdm(images, desc="second stage: sampling", disable=not progress, unit="img")):
        (f, lab), (gf, glab) = image_samples(img, model, settings, rng)
        Xg.append(gf)
        yg.append(glab)
        wg.append(np.full(len(glab), img.weight))
        if k not in cal_idx:
            X.append(f)
            y.append(lab)
            w.append(np.full(len(lab), img.weight))
    X, y, Xg, yg = np.concatenate(X), np.concatenate(y), np.concatenate(Xg), np.concatenate(yg)
    if y.all() or not y.any() or yg.all() or not yg.any():
        raise ValueError("the training images give only one class of second-stage samples")
    joint = fit_trees(X, y, settings, seed, np.concatenate(w))
    ground = fit_trees(Xg, yg, settings, seed, np.concatenate(wg))
    verifier = Verifier(joint, ground, 0.0, settings.max_candidates, settings.candidate_threshold,
                        radius_rule=settings.radius_rule)
    cal = [images[i] for i in sorted(cal_idx)]
    runs = calibration_runs(tqdm(cal, desc="second stage: calibrating", disable=not progress, unit="img"),
                            model, verifier)
    shift = calibration_shift(runs, settings.target_recall) if cal else 0.0
    calibration = fit_calibration(runs, shift, settings.calibration_floor)
    return Verifier(joint, ground, shift, settings.max_candidates, settings.candidate_threshold,
                    calibration=calibration, radius_rule=settings.radius_rule)
