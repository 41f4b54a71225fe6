import dataclasses

import numpy as np
import pytest

from mechrec.synth import STYLES, render_example
from mechrec.vision import default_model, ink_gray, paper_normalize
from mechrec.vision._model import DetectorModel
from mechrec.vision.joints._train import TrainingImage
from mechrec.vision.links._classifier import FEATURE_NAMES, N_LINK_FEATURES, pair_features, select_detections
from mechrec.vision.links._train import LinkSettings, image_pairs, train_links


def _rendered(topology, style, seed):
    image, ann = render_example(topology, style=style, rng=seed, width=800, height=600)
    gray = paper_normalize(ink_gray(np.asarray(image, np.float32) / 255.0))
    m = ann.mechanism
    img = TrainingImage(gray, m.positions, np.array([j.ground for j in m.joints]), float(ann.extra["pin_radius"]),
                        style=style, edges=m.edges)
    return img, m


@pytest.mark.parametrize("style", STYLES)
def test_shipped_connection_classifier_separates_same_body_from_neighbour_pairs(style, neighbour_pairs):
    # Same figures as the paper-strength test of test_connections.py, with a wider margin.
    links = default_model().links
    assert links is not None
    img, m = _rendered("watt-binary-ground", style, seed=4)
    s = links.strengths(img.gray, m.positions, np.ones(m.n_joints), img.radius)
    true = np.array([s[i, j] for i, j in m.edges])
    false = np.array([s[i, j] for i, j in neighbour_pairs(m)])
    assert np.median(true) > 0.8 > 0.2 > np.median(false)
    assert np.mean(true[:, None] > false[None, :]) > 0.95
    np.testing.assert_array_equal(s, s.T)
    assert np.all(np.diag(s) == 0) and s.min() >= 0 and s.max() <= 1


def test_pair_features_follow_triu_order_and_see_the_drawn_segment(drawer):
    pts = np.array([[60.0, 60.0], [260.0, 60.0], [160.0, 200.0]])
    gray = drawer(pts, [(0, 1)], np.zeros(3, bool), shape=(260, 320), radius=5.0).min(axis=2)
    f = pair_features(gray, pts, np.ones(3), 5.0)
    assert f.shape == (3, N_LINK_FEATURES) == (3, len(FEATURE_NAMES))
    filled = FEATURE_NAMES.index("ink_filled")
    # rows are (0, 1), (0, 2), (1, 2): only the first is drawn
    assert f[0, filled] > 0.9 and f[1, filled] < 0.2 and f[2, filled] < 0.2
    assert f[0, FEATURE_NAMES.index("tau")] < 0.1 < f[1, FEATURE_NAMES.index("tau")]
    np.testing.assert_allclose(f[:, FEATURE_NAMES.index("distance")] * 5.0,
                               [200.0, np.hypot(100, 140), np.hypot(100, 140)], rtol=0.05)
    assert pair_features(gray, pts[:1], np.ones(1), 5.0).shape == (0, N_LINK_FEATURES)


def test_segments_sampled_together_equal_one_call_per_segment():
    from scipy.ndimage import map_coordinates

    from mechrec.vision.links._classifier import _sample_many, _segment

    rng = np.random.default_rng(1)
    ink = rng.random((40, 50)).astype(np.float32)
    lines = [_segment(rng.uniform(-5, 55, 2), rng.uniform(-5, 55, 2), k) for k in (4, 9, 30)]
    for line, got in zip(lines, _sample_many(ink, lines), strict=True):
        expected = map_coordinates(ink, [line[:, 1], line[:, 0]], order=1, mode="nearest")
        np.testing.assert_array_equal(got, expected)
    assert _sample_many(ink, []) == []


def test_select_detections_keeps_the_most_probable_above_the_floor():
    keep, prob = select_detections(np.array([-2.5, 4.0, 3.5, 5.0, -10.0]), max_joints=3)
    assert list(keep) == [3, 1, 2] and prob[0] > prob[1] > prob[2] >= 0.08
    # the relative term: a detection far weaker than the figure's best is dropped
    assert list(select_detections(np.array([12.0, 1.0]))[0]) == [0]
    keep, prob = select_detections(np.array([-10.0, -9.0]))
    assert len(keep) == 0 == len(prob)


def test_a_reserve_detection_takes_only_a_free_place():
    strength = np.array([5.0, 4.0, 4.5, 3.5, -10.0])
    reserve = np.array([False, False, True, False, True])
    # three places: the stages' three detections fill them, the more probable repeat waits
    keep, _ = select_detections(strength, max_joints=3, reserve=reserve)
    assert list(keep) == [0, 1, 3]
    assert list(select_detections(strength, max_joints=3)[0]) == [0, 2, 1]  # without the mark it would displace 3
    # four places: the repeat takes the free one, in its place by probability; an improbable one never
    keep, prob = select_detections(strength, max_joints=4, reserve=reserve)
    assert list(keep) == [0, 2, 1, 3] and np.all(np.diff(prob) <= 0)
    np.testing.assert_array_equal(select_detections(strength, max_joints=4, reserve=np.zeros(5, bool))[0],
                                  select_detections(strength, max_joints=4)[0])


