"""Optional compiled kernels (Numba), each with the pure-NumPy function it equals.

Installed with the ``fast`` extra (``pip install mechrec[fast]``); without Numba,
or with the environment variable ``MECHREC_NO_NUMBA`` set to a non-empty value
other than ``0``, :func:`available` (and ``AVAILABLE``) is False and the callers use
their NumPy code; so it is in a process that called :func:`prefer_plain` (a command
on one figure) unless ``MECHREC_NO_NUMBA`` is ``0``. Every kernel returns exactly what its NumPy counterpart returns:
the clique search and the fronts work on integers and booleans and only compare
floats, and the crowding kernels do the same subtractions and divisions as the
NumPy code, summed in the same order, so there is no rounding to differ in; the
tests compare them on seeded random inputs.

Compiled code is cached beside this file when the directory is writable
(``cache=True``), so a process pays the compilation (≈ 3 s) once per installation,
not once per run.
"""

from __future__ import annotations

import os

import numpy as np

KERNELS = ("_body_counts", "_front_ranks", "_copies_crowding", "_sorted_crowding")
"""The functions below that are compiled (each also runs as plain Python, slowly, without Numba)."""

_compiled: dict = {}


def available() -> bool:
    """Whether the compiled kernels are in use: Numba importable and not switched off (decided once, on first use).

    Numba is imported here, not with the package: it takes 0.3 s, which commands that
    never reach a kernel (and ``import mechrec``) do not pay. The module attribute
    ``AVAILABLE`` is the same answer.
    """
    g = globals()
    if "AVAILABLE" not in g:
        g["AVAILABLE"] = os.environ.get("MECHREC_NO_NUMBA", "") in ("", "0") and _compile()
    return g["AVAILABLE"]


def prefer_plain() -> None:
    """Use the NumPy code in this process, unless ``MECHREC_NO_NUMBA=0`` asks for the kernels (or they are in use).

    For commands that recognise one figure: importing Numba and loading the cached
    kernels costs a process more than they save on one figure
    (``benchmarks/RESULTS.md``); a batch, a study or the web server keeps them.
    The results are the same either way.
    """
    g = globals()
    if "AVAILABLE" not in g and os.environ.get("MECHREC_NO_NUMBA") != "0":
        g["AVAILABLE"] = False


def __getattr__(name):
    if name == "AVAILABLE":
        return available()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def kernel(name: str):
    """The compiled form of kernel ``name`` (one of :data:`KERNELS`); only when :func:`available`."""
    return _compiled[name]


def _compile() -> bool:
    """Compile the kernels with Numba (lazily: each on its first call); False when Numba cannot be imported."""
    try:
        import numba
        from numba.extending import intrinsic
    except Exception:  # not installed, or not importable beside this NumPy: the NumPy code is used
        return False

    @intrinsic
    def _ctpop(typingctx, x):
        """The CPU's population count of an int64 (LLVM ``ctpop``)."""

        def codegen(context, builder, signature, args):
            return builder.ctpop(args[0])

        return numba.types.int64(numba.types.int64), codegen

    global _popcount, _pivot, _run_end
    _popcount = _ctpop  # the kernels read it when they are compiled; the plain-Python forms need Numba off
    _pivot = numba.njit(cache=True, nogil=True)(_pivot)  # functions the kernels call, so compiled before them
    _run_end = numba.njit(cache=True, nogil=True)(_run_end)
    for name in KERNELS:
        _compiled[name] = numba.njit(cache=True, nogil=True)(globals()[name])
    return True


def _swar_popcount(x):
    """Number of set bits of a non-negative int64 (a SWAR sum: Numba has no popcount of its own)."""
    x = x - ((x >> 1) & 0x5555555555555555)
    x = (x & 0x3333333333333333) + ((x >> 2) & 0x3333333333333333)
    x = (x + (x >> 4)) & 0x0F0F0F0F0F0F0F0F
    x += x >> 8
    x += x >> 16
    x += x >> 32
    return x & 0x7F


_popcount = _swar_popcount


