"""The genome of a hypothesis over N detections (paper §3.2.1, Figure 3).

A genome is N joint bits followed by N(N-1)/2 edge bits, the upper triangle of the
adjacency matrix in row-major order: (0,1), (0,2), ..., (0,N-1), (1,2), ...
Edge bits are masked by the joint bits for evaluation only; crossover and mutation
act on the unmasked bits (design.md).

Everything here is vectorised over a population: a ``(pop, L)`` boolean array in,
per-individual arrays out. Maximal cliques (the bodies) are enumerated for the
whole population at once on flat arrays of bit masks, so the cost grows with the
number of cliques, not with ``pop`` Python iterations.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from mechrec.model._mechanism import Joint, Mechanism, bodies_from_edges


def genome_length(n: int) -> int:
    """L = N + N(N-1)/2."""
    return n + n * (n - 1) // 2


@lru_cache(maxsize=64)
def edge_pairs(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Row and column of each edge bit (``np.triu_indices(n, 1)``, row-major)."""
    iu = np.triu_indices(n, 1)
    iu[0].setflags(write=False)
    iu[1].setflags(write=False)
    return iu


def n_from_length(length: int) -> int:
    """Invert :func:`genome_length`; raises ValueError when no N fits."""
    n = round((-1 + np.sqrt(1 + 8 * length)) / 2)
    if genome_length(n) != length:
        raise ValueError(f"no number of joints gives a genome of length {length}")
    return n


def encode(active, edges, n: int) -> np.ndarray:
    """One genome from active joint indices and edges ``(i, j)``."""
    g = np.zeros(genome_length(n), dtype=bool)
    g[list(active)] = True
    rows, cols = edge_pairs(n)
    index = {(int(a), int(b)): n + k for k, (a, b) in enumerate(zip(rows, cols, strict=True))}
    for a, b in edges:
        a, b = sorted((int(a), int(b)))
        g[index[(a, b)]] = True
    return g


def decode(pop: np.ndarray, n: int | None = None):
    """Split a population into joint bits and masked adjacency matrices.

    Parameters
    ----------
    pop : (P, L) or (L,) bool ndarray
    n : int, optional
        Number of detections; derived from L when omitted.

    Returns
    -------
    active : (P, N) bool ndarray
    adjacency : (P, N, N) bool ndarray
        Symmetric, zero diagonal, edges to inactive joints masked out.
    """
    pop = np.atleast_2d(np.asarray(pop, dtype=bool))
    n = n_from_length(pop.shape[1]) if n is None else n
    active = pop[:, :n]
    rows, cols = edge_pairs(n)
    adj = np.zeros((len(pop), n, n), dtype=bool)
    adj[:, rows, cols] = pop[:, n:] & active[:, rows] & active[:, cols]
    adj |= adj.transpose(0, 2, 1)
    return active, adj


@dataclass(frozen=True)
class PopulationBodies:
    """Maximal cliques of every individual, flat (in no particular order).

    ``owner[c]`` is the individual of clique ``c`` and ``mask[c]`` its joints as a
    bit mask (bit i = joint i). ``n_bodies`` is (P,), ``counts`` (P, N): the number
    of bodies at each joint.
    """

    owner: np.ndarray
    mask: np.ndarray
    n_bodies: np.ndarray
    counts: np.ndarray


@lru_cache(maxsize=64)
def _pair_index(n: int) -> np.ndarray:
    """``(N, N)`` index of the edge bit of each pair, ``E`` (a zero column) on the diagonal."""
    rows, cols = edge_pairs(n)
    index = np.full((n, n), len(rows), dtype=np.intp)
    index[rows, cols] = index[cols, rows] = np.arange(len(rows))
    index.setflags(write=False)
    return index


def neighbour_masks(edges: np.ndarray, n: int) -> np.ndarray:
    """Neighbours of each joint as a bit mask (bit j = joint j), ``(P, N)`` int64 from ``(P, E)`` edge bits."""
    p = len(edges)
    padded = np.zeros((p, edges.shape[1] + 1), dtype=bool)
    padded[:, :-1] = edges
    adj = np.take(padded, _pair_index(n), axis=1)  # (P, N, N)
    packed = np.packbits(adj, axis=2, bitorder="little")
    words = np.zeros((p, n, 8), dtype=np.uint8)
    words[:, :, : packed.shape[2]] = packed
    return words.view("<u8")[..., 0].astype(np.int64)


