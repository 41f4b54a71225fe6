"""The second detection stage: pin-shape features, exported trees, re-centring, model files."""

import dataclasses

import numpy as np
import pytest

from mechrec.vision import DetectorModel, default_model, detect
from mechrec.vision._features import (
    N_FEATURES,
    N_GROUND_FEATURES,
    candidate_features,
    context_features,
    ground_features,
    polar_ink,
    shape_features,
)
from mechrec.vision._train_verifier import VerifierSettings, train_verifier
from mechrec.vision._verify import Trees, Verifier, merge, recentre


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
    from mechrec.vision._links import joint_probability
    from mechrec.vision._train_verifier import calibration_shift, fit_calibration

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
    from mechrec.vision._links import JOINT_CALIBRATION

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
