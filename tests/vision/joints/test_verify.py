"""The second detection stage: pin-shape features, exported trees, re-centring, model files."""

import dataclasses

import numpy as np
import pytest

from mechrec.vision import DetectorModel, default_model, detect
from mechrec.vision.joints._features import (
    N_FEATURES,
    N_GROUND_FEATURES,
    candidate_features,
    context_features,
    ground_features,
    polar_ink,
    shape_features,
)
from mechrec.vision.joints._train_verifier import VerifierSettings, train_verifier
from mechrec.vision.joints._verify import Trees, Verifier, merge, recentre


def _pin_image(drawer, radius=5.0):
    joints = np.array([[80.0, 120.0], [160.0, 60.0], [240.0, 120.0]])
    img = drawer(joints, [(0, 1), (1, 2)], [True, False, True], radius=radius)
    return img.min(axis=2), joints


def test_shape_features_are_invariant_to_quarter_turns_and_reflections(drawer):
    gray, joints = _pin_image(drawer)
    x, y = joints[1]
    w = gray.shape[1]
    f0 = shape_features(polar_ink(gray, joints[1:2], np.array([5.0])))
    turned = np.rot90(gray)  # (x, y) -> (y, w - 1 - x)
    f1 = shape_features(polar_ink(turned, np.array([[y, w - 1 - x]]), np.array([5.0])))
    mirrored = gray[:, ::-1]
    f2 = shape_features(polar_ink(mirrored, np.array([[w - 1 - x, y]]), np.array([5.0])))
    np.testing.assert_allclose(f1, f0, atol=1e-5)
    np.testing.assert_allclose(f2, f0, atol=1e-5)
    # and they do tell a pin from a bare stretch of link
    off = shape_features(polar_ink(gray, np.array([[120.0, 90.0]]), np.array([5.0])))
    assert not np.allclose(off, f0, atol=0.05)


def test_features_have_the_documented_width(drawer):
    gray, joints = _pin_image(drawer)
    ctx = context_features(np.array([1.0, 0.5, 0.2]), np.zeros(3), np.full(3, 5.0))
    assert candidate_features(gray, joints, np.full(3, 5.0), ctx).shape == (3, N_FEATURES)
    # rank and relative strength: the strongest candidate has rank 0 and relative strength 0
    assert ctx[0, 3] == 0 and ctx[0, 2] == 0 and ctx[2, 2] == pytest.approx(-0.8)


def test_ground_features_add_wider_rings_after_the_joint_features(drawer):
    gray, joints = _pin_image(drawer)
    ctx = context_features(np.array([1.0, 0.5, 0.2]), np.zeros(3), np.full(3, 5.0))
    r = np.full(3, 5.0)
    g = ground_features(gray, joints, r, ctx)
    assert g.shape == (3, N_GROUND_FEATURES) and N_GROUND_FEATURES > N_FEATURES
    # the joint features come first, so trees trained on them alone read the same columns
    np.testing.assert_array_equal(g[:, :N_FEATURES], candidate_features(gray, joints, r, ctx))
    np.testing.assert_array_equal(g[:, N_FEATURES:], shape_features(polar_ink(gray, joints, 2 * r)))
    # the same descriptors of different ink: the wide rings reach the links' far ends and the ground symbols
    assert N_GROUND_FEATURES - N_FEATURES == N_FEATURES - 6
    assert not np.allclose(g[:, N_FEATURES:], g[:, : N_FEATURES - 6], atol=0.05)


def test_exported_trees_equal_scikit_learns_decision_function():
    from sklearn.ensemble import HistGradientBoostingClassifier

    rng = np.random.default_rng(0)
    X = rng.normal(size=(600, 7)).astype(np.float32)
    y = (X[:, 0] + X[:, 1] * X[:, 2] > 0.3) | (X[:, 3] > 1.2)
    clf = HistGradientBoostingClassifier(max_iter=40, max_leaf_nodes=15, random_state=0).fit(X, y)
    trees = Trees.from_sklearn(clf)
    Xt = rng.normal(size=(300, 7)).astype(np.float32)
    np.testing.assert_allclose(trees.decision_function(Xt), clf.decision_function(Xt), rtol=1e-5, atol=1e-5)


