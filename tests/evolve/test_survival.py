"""The lazy survival step (distinct genomes, truncated fronts) equals sorting everything."""

import numpy as np
import pytest

from mechrec.evolve import Problem, constraints, survival_order
from mechrec.evolve._nsga2 import ConstraintMemo, distinct_rows, packed_genomes
from mechrec.evolve._sorting import PEEL_FRONTS, select_best, truncated_ranks


def _objectives_with_duplicates(rng, p, distinct):
    """Integer-valued objectives (many ties and equal rows), as in a converged population."""
    f = rng.integers(0, 6, size=(distinct, 5)).astype(float)
    return f, rng.permutation(np.r_[np.arange(distinct), rng.integers(0, distinct, size=p - distinct)])


@pytest.mark.parametrize("seed", range(6))
def test_select_best_equals_full_survival_order(seed):
    rng = np.random.default_rng(seed)
    f, inverse = _objectives_with_duplicates(rng, 400, 150)
    order, ranks, _ = survival_order(f[inverse])
    for n_best in (1, 37, 200, 400):
        best, best_ranks = select_best(f, n_best, inverse=inverse)
        assert best.tolist() == order[:n_best].tolist()
        assert best_ranks.tolist() == ranks[order[:n_best]].tolist()
    best, _ = select_best(f[inverse], 200)
    assert best.tolist() == order[:200].tolist()


def test_truncated_ranks_are_exact_where_needed():
    rng = np.random.default_rng(7)
    f = rng.random((300, 3))
    full = survival_order(f)[1]
    for n_best in (5, 60, 300):
        cut = np.sort(full)[n_best - 1]
        ranks = truncated_ranks(f, n_best)
        exact = full <= cut
        assert (ranks[exact] == full[exact]).all()
        assert (ranks[~exact] == cut + 1).all() or cut + 1 > PEEL_FRONTS
        assert (ranks[~exact] > cut).all()


def test_distinct_rows_are_exact_even_on_a_hash_collision():
    rng = np.random.default_rng(0)
    canon = rng.random((500, 130)) < 0.5
    canon[250:] = canon[:250]
    words = packed_genomes(canon)
    first, inverse, keys = distinct_rows(words)
    # first occurrences: the carried constraints rely on it
    assert keys is not None and sorted(first.tolist()) == list(range(250))
    assert np.array_equal(words[first][inverse], words)
    # two different rows whose hashes collide: words (a, 0) and (0, b) with a * m0 == b * m1 mod 2**64
    from mechrec.evolve._nsga2 import _MIX

    a = np.uint64(3)
    b = np.uint64((int(a) * int(_MIX[0]) * pow(int(_MIX[1]), -1, 2**64)) % 2**64)
    clash = np.array([[a, 0], [0, b], [a, 0]], dtype=np.uint64)
    hashed = (clash * _MIX[:2]).sum(axis=1, dtype=np.uint64)
    assert hashed[0] == hashed[1]
    first, inverse, keys = distinct_rows(clash)
    assert keys is None and sorted(first.tolist()) == [0, 1]
    assert inverse.tolist() == [inverse[0], inverse[1], inverse[0]]
    assert inverse[0] != inverse[1]


def _random_problem(n, rng, ground=None):
    """Random strengths for ``n`` detections at random positions; pairs closer than 60 px are close."""
    rows, cols = np.triu_indices(n, 1)
    pos = rng.uniform(0, 400, size=(n, 2))
    close = np.hypot(*(pos[rows] - pos[cols]).T) < 60
    return Problem(rng.random(n), rng.random(len(rows)), close, ground=ground)


