"""Ranking feasible candidates by how much of the image evidence they explain.

The paper sorts the feasible set by a priority of objectives, connection strength
(f2) first (§3.2.4). A mean favours small hypotheses: a four-bar made of the four
strongest edges of a six-bar figure has a higher mean edge strength than the true
six-bar, and f3/f4 (the evidence left unused) never enter the sort. mechrec ranks
instead by the log-likelihood of the whole detection set under the hypothesis:
each detected joint and each pair is either used or not, and a strength ``s`` is
read as the probability that the joint (pair) is real, so

    score(H) = sum_{j in H} logit(q_j) + sum_{(i, k) in H} logit(p_ik sqrt(q_i q_k)) + const,

with ``p`` the connection strengths and ``q`` the calibrated probability that a
detection is a joint, capped at ``JOINT_CAP``. An edge's evidence is discounted by
the geometric mean of its joints' probabilities, since the connection classifier's
``p`` assumes both are joints. Terms beside the likelihood:

* a tempered ground term, half the ground-pivot log-odds (clipped to ±4, and
  floored at :data:`GROUND_FLOOR` = −1 in a figure that draws no ground symbols) for
  each ground joint of the hypothesis, minus it for each moving joint;
* a prior of ``BODY_COST`` for each moving body (of two hypotheses the evidence
  scores alike, the simpler one), in :func:`likelihood_scores` and
  :func:`hypothesis_scores` but not the archive's :func:`genome_scores`;
* detection groups (:func:`detection_groups`): a hypothesis answers only for the
  groups of detections it touches, so a fragment of a neighbouring figure costs
  nothing;
* marks on a body (:func:`mark_scores`): a detection left out whose pairs with both
  ends of an edge are likely is a coupler point or label of that body, and explains
  those pairs;
* a frame drawn between the pivots (:func:`frame_scores`): two ground joints of a
  hypothesis lie on one rigid body, the frame, so a likely pair between them is
  evidence for it, not against it (the frame is never an edge, and is often drawn
  as a bar or a triangle between its pivots); a pair unlikely to be drawn costs
  nothing, since many drawings show the frame only as symbols at each pivot. A
  drawn frame holds marks as a body does, and its tilt from the horizontal is
  charged (:func:`drawn_frame_tilt`, :data:`LEVEL_WEIGHT`): figures draw the frame level.

Candidates in which some body cannot move (:func:`mechrec.model.instantaneous_analysis`)
or with two bodies drawn on top of each other (within ``OVERLAP_DEGREES`` at a shared
joint, :func:`min_body_angle`) rank after every other. The paper's order is kept as
``ranking='paper'``. How each term and constant was chosen: ``docs/recognition/ranking.md``.
"""

from __future__ import annotations

import numpy as np

from mechrec.model import instantaneous_analysis

_EPS = 1e-3
JOINT_CAP = 0.8
BODY_COST = 0.5
GROUP_THRESHOLD = 0.2
OVERLAP_DEGREES = 3.0
MARK_WEIGHT = 1.0
FRAME_WEIGHT = 1.0
LEVEL_WEIGHT = 2.0
GROUND_FLOOR = -1.0


def _logit(p):
    p = np.clip(np.asarray(p, float), _EPS, 1 - _EPS)
    return np.log(p / (1 - p))


def detection_groups(connection_strength, threshold: float = GROUP_THRESHOLD) -> np.ndarray:
    """Group label of each detection, (N,) int: connected components of the pairs
    whose connection strength is at least ``threshold``.

    Detections in different groups have no plausible link between them: another
    figure's fragment beside the mechanism, a stray letter.
    """
    c = np.asarray(connection_strength, float)
    linked = (c >= threshold) | (c >= threshold).T
    label = np.full(len(c), -1)
    for seed in range(len(c)):  # a few detections: a flood fill from each unlabelled one, numbered in order
        if label[seed] >= 0:
            continue
        label[seed] = group = label.max() + 1
        todo = [seed]
        while todo:
            new = np.flatnonzero(linked[todo.pop()] & (label < 0))
            label[new] = group
            todo.extend(new.tolist())
    return label