def test_select_detections_keeps_at_least_min_joints():
    strength = np.array([12.0, 11.0, 0.5, -0.1, 0.4, -2.0])
    assert list(select_detections(strength)[0]) == [0, 1]
    keep, prob = select_detections(strength, min_joints=5)
    assert list(keep) == [0, 1, 2, 4, 3] and prob[-1] < 0.08  # the most probable, however improbable
    # never more than there are, nor than max_joints
    assert len(select_detections(strength[:3], min_joints=5)[0]) == 3
    assert len(select_detections(strength, min_joints=5, max_joints=4)[0]) == 4


def test_image_pairs_label_pairs_of_matched_joints_by_body():
    img, m = _rendered("four-bar", "schematic", seed=5)
    X, y = image_pairs(img, default_model())
    assert X.shape == (6, N_LINK_FEATURES)  # every joint detected: C(4, 2) pairs
    assert y.sum() == len(m.edges) == 3  # the three moving links; the frame is no edge


@pytest.mark.slow
def test_trained_classifier_round_trips_through_the_model_file_and_is_deterministic(tmp_path, neighbour_pairs):
    images = [_rendered(t, s, seed)[0] for t, s, seed in [
        ("four-bar", "schematic", 1), ("watt-binary-ground", "colour", 2), ("four-bar", "outline", 3),
        ("watt-ternary-ground", "plate", 4)]]
    model = default_model()
    settings = LinkSettings(max_iter=30)
    a = train_links(images, model, settings, rng=3)
    b = train_links(images, model, settings, rng=3)
    np.testing.assert_array_equal(a.trees.value, b.trees.value)
    path = tmp_path / "m.npz"
    dataclasses.replace(model, links=a).save(path)
    loaded = DetectorModel.load(path).links
    test, m = _rendered("watt-binary-ground", "schematic", seed=4)
    s = a.strengths(test.gray, m.positions, np.ones(m.n_joints), test.radius)
    np.testing.assert_allclose(loaded.strengths(test.gray, m.positions, np.ones(m.n_joints), test.radius), s,
                               rtol=1e-6)
    true = [s[i, j] for i, j in m.edges]
    false = [s[i, j] for i, j in neighbour_pairs(m)]
    # a classifier of 30 trees from four images: it orders most pairs, if not every one across 0.5
    # (on the drawn set of the tests, 7 of 9 true edges land above every false pair)
    assert np.median(true) > 0.5 > np.median(false)
    assert np.mean([t > f for t in true for f in false]) > 0.75


def test_one_kind_of_pair_cannot_train(drawn_set):
    imgs, model = drawn_set
    only_edges = [dataclasses.replace(im, edges=((0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3))) for im in imgs[:2]]
    with pytest.raises(ValueError, match="one class"):
        train_links(only_edges, model, LinkSettings(max_iter=5), rng=0)


def test_dash_gaps_tell_a_dashed_line_from_a_drawn_link():
    from PIL import Image, ImageDraw

    from mechrec.synth import _draw as dr

    pts = np.array([[40.0, 50.0], [360.0, 50.0], [40.0, 150.0], [360.0, 150.0]])
    im = Image.new("L", (400, 200), 255)
    d = ImageDraw.Draw(im)
    d.line([tuple(pts[0]), tuple(pts[1])], fill=0, width=2)
    dr.dashed(d, [pts[2], pts[3]], 2, 0, dash=6, gap=4)
    f = pair_features(np.asarray(im, float) / 255.0, pts, np.ones(4), 6.0)
    gaps, full = FEATURE_NAMES.index("dash_gaps"), FEATURE_NAMES.index("ink_full")
    solid, dashed, empty = f[0], f[5], f[1]  # rows (0, 1), (2, 3), (0, 2)
    assert solid[gaps] == 0 and solid[full] > 0.95
    # about 30 dashes along 48 radii: one gap every other radius or so
    assert 0.4 < dashed[gaps] < 0.9 and 0.5 < dashed[full] < 0.8
    assert empty[gaps] == 0 and empty[full] == 0


def test_a_model_trained_on_fewer_cues_reads_only_those(tmp_path):
    # A classifier from before the full-resolution cues (the last two) reads the first 21.
    from mechrec.errors import InputError
    from mechrec.vision.joints._train_verifier import fit_trees
    from mechrec.vision.links._classifier import LinkModel

    n = N_LINK_FEATURES - 2
    img, m = _rendered("four-bar", "schematic", seed=5)
    f = pair_features(img.gray, m.positions, np.ones(m.n_joints), img.radius)
    rng = np.random.default_rng(0)
    X = np.concatenate([f[:, :n], rng.normal(size=(40, n))])
    old = LinkModel(fit_trees(X, np.arange(len(X)) % 2 == 0, LinkSettings(max_iter=5), 0), n)
    s = old.strengths(img.gray, m.positions, np.ones(m.n_joints), img.radius)
    iu = np.triu_indices(m.n_joints, 1)
    np.testing.assert_allclose(s[iu], 1.0 / (1.0 + np.exp(-old.trees.decision_function(f[:, :n]))))
    model = dataclasses.replace(default_model(), links=old)
    path = tmp_path / "m.npz"
    model.save(path)
    assert DetectorModel.load(path).links.n_features == n
    # a file whose classifier reads more cues than this mechrec computes is refused
    z = dict(np.load(path))
    z["link_features"] = np.array(N_LINK_FEATURES + 1)
    np.savez(path, **z)
    with pytest.raises(InputError, match="features"):
        DetectorModel.load(path)
