"""Training the connection classifier of :mod:`mechrec.vision.links._classifier` on annotated images.

For every training image the trained detector (both stages) is run as recognition
runs it (:func:`~mechrec.vision.links._classifier.select_detections`), each annotated joint is
matched to its nearest detection within the success metric's tolerance, and every
pair of matched joints becomes a sample: positive when the annotation puts the two
joints on one rigid body, negative otherwise. Pairs with an unmatched (false)
detection are not samples: whether a detection is a joint is the detector's
question, and a connection strength that also answered it would count the same
evidence twice in the objectives (a false joint's pairs would be weak because the
joint is unlikely, not because no body joins them).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mechrec.vision.links._classifier import (
    DETECTION_FLOOR,
    MAX_JOINTS,
    MIN_JOINTS,
    MIN_PROBABILITY,
    N_LINK_FEATURES,
    LinkModel,
    pair_features,
    select_detections,
)


@dataclass(frozen=True)
class LinkSettings:
    """Boosted trees of the connection classifier (scikit-learn HGB)."""

    max_iter: int = 200
    max_leaf_nodes: int = 15
    max_depth: int | None = None
    learning_rate: float = 0.1
    l2_regularization: float = 1.0
    detection_floor: float = DETECTION_FLOOR
    """Detections of a two-stage model scoring above this are candidates, as in
    recognition (a first-stage-only model keeps the paper's 0)."""
    min_probability: float = MIN_PROBABILITY
    max_joints: int = MAX_JOINTS
    min_joints: int = MIN_JOINTS
    """Detections kept as context (lightened patches, joints in the way): the
    ``max_joints`` most probable of those at least ``min_probability`` probable, and
    never fewer than ``min_joints``, as recognition keeps them (``RecognitionSettings``)."""
    calibration: tuple[float, float, float] | None = None
    """The joint calibration that makes those probabilities (which also lighten the
    other joints' patches); None: the detector's own (``DetectorModel.joint_calibration``),
    as recognition uses it."""


def image_pairs(img, model, settings: LinkSettings = LinkSettings(), *, return_detections: bool = False):
    """Features (P, F) and labels (P,) of the matched joint pairs of one TrainingImage.

    With ``return_detections`` also the pairs as detection indices (P, 2) and the
    kept detections ``(xy, probability, radius)``, for evaluation.
    """
    from mechrec.vision.joints._detect import detect
    from mechrec.vision.joints._evaluate import greedy_match, tolerance

    det = detect(img.gray, model, min_strength=settings.detection_floor if model.verifier is not None else 0.0,
                 normalized=True)
    keep, prob = select_detections(det.strength, calibration=settings.calibration or model.joint_calibration,
                                   max_joints=settings.max_joints, min_probability=settings.min_probability,
                                   min_joints=settings.min_joints, reserve=det.repeated)
    xy, radius = det.xy[keep], det.radius[keep]
    match = greedy_match(xy, prob, img.joints, tolerance(img.joints))  # detection -> annotated joint or -1
    true = np.nonzero(match >= 0)[0]
    pairs = np.array([(i, j) for a, i in enumerate(true) for j in true[a + 1:]], int).reshape(-1, 2)
    if len(pairs):
        feats = pair_features(img.gray, xy, prob, radius)
        row = np.full((len(xy), len(xy)), -1)
        iu = np.triu_indices(len(xy), 1)
        row[iu] = np.arange(len(iu[0]))
        edges = {tuple(sorted(e)) for e in img.edges}
        X = feats[row[pairs[:, 0], pairs[:, 1]]]
        y = np.array([tuple(sorted((int(match[i]), int(match[j])))) in edges for i, j in pairs], bool)
    else:
        X, y = np.zeros((0, N_LINK_FEATURES)), np.zeros(0, bool)
    return (X, y, pairs, (xy, prob, radius)) if return_detections else (X, y)


def train_links(images, model, settings: LinkSettings | None = None, *, rng=None, progress: bool = False) -> LinkModel:
    """Fit the connection classifier on annotated images, for the detector ``model``.

    Parameters
    ----------
    images : list of TrainingImage
        With ``edges`` (pairs of joints on one body).
    model : DetectorModel
        The trained detector whose detections recognition will connect.
    settings : LinkSettings, optional
    rng : int, Generator or None
    progress : bool

    Returns
    -------
    LinkModel
    """
    from tqdm import tqdm

    from mechrec.vision.joints._train_verifier import fit_trees

    settings = LinkSettings() if settings is None else settings
    seed = int(np.random.default_rng(rng).integers(2**31 - 1))
    X, y, w = [], [], []
    for img in tqdm(images, desc="connections: sampling", disable=not progress, unit="img"):
        f, lab = image_pairs(img, model, settings)
        X.append(f)
        y.append(lab)
        w.append(np.full(len(lab), img.weight))
    X, y = np.concatenate(X), np.concatenate(y)
    if y.all() or not y.any():
        raise ValueError("the training images give only one class of joint pairs (are their bodies annotated?)")
    return LinkModel(fit_trees(X, y, settings, seed, np.concatenate(w)))
