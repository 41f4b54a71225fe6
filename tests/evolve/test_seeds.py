import numpy as np
import pytest

from mechrec.evolve import evidence_seeds, nsga2, recognize
from mechrec.evolve._objectives import Problem
from mechrec.experiments import DetectionParams, parameterized_detections
from mechrec.model import atlas, decode, encode, first_match

# Moderately hard detections: the paper's random start rarely reaches six- and
# eight-bars with Table 1's 20 generations.
MEDIUM = DetectionParams(0.9, -0.2, 0.1, 0.1, -0.4, 0.1, 0.1)
CLEAN = DetectionParams(0.9, -0.2, 0.1, 0.1, -0.4, 0.05, 0.05)


def test_seeds_are_thresholded_hypotheses():
    cs = np.array([[0, 0.9, 0.2, 0.1], [0.9, 0, 0.65, 0.1], [0.2, 0.65, 0, 0.45], [0.1, 0.1, 0.45, 0]])
    seeds = evidence_seeds(np.ones(4), cs, thresholds=(0.4, 0.5, 0.7))
    assert seeds.shape == (3, 4 + 6)
    assert (seeds[0] == encode([0, 1, 2, 3], [(0, 1), (1, 2), (2, 3)], 4)).all()
    assert (seeds[1] == encode([0, 1, 2], [(0, 1), (1, 2)], 4)).all()
    active, adj = decode(seeds[2], 4)
    assert active[0].tolist() == [True, True, False, False] and adj[0, 0, 1]


def test_leave_one_out_seeds_drop_each_joint_of_the_middle_hypothesis_with_its_edges():
    cs = np.array([[0, 0.9, 0.2, 0.1], [0.9, 0, 0.65, 0.1], [0.2, 0.65, 0, 0.45], [0.1, 0.1, 0.45, 0]])
    seeds = evidence_seeds(np.ones(4), cs, thresholds=(0.4, 0.5, 0.7), leave_one_out=True)
    # the middle threshold (0.5) is the chain 0-1-2; each of its three joints left out in turn
    assert seeds.shape == (3 + 3, 4 + 6)
    assert (seeds[3] == encode([1, 2], [(1, 2)], 4)).all()
    assert (seeds[4] == encode([0, 2], [], 4)).all()
    assert (seeds[5] == encode([0, 1], [(0, 1)], 4)).all()
    assert (seeds[:3] == evidence_seeds(np.ones(4), cs, thresholds=(0.4, 0.5, 0.7))).all()


def test_initial_genomes_enter_the_first_population():
    truth = atlas()["four-bar"].mechanism(rng=0)
    det = parameterized_detections(truth, MEDIUM, rng=0)
    problem = Problem.from_detections(det.joint_strength, det.connection_strength, det.positions, d_min=20)
    with pytest.raises(ValueError, match="length"):
        nsga2(problem, rng=0, initial=np.zeros((1, 3), bool))
    seeds = evidence_seeds(det.joint_strength, det.connection_strength)
    a = nsga2(problem, rng=1, initial=seeds)
    b = nsga2(problem, rng=1, initial=seeds)
    assert np.array_equal(a.population, b.population)


# On the Watt six-bar the random start does about as well (over 12 seeds: 10-11/12 seeded,
# 8-10/12 random, depending on the random stream and the last bit of the objectives), so only the
# eight-bar (12/12 seeded, 1-2/12 random) is asserted to beat it.
@pytest.mark.parametrize(("name", "params", "beats_random"),
                         [("watt-ternary-ground", MEDIUM, False), ("eight-bar-01", CLEAN, True)])
def test_seeding_finds_mechanisms_the_random_start_misses(name, params, beats_random):
    truth = atlas()[name].mechanism(rng=0)
    hits = {False: 0, True: 0}
    for s in range(4):
        det = parameterized_detections(truth, params, rng=s)
        for seeded in (False, True):
            cands = recognize(det.joint_strength, det.connection_strength, det.positions, d_min=20, rng=s,
                              seed_population=seeded)
            hits[seeded] += first_match([c.mechanism for c in cands], truth) is not None
    assert hits[True] >= 3
    assert hits[True] > hits[False] or not beats_random