def _pivot(either, within, nbr):
    """Tomita's pivot: the joint of the bit set ``either`` with most neighbours
    (``nbr``, one bit set a joint) in the bit set ``within``; the lowest on ties."""
    best, pivot = -1, 0
    while either != 0:
        low = either & -either
        v = _popcount(low - 1)
        c = _popcount(within & nbr[v])
        if c > best:
            best, pivot = c, v
        either ^= low
    return pivot


def _run_end(f, order, k, t):
    """End (exclusive) of the run of points, in ``order`` from position ``t``, that share
    objective ``k``'s value ``f[order[t], k]``."""
    u = t + 1
    while u < len(order) and f[order[u], k] == f[order[t], k]:
        u += 1
    return u


def _body_counts(words, n, n_bodies, counts):
    """Fill ``n_bodies`` ``(P,)`` and ``counts`` ``(P, N)`` (zeroed) with the maximal cliques of each graph.

    ``words`` ``(P, W)`` uint64: each graph's edge bits (genome order) packed least
    significant first, with a zero word after the last (:func:`_packed_edges`): the
    neighbours of joint a above it are one field of ``n - 1 - a`` bits.

    Bron-Kerbosch with Tomita's pivot (the joint of P or X with most neighbours in
    P), depth first with an explicit stack of bit masks per graph; the cliques are
    those of :func:`mechrec.model._genome.edge_bodies` (a graph's maximal cliques
    do not depend on the order they are found in).
    """
    p = words.shape[0]
    nbr = np.zeros(n, np.int64)
    clique = np.zeros(n + 2, np.int64)
    cand = np.zeros(n + 2, np.int64)
    excl = np.zeros(n + 2, np.int64)
    branch = np.zeros(n + 2, np.int64)
    one = np.int64(1)
    for i in range(p):
        for v in range(n):
            nbr[v] = 0
        offset = 0
        for a in range(n - 1):
            length = n - 1 - a
            shift = offset & 63
            field = words[i, offset >> 6] >> np.uint64(shift)
            if shift + length > 64:
                field |= words[i, (offset >> 6) + 1] << np.uint64(64 - shift)
            field &= (np.uint64(1) << np.uint64(length)) - np.uint64(1)
            above = np.int64(field) << (a + 1)
            nbr[a] |= above
            while above != 0:  # and joint a is a neighbour of each of them
                low = above & -above
                nbr[_popcount(low - 1)] |= one << a
                above ^= low
            offset += length
        root = np.int64(0)
        for v in range(n):
            if nbr[v] != 0:
                root |= one << v
        if root == 0:
            continue
        depth = 0
        clique[0] = 0
        cand[0] = root
        excl[0] = 0
        branch[0] = root & ~nbr[_pivot(root, root, nbr)]
        while depth >= 0:
            b = branch[depth]
            if b == 0:
                depth -= 1
                continue
            low = b & -b
            branch[depth] = b ^ low
            v = _popcount(low - 1)
            nv = nbr[v]
            r = clique[depth] | low
            pc = cand[depth] & nv
            xc = excl[depth] & nv
            cand[depth] &= ~low
            excl[depth] |= low
            if pc == 0:
                if xc == 0:  # maximal
                    n_bodies[i] += 1
                    while r != 0:
                        bit = r & -r
                        counts[i, _popcount(bit - 1)] += 1
                        r ^= bit
                continue
            depth += 1
            clique[depth] = r
            cand[depth] = pc
            excl[depth] = xc
            branch[depth] = pc & ~nbr[_pivot(pc | xc, pc, nbr)]