def test_trees_descend_as_one_sample_at_a_time_does():
    """The batched descent (buffers, a children table) gives each sample's own leaf sum."""
    trees = default_model().verifier.joint
    rng = np.random.default_rng(3)
    X = (rng.normal(size=(50, int(trees.feature.max()) + 1)) * 2).astype(np.float32)
    X[rng.random(X.shape) < 0.05] = np.nan  # NaN goes right, as `x <= threshold` is false
    expected = []
    for x in X:
        total = 0.0
        for t in range(len(trees.feature)):
            m = 0
            while not trees.leaf[t, m]:
                m = trees.left[t, m] if x[trees.feature[t, m]] <= trees.threshold[t, m] else trees.right[t, m]
            total += float(trees.value[t, m])
        expected.append(trees.baseline + total)
    np.testing.assert_allclose(trees.decision_function(X), expected, rtol=0, atol=1e-9)
    np.testing.assert_array_equal(trees.decision_function(X[7:9]), trees.decision_function(X)[7:9])
    assert trees.decision_function(X[:0]).shape == (0,)
    many = np.tile(X, (30, 1))  # several chunks
    np.testing.assert_array_equal(trees.decision_function(many), np.tile(trees.decision_function(X), 30))
    with pytest.raises(IndexError, match="columns"):
        trees.decision_function(X[:, :10])


def test_polar_ink_equals_sampling_every_angle_of_every_circle(drawer):
    from scipy.ndimage import map_coordinates

    from mechrec.vision.joints._features import ANGLES, RADII, SECTORS

    gray, joints = _pin_image(drawer)
    xy = np.vstack([joints, joints + 2.3, [[-4.0, 7.5]]])
    radius = np.array([5.0, 4.2, 6.1, 5.0, 3.3, 5.5, 2.0])
    theta = np.arange(ANGLES) * (2 * np.pi / ANGLES)
    rho = np.asarray(RADII)[None, :, None] * radius[:, None, None]
    x = xy[:, 0, None, None] + rho * np.cos(theta)
    y = xy[:, 1, None, None] + rho * np.sin(theta)
    ink = 1.0 - map_coordinates(gray.astype(np.float32), [y.ravel(), x.ravel()], order=1, mode="constant", cval=1.0)
    expected = ink.reshape(len(xy), len(RADII), SECTORS, -1).max(axis=-1)
    np.testing.assert_array_equal(polar_ink(gray, xy, radius), expected)
    one = np.full(len(xy), 4.5)  # one radius for all: the offsets are computed once
    rho = np.asarray(RADII)[None, :, None] * one[:, None, None]
    x = xy[:, 0, None, None] + rho * np.cos(theta)
    y = xy[:, 1, None, None] + rho * np.sin(theta)
    ink = 1.0 - map_coordinates(gray.astype(np.float32), [y.ravel(), x.ravel()], order=1, mode="constant", cval=1.0)
    np.testing.assert_array_equal(polar_ink(gray, xy, one), ink.reshape(len(xy), len(RADII), SECTORS, -1).max(axis=-1))
    assert polar_ink(gray, xy[:0], one[:0]).shape == (0, len(RADII), SECTORS)
    many = np.tile(xy, (100, 1))  # several chunks
    np.testing.assert_array_equal(polar_ink(gray, many, np.tile(radius, 100)),
                                  np.tile(polar_ink(gray, xy, radius), (100, 1, 1)))


def test_recentre_scores_the_fine_grid_centre_once_with_the_same_result(drawer):
    from mechrec.vision.joints._verify import COARSE_OFFSETS, FINE_OFFSETS, offsets_features

    gray, joints = _pin_image(drawer)
    trees = default_model().verifier.joint
    xy = joints + np.array([[3.0, -2.0], [-4.5, 1.0], [0.5, 0.5]])
    radius = np.full(3, 5.0)
    context = np.tile(np.array([1.0, -2.0, 0.0, 0.0, 0.0, 1.1], np.float32), (3, 1))
    expected_xy, expected_score = xy, None
    for offsets in (COARSE_OFFSETS, FINE_OFFSETS):  # both grids scored in full
        pos, feats = offsets_features(gray, expected_xy, radius, context, offsets)
        s = trees.decision_function(feats).reshape(3, len(offsets))
        best = s.argmax(axis=1)
        expected_xy, expected_score = pos[np.arange(3), best], s[np.arange(3), best]
    got_xy, got_score = recentre(gray, xy, radius, context, trees)
    np.testing.assert_array_equal(got_xy, expected_xy)
    np.testing.assert_array_equal(got_score, expected_score)


def test_merge_keeps_the_strongest_of_candidates_on_one_pin():
    xy = np.array([[0.0, 0.0], [4.0, 0.0], [40.0, 0.0]])
    keep = merge(xy, np.array([1.0, 2.0, 0.5]), np.full(3, 5.0), 1.5)
    assert keep.tolist() == [1, 2]


