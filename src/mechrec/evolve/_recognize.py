"""The public entry point: detections in, ranked candidates out (paper §3.2)."""

from __future__ import annotations

import numpy as np

from mechrec.evolve._nsga2 import nsga2
from mechrec.evolve._objectives import Problem, constraints
from mechrec.evolve._postprocess import canonical, rank_feasible, to_candidates
from mechrec.evolve._settings import TABLE1, NSGA2Settings
from mechrec.model import Candidate


def evidence_seeds(joint_strength, connection_strength, *, thresholds=(0.3, 0.4, 0.5, 0.6, 0.7),
                   leave_one_out: bool = False) -> np.ndarray:
    """Hypotheses read straight off the strengths, to seed the initial population.

    For each threshold t: the edges are the pairs with connection strength >= t and
    the active joints those with at least one such edge. Beyond the paper, whose
    population starts at random: with well-separated strengths one of these is
    already the truth, and NSGA-II only has to confirm it; with poor strengths they
    are ordinary individuals that selection discards.

    With ``leave_one_out``, also the middle threshold's hypothesis without each of
    its joints in turn (and that joint's edges): when one false detection is
    strongly connected to true joints (a letter or a ground symbol on a link), the
    truth is one joint away from a seed instead of a few bits at once.

    Returns
    -------
    (len(thresholds) [+ active joints of the middle one], L) bool ndarray
    """
    from mechrec.model import edge_pairs, genome_length

    js = np.asarray(joint_strength, float)
    cs = np.asarray(connection_strength, float)
    n = len(js)
    rows, cols = edge_pairs(n)
    out = np.zeros((len(thresholds), genome_length(n)), dtype=bool)
    for k, t in enumerate(thresholds):
        edges = cs[rows, cols] >= t
        active = np.zeros(n, bool)
        active[rows[edges]] = True
        active[cols[edges]] = True
        out[k, :n] = active
        out[k, n:] = edges
    if leave_one_out and len(thresholds):
        mid = out[len(thresholds) // 2]
        extra = []
        for j in np.flatnonzero(mid[:n]):
            g = mid.copy()
            g[j] = False
            g[n:] &= (rows != j) & (cols != j)
            extra.append(g)
        out = np.vstack([out, *extra]) if extra else out
    return out


def component_restrictions(genomes: np.ndarray, labels: np.ndarray) -> np.ndarray:
    """Each genome cut down to each group of ``labels`` it touches, when it touches several.

    ``labels`` (N,) groups the detections (the pipeline passes the connected components of
    the pairs the connection classifier finds plausibly joined). A hypothesis that joins
    two groups holds a false edge between them; its part inside one group, with that
    group's edges, is the hypothesis without the other figure's fragment.

    Returns
    -------
    (M, L) bool ndarray of canonical genomes (M may be 0).
    """
    from mechrec.model import edge_pairs

    labels = np.asarray(labels)
    n = len(labels)
    rows, cols = edge_pairs(n)
    pop = canonical(np.atleast_2d(genomes), n)
    out = []
    for g in pop:
        touched = np.unique(labels[g[:n]])
        if len(touched) < 2:
            continue
        for c in touched:
            inside = labels == c
            if inside[g[:n]].sum() < 4:
                continue
            h = g.copy()
            h[:n] &= inside
            h[n:] &= inside[rows] & inside[cols]
            out.append(h)
    return np.array(out, dtype=bool).reshape(-1, pop.shape[1])


def optimise(problem: Problem, *, settings: NSGA2Settings = TABLE1, runs: int = 1, rng=None, initial=None,
             components=None, archive_scorer=None, archive_size: int = 0, climb_scorer=None, climb_starts: int = 0):
    """R independent NSGA-II runs, final populations merged and post-processed.

    With ``archive_scorer`` (a function of ``(K, L)`` canonical genomes returning
    ``(K,)`` scores, higher better) the ``archive_size`` best-scored feasible genomes
    that the runs evaluated at any generation join the final populations. With
    ``climb_scorer`` (the same kind of function), the ``climb_starts`` best-scored
    feasible hypotheses of the merged populations are climbed on it
    (:func:`mechrec.evolve._local.climb`) and every hypothesis met joins them.

    Returns
    -------
    genomes : (K, L) bool ndarray
        Unique feasible canonical genomes, best first (§3.2.4).
    f : (K, 5) float ndarray
        Their objectives f1..f5 on the noise-free strengths.
    """
    if runs < 1:
        raise ValueError("runs must be >= 1")
    seeds = np.random.SeedSequence(np.random.default_rng(rng).integers(2**63)).spawn(runs)
    finals = [nsga2(problem, settings=settings, rng=np.random.default_rng(s), initial=initial) for s in seeds]
    pop = np.concatenate([r.population for r in finals])
    sat = np.concatenate([r.satisfied for r in finals])
    if archive_scorer is not None and archive_size > 0:
        seen = np.unique(np.concatenate([r.memo.feasible() for r in finals]), axis=0)
        if len(seen):
            best = seen[np.argsort(-np.asarray(archive_scorer(seen), float), kind="stable")[:archive_size]]
            pop = np.concatenate([pop, best])
            sat = np.concatenate([sat, np.ones((len(best), sat.shape[1]), dtype=bool)])
    if components is not None:
        extra = component_restrictions(pop[sat.all(axis=1)], components)
        if len(extra):
            pop = np.concatenate([pop, extra])  # rank_feasible canonicalises every row
            sat = np.concatenate([sat, constraints(extra, problem)])
    if climb_scorer is not None and climb_starts > 0:
        from mechrec.evolve._local import climb

        feasible = np.unique(canonical(pop[sat.all(axis=1)], problem.n), axis=0)
        if len(feasible):
            starts = feasible[np.argsort(-np.asarray(climb_scorer(feasible), float), kind="stable")[:climb_starts]]
            met = climb(starts, problem, climb_scorer)
            pop = np.concatenate([pop, met])
            sat = np.concatenate([sat, np.ones((len(met), sat.shape[1]), dtype=bool)])
    return rank_feasible(pop, problem, satisfied=sat)


def recognize(
    joint_strength,
    connection_strength,
    positions,
    *,
    d_min: float,
    ground=None,
    settings: NSGA2Settings = TABLE1,
    runs: int = 1,
    limit: int | None = None,
    seed_population: bool = False,
    seed_leave_one_out: bool = False,
    components=None,
    archive_scorer=None,
    archive_size: int = 0,
    climb_scorer=None,
    climb_starts: int = 0,
    rng=None,
) -> list[Candidate]:
    """Ranked mechanism hypotheses for a set of detections.

    Parameters
    ----------
    joint_strength : (N,) array_like
        Detection strength of each joint (any real scale; higher is stronger).
    connection_strength : (N, N) array_like
        Symmetric; entry (i, j) is the strength of "i and j share a rigid body".
        The diagonal is ignored.
    positions : (N, 2) array_like
        Pixel coordinates of the detections (for constraint (iv) and the output).
    d_min : float
        Minimum spacing of active joints in pixels (constraint (iv); see
        :func:`mechrec.model.scaled_d_min`).
    ground : (N,) array_like of bool, optional
        Joints known to be on the frame. Joints on exactly one body are ground
        anyway, so this only matters for joints on two or more bodies.
    settings : NSGA2Settings
        Default: the paper's Table 1.
    runs : int
        Independent runs whose final populations are merged before post-processing.
    limit : int, optional
        Return at most this many candidates.
    seed_population : bool
        Start every run from :func:`evidence_seeds` plus random genomes instead of
        random genomes only (beyond the paper; off by default, the paper's method).
    seed_leave_one_out : bool
        Seed also the leave-one-joint-out hypotheses (``evidence_seeds(leave_one_out=True)``).
    components : (N,) array_like of int, optional
        Groups of detections with no plausible link between groups (beyond the
        paper). Each feasible final genome that spans several groups is also
        proposed cut down to each of them (:func:`component_restrictions`).
    archive_scorer : callable, optional
        Scores canonical genomes ``(K, L)`` -> ``(K,)``, higher better (beyond the
        paper). The ``archive_size`` best-scored feasible genomes evaluated in any
        generation are also candidates: a hypothesis the objectives dominate (a
        four-bar beside a linked fragment, say) survives to the ranking.
    archive_size : int
    climb_scorer : callable, optional
        Scores canonical genomes like ``archive_scorer`` (beyond the paper): the
        ``climb_starts`` best-scored feasible hypotheses are climbed on it by local
        search (:mod:`mechrec.evolve._local`), and those met are candidates too.
    climb_starts : int
    rng : int, numpy.random.Generator or None

    Returns
    -------
    list of Candidate
        Feasible, unique, best first (rank 1 first); empty when nothing feasible
        was found.
    """
    problem = Problem.from_detections(joint_strength, connection_strength, positions, d_min=d_min, ground=ground)
    initial = evidence_seeds(joint_strength, connection_strength, leave_one_out=seed_leave_one_out) \
        if seed_population else None
    genomes, f = optimise(problem, settings=settings, runs=runs, rng=rng, initial=initial, components=components,
                          archive_scorer=archive_scorer, archive_size=archive_size,
                          climb_scorer=climb_scorer, climb_starts=climb_starts)
    return to_candidates(genomes, f, np.asarray(positions, float).reshape(-1, 2), ground=ground, limit=limit)
