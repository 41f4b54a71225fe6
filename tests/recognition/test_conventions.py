"""Drawing conventions of real figures (``modern`` renders): the shipped model finds the joints of each.

One render per convention of :data:`mechrec.synth.MODERN_CONVENTIONS` that draws it,
at a seed where the shipped model 10 keeps a detection within the success metric's
tolerance of every true joint (``docs/synth/conventions.md`` has the recall over four renders each); a
change that loses a joint of one of them fails here. Two renders whose coupler point
or path curve draws a pin-like mark that detection keeps check that the ranking still
puts the truth, which leaves the mark out, first.
"""

import numpy as np
import pytest

from mechrec.model import first_match
from mechrec.recognition import recognize_array
from mechrec.recognition._pipeline import prepare
from mechrec.synth import render_example
from mechrec.synth._modern import MODERN_CONVENTIONS
from mechrec.vision.joints._evaluate import tolerance

FOUND = [
    ("filled-dots", "four-bar", 1000),
    ("lettered-discs", "four-bar", 1001),
    ("concentric-rings", "watt-binary-ground", 1019),
    ("hollow-rings", "four-bar", 1003),
    ("checker-discs", "four-bar", 1004),
    ("tiny-dots", "four-bar", 1005),
    ("hand-sketch", "four-bar", 1006),
    ("no-pins", "four-bar", 1058),
    ("line-schematic", "four-bar", 1008),
    ("wide-bars", "four-bar", 1060),
    ("outlined-bars", "four-bar", 1010),
    ("shaded-bars", "stephenson-ternary-ground", 1045),
    ("plates", "watt-binary-ground", 2000),
    ("translucent-plates", "watt-binary-ground", 2000),
    ("disc-crank", "watt-binary-ground", 1031),
    ("overlapping-bars", "four-bar", 1015),
    ("colour", "four-bar", 1016),
    ("no-ground-symbol", "watt-binary-ground", 1034),
    ("hatched-ground", "four-bar", 1018),
    ("triangle-ground", "four-bar", 1019),
    ("block-ground", "four-bar", 1020),
    ("frame-bar", "four-bar", 1021),
    ("coupler-point", "four-bar", 1022),
    ("path-curve", "four-bar", 1023),
    ("centre-of-gravity", "four-bar", 1024),
    ("vector-arrows", "four-bar", 1025),
    ("angle-arcs", "four-bar", 1026),
    ("dimension-lines", "four-bar", 1027),
    ("labels", "watt-binary-ground", 1045),
    ("table-or-text", "four-bar", 1029),
    ("ghost-positions", "four-bar", 1030),
    ("axes-grid", "four-bar", 1031),
    ("gui", "four-bar", 1032),
    ("low-resolution", "four-bar", 1033),
    ("jpeg-artefacts", "four-bar", 1034),
]


def _render(convention, topology, seed):
    image, ann = render_example(topology, style="modern", rng=seed, width=800, height=600, conventions=[convention])
    assert convention in ann.extra["conventions"]
    return np.asarray(image, np.float32) / 255.0, ann


def test_every_convention_has_a_case():
    assert sorted(c for c, _, _ in FOUND) == sorted(MODERN_CONVENTIONS)


@pytest.mark.parametrize(("convention", "topology", "seed"), FOUND, ids=[c for c, _, _ in FOUND])
def test_the_shipped_model_keeps_a_detection_on_every_joint(convention, topology, seed):
    image, ann = _render(convention, topology, seed)
    prep = prepare(image)
    truth = ann.mechanism.positions
    assert len(prep.xy)
    d = np.linalg.norm(prep.xy[:, None] - truth[None], axis=-1)
    assert (d.min(axis=0) <= tolerance(truth)).all()


@pytest.mark.parametrize(("convention", "seed"), [("coupler-point", 1022), ("path-curve", 1023)])
def test_a_kept_detection_on_a_mark_is_left_out_of_the_first_candidate(convention, seed):
    image, ann = _render(convention, "four-bar", seed)
    rec = recognize_array(image, rng=0)
    marks = np.asarray(ann.extra["distractors"], float).reshape(-1, 3)
    truth = ann.mechanism.positions
    tol = tolerance(truth)
    xy = rec.detections.xy
    on_mark = ((np.linalg.norm(xy[:, None] - marks[None, :, :2], axis=-1) <= np.maximum(marks[None, :, 2], tol))
               .any(axis=1) & (np.linalg.norm(xy[:, None] - truth[None], axis=-1).min(axis=1) > tol))
    assert on_mark.any()  # detection kept the mark: the ranking has to leave it out
    assert first_match([c.mechanism for c in rec.candidates], ann.mechanism) == 1
