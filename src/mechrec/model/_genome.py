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
    """``(N, 8 * ceil(N / 8))`` index of the edge bit per pair; ``E`` (a zero column) on the diagonal, in padding."""
    rows, cols = edge_pairs(n)
    index = np.full((n, 8 * -(-n // 8)), len(rows), dtype=np.intp)
    index[rows, cols] = index[cols, rows] = np.arange(len(rows))
    index.setflags(write=False)
    return index


def neighbour_masks(edges: np.ndarray, n: int) -> np.ndarray:
    """Neighbours of each joint as a bit mask (bit j = joint j), ``(P, N)`` int64 from ``(P, E)`` edge bits."""
    p = len(edges)
    padded = np.zeros((p, edges.shape[1] + 1), dtype=bool)
    padded[:, :-1] = edges
    index = _pair_index(n)
    # rows padded to whole bytes, so one packbits over each individual's flat adjacency
    packed = np.packbits(np.take(padded, index.ravel(), axis=1), axis=1, bitorder="little")
    nbytes = index.shape[1] // 8
    packed = packed.reshape(p, n, nbytes)
    if nbytes in (1, 2, 4, 8):
        return packed.view(f"<u{nbytes}")[..., 0].astype(np.int64)
    out = packed[..., 0].astype(np.int64)
    for k in range(1, nbytes):
        out |= packed[..., k].astype(np.int64) << (8 * k)
    return out


GROWN_MAX = 8
"""Graphs of at most this many joints get their bodies from :func:`_grown_bodies`."""


def _set_bits(mask: np.ndarray):
    """Passes over the set bits of ``mask`` ``(M,)`` int64, lowest first.

    Yields ``(index, bit, position)``: the entries that still have a set bit, that
    bit as a mask and its position (at most as many passes as the most bits set).
    """
    index = np.flatnonzero(mask)
    rest = mask[index]
    while len(index):
        low = rest & -rest
        yield index, low, np.bitwise_count(low - 1).astype(np.int64)
        rest ^= low
        more = np.flatnonzero(rest)
        rest, index = rest[more], index[more]


_BYTE_BITS = np.array([[b for b in range(8) if v >> b & 1] + [0] * (8 - bin(v).count("1")) for v in range(256)],
                      dtype=np.int64)
"""``_BYTE_BITS[v, j]``: the position of the j-th lowest set bit of the byte ``v`` (0 beyond its last)."""


def _bit_positions(mask: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Every set bit of every entry of ``mask`` ``(M,)`` int64 whose bits are below ``n``.

    Returns ``(index, position)``, one entry per set bit: the entry it belongs to and
    its position, entry by entry and lowest bit first within an entry. The bits are
    read a byte at a time from a table (few NumPy calls, whatever the number of bits).
    """
    nbytes = max(1, -(-n // 8))
    octets = np.ascontiguousarray(mask, dtype="<i8").view(np.uint8).reshape(-1, 8)[:, :nbytes].ravel()
    counts = np.bitwise_count(octets).astype(np.intp)
    owner = np.repeat(np.arange(len(octets)), counts)  # the (entry, byte) of each set bit
    within = np.arange(len(owner)) - (np.cumsum(counts) - counts)[owner]
    position = _BYTE_BITS[octets[owner], within]
    if nbytes == 1:
        return owner, position
    return owner // nbytes, position + 8 * (owner % nbytes)


def _grown_bodies(edges: np.ndarray, n: int) -> PopulationBodies:
    """:func:`edge_bodies` by growing every clique from its edges (used on at most :data:`GROWN_MAX` joints).

    A clique grows by one joint at a time, a joint above its highest that is
    adjacent to all its members, so each clique is reached once; it is maximal when
    no joint at all is adjacent to all its members. Breadth first over the whole
    population, one level per clique size, on bit masks of the members and of their
    common neighbours.
    """
    p, e = edges.shape
    owner, edge = np.divmod(np.flatnonzero(edges), e)
    nbr = neighbour_masks(edges, n).ravel()  # nbr[i * n + v]: neighbours of joint v in individual i
    rows, cols = edge_pairs(n)
    one = np.int64(1)
    base = owner * n  # clique -> its individual's row of nbr
    low, top = rows[edge], cols[edge].astype(np.int64)  # top: the highest member
    common = nbr[base + low] & nbr[base + top]
    alone = common == 0  # edges that are bodies of their own
    ends = [base[alone] + low[alone], base[alone] + top[alone]]  # their joints' rows of nbr
    found_base, found_mask = [base[alone]], [(one << low[alone]) | (one << top[alone])]
    clique = (one << low) | (one << top)
    while True:
        grow = common & -(one << (top + 1))  # common neighbours above the highest member
        live = np.flatnonzero(grow)
        if not len(live):
            break
        parent, top = _bit_positions(grow[live], n)
        parent = live[parent]
        base = base[parent]
        clique = clique[parent] | (one << top)
        common = common[parent] & nbr[base + top]
        maximal = common == 0
        found_base.append(base[maximal])
        found_mask.append(clique[maximal])
    # the joints of the bodies of three joints or more
    larger_base = np.concatenate(found_base[1:] or [base[:0]])
    member, joint = _bit_positions(np.concatenate(found_mask[1:] or [clique[:0]]), n)
    ends.append(larger_base[member] + joint)
    owner = np.concatenate(found_base) // n
    counts = np.bincount(np.concatenate(ends), minlength=p * n).reshape(p, n).astype(np.int64, copy=False)
    return PopulationBodies(owner, np.concatenate(found_mask), np.bincount(owner, minlength=p), counts)


def population_bodies(adj: np.ndarray) -> PopulationBodies:
    """Maximal cliques of size >= 2 of each adjacency matrix ``(P, N, N)``, vectorised.

    See :func:`edge_bodies` (the same from the genome's edge bits).
    """
    adj = np.asarray(adj, dtype=bool)
    rows, cols = edge_pairs(adj.shape[1])
    return edge_bodies(adj[:, rows, cols], adj.shape[1])


def edge_bodies(edges: np.ndarray, n: int) -> PopulationBodies:
    """Maximal cliques of size >= 2 of each graph given by its edge bits ``(P, E)`` (genome order).

    Bron-Kerbosch with a pivot, breadth first over the whole population at once: a
    search node is a clique R with its candidates P (joints adjacent to all of R
    that may still join) and its excluded joints X (adjacent to all of R, but every
    maximal clique with them is found elsewhere). A node branches only on the
    candidates that are not neighbours of its pivot; R is maximal when P and X are
    both empty. The root of each graph holds its joints that have an edge (so no
    single joint is a clique) and pivots on the one of highest degree (Tomita's
    choice there); deeper nodes pivot on their lowest joint of P or X, which costs
    nothing to find and was faster overall than scoring every joint of P and X on
    the study's graphs. Every level is expanded by peeling the lowest bit off all
    nodes at once (:func:`_set_bits`).
    """
    edges = np.asarray(edges, dtype=bool)
    p = len(edges)
    if n > 62:
        raise ValueError("population_bodies supports at most 62 joints")
    if not edges.any():
        zero = np.zeros(0, np.int64)
        return PopulationBodies(zero, zero, np.zeros(p, np.int64), np.zeros((p, n), np.int64))
    if n <= GROWN_MAX:
        return _grown_bodies(edges, n)
    nbr2 = neighbour_masks(edges, n)  # nbr2[i, v]: neighbours of joint v in individual i
    nbr = nbr2.ravel()
    degree = np.bitwise_count(nbr2)
    owner = np.flatnonzero(degree.any(axis=1))
    weights = np.left_shift(np.int64(1), np.arange(n, dtype=np.int64))
    base = owner * n  # node -> its individual's row of nbr
    cand = ((degree[owner] > 0) * weights).sum(axis=1)
    pivot = degree[owner].argmax(axis=1)
    clique = np.zeros(len(base), np.int64)
    excluded = np.zeros(len(base), np.int64)
    found_base, found_mask = [base[:0]], [clique[:0]]
    while True:
        branch = cand & ~nbr[base + pivot]
        parts = []
        for idx, low, v in _set_bits(branch):
            earlier = branch[idx] & (low - 1)  # branches taken before v move from P to X
            b = base[idx]
            nv = nbr[b + v]
            parts.append((b, clique[idx] | low, cand[idx] & ~earlier & nv, (excluded[idx] | earlier) & nv))
        if not parts:
            break
        base, clique, cand, excluded = (np.concatenate(x) for x in zip(*parts, strict=True))
        maximal = (cand | excluded) == 0
        found_base.append(base[maximal])
        found_mask.append(clique[maximal])
        live = np.flatnonzero(cand)
        base, clique, cand, excluded = base[live], clique[live], cand[live], excluded[live]
        either = cand | excluded
        pivot = np.bitwise_count((either & -either) - 1).astype(np.int64)
    owner = np.concatenate(found_base) // n
    mask = np.concatenate(found_mask)
    n_bodies = np.bincount(owner, minlength=p)
    members = [(owner[idx] * n + v) for idx, _, v in _set_bits(mask)]
    flat = np.concatenate(members) if members else np.zeros(0, np.int64)
    counts = np.bincount(flat, minlength=p * n).reshape(p, n).astype(np.int64, copy=False)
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
    joints = [Joint(float(pos[i, 0]), float(pos[i, 1]), bool(flags[i])) for i in idx]
    if len(idx) > 62:  # beyond one word of bits
        r, c = np.nonzero(np.triu(sub, 1))
        return Mechanism(tuple(joints), bodies_from_edges(zip(r, c, strict=True), len(idx))), idx
    rows, cols = edge_pairs(len(idx))
    masks = edge_bodies(sub[None, rows, cols], len(idx)).mask  # the same cliques, without networkx
    bodies = [tuple(int(j) for j in range(len(idx)) if (int(m) >> j) & 1) for m in masks]
    return Mechanism(tuple(joints), bodies), idx