def likelihood_scores(candidates, joint_probability, connection_strength, ground_strength=None, *,
                      ground_weight: float = 0.5, ground_clip: float = 4.0, ground_floor: float = GROUND_FLOOR,
                      groups=None,
                      body_cost: float = BODY_COST, mark_weight: float = MARK_WEIGHT,
                      frame_weight: float = FRAME_WEIGHT, level_weight: float = LEVEL_WEIGHT) -> np.ndarray:
    """Score of each candidate (higher is better), (K,) float array.

    ``joint_probability`` (N,) and ``connection_strength`` (N, N) are read as
    probabilities in [0, 1] (the pipeline calibrates the SVM decision values);
    :func:`genome_scores` of the candidates' genomes, minus ``body_cost`` for each of
    the candidate's moving bodies (:data:`BODY_COST`). ``ground_strength`` (N,), the
    ground-pivot detector's log-odds, adds ``ground_weight * clip(g, ground_floor,
    ground_clip)`` for each of the candidate's ground joints and subtracts it for each
    of its moving joints (tempered: the detector's log-odds are over-confident on kinds
    of drawing it was not trained on). In a figure that draws no ground symbols
    (fewer than two detections with positive log-odds, :func:`symbols_drawn`) the
    log-odds are floored at ``ground_floor`` (:data:`GROUND_FLOOR`): there the
    absence of a symbol at a pivot says little. ``frame_weight`` times :func:`frame_scores` credits the
    pairs of ground joints a drawn frame joins, and ``level_weight`` times
    :func:`drawn_frame_tilt` is charged to a hypothesis that reads one of the drawn
    bodies as the frame (:mod:`mechrec.recognition._frame`).
    """
    from mechrec.model import encode, genome_length

    n = len(joint_probability)
    genomes = np.array([encode(c.detection_indices, [(c.detection_indices[a], c.detection_indices[b])
                                                     for a, b in c.edges], n) for c in candidates], bool)
    genomes = genomes.reshape(-1, genome_length(n))
    on_frame = np.zeros((len(candidates), n), bool)
    for k, cand in enumerate(candidates):
        on_frame[k, list(cand.detection_indices)] = cand.mechanism.ground_mask()
    frame = frame_pairs(genomes, on_frame, joint_probability, connection_strength) if frame_weight else None
    out = genome_scores(genomes, joint_probability, connection_strength, groups=groups, mark_weight=mark_weight,
                        frame=frame)
    if frame_weight:
        out = out + frame_weight * frame_scores(frame, joint_probability, connection_strength)
    if level_weight and frame is not None:
        out = out - level_weight * drawn_frame_tilt(candidates, frame, n)
    return out + _prior_and_ground(np.array([len(c.mechanism.bodies) for c in candidates], float), genomes[:, :n],
                                   on_frame, ground_strength, ground_weight, (ground_floor, ground_clip), body_cost)


def frame_pairs(genomes, on_frame, joint_probability, connection_strength) -> np.ndarray:
    """The pairs each hypothesis explains as its drawn frame, (K, E) bool in
    :func:`mechrec.model.edge_pairs` order.

    Every pair of a hypothesis' ground joints (``on_frame`` (K, N)) that is not one
    of its edges lies on the frame; it counts as drawn when its discounted pair
    probability ``pt`` (as in :func:`genome_scores`) is more likely than not (a frame
    bar or plate between the pivots). A frame drawn as separate symbols leaves its
    pairs unlikely, and says nothing against the hypothesis.
    """
    from mechrec.model import edge_pairs

    g = np.atleast_2d(np.asarray(genomes, bool))
    fr = np.atleast_2d(np.asarray(on_frame, bool))
    n = fr.shape[1]
    rows, cols = edge_pairs(n)
    likely = _logit(_pair_probability(joint_probability, connection_strength)) > 0
    return fr[:, rows] & fr[:, cols] & ~g[:, n:] & likely[None, :]


def frame_scores(pairs, joint_probability, connection_strength) -> np.ndarray:
    """Evidence of a drawn frame, (K,): the logit of each of its ``pairs`` (K, E) bool
    (:func:`frame_pairs`), as if it were an edge."""
    return np.asarray(pairs, bool).astype(float) @ _logit(_pair_probability(joint_probability, connection_strength))


def drawn_frame_tilt(candidates, frame, n: int) -> np.ndarray:
    """How far from level the drawn frame of each candidate lies, (K,) in [0, 1].

    The joints of a candidate's drawn frame pairs (``frame`` (K, E), :func:`frame_pairs`)
    of ``n`` detections lie on one line or plate; the sine of the angle between the horizontal and their
    principal direction, 0 for a candidate with no drawn frame. Figures draw the
    frame level: of the 50 four-bars of ``data/real``, the frame is the most nearly
    horizontal of the loop's four pairs in 39 (``docs/recognition/ranking.md``), while
    the ground-pivot detector cannot tell a frame bar from a link where no symbol is
    drawn.
    """
    from mechrec.model import edge_pairs

    frame = np.atleast_2d(np.asarray(frame, bool))
    out = np.zeros(len(candidates))
    rows, cols = edge_pairs(n)
    for k, cand in enumerate(candidates):
        if not frame[k].any():
            continue
        det = np.unique(np.r_[rows[frame[k]], cols[frame[k]]])
        local = [cand.detection_indices.index(d) for d in det]
        xy = np.asarray(cand.mechanism.positions, float)[local]
        _, _, vt = np.linalg.svd(xy - xy.mean(axis=0), full_matrices=False)
        out[k] = abs(float(vt[0, 1]))
    return out


