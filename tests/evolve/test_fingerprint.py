"""Seeded runs of :func:`mechrec.evolve.nsga2` are pinned by a hash of what they return.

The digests were computed on the engine at commit ca8e3f3; a change to the engine that alters any result for a
seed (final population, constraints, fronts or the feasible genomes it evaluated)
fails here. They depend on NumPy's random streams and floating point, so a new
NumPy may need them recomputed (after checking the change is NumPy's, not ours).
"""

import hashlib

import numpy as np
import pytest

from mechrec.evolve import Problem, nsga2
from mechrec.experiments import DetectionParams, parameterized_detections
from mechrec.model import atlas

# The benchmark's detections (benchmarks/bench_nsga2.py): Δμ_j = -0.2, Δμ_c = -0.3, all σ = 0.1.
MID = dict(dmu_joint=-0.2, sigma_tp_joint=0.1, sigma_fp_joint=0.1, dmu_connection=-0.3,
           sigma_tp_connection=0.1, sigma_fp_connection=0.1)
SIZES = {4: ("four-bar", 0.9), 8: ("watt-ternary-ground", 0.9), 12: ("eight-bar-01", 10 / 12)}


def _problem(n, seed, ground=None):
    name, precision = SIZES[n]
    truth = atlas()[name].mechanism(rng=0)
    det = parameterized_detections(truth, DetectionParams(precision, **MID), rng=seed)
    assert det.n == n
    return Problem.from_detections(det.joint_strength, det.connection_strength, det.positions, d_min=20,
                                   ground=ground)


def fingerprint(result) -> str:
    """First 16 hex digits of a SHA-256 over population, constraints, fronts and the sorted feasible genomes."""
    h = hashlib.sha256()
    feasible = result.memo.feasible()
    feasible = feasible[np.lexsort(feasible.T[::-1])] if len(feasible) else feasible
    for a in (result.population, result.satisfied, result.ranks.astype(np.int64), feasible):
        h.update(str(a.shape).encode())
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()[:16]


PINNED = {
    (4, 1, False): "53bc2e8612a43ed1",
    (8, 0, False): "9891aa6b18b090fe",
    (8, 3, False): "ecbe66a1bf00cb2d",
    (8, 5, True): "3da417e8382aaac1",
    (12, 2, False): "a7054d83f337b78b",
}


@pytest.mark.parametrize(("n", "seed", "grounded"), list(PINNED))
def test_seeded_run_is_unchanged(n, seed, grounded):
    ground = (np.arange(n) % 3 == 0) if grounded else None
    result = nsga2(_problem(n, seed, ground), rng=seed)
    assert fingerprint(result) == PINNED[n, seed, grounded]
