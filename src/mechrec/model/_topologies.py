"""One-DOF kinematic chains and their inversions, as data.

A *chain* is a simple graph whose vertices are links and whose edges are revolute
joints. Chains are not typed in: :func:`enumerate_chains` builds every chain with a
given number of links from networkx's atlas of small graphs, keeping those with
Kutzbach mobility 1 and no rigid sub-chain (no subset of ``s`` links joined by
``e`` joints with ``3(s - 1) - 2e <= 0``), with isomorphism pruning. It finds the
known counts: 1 four-bar chain, 2 six-bar chains (Watt, Stephenson) and 16
eight-bar chains with 10 simple joints.

A :class:`Topology` is a chain with one link chosen as the frame; the mechanism it
gives has one body per moving link and the frame's joints flagged ground.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache
from itertools import combinations
from typing import TYPE_CHECKING

import numpy as np

from mechrec.model._mechanism import Joint, Mechanism

if TYPE_CHECKING:
    import networkx as nx


def _dof(n_links: int, n_joints: int) -> int:
    return 3 * (n_links - 1) - 2 * n_joints


def is_proper_chain(g: nx.Graph) -> bool:
    """Mobility 1, connected, and no sub-chain that is a structure (DOF <= 0)."""
    import networkx as nx

    n = g.number_of_nodes()
    if _dof(n, g.number_of_edges()) != 1 or not nx.is_connected(g):
        return False
    nodes = list(g.nodes)
    for s in range(2, n):
        for sub in combinations(nodes, s):
            if _dof(s, g.subgraph(sub).number_of_edges()) <= 0:
                return False
    return True


@cache
def enumerate_chains(n_links: int) -> tuple[nx.Graph, ...]:
    """All non-isomorphic one-DOF chains with ``n_links`` links (4, 6 or 8).

    Every such chain has a binary link; removing one leaves a graph on
    ``n_links - 1`` vertices, which networkx's graph atlas (all graphs up to seven
    vertices) holds. So each chain is an atlas graph plus one vertex of degree two.
    """
    import networkx as nx

    if n_links not in (4, 6, 8):
        raise ValueError("one-DOF chains with simple revolute joints have 4, 6 or 8 links here")
    n_joints = (3 * (n_links - 1) - 1) // 2
    found: list[nx.Graph] = []
    for base in nx.graph_atlas_g():
        if base.number_of_nodes() != n_links - 1 or base.number_of_edges() != n_joints - 2:
            continue
        for a, b in combinations(range(n_links - 1), 2):
            g = base.copy()
            g.add_edges_from([(n_links - 1, a), (n_links - 1, b)])
            if min(dict(g.degree).values()) < 2 or not is_proper_chain(g):
                continue
            if not any(nx.is_isomorphic(g, h) for h in found):
                found.append(nx.convert_node_labels_to_integers(g))
    found.sort(key=_chain_key)
    return tuple(found)


def _chain_key(g: nx.Graph):
    # Isomorphism-invariant and stable across networkx versions; ties keep the
    # (deterministic) order in which the atlas produced the chains.
    deg = dict(g.degree)
    edge_degrees = sorted(tuple(sorted((deg[u], deg[v]))) for u, v in g.edges)
    return (sorted(deg.values(), reverse=True), edge_degrees)


def frame_choices(chain: nx.Graph) -> list[int]:
    """One link per orbit of the chain's automorphism group: the distinct inversions."""
    import networkx as nx

    orbits: list[set[int]] = []
    autos = list(nx.algorithms.isomorphism.GraphMatcher(chain, chain).isomorphisms_iter())
    for v in sorted(chain.nodes):
        if not any(v in o for o in orbits):
            orbits.append({m[v] for m in autos})
    return [min(o) for o in orbits]


