"""The mechanism data model: joints, edges and bodies (design.md, "Graph semantics").

A mechanism is a set of revolute joints (pixel coordinates, y down) and the drawn
rigid bodies, each a set of at least two joints. The frame is implicit: a joint on
exactly one drawn body is a ground pivot whatever its flag, and a joint flagged
``ground`` joins the frame as well as its bodies.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from itertools import combinations, islice
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    import networkx as nx


@dataclass(frozen=True)
class Joint:
    """A revolute pin at pixel ``(x, y)``; ``ground`` flags a pin on the frame."""

    x: float
    y: float
    ground: bool = False


def _canonical_bodies(bodies: Iterable[Iterable[int]]) -> tuple[tuple[int, ...], ...]:
    return tuple(sorted(tuple(sorted(set(int(j) for j in b))) for b in bodies))


@dataclass(frozen=True)
class Mechanism:
    """Joints and drawn rigid bodies (frame excluded).

    Parameters
    ----------
    joints : sequence of Joint
    bodies : sequence of sequence of int
        Joint indices of each drawn body; stored sorted, so two mechanisms with the
        same bodies in another order compare equal.

    Examples
    --------
    >>> fb = Mechanism.from_edges(
    ...     [Joint(0, 0, True), Joint(0, 10), Joint(30, 10), Joint(40, 0, True)],
    ...     [(0, 1), (1, 2), (2, 3)])
    >>> fb.bodies
    ((0, 1), (1, 2), (2, 3))
    """

    joints: tuple[Joint, ...]
    bodies: tuple[tuple[int, ...], ...] = field(default=())

    def __post_init__(self):
        object.__setattr__(self, "joints", tuple(self.joints))
        object.__setattr__(self, "bodies", _canonical_bodies(self.bodies))
        n = len(self.joints)
        for body in self.bodies:
            if len(body) < 2:
                raise ValueError(f"body {list(body)} has fewer than two joints")
            if body[0] < 0 or body[-1] >= n:
                raise ValueError(f"body {list(body)} names a joint outside 0..{n - 1}")

    # -- constructors ---------------------------------------------------------
    @classmethod
    def from_edges(cls, joints: Sequence[Joint], edges: Iterable[tuple[int, int]]) -> Mechanism:
        """Bodies are the maximal cliques (size >= 2) of the edge graph."""
        return cls(tuple(joints), bodies_from_edges(edges, len(joints)))

    # -- derived views --------------------------------------------------------
    @property
    def n_joints(self) -> int:
        return len(self.joints)

    @property
    def positions(self) -> np.ndarray:
        """(n_joints, 2) float array of pixel coordinates."""
        return np.array([(j.x, j.y) for j in self.joints], dtype=float).reshape(-1, 2)

    @property
    def edges(self) -> tuple[tuple[int, int], ...]:
        """All joint pairs that share a drawn body, sorted."""
        return edges_from_bodies(self.bodies)

    def body_counts(self) -> np.ndarray:
        """Number of drawn bodies at each joint, (n_joints,) int array."""
        counts = np.zeros(self.n_joints, dtype=int)
        for body in self.bodies:
            counts[list(body)] += 1
        return counts

    def ground_mask(self) -> np.ndarray:
        """Joints on the frame: flagged ground, or on exactly one drawn body."""
        flags = np.array([j.ground for j in self.joints], dtype=bool)
        return flags | (self.body_counts() == 1)

    @property
    def ground(self) -> tuple[int, ...]:
        return tuple(int(i) for i in np.flatnonzero(self.ground_mask()))

    def graph(self) -> nx.Graph:
        """Edge graph: nodes are joints (with ``pos`` and ``ground``), edges share a body."""
        import networkx as nx  # imported where used: it costs a command's start 0.2 s

        g = nx.Graph()
        for i, j in enumerate(self.joints):
            g.add_node(i, pos=(j.x, j.y), ground=bool(self.ground_mask()[i]))
        g.add_edges_from(self.edges)
        return g

    def incidence_graph(self) -> nx.Graph:
        """Bipartite body–joint graph with the frame as one more body node.

        Nodes are ``("j", i)`` for joints, ``("b", k)`` for drawn bodies and
        ``("frame",)``; each carries a ``kind`` attribute used for isomorphism.
        Joints on no body are left out: they are not part of the mechanism.
        """
        import networkx as nx

        g = nx.Graph()
        counts = self.body_counts()
        for k, body in enumerate(self.bodies):
            g.add_node(("b", k), kind="body")
            for i in body:
                g.add_node(("j", i), kind="joint")
                g.add_edge(("b", k), ("j", i))
        ground = self.ground_mask() & (counts > 0)
        if ground.any():
            g.add_node(("frame",), kind="frame")
            for i in np.flatnonzero(ground):
                g.add_edge(("frame",), ("j", int(i)))
        return g

    def with_ground(self, ground: Iterable[int]) -> Mechanism:
        """A copy whose flagged ground joints are exactly ``ground``."""
        gs = set(int(i) for i in ground)
        joints = tuple(Joint(j.x, j.y, i in gs) for i, j in enumerate(self.joints))
        return Mechanism(joints, self.bodies)


def bodies_from_edges(edges: Iterable[tuple[int, int]], n_joints: int | None = None, *, limit: int | None = None):
    """Maximal cliques of size >= 2 of the edge graph, sorted (design.md).

    A graph can have exponentially many maximal cliques; with ``limit``, a
    ValueError is raised as soon as there are more bodies than that.
    """
    import networkx as nx

    g = nx.Graph()
    if n_joints is not None:
        g.add_nodes_from(range(n_joints))
    g.add_edges_from((int(a), int(b)) for a, b in edges if a != b)
    cliques = (c for c in nx.find_cliques(g) if len(c) >= 2)
    if limit is None:
        return _canonical_bodies(cliques)
    found = list(islice(cliques, limit + 1))
    if len(found) > limit:
        raise ValueError(f"the edges make more than {limit} bodies")
    return _canonical_bodies(found)


def edges_from_bodies(bodies: Iterable[Iterable[int]]) -> tuple[tuple[int, int], ...]:
    """Every joint pair within each body, sorted and without repeats."""
    out = set()
    for body in bodies:
        out.update(combinations(sorted(set(int(j) for j in body)), 2))
    return tuple(sorted(out))


def same_hypothesis(a: Mechanism, b: Mechanism) -> bool:
    """Two hypotheses over the same detections agree: same active joints, same edges.

    A joint is active when it lies on a body or is flagged ground.
    """
    def active(m):
        flags = {i for i, j in enumerate(m.joints) if j.ground}
        return set(i for body in m.bodies for i in body) | flags

    return a.n_joints == b.n_joints and active(a) == active(b) and a.edges == b.edges


def same_topology(a: Mechanism, b: Mechanism) -> bool:
    """Body–joint incidence graphs (frame included) are isomorphic."""
    import networkx as nx

    ga, gb = a.incidence_graph(), b.incidence_graph()
    if (ga.number_of_nodes(), ga.number_of_edges()) != (gb.number_of_nodes(), gb.number_of_edges()):
        return False
    return nx.is_isomorphic(ga, gb, node_match=lambda u, v: u["kind"] == v["kind"])
