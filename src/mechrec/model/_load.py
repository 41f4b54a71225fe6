"""Reading a mechanism from any file the commands accept: an annotation (ours or
LabelMe's) or a recognition result.

The dispatch sits above both readers: the LabelMe reader (:mod:`mechrec.model._labelme`)
builds on the annotation model (:mod:`mechrec.model._io`), which imports nothing of it.
"""

from __future__ import annotations

from pathlib import Path

from mechrec.errors import InputError
from mechrec.model._io import Annotation, Recognition, annotation_from_dict, read_json, recognition_from_dict
from mechrec.model._labelme import is_labelme, labelme_to_annotation
from mechrec.model._mechanism import Mechanism


def load_mechanism(path, *, candidate: int = 1) -> tuple[Mechanism, Annotation | Recognition]:
    """The mechanism in an annotation (ours or LabelMe's), or candidate ``candidate``
    (1-based) of a recognition result.

    Returns the mechanism and the parsed document it came from.
    """
    data = read_json(path)
    if is_labelme(data):
        ann = labelme_to_annotation(data, path=path)
        return ann.mechanism, ann
    if isinstance(data, dict) and "schema" in data:
        rec = recognition_from_dict(data, path=path)
        if not rec.candidates:
            raise InputError("recognition result has no candidates", path=path)
        if not 1 <= candidate <= len(rec.candidates):
            raise InputError(f"candidate {candidate} requested, the file has 1..{len(rec.candidates)}", path=path)
        return rec.candidates[candidate - 1].mechanism, rec
    ann = annotation_from_dict(data, path=path)
    return ann.mechanism, ann


def image_path(path, doc=None) -> Path | None:
    """The image file the annotation (or recognition result) at ``path`` describes,
    looked up next to it; None when there is none. ``doc`` is the parsed file, if read."""
    path = Path(path)
    if doc is None:
        _, doc = load_mechanism(path)
    name = getattr(doc, "image", None)
    candidates = ([path.parent / name] if name else []) + [path.with_suffix(".png"), path.with_suffix(".jpg")]
    return next((p for p in candidates if p.is_file()), None)
