import numpy as np
import pytest
from skimage.feature import hog

from mechrec.vision import HOGParams, crop, hog_map, patch_features, window_features


@pytest.fixture
def drawing(drawer):
    draw = drawer
    pts = np.array([[60.0, 50.0], [150.0, 70.0], [120.0, 150.0]])
    return draw(pts, [(0, 1), (1, 2), (2, 0)], np.array([True, False, False]), shape=(180, 200)).min(axis=2)


def test_block_map_equals_scikit_image(drawing):
    ref = hog(drawing, orientations=9, pixels_per_cell=(4, 4), cells_per_block=(2, 2), block_norm="L2-Hys",
              feature_vector=False)
    ours = hog_map(drawing, HOGParams())
    assert ours.shape == ref.shape
    np.testing.assert_allclose(ours, ref, atol=2e-5)


def test_window_features_equal_the_dense_slice(drawing):
    p = HOGParams(eps=0.1)
    blocks = hog_map(drawing, p)
    for i, j in [(1, 1), (10, 7), (30, 35)]:
        f = window_features(drawing, 4 * i, 4 * j, 8, p)
        np.testing.assert_array_equal(f, blocks[i : i + 7, j : j + 7].ravel())


def test_patch_batch_equals_single_patches(drawing):
    p = HOGParams(eps=0.1)
    patches = np.stack([crop(drawing, t - 1, l - 1, 34, 34) for t, l in [(0, 0), (40, 50), (100, 120)]])
    batch = patch_features(patches, 8, p)
    for k in range(3):
        np.testing.assert_array_equal(batch[k], patch_features(patches[k], 8, p))
    assert batch.shape == (3, p.n_features(8))


def test_eps_keeps_paper_noise_weak():
    rng = np.random.default_rng(0)
    noise = 1.0 - np.abs(rng.normal(0, 0.01, (64, 64)))
    weak = np.sqrt((hog_map(noise, HOGParams(eps=0.1)) ** 2).sum(axis=(2, 3, 4)))
    strong = np.sqrt((hog_map(noise, HOGParams(eps=1e-5)) ** 2).sum(axis=(2, 3, 4)))
    assert weak.max() < 0.35 and strong.min() > 0.9


def test_no_patches_give_no_rows_of_the_usual_width():
    # a small image with every window excluded yields no negatives: training must go on
    params = HOGParams()
    side = 10 * params.cell
    one = patch_features(np.ones((1, side + 2, side + 2), np.float32), 10, params)
    none = patch_features(np.zeros((0, side + 2, side + 2), np.float32), 10, params)
    assert none.shape == (0, one.shape[1]) and none.dtype == one.dtype


def test_block_map_equals_the_plain_formulas_bit_for_bit(drawing):
    """In-place arithmetic and a platform-integer bin index change no value of the map."""
    from numpy.lib.stride_tricks import sliding_window_view

    params = HOGParams(eps=0.1)
    rng = np.random.default_rng(5)
    gray = np.clip(drawing[:, 3:] + rng.normal(0, 0.02, drawing[:, 3:].shape), 0, 1).astype(np.float32)
    g_row, g_col = np.zeros_like(gray), np.zeros_like(gray)
    g_row[1:-1, :] = gray[2:, :] - gray[:-2, :]
    g_col[:, 1:-1] = gray[:, 2:] - gray[:, :-2]
    c, nb = params.cell, params.orientations
    n_cr, n_cc = gray.shape[0] // c, gray.shape[1] // c
    g_row, g_col = g_row[: n_cr * c, : n_cc * c], g_col[: n_cr * c, : n_cc * c]
    mag = np.sqrt(g_row * g_row + g_col * g_col)
    t = np.arctan2(g_row, g_col) * np.float32(nb / np.pi) + np.float32(2 * nb)
    bins = t.astype(np.int32) % nb
    rows = (np.arange(n_cr * c, dtype=np.int32) // c)[:, None]
    cols = (np.arange(n_cc * c, dtype=np.int32) // c)[None, :]
    hist = np.bincount(((rows * n_cc + cols) * nb + bins).ravel(), weights=mag.ravel(), minlength=n_cr * n_cc * nb)
    hist = (hist / (c * c)).reshape(n_cr, n_cc, nb).astype(np.float32)
    blocks = np.moveaxis(sliding_window_view(hist, (2, 2), axis=(-3, -2)), -3, -1)
    axes = (-3, -2, -1)
    out = blocks / np.sqrt((blocks * blocks).sum(axis=axes, keepdims=True) + np.float32(params.eps**2))
    nu = np.sqrt((out * out).sum(axis=axes, keepdims=True))
    out = np.minimum(out, np.float32(0.2) * nu)
    out *= nu / np.maximum(np.sqrt((out * out).sum(axis=axes, keepdims=True)), np.float32(1e-12))
    np.testing.assert_array_equal(hog_map(gray, params), out.astype(np.float32))