def _front_ranks(f, orders, weight, n_best, ranks):
    """Fill ``ranks`` ``(P,)`` with the fronts of the points of ``f`` ``(P, M)`` as far as ``n_best`` need.

    ``orders`` ``(M, P)``: the points sorted by each objective (ties in any order).
    For each point the set of the points no worse in every objective is built as a
    bit set (the intersection over the objectives of a prefix of each sorted order,
    ties included), less the point's equals (found among its ties in the objective
    with the smallest largest tie): what is left are its dominators. Fronts are then
    peeled: a point is in the next front when none of its dominators is left. Every
    point after the first front at which the weights of the ranked points reach
    ``n_best`` gets that front + 1. Returns the number of fronts ranked.
    """
    m, p = orders.shape
    words = (p + 63) >> 6
    one = np.uint64(1)
    dom = np.empty((p, words), np.uint64)
    running = np.zeros(words, np.uint64)
    fewest, tie_objective = p + 1, 0
    for k in range(m):
        order = orders[k]
        for w in range(words):
            running[w] = 0
        largest = 0
        t = 0
        while t < p:
            u = _run_end(f, order, k, t)
            largest = max(largest, u - t)
            for s in range(t, u):
                q = order[s]
                running[q >> 6] |= one << np.uint64(q & 63)
            for s in range(t, u):
                q = order[s]
                if k == 0:
                    for w in range(words):
                        dom[q, w] = running[w]
                else:
                    for w in range(words):
                        dom[q, w] &= running[w]
            t = u
        if largest < fewest:
            fewest, tie_objective = largest, k
    # equal points do not dominate each other (nor a point itself): they tie in every objective
    order = orders[tie_objective]
    t = 0
    while t < p:
        u = _run_end(f, order, tie_objective, t)
        for s in range(t, u):
            q = order[s]
            for s2 in range(t, u):
                r = order[s2]
                same = True
                for k in range(m):
                    if f[q, k] != f[r, k]:
                        same = False
                        break
                if same:
                    dom[q, r >> 6] &= ~(one << np.uint64(r & 63))
        t = u
    alive = np.zeros(words, np.uint64)
    for q in range(p):
        alive[q >> 6] |= one << np.uint64(q & 63)
    rest = np.arange(p)
    n_rest = p
    members = np.empty(p, np.int64)
    filled = 0
    front = 0
    while n_rest > 0 and filled < n_best:
        n_members = 0
        n_keep = 0
        for t in range(n_rest):
            q = rest[t]
            dominated = False
            for w in range(words):
                if dom[q, w] & alive[w]:
                    dominated = True
                    break
            if dominated:
                rest[n_keep] = q
                n_keep += 1
            else:
                members[n_members] = q
                n_members += 1
                ranks[q] = front
                filled += weight[q]
        for t in range(n_members):
            q = members[t]
            alive[q >> 6] &= ~(one << np.uint64(q & 63))
        n_rest = n_keep
        front += 1
    for t in range(n_rest):
        ranks[rest[t]] = front
    return front


def _copies_crowding(f, row_ranks, order, lowest, highest, copies, d):
    """Fill ``d`` ``(M, P)`` (zeroed) with each objective's crowding distances of points that are copies of rows.

    The loop of :func:`mechrec.evolve._sorting.crowding_of_copies` after its sort:
    ``order`` ``(M, R)`` holds the rows by (front, value) per objective; each run of
    equal (front, value) is a group, its points' lowest and highest indices and its
    number of points taken from ``lowest``, ``highest`` and ``copies`` ``(R,)``. Within
    a front, the group's highest point gets (next value - previous value) / span, or
    (next - its value) / span when the group has more points, whose lowest then gets
    (its value - previous) / span; a front's first and last groups get inf at those
    ends (0 when the front is constant in the objective). The same operations on the
    same floats as the NumPy code, so the same distances.
    """
    m, r = order.shape
    start = np.empty(r + 1, np.int64)
    low = np.empty(r, np.int64)
    high = np.empty(r, np.int64)
    size = np.empty(r, np.int64)
    value = np.empty(r)
    front = np.empty(r, np.int64)
    for k in range(m):
        o = order[k]
        g = 0
        t = 0
        while t < r:  # the groups of objective k
            row = o[t]
            start[g] = t
            value[g] = f[row, k]
            front[g] = row_ranks[row]
            lo, hi, n = lowest[row], highest[row], copies[row]
            u = t + 1
            while u < r and row_ranks[o[u]] == front[g] and f[o[u], k] == value[g]:
                lo = min(lo, lowest[o[u]])
                hi = max(hi, highest[o[u]])
                n += copies[o[u]]
                u += 1
            low[g], high[g], size[g] = lo, hi, n
            g += 1
            t = u
        a = 0
        while a < g:  # the fronts: runs of groups of one front
            b = a + 1
            while b < g and front[b] == front[a]:
                b += 1
            span = value[b - 1] - value[a]
            boundary = np.inf if span > 0 else 0.0
            for h in range(a, b):
                begins = h == a
                ends = h == b - 1
                if size[h] == 1:
                    if begins or ends:
                        d[k, high[h]] = boundary
                    else:
                        d[k, high[h]] = (value[h + 1] - value[h - 1]) / span
                else:
                    d[k, high[h]] = boundary if ends else (value[h + 1] - value[h]) / span
                    d[k, low[h]] = boundary if begins else (value[h] - value[h - 1]) / span
            a = b


