"""Training the joint and ground-pivot detectors as the paper does (§3.1.1).

* Every training image is resized so that its pins have the canonical radius
  (``DetectorConfig.radius``), times a random factor within ``scale_jitter``
  octaves so that one detector covers the gaps between pyramid levels.
* Positives are windows centred on the labelled joints (ground pivots for the
  ground detector), each in six orientations: as drawn, reflected about the
  vertical and the horizontal axis, rotated by 90, 180 and 270 degrees.
* Negatives are windows at random positions of the same images that do not overlap
  any positive window. The ground detector also takes the non-ground joints as
  negatives: it has to tell a frame pivot from a moving pin.
* A linear SVM (C = 0.01) is fitted, then hard negatives are mined (Dalal & Triggs):
  windows scoring above ``hard_margin`` on the training images' own pyramids, at
  least ``hard_distance`` pin radii from every labelled joint (from every ground
  pivot for the ground detector), are added and the SVM refitted.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from mechrec.vision._image import rescale
from mechrec.vision._model import DetectorConfig, DetectorModel
from mechrec.vision.joints._hog import crop, patch_features

ORIENTATIONS = ("as drawn", "reflect about vertical axis", "reflect about horizontal axis",
                "rotate 90", "rotate 180", "rotate 270")


@dataclass(frozen=True)
class TrainSettings:
    """Sampling and fitting settings (defaults: the shipped model's).

    Attributes
    ----------
    C : float
        SVM regularisation (the paper's 0.01).
    scales_per_image : int
        Random rescalings of each training image.
    scale_jitter : float
        Half-width, in octaves, of the random scale factor around the exact one.
    negatives_per_image : int
        Random negative windows per rescaled image.
    hard_rounds : int
        Rounds of hard-negative mining.
    hard_margin : float
        Windows scoring above this (the SVM margin is -1) are hard negatives.
    hard_per_image : int
        At most this many hard negatives per image and round (strongest first).
    hard_distance : float
        A mined window must be at least this many pin radii from a labelled joint.
    target_recall : float or None
        After fitting, the joint bias is shifted so that this fraction of the
        training images' joints has a heat-map maximum above zero (None: keep the
        SVM's bias). The paper's method cannot recover a missed joint (§4.3.3)
        while the optimiser discards false ones, so the operating point is chosen
        for recall; the ranking of windows is the SVM's. The ground bias is shifted
        in the same pass to the threshold that classifies the training joints best.
    """

    C: float = 0.01
    scales_per_image: int = 2
    scale_jitter: float = 0.25
    negatives_per_image: int = 40
    hard_rounds: int = 1
    hard_margin: float = -1.0
    hard_per_image: int = 30
    hard_distance: float = 4.0
    target_recall: float | None = 0.99


@dataclass(frozen=True)
class TrainingImage:
    """One annotated image: grayscale pixels, joint positions, ground flags, pin radius.

    ``ignore`` lists pin-like marks that are not joints (a neighbouring figure's
    pins, coupler points): they are neither positives nor negatives.
    """

    gray: np.ndarray  # (H, W), ink dark
    joints: np.ndarray  # (n, 2) x, y input pixels
    ground: np.ndarray  # (n,) bool
    radius: float
    name: str = ""
    style: str | None = None
    ignore: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))  # (k, 2) pin-like marks, not negatives
    edges: tuple = ()  # (i, j) pairs of joints on one rigid body (the connection model's labels)
    weight: float = 1.0


@dataclass
class WindowSet:
    """Feature vectors, labels and sample weights gathered for one classifier."""

    features: list = field(default_factory=list)
    labels: list = field(default_factory=list)
    weights: list = field(default_factory=list)

    def add(self, feats: np.ndarray, label: int, weight: float = 1.0) -> None:
        if len(feats):
            self.features.append(np.asarray(feats, np.float32))
            self.labels.append(np.full(len(feats), label, np.int8))
            self.weights.append(np.full(len(feats), weight, np.float64))

    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        """Features, labels, and the sample weights (None when all are 1)."""
        w = np.concatenate(self.weights)
        return np.concatenate(self.features), np.concatenate(self.labels), None if (w == 1.0).all() else w


def augment(patch: np.ndarray) -> np.ndarray:
    """The six orientations of a square patch, in the order of ``ORIENTATIONS``.

    Parameters
    ----------
    patch : (s, s) ndarray

    Returns
    -------
    patches : (6, s, s) ndarray
    """
    return np.stack([patch, patch[:, ::-1], patch[::-1, :],
                     np.rot90(patch, 1), np.rot90(patch, 2), np.rot90(patch, 3)])


def to_level(xy: np.ndarray, scale_xy) -> np.ndarray:
    """Input-pixel coordinates (x, y) to a level's pixels (pixel-centre convention)."""
    return (np.asarray(xy, float).reshape(-1, 2) + 0.5) * np.asarray(scale_xy, float) - 0.5


def centred_patches(gray: np.ndarray, centres: np.ndarray, side: int) -> np.ndarray:
    """(n, side + 2, side + 2) patches (one pixel of gradient context) centred on ``centres`` (x, y)."""
    half = side / 2 - 0.5
    out = np.empty((len(centres), side + 2, side + 2), np.float32)
    for k, (x, y) in enumerate(np.asarray(centres, float).reshape(-1, 2)):  # loop over joints
        top, left = round(y - half), round(x - half)
        out[k] = crop(gray, top - 1, left - 1, side + 2, side + 2)
    return out


def random_negatives(shape: tuple[int, int], positives: np.ndarray, side: int, n: int,
                     rng: np.random.Generator) -> np.ndarray:
    """Up to ``n`` random window centres (x, y) whose windows overlap no positive window.

    Two ``side``-px square windows overlap when their centres are closer than
    ``side`` in both x and y; candidates that do are rejected.
    """
    h, w = shape
    cand = rng.uniform([0, 0], [w - 1, h - 1], size=(4 * n, 2))
    if len(positives):
        d = np.abs(cand[:, None, :] - np.asarray(positives, float)[None, :, :])  # (4n, P, 2)
        overlap = ((d[..., 0] < side) & (d[..., 1] < side)).any(axis=1)
        cand = cand[~overlap]
    return cand[:n]


def sample_image(img: TrainingImage, cfg: DetectorConfig, settings: TrainSettings, rng: np.random.Generator,
                 joint_set: WindowSet, ground_set: WindowSet) -> None:
    """Add one image's positive and random negative windows to both sets."""
    hog, win, gwin = cfg.hog, cfg.window, cfg.ground_window
    side, gside = cfg.side("joint"), cfg.side("ground")
    for _ in range(settings.scales_per_image):
        scale = cfg.radius / img.radius * 2.0 ** rng.uniform(-settings.scale_jitter, settings.scale_jitter)
        level = rescale(img.gray, scale)
        centres = to_level(img.joints, (level.shape[1] / img.gray.shape[1], level.shape[0] / img.gray.shape[0]))
        if len(centres):
            pos = centred_patches(level, centres, side)
            joint_set.add(patch_features(np.concatenate([augment(p) for p in pos]), win, hog), 1, img.weight)
            gpatch = centred_patches(level, centres, gside)
            for flag, label in ((True, 1), (False, 0)):
                sel = img.ground == flag
                if sel.any():
                    ground_set.add(patch_features(np.concatenate([augment(p) for p in gpatch[sel]]), gwin, hog),
                                   label, img.weight)
        avoid = np.concatenate([centres, to_level(img.ignore, (level.shape[1] / img.gray.shape[1],
                                                               level.shape[0] / img.gray.shape[0]))])
        neg = random_negatives(level.shape, avoid, side, settings.negatives_per_image, rng)
        joint_set.add(patch_features(centred_patches(level, neg, side), win, hog), 0, img.weight)
        gneg = random_negatives(level.shape, avoid, gside, settings.negatives_per_image, rng)
        ground_set.add(patch_features(centred_patches(level, gneg, gside), gwin, hog), 0, img.weight)


def hard_negatives(img: TrainingImage, model: DetectorModel, settings: TrainSettings
                   ) -> tuple[np.ndarray, np.ndarray]:
    """Mine windows the current model gets wrong on one training image.

    Returns
    -------
    joint_feats, ground_feats : (m, n_features) float32 ndarrays
    """
    from scipy.ndimage import maximum_filter

    from mechrec.vision.joints._detect import pyramid

    cfg = model.config
    found = {"joint": [], "ground": []}
    ground_refs = np.concatenate([img.joints[img.ground], img.ignore])
    joint_refs = np.concatenate([img.joints, img.ignore])
    for lv in pyramid(img.gray, model):  # loop over levels
        gx, gy = np.meshgrid(lv.xs, lv.ys)
        s = lv.scores["joint"]
        peaks = (s > settings.hard_margin) & (s == maximum_filter(s, size=3))
        if len(ground_refs):  # ground negatives: joint candidates away from every ground pivot
            d = np.hypot(gx[..., None] - ground_refs[:, 0], gy[..., None] - ground_refs[:, 1]).min(-1)
            far = d > settings.hard_distance * max(img.radius, lv.radius)
        else:
            far = np.ones_like(peaks)
        r, c = np.nonzero(peaks & far)
        top = np.argsort(-s[r, c], kind="stable")[: 4 * settings.hard_per_image]  # the strongest candidates
        r, c = r[top], c[top]
        g = lv.window_blocks(r, c, cfg.ground_window) @ model.ground_weights.ravel() + model.ground_bias
        keep = g > settings.hard_margin
        found["ground"].append((g[keep], lv, r[keep], c[keep]))
        if len(joint_refs):
            d = np.hypot(gx[..., None] - joint_refs[:, 0], gy[..., None] - joint_refs[:, 1]).min(-1)
            peaks &= d > settings.hard_distance * max(img.radius, lv.radius)
        r, c = np.nonzero(peaks)
        found["joint"].append((s[r, c], lv, r, c))
    out = []
    for name, window in (("joint", cfg.window), ("ground", cfg.ground_window)):
        scores = np.concatenate([t[0] for t in found[name]]) if found[name] else np.zeros(0)
        cut = np.sort(scores)[::-1][settings.hard_per_image - 1] if len(scores) > settings.hard_per_image else -np.inf
        feats = [lv.window_blocks(r[s >= cut], c[s >= cut], window) for s, lv, r, c in found[name]]
        n_feat = model.joint_weights.size if name == "joint" else model.ground_weights.size
        out.append(np.concatenate(feats)[: settings.hard_per_image] if feats else np.zeros((0, n_feat), np.float32))
    return out[0], out[1]


def joint_heat(img: TrainingImage, model: DetectorModel) -> tuple[np.ndarray, np.ndarray]:
    """Per labelled joint: the highest heat within the match tolerance, and the ground score there.

    Returns
    -------
    heat, ground : (n,) ndarrays
    """
    from mechrec.vision.joints._detect import _ground_strengths, combine, pyramid
    from mechrec.vision.joints._evaluate import tolerance

    if not len(img.joints):
        return np.zeros(0), np.zeros(0)
    levels = pyramid(img.gray, model)
    heat = combine(levels, img.gray.shape, model.config.stride)
    gx, gy = np.meshgrid(heat.xs, heat.ys)
    tol = tolerance(img.joints)
    out = np.full(len(img.joints), -10.0)
    at = np.array(img.joints, float)
    for k, (x, y) in enumerate(img.joints):  # loop over joints
        near = np.hypot(gx - x, gy - y) <= tol
        if near.any():
            i = np.argmax(np.where(near, heat.strength, -np.inf))
            out[k] = heat.strength.flat[i]
            at[k] = gx.flat[i], gy.flat[i]
    return out, _ground_strengths(levels, heat, at, model)


def best_threshold(scores: np.ndarray, labels: np.ndarray) -> float:
    """The threshold on ``scores`` that classifies ``labels`` (bool) most accurately."""
    cand = np.unique(scores)
    if not len(cand):
        return 0.0
    mids = np.concatenate([[cand[0] - 1e-3], (cand[1:] + cand[:-1]) / 2, [cand[-1] + 1e-3]])
    acc = [((scores > t) == labels).mean() for t in mids]  # loop over candidate thresholds
    return float(mids[int(np.argmax(acc))])


def fit_model(joint_set: WindowSet, ground_set: WindowSet, cfg: DetectorConfig, settings: TrainSettings,
              seed: int, info: dict | None = None) -> DetectorModel:
    """Fit both SVMs and package them as a model."""
    from mechrec.vision.joints._estimator import HOGLinearSVM  # scikit-learn: training only

    tensors = {}
    for name, ws, win in (("joint", joint_set, cfg.window), ("ground", ground_set, cfg.ground_window)):
        X, y, w = ws.arrays()
        svm = HOGLinearSVM(C=settings.C, random_state=seed).fit(X, y, sample_weight=w)
        tensors[name] = (svm.weight_tensor(win, block=cfg.hog.block, orientations=cfg.hog.orientations),
                         float(svm.intercept_[0]))
    return DetectorModel(cfg, tensors["joint"][0].astype(np.float32), tensors["joint"][1],
                         tensors["ground"][0].astype(np.float32), tensors["ground"][1], dict(info or {}))


def train(images: list[TrainingImage], config: DetectorConfig | None = None,
          settings: TrainSettings | None = None, *, rng=None, progress: bool = False,
          info: dict | None = None) -> DetectorModel:
    """Train a detector on annotated images.

    Parameters
    ----------
    images : list of TrainingImage
    config : DetectorConfig, optional
    settings : TrainSettings, optional
    rng : int, Generator or None
        Seeds the sampling (and liblinear); the same seed gives the same model.
    progress : bool
        Show tqdm bars on stderr.
    info : dict, optional
        Stored in the model (e.g. the command that trained it).

    Returns
    -------
    DetectorModel
    """
    from tqdm import tqdm

    cfg = DetectorConfig() if config is None else config
    settings = TrainSettings() if settings is None else settings
    rng = np.random.default_rng(rng)
    seed = int(rng.integers(2**31 - 1))
    joint_set, ground_set = WindowSet(), WindowSet()
    for img in tqdm(images, desc="sampling windows", disable=not progress, unit="img"):
        sample_image(img, cfg, settings, rng, joint_set, ground_set)
    model = fit_model(joint_set, ground_set, cfg, settings, seed, info)
    for rnd in range(settings.hard_rounds):
        for img in tqdm(images, desc=f"hard negatives, round {rnd + 1}", disable=not progress, unit="img"):
            jf, gf = hard_negatives(img, model, settings)
            joint_set.add(jf, 0, img.weight)
            ground_set.add(gf, 0, img.weight)
        model = fit_model(joint_set, ground_set, cfg, settings, seed, info)
    shift = gshift = 0.0
    if settings.target_recall is not None:
        pairs = [joint_heat(img, model) for img in tqdm(images, desc="calibrating", disable=not progress, unit="img")]
        heat = np.concatenate([p[0] for p in pairs])
        if len(heat):
            shift = -float(np.quantile(heat, 1.0 - settings.target_recall))
            ground = np.concatenate([p[1] for p in pairs])
            labels = np.concatenate([img.ground for img in images])
            gshift = -best_threshold(ground, labels)
        model = DetectorModel(model.config, model.joint_weights, model.joint_bias + shift, model.ground_weights,
                              model.ground_bias + gshift, model.info)
    n_j = sum(len(a) for a in joint_set.labels)
    n_g = sum(len(a) for a in ground_set.labels)
    return DetectorModel(model.config, model.joint_weights, model.joint_bias, model.ground_weights,
                         model.ground_bias, {**model.info, "joint_windows": n_j, "ground_windows": n_g,
                                             "bias_shift": shift, "ground_bias_shift": gshift})
