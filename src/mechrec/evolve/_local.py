"""Local search on the ranking's score, from the optimizer's best hypotheses (beyond the paper).

NSGA-II searches the five objectives of §3.2.2; the candidates are then ranked by
another score (mechrec's likelihood, :mod:`mechrec.recognition._ranking`). Two
feasible hypotheses can differ by one edge moved (which body of an eight-bar holds
a joint) and score within a fraction of a unit of each other, and which of them a
run ends with is then a matter of its seed. So the best few feasible hypotheses
are climbed on the ranking's score: each step takes the best feasible neighbour,
while it scores higher, where a neighbour is the hypothesis with

* one pair of its joints joined or parted (one edge bit flipped),
* one edge moved: one of its edges parted and one unjoined pair of its joints joined,
* one joint replaced by an unused detection, which takes over its edges (a pin
  found twice, a detection beside the true one),
* one joint dropped with its edges, and perhaps two of the others joined instead,
* one edge (a, b) split by an unused detection k, which also joins a body of b at
  its joint c: edges (a, k), (k, b), (k, c) for (a, b) (a joint missed between two
  others, whose pair then read as a link).

A step evaluates a few hundred genomes (the constraints vectorised as in the
optimizer), so a climb costs milliseconds.
"""

from __future__ import annotations

import numpy as np

from mechrec.evolve._objectives import Problem, constraints
from mechrec.model import edge_pairs


def _edited(genome: np.ndarray, edits: list[tuple[list, list]]) -> np.ndarray:
    """One copy of ``genome`` per edit ``(bits cleared, bits set)`` (disjoint), ``(len(edits), L)`` bool."""
    out = np.repeat(genome[None], len(edits), axis=0)
    for k, value in ((0, False), (1, True)):
        rows = [row for row, edit in enumerate(edits) for _ in edit[k]]
        out[rows, [b for edit in edits for b in edit[k]]] = value
    return out


def neighbours(genome: np.ndarray, n: int) -> np.ndarray:
    """Every neighbour of one canonical genome (see the module docstring), ``(M, L)`` bool."""
    from itertools import combinations, product

    g = np.asarray(genome, bool)
    rows, cols = edge_pairs(n)
    active = g[:n]
    inner = np.flatnonzero(active[rows] & active[cols])  # pairs between active joints
    on = inner[g[n + inner]]
    off = inner[~g[n + inner]]
    flips = np.repeat(g[None], len(inner), axis=0)
    flips[np.arange(len(inner)), n + inner] ^= True
    a, b = np.meshgrid(on, off, indexing="ij")
    moves = np.repeat(g[None], a.size, axis=0)
    moves[np.arange(a.size), n + a.ravel()] = False
    moves[np.arange(a.size), n + b.ravel()] = True
    bit = np.full((n, n), -1)  # the genome bit of each pair's edge
    bit[rows, cols] = bit[cols, rows] = n + np.arange(len(rows))
    adjacent = np.zeros((n, n), bool)
    adjacent[rows[on], cols[on]] = adjacent[cols[on], rows[on]] = True
    bit, adjacent = bit.tolist(), adjacent.tolist()
    nbrs = [[k for k in range(n) if adjacent[j][k]] for j in range(n)]
    free, used = np.flatnonzero(~active).tolist(), np.flatnonzero(active).tolist()
    edits = []
    for j in used:
        gone = [j, *(bit[j][k] for k in nbrs[j])]  # joint j and its edges
        edits.append((gone, []))
        # dropped, and two of the others joined instead
        edits += [(gone, [bit[p][q]]) for p, q in combinations([k for k in used if k != j], 2) if not adjacent[p][q]]
        edits += [(gone, [k, *(bit[k][m] for m in nbrs[j])]) for k in free]  # replaced by k, taking its edges
    for e, flip in product(on.tolist(), (False, True)):  # edge (a, b) split by a new joint k joining b's body at c
        a_, b_ = (cols[e], rows[e]) if flip else (rows[e], cols[e])
        edits += [([n + e], [k, bit[k][a_], bit[k][b_], bit[k][c]]) for c, k in product(nbrs[b_], free) if c != a_]
    return np.concatenate([flips, moves, _edited(g, edits)])


def climb(starts: np.ndarray, problem: Problem, scorer, *, max_steps: int = 20) -> np.ndarray:
    """The feasible hypotheses met on best-improvement climbs from each start, ``(K, L)`` bool.

    ``starts`` are feasible canonical genomes; ``scorer`` maps ``(M, L)`` genomes to
    ``(M,)`` scores (higher better). Each climb stops when no feasible neighbour
    scores higher, or after ``max_steps`` steps. Deterministic.
    """
    n = problem.n
    found = []
    for g in np.atleast_2d(np.asarray(starts, bool)):
        score = float(np.asarray(scorer(g[None]), float)[0])
        for _ in range(max_steps):
            nb = neighbours(g, n)
            if not len(nb):
                break
            nb = nb[constraints(nb, problem).all(axis=1)]
            if not len(nb):
                break
            s = np.asarray(scorer(nb), float)
            best = int(np.argmax(s))
            if s[best] <= score + 1e-9:
                break
            g, score = nb[best], float(s[best])
            found.append(g)
    return np.array(found, bool).reshape(-1, problem.length)
