"""Reading an annotated dataset (``mechrec synth`` output) for training and evaluation.

A dataset folder holds ``NAME.json`` annotations (design.md) next to their images.
The pin radius comes from the annotation's ``pin_radius`` key (written by
``mechrec synth``) or, for hand-labelled data without it, is estimated from the
image (:func:`estimate_pin_radius`). Ground-pivot labels are the ``ground_symbols``
key when present (whether a frame symbol is drawn at each joint), else the joints'
``ground`` flags. Pin-like marks listed under ``distractors`` (``[x, y, r]``) are
kept out of the negatives.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from mechrec.errors import InputError
from mechrec.model import load_annotation
from mechrec.vision._image import ink_gray, load_image, paper_normalize
from mechrec.vision.joints._train import TrainingImage


def read_split(path) -> list[str]:
    """Image stems listed by a split file.

    ``.txt``: one name per line (``#`` comments and blank lines ignored; a
    ``.json``/``.png`` suffix is dropped). ``.json``: a list of names, or an object
    whose ``"train"`` list is used.
    """
    path = Path(path)
    if not path.is_file():
        raise InputError("no such split file", path=path)
    text = path.read_text(encoding="utf-8")
    if path.suffix == ".json":
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            raise InputError(f"invalid JSON at line {exc.lineno}: {exc.msg}", path=path) from None
        if isinstance(data, dict):
            data = data.get("train")
        if not isinstance(data, list) or not all(isinstance(s, str) for s in data):
            raise InputError("expected a list of image names (or an object with a 'train' list)", path=path)
        names = data
    else:
        names = [ln.split("#")[0].strip() for ln in text.splitlines()]
    return [Path(n).stem for n in names if n]


def annotation_paths(data_dir, split=None) -> list[Path]:
    """Annotation files of a dataset folder, sorted, optionally restricted to a split."""
    data_dir = Path(data_dir)
    if not data_dir.is_dir():
        raise InputError("no such dataset folder", path=data_dir)
    paths = sorted(p for p in data_dir.glob("*.json"))
    if split is not None:
        wanted = read_split(split)
        by_stem = {p.stem: p for p in paths}
        missing = [s for s in wanted if s not in by_stem]
        if missing:
            raise InputError(f"{len(missing)} listed images have no annotation in {data_dir} (first: {missing[0]})",
                             path=split)
        paths = [by_stem[s] for s in wanted]
    if not paths:
        raise InputError("no annotations (*.json) found", path=data_dir)
    return paths


def estimate_pin_radius(gray: np.ndarray, joints: np.ndarray) -> float:
    """Pin radius from the ink around labelled joints, for annotations without ``pin_radius``.

    The median over joints of the radius at which the mean darkness of a ring
    around the joint drops below half its value at the centre; clipped to [3, 30].
    """
    radii = []
    ys, xs = np.mgrid[-30:31, -30:31]
    dist = np.hypot(xs, ys)
    for x, y in joints:  # loop over joints
        xi, yi = round(x), round(y)
        from mechrec.vision.joints._hog import crop

        ink = 1.0 - crop(gray, yi - 30, xi - 30, 61, 61)
        prof = np.array([ink[(dist >= r - 0.5) & (dist < r + 0.5)].mean() for r in range(31)])
        below = np.nonzero(prof < 0.5 * prof[:3].max())[0]
        radii.append(float(below[below > 1][0]) if (below > 1).any() else 6.0)
    return float(np.clip(np.median(radii), 3.0, 30.0)) if radii else 6.0


def load_training_image(ann_path, *, weight: float = 1.0) -> TrainingImage:
    """One annotated image as a :class:`TrainingImage` (``weight``: its :attr:`TrainingImage.weight`)."""
    ann_path = Path(ann_path)
    ann = load_annotation(ann_path)
    if not ann.image:
        raise InputError("annotation names no image", path=ann_path)
    gray = paper_normalize(ink_gray(load_image(ann_path.parent / ann.image)))
    joints = ann.mechanism.positions.reshape(-1, 2)
    ground = ann.extra.get("ground_symbols")
    if not (isinstance(ground, list) and len(ground) == len(joints)):
        ground = [j.ground for j in ann.mechanism.joints]
    radius = ann.extra.get("pin_radius")
    if not isinstance(radius, int | float) or not radius > 0:
        radius = estimate_pin_radius(gray, joints)
    marks = ann.extra.get("distractors") or []
    ignore = np.array([m[:2] for m in marks if isinstance(m, list) and len(m) >= 2], float).reshape(-1, 2)
    return TrainingImage(gray, joints, np.asarray(ground, bool), float(radius), name=ann_path.stem, style=ann.style,
                         ignore=ignore, edges=ann.mechanism.edges, weight=float(weight))


def load_dataset(data_dir, split=None, *, weight: float = 1.0, progress: bool = False) -> list[TrainingImage]:
    """All (or the split's) annotated images of a folder, each of ``weight``."""
    from tqdm import tqdm

    paths = annotation_paths(data_dir, split)
    return [load_training_image(p, weight=weight)
            for p in tqdm(paths, desc=f"reading {Path(data_dir).name}", disable=not progress, unit="img")]