def test_constraint_memo_matches_direct_constraints():
    from mechrec.evolve import masked_edges

    rng = np.random.default_rng(3)
    n = 7
    rows, _ = np.triu_indices(n, 1)
    problem = _random_problem(n, rng)
    memo = ConstraintMemo(problem)
    pops = []
    for _ in range(3):
        pop = rng.random((300, n + len(rows))) < 0.5
        pop[150:] = pop[:150]
        if pops:
            pop[:20] = pops[-1][:20]  # genomes of the previous call are looked up, not stored again
        pops.append(pop)
        assert np.array_equal(memo(pop), constraints(pop, problem))
    canon = np.concatenate(masked_edges(np.concatenate(pops), n), axis=1)
    assert len(memo) == len(np.unique(canon, axis=0))  # every distinct genome stored once
    assert 1 <= len(memo.chunks) < 3 and all((keys[1:] >= keys[:-1]).all() for keys, _, _ in memo.chunks)


def test_carried_constraints_are_those_of_the_survivors():
    """Survivors carry their constraints; offspring copies of them are not recomputed, yet all are exact."""
    from mechrec.evolve import NSGA2Settings, nsga2

    n = 7
    problem = _random_problem(n, np.random.default_rng(3), ground=np.arange(n) == 2)
    for generations in (0, 1, 6):
        result = nsga2(problem, settings=NSGA2Settings(population_factor=30, generations=generations), rng=1)
        assert np.array_equal(result.satisfied, constraints(result.population, problem))


@pytest.mark.parametrize("n", [5, 12, 16])
def test_bodies_of_dense_and_sparse_graphs_match_networkx(n):
    import networkx as nx

    from mechrec.model._genome import edge_bodies

    rng = np.random.default_rng(n)
    rows, cols = np.triu_indices(n, 1)
    edges = rng.random((60, len(rows))) < rng.uniform(0.1, 0.95, size=(60, 1))
    bodies = edge_bodies(edges, n)
    for p in range(len(edges)):
        g = nx.Graph(list(zip(rows[edges[p]], cols[edges[p]], strict=True)))
        cliques = [c for c in nx.find_cliques(g) if len(c) >= 2]
        counts = np.bincount(np.concatenate(cliques), minlength=n) if cliques else np.zeros(n)
        assert bodies.n_bodies[p] == len(cliques)
        assert bodies.counts[p].tolist() == counts.tolist()


def _plain_nsga2(problem, settings, seed):
    """The textbook loop on the same random stream: every genome evaluated, everyone sorted, no shortcuts."""
    from mechrec.evolve import (
        constraints,
        minimisation_form,
        strength_objectives,
        tournament,
        uniform_crossover,
        uniform_mutation,
    )

    rng = np.random.default_rng(seed)
    mu = settings.population_size(problem.n)
    pop = rng.random((mu, problem.length)) < settings.init_probability

    def survive(merged):
        sj = problem.joint_strength + rng.normal(0.0, settings.noise_sigma, problem.joint_strength.shape)
        sc = problem.connection_strength + rng.normal(0.0, settings.noise_sigma, problem.connection_strength.shape)
        sat = constraints(merged, problem)
        f = np.c_[strength_objectives(merged, sj, sc), sat.mean(axis=1)]
        order, ranks, _ = survival_order(minimisation_form(f))
        return merged[order[:mu]], sat[order[:mu]], ranks[order[:mu]]

    current, sat, ranks = survive(pop)
    for _ in range(settings.generations):
        parents = current[tournament(mu, mu, settings.tournament_size(mu), rng)]
        children = uniform_crossover(parents, settings.crossover_probability, rng)
        children = uniform_mutation(children, settings.mutation_probability, settings.mutation, rng)
        current, sat, ranks = survive(np.concatenate([current, children]))
    return current, sat, ranks


