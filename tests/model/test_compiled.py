"""The optional compiled kernels equal the NumPy code they replace (seeded random inputs)."""

import numpy as np
import pytest

from mechrec.model import _compiled
from mechrec.model._genome import edge_bodies


@pytest.mark.parametrize("n", [2, 3, 5, 8, 9, 14, 20, 31])
def test_body_counts_equal_edge_bodies(n):
    rng = np.random.default_rng(n)
    e = n * (n - 1) // 2
    for density in (0.0, 0.1, 0.3, 0.5, 0.8, 1.0):
        edges = rng.random((200, e)) < density
        n_bodies, counts = _compiled.body_counts(edges, n)
        bodies = edge_bodies(edges, n)
        assert n_bodies.dtype == np.int64 and counts.dtype == np.int64
        np.testing.assert_array_equal(n_bodies, bodies.n_bodies)
        np.testing.assert_array_equal(counts, bodies.counts)


@pytest.mark.parametrize("n", [4, 7, 10])
def test_kernel_itself_equals_edge_bodies(n):
    """The kernel as run (compiled with Numba, plain Python without) on small graphs."""
    rng = np.random.default_rng(100 + n)
    edges = rng.random((40, n * (n - 1) // 2)) < 0.5
    n_bodies, counts = np.zeros(40, np.int64), np.zeros((40, n), np.int64)
    run = _compiled.kernel("_body_counts") if _compiled.available() else _compiled._body_counts
    run(_compiled._packed_edges(edges), n, n_bodies, counts)
    bodies = edge_bodies(edges, n)
    np.testing.assert_array_equal(n_bodies, bodies.n_bodies)
    np.testing.assert_array_equal(counts, bodies.counts)


def test_swar_popcount():
    values = [0, 1, 2, 3, 255, 2**40 + 7, 2**62 - 1, *np.random.default_rng(0).integers(0, 2**62, 50).tolist()]
    assert [_compiled._swar_popcount(v) for v in values] == [bin(v).count("1") for v in values]


@pytest.mark.skipif(not _compiled.AVAILABLE, reason="Numba not installed")
@pytest.mark.parametrize("seed", range(8))
def test_front_ranks_equal_moocore_where_needed(seed):
    """Exact fronts up to the cut, the cut + 1 beyond: with ties, equal rows and weights, as truncated_ranks."""
    from mechrec.evolve._sorting import pareto_ranks

    rng = np.random.default_rng(seed)
    p = int(rng.integers(1, 700))
    f = rng.random((p, 5)) if seed % 2 else rng.integers(0, 5, size=(p, 5)).astype(float)
    f[rng.integers(0, p, p // 4)] = f[rng.integers(0, p, p // 4)]  # equal rows
    weight = rng.integers(1, 4, p)
    full = pareto_ranks(f)
    points = np.repeat(np.arange(p), weight)
    for n_best in (1, 17, p // 2 + 1, int(weight.sum()), int(weight.sum()) + 5):
        ranks = _compiled.front_ranks(f, n_best, weight)
        cut = np.sort(full[points])[min(n_best, len(points)) - 1]
        exact = full <= cut
        np.testing.assert_array_equal(ranks[exact], full[exact])
        assert (ranks[~exact] == cut + 1).all()


def _objectives(rng, n: int, seed: int) -> np.ndarray:
    """``n`` random 5-objective rows: on a coarse grid (many ties) for most seeds, continuous for every third."""
    return rng.integers(0, 1 + seed, size=(n, 5)).astype(float) / 7 if seed % 3 else rng.random((n, 5))


@pytest.mark.skipif(not _compiled.AVAILABLE, reason="Numba not installed")
@pytest.mark.parametrize("seed", range(10))
def test_copies_crowding_equals_numpy(seed, monkeypatch):
    """crowding_of_copies compiled and in NumPy: bit-for-bit the same distances (ties, copies, constant fronts)."""
    from mechrec.evolve import _sorting

    rng = np.random.default_rng(seed)
    r = int(rng.integers(1, 300))
    f = _objectives(rng, r, seed)
    f[:, 4] = -rng.integers(0, 5, r) / 4
    row_ranks = rng.integers(0, 1 + seed % 4, r)
    rows = rng.permutation(np.r_[np.arange(r), rng.integers(0, r, int(rng.integers(0, 3 * r)))])
    compiled = _sorting.crowding_of_copies(f, row_ranks, rows)
    monkeypatch.setattr(_compiled, "AVAILABLE", False)
    numpy = _sorting.crowding_of_copies(f, row_ranks, rows)
    np.testing.assert_array_equal(compiled, numpy)
    assert compiled.tobytes() == numpy.tobytes()


@pytest.mark.skipif(not _compiled.AVAILABLE, reason="Numba not installed")
@pytest.mark.parametrize("seed", range(10))
def test_sorted_crowding_equals_numpy(seed, monkeypatch):
    """crowding_distance compiled and in NumPy: bit-for-bit the same distances (ties, shared rows, one-point fronts)."""
    from mechrec.evolve import _sorting

    rng = np.random.default_rng(seed)
    u = int(rng.integers(1, 300))
    f = _objectives(rng, u, seed)
    rows = rng.integers(0, u, int(rng.integers(1, 2 * u))) if seed % 2 else None
    p = u if rows is None else len(rows)
    ranks = rng.integers(0, 1 + seed % 5, p) if seed != 3 else np.arange(p)  # seed 3: every front one point
    compiled = _sorting.crowding_distance(f, ranks, rows=rows)
    monkeypatch.setattr(_compiled, "AVAILABLE", False)
    numpy = _sorting.crowding_distance(f, ranks, rows=rows)
    assert compiled.tobytes() == numpy.tobytes()


def test_numba_is_imported_on_first_use_only():
    """``import mechrec`` does not import Numba (0.3 s); the first kernel call decides."""
    import subprocess
    import sys

    code = ("import sys, mechrec.evolve, mechrec.model._compiled as c; print('numba' in sys.modules); "
            "c.available(); print(c.AVAILABLE == ('numba' in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    assert out == ["False", "True"]