@dataclass(frozen=True)
class Topology:
    """A chain with a frame link: the structure of a one-DOF mechanism.

    ``joints`` lists the links each joint connects; ``frame`` is the ground link.
    """

    name: str
    n_links: int
    joints: tuple[tuple[int, int], ...]
    frame: int
    family: str

    @property
    def chain(self) -> nx.Graph:
        import networkx as nx

        g = nx.Graph()
        g.add_nodes_from(range(self.n_links))
        g.add_edges_from(self.joints)
        return g

    def bodies(self) -> list[tuple[int, ...]]:
        """Joint indices of each moving link, in link order."""
        return [
            tuple(k for k, jt in enumerate(self.joints) if link in jt)
            for link in range(self.n_links)
            if link != self.frame
        ]

    def ground(self) -> tuple[int, ...]:
        return tuple(k for k, jt in enumerate(self.joints) if self.frame in jt)

    def mechanism(self, positions=None, *, rng=None, width: float = 800, height: float = 600) -> Mechanism:
        """The mechanism at ``positions`` ((n_joints, 2)), or at a random generic pose.

        The random pose keeps joints at least 8 % of the image apart and no three
        joints of one body nearly collinear; it is for tests and examples, not a
        drawing (the synth package lays out mechanisms a designer would draw).
        """
        ground = set(self.ground())
        if positions is None:
            positions = _generic_pose(self, np.random.default_rng(rng), width, height)
        pos = np.asarray(positions, dtype=float)
        joints = tuple(Joint(float(x), float(y), k in ground) for k, (x, y) in enumerate(pos))
        return Mechanism(joints, self.bodies())


def _generic_pose(top: Topology, rng: np.random.Generator, width, height) -> np.ndarray:
    n = len(top.joints)
    margin = 0.1 * min(width, height)
    for _ in range(10_000):
        pos = rng.uniform([margin, margin], [width - margin, height - margin], size=(n, 2))
        d = np.hypot(*(pos[:, None] - pos[None]).transpose(2, 0, 1))[np.triu_indices(n, 1)]
        if d.min() < 0.08 * min(width, height):
            continue
        if all(_not_collinear(pos[list(b)]) for b in top.bodies() if len(b) >= 3):
            return pos
    raise RuntimeError("could not place joints")  # pragma: no cover


def _not_collinear(pts: np.ndarray, min_sin: float = 0.2) -> bool:
    for a, b, c in combinations(pts, 3):
        u, v = b - a, c - a
        if abs(u[0] * v[1] - u[1] * v[0]) < min_sin * np.linalg.norm(u) * np.linalg.norm(v):
            return False
    return True


def _topology(name: str, chain: nx.Graph, frame: int, family: str) -> Topology:
    # Joints ordered so that the frame's come first, then by link pair.
    joints = sorted(tuple(sorted(e)) for e in chain.edges)
    joints.sort(key=lambda e: (frame not in e, e))
    return Topology(name, chain.number_of_nodes(), tuple(joints), frame, family)


@cache
def atlas() -> dict[str, Topology]:
    """Named topologies: the four-bar, the Watt and Stephenson six-bar inversions,
    and the sixteen eight-bar chains (each on its first highest-degree link).

    Six-bar names say where the ground is:

    * ``watt-ternary-ground`` / ``watt-binary-ground``: the Watt chain (two
      ternary links joined directly) on a ternary or on a binary link;
    * ``stephenson-ternary-ground``: the Stephenson chain on a ternary link;
    * ``stephenson-bridge-ground``: on the binary that joins the two ternaries;
    * ``stephenson-chain-ground``: on a binary of the two-link chain between them.
    """
    out: dict[str, Topology] = {}
    (four,) = enumerate_chains(4)
    out["four-bar"] = _topology("four-bar", four, 0, "four-bar")
    for chain in enumerate_chains(6):
        ternary = [v for v, d in chain.degree if d == 3]
        watt = chain.has_edge(*ternary)
        for frame in frame_choices(chain):
            if watt:
                kind = "ternary" if chain.degree[frame] == 3 else "binary"
                name = f"watt-{kind}-ground"
            elif chain.degree[frame] == 3:
                name = "stephenson-ternary-ground"
            elif all(chain.has_edge(frame, t) for t in ternary):
                name = "stephenson-bridge-ground"
            else:
                name = "stephenson-chain-ground"
            out[name] = _topology(name, chain, frame, "watt" if watt else "stephenson")
    for k, chain in enumerate(enumerate_chains(8), start=1):
        frame = max(sorted(chain.nodes), key=lambda v: chain.degree[v])
        name = f"eight-bar-{k:02d}"
        out[name] = _topology(name, chain, frame, "eight-bar")
    return out


def get_topology(name: str) -> Topology:
    """Look a topology up by name; the error lists the known names."""
    topologies = atlas()
    if name not in topologies:
        raise KeyError(f"unknown topology {name!r}; known: {', '.join(topologies)}")
    return topologies[name]