def _sorted_crowding(f, rows, order, sorted_ranks, d):
    """Fill ``d`` ``(M, P)`` with each objective's crowding distance of every point.

    The loop of :func:`mechrec.evolve._sorting.crowding_distance` after its sort:
    ``order`` ``(M, P)`` holds the points by (front, value) per objective (the fronts
    at the same places, ``sorted_ranks`` ``(P,)``), point ``i`` has the objectives
    ``f[rows[i]]``. A front's first and last points get inf (0 when the front is
    constant in the objective), the others (next value - previous value) / span,
    divided by inf (so 0) when the span is 0, as the NumPy code divides.
    """
    m, p = order.shape
    for k in range(m):
        o = order[k]
        a = 0
        while a < p:
            b = a + 1
            while b < p and sorted_ranks[b] == sorted_ranks[a]:
                b += 1
            span = f[rows[o[b - 1]], k] - f[rows[o[a]], k]
            boundary = np.inf if span > 0 else 0.0
            if span == 0:
                span = np.inf
            for s in range(a + 1, b - 1):
                d[k, o[s]] = (f[rows[o[s + 1]], k] - f[rows[o[s - 1]], k]) / span
            d[k, o[a]] = boundary
            d[k, o[b - 1]] = boundary
            a = b


def body_counts(edges: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Number of bodies ``(P,)`` and bodies at each joint ``(P, N)`` (int64) of graphs given by edge bits ``(P, E)``.

    Equals ``edge_bodies(edges, n).n_bodies`` and ``.counts``
    (:func:`mechrec.model._genome.edge_bodies`): compiled when :func:`available`
    (4-10× faster on the study's graphs), ``edge_bodies`` itself otherwise.
    """
    from mechrec.model._genome import edge_bodies

    if not available():
        bodies = edge_bodies(edges, n)
        return bodies.n_bodies, bodies.counts
    if n > 62:
        raise ValueError("body_counts supports at most 62 joints")
    n_bodies = np.zeros(len(edges), np.int64)
    counts = np.zeros((len(edges), n), np.int64)
    kernel("_body_counts")(_packed_edges(edges), n, n_bodies, counts)
    return n_bodies, counts


def _packed_edges(edges: np.ndarray) -> np.ndarray:
    """Edge bits ``(P, E)`` bool as ``(P, W)`` uint64, least significant bit first, a zero word after the last."""
    octets = np.packbits(edges, axis=1, bitorder="little")
    padded = np.zeros((len(octets), 8 * (octets.shape[1] // 8 + 1)), dtype=np.uint8)
    padded[:, : octets.shape[1]] = octets
    return padded.view("<u8")


def front_ranks(f: np.ndarray, n_best: int, weight: np.ndarray) -> np.ndarray:
    """Fronts (0 first, minimisation) of the points of ``f`` ``(P, M)`` as far as the best ``n_best`` need, ``(P,)``.

    Exact up to the first front at which the ``weight`` ``(P,)`` int of the points
    ranked reaches ``n_best``; every point beyond gets that front + 1, as
    :func:`mechrec.evolve._sorting.truncated_ranks` gives them when it peels. By
    bit sets of dominators (:func:`_front_ranks`): O(P² M / 64) word operations,
    faster than :func:`moocore.is_nondominated` front by front on the study's
    5-D populations. Only when :func:`available` (the caller uses moocore otherwise).
    """
    f = np.ascontiguousarray(f, dtype=float)
    p = len(f)
    ranks = np.zeros(p, dtype=np.int64)
    if p == 0:
        return ranks
    orders = np.ascontiguousarray(f.T).argsort(axis=1)
    kernel("_front_ranks")(f, orders, np.asarray(weight, dtype=np.int64), int(n_best), ranks)
    return ranks
