"""NSGA-II over joint/edge bit strings (paper §3.2, Table 1, §3.2.3).

One generation: k-tournament selection on (front, crowding) of the current
population, uniform crossover of consecutive winners, uniform mutation, then the
parents and offspring are evaluated together on freshly noised strengths (so the
noise of §3.2.3 is shared by everyone that competes in that generation), sorted
into fronts with crowding distance, and the best μ survive. The constraints (f5) do
not depend on the strengths and are computed once per genome.

The population is kept sorted best first, so a tournament winner is simply the
entrant with the smallest index.

What makes a generation cheap without changing its result: genomes are compared by
their masked bits, so each distinct hypothesis of the merged population is
evaluated and ranked once (copies share its objectives and front; crowding is over
everyone, copies included, as in the plain algorithm); only the fronts that the μ
survivors reach are ranked and crowded (:func:`mechrec.evolve._sorting.select_best`);
the survivors carry their constraints into the next generation and the other
genomes get theirs from a memo of every genome computed in the run. Selection,
crossover, mutation and noise use the random stream as documented in each
operator, so the same seed gives the same run.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from mechrec.evolve._objectives import SIGNS, Problem, _constraints, _strengths, masked_edges
from mechrec.evolve._settings import TABLE1, NSGA2Settings
from mechrec.evolve._sorting import select_best


@dataclass(frozen=True)
class RunResult:
    """Final population of one run.

    ``population`` is ``(μ, L)`` bool, best first by the last generation's sort;
    ``satisfied`` its constraints ``(μ, 4)``; ``ranks`` its fronts under that
    generation's noise.
    """

    population: np.ndarray
    satisfied: np.ndarray
    ranks: np.ndarray
    memo: ConstraintMemo | None = field(default=None, repr=False, compare=False)
    """Every distinct genome the run evaluated, with its constraints (:meth:`ConstraintMemo.feasible`)."""


_MIX = np.array([0x9E3779B97F4A7C15, 0xC2B2AE3D27D4EB4F, 0x165667B19E3779F9, 0xD6E8FEB86659FD93,
                 0xFF51AFD7ED558CCD, 0xC4CEB9FE1A85EC53, 0x94D049BB133111EB, 0xBF58476D1CE4E5B9], dtype=np.uint64)


def packed_genomes(canon: np.ndarray) -> np.ndarray:
    """Canonical genomes ``(P, L)`` bool as ``(P, W)`` uint64 words (W = ceil(L / 64))."""
    b = np.packbits(canon, axis=1)
    words = np.zeros((len(b), -(-b.shape[1] // 8) * 8), dtype=np.uint8)
    words[:, : b.shape[1]] = b
    return words.view(np.uint64)


def _distinct_words(words: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`distinct_rows` of one word per row ``(P,)``, the words being the keys.

    ``np.unique`` with first indices; when the words leave room in their high bits
    for the row index, each word is sorted with its index below it instead (one
    plain sort of distinct integers gives the same order as a stable sort).
    """
    p = len(words)
    index_bits = max(1, (p - 1).bit_length())
    if not p or int(words.max()).bit_length() + index_bits > 64:
        keys, first, inverse = np.unique(words, return_index=True, return_inverse=True)
        return first, inverse.ravel(), keys
    shift = np.uint64(index_bits)
    tagged = (words << shift) | np.arange(p, dtype=np.uint64)
    tagged.sort()
    sorted_words = tagged >> shift
    index = (tagged & np.uint64((1 << index_bits) - 1)).astype(np.intp)
    start = np.ones(p, dtype=bool)
    np.not_equal(sorted_words[1:], sorted_words[:-1], out=start[1:])
    inverse = np.empty(p, dtype=np.intp)
    inverse[index] = np.cumsum(start) - 1
    return index[start], inverse, sorted_words[start]