def _set_bits(owner: np.ndarray, mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Every (owner, bit index) pair of the set bits of ``mask``."""
    owners, bits = [], []
    while len(mask):
        low = mask & -mask
        owners.append(owner)
        bits.append(np.bitwise_count(low - 1).astype(np.int64))
        mask = mask ^ low
        more = np.flatnonzero(mask)
        owner, mask = owner[more], mask[more]
    if not owners:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    return np.concatenate(owners), np.concatenate(bits)


def population_bodies(adj: np.ndarray) -> PopulationBodies:
    """Maximal cliques of size >= 2 of each adjacency matrix ``(P, N, N)``, vectorised.

    See :func:`edge_bodies` (the same from the genome's edge bits).
    """
    adj = np.asarray(adj, dtype=bool)
    rows, cols = edge_pairs(adj.shape[1])
    return edge_bodies(adj[:, rows, cols], adj.shape[1])


def edge_bodies(edges: np.ndarray, n: int) -> PopulationBodies:
    """Maximal cliques of size >= 2 of each graph given by its edge bits ``(P, E)`` (genome order).

    Cliques grow one joint at a time from the edges, each extended only by joints
    above its largest member, so each clique is generated once; a clique is
    maximal when no joint is adjacent to all its members. A clique is not grown
    when a common neighbour below its largest member is adjacent to every joint it
    could grow by (nothing it grows into can be maximal). Every level is expanded by
    peeling the lowest candidate bit off all cliques at once (at most N passes over
    the shrinking set of cliques that still have candidates).
    """
    edges = np.asarray(edges, dtype=bool)
    p = len(edges)
    if n > 62:
        raise ValueError("population_bodies supports at most 62 joints")
    weights = np.left_shift(np.int64(1), np.arange(n, dtype=np.int64))
    nbr = neighbour_masks(edges, n).ravel()  # nbr[i * n + v]: neighbours of joint v in individual i
    rows, cols = edge_pairs(n)
    ind, e = np.nonzero(edges)
    owner = ind.astype(np.int64)
    base = owner * n
    a, b = rows[e], cols[e]
    mask = weights[a] | weights[b]
    cand = nbr[base + a] & nbr[base + b]
    top = b.astype(np.int64)
    out_owner, out_mask = [], []
    while len(owner):
        maximal = cand == 0
        out_owner.append(owner[maximal])
        out_mask.append(mask[maximal])
        grow = cand & -(weights[top] << 1)  # common neighbours above the largest member
        # Prune a clique when a common neighbour below its largest member is adjacent to
        # every joint it could still grow by: no clique it grows into can be maximal.
        below = cand ^ grow
        u = np.bitwise_count((below & -below) - 1).astype(np.int64)
        covered = (below != 0) & ((grow & ~nbr[owner * n + np.minimum(u, n - 1)]) == 0)
        keep = np.flatnonzero((grow != 0) & ~covered)
        if not len(keep):
            break
        owner, mask, cand, grow = owner[keep], mask[keep], cand[keep], grow[keep]
        parts = []
        idx = np.arange(len(grow))
        while len(idx):
            low = grow & -grow
            v = np.bitwise_count(low - 1).astype(np.int64)
            o = owner[idx]
            parts.append((o, mask[idx] | low, cand[idx] & nbr[o * n + v], v))
            grow ^= low
            more = np.flatnonzero(grow)
            grow, idx = grow[more], idx[more]
        owner, mask, cand, top = (np.concatenate(x) for x in zip(*parts, strict=True))
    owner = np.concatenate(out_owner) if out_owner else np.zeros(0, np.int64)
    mask = np.concatenate(out_mask) if out_mask else np.zeros(0, np.int64)
    n_bodies = np.bincount(owner, minlength=p)
    member_owner, member = _set_bits(owner, mask)
    counts = np.bincount(member_owner * n + member, minlength=p * n).reshape(p, n).astype(np.int64, copy=False)
    return PopulationBodies(owner, mask, n_bodies, counts)


def population_kutzbach(active: np.ndarray, bodies: PopulationBodies, ground=None) -> np.ndarray:
    """Kutzbach mobility of every individual (design.md semantics), (P,) int.

    ``ground`` is an optional (N,) or (P, N) bool array of flagged ground joints;
    joints on exactly one body are ground whatever their flag.
    """
    counts = bodies.counts
    flagged = np.zeros_like(counts, dtype=bool) if ground is None else np.broadcast_to(ground, counts.shape)
    grounded = active & (counts > 0) & ((counts == 1) | flagged)
    k = counts + grounded
    n = bodies.n_bodies + grounded.any(axis=1)
    j = np.maximum(k - 1, 0).sum(axis=1)
    return 3 * (n - 1) - 2 * j


def to_mechanism(genome: np.ndarray, positions, *, ground=None) -> tuple[Mechanism, np.ndarray]:
    """The mechanism a genome encodes, over its active joints only.

    Returns the mechanism (joints renumbered 0..k-1 in detection order) and the
    detection index of each of its joints.
    """
    active, adj = decode(genome)
    active, adj = active[0], adj[0]
    idx = np.flatnonzero(active)
    pos = np.asarray(positions, dtype=float)
    flags = np.zeros(len(pos), bool) if ground is None else np.asarray(ground, bool)
    sub = adj[np.ix_(idx, idx)]
    r, c = np.nonzero(np.triu(sub, 1))
    joints = [Joint(float(pos[i, 0]), float(pos[i, 1]), bool(flags[i])) for i in idx]
    return Mechanism(tuple(joints), bodies_from_edges(zip(r, c, strict=True), len(idx))), idx
