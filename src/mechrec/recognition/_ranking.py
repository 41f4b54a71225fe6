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
detection is a joint (see ``RecognitionSettings.joint_calibration``). The connection
classifier's ``p`` is the probability of a shared body *given* that both detections
are joints (it is trained on pairs of true joints only), and it can be high for a
letter or a ground symbol beside a link, so an edge's evidence is discounted by the
geometric mean of its joints' probabilities (the full product ``q_i q_k`` would
charge a faint true joint twice). On the ``mech130`` test split, 5 runs an image,
top-1 went from 54.7 % (``p`` alone) to 68.0 % (46.7 % with the full product); on
the held-out-scan split from 35.4 % to 49.2 % (47.7 %). There is also a
tempered ground term, half the ground-pivot detector's log-odds (clipped to ±4) for
each ground joint of the hypothesis, minus it for each moving joint. (On the
held-out-scan split of ``mech130``, 5 runs an image: top-1/3/5 35.4/53.8/54.6 %
with it and the optimizer's ground flags at log-odds 6, 35.4/48.5/52.3 % with no
ground evidence at all, 43.1/49.2/53.1 % with flags at 4 and no ground term.) Candidates in
which some body cannot move (an immobile dyad or truss hung on the frame beside a
one-DOF part: Kutzbach's count still says 1, and the paper's constraints accept it)
are ranked after every candidate whose bodies all move
(:func:`mechrec.model.instantaneous_analysis`), and so are candidates with two
bodies drawn on top of each other: two bodies that share a joint and leave it in
the same direction, within ``OVERLAP_DEGREES`` (:func:`min_body_angle`). No
drawing shows a linkage so (the links could not be told apart), and no annotated
mechanism of ``mech130`` or of the shipped model's 300 training figures comes
closer than 5.5 degrees; a hypothesis does it when it reads a point marked on a
link (a coupler point, say) as a joint of a second body lying along the first.
The paper's order is kept as ``ranking='paper'``.

No detection is trusted beyond ``JOINT_CAP`` = 0.8: ``q`` is capped there before it
enters the likelihood. On a kind of drawing the detector was not trained on, its
false detections (a ground symbol right under a pin, a coupler point drawn as a
pin) reach a calibrated 0.92-0.97, and leaving a 0.97 detection out costs
log(0.03) = -3.5, more than a false edge of strength 0.7 costs a hypothesis that
takes it in; at the cap the cost is log(0.2) = -1.6, while taking a true joint in
gains log(0.8) instead of log(0.99), a fixed amount per joint. The cap was chosen
on a validation set apart from ``mech130``: the 69 scan figures of the shipped
model's training set, which a detector trained on its other figures never saw. With
one such detector (trained with JPEG in its degraded copies) top-1 was 83.1 %
uncapped and 84.5 / 84.5 / 85.5 / 83.1 % at 0.9 / 0.85 / 0.8 / 0.7; with the adopted
one the cap changed no rank. On the held-out-scan split of ``mech130`` it took
success / top-1 / top-3 / top-5 from 83.1 / 69.2 / 75.4 / 76.2 % to 82.3 / 72.3 /
78.5 / 78.5 %; the ``mech130`` test split is unchanged (``docs/vision/``).

