"""Hand corrections turned into optimiser inputs, and the check that candidates hold them."""

from __future__ import annotations

import json

import numpy as np
import pytest

from mechrec.errors import InputError
from mechrec.model import Candidate, Joint, Mechanism
from mechrec.web import corrected_inputs, parse_corrections, reoptimize, respects


def _joints(n=5, **over):
    out = [{"x": 40.0 * k, "y": 10.0, "strength": 0.2 + 0.1 * k, "ground_strength": -1.0} for k in range(n)]
    for k, v in over.items():
        out[int(k[1:])].update(v)
    return out


def test_parse_marks_ends_of_forced_edges_as_kept_and_checks_indices():
    joints, edges = parse_corrections({"joints": _joints(), "edges": [[3, 1, True], [0, 4, False]]})
    assert edges == [(1, 3, True), (0, 4, False)]
    assert [j.keep for j in joints] == [False, True, False, True, False]
    with pytest.raises(InputError, match=r"0\.\.4"):
        parse_corrections({"joints": _joints(), "edges": [[0, 5, True]]})
    with pytest.raises(InputError, match="at least 4 joints"):
        parse_corrections({"joints": _joints(3)})
    with pytest.raises(InputError, match=r"joints\[1\].x"):
        parse_corrections({"joints": _joints(j1={"x": "left"})})


def test_corrected_inputs_raise_kept_joints_and_force_edges():
    joints, edges = parse_corrections({"joints": _joints(j2={"keep": True}, j4={"strength": None, "ground": True}),
                                       "edges": [[0, 1, False], [2, 3, True]]})
    conn = np.full((5, 5), 0.5)
    strength, c, ground = corrected_inputs(joints, edges, conn)
    top = 1.0  # max(1, strongest detection 0.6)
    np.testing.assert_allclose(strength, [0.2, 0.3, top, top, top])
    assert c[0, 1] == c[1, 0] == 0.0 and c[2, 3] == c[3, 2] == 1.0 and c[0, 2] == 0.5
    assert conn[0, 1] == 0.5  # the input is not changed
    assert ground.tolist() == [False, False, False, False, True]


def test_respects_checks_kept_joints_and_forced_edges():
    joints, edges = parse_corrections({"joints": _joints(j1={"keep": True}), "edges": [[1, 2, True], [0, 1, False]]})
    pos = [Joint(0, 0, True), Joint(1, 0), Joint(2, 1), Joint(3, 0, True)]

    def cand(det, edges_):
        m = Mechanism.from_edges(pos, edges_)
        return Candidate(m, 1, m.edges, 1, True, {}, tuple(det))

    # candidate joints 0..3 are detections 1, 2, 3, 4: edge (1, 2) present, (0, 1) impossible (0 unused)
    assert respects(cand([1, 2, 3, 4], [(0, 1), (1, 2), (2, 3)]), joints, edges)
    assert not respects(cand([1, 2, 3, 4], [(1, 2), (2, 3), (0, 3)]), joints, edges)  # forced edge missing
    assert not respects(cand([0, 2, 3, 4], [(0, 1), (1, 2), (2, 3)]), joints, edges)  # kept joint 1 unused
    assert not respects(cand([0, 1, 2, 3], [(0, 1), (1, 2), (2, 3)]), joints, edges)  # forced-off edge used


def test_reoptimize_is_deterministic_and_holds_a_hand_placed_four_bar():
    from mechrec.vision import load_image
    from mechrec.web._examples import EXAMPLES_DIR

    ann = json.loads((EXAMPLES_DIR / "four-bar.json").read_text())
    image = load_image(EXAMPLES_DIR / "four-bar.png")
    joints = [{"x": j["x"], "y": j["y"], "keep": True} for j in ann["joints"]] + [{"x": 620.0, "y": 460.0,
                                                                                 "strength": 0.1}]
    data = {"joints": joints, "edges": [[0, 1, False]]}
    stages = []
    a = reoptimize(image, data, rng=3, progress=stages.append)
    b = reoptimize(image, data, rng=3)
    assert stages == ["connect", "optimize", "done"]
    assert a.to_dict()["candidates"] == b.to_dict()["candidates"] and a.candidates
    best = a.candidates[0]
    assert best.extra["respects_corrections"] and sorted(best.detection_indices) == [0, 1, 2, 3]
    # The connection strengths measured on the figure find the drawn links.
    truth = {tuple(sorted(b)) for b in ann["bodies"]}  # a four-bar: every body is one edge
    assert {tuple(sorted(best.detection_indices[i] for i in e)) for e in best.edges} == truth


def test_reoptimize_measures_connections_with_the_models_classifier():
    import dataclasses

    from mechrec.vision import default_model, load_image
    from mechrec.web._examples import EXAMPLES_DIR

    ann = json.loads((EXAMPLES_DIR / "four-bar.json").read_text())
    image = load_image(EXAMPLES_DIR / "four-bar.png")
    data = {"joints": [{"x": j["x"], "y": j["y"], "keep": True} for j in ann["joints"]], "edges": []}
    learned = reoptimize(image, data, rng=0)
    paper = reoptimize(image, data, rng=0, model=dataclasses.replace(default_model(), links=None))
    c_learned = np.array([c for *_, c in learned.detections.connections])
    c_paper = np.array([c for *_, c in paper.detections.connections])
    assert not np.allclose(c_learned, c_paper)
    truth = {tuple(sorted(b)) for b in ann["bodies"]}
    for rec in (learned, paper):
        best = rec.candidates[0]
        assert {tuple(sorted(best.detection_indices[i] for i in e)) for e in best.edges} == truth


def test_reoptimize_without_corrections_gives_recognitions_answer():
    from mechrec.recognition import recognize_array
    from mechrec.vision import load_image
    from mechrec.web._examples import EXAMPLES_DIR

    image = load_image(EXAMPLES_DIR / "four-bar.png")
    rec = recognize_array(image, rng=0)
    det = rec.detections
    radius = rec.extra["detection_radius"]
    data = {"joints": [{"x": float(x), "y": float(y), "strength": float(s), "ground_strength": float(g),
                        "radius": r} for (x, y), s, g, r in zip(det.xy, det.strength, det.ground_strength, radius,
                                                               strict=True)], "edges": []}
    again = reoptimize(image, data, rng=0)
    a, b = rec.candidates[0], again.candidates[0]
    assert a.detection_indices == b.detection_indices and a.edges == b.edges
    assert a.mechanism.ground_mask().tolist() == b.mechanism.ground_mask().tolist()
    assert "score" in b.extra  # ranked by the likelihood, as recognition ranks
