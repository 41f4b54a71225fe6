"""Fast non-dominated sorting and crowding distance (Deb et al. 2002), vectorised.

Ranks come from :mod:`moocore` (:func:`moocore.pareto_rank`, or front by front with
:func:`moocore.is_nondominated` when only the first few fronts are needed), or with
Numba installed from bit sets of dominators (:func:`mechrec.model._compiled.front_ranks`,
the same fronts). The
crowding distance is computed for all fronts and objectives at once: each
objective's values are replaced by integer codes that sort alike
(:func:`value_codes`), so (front, value) is one small integer and one radix sort
orders every objective. When the points are mostly copies of a few distinct rows
(a converged population), :func:`crowding_of_copies` works on the rows instead.
"""

from __future__ import annotations

import numpy as np

from mechrec.model import _compiled

COMPILED_MAX_POINTS = 20_000
""":func:`truncated_ranks` uses the compiled bit-set sort (:func:`mechrec.model._compiled.front_ranks`) up to this many
points when Numba is installed: it holds P² bits (50 MB at the limit)."""

PEEL_FRONTS = 16
""":func:`truncated_ranks` peels at most this many fronts one by one before ranking the rest at once."""

FIRST_FRONT_SHARE = 1 / 16
""":func:`truncated_ranks` ranks the rest at once when the first front fills less than this share of the points needed.

The points needed then take about 15 fronts or more, and one :func:`moocore.pareto_rank`
of all of them costs less than peeling them (on the study's populations of 5,000-8,000
distinct points in 5-D, peeling up to 14 fronts with :func:`moocore.is_nondominated` took
0-50 % less time than ranking them at once, the fewer fronts the less; at 20 fronts it
took 7 % more).
"""


def pareto_ranks(f: np.ndarray) -> np.ndarray:
    """0-based front of each point of ``f`` ``(P, M)`` (minimisation)."""
    import moocore

    if len(f) == 0:
        return np.zeros(0, dtype=np.int64)
    return np.asarray(moocore.pareto_rank(f), dtype=np.int64)


def truncated_ranks(f: np.ndarray, n_best: int, *, multiplicity: np.ndarray | None = None) -> np.ndarray:
    """Fronts of the points of ``f`` as far as the best ``n_best`` points need, ``(P,)`` int.

    Fronts are exact up to the first front at which at least ``n_best`` points are
    ranked (point ``i`` counting ``multiplicity[i]`` times, default once); every
    point beyond it gets that front + 1 (a lower bound of its true front).
    Cheaper than :func:`pareto_ranks` when few fronts fill ``n_best``: each front is
    peeled off with :func:`moocore.is_nondominated` (keeping duplicates), at most
    :data:`PEEL_FRONTS` times, and the rest is ranked in one call; the rest is ranked
    at once after the first front when it fills less than :data:`FIRST_FRONT_SHARE`
    of ``n_best`` (and from the start when every point is needed). The
    points are handed to moocore sorted by the first objective, which makes its scan
    about twice as fast (a front does not depend on the order of the points).
    With Numba installed, up to :data:`COMPILED_MAX_POINTS` points are ranked by
    :func:`mechrec.model._compiled.front_ranks` instead (the same fronts, every point
    beyond them at the cut + 1; 2.7× faster on the study's populations).
    """
    import moocore

    p = len(f)
    weight = np.ones(p, dtype=np.int64) if multiplicity is None else multiplicity
    if _compiled.AVAILABLE and 0 < p <= COMPILED_MAX_POINTS:
        return _compiled.front_ranks(f, n_best, weight)
    ranks = np.zeros(p, dtype=np.int64)
    rest = np.argsort(f[:, 0]) if p else np.arange(0)  # kept in this order as fronts are peeled off
    filled = 0
    front = 0
    if n_best < weight.sum():
        while front < PEEL_FRONTS and filled < n_best and len(rest):
            if front == 1 and filled < FIRST_FRONT_SHARE * n_best:
                break
            nd = moocore.is_nondominated(f[rest], keep_weakly=True)
            ranks[rest[nd]] = front
            filled += int(weight[rest[nd]].sum())
            rest = rest[~nd]
            front += 1
    if len(rest):
        ranks[rest] = front + pareto_ranks(f[rest]) if filled < n_best else front
    return ranks


