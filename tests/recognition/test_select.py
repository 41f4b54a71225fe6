"""The supported selection: a faint detection linked by ink to a probable joint takes the place of an isolated one."""

import numpy as np

from mechrec.recognition._select import SupportSettings, support, supported_selection

# four joints of a four-bar (0-1-2-3 linked in a loop), two letters of a label (4, 5), a faint pin (6)
# that closes the loop instead of 3 in the second case, and a faint mark midway on link 0-1 (7)
XY = np.array([[100, 100], [200, 100], [220, 200], [90, 210], [400, 50], [412, 50], [300, 300], [150, 100]], float)
RADIUS = np.full(len(XY), 6.0)


def _coverage(links):
    c = np.full((len(XY), len(XY)), 0.1)
    for i, j in links:
        c[i, j] = c[j, i] = 0.97
    np.fill_diagonal(c, 0.0)
    return c


def _select(keep, probability, links, max_joints):
    cov = _coverage(links)
    return supported_selection(np.asarray(keep), np.asarray(probability, float), XY, RADIUS,
                               lambda idx: cov[np.ix_(idx, idx)], max_joints=max_joints)


def test_a_linked_faint_pin_replaces_an_isolated_letter_when_the_selection_is_full():
    prob = [0.95, 0.9, 0.9, 0.8, 0.3, 0.2, 0.01, 0.001]
    links = [(0, 1), (1, 2), (2, 6), (6, 0)]
    got = _select([0, 1, 2, 3, 4, 5], prob, links, max_joints=6)
    assert 6 in got and 5 not in got  # the least probable isolated letter leaves
    assert 4 in got and 3 in got
    assert list(got) == sorted(got, key=lambda i: -prob[i])  # most probable first


def test_a_free_place_takes_the_linked_pin_without_removing_anything():
    prob = [0.95, 0.9, 0.9, 0.8, 0.3, 0.2, 0.01, 0.001]
    got = _select([0, 1, 2, 3, 4, 5], prob, [(0, 1), (1, 2), (2, 6)], max_joints=8)
    assert set(got) == {0, 1, 2, 3, 4, 5, 6}


def test_a_mark_midway_on_a_linked_segment_gets_no_support():
    prob = [0.95, 0.9, 0.9, 0.8, 0.3, 0.2, 0.001, 0.01]
    links = [(0, 1), (0, 7), (7, 1)]  # the mark lies on link 0-1 and so is covered to both ends
    s = support(XY, np.array(prob), RADIUS, _coverage(links))
    assert s[7] == 0.0 and s[0] > 0.9
    keep = np.array([0, 1, 2, 3, 4, 5])
    assert 7 not in _select(keep, prob, links, max_joints=8)


def test_nothing_linked_leaves_the_selection_as_it_is():
    prob = [0.95, 0.9, 0.9, 0.8, 0.3, 0.2, 0.01, 0.001]
    keep = np.array([0, 1, 2, 3, 4, 5])
    assert _select(keep, prob, [(0, 1), (1, 2)], max_joints=6) is keep
    # a reserve detection below the floor of probability is never considered
    assert 6 not in _select(keep, [0.95, 0.9, 0.9, 0.8, 0.3, 0.2, 0.001, 0.001], [(0, 6)], max_joints=8)
    # and the reserve is the next few by probability only: 7 comes after 6
    cov = _coverage([(0, 7)])
    for reserve, joins in ((1, False), (2, True)):
        got = supported_selection(keep, np.array([*prob[:7], 0.005], float), XY, RADIUS,
                                  lambda idx: cov[np.ix_(idx, idx)], max_joints=8,
                                  settings=SupportSettings(reserve=reserve))
        assert (7 in got) == joins


def test_on_a_real_plot_the_supported_selection_keeps_the_pin_the_probability_left_out():
    """``kh-fourbar-sim-000`` (a simulator plot): the detection on its joint 1 has probability
    0.01, below the selection's 0.04; an ink segment to a probable joint brings it back."""
    import json
    from pathlib import Path

    from mechrec.model import load_annotation, match_tolerance
    from mechrec.recognition._pipeline import RecognitionSettings, prepare
    from mechrec.vision import load_image

    real = Path(__file__).resolve().parents[2] / "data" / "real"
    ann = load_annotation(real / "kh-fourbar-sim-000.json")
    image = load_image(real / json.loads((real / "kh-fourbar-sim-000.json").read_text())["image"])
    truth, tol = ann.mechanism.positions, match_tolerance(ann.mechanism)
    found = {}
    for on in (False, True):
        xy = prepare(image, settings=RecognitionSettings(supported_selection=on)).xy
        found[on] = int((np.linalg.norm(xy[:, None] - truth[None], axis=-1).min(axis=0) <= tol).sum())
    assert found == {False: 3, True: 4}
