"""NSGA-II operators, sorting and determinism."""

import numpy as np
import pytest

from mechrec.evolve import (
    TABLE1,
    NSGA2Settings,
    Problem,
    bernoulli_mask,
    crowding_distance,
    nsga2,
    pareto_ranks,
    random_bits,
    survival_order,
    tournament,
    uniform_crossover,
    uniform_mutation,
)


def test_table1_settings():
    assert TABLE1.population_size(8) == 1600
    assert TABLE1.tournament_size(1600) == 80
    assert (TABLE1.generations, TABLE1.crossover_probability, TABLE1.mutation_probability) == (20, 0.9, 0.1)
    assert TABLE1.noise_sigma == 0.02
    with pytest.raises(ValueError):
        NSGA2Settings(mutation_probability=1.5)
    with pytest.raises(ValueError):
        NSGA2Settings(mutation="gaussian")


def test_crowding_distance_on_a_line():
    f = np.array([[0.0, 3.0], [1.0, 2.0], [2.0, 1.0], [3.0, 0.0]])
    ranks = pareto_ranks(f)
    assert ranks.tolist() == [0, 0, 0, 0]
    cd = crowding_distance(f, ranks)
    assert np.isinf(cd[[0, 3]]).all()
    assert cd[1:3] == pytest.approx([4 / 3, 4 / 3])


def test_survival_prefers_lower_fronts_then_crowding():
    f = np.array([[1.0, 1.0], [0.0, 2.0], [2.0, 0.0], [0.9, 0.9], [3.0, 3.0]])
    order, ranks, _ = survival_order(f)
    assert ranks.tolist() == [1, 0, 0, 0, 2]
    assert set(order[:3]) == {1, 2, 3} and order[3] == 0 and order[4] == 4


def test_tournament_winner_distribution_matches_brute_force():
    rng = np.random.default_rng(0)
    mu, k = 50, 5
    fast = tournament(mu, 200_000, k, rng)
    brute = rng.integers(0, mu, (200_000, k)).min(axis=1)
    assert fast.min() >= 0 and fast.max() < mu
    hist_fast = np.bincount(fast, minlength=mu) / len(fast)
    hist_brute = np.bincount(brute, minlength=mu) / len(brute)
    assert np.abs(hist_fast - hist_brute).max() < 0.01


def test_crossover_keeps_bits_of_the_parents():
    rng = np.random.default_rng(1)
    parents = rng.random((100, 30)) < 0.5
    kids = uniform_crossover(parents, 0.9, rng)
    a, b = parents[0::2], parents[1::2]
    ka, kb = kids[0::2], kids[1::2]
    assert ((ka == a) | (ka == b)).all() and ((ka ^ kb) == (a ^ b)).all()
    assert (uniform_crossover(parents, 0.0, rng) == parents).all()


@pytest.mark.parametrize(("mode", "rate"), [("redraw", 0.05), ("flip", 0.1)])
def test_mutation_rate(mode, rate):
    rng = np.random.default_rng(2)
    pop = np.zeros((2000, 50), bool)
    out = uniform_mutation(pop, 0.1, mode, rng)
    assert out.mean() == pytest.approx(rate, abs=0.005)


def test_bernoulli_mask_and_random_bits():
    rng = np.random.default_rng(4)
    assert not bernoulli_mask((30, 7), 0.0, rng).any() and bernoulli_mask((30, 7), 1.0, rng).all()
    for p in (0.001, 0.05, 0.5, 0.9):
        m = bernoulli_mask((400, 250), p, rng)
        assert m.shape == (400, 250) and m.mean() == pytest.approx(p, abs=4 * np.sqrt(p * (1 - p) / m.size))
    # columns and rows alike (no structure from the positions)
    m = bernoulli_mask((2000, 40), 0.1, rng)
    assert np.abs(m.mean(axis=0) - 0.1).max() < 0.03 and m.ravel()[-8000:].mean() == pytest.approx(0.1, abs=0.015)
    bits = random_bits((999, 13), rng)
    assert bits.dtype == bool and bits.shape == (999, 13) and bits.mean() == pytest.approx(0.5, abs=0.02)


def _problem(n=6, seed=0):
    rng = np.random.default_rng(seed)
    sc = rng.random((n, n))
    return Problem.from_detections(rng.random(n), (sc + sc.T) / 2, rng.uniform(0, 500, (n, 2)), d_min=20)


def test_same_seed_same_population():
    problem = _problem()
    a, b = nsga2(problem, rng=3), nsga2(problem, rng=3)
    assert (a.population == b.population).all() and (a.ranks == b.ranks).all()
    assert not (nsga2(problem, rng=4).population == a.population).all()
    assert a.population.shape == (1200, 6 + 15)


def test_population_improves_over_generations():
    problem = _problem()
    start = nsga2(problem, settings=NSGA2Settings(generations=0), rng=5)
    end = nsga2(problem, rng=5)
    assert end.satisfied.all(axis=1).mean() > start.satisfied.all(axis=1).mean()
