"""Glyph repeats: the masked correlation, where a glyph recurs, and a missed pin found again."""

import numpy as np
import pytest

from mechrec.vision.joints._repeats import RepeatSettings, _fast_length, glyph_repeats, masked_ncc, with_repeats


def _direct_ncc(image, template, mask, min_contrast):
    """The masked normalised cross-correlation by its definition, place by place."""
    h, w = image.shape
    half = template.shape[0] // 2
    t = np.where(mask, template - template[mask].mean(), 0.0)
    energy = (t ** 2).sum()
    padded = np.pad(image, half)
    out = np.zeros((h, w))
    for y in range(h):
        for x in range(w):
            win = padded[y: y + 2 * half + 1, x: x + 2 * half + 1]
            v = win[mask]
            var = ((v - v.mean()) ** 2).sum()
            if var > min_contrast * energy:
                out[y, x] = (win * t).sum() / np.sqrt(var * energy)
    return out


def test_masked_ncc_matches_its_definition():
    rng = np.random.default_rng(3)
    image = rng.random((23, 31))
    template = rng.random((7, 7))
    yy, xx = np.mgrid[-3:4, -3:4]
    mask = xx ** 2 + yy ** 2 <= 9
    got = masked_ncc(image, template, mask, min_contrast=0.05)
    np.testing.assert_allclose(got, _direct_ncc(image, template, mask, 0.05), atol=1e-9)
    # the template found where it was pasted: correlation 1 at its centre
    image[10:17, 12:19] = template
    got = masked_ncc(image, template, mask)
    assert got[13, 15] == pytest.approx(1.0)
    assert np.unravel_index(np.argmax(got), got.shape) == (13, 15)


def test_fast_length_is_scipys_fast_real_length():
    from scipy.fft import next_fast_len

    assert [_fast_length(n) for n in range(1, 3000)] == [next_fast_len(n, real=True) for n in range(1, 3000)]


def _page(glyph_at, square_at, ring=5):
    """Paper with ring pins (a dark ring, a dot inside) and one filled square."""
    img = np.ones((120, 200))
    yy, xx = np.mgrid[:120, :200]
    for x, y in glyph_at:
        d = np.hypot(xx - x, yy - y)
        img[(d >= ring - 1.5) & (d <= ring)] = 0.0
        img[d <= 1.2] = 0.0
    x, y = square_at
    img[y - 5: y + 6, x - 5: x + 6] = 0.0
    return img


def test_glyph_repeats_finds_the_same_glyph_and_not_another():
    pins = [(30, 30), (100, 40), (160, 90), (60, 95)]
    img = _page(pins, (150, 25))
    xy = np.array([pins[0]], float)
    got, similarity, source = glyph_repeats(img, xy, np.array([5.0]), np.array([0.9]), xy)
    assert len(got) == 3
    d = np.hypot(*(got[:, None, :] - np.array(pins[1:], float)[None]).transpose(2, 0, 1))
    assert d.min(axis=1).max() <= 1.0  # each at a pin's centre, within a pixel
    assert (similarity > 0.95).all() and (source == 0).all()
    # a detection already there is not reported again; an improbable one lends no glyph
    got2, _, _ = glyph_repeats(img, xy, np.array([5.0]), np.array([0.9]), np.vstack([xy, [pins[2]]]))
    assert len(got2) == 2
    none, _, _ = glyph_repeats(img, xy, np.array([5.0]), np.array([0.3]), xy)
    assert len(none) == 0
    strict, _, _ = glyph_repeats(img, xy, np.array([5.0]), np.array([0.9]), xy, RepeatSettings(min_similarity=1.01))
    assert len(strict) == 0
    few, _, _ = glyph_repeats(img, xy, np.array([5.0]), np.array([0.9]), xy, RepeatSettings(max_repeats=2))
    np.testing.assert_array_equal(few, got[:2])  # the most alike first


def test_a_pin_the_first_stage_missed_is_found_again_and_verified():
    from mechrec.synth import render_example
    from mechrec.vision import default_model, ink_gray
    from mechrec.vision._image import paper_normalize
    from mechrec.vision.joints._detect import first_stage
    from mechrec.vision.joints._verify import verify

    image, ann = render_example("four-bar", style="schematic", rng=0, width=640, height=480, effects=False)
    model = default_model()
    gray = paper_normalize(ink_gray(image))
    _, fxy, fs, fr, ground_at = first_stage(gray, model, model.verifier.candidate_threshold)
    verified = verify(gray, fxy, fs, fr, model.verifier, ground_at)
    truth = np.array([[j.x, j.y] for j in ann.mechanism.joints])
    vxy = verified[0]
    near = np.hypot(*(vxy[:, None, :] - truth[None]).transpose(2, 0, 1))
    assert (near.min(axis=0) <= 3).all()  # the figure's pins are all found to begin with
    # hide one moving pin from both stages
    lost = int(np.flatnonzero(~np.array([j.ground for j in ann.mechanism.joints]))[0])
    far = lambda xy, r: np.hypot(*(xy - truth[lost]).T) > r  # noqa: E731
    keep_f = far(fxy, 4 * fr.max())
    keep_v = far(vxy, 4 * verified[3].max())
    first = (fxy[keep_f], fs[keep_f], fr[keep_f])
    hidden = tuple(a[keep_v] for a in verified)
    xy, strength, _, radius, repeated = with_repeats(gray, first, hidden, model.verifier, ground_at,
                                                     model.joint_calibration)
    found = np.hypot(*(xy - truth[lost]).T)
    assert found.min() <= 3, "the hidden pin repeats the others' glyph and is verified there"
    assert strength[np.argmin(found)] > 0 and repeated[np.argmin(found)]
    assert repeated.sum() == len(xy) - len(hidden[0])
    # everything that was there is still there, unchanged
    for row in zip(*hidden, strict=True):
        k = int(np.argmin(np.hypot(*(xy - row[0]).T)))
        assert np.allclose(xy[k], row[0]) and strength[k] == row[1] and radius[k] == row[3]
    assert np.all(np.diff(strength) <= 0)
