"""The parameterized-detection study (paper §4.2.1, Figures 4 and 5).

The full study: every 7-tuple of Table 2 (2,916) × 4 nonisomorphic mechanisms ×
5 random strength sets × 2 independent NSGA-II runs = 116,640 runs. Runs are
numbered in that order (the run index varying fastest); run ``r`` of strength set
``s = task_id // 2`` uses

* detections drawn with ``SeedSequence(seed, spawn_key=(s,))``, and
* NSGA-II seeded with ``SeedSequence(seed, spawn_key=(s, r))`` (a child of it),

which is what ``SeedSequence(seed).spawn(...)`` would give, so any run can be
replayed alone from the ``seed`` and ``spawn_key`` recorded with its result.
``sample`` runs the first K runs of a seeded permutation of all of them, so a
larger sample with the same seed extends a smaller one.

A run succeeds when the truth is among its post-processed candidates
(:func:`mechrec.model.first_match`); ``match_rank`` is its 1-based rank there.
"""

from __future__ import annotations

import json
import time
from dataclasses import asdict
from functools import cache
from pathlib import Path

import numpy as np

from mechrec.errors import InputError
from mechrec.evolve import TABLE1, Problem, optimise, to_candidates
from mechrec.experiments._detections import (
    DetectionParams,
    ParameterizedSettings,
    parameterized_detections,
    table2_grid,
)
from mechrec.experiments._runner import ResultStore, dask_client, run_tasks
from mechrec.model import Mechanism, atlas, first_match, scaled_d_min

MECHANISMS = ("four-bar", "watt-ternary-ground", "stephenson-ternary-ground", "eight-bar-01")
"""The four nonisomorphic mechanisms: a four-bar, a Watt and a Stephenson six-bar, an eight-bar."""
POSE_SEED = 0
"""Seed of the fixed generic pose of each mechanism (:meth:`Topology.mechanism`)."""
SETS_PER_TUPLE = 5
RUNS_PER_SET = 2
DETECTION = ParameterizedSettings()


@cache
def truth_mechanism(name: str) -> Mechanism:
    return atlas()[name].mechanism(rng=POSE_SEED, width=DETECTION.width, height=DETECTION.height)


@cache
def _grid() -> tuple[DetectionParams, ...]:
    return tuple(table2_grid())


def n_runs() -> int:
    return len(_grid()) * len(MECHANISMS) * SETS_PER_TUPLE * RUNS_PER_SET


def run_spec(task_id: int, seed: int) -> dict:
    """Everything that defines run ``task_id`` of the full study."""
    set_id, run = divmod(int(task_id), RUNS_PER_SET)
    rest, strength_set = divmod(set_id, SETS_PER_TUPLE)
    tuple_index, mech = divmod(rest, len(MECHANISMS))
    if not 0 <= tuple_index < len(_grid()):
        raise ValueError(f"task id {task_id} outside the study")
    return {"task_id": int(task_id), "tuple_index": int(tuple_index), "mechanism": MECHANISMS[mech],
            "strength_set": int(strength_set), "run": int(run), "seed": int(seed), "set_id": int(set_id)}


def study_specs(seed: int, sample: int | None = None) -> list[dict]:
    """Specs of the whole study or of a seeded sample of ``sample`` runs (sorted by id)."""
    total = n_runs()
    if sample is None or sample >= total:
        ids = np.arange(total)
    else:
        order = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(2**32,))).permutation(total)
        ids = np.sort(order[:sample])
    return [run_spec(int(t), seed) for t in ids]


def run_one(spec: dict, *, settings=TABLE1) -> dict:
    """One run of the study: detections, NSGA-II, post-processing, success."""
    start = time.perf_counter()
    params = _grid()[spec["tuple_index"]]
    truth = truth_mechanism(spec["mechanism"])
    det = parameterized_detections(truth, params, settings=DETECTION,
                                   rng=np.random.SeedSequence(spec["seed"], spawn_key=(spec["set_id"],)))
    d_min = scaled_d_min(DETECTION.width, DETECTION.height)
    problem = Problem.from_detections(det.joint_strength, det.connection_strength, det.positions, d_min=d_min)
    run_seed = np.random.SeedSequence(spec["seed"], spawn_key=(spec["set_id"], spec["run"]))
    genomes, f = optimise(problem, settings=settings, runs=1, rng=np.random.default_rng(run_seed))
    # Only hypotheses with as many joints and edges as the truth can equal it (a candidate's edges are its
    # genome's: every edge lies in a maximal clique); skip building the rest.
    same_size = (genomes[:, :det.n].sum(axis=1) == truth.n_joints) & (genomes[:, det.n:].sum(axis=1)
                                                                      == len(truth.edges))
    cands = to_candidates(genomes[same_size], f[same_size], det.positions)
    positions = np.flatnonzero(same_size)
    k = first_match([c.mechanism for c in cands], truth)
    row = dict(spec)
    row.update(zip(DetectionParams.names(), params.as_tuple(), strict=True))
    row.update({
        "spawn_key": f"{spec['set_id']},{spec['run']}",
        "n_detections": int(det.n),
        "n_candidates": len(genomes),
        "success": k is not None,
        "match_rank": 0 if k is None else int(positions[k - 1]) + 1,
        "seconds": time.perf_counter() - start,
    })
    return row


def run_batch(batch: list[dict]) -> list[dict]:
    """The Dask task: a batch of run specs to result rows."""
    return [run_one(spec) for spec in batch]


def _check_study_file(out: Path, seed: int):
    meta = {"study": "parameterized", "seed": int(seed), "mechanisms": list(MECHANISMS), "pose_seed": POSE_SEED,
            "detection_settings": asdict(DETECTION), "nsga2_settings": asdict(TABLE1)}
    path = out / "study.json"
    if path.exists():
        try:
            old = json.loads(path.read_text())
        except (OSError, ValueError) as exc:
            raise InputError(f"unreadable study file ({exc})", path=path) from None
        if old != meta:
            raise InputError(f"holds a different study (seed {old.get('seed')!r}); use another --out", path=path)
    else:
        path.write_text(json.dumps(meta, indent=2) + "\n")
    return meta


def run_parameterized(out, *, seed: int = 0, sample: int | None = None, scheduler: str | None = None,
                      workers: int = 2, batch_size: int = 10, progress: bool = True) -> dict:
    """Run (or resume) the study into ``out`` and return a summary dict.

    ``workers=0`` runs in-process without Dask.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    _check_study_file(out, seed)
    store = ResultStore(out / "results")
    specs = study_specs(seed, sample)
    start = time.perf_counter()
    if workers == 0 and not scheduler:
        ran = run_tasks(run_batch, specs, store, batch_size=batch_size, progress=progress, desc="runs")
    else:
        with dask_client(scheduler, workers=max(1, workers)) as client:
            ran = run_tasks(run_batch, specs, store, batch_size=batch_size, client=client, progress=progress,
                            desc="runs")
    elapsed = time.perf_counter() - start
    return {"runs_requested": len(specs), "runs_now": ran, "seconds_now": elapsed,
            "runs_per_second": ran / elapsed if ran and elapsed > 0 else None}
