"""The five objectives of paper §3.2.2, vectorised over a population.

Choices the paper leaves open, made once here:

* **Orientation.** :func:`objectives` returns f1..f5 in the paper's sense (f1, f2, f5
  to maximise; f3, f4 to minimise). The optimiser minimises
  ``(-f1, -f2, f3, f4, -f5)`` (:func:`minimisation_form`).
* **Active edges** are the edge bits masked by both of their joint bits (design.md);
  f2 is the mean connection strength over them.
* **Unused joints** are the detections whose joint bit is 0 (f3). **Unused
  connections** are all detected pairs that are not an active edge: pairs between
  active joints with the bit off *and* every pair touching an inactive joint (f4).
  Both are "image data the hypothesis leaves unexplained".
* **Empty means.** A mean over no element is the *least* strength of that kind
  (after noise): for f1/f2 it is the worst possible value (a hypothesis with no
  joints or edges explains nothing); for f3/f4 it equals the best possible value
  (nothing left unexplained is as good as leaving only the weakest item out).
  Because every objective is a mean, adding a constant to all strengths shifts
  f1..f4 by that constant and leaves every comparison unchanged.
* **Constraints** (f5, the fraction of the four that hold) follow
  :func:`mechrec.model.feasibility` exactly, on the masked graph: (i) Kutzbach
  mobility 1, (ii) every active joint has an active edge, (iii) at least four
  bodies counting the frame, (iv) active joints pairwise at least ``d_min`` apart.
  With no active joint (ii) and (iv) hold vacuously.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mechrec.model import _compiled, edge_pairs

OBJECTIVES = ("f1", "f2", "f3", "f4", "f5")
SIGNS = np.array([-1.0, -1.0, 1.0, 1.0, -1.0])
"""Multiply f1..f5 by these to get the minimisation form the optimiser uses."""


@dataclass(frozen=True)
class Problem:
    """Detections in the form the objectives need.

    Parameters
    ----------
    joint_strength : (N,) float ndarray
    connection_strength : (N*(N-1)/2,) float ndarray
        Upper triangle of the symmetric connection matrix, row-major (the genome's order).
    close : (N*(N-1)/2,) bool ndarray
        Pairs closer than ``d_min`` (constraint iv).
    ground : (N,) bool ndarray or None
        Joints flagged ground (they join the frame as well as their bodies).
    """

    joint_strength: np.ndarray
    connection_strength: np.ndarray
    close: np.ndarray
    ground: np.ndarray | None = None

    @property
    def n(self) -> int:
        return len(self.joint_strength)

    @property
    def length(self) -> int:
        return self.n + len(self.connection_strength)

    @classmethod
    def from_detections(cls, joint_strength, connection_strength, positions, *, d_min: float, ground=None) -> Problem:
        """Build from ``(N,)`` strengths, an ``(N, N)`` symmetric matrix and ``(N, 2)`` positions."""
        sj = np.asarray(joint_strength, dtype=float).ravel()
        n = len(sj)
        sc = np.asarray(connection_strength, dtype=float)
        pos = np.asarray(positions, dtype=float).reshape(-1, 2)
        if sc.shape != (n, n) or pos.shape != (n, 2):
            raise ValueError(f"expected ({n}, {n}) connection strengths and ({n}, 2) positions, "
                             f"got {sc.shape} and {pos.shape}")
        if not np.allclose(sc, sc.T, equal_nan=False):
            raise ValueError("connection strengths must be symmetric")
        if not (np.isfinite(sj).all() and np.isfinite(sc).all()):
            raise ValueError("strengths must be finite")
        rows, cols = edge_pairs(n)
        dist = np.hypot(*(pos[rows] - pos[cols]).T)
        flags = None if ground is None else np.asarray(ground, dtype=bool).ravel()
        return cls(sj, sc[rows, cols], dist < d_min, flags)


def masked_edges(pop: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Joint bits ``(P, N)`` and edge bits masked by their joints ``(P, E)``."""
    rows, cols = edge_pairs(n)
    active = pop[:, :n]
    edges = np.take(active, rows, axis=1)  # np.take: 20 % faster than fancy indexing at N = 20
    edges &= np.take(active, cols, axis=1)
    edges &= pop[:, n:]
    return active, edges


def constraints(pop: np.ndarray, problem: Problem) -> np.ndarray:
    """The four constraints of §3.2.2 for each individual, ``(P, 4)`` bool (CONSTRAINTS order)."""
    return _constraints(*masked_edges(pop, problem.n), problem)


def _constraints(active: np.ndarray, edges: np.ndarray, problem: Problem) -> np.ndarray:
    """:func:`constraints` of joint bits ``(P, N)`` and masked edge bits ``(P, E)``.

    Mobility is :func:`mechrec.model.population_kutzbach` written out on the
    bodies' counts: a joint on k bodies (one more if grounded) contributes k - 1
    joint connections, and a grounded joint adds the frame as a body.
    """
    n = problem.n
    rows, cols = edge_pairs(n)
    n_bodies, counts = _compiled.body_counts(edges, n)  # edge_bodies, compiled when Numba is installed
    on_body = counts > 0  # an edge's joints are active (edges are masked)
    grounded = counts == 1
    if problem.ground is not None:
        grounded |= on_body & problem.ground[None, :]
    frame = grounded.any(axis=1)
    n_bodies = n_bodies + frame
    connections = (counts + grounded).sum(axis=1) - on_body.sum(axis=1)
    out = np.empty((len(active), 4), dtype=bool)
    out[:, 0] = 3 * (n_bodies - 1) - 2 * connections == 1
    out[:, 1] = ~(active & ~on_body).any(axis=1)
    out[:, 2] = n_bodies >= 4
    close = np.flatnonzero(problem.close)  # only the close pairs can break (iv)
    out[:, 3] = ~(active[:, rows[close]] & active[:, cols[close]]).any(axis=1)
    return out


def _used_and_unused(mask: np.ndarray, values: np.ndarray,
                     used: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Means of ``values`` over the set and the unset entries of each row of ``mask``.

    ``used`` is the number of set entries of each row, counted here when not given.
    """
    least = values.min() if values.size else 0.0
    # einsum, not ``@``: it sums each row alone, so a row's value does not depend on the others. A bool mask
    # goes in as its bytes (0/1 uint8): the same products and sums, 1.3-3x faster to cast than bool.
    as_bytes = mask.view(np.uint8) if mask.dtype == bool else mask
    used_sum = np.einsum("ij,j->i", as_bytes, values) if mask.shape[1] else np.zeros(len(mask))
    if used is None:
        used = np.count_nonzero(mask, axis=1)
    unused = mask.shape[1] - used
    unused_sum = values.sum() - used_sum
    # an empty mean takes ``least``; its row divides by 1 instead of 0
    return (np.where(used > 0, used_sum / np.maximum(used, 1), least),
            np.where(unused > 0, unused_sum / np.maximum(unused, 1), least))


def strength_objectives(pop: np.ndarray, joint_strength: np.ndarray, connection_strength: np.ndarray) -> np.ndarray:
    """f1..f4 of every individual, ``(P, 4)`` float (paper orientation)."""
    return _strengths(*masked_edges(pop, len(joint_strength)), joint_strength, connection_strength)


def _strengths(active, edges, joint_strength, connection_strength, counts=(None, None)) -> np.ndarray:
    """:func:`strength_objectives` of joint bits ``(P, N)`` and masked edge bits ``(P, E)``.

    ``counts`` are the numbers of active joints and of edges of each individual when known.
    """
    out = np.empty((len(active), 4))
    out[:, 0], out[:, 2] = _used_and_unused(active, joint_strength, counts[0])
    out[:, 1], out[:, 3] = _used_and_unused(edges, connection_strength, counts[1])
    return out


def objectives(pop: np.ndarray, problem: Problem, *, satisfied: np.ndarray | None = None) -> np.ndarray:
    """f1..f5 of a population on the problem's (noise-free) strengths.

    Parameters
    ----------
    pop : (P, L) bool ndarray
    problem : Problem
    satisfied : (P, 4) bool ndarray, optional
        Precomputed :func:`constraints` (they do not depend on strengths).

    Returns
    -------
    (P, 5) float ndarray
        Columns f1..f5 (see the module docstring for orientation and empty means).
    """
    pop = np.atleast_2d(np.asarray(pop, dtype=bool))
    if pop.shape[1] != problem.length:
        raise ValueError(f"genomes of length {pop.shape[1]} do not fit {problem.n} detections")
    sat = constraints(pop, problem) if satisfied is None else satisfied
    f = np.empty((len(pop), 5))
    f[:, :4] = strength_objectives(pop, problem.joint_strength, problem.connection_strength)
    f[:, 4] = sat.mean(axis=1)
    return f


def minimisation_form(f: np.ndarray) -> np.ndarray:
    """``(-f1, -f2, f3, f4, -f5)``: what the optimiser minimises."""
    return f * SIGNS