@pytest.mark.parametrize(("n", "seed"), [(5, 0), (6, 1), (8, 2), (11, 3)])
def test_nsga2_equals_the_plain_loop_bit_for_bit(n, seed):
    """Distinct genomes, carried constraints, lazy fronts and the clique search change nothing."""
    from mechrec.evolve import NSGA2Settings, nsga2

    rng = np.random.default_rng(seed)
    sc = rng.random((n, n))
    problem = Problem.from_detections(rng.random(n), (sc + sc.T) / 2, rng.uniform(0, 300, (n, 2)), d_min=40,
                                      ground=(np.arange(n) % 3 == 0) if seed % 2 else None)
    settings = NSGA2Settings(population_factor=40, generations=8)
    result = nsga2(problem, settings=settings, rng=seed)
    pop, sat, ranks = _plain_nsga2(problem, settings, seed)
    assert np.array_equal(result.population, pop)
    assert np.array_equal(result.satisfied, sat)
    assert np.array_equal(result.ranks, ranks)


def _textbook_crowding(f, ranks):
    """Deb et al.'s crowding distance front by front, a stable sort per objective, written out plainly."""
    out = np.zeros(len(f))
    for r in np.unique(ranks):
        idx = np.flatnonzero(ranks == r)
        if len(idx) == 1:
            out[idx] = np.inf
            continue
        for k in range(f.shape[1]):
            order = idx[np.argsort(f[idx, k], kind="stable")]
            span = f[order[-1], k] - f[order[0], k]
            if span > 0:
                out[order[0]] += np.inf
                out[order[-1]] += np.inf
                out[order[1:-1]] += (f[order[2:], k] - f[order[:-2], k]) / span
    return out


@pytest.mark.parametrize("seed", range(4))
def test_crowding_equals_the_textbook_on_ties_fronts_and_copies(seed):
    from mechrec.evolve._sorting import crowding_distance, crowding_of_copies

    rng = np.random.default_rng(seed)
    for _ in range(200):
        r, m = int(rng.integers(1, 30)), int(rng.integers(1, 6))
        f = rng.integers(0, int(rng.integers(1, 5)), size=(r, m)) * 0.37 if rng.random() < 0.7 else rng.random((r, m))
        row_ranks = rng.integers(0, int(rng.integers(1, 4)), r)
        rows = rng.permutation(np.r_[np.arange(r), rng.integers(0, r, int(rng.integers(0, 3 * r + 1)))])
        expected = _textbook_crowding(f[rows], row_ranks[rows])
        assert np.allclose(crowding_distance(f[rows], row_ranks[rows]), expected)
        # bit for bit among the engine's own: all points, rows with their codes, copies of rows
        plain = crowding_distance(f[rows], row_ranks[rows])
        assert np.array_equal(crowding_distance(f, row_ranks[rows], rows=rows), plain)
        assert np.array_equal(crowding_of_copies(f, row_ranks, rows), plain)


def test_distinct_words_with_and_without_room_for_the_index_match_numpy():
    from mechrec.evolve._nsga2 import _distinct_words

    rng = np.random.default_rng(2)
    for high in (2**36, 2**63):  # room in the high bits for the row index, and none
        base = rng.integers(0, high, 300, dtype=np.uint64)
        words = base[rng.integers(0, 300, 1000)]
        first, inverse, keys = _distinct_words(words)
        k, f, i = np.unique(words, return_index=True, return_inverse=True)
        assert np.array_equal(keys, k) and np.array_equal(first, f) and np.array_equal(inverse, i.ravel())


@pytest.mark.parametrize("seed", range(4))
def test_distinct_keys_equal_np_unique(seed):
    from mechrec.evolve._nsga2 import _distinct_keys

    rng = np.random.default_rng(seed)
    for p, distinct in ((0, 1), (1, 1), (50, 3), (2000, 1500), (3000, 20)):
        pool = rng.integers(0, 2**64, distinct, dtype=np.uint64, endpoint=False)
        keys = pool[rng.integers(0, distinct, p)]
        unique, first, inverse = np.unique(keys, return_index=True, return_inverse=True)
        got = _distinct_keys(keys)
        for a, b in zip(got, (first, inverse.ravel(), unique), strict=True):
            np.testing.assert_array_equal(a, b)
            assert a.dtype == b.dtype
