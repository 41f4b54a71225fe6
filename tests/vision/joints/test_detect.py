import numpy as np

from mechrec.vision import detect
from mechrec.vision.joints._evaluate import greedy_match, tolerance


def test_finds_the_joints_of_drawn_linkages(drawn_set, make_four_bar):
    _, model = drawn_set
    rng = np.random.default_rng(99)
    found = total = 0
    for r in (4.0, 5.5):
        rgb, truth = make_four_bar(rng, radius=r)
        det = detect(rgb, model)
        m = greedy_match(det.xy, det.strength, truth.joints, tolerance(truth.joints))
        found += int((m >= 0).sum())
        total += len(truth.joints)
        assert (det.strength >= 0).all()
        assert det.xy.shape == (len(det), 2) and det.radius.shape == (len(det),)
    assert found >= total - 1  # a tiny training set; the shipped model is scored in docs/detector


def test_coloured_links_are_found_too(drawn_set, make_four_bar):
    _, model = drawn_set
    rgb, truth = make_four_bar(np.random.default_rng(4), radius=5.0, ink=(0.85, 0.1, 0.1))
    det = detect(rgb, model)
    m = greedy_match(det.xy, det.strength, truth.joints, tolerance(truth.joints))
    assert (m >= 0).sum() == len(truth.joints)


def test_ground_strength_separates_ground_pivots(drawn_set, make_four_bar):
    _, model = drawn_set
    rgb, truth = make_four_bar(np.random.default_rng(21), radius=5.0)
    det = detect(rgb, model)
    m = greedy_match(det.xy, det.strength, truth.joints, tolerance(truth.joints))
    ok = m >= 0
    pred = det.ground_strength[ok] > 0
    assert (pred == truth.ground[m[ok]]).mean() >= 0.75


def test_blank_image_yields_no_joints(drawn_set):
    _, model = drawn_set
    rng = np.random.default_rng(0)
    assert len(detect(np.ones((200, 300)), model)) == 0
    paper = 0.93 + rng.normal(0, 0.01, (200, 300))
    assert len(detect(paper, model)) == 0


def test_detection_is_deterministic(drawn_set, make_four_bar):
    _, model = drawn_set
    rgb, _ = make_four_bar(np.random.default_rng(2), radius=5.0)
    a, b = detect(rgb, model), detect(rgb, model)
    np.testing.assert_array_equal(a.xy, b.xy)
    np.testing.assert_array_equal(a.strength, b.strength)
    np.testing.assert_array_equal(a.ground_strength, b.ground_strength)


def test_large_images_are_shrunk_but_reported_in_input_pixels(drawn_set, make_four_bar):
    import dataclasses

    _, model = drawn_set
    rgb, truth = make_four_bar(np.random.default_rng(8), radius=5.0)
    small = dataclasses.replace(model, config=dataclasses.replace(model.config, max_side=320))
    big = np.kron(rgb, np.ones((2, 2, 1), np.float32))  # 480x640, pins of radius 10
    det = detect(big, small)
    m = greedy_match(det.xy, det.strength, truth.joints * 2 + 0.5, 2 * tolerance(truth.joints))
    assert (m >= 0).sum() >= 3


