import numpy as np
import pytest

from mechrec.synth import STYLES, render_example
from mechrec.vision import _compiled, ink_gray
from mechrec.vision.links._connections import ConnectionSettings, connection_strengths, geodesic_times, line_coverage


def _rendered(topology, style, seed):
    image, ann = render_example(topology, style=style, rng=seed, width=800, height=600)
    return ink_gray(np.asarray(image, np.float32) / 255.0), ann


@pytest.mark.parametrize("style", STYLES)
def test_same_body_pairs_stronger_than_neighbour_pairs(style, neighbour_pairs):
    gray, ann = _rendered("watt-binary-ground", style, seed=4)
    m = ann.mechanism
    s = connection_strengths(gray, m.positions, np.ones(m.n_joints), ann.extra["pin_radius"])
    true = [s[i, j] for i, j in m.edges]
    false = [s[i, j] for i, j in neighbour_pairs(m)]
    assert np.median(true) > np.median(false) + 0.3
    assert np.mean(np.array(true)[:, None] > np.array(false)[None, :]) > 0.9


def test_strengths_symmetric_in_unit_interval_and_deterministic():
    gray, ann = _rendered("four-bar", "schematic", seed=1)
    xy = ann.mechanism.positions
    s1 = connection_strengths(gray, xy, np.ones(4), ann.extra["pin_radius"])
    s2 = connection_strengths(gray, xy, np.ones(4), ann.extra["pin_radius"])
    assert np.array_equal(s1, s2)
    assert np.allclose(s1, s1.T) and np.all(np.diag(s1) == 0)
    assert s1.min() >= 0 and s1.max() <= 1


def test_geodesic_time_on_blank_paper_is_one_and_on_a_line_zero():
    gray = np.ones((200, 300), np.float32)
    gray[100:103, 20:280] = 0.0  # a horizontal stroke
    xy = np.array([[30.0, 101.0], [270.0, 101.0], [150.0, 30.0]])
    tau = geodesic_times(gray, xy, np.zeros(3), 4.0)
    assert tau[0, 1] < 0.02  # along the stroke
    assert tau[0, 2] > 0.3  # the last 70 px across paper
    cov = line_coverage(gray, xy, np.zeros(3), 4.0)
    assert cov[0, 1] > 0.95 and cov[0, 2] < 0.4


def test_lightening_a_middle_joint_breaks_the_path_through_it():
    gray = np.ones((200, 400), np.float32)
    gray[99:102, 20:380] = 0.0
    xy = np.array([[30.0, 100.0], [200.0, 100.0], [370.0, 100.0]])
    weak = connection_strengths(gray, xy, np.array([1.0, 0.0, 1.0]), 4.0,
                                settings=ConnectionSettings(use_line=False))
    strong = connection_strengths(gray, xy, np.array([1.0, 1.0, 1.0]), 4.0,
                                  settings=ConnectionSettings(use_line=False))
    assert strong[0, 2] < weak[0, 2]