def test_shipped_model_has_a_second_stage_that_survives_a_round_trip(tmp_path):
    model = default_model()
    assert isinstance(model.verifier, Verifier)
    path = model.save(tmp_path / "m.npz")
    with np.load(path, allow_pickle=False) as z:  # no object arrays anywhere
        assert all(z[k].dtype != object for k in z.files)
    again = DetectorModel.load(path)
    X = np.random.default_rng(1).normal(size=(50, N_FEATURES))
    np.testing.assert_array_equal(again.verifier.joint.decision_function(X), model.verifier.joint.decision_function(X))
    assert again.verifier.shift == model.verifier.shift


def test_second_stage_finds_the_pins_and_recentres_candidates(drawer):
    gray, joints = _pin_image(drawer, radius=5.0)
    model = default_model()
    both = detect(gray, model)
    assert (both.strength >= 0).all()
    d = np.hypot(*(both.xy[:, None, :] - joints[None]).transpose(2, 0, 1))
    assert (d.min(axis=0) <= 4.0).all()  # every pin found within 0.8 radii (the match tolerance is 8 px)
    assert set(np.argsort(-both.strength)[:3]) == set(d.argmin(axis=0))  # the three pins are the three strongest
    # a candidate placed a radius off each pin is moved back onto it
    off = joints + np.array([5.0, -4.0])
    ctx = context_features(np.ones(3), np.zeros(3), np.full(3, 5.0))
    moved, _ = recentre(gray, off, np.full(3, 5.0), ctx, model.verifier.joint)
    assert (np.hypot(*(moved - joints).T) < np.hypot(*(off - joints).T) / 2).all()
    ground = both.ground_strength[d.argmin(axis=0)] > 0
    assert ground.tolist() == [True, False, True]


@pytest.mark.slow
def test_verifier_training_is_deterministic_and_needs_both_classes(drawn_set):
    images, _ = drawn_set
    model = dataclasses.replace(default_model(), verifier=None)
    s = VerifierSettings(max_iter=10, max_candidates=20, calibration_fraction=0.0)
    a = train_verifier(images, model, s, rng=3)
    b = train_verifier(images, model, s, rng=3)
    np.testing.assert_array_equal(a.joint.threshold, b.joint.threshold)
    np.testing.assert_array_equal(a.ground.value, b.ground.value)
    assert a.calibration is None  # no calibration images: the model falls back to the constant
    c = train_verifier(images, model, dataclasses.replace(s, calibration_fraction=0.5), rng=3)
    assert c.calibration is not None and c.calibration[0] > 0  # fitted on the images the trees did not see
    with pytest.raises(ValueError, match="one class"):
        train_verifier([dataclasses.replace(im, ground=np.zeros_like(im.ground)) for im in images], model, s, rng=3)


def test_calibration_is_fitted_from_the_calibration_runs_and_orders_true_above_false():
    from mechrec.vision.joints._train_verifier import calibration_shift, fit_calibration
    from mechrec.vision.links._classifier import joint_probability

    rng = np.random.default_rng(0)
    runs = []
    for _ in range(30):  # 4 joints, each found (scores ~ 2), and 6 false detections (scores ~ -1)
        vs = np.concatenate([rng.normal(2.0, 1.0, 4), rng.normal(-1.0, 1.0, 6)])
        runs.append((vs, np.array([0, 1, 2, 3, -1, -1, -1, -1, -1, -1]), 4))
    shift = calibration_shift(runs, 0.9)
    best = np.concatenate([r[0][:4] for r in runs])
    assert np.mean(best + shift >= 0) == pytest.approx(0.9, abs=0.02)
    cal = fit_calibration(runs, shift, -3.0)
    assert cal is not None and cal[0] + cal[1] > 0  # probability rises with the score
    p = joint_probability(np.array([3.0, 2.0, -1.0]) + shift, calibration=cal)
    assert p[0] > p[1] > 0.5 > p[2]
    # the fitted probabilities are calibrated on the runs: mean probability ~ fraction true
    allp = np.concatenate([joint_probability(vs + shift, calibration=cal) for vs, _, _ in runs])
    assert allp.mean() == pytest.approx(0.4, abs=0.05)
    # one class, or too few detections: no calibration (the model falls back to the constant)
    assert fit_calibration([(r[0][:4], r[1][:4], 4) for r in runs], shift, -3.0) is None
    assert fit_calibration(runs[:1], shift, -3.0) is None


