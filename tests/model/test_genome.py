import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mechrec.model import (
    Joint,
    Mechanism,
    atlas,
    bodies_from_edges,
    decode,
    edge_pairs,
    encode,
    genome_length,
    kutzbach,
    n_from_length,
    population_bodies,
    population_kutzbach,
    to_mechanism,
)


def test_layout_is_row_major_upper_triangle():
    rows, cols = edge_pairs(4)
    assert list(zip(rows.tolist(), cols.tolist(), strict=True)) == [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)]
    g = encode([0, 1, 3], [(1, 3), (0, 1)], 4)
    assert g.tolist() == [True, True, False, True] + [True, False, False, False, True, False]
    assert genome_length(8) == 8 + 28 and n_from_length(36) == 8
    with pytest.raises(ValueError):
        n_from_length(7)


def test_decode_masks_edges_of_inactive_joints():
    g = encode([0, 1], [(0, 1), (1, 2), (0, 2)], 3)  # joint 2 off, its edges kept in the genome
    active, adj = decode(g)
    assert active[0].tolist() == [True, True, False]
    assert adj[0].astype(int).tolist() == [[0, 1, 0], [1, 0, 0], [0, 0, 0]]
    assert g[3:].tolist() == [True, True, True]  # masking is for evaluation only


@st.composite
def hypotheses(draw):
    n = draw(st.integers(2, 9))
    active = draw(st.sets(st.integers(0, n - 1)))
    pairs = [(a, b) for a in range(n) for b in range(a + 1, n)]
    edges = draw(st.sets(st.sampled_from(pairs))) if pairs else set()
    return n, sorted(active), sorted(edges)


@given(hypotheses())
@settings(max_examples=200, deadline=None)
def test_encode_decode_round_trip(h):
    n, active, edges = h
    g = encode(active, edges, n)
    act, adj = decode(g)
    assert np.flatnonzero(act[0]).tolist() == active
    r, c = np.nonzero(np.triu(adj[0], 1))
    kept = [(a, b) for a, b in edges if a in active and b in active]
    assert list(zip(r.tolist(), c.tolist(), strict=True)) == kept
    # Re-encoding the unmasked bits gives back the very same genome.
    rows, cols = edge_pairs(n)
    all_edges = [(int(a), int(b)) for a, b, bit in zip(rows, cols, g[n:], strict=True) if bit]
    assert np.array_equal(encode(np.flatnonzero(g[:n]), all_edges, n), g)


def _reference_counts(adj):
    n = adj.shape[0]
    bodies = bodies_from_edges(zip(*np.nonzero(np.triu(adj, 1)), strict=True), n)
    counts = np.zeros(n, int)
    for b in bodies:
        counts[list(b)] += 1
    return len(bodies), counts


def test_population_bodies_match_networkx_on_random_population():
    rng = np.random.default_rng(0)
    n = 9
    pop = rng.random((300, genome_length(n))) < rng.uniform(0.1, 0.9, size=(300, 1))
    _active, adj = decode(pop, n)
    pb = population_bodies(adj)
    for p in range(len(pop)):
        nb, counts = _reference_counts(adj[p])
        assert pb.n_bodies[p] == nb
        assert pb.counts[p].tolist() == counts.tolist()


def test_population_kutzbach_matches_scalar_kutzbach():
    rng = np.random.default_rng(1)
    n = 8
    pos = rng.uniform(0, 500, size=(n, 2))
    pop = rng.random((200, genome_length(n))) < 0.4
    active, adj = decode(pop, n)
    m = population_kutzbach(active, population_bodies(adj))
    for p in range(len(pop)):
        mech, _ = to_mechanism(pop[p], pos)
        if mech.bodies:
            assert m[p] == kutzbach(mech), p


@pytest.mark.parametrize("name", ["four-bar", "watt-ternary-ground", "stephenson-bridge-ground", "eight-bar-07"])
def test_true_genome_of_atlas_mechanism_has_mobility_one(name):
    truth = atlas()[name].mechanism(rng=2)
    n_false = 3
    n = truth.n_joints + n_false
    g = encode(range(truth.n_joints), truth.edges, n)
    active, adj = decode(g[None], n)
    assert population_kutzbach(active, population_bodies(adj))[0] == 1
    pos = np.vstack([truth.positions, [[900, 900], [950, 900], [900, 950]]])
    mech, idx = to_mechanism(g, pos)
    assert idx.tolist() == list(range(truth.n_joints))
    assert mech.bodies == truth.bodies


def test_to_mechanism_keeps_ground_flags_and_positions():
    pos = np.array([[0, 0], [10, 40], [70, 50], [90, 0], [300, 300]], float)
    g = encode([0, 1, 2, 3], [(0, 1), (1, 2), (2, 3), (3, 4)], 5)
    mech, idx = to_mechanism(g, pos, ground=[True, False, False, False, True])
    assert idx.tolist() == [0, 1, 2, 3]
    assert mech.joints[0] == Joint(0.0, 0.0, True)
    assert mech.bodies == ((0, 1), (1, 2), (2, 3))
    assert isinstance(mech, Mechanism)


def test_to_mechanism_finds_the_bodies_networkx_finds():
    """Its cliques come from edge_bodies; they are bodies_from_edges' (networkx) on random genomes."""
    from mechrec.model import bodies_from_edges

    rng = np.random.default_rng(8)
    for trial in range(200):
        n = int(rng.integers(2, 13))
        g = rng.random(genome_length(n)) < (0.3 + 0.5 * (trial % 3) / 2)
        mech, idx = to_mechanism(g, rng.uniform(0, 500, size=(n, 2)))
        _, adj = decode(g[None], n)
        sub = adj[0][np.ix_(idx, idx)]
        r, c = np.nonzero(np.triu(sub, 1))
        assert mech.bodies == bodies_from_edges(zip(r, c, strict=True), len(idx))
