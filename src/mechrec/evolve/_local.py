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


def neighbours(genome: np.ndarray, n: int) -> np.ndarray:
    """Every neighbour of one canonical genome (see the module docstring), ``(M, L)`` bool."""
    g = np.asarray(genome, bool)
    rows, cols = edge_pairs(n)
    active = g[:n]
    inner = np.flatnonzero(active[rows] & active[cols])  # pairs between active joints
    on = inner[g[n + inner]]
    off = inner[~g[n + inner]]
    out = []
    flips = np.repeat(g[None], len(inner), axis=0)
    flips[np.arange(len(inner)), n + inner] ^= True
    out.append(flips)
    if len(on) and len(off):
        a, b = np.meshgrid(on, off, indexing="ij")
        moves = np.repeat(g[None], a.size, axis=0)
        moves[np.arange(a.size), n + a.ravel()] = False
        moves[np.arange(a.size), n + b.ravel()] = True
        out.append(moves)
    index = np.full((n, n), -1)
    index[rows, cols] = index[cols, rows] = np.arange(len(rows))
    adjacent = np.zeros((n, n), bool)
    adjacent[rows[on], cols[on]] = adjacent[cols[on], rows[on]] = True
    free = np.flatnonzero(~active)
    for j in np.flatnonzero(active):
        mine = np.flatnonzero((rows == j) | (cols == j))
        dropped = g.copy()
        dropped[j] = False
        dropped[n + mine] = False
        out.append(dropped[None])
        rest = np.flatnonzero(dropped[:n])
        pairs = index[rest[:, None], rest[None, :]][np.triu_indices(len(rest), 1)]
        pairs = pairs[~dropped[n + pairs]]
        if len(pairs):  # dropped, and two of the others joined instead
            h = np.repeat(dropped[None], len(pairs), axis=0)
            h[np.arange(len(pairs)), n + pairs] = True
            out.append(h)
        partners = np.flatnonzero(adjacent[j])
        for k in free:
            h = dropped.copy()
            h[k] = True
            h[n + index[k, partners]] = True
            out.append(h[None])
    for e in on:  # edge (a, b) split by a new joint k that also joins a body of b at c
        for a, b in ((rows[e], cols[e]), (cols[e], rows[e])):
            for c in np.flatnonzero(adjacent[b]):
                if c == a:
                    continue
                for k in free:
                    h = g.copy()
                    h[n + e] = False
                    h[k] = True
                    h[n + index[k, [a, b, c]]] = True
                    out.append(h[None])
    return np.concatenate(out) if out else np.zeros((0, len(g)), bool)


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
