"""Hypotheses whose frame is drawn: one of their bodies read as the frame.

A figure often draws the frame as a bar (or a plate, or a line) between its pivots,
like the moving links. The detector and the connection classifier then see a closed
chain of bodies none of whose joints is on one body only, so the optimizer's best
hypothesis is that chain with no ground joint. Its mobility is one (design.md counts
no frame when no joint is grounded), but it is no linkage: the frame is implicit and
never a body, and no figure's truth lacks a ground joint (none of the 91 of
``data/real`` and 130 of ``mech130``). :func:`with_drawn_frames` replaces each such
hypothesis by its readings with each of its bodies as the frame: that body's joints
are the ground pivots and its pairs the frame's (credited by
:func:`mechrec.recognition._ranking.frame_scores`); the ranking then chooses among
them, with the rest, on the same evidence.
"""

from __future__ import annotations

from dataclasses import replace
from itertools import combinations

from mechrec.model import Candidate, Joint, Mechanism, kutzbach


def frame_readings(cand: Candidate) -> list[Candidate]:
    """``cand`` read once with each of its bodies as the frame, when none of its joints
    is on the frame; ``[cand]`` otherwise.

    The body becomes the frame: it leaves the bodies, its joints are flagged ground,
    and its pairs leave the edges unless another body holds them. Readings with fewer
    than three bodies left (a linkage has at least four with its frame) are not made.
    """
    mech = cand.mechanism
    if mech.ground_mask().any() or len(mech.bodies) < 4:
        return [cand]
    out = []
    for frame in mech.bodies:
        bodies = tuple(b for b in mech.bodies if b is not frame)
        kept = {tuple(sorted(p)) for b in bodies for p in combinations(b, 2)}
        edges = tuple(e for e in cand.edges if tuple(sorted(e)) in kept)
        on_frame = set(frame)
        joints = tuple(Joint(j.x, j.y, k in on_frame) for k, j in enumerate(mech.joints))
        m = Mechanism(joints, bodies)
        out.append(replace(cand, mechanism=m, edges=edges, dof=kutzbach(m),
                           extra={**cand.extra, "frame_drawn": [int(k) for k in frame]}))
    return out


def with_drawn_frames(candidates) -> list[Candidate]:
    """Every candidate, those with no ground joint replaced by their :func:`frame_readings`;
    a reading the list already holds (the same detections and edges) is not repeated."""
    seen, out = set(), []
    for cand in candidates:
        for c in frame_readings(cand):
            key = (tuple(c.detection_indices), frozenset(tuple(sorted(e)) for e in c.edges),
                   tuple(c.mechanism.ground_mask().tolist()))
            if key not in seen:
                seen.add(key)
                out.append(c)
    return out