def _pair_probability(joint_probability, connection_strength) -> np.ndarray:
    """``p_ik sqrt(q_i q_k)`` of every pair in :func:`mechrec.model.edge_pairs` order, (E,),
    with ``q`` capped at :data:`JOINT_CAP`."""
    from mechrec.model import edge_pairs

    q = np.clip(np.asarray(joint_probability, float), 0.0, JOINT_CAP)
    rows, cols = edge_pairs(len(q))
    return np.clip(np.asarray(connection_strength, float)[rows, cols] * np.sqrt(q[rows] * q[cols]), _EPS, 1 - _EPS)


def symbols_drawn(ground_strength) -> bool:
    """Whether the figure draws ground symbols: at least two of its detections (a frame
    has two pivots) have positive ground-pivot log-odds. Where it does, a pivot
    without one is evidence against a ground joint there, and the ground term uses
    its full range (±``ground_clip``); where it does not, the floor applies."""
    return int(np.count_nonzero(np.asarray(ground_strength, float) > 0)) >= 2


def _prior_and_ground(n_bodies, active, on_frame, ground_strength, weight: float, clip: tuple[float, float],
                      body_cost: float):
    """The body prior and the tempered ground term of each hypothesis, (K,): ``-body_cost``
    a moving body, ``weight * clip(g, *clip)`` a ground joint and minus that a moving one."""
    out = -body_cost * np.asarray(n_bodies, float)
    if ground_strength is not None:
        g = np.asarray(ground_strength, float)
        low, high = clip if not symbols_drawn(g) else (-clip[1], clip[1])
        lg = weight * np.clip(g, low, high)
        out = out + np.sum(np.where(on_frame, lg, -lg) * active, axis=1)
    return out


def hypothesis_scores(genomes, joint_probability, connection_strength, ground_strength=None, *, ground=None,
                      ground_weight: float = 0.5, ground_clip: float = 4.0, ground_floor: float = GROUND_FLOOR,
                      groups=None,
                      body_cost: float = BODY_COST, mark_weight: float = MARK_WEIGHT,
                      frame_weight: float = FRAME_WEIGHT) -> np.ndarray:
    """:func:`likelihood_scores` of bare canonical genomes, (K,): the final ranking's score.

    The bodies are the maximal cliques of each genome's edges and its ground joints
    those flagged in ``ground`` (N,) bool or on one body only, as the candidates made
    of them have (:func:`mechrec.evolve._postprocess.to_candidates`). Vectorised, so
    the optimizer's local search can climb on it (:mod:`mechrec.evolve._local`).
    """
    from mechrec.evolve._objectives import masked_edges
    from mechrec.model._genome import edge_bodies

    g = np.atleast_2d(np.asarray(genomes, bool))
    n = len(joint_probability)
    active, edges = masked_edges(g, n)
    bodies = edge_bodies(edges, n)
    flagged = np.zeros(n, bool) if ground is None else np.asarray(ground, bool)
    on_frame = active & (bodies.counts > 0) & ((bodies.counts == 1) | flagged[None, :])
    frame = frame_pairs(g, on_frame, joint_probability, connection_strength) if frame_weight else None
    out = genome_scores(g, joint_probability, connection_strength, groups=groups, mark_weight=mark_weight,
                        frame=frame)
    if frame_weight:
        out = out + frame_weight * frame_scores(frame, joint_probability, connection_strength)
    return out + _prior_and_ground(bodies.n_bodies, active, on_frame, ground_strength, ground_weight,
                                   (ground_floor, ground_clip),
                                   body_cost)