def _distinct_keys(keys: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``np.unique(keys, return_index=True, return_inverse=True)`` of ``(P,)`` uint64, as ``(first, inverse, keys)``.

    One unstable sort; a key's first index is the least index in its run of equal
    keys, which is what the stable sort of ``np.unique`` puts first: the same arrays,
    25-30 % faster on the study's populations.
    """
    order = keys.argsort()
    sorted_keys = keys[order]
    start = np.ones(len(keys), dtype=bool)
    np.not_equal(sorted_keys[1:], sorted_keys[:-1], out=start[1:])
    at = np.flatnonzero(start)
    inverse = np.empty(len(keys), dtype=np.intp)
    inverse[order] = np.cumsum(start) - 1
    first = np.minimum.reduceat(order, at) if len(keys) else order
    return first, inverse, sorted_keys[at]


def distinct_rows(words: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """Distinct rows of ``(P, W)`` words: ``first`` index of each, ``inverse`` and a key per distinct row.

    ``first`` holds first occurrences. One word is its own key; longer rows are
    hashed to one word and the grouping is checked against the words themselves,
    so it is exact: on a hash collision the rows are grouped by their bytes instead
    and the keys are None.
    """
    if words.shape[1] == 1:
        return _distinct_words(words[:, 0])
    mix = np.resize(_MIX, words.shape[1])
    hashed = (words * mix).sum(axis=1, dtype=np.uint64)
    hashed ^= hashed >> np.uint64(29)
    first, inverse, keys = _distinct_keys(hashed)
    if np.array_equal(words[first][inverse], words):
        return first, inverse, keys
    rows = np.ascontiguousarray(words).view(np.dtype((np.void, 8 * words.shape[1]))).ravel()
    _, first, inverse = np.unique(rows, return_index=True, return_inverse=True)
    return first, inverse.ravel(), None


class ConstraintMemo:
    """The constraints of every genome computed in a run, looked up by its masked bits.

    Constraints depend only on the masked genome (not on the noisy strengths), and
    offspring often repeat a genome seen in an earlier generation (most of them at
    small N, where there are few distinct genomes). Each batch of newly computed
    genomes is stored as a chunk sorted by key and chunks of similar size are
    merged, so a lookup searches a few sorted arrays and storing copies little; a
    lookup is exact (a genome of one word is its key; a longer one's key is a hash,
    and the bits found are checked against it).
    """

    def __init__(self, problem: Problem):
        self.problem = problem
        # (sorted keys, words or None when a genome is one word, its own key; constraints)
        self.chunks: list[tuple[np.ndarray, np.ndarray | None, np.ndarray]] = []

    def __len__(self) -> int:
        return sum(len(keys) for keys, _, _ in self.chunks)

    def lookup(self, canon: np.ndarray, words: np.ndarray, keys: np.ndarray | None) -> np.ndarray:
        """Constraints ``(U, 4)`` of distinct canonical genomes with their words and keys (:func:`distinct_rows`)."""
        n = self.problem.n
        if keys is None:  # a hash collision: compute, do not store
            return _constraints(canon[:, :n], canon[:, n:], self.problem)
        values = np.empty((len(keys), 4), dtype=bool)
        todo = np.arange(len(keys))
        for stored_keys, stored_words, stored_values in self.chunks:
            if not len(todo):
                break
            pos = np.minimum(np.searchsorted(stored_keys, keys[todo]), len(stored_keys) - 1)
            hit = stored_keys[pos] == keys[todo]
            if stored_words is not None:  # keys are hashes: check the words
                hit[hit] = (stored_words[pos[hit]] == words[todo[hit]]).all(axis=1)
            values[todo[hit]] = stored_values[pos[hit]]
            todo = todo[~hit]
        if len(todo):
            values[todo] = _constraints(canon[todo, :n], canon[todo, n:], self.problem)
            todo = todo[np.argsort(keys[todo], kind="stable")]
            self.chunks.append((keys[todo], None if words.shape[1] == 1 else words[todo], values[todo]))
            # merge equal-sized neighbours (a binary counter): O(log) chunks to search, each entry copied O(log) times
            while len(self.chunks) > 1 and len(self.chunks[-2][0]) <= 2 * len(self.chunks[-1][0]):
                (k1, w1, v1), (k2, w2, v2) = self.chunks[-2:]
                order = np.argsort(np.concatenate([k1, k2]), kind="stable")
                self.chunks[-2:] = [(np.concatenate([k1, k2])[order],
                                     None if w1 is None else np.concatenate([w1, w2])[order],
                                     np.concatenate([v1, v2])[order])]
        return values

    def feasible(self) -> np.ndarray:
        """The distinct canonical genomes stored that satisfy every constraint, ``(K, L)`` bool."""
        if not self.chunks:
            return np.zeros((0, self.problem.length), dtype=bool)
        words = np.concatenate([k[:, None] if w is None else w for k, w, _ in self.chunks])
        ok = np.concatenate([v for _, _, v in self.chunks]).all(axis=1)
        bits = np.unpackbits(np.ascontiguousarray(words[ok]).view(np.uint8), axis=1)
        return bits[:, : self.problem.length].astype(bool)

    def __call__(self, pop: np.ndarray) -> np.ndarray:
        """Constraints ``(P, 4)`` of any population (raw genomes)."""
        canon = np.concatenate(masked_edges(pop, self.problem.n), axis=1)
        words = packed_genomes(canon)
        first, inverse, keys = distinct_rows(words)
        return self.lookup(canon[first], words[first], keys)[inverse]


def _noisy(problem: Problem, sigma: float, rng: np.random.Generator):
    sj, sc = problem.joint_strength, problem.connection_strength
    if sigma == 0:
        return sj, sc
    return sj + rng.normal(0.0, sigma, sj.shape), sc + rng.normal(0.0, sigma, sc.shape)


def _bit_counts(words: np.ndarray, n: int, length: int) -> tuple[np.ndarray, np.ndarray]:
    """Numbers of joint bits and of edge bits set in each row of packed genomes ``(P, W)`` (:func:`packed_genomes`)."""
    joints = np.zeros((1, length), dtype=bool)
    joints[0, :n] = True
    joint_words = packed_genomes(joints)
    edge_words = packed_genomes(~joints)
    used = np.bitwise_count(words & joint_words), np.bitwise_count(words & edge_words)
    return tuple(u.sum(axis=1, dtype=np.int64) if u.shape[1] > 1 else u[:, 0].astype(np.int64) for u in used)


def _minimised(canon, words, n, satisfied, sj, sc) -> np.ndarray:
    """The minimised objectives ``(U, 5)`` of canonical genomes with their words and constraints ``(U, 4)``."""
    f = np.empty((len(canon), 5))
    f[:, :4] = _strengths(canon[:, :n], canon[:, n:], sj, sc, _bit_counts(words, n, canon.shape[1]))
    # the fraction of the four that hold: bools are 0/1 bytes, so a row's four are one 32-bit word
    f[:, 4] = np.bitwise_count(np.ascontiguousarray(satisfied).view(np.uint32)[:, 0]) / 4
    f *= SIGNS
    return f


class _Evaluated:
    """A population with its canonical genomes, packed words and the constraints of its first ``known`` rows."""

    def __init__(self, pop, canon, words, sat):
        self.pop, self.canon, self.words, self.sat = pop, canon, words, sat

    @classmethod
    def of(cls, pop, n):
        canon = np.concatenate(masked_edges(pop, n), axis=1)
        return cls(pop, canon, packed_genomes(canon), np.zeros((0, 4), dtype=bool))

    def __add__(self, other):
        """Rows of ``self`` then ``other``; the constraints known are those of ``self``."""
        return _Evaluated(*(np.concatenate([a, b]) for a, b in zip(
            (self.pop, self.canon, self.words), (other.pop, other.canon, other.words), strict=True)), self.sat)

    def take(self, index, sat):
        return _Evaluated(self.pop[index], self.canon[index], self.words[index], sat)


def _survivors(group: _Evaluated, mu: int, memo: ConstraintMemo, problem: Problem, sigma: float, rng):
    """The best ``mu`` of ``group`` under freshly noised strengths, best first, with their fronts.

    Distinct genomes are evaluated and ranked once; crowding is over everyone.
    The rows whose constraints ``group`` carries (the previous survivors, first)
    keep them; the others come from the memo.
    """
    first, inverse, keys = distinct_rows(group.words)
    canon = group.canon[first]
    sat = np.empty((len(first), 4), dtype=bool)
    carried = first < len(group.sat)
    sat[carried] = group.sat[first[carried]]
    new = ~carried
    sat[new] = memo.lookup(canon[new], group.words[first[new]], None if keys is None else keys[new])
    f = _minimised(canon, group.words[first], problem.n, sat, *_noisy(problem, sigma, rng))
    keep, ranks = select_best(f, mu, inverse=inverse)
    return group.take(keep, sat[inverse[keep]]), ranks


def tournament(mu: int, n_winners: int, k: int, rng: np.random.Generator) -> np.ndarray:
    """Indices of ``n_winners`` k-tournament winners from a population sorted best first.

    Entrants are drawn with replacement, so the winner (the smallest index) has
    ``P(winner >= m) = ((mu - m) / mu) ** k``; it is drawn directly by inverting
    that distribution, one uniform number per winner instead of ``k``.
    """
    u = rng.random(n_winners)
    return np.minimum((mu * (1.0 - u ** (1.0 / k))).astype(np.int64), mu - 1)


def random_bits(shape, rng: np.random.Generator) -> np.ndarray:
    """Independent fair bits of ``shape``, bool: eight from each random byte."""
    size = math.prod(shape) if isinstance(shape, tuple) else int(np.prod(shape))  # math.prod: a fraction of the cost
    raw = rng.integers(0, 256, size=-(-size // 8), dtype=np.uint8)
    return np.unpackbits(raw, count=size).view(bool).reshape(shape)


def bernoulli_mask(shape, probability: float, rng: np.random.Generator) -> np.ndarray:
    """Independent bits of ``shape`` that are 1 with ``probability``, bool.

    The positions of the ones are drawn as the running sum of geometric gaps (the
    waiting times of a Bernoulli process), so the cost grows with the number of
    ones, not of bits.
    """
    size = math.prod(shape) if isinstance(shape, tuple) else int(np.prod(shape))  # math.prod: a fraction of the cost
    out = np.zeros(size, dtype=bool)
    if probability >= 1.0:
        out[:] = True
    elif probability > 0.0 and size:
        last = -1
        while last < size:
            expected = (size - last) * probability
            chunk = int(expected + 6.0 * np.sqrt(expected) + 16)
            positions = last + np.cumsum(rng.geometric(probability, size=chunk))
            out[positions[positions < size]] = True
            last = int(positions[-1])
    return out.reshape(shape)


def uniform_crossover(parents: np.ndarray, probability: float, rng: np.random.Generator) -> np.ndarray:
    """Children of consecutive parent pairs; each pair recombines with ``probability``.

    A recombined pair exchanges each bit with probability 1/2 (uniform crossover).
    """
    a, b = parents[0::2], parents[1::2]
    swap = random_bits(a.shape, rng)
    swap &= (rng.random(len(a)) < probability)[:, None]
    swap &= a ^ b  # where the parents agree an exchange changes nothing
    children = np.empty_like(parents)
    children[0::2] = a ^ swap
    children[1::2] = b ^ swap
    return children


def uniform_mutation(pop: np.ndarray, probability: float, mode: str, rng: np.random.Generator) -> np.ndarray:
    """Per-bit uniform mutation: redraw (or flip) each bit with ``probability``.

    A redrawn bit is a fair coin, so it changes with probability 1/2: 'redraw'
    flips each bit independently with ``probability / 2``, 'flip' with ``probability``.
    """
    return pop ^ bernoulli_mask(pop.shape, probability if mode == "flip" else probability / 2, rng)


def nsga2(problem: Problem, *, settings: NSGA2Settings = TABLE1, rng=None, initial=None) -> RunResult:
    """One NSGA-II run on ``problem``.

    Parameters
    ----------
    problem : Problem
    settings : NSGA2Settings
    rng : int, numpy.random.Generator or None
    initial : (K, L) bool ndarray, optional
        Genomes placed in the initial population in place of the first K random
        ones (beyond the paper: the recognizer seeds it with hypotheses read off
        the strengths, see :func:`mechrec.evolve.evidence_seeds`). The paper's
        random start is ``initial=None``.

    Returns
    -------
    RunResult
    """
    rng = np.random.default_rng(rng)
    n, length = problem.n, problem.length
    mu = settings.population_size(n)
    k = settings.tournament_size(mu)
    memo = ConstraintMemo(problem)
    pop = rng.random((mu, length)) < settings.init_probability
    if initial is not None:
        initial = np.atleast_2d(np.asarray(initial, dtype=bool))[:mu]
        if initial.shape[1] != length:
            raise ValueError(f"initial genomes have length {initial.shape[1]}, the problem needs {length}")
        pop[: len(initial)] = initial
    current, ranks = _survivors(_Evaluated.of(pop, n), mu, memo, problem, settings.noise_sigma, rng)
    for _ in range(settings.generations):
        parents = current.pop[tournament(mu, mu, k, rng)]
        children = uniform_crossover(parents, settings.crossover_probability, rng)
        children = uniform_mutation(children, settings.mutation_probability, settings.mutation, rng)
        merged = current + _Evaluated.of(children, n)
        current, ranks = _survivors(merged, mu, memo, problem, settings.noise_sigma, rng)
    return RunResult(current.pop, current.sat, ranks, memo)
