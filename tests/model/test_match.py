import numpy as np

from mechrec.model import Joint, Mechanism, assign_points, equals_truth, first_match, match_tolerance

TRUTH = Mechanism((Joint(0, 0, True), Joint(20, 60), Joint(110, 90), Joint(140, 0, True)), [(0, 1), (1, 2), (2, 3)])


def shifted(m, dx, order=None):
    order = list(range(m.n_joints)) if order is None else order
    inv = {old: new for new, old in enumerate(order)}
    joints = tuple(Joint(m.joints[o].x + dx, m.joints[o].y, m.joints[o].ground) for o in order)
    return Mechanism(joints, [tuple(inv[j] for j in b) for b in m.bodies])


def test_tolerance_rule():
    # Smallest truth distance is hypot(20, 60) = 63.2 -> 0.25 * 63.2 = 15.8 > 8 px.
    assert abs(match_tolerance(TRUTH) - 0.25 * (20**2 + 60**2) ** 0.5) < 1e-9


def test_equal_within_tolerance_and_any_order():
    assert equals_truth(shifted(TRUTH, 10.0, order=[2, 0, 3, 1]), TRUTH)
    assert not equals_truth(shifted(TRUTH, 20.0), TRUTH)


def test_wrong_edges_or_count_fail():
    wrong = Mechanism(TRUTH.joints, [(0, 1), (1, 2), (1, 3)])
    assert not equals_truth(wrong, TRUTH)
    extra = Mechanism(TRUTH.joints + (Joint(300, 300),), TRUTH.bodies + ((3, 4),))
    assert not equals_truth(extra, TRUTH)
    ternary = Mechanism(TRUTH.joints, [(0, 1, 2), (2, 3)])
    assert not equals_truth(ternary, TRUTH)


def test_first_match_rank():
    wrong = Mechanism(TRUTH.joints, [(0, 1), (1, 2), (1, 3)])
    assert first_match([wrong, shifted(TRUTH, 3.0)], TRUTH) == 2
    assert first_match([wrong], TRUTH) is None


def test_assign_points_pairs_each_point_with_its_nearest_free_target_and_marks_the_rest():
    mapping, dist = assign_points([[0, 0], [10, 0], [50, 50]], [[11, 0], [1, 0]])
    assert mapping.tolist() == [1, 0, -1]
    assert dist.tolist() == [1.0, 1.0, np.inf]
    assert assign_points(np.zeros((0, 2)), [[1, 1]])[0].shape == (0,)
    assert assign_points([[1, 1]], np.zeros((0, 2)))[0].tolist() == [-1]