def test_recognition_never_imports_scikit_learn():
    # scikit-learn (and the pandas and scipy.stats it pulls in) cost a second of every
    # command's start-up; only training needs it
    import subprocess
    import sys
    from pathlib import Path

    example = Path(__file__).resolve().parents[3] / "examples" / "four-bar.png"
    code = ("import sys\nfrom mechrec.recognition import recognize_image\nimport mechrec.vision as v\n"
            f"recognize_image({str(example)!r}, rng=0)\n"
            "assert 'sklearn' not in sys.modules, 'sklearn imported'\n"
            "assert v.HOGLinearSVM.__name__ == 'HOGLinearSVM' and 'sklearn' in sys.modules\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr


def test_the_two_most_ground_like_joints_are_ground_unless_far_below_zero():
    from mechrec.vision import ground_pivots

    strength = np.array([5.0, 4.0, 3.0, 2.0, -1.0])
    # one confident pivot; the doubted second (-2.5) is among the two most ground-like joints
    g = np.array([-8.0, 3.0, -2.5, -6.0, 9.0])
    assert ground_pivots(strength, g).tolist() == [False, True, True, False, True]
    # a joint of strength <= 0 takes part only by its own ground strength, and is not ranked
    assert ground_pivots(strength, np.array([-8.0, -2.0, -7.0, -6.0, -1.0])).tolist() == [False, True, False, False,
                                                                                          False]
    # below the floor the rule leaves them moving
    assert not ground_pivots(strength, np.array([-8.0, -3.5, -4.0, -6.0, -9.0])).any()
    # a figure's third pivot needs its own evidence
    assert ground_pivots(strength, np.array([1.0, 2.0, -1.0, -6.0, -9.0])).tolist() == [True, True, False, False,
                                                                                        False]
    assert ground_pivots(np.zeros(0), np.zeros(0)).shape == (0,)


def test_detections_report_the_ground_classification_in_their_json(drawn_set, make_four_bar):
    _, model = drawn_set
    rgb, truth = make_four_bar(np.random.default_rng(21), radius=5.0)
    det = detect(rgb, model)
    assert [item["ground"] for item in det.to_dict()["joints"]] == det.ground.tolist()
    m = greedy_match(det.xy, det.strength, truth.joints, tolerance(truth.joints))
    ok = m >= 0
    assert (det.ground[ok] == truth.ground[m[ok]]).mean() >= (
        (det.ground_strength[ok] > 0) == truth.ground[m[ok]]).mean()


def test_mean_shift_starts_from_the_strongest_maxima_only():
    """A heat map that is a field of maxima (a permissive model) keeps the strong ones and stays small."""
    from mechrec.vision.joints._detect import HeatMap, mean_shift_maxima

    rng = np.random.default_rng(3)
    n = 300
    hm = rng.uniform(0.0, 0.5, (n, n)).astype(np.float32)  # ~n*n/9 local maxima, all above the floor
    strong = [(40, 60), (150, 200), (250, 90)]
    for r, c in strong:
        hm[r, c] = 5.0
    ys = xs = np.arange(n) * 4.0 + 1.5
    heat = HeatMap(ys, xs, hm, np.zeros((n, n), int), np.array([4.0]))
    xy, strength, _ = mean_shift_maxima(heat, min_strength=-0.3, max_seeds=200)
    assert len(xy) <= 200
    top = xy[np.argsort(-strength)[:3]]
    want = np.array([(xs[c], ys[r]) for r, c in strong])
    assert all(np.hypot(*(want - p).T).min() < 8.0 for p in top)


def test_mean_shift_windows_give_the_all_pairs_modes():
    """The modes climbed on each mode's window of grid points are those of the plain
    all-pairs mean shift (every positive grid point against every mode)."""
    from scipy.ndimage import maximum_filter

    from mechrec.vision.joints._detect import HeatMap, mean_shift_maxima

    n, spacing = 60, 4.0
    ys = xs = np.arange(n) * spacing + 1.5
    gy, gx = np.meshgrid(ys, xs, indexing="ij")
    hm = np.full((n, n), -1.0)
    for (x, y), s in zip([(50.0, 60.0), (120.0, 70.0), (180.0, 200.0), (133.0, 77.0)], [3.0, 2.0, 4.0, 1.5],
                         strict=True):
        hm = np.maximum(hm, s * np.exp(-((gx - x) ** 2 + (gy - y) ** 2) / 60.0) - 0.5)
    hm = hm.astype(np.float32)
    level = np.zeros((n, n), int)
    level[:, n // 2:] = 1
    heat = HeatMap(ys, xs, hm, level, np.array([6.0, 9.0]))
    xy, _, _ = mean_shift_maxima(heat, min_strength=0.0)

    positive = hm > 0.0
    peaks = positive & (hm == maximum_filter(hm, size=3, mode="constant", cval=-10.0))
    py, px = np.nonzero(peaks)
    modes = np.column_stack([xs[px], ys[py]])
    band = np.maximum(heat.radius[level[py, px]], spacing * 1.01)
    qy, qx = np.nonzero(positive)
    points, weight = np.column_stack([xs[qx], ys[qy]]), hm[qy, qx].astype(float)
    for _ in range(50):
        near = ((modes[:, None, :] - points[None]) ** 2).sum(axis=-1) <= band[:, None] ** 2
        w = near * weight
        total = w.sum(axis=1)
        new = np.where(total[:, None] > 0, (w @ points) / np.maximum(total, 1e-12)[:, None], modes)
        moved, modes = np.abs(new - modes).max(), new
        if moved < 0.05:
            break
    assert len(xy) >= 3
    assert all(np.hypot(*(modes - p).T).min() < 1e-9 for p in xy)
