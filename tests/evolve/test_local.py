"""Local search on the ranking's score (mechrec.evolve._local)."""

import numpy as np

from mechrec.evolve import Problem, canonical
from mechrec.evolve._local import climb, neighbours
from mechrec.evolve._objectives import constraints
from mechrec.model import atlas, encode, genome_length


def _as_set(genomes):
    return {g.tobytes() for g in np.asarray(genomes, bool)}


def test_neighbours_are_the_documented_moves_and_canonical():
    n = 6  # a four-bar 0-1-2-3 and two unused detections 4, 5
    g = encode(range(4), [(0, 1), (1, 2), (2, 3)], n)
    nb = neighbours(g, n)
    assert nb.shape[1] == genome_length(n)
    assert (canonical(nb, n) == nb).all()  # no edge to an unused detection
    assert not (nb == g).all(axis=1).any()
    got = _as_set(nb)
    expected = {
        "join 0-2": encode(range(4), [(0, 1), (1, 2), (2, 3), (0, 2)], n),
        "part 1-2": encode(range(4), [(0, 1), (2, 3)], n),
        "move 1-2 to 0-3": encode(range(4), [(0, 1), (2, 3), (0, 3)], n),
        "replace 1 by 4": encode([0, 2, 3, 4], [(0, 4), (4, 2), (2, 3)], n),
        "drop 3": encode(range(3), [(0, 1), (1, 2)], n),
        "drop 3, join 0-2": encode(range(3), [(0, 1), (1, 2), (0, 2)], n),
        "split 1-2 by 5 joining 3": encode([0, 1, 2, 3, 5], [(0, 1), (1, 5), (5, 2), (5, 3), (2, 3)], n),
    }
    for move, h in expected.items():
        assert h.tobytes() in got, move


def _problem(mech, extra=1):
    pos = np.vstack([mech.positions, [[700.0, 590.0]] * extra])
    n = len(pos)
    conn = np.full((n, n), 0.5)
    return Problem.from_detections(np.full(n, 0.5), conn, pos, d_min=1.0,
                                   ground=np.r_[mech.ground_mask(), np.zeros(extra, bool)])


def test_every_feasible_neighbour_of_the_truth_climbs_back_to_it():
    truth = atlas()["stephenson-ternary-ground"].mechanism(rng=0)
    problem = _problem(truth)
    n = problem.n
    target = encode(range(truth.n_joints), truth.edges, n)

    def scorer(genomes):  # closer to the truth is better
        return -np.count_nonzero(np.asarray(genomes, bool) != target, axis=1).astype(float)

    nb = neighbours(target, n)
    # the moves that keep the number of joints (a flip, a moved edge, a replaced joint) undo themselves
    starts = nb[constraints(nb, problem).all(axis=1) & (nb[:, :n].sum(axis=1) == truth.n_joints)]
    assert len(starts) >= 3
    for s in starts:
        met = climb(s[None], problem, scorer)
        assert len(met) and (met[-1] == target).all()
        assert constraints(met, problem).all()  # only feasible hypotheses are met


def test_a_climb_stops_where_no_neighbour_scores_higher_and_is_deterministic():
    truth = atlas()["watt-binary-ground"].mechanism(rng=0)
    problem = _problem(truth, extra=2)
    start = encode(range(truth.n_joints), truth.edges, problem.n)
    weights = np.random.default_rng(0).normal(size=problem.length)

    def scorer(genomes):
        return np.asarray(genomes, float) @ weights

    a = climb(start[None], problem, scorer)
    b = climb(start[None], problem, scorer)
    assert (a == b).all()
    assert len(a)  # the start is no local best for these weights: the climb is exercised
    last = a[-1]
    nb = neighbours(last, problem.n)
    nb = nb[constraints(nb, problem).all(axis=1)]
    assert not len(nb) or scorer(nb).max() <= scorer(last[None])[0] + 1e-9
    assert np.all(np.diff(scorer(a)) > 0)  # each step better than the last
    assert len(climb(start[None], problem, scorer, max_steps=0)) == 0