def test_a_genome_spanning_groups_is_cut_down_to_each_group_it_touches():
    from mechrec.evolve._recognize import component_restrictions

    labels = np.array([0, 0, 0, 0, 1, 1, 1, 1, 2])
    four_bar = [(0, 1), (1, 2), (2, 3)]
    other = [(4, 5), (5, 6), (6, 7)]
    spanning = encode(range(8), four_bar + [(3, 4)] + other, 9)
    cut = component_restrictions(np.vstack([spanning, encode([0, 1, 2, 3], four_bar, 9)]), labels)
    # only the genome that spans two groups is cut; the false edge 3-4 goes with it
    assert cut.shape == (2, spanning.shape[0])
    assert (cut[0] == encode([0, 1, 2, 3], four_bar, 9)).all()
    assert (cut[1] == encode([4, 5, 6, 7], other, 9)).all()
    # a group with fewer than four of the genome's joints is not proposed
    small = encode([0, 1, 2, 3, 8], four_bar + [(3, 8)], 9)
    assert (component_restrictions(small[None], labels) == encode([0, 1, 2, 3], four_bar, 9)).all()


def test_recognize_with_groups_finds_the_mechanism_beside_a_linked_fragment():
    # a four-bar, and three strong detections of another figure's fragment far from it
    truth = atlas()["four-bar"].mechanism(rng=0)
    det = parameterized_detections(truth, CLEAN, rng=0)
    n = len(det.positions)
    js = np.concatenate([det.joint_strength, [1.0, 1.0, 1.0]])
    cs = np.zeros((n + 3, n + 3))
    cs[:n, :n] = det.connection_strength
    for i, j in [(n, n + 1), (n + 1, n + 2)]:
        cs[i, j] = cs[j, i] = 0.95
    pos = np.vstack([det.positions, det.positions.max(axis=0) + [[400, 0], [450, 40], [500, 0]]])
    labels = np.array([0] * n + [1] * 3)
    runs = [recognize(js, cs, pos, d_min=5, components=labels, rng=s) for s in range(3)]
    assert runs[0] == recognize(js, cs, pos, d_min=5, components=labels, rng=0)  # deterministic
    assert all(first_match([c.mechanism for c in cands], truth) is not None for cands in runs)


def test_the_archive_brings_back_a_feasible_hypothesis_the_final_population_lost():
    from mechrec.evolve._objectives import constraints
    from mechrec.evolve._recognize import optimise

    truth = atlas()["stephenson-ternary-ground"].mechanism(rng=0)
    det = parameterized_detections(truth, MEDIUM, rng=0)
    problem = Problem.from_detections(det.joint_strength, det.connection_strength, det.positions, d_min=5)
    plain, _ = optimise(problem, rng=0)
    seen = []
    optimise(problem, rng=0, archive_scorer=lambda g: seen.append(g) or np.zeros(len(g)), archive_size=1)
    seen = seen[0]
    assert constraints(seen, problem).all()  # every genome the runs evaluated and found feasible
    in_plain = (seen[:, None, :] == plain[None, :, :]).all(axis=2).any(axis=1)
    assert in_plain.sum() == len(plain) and (~in_plain).sum() > len(plain)  # most were lost on the way
    target = seen[np.flatnonzero(~in_plain)[0]]
    got, _ = optimise(problem, rng=0, archive_scorer=lambda g: (g == target).all(axis=1).astype(float),
                      archive_size=1)
    assert len(got) == len(plain) + 1 and (got == target).all(axis=1).any()
    assert all((got == g).all(axis=1).any() for g in plain)  # nothing the runs kept is dropped