def test_a_models_calibration_survives_a_round_trip_and_older_models_fall_back(tmp_path):
    from mechrec.vision.links._classifier import JOINT_CALIBRATION

    model = default_model()
    old = dataclasses.replace(model, verifier=dataclasses.replace(model.verifier, calibration=None))
    assert old.joint_calibration == JOINT_CALIBRATION
    assert DetectorModel.load(old.save(tmp_path / "old.npz")).joint_calibration == JOINT_CALIBRATION
    own = dataclasses.replace(model, verifier=dataclasses.replace(model.verifier, calibration=(0.5, 4.0, -2.0)))
    assert DetectorModel.load(own.save(tmp_path / "own.npz")).joint_calibration == (0.5, 4.0, -2.0)
    assert dataclasses.replace(model, verifier=None).joint_calibration == JOINT_CALIBRATION


def test_detect_on_a_stretched_gray_does_not_stretch_it_again(drawer):
    from mechrec.vision._image import paper_normalize

    pins, _ = _pin_image(drawer)
    faint = 0.78 + 0.17 * pins  # a faint page: ink 0.78, paper 0.95
    gray = paper_normalize(faint)
    assert not np.allclose(paper_normalize(gray), gray)  # stretching is not idempotent here
    a = detect(faint, min_strength=-3.0)
    assert len(a) >= 3
    b = detect(gray, min_strength=-3.0, normalized=True)
    np.testing.assert_array_equal(a.xy, b.xy)
    np.testing.assert_array_equal(a.strength, b.strength)


def _round_marks(shape=(120, 160)):
    """A filled disc of radius 6 at (40, 60) and a 2-px ring of outer radius 9 at (110, 60),
    each with a line leaving it; ink 0, paper 1."""
    from skimage.draw import disk, line_aa

    g = np.ones(shape, np.float32)
    g[disk((60, 40), 6.0, shape=shape)] = 0.0
    g[disk((60, 110), 9.0, shape=shape)] = 0.0
    g[disk((60, 110), 7.0, shape=shape)] = 1.0
    for c0, c1 in ((40, 5), (110, 155)):
        for d in (0, 1):
            rr, cc, _ = line_aa(60 + d, c0, 60 + d, c1)
            g[rr, cc] = 0.0
    return g


def test_pin_extent_is_the_outer_edge_of_discs_and_rings_and_shrinks_off_centre():
    from mechrec.vision.joints._verify import pin_extent

    g = _round_marks()
    ext = pin_extent(g, np.array([[40.0, 60.0], [110.0, 60.0]]), 6.0)
    assert ext == pytest.approx([6.0, 9.0], abs=1.0)  # the line leaving each mark does not extend it
    off = pin_extent(g, np.array([[43.0, 60.0], [113.0, 60.0]]), 6.0)
    assert off[0] < ext[0] - 1.0  # a disc is covered to a smaller radius off its centre
    assert not off[1] >= ext[1] - 2.0  # a ring at no single radius (NaN) or a smaller one
    assert np.isnan(pin_extent(np.ones((50, 50), np.float32), np.array([[25.0, 25.0]]), 5.0)).all()


@pytest.mark.parametrize("radius", [4.0, 7.0, 10.0])
@pytest.mark.parametrize("guess", [0.5, 2.0])
def test_measured_radius_recovers_the_drawn_pins_from_a_wrong_level_radius(drawer, radius, guess):
    from mechrec.vision.joints._verify import figure_radius, measured_radius, typical_radius

    gray, joints = _pin_image(drawer, radius=radius)
    off = joints + np.array([0.4, -0.3]) * radius  # first-stage candidates sit off the centres
    strength, levels = np.array([3.0, 2.0, 1.0]), np.full(3, guess * radius)
    outer = radius + 1.2  # drawer's rings: outer radius
    assert measured_radius(gray, off, strength, levels) == pytest.approx(outer, rel=0.15)
    assert figure_radius("typical", gray, off, strength, levels) == typical_radius(strength, levels) == guess * radius
    with pytest.raises(ValueError, match="rule"):
        figure_radius("largest", gray, off, strength, levels)


def test_a_point_inside_a_stroke_is_not_taken_for_a_pin_from_half_the_level_radius(drawer):
    from mechrec.vision.joints._verify import figure_radius

    gray, _ = _pin_image(drawer, radius=5.0)
    # the shipped first stage's eight strongest candidates on this drawing: three near the pins,
    # five on the links and the ground symbols
    xy = np.array([[161.2, 59.7], [240.1, 119.8], [78.5, 119.8], [76.8, 129.9], [245.5, 130.3], [89.5, 133.5],
                   [234.3, 133.5], [69.5, 126.6]])
    strength = np.array([0.84, 0.58, 0.49, 0.37, 0.36, 0.25, 0.12, 0.02])
    levels = np.array([6.0, 6.0, 6.0, 4.04, 4.24, 4.04, 4.04, 6.0])
    outer = 5.0 + 1.2
    assert figure_radius("measured-half", gray, xy, strength, levels) == pytest.approx(outer, rel=0.15)
    assert figure_radius("measured", gray, xy, strength, levels) < 0.5 * outer  # from a third: a stroke's inside


