"""Objectives f1..f5 (paper §3.2.2) on hand-computed genomes, and agreement with the model."""

import numpy as np
import pytest

from mechrec.evolve import Problem, constraints, minimisation_form, objectives
from mechrec.model import CONSTRAINTS, atlas, encode, feasibility, to_mechanism


def _three():
    sj = np.array([0.9, 0.5, 0.2])
    sc = np.zeros((3, 3))
    sc[0, 1], sc[0, 2], sc[1, 2] = 0.8, 0.6, 0.1
    sc += sc.T
    pos = np.array([[0.0, 0.0], [10.0, 0.0], [100.0, 0.0]])
    return Problem.from_detections(sj, sc, pos, d_min=20.0)


def test_hand_computed_three_joints():
    problem = _three()
    # joints 0, 1 active; edges (0,1) and (0,2) set, but (0,2) is masked by joint 2.
    g = encode([0, 1], [(0, 1), (0, 2)], 3)
    f = objectives(g, problem)[0]
    assert f[:4] == pytest.approx([0.7, 0.8, 0.2, (0.6 + 0.1) / 2])
    # one body {0,1}: M = 3*(2-1) - 2*2 = -1; connected; 2 bodies < 4; joints 10 px < 20 px apart
    assert constraints(g[None], problem)[0].tolist() == [False, True, False, False]
    assert f[4] == 0.25


def test_empty_means_are_the_least_strength():
    problem = _three()
    f = objectives(np.zeros(6, bool), problem)[0]
    assert f[0] == 0.2 and f[1] == 0.1  # nothing used: the worst possible f1, f2
    assert f[2] == pytest.approx(1.6 / 3) and f[3] == pytest.approx(0.5)
    full = objectives(encode([0, 1, 2], [(0, 1), (0, 2), (1, 2)], 3), problem)[0]
    assert full[2] == 0.2 and full[3] == 0.1  # nothing unused: the best possible f3, f4


def test_unused_connections_include_pairs_of_inactive_joints():
    problem = _three()
    g = encode([0, 2], [(0, 2)], 3)
    f = objectives(g, problem)[0]
    assert f[1] == pytest.approx(0.6)
    assert f[3] == pytest.approx((0.8 + 0.1) / 2)


def test_minimisation_form_signs():
    f = np.array([[0.1, 0.2, 0.3, 0.4, 0.5]])
    assert minimisation_form(f).tolist() == [[-0.1, -0.2, 0.3, 0.4, -0.5]]


def test_true_four_bar_is_feasible():
    truth = atlas()["four-bar"].mechanism(rng=0)
    n = truth.n_joints
    problem = Problem.from_detections(np.ones(n), np.ones((n, n)), truth.positions, d_min=20)
    g = encode(range(n), truth.edges, n)
    assert constraints(g[None], problem).all()
    assert objectives(g, problem)[0, 4] == 1.0


@pytest.mark.parametrize("n", [4, 7])
def test_constraints_agree_with_model_feasibility(n):
    rng = np.random.default_rng(n)
    pos = rng.uniform(0, 200, (n, 2))
    problem = Problem.from_detections(np.zeros(n), np.zeros((n, n)), pos, d_min=40.0)
    pop = rng.random((300, n + n * (n - 1) // 2)) < rng.uniform(0.3, 0.9, (300, 1))
    got = constraints(pop, problem)
    for g, row in zip(pop, got, strict=True):
        mech, _ = to_mechanism(g, pos)
        want = feasibility(mech, d_min=40.0)
        assert row.tolist() == [want[c] for c in CONSTRAINTS]


def test_problem_rejects_bad_shapes():
    with pytest.raises(ValueError, match="symmetric"):
        Problem.from_detections(np.ones(3), np.triu(np.ones((3, 3))), np.zeros((3, 2)), d_min=1)
    with pytest.raises(ValueError, match="expected"):
        Problem.from_detections(np.ones(3), np.ones((2, 2)), np.zeros((3, 2)), d_min=1)


def test_used_means_of_bool_masks_equal_those_of_float_masks():
    """The bool mask summed as bytes gives, bit for bit, the sums einsum gives of the bool (and the float) mask."""
    from mechrec.evolve._objectives import _used_and_unused

    rng = np.random.default_rng(5)
    for _ in range(60):
        n, p = int(rng.integers(1, 200)), int(rng.integers(1, 3000))
        wide = rng.random((p, n + 7)) < rng.random()
        mask = wide[:, 3:3 + n]  # a strided view, as the genomes' parts are
        values = rng.normal(0.5, rng.random(), n)
        got = _used_and_unused(mask, values)
        used_sum = np.einsum("ij,j->i", mask, values)
        assert np.einsum("ij,j->i", mask.view(np.uint8), values).tobytes() == used_sum.tobytes()
        assert np.einsum("ij,j->i", mask.astype(float), values).tobytes() == used_sum.tobytes()
        used = np.count_nonzero(mask, axis=1)
        expected = np.where(used > 0, used_sum / np.maximum(used, 1), values.min())
        assert got[0].tobytes() == expected.tobytes()