def _front_order(key: np.ndarray, ranks: np.ndarray) -> np.ndarray:
    """``np.lexsort((key, ranks))``: stable by ``key``, then stable by front (a radix sort of small ints)."""
    by_key = np.argsort(key, kind="stable")
    if not len(ranks) or ranks.min() == ranks.max():
        return by_key
    return by_key[np.argsort(_small(ranks)[by_key], kind="stable")]


def _small(a: np.ndarray) -> np.ndarray:
    """Non-negative ints as int16 when they fit (NumPy's stable sort of them is then a radix sort)."""
    return a.astype(np.int16) if a.size and a.max() < 2**15 else a


def value_codes(f: np.ndarray) -> np.ndarray:
    """Each column of ``f`` ``(U, M)`` replaced by the rank of its value among the column's distinct values.

    ``(M, U)`` int64 (one row per objective), 0 for a column's least value: codes
    compare and tie as the values do, so sorting by them sorts by the values.
    """
    u, m = f.shape
    codes = np.zeros((m, u), dtype=np.int64)
    if u > 1:
        by_objective = np.ascontiguousarray(f.T)
        flat = (by_objective.argsort(axis=1) + u * np.arange(m)[:, None]).ravel()
        ascending = by_objective.ravel()[flat].reshape(m, u)
        running = np.zeros((m, u), dtype=np.int64)
        np.cumsum(ascending[:, 1:] != ascending[:, :-1], axis=1, out=running[:, 1:])
        codes.ravel()[flat] = running.ravel()
    return codes


def crowding_distance(f: np.ndarray, ranks: np.ndarray, *, codes: np.ndarray | None = None,
                      rows: np.ndarray | None = None) -> np.ndarray:
    """Crowding distance of every point within its front, ``(P,)`` float.

    Boundary points of each front (per objective) get ``inf``; an objective that is
    constant over a front adds nothing to that front's distances. Within a front,
    points of equal value in an objective are taken in index order (a stable sort).

    Parameters
    ----------
    f : (U, M) float ndarray
        Objectives: of the points, or of the distinct points when ``rows`` is given.
    ranks : (P,) int ndarray
        The front of each point.
    codes : (M, U) int ndarray, optional
        :func:`value_codes` of ``f``, computed here when not given. Every objective is
        sorted by (front, code) with radix sorts of small integers.
    rows : (P,) int ndarray, optional
        The row of ``f`` of each point (points of equal objectives share one); default
        ``f`` has a row per point.
    """
    u, m = f.shape
    p = len(ranks)
    if p == 0:
        return np.zeros(0)
    if codes is None:
        codes = value_codes(f)
    if rows is None:
        rows = np.arange(p)
    # Sorted by (front, objective), the fronts occupy the same positions for every objective.
    sorted_ranks = np.sort(ranks)
    start = np.ones(p, dtype=bool)
    np.not_equal(sorted_ranks[1:], sorted_ranks[:-1], out=start[1:])
    end = np.ones(p, dtype=bool)
    end[:-1] = start[1:]
    front = np.cumsum(start) - 1
    point_codes = codes[:, rows]
    width = int(point_codes.max()) + 1
    if width * (int(sorted_ranks[-1]) + 1) < 2**15:
        order = np.argsort((ranks * width + point_codes).astype(np.int16), axis=1, kind="stable")
    else:
        by_code = np.argsort(_small(point_codes), axis=1, kind="stable")
        by_front = np.argsort(_small(ranks)[by_code], axis=1, kind="stable")
        order = np.take_along_axis(by_code, by_front, axis=1)
    if _compiled.AVAILABLE:  # the rest, compiled: the same distances
        by_point = np.empty((m, p))
        _compiled.kernel("_sorted_crowding")(np.ascontiguousarray(f, dtype=float), np.asarray(rows, dtype=np.int64),
                                             np.ascontiguousarray(order, dtype=np.int64),
                                             sorted_ranks.astype(np.int64), by_point)
        return _summed(by_point, ranks)
    # order[k]: the points by (front, objective k); as flat indices into (M, U) and (M, P)
    objective = np.arange(m)[:, None]
    fk = f.T.ravel()[(rows[order] + u * objective).ravel()].reshape(m, p)
    span = fk[:, end] - fk[:, start]  # (M, fronts)
    boundary = np.where(span > 0, np.inf, 0.0)
    span[span == 0] = np.inf  # an objective constant over a front: its interior points get 0
    d = np.empty((m, p))
    # interior points: (next - previous) / span; the first and last are boundaries anyway
    np.divide(fk[:, 2:] - fk[:, :-2], span if span.shape[1] == 1 else span[:, front[1:-1]], out=d[:, 1:-1])
    bounds = np.flatnonzero(start | end)
    d[:, bounds] = boundary[:, front[bounds]]
    by_point = np.empty((m, p))
    by_point.ravel()[(order + p * objective).ravel()] = d.ravel()
    return _summed(by_point, ranks)  # fronts of one point: inf, as a boundary


