"""Bilinear sampling: scipy's map_coordinates(order=1) values, bit for bit."""

import numpy as np
import pytest
from scipy.ndimage import map_coordinates

from mechrec.model import _compiled
from mechrec.vision._bilinear import CHUNK, bilinear

PATHS = ["numpy", pytest.param("compiled", marks=pytest.mark.skipif(not _compiled.available(),
                                                                  reason="Numba not installed"))]


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
@pytest.mark.parametrize("shape", [(60, 80), (7, 5), (1, 9), (2, 2)])
@pytest.mark.parametrize(("mode", "cval"), [("constant", 1.0), ("nearest", 0.0), ("constant", -10.0)])
@pytest.mark.parametrize("path", PATHS)
def test_bilinear_equals_map_coordinates_inside_on_and_beyond_the_border(dtype, shape, mode, cval, path, monkeypatch):
    monkeypatch.setattr(_compiled, "AVAILABLE", path == "compiled")
    rng = np.random.default_rng(0)
    image = (rng.random(shape) * 2 - 0.5).astype(dtype)
    h, w = shape
    n = CHUNK + 5000  # two chunks
    ys, xs = rng.uniform(-3, h + 2, n), rng.uniform(-3, w + 2, n)
    ys[::7], xs[::11] = np.round(ys[::7]), np.round(xs[::11])  # on grid rows, columns and the last ones
    ys[5], xs[9], ys[10] = np.nan, np.inf, -np.inf
    expected = map_coordinates(image, [ys, xs], order=1, mode=mode, cval=cval)
    got = bilinear(image, ys, xs, mode=mode, cval=cval)
    assert got.dtype == expected.dtype
    np.testing.assert_array_equal(got, expected)


def test_bilinear_takes_any_shape_of_coordinates_and_leaves_integer_images_to_scipy():
    image = np.arange(20.0).reshape(4, 5)
    ys, xs = np.full((2, 3), 1.5), np.full((2, 3), 2.25)
    assert bilinear(image, ys, xs).shape == (6,)
    ints = np.arange(20).reshape(4, 5)
    np.testing.assert_array_equal(bilinear(ints, ys, xs), map_coordinates(ints, [ys.ravel(), xs.ravel()], order=1))