def test_measured_radius_falls_back_to_the_level_radius_without_a_round_mark():
    from mechrec.vision.joints._verify import measured_radius

    blank = np.ones((80, 80), np.float32)
    assert measured_radius(blank, np.array([[40.0, 40.0]]), np.array([1.0]), np.array([5.0])) == 5.0
    assert measured_radius(blank, np.zeros((0, 2)), np.zeros(0), np.zeros(0)) == 1.0


def test_the_radius_rule_survives_a_round_trip_and_older_models_read_as_typical(tmp_path):
    model = default_model()
    for rule in ("measured", "measured-half"):
        measured = dataclasses.replace(model, verifier=dataclasses.replace(model.verifier, radius_rule=rule))
        assert DetectorModel.load(measured.save(tmp_path / "m.npz")).verifier.radius_rule == rule
    path = dataclasses.replace(model, verifier=dataclasses.replace(model.verifier, radius_rule="typical")).save(
        tmp_path / "t.npz")
    with np.load(path, allow_pickle=False) as z:  # a model file written before the rule existed
        arrays = {k: z[k] for k in z.files if k != "verifier_radius_rule"}
    np.savez(tmp_path / "old.npz", **arrays)
    assert DetectorModel.load(tmp_path / "old.npz").verifier.radius_rule == "typical"


def test_coarse_level_candidates_get_extra_starts_across_their_window():
    from mechrec.vision.joints._verify import seeds

    xy = np.array([[100.0, 100.0], [200.0, 50.0]])
    start, owner = seeds(xy, np.array([17.0, 6.0]), 5.0)  # 17 > 1.5 x 5; 6 is not
    np.testing.assert_array_equal(start[:2], xy)  # the candidates' own starts come first, in order
    assert owner[:2].tolist() == [0, 1] and (owner[2:] == 0).all()
    extra = start[2:] - xy[0]
    assert len(extra) == 24 and not (extra == 0).all(axis=1).any()  # ceil((17 - 5) / 10) = 2 a side: 5 x 5 - 1
    assert np.abs(extra).max() == 20.0 and set(np.unique(extra)) == {-20.0, -10.0, 0.0, 10.0, 20.0}
    s, o = seeds(xy, np.array([6.0, 6.0]), 5.0)
    assert len(s) == 2 and o.tolist() == [0, 1]


def test_an_extra_start_is_kept_only_where_it_beats_the_own_results_near_it():
    from mechrec.vision.joints._verify import _with_extra

    # own results at 0 and 1; extras of candidate 0 at 2, 3 (best of the two kept), of candidate 1 at 4
    xy = np.array([[0.0, 0.0], [100.0, 0.0], [10.0, 0.0], [12.0, 0.0], [110.0, 0.0]])
    score = np.array([2.0, 5.0, 1.0, 3.0, 4.0])
    owner = np.array([0, 1, 0, 0, 1])
    ctx = np.arange(5.0)[:, None]
    out = _with_extra(xy, score, np.full(5, 5.0), ctx, owner, 2, 5.0)
    # 3 beats own 0 (12 px <= 15) and is kept; 4 is weaker than own 1 within 15 px and is dropped
    assert out[1].tolist() == [2.0, 5.0, 3.0] and out[3][:, 0].tolist() == [0.0, 1.0, 3.0]
    far = _with_extra(xy * [2, 1], score, np.full(5, 5.0), ctx, owner, 2, 5.0)
    assert far[1].tolist() == [2.0, 5.0, 3.0, 4.0]  # beyond 3 radii every best extra is kept


def test_a_pin_beyond_the_recentring_reach_of_a_coarse_candidate_is_found(drawer, monkeypatch):
    import mechrec.vision.joints._verify as verify_module

    gray, joints = _pin_image(drawer, radius=5.0)
    model = default_model()
    # one first-stage candidate, found at a coarse level, 12 px below the middle pin (as on a ground symbol)
    cand = joints[1:2] + [2.0, 12.0]

    def found():
        xy, score, _, _ = verify_module.verify(gray, cand, np.array([1.0]), np.array([17.0]), model.verifier,
                                               lambda at: np.zeros(len(at)))
        d = np.hypot(*(xy - joints[1]).T)
        return bool(((d <= 3.0) & (score > 0)).any())

    assert found()
    monkeypatch.setattr(verify_module, "SEED_LEVELS", np.inf)  # without the extra starts it is not
    assert not found()