def crowding_of_copies(f: np.ndarray, row_ranks: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """:func:`crowding_distance` of points that are copies of few distinct rows, ``(P,)`` float.

    Equals ``crowding_distance(f[rows], row_ranks[rows])``, computed on the rows:
    sorted by (front, objective), the copies of equal values in an objective lie
    side by side in index order, so within such a run only the first point (the
    run's lowest index) and the last (its highest) get a distance, from the
    neighbouring values; the points between get 0.

    Parameters
    ----------
    f : (R, M) float ndarray
        Objectives of the distinct rows.
    row_ranks : (R,) int ndarray
        The front of each row.
    rows : (P,) int ndarray
        The row of each point; every row has at least one point.
    """
    r, m = f.shape
    p = len(rows)
    if p == 0:
        return np.zeros(0)
    copies = np.bincount(rows, minlength=r)
    by_row = np.argsort(_small(rows), kind="stable")
    first = np.cumsum(copies) - copies
    lowest, highest = by_row[first], by_row[first + copies - 1]  # each row's first and last point
    codes = value_codes(f)
    width = int(codes.max()) + 1
    key = row_ranks * width + codes  # (M, R)
    order = np.argsort(_small(key), axis=1, kind="stable")
    if _compiled.AVAILABLE:  # the loop below, compiled: the same distances
        d = np.zeros((m, p))
        _compiled.kernel("_copies_crowding")(np.ascontiguousarray(f, dtype=float),
                                             np.asarray(row_ranks, dtype=np.int64), order, lowest, highest, copies, d)
        return _summed(d, row_ranks[rows])
    objective = np.repeat(np.arange(m), r)
    row = order.ravel()
    sorted_key = key.ravel()[(order + r * np.arange(m)[:, None]).ravel()]
    # runs of equal (front, value) per objective: the groups
    start = np.ones(m * r, dtype=bool)
    np.not_equal(sorted_key[1:], sorted_key[:-1], out=start[1:])
    start[::r] = True
    at = np.flatnonzero(start)
    low = np.minimum.reduceat(lowest[row], at)
    high = np.maximum.reduceat(highest[row], at)
    size = np.add.reduceat(copies[row], at)
    group_row, group_objective = row[at], objective[at]
    value = f[group_row, group_objective]
    front = row_ranks[group_row]
    # fronts of groups (per objective): a front starts where the objective or the front changes
    g = len(at)
    begins = np.ones(g, dtype=bool)
    begins[1:] = (group_objective[1:] != group_objective[:-1]) | (front[1:] != front[:-1])
    ends = np.ones(g, dtype=bool)
    ends[:-1] = begins[1:]
    which = np.cumsum(begins) - 1
    span = (value[ends] - value[begins])[which]
    boundary = np.where(span > 0, np.inf, 0.0)
    previous = np.empty(g)
    previous[1:] = value[:-1]
    following = np.empty(g)
    following[:-1] = value[1:]
    inner = ~(begins | ends)  # then span > 0: the front has at least three values
    span[span == 0] = 1.0  # a constant front: only its boundaries, which take boundary below
    alone = np.where(inner, (following - previous) / span, boundary)
    at_low = np.where(begins, boundary, (value - previous) / span)
    at_high = np.where(ends, boundary, (following - value) / span)
    single = size == 1
    d = np.zeros((m, p))
    d[group_objective, high] = np.where(single, alone, at_high)
    d[group_objective[~single], low[~single]] = at_low[~single]
    return _summed(d, row_ranks[rows])


def _summed(d: np.ndarray, ranks: np.ndarray) -> np.ndarray:
    """Crowding distances ``(P,)``: the objectives' ``d`` ``(M, P)`` summed in order, inf on fronts of one point."""
    out = d[0].copy()
    for k in range(1, len(d)):  # summed objective by objective, in order
        out += d[k]
    out[np.bincount(ranks)[ranks] == 1] = np.inf
    return out


def survival_order(f: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Indices of ``f`` best first (front, then larger crowding), with ranks and crowding."""
    ranks = pareto_ranks(f)
    crowd = crowding_distance(f, ranks)
    order = np.lexsort((-crowd, ranks))
    return order, ranks, crowd


def select_best(f: np.ndarray, n_best: int, *, inverse: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The first ``n_best`` indices of :func:`survival_order` and their fronts, computed lazily.

    Only the fronts the best ``n_best`` points need are ranked (:func:`truncated_ranks`)
    and only those get crowding distances (crowding is per front, so the result is
    the same as sorting everything).

    Parameters
    ----------
    f : (U, M) float ndarray
        Objectives of the distinct points.
    n_best : int
    inverse : (P,) int ndarray, optional
        The population as indices into ``f`` (duplicates share a row); ranks are
        computed on the distinct rows, crowding on the whole population, so it equals
        :func:`survival_order` of ``f[inverse]``. Default: ``f`` is the population.

    Returns
    -------
    order : (n_best,) int ndarray
        Indices into the population, best first.
    ranks : (n_best,) int ndarray
    """
    if inverse is None:
        inverse = np.arange(len(f))
        distinct_ranks = truncated_ranks(f, n_best)
    else:
        distinct_ranks = truncated_ranks(f, n_best, multiplicity=np.bincount(inverse, minlength=len(f)))
    ranks = distinct_ranks[inverse]
    if not len(ranks):
        return np.zeros(0, dtype=np.int64), ranks
    cut = np.partition(ranks, min(n_best, len(ranks)) - 1)[min(n_best, len(ranks)) - 1]
    needed = np.flatnonzero(ranks <= cut)
    # crowding needs the distinct points of those fronts only, renumbered
    kept = np.flatnonzero(distinct_ranks <= cut)
    renumber = np.zeros(len(f), dtype=np.intp)
    renumber[kept] = np.arange(len(kept))
    if 2 * len(kept) <= len(needed):  # mostly copies (the later generations)
        crowd = crowding_of_copies(f[kept], distinct_ranks[kept], renumber[inverse[needed]])
    else:
        crowd = crowding_distance(f[kept], ranks[needed], rows=renumber[inverse[needed]])
    order = needed[_front_order(-crowd, ranks[needed])][:n_best]
    return order, ranks[order]
