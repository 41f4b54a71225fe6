"""The NumPy filters of a one-figure recognition give scipy.ndimage's values, bit for bit."""

import numpy as np
import pytest
from scipy import ndimage as ndi

from mechrec.vision._filters import (
    fill_thin_holes,
    filled_holes,
    label4,
    maximum_filter1d,
    maximum_filter3,
    square_dilation,
    square_erosion,
)


def scipy_thin_holes(ink, max_half_width):
    """The code these replaced: enclosed paper regions whose deepest pixel is within the width."""
    holes = ndi.binary_fill_holes(ink) & ~ink
    if not holes.any():
        return ink
    labels, n = ndi.label(holes)
    deepest = ndi.maximum(ndi.distance_transform_edt(holes), labels, index=np.arange(1, n + 1))
    return ink | np.concatenate([[False], np.asarray(deepest) <= max_half_width])[labels]


def _images(seed, count=60):
    rng = np.random.default_rng(seed)
    for _ in range(count):
        h, w = (int(v) for v in rng.integers(1, 50, 2))
        yield rng, h, w


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_square_filters_equal_scipys(dtype):
    for rng, h, w in _images(1):
        a = rng.random((h, w)).astype(dtype)
        a[rng.random((h, w)) < 0.2] = 0.5  # ties
        np.testing.assert_array_equal(maximum_filter3(a, -5.0),
                                      ndi.maximum_filter(a, size=3, mode="constant", cval=-5.0))
        for half in range(4):
            box = np.ones((2 * half + 1,) * 2, bool)
            np.testing.assert_array_equal(square_erosion(a, half), ndi.grey_erosion(a, footprint=box))
            np.testing.assert_array_equal(square_dilation(a, half), ndi.grey_dilation(a, footprint=box))


def test_maximum_filter1d_equals_scipys_on_any_axis():
    for rng, h, w in _images(2):
        b = (rng.random((3, h, w)) < 0.3).astype(np.uint8)
        for size in (1, 3, 5):
            for axis in (0, 1, 2, -1):
                np.testing.assert_array_equal(maximum_filter1d(b, size, axis=axis),
                                              ndi.maximum_filter1d(b, size, axis=axis))
    with pytest.raises(ValueError, match="not odd"):
        maximum_filter1d(np.zeros(4), 2)


@pytest.mark.parametrize("ink_share", [0.0, 0.3, 0.55, 0.7, 1.0])
def test_labels_and_filled_holes_equal_scipys(ink_share):
    for rng, h, w in _images(3):
        ink = rng.random((h, w)) < ink_share
        labels, n = label4(~ink)
        expected, m = ndi.label(~ink)
        assert n == m
        np.testing.assert_array_equal(labels, expected)  # the same numbering, raster order
        np.testing.assert_array_equal(filled_holes(ink, None)[1], ndi.binary_fill_holes(ink))


def test_thin_holes_equal_scipys_on_noise_and_on_outlined_bars():
    for rng, h, w in _images(4):
        ink = rng.random((h, w)) < rng.choice([0.4, 0.55, 0.7])
        for width in (0.0, 0.9, 1.0, 1.5, 2.0, float(rng.uniform(0, 5))):
            np.testing.assert_array_equal(fill_thin_holes(ink, width), scipy_thin_holes(ink, width))
    # outlined bars: strips of paper 2 to 9 px wide inside a one-pixel outline, and a wide loop
    ink = np.zeros((80, 120), bool)
    for k, gap in enumerate(range(2, 10)):
        top = 3 + 9 * k
        ink[top, 5:60] = ink[top + gap + 1, 5:60] = True
        ink[top: top + gap + 2, 5] = ink[top: top + gap + 2, 59] = True
    ink[5, 70:115] = ink[75, 70:115] = ink[5:76, 70] = ink[5:76, 114] = True
    for width in (1.0, 2.5, 3.0, 4.2):
        got = fill_thin_holes(ink, width)
        np.testing.assert_array_equal(got, scipy_thin_holes(ink, width))
        assert not got[40, 90]  # the wide loop stays paper
        assert got[4, 30] == (1.0 <= width)  # the two-pixel strip: depth 1
