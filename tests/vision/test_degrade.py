import dataclasses

import numpy as np
import pytest
from scipy.ndimage import gaussian_filter

from mechrec.vision._degrade import BLUR_RADII, degrade, with_degraded


def test_a_degraded_copy_is_the_same_drawing_blurred_and_noisy(make_four_bar):
    _, img = make_four_bar(np.random.default_rng(0))
    copy = degrade(img, 3)
    # the annotation travels unchanged; the pixels do not
    assert (copy.joints == img.joints).all() and (copy.ground == img.ground).all() and copy.edges == img.edges
    assert copy.radius == img.radius and copy.name == "drawn~degraded"
    assert copy.gray.shape == img.gray.shape and copy.gray.dtype == np.float32
    # stretched back like any image detection sees: paper near 1, ink reaching 0
    assert np.median(copy.gray) > 0.9 and np.percentile(copy.gray, 0.1) < 0.1
    # noise: the empty paper is no longer flat
    assert copy.gray[img.gray == 1.0].std() > 0.01


def test_the_blur_spreads_the_strokes(make_four_bar, monkeypatch):
    import mechrec.vision._degrade as mod

    monkeypatch.setattr(mod, "NOISE", (0.0, 0.0))
    _, img = make_four_bar(np.random.default_rng(0))
    copy = degrade(img, 3)

    def grey_pixels(g):
        return int(((g > 0.1) & (g < 0.9)).sum())

    assert grey_pixels(copy.gray) > 1.5 * grey_pixels(img.gray)
    # and nothing but blur and a contrast stretch: the copy matches a blurred page
    sigma = np.linspace(*BLUR_RADII, 21) * img.radius
    best = max(np.corrcoef(copy.gray.ravel(), gaussian_filter(img.gray, s).ravel())[0, 1] for s in sigma)
    assert best > 0.98


def test_degraded_copies_are_deterministic_and_follow_the_originals(make_four_bar):
    rng = np.random.default_rng(1)
    images = [make_four_bar(rng)[1] for _ in range(2)]
    a = with_degraded(images, 2, rng=7)
    b = with_degraded(images, 2, rng=7)
    assert len(a) == 6 and a[:2] == images
    assert all(np.array_equal(x.gray, y.gray) for x, y in zip(a, b, strict=True))
    assert not np.array_equal(a[2].gray, a[4].gray)  # two different copies of the first image
    assert (a[3].joints == images[1].joints).all()
    assert with_degraded(images, 0, rng=7) == images
    with pytest.raises(ValueError, match="copies"):
        with_degraded(images, -1, rng=0)


def test_training_on_degraded_copies_changes_the_model_only_when_asked(drawn_set):
    from mechrec.vision import TrainSettings
    from mechrec.vision._stages import train_detector

    images = drawn_set[0][:3]
    fast = TrainSettings(scales_per_image=1, negatives_per_image=20, hard_rounds=0)
    plain = train_detector(images, settings=fast, second_stage=False, links=False, rng=0)
    again = train_detector(images, settings=fast, second_stage=False, links=False, degraded=0, rng=0)
    more = train_detector(images, settings=fast, second_stage=False, links=False, degraded=1, rng=0)
    assert np.array_equal(plain.joint_weights, again.joint_weights)
    assert not np.array_equal(plain.joint_weights, more.joint_weights)
    assert more.info["degraded_copies"] == 1 and more.info["joint_windows"] > plain.info["joint_windows"]
    assert dataclasses.replace(more, info={}).config == plain.config