def genome_scores(genomes, joint_probability, connection_strength, *, groups=None,
                  mark_weight: float = MARK_WEIGHT, frame=None) -> np.ndarray:
    """Log-likelihood of the detections under each hypothesis, without the ground term, (K,).

    A genome's first N bits are its active detections, the rest its edges in
    :func:`mechrec.model.edge_pairs` order (masked: no edge to an inactive joint).
    The baseline of the groups a genome touches (``groups``, default
    :func:`detection_groups`) is every joint false and every pair apart; each
    active joint adds its logit, each edge its discounted pair's, and each detection
    read as a mark on one of the genome's bodies ``mark_weight`` times the logits of
    its two pairs with that body (:func:`mark_scores`, :data:`MARK_WEIGHT`); the
    pairs of ``frame`` (K, E) bool, a drawn frame's (:func:`frame_pairs`), hold marks
    as edges do (a label or symbol on the frame bar). Joint
    probabilities are capped at :data:`JOINT_CAP`. Vectorised over
    genomes, so every feasible hypothesis the optimizer evaluated can be scored
    (``RecognitionSettings.archive``).
    """
    from mechrec.model import edge_pairs

    g = np.atleast_2d(np.asarray(genomes, bool))
    q = np.clip(np.asarray(joint_probability, float), 0.0, JOINT_CAP)
    n = len(q)
    if not n:
        return np.zeros(len(g))
    rows, cols = edge_pairs(n)
    pt = _pair_probability(joint_probability, connection_strength)
    comp = detection_groups(connection_strength) if groups is None else np.asarray(groups, int)
    touched = (g[:, :n].astype(float) @ (comp[:, None] == np.arange(comp.max() + 1)[None, :])) > 0
    live = touched[:, comp]  # (K, N): the detections of the groups each genome touches
    base = live @ np.log1p(-np.clip(q, _EPS, 1 - _EPS)) + (live[:, rows] & live[:, cols]) @ np.log1p(-pt)
    out = base + g[:, :n] @ _logit(q) + g[:, n:] @ _logit(pt)
    if mark_weight:
        bodies = g if frame is None else np.concatenate([g[:, :n], g[:, n:] | frame], axis=1)
        out += mark_weight * mark_scores(bodies, pt, n, live)
    return out


def mark_scores(genomes, pair_probability, n: int, live=None) -> np.ndarray:
    """Evidence of the detections each genome explains as marks on its bodies, (K,).

    A detection the genome leaves out, but whose pairs with both ends of one of its
    edges are more likely than not (``pair_probability`` (E,), in
    :func:`mechrec.model.edge_pairs` order), is read as a point drawn on that body:
    those two pairs are explained, and the genome gains their logits, as if they were
    edges, but not the detection's own (it is no joint). Each detection counts once,
    with its best edge; only detections of ``live`` (K, N) count (default all).
    """
    from mechrec.model import edge_pairs

    g = np.atleast_2d(np.asarray(genomes, bool))
    rows, cols = edge_pairs(n)
    lm = np.full((n, n), -np.inf)
    lm[rows, cols] = lm[cols, rows] = _logit(pair_probability)
    a, b = lm[:, rows].T, lm[:, cols].T  # (E, N): each detection's pair logits with an edge's two ends
    val = np.where((a > 0) & (b > 0), a + b, 0.0)
    edges = g[:, n:]
    best = np.zeros((len(g), n))
    for e in np.flatnonzero(edges.any(axis=0) & val.any(axis=1)):
        best = np.where(edges[:, e:e + 1], np.maximum(best, val[e][None, :]), best)
    free = ~g[:, :n] if live is None else ~g[:, :n] & live
    return np.sum(best * free, axis=1)


def min_body_angle(mechanism) -> float:
    """Smallest angle (degrees) at a joint between two of its bodies (180 when no joint has two).

    For every joint and every two bodies holding it, the angle between the
    directions from the joint to a joint of one body and to a joint of the other.
    """
    xy = np.asarray(mechanism.positions, float)
    best = 180.0
    for j in range(len(xy)):
        bodies = [[k for k in b if k != j] for b in mechanism.bodies if j in b]
        if len(bodies) < 2:
            continue
        d = [xy[b] - xy[j] for b in bodies]
        u = [v / np.maximum(np.linalg.norm(v, axis=1, keepdims=True), 1e-12) for v in d]
        for a in range(len(u)):
            for c in range(a + 1, len(u)):
                cos = np.clip(u[a] @ u[c].T, -1.0, 1.0)
                best = min(best, float(np.degrees(np.arccos(cos.max()))))
    return best


def rerank(candidates, joint_probability, connection_strength, ground_strength=None, *,
           ranking: str = "likelihood", limit=None, groups=None):
    """Candidates in the chosen order, ranks renumbered from 1, at most ``limit``."""
    from dataclasses import replace

    if ranking not in ("likelihood", "paper"):
        raise ValueError(f"ranking must be 'likelihood' or 'paper', got {ranking!r}")
    cands = list(candidates)
    if ranking == "likelihood" and cands:
        scores = likelihood_scores(cands, joint_probability, connection_strength, ground_strength, groups=groups)
        stuck = np.array([bool(instantaneous_analysis(c.mechanism).immobile_bodies)
                          or min_body_angle(c.mechanism) < OVERLAP_DEGREES for c in cands])
        # drawable candidates whose every body moves first, then by score; scores equal to
        # 1e-9 (the same evidence summed in another order) keep the optimizer's order
        order = np.lexsort((-np.round(scores, 9), stuck))
        cands = [replace(cands[i], extra={**cands[i].extra, "score": float(scores[i])}) for i in order]
    cands = cands[:limit] if limit is not None else cands
    return [replace(c, rank=k) for k, c in enumerate(cands, start=1)]