A prior over mechanisms, ``BODY_COST`` = 0.5 for each moving body: of two
hypotheses the evidence scores alike, the simpler one. On a drawing the detector was
not trained on, two false detections (a point on a thin construction line, a letter)
are read at the cap, 0.8, and with two mediocre edges they add a dyad to the true
four-bar at almost no cost: an edge of strength 0.6 between two 0.8 detections is
read as 0.48, a logit of -0.08, while each joint adds logit(0.8) = 1.4. Chosen on
the validation set of ``docs/vision/`` (69 scans never seen by its detector, 3 runs
an image): top-1 86.5 % without the prior, 87.4 % at 0.5 and at 1.0; on the
held-out-scan split of ``mech130`` top-1 74.6 % → 78.5 % at both (0117 at rank 1 in
every run, from 2) and the ``mech130`` test split's top-1 unchanged at 70.7 % (top-5
80.0 → 81.3 %); success is unchanged on all three (it only reorders). A true
eight-bar against a four-bar cut from it loses 2 for its four more bodies and gains
the logits of its six more joints and of their edges. The prior enters the final
ranking (:func:`likelihood_scores`), not :func:`genome_scores`, which the optimizer's
archive calls on bare genomes whose bodies it would first have to find
(:func:`hypothesis_scores` finds them: the optimizer's local search climbs on the
final ranking's score).

A page can hold more than the mechanism: a fragment of the neighbouring figure,
pins and links of its own. Its joints are real, so the likelihood above charges
every hypothesis that leaves them out, and the best-scored candidate became the
mechanism joined to the fragment by a false edge. The detections are therefore
split into groups, the connected components of the pairs with connection
strength >= 0.2 (:func:`detection_groups`), and a hypothesis answers only for the
groups it touches: the joints and pairs of the other groups add nothing. (The
optimizer also proposes each candidate cut down to each group it spans,
:func:`mechrec.evolve.recognize`'s ``components``.) On the held-out-scan split of
``mech130``, 5 runs an image: success / top-1 / top-3 / top-5 61.5 / 49.2 / 60.8 /
61.5 % before, 61.5 / 55.4 / 60.8 / 61.5 % with the groups in the ranking, 63.8 /
53.8 / 63.1 / 63.8 % with the cut candidates too; the ``mech130`` test split is
unchanged (74.7 / 68.0 / 68.0 / 69.3 %); a threshold of 0.1 gave the same.

A body carries more than its joints: a traced coupler point drawn as a dot with
thin lines to two joints of the coupler, a link's number or letter on its line. The
detector reads such a mark as a joint with some probability, and the connection
classifier its pairs with the body's joints as links, because they are drawn as
lines of that body. A hypothesis that leaves the mark out paid for those strong
pairs, while one that makes the mark a joint of a new dyad explained them: the
four-bar with a coupler point became a six-bar. So a detection left out, whose pairs
with both ends of one of the hypothesis's edges are more likely than not, is read as
a mark on that body (:func:`mark_scores`, weight ``MARK_WEIGHT`` = 1): the two pairs
are explained, their logits added as an edge's are, but not the detection's own,
since it is no joint. Taking the mark in as a joint still gains that joint's logit,
so where the evidence says joint it stays one; a true joint dropped this way leaves
its other bodies' edges unexplained. On the held-out-scan split (5 runs an image,
study-trained models) success / top-1 / top-3 / top-5 went from 88.5 / 80.8 / 85.4 /
86.2 % to 88.5 / 84.6 / 85.4 / 87.7 % (0114 at rank 1 in every run, from 2); on the
validation set (69 scans never seen by their detector, 3 runs) top-1 86.0 → 86.5 %
(0237 at rank 1 in every run); on the ``mech130`` test split top-3 78.7 → 77.3 %
(0041's one found run at rank 4, from 3), the rest unchanged.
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


def _logit(p):
    p = np.clip(np.asarray(p, float), _EPS, 1 - _EPS)
    return np.log(p / (1 - p))


def detection_groups(connection_strength, threshold: float = GROUP_THRESHOLD) -> np.ndarray:
    """Group label of each detection, (N,) int: connected components of the pairs
    whose connection strength is at least ``threshold``.

    Detections in different groups have no plausible link between them: another
    figure's fragment beside the mechanism, a stray letter.
    """
    from scipy.sparse.csgraph import connected_components

    c = np.asarray(connection_strength, float)
    if not len(c):
        return np.zeros(0, int)
    return connected_components(c >= threshold, directed=False)[1]


def likelihood_scores(candidates, joint_probability, connection_strength, ground_strength=None, *,
                      ground_weight: float = 0.5, ground_clip: float = 4.0, groups=None,
                      body_cost: float = BODY_COST, mark_weight: float = MARK_WEIGHT) -> np.ndarray:
    """Score of each candidate (higher is better), (K,) float array.

    ``joint_probability`` (N,) and ``connection_strength`` (N, N) are read as
    probabilities in [0, 1] (the pipeline calibrates the SVM decision values);
    :func:`genome_scores` of the candidates' genomes, minus ``body_cost`` for each of
    the candidate's moving bodies (:data:`BODY_COST`). ``ground_strength`` (N,), the
    ground-pivot detector's log-odds, adds ``ground_weight * clip(g, ±ground_clip)``
    for each of the candidate's ground joints and subtracts it for each of its moving
    joints (tempered: the detector's log-odds are over-confident on kinds of drawing
    it was not trained on).
    """
    from mechrec.model import encode, genome_length

    n = len(joint_probability)
    genomes = np.array([encode(c.detection_indices, [(c.detection_indices[a], c.detection_indices[b])
                                                     for a, b in c.edges], n) for c in candidates], bool)
    genomes = genomes.reshape(-1, genome_length(n))
    on_frame = np.zeros((len(candidates), n), bool)
    for k, cand in enumerate(candidates):
        on_frame[k, list(cand.detection_indices)] = cand.mechanism.ground_mask()
    out = genome_scores(genomes, joint_probability, connection_strength, groups=groups, mark_weight=mark_weight)
    return out + _prior_and_ground(np.array([len(c.mechanism.bodies) for c in candidates], float), genomes[:, :n],
                                   on_frame, ground_strength, ground_weight, ground_clip, body_cost)


def _prior_and_ground(n_bodies, active, on_frame, ground_strength, weight: float, clip: float, body_cost: float):
    """The body prior and the tempered ground term of each hypothesis, (K,): ``-body_cost``
    a moving body, ``weight * clip(g, ±clip)`` a ground joint and minus that a moving one."""
    out = -body_cost * np.asarray(n_bodies, float)
    if ground_strength is not None:
        lg = weight * np.clip(np.asarray(ground_strength, float), -clip, clip)
        out = out + np.sum(np.where(on_frame, lg, -lg) * active, axis=1)
    return out


def hypothesis_scores(genomes, joint_probability, connection_strength, ground_strength=None, *, ground=None,
                      ground_weight: float = 0.5, ground_clip: float = 4.0, groups=None,
                      body_cost: float = BODY_COST, mark_weight: float = MARK_WEIGHT) -> np.ndarray:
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
    out = genome_scores(g, joint_probability, connection_strength, groups=groups, mark_weight=mark_weight)
    return out + _prior_and_ground(bodies.n_bodies, active, on_frame, ground_strength, ground_weight, ground_clip,
                                   body_cost)


def genome_scores(genomes, joint_probability, connection_strength, *, groups=None,
                  mark_weight: float = MARK_WEIGHT) -> np.ndarray:
    """Log-likelihood of the detections under each hypothesis, without the ground term, (K,).

    A genome's first N bits are its active detections, the rest its edges in
    :func:`mechrec.model.edge_pairs` order (masked: no edge to an inactive joint).
    The baseline of the groups a genome touches (``groups``, default
    :func:`detection_groups`) is every joint false and every pair apart; each
    active joint adds its logit, each edge its discounted pair's, and each detection
    read as a mark on one of the genome's bodies ``mark_weight`` times the logits of
    its two pairs with that body (:func:`mark_scores`, :data:`MARK_WEIGHT`). Joint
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
    pt = np.clip(np.asarray(connection_strength, float)[rows, cols] * np.sqrt(q[rows] * q[cols]), _EPS, 1 - _EPS)
    comp = detection_groups(connection_strength) if groups is None else np.asarray(groups, int)
    touched = (g[:, :n].astype(float) @ (comp[:, None] == np.arange(comp.max() + 1)[None, :])) > 0
    live = touched[:, comp]  # (K, N): the detections of the groups each genome touches
    base = live @ np.log1p(-np.clip(q, _EPS, 1 - _EPS)) + (live[:, rows] & live[:, cols]) @ np.log1p(-pt)
    out = base + g[:, :n] @ _logit(q) + g[:, n:] @ _logit(pt)
    if mark_weight:
        out += mark_weight * mark_scores(g, pt, n, live)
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
