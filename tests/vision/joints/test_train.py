import dataclasses

import numpy as np
import pytest

from mechrec.vision import (
    ORIENTATIONS,
    DetectorConfig,
    TrainSettings,
    augment,
    pyramid,
    random_negatives,
    train,
)


def test_augmentation_gives_the_six_orientations():
    p = np.arange(36.0).reshape(6, 6)
    out = augment(p)
    assert len(out) == len(ORIENTATIONS) == 6
    expected = [p, np.fliplr(p), np.flipud(p), np.rot90(p), np.rot90(p, 2), np.rot90(p, 3)]
    for got, want in zip(out, expected, strict=True):
        np.testing.assert_array_equal(got, want)
    assert len({a.tobytes() for a in out}) == 6  # all distinct for an asymmetric patch


def test_random_negatives_never_overlap_a_positive():
    rng = np.random.default_rng(0)
    pos = rng.uniform(0, 300, size=(12, 2))
    side = 32
    neg = random_negatives((300, 300), pos, side, 200, rng)
    assert len(neg) > 20
    d = np.abs(neg[:, None, :] - pos[None, :, :])
    assert not ((d[..., 0] < side) & (d[..., 1] < side)).any()


def _window_false_positive_rate(model, images):
    """Fraction of windows (every level, every grid point) far from any joint that score > 0."""
    fp = n = 0
    for img in images:
        for lv in pyramid(img.gray, model):
            gx, gy = np.meshgrid(lv.xs, lv.ys)
            d = np.hypot(gx[..., None] - img.joints[:, 0], gy[..., None] - img.joints[:, 1]).min(-1)
            far = d > 4 * max(img.radius, lv.radius)
            fp += int((lv.scores["joint"][far] > 0).sum())
            n += int(far.sum())
    return fp / n


@pytest.mark.slow
def test_hard_negative_mining_lowers_false_positives(drawn_set):
    images, _ = drawn_set
    s = TrainSettings(negatives_per_image=60, hard_per_image=60, target_recall=None)
    plain = train(images, settings=dataclasses.replace(s, hard_rounds=0), rng=0)
    mined = train(images, settings=s, rng=0)
    before, after = _window_false_positive_rate(plain, images), _window_false_positive_rate(mined, images)
    assert after < before


def test_training_is_deterministic_for_a_seed(make_four_bar):
    rng = np.random.default_rng(1)
    imgs = [make_four_bar(rng, radius=5.0)[1] for _ in range(2)]
    s = TrainSettings(negatives_per_image=10, hard_rounds=1, hard_per_image=5)
    cfg = DetectorConfig()
    a, b = train(imgs, cfg, s, rng=7), train(imgs, cfg, s, rng=7)
    np.testing.assert_array_equal(a.joint_weights, b.joint_weights)
    np.testing.assert_array_equal(a.ground_weights, b.ground_weights)
    assert a.joint_bias == b.joint_bias
    c = train(imgs, cfg, s, rng=8)
    assert not np.array_equal(a.joint_weights, c.joint_weights)


def test_an_images_weight_moves_the_model_and_weight_one_changes_nothing(make_four_bar):
    from dataclasses import replace

    from mechrec.vision.joints._train import WindowSet

    rng = np.random.default_rng(1)
    imgs = [make_four_bar(rng, radius=5.0)[1] for _ in range(2)]
    s = TrainSettings(negatives_per_image=10, hard_rounds=1, hard_per_image=5, target_recall=None)
    cfg = DetectorConfig()
    plain = train(imgs, cfg, s, rng=7)
    ones = train([replace(im, weight=1.0) for im in imgs], cfg, s, rng=7)
    np.testing.assert_array_equal(plain.joint_weights, ones.joint_weights)
    heavy = train([imgs[0], replace(imgs[1], weight=4.0)], cfg, s, rng=7)
    assert not np.allclose(plain.joint_weights, heavy.joint_weights)
    ws = WindowSet()
    ws.add(np.ones((2, 3)), 1)
    assert ws.arrays()[2] is None  # all of weight 1: the fit is the unweighted one
    ws.add(np.ones((1, 3)), 0, 2.5)
    np.testing.assert_array_equal(ws.arrays()[2], [1.0, 1.0, 2.5])