def test_min_pool_is_the_minimum_of_each_tile_the_last_ones_edge_padded():
    from mechrec.vision.links._connections import _min_pool

    rng = np.random.default_rng(2)
    gray = rng.random((23, 31)).astype(np.float32)
    for f in (1, 2, 3, 5):
        hh, ww = -(-23 // f) * f, -(-31 // f) * f
        pad = np.pad(gray, ((0, hh - 23), (0, ww - 31)), mode="edge")
        np.testing.assert_array_equal(_min_pool(gray, f), pad.reshape(hh // f, f, ww // f, f).min(axis=(1, 3)))


def test_the_rim_search_stops_early_with_each_rims_least_time_of_the_full_map():
    from skimage.graph import MCP_Geometric

    from mechrec.vision.links._connections import _RimSearch

    rng = np.random.default_rng(4)
    cost = rng.random((37, 52)).astype(np.float32) ** 3
    rims = [(np.array([5, 5, 6]), np.array([40, 41, 40])), (np.array([30, 31]), np.array([10, 10])),
            (np.array([20]), np.array([51]))]
    full, _ = MCP_Geometric(cost, fully_connected=True).find_costs([(2, 3)])
    search = _RimSearch(cost, fully_connected=True)
    search.rim_of = {}
    for k, (ys, xs) in enumerate(rims):
        for flat in (ys + xs * cost.shape[0]).tolist():
            search.rim_of.setdefault(flat, []).append(k)
    search.waiting = set(range(len(rims)))
    early, _ = search.find_costs([(2, 3)])
    for ys, xs in rims:
        assert np.min(early[ys, xs]) == np.min(full[ys, xs])
    assert np.isinf(early).any()  # it stopped before settling the whole map


@pytest.mark.skipif(not _compiled.available(), reason="Numba not installed")
@pytest.mark.parametrize("seed", range(6))
def test_the_compiled_rim_search_settles_the_same_costs_as_mcp_geometric(seed):
    """Every pixel it settles has MCP_Geometric's full-map cost bit for bit, each rim its least, and it stops early."""
    from skimage.graph import MCP_Geometric

    from mechrec.vision._compiled import rim_times

    rng = np.random.default_rng(seed)
    h, w = int(rng.integers(8, 60)), int(rng.integers(8, 60))
    cost = rng.random((h, w)) ** 3
    cost[rng.random((h, w)) < 0.2] = 0.0  # free discs: ties of cost 0
    if seed % 2:
        cost = np.round(cost * 4) / 4  # many equal path costs
    start = (int(rng.integers(h)), int(rng.integers(w)))
    rims = [(rng.integers(0, h, 3), rng.integers(0, w, 3)) for _ in range(3)] + [(np.zeros(0, int), np.zeros(0, int))]
    rims[1] = (np.r_[rims[1][0], rims[0][0][:1]], np.r_[rims[1][1], rims[0][1][:1]])  # a pixel on two rims
    full, _ = MCP_Geometric(cost, fully_connected=True).find_costs([start])
    early = rim_times(cost, start, rims)
    settled = np.isfinite(early)
    assert early[start] == 0.0
    np.testing.assert_array_equal(early[settled], full[settled])
    for ys, xs in rims[:3]:
        assert np.min(early[ys, xs]) == np.min(full[ys, xs])


@pytest.mark.skipif(not _compiled.available(), reason="Numba not installed")
def test_geodesic_times_compiled_and_in_skimage_are_the_same(monkeypatch):
    from mechrec.model import _compiled as model_compiled

    rng = np.random.default_rng(7)
    gray = np.ones((120, 160), np.float32)
    xy = rng.uniform(10, 150, size=(6, 2)) * [1, 0.75]
    for a, b in [(0, 1), (1, 2), (2, 3), (0, 4)]:  # strokes between some of them
        t = np.linspace(0, 1, 200)[:, None]
        line = (xy[a] + t * (xy[b] - xy[a])).round().astype(int)
        gray[line[:, 1], line[:, 0]] = 0.05
    gray += rng.normal(0, 0.05, gray.shape).astype(np.float32)
    strength = rng.random(6)
    compiled = geodesic_times(gray, xy, strength, 4.0)
    monkeypatch.setattr(model_compiled, "AVAILABLE", False)
    plain = geodesic_times(gray, xy, strength, 4.0)
    assert compiled.tobytes() == plain.tobytes()
    assert 0 < compiled[0, 1] < compiled[0, 2] <= 1  # a stroke is cheaper than paper: the test can tell them apart


def _scattered_marks(size=(600, 640)):
    """Ten marks spread to a page's corners, joined in pairs (0, 1), (2, 3), ... by short
    strokes that cross no other: searches that flood the page."""
    h, w = size
    gray = np.ones(size, np.float32)
    left = [(15, 15), (w - 135, 15), (15, h - 15), (w - 135, h - 15), (w // 2 - 60, h // 2)]
    xy = np.array([p for x, y in left for p in ((x, y), (x + 120, y))], float)
    for x, y in left:
        gray[y - 1 : y + 2, x : x + 121] = 0.0
    return gray, xy


def test_searches_over_the_area_limit_run_on_a_coarser_image_within_it(monkeypatch):
    from mechrec.vision.links import _connections

    gray, xy = _scattered_marks()
    covered = []
    plain_search = _connections._rim_times

    def counting(roi, start, rims):
        covered.append(roi.size)
        return plain_search(roi, start, rims)

    monkeypatch.setattr(_connections, "_rim_times", counting)
    full = geodesic_times(gray, xy, np.ones(len(xy)), 2.0, settings=ConnectionSettings(search_area=np.inf))
    full_area = sum(covered)
    covered.clear()
    limited = geodesic_times(gray, xy, np.ones(len(xy)), 2.0, settings=ConnectionSettings(search_area=full_area / 3))
    assert full_area > 1e6 and 0 < sum(covered) <= full_area / 3
    # the coarser image still tells the drawn strokes from paper
    drawn = np.zeros(limited.shape, bool)
    drawn[np.arange(0, len(xy), 2), np.arange(1, len(xy), 2)] = True
    upper = np.triu(np.ones(limited.shape, bool), 1)
    assert limited[drawn].max() < 0.1
    assert np.median(limited[upper & ~drawn]) > 0.3
    assert np.abs(limited - full).max() < 0.15


def test_the_area_limit_leaves_a_figure_within_it_unchanged():
    gray, ann = _rendered("four-bar", "schematic", seed=1)
    xy, r = ann.mechanism.positions, ann.extra["pin_radius"]
    def tau(limit=None):
        settings = ConnectionSettings() if limit is None else ConnectionSettings(search_area=limit)
        return geodesic_times(gray, xy, np.ones(4), r, settings=settings).tobytes()

    assert tau() == tau(np.inf)
    assert tau() != tau(2e4)


@pytest.mark.parametrize("limit", [0.0, -1.0, float("nan")])
def test_a_search_area_that_admits_no_search_is_refused(limit):
    with pytest.raises(ValueError, match="search_area"):
        ConnectionSettings(search_area=limit)
