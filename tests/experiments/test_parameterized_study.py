"""The parameterized study: specs, seeds, one run, Dask = in-process, resume, report."""

import numpy as np
import pandas as pd
import pytest

from mechrec.experiments import (
    MECHANISMS,
    ResultStore,
    dask_client,
    n_runs,
    run_batch,
    run_one,
    run_spec,
    run_tasks,
    sensitivity,
    study_specs,
    write_report,
)
from mechrec.experiments._parameterized import _grid


def _cheap(seed, k):
    """k runs of the study with precision 0.9 on the four-bar or a six-bar (fast)."""
    out = []
    for t in range(0, n_runs(), 997):
        spec = run_spec(t, seed)
        if _grid()[spec["tuple_index"]].precision == 0.9 and spec["mechanism"] != "eight-bar-01":
            out.append(spec)
        if len(out) == k:
            return out
    raise AssertionError("not enough cheap runs")


def test_study_size_and_ids():
    assert n_runs() == 2916 * 4 * 5 * 2 == 116_640
    assert len(MECHANISMS) == 4
    last = run_spec(n_runs() - 1, 0)
    assert (last["tuple_index"], last["mechanism"], last["strength_set"], last["run"]) == (2915, "eight-bar-01", 4, 1)
    with pytest.raises(ValueError):
        run_spec(n_runs(), 0)


def test_sample_is_seeded_and_nested():
    a = [s["task_id"] for s in study_specs(3, 50)]
    assert a == [s["task_id"] for s in study_specs(3, 50)]
    assert set(a) < {s["task_id"] for s in study_specs(3, 200)}
    assert a != [s["task_id"] for s in study_specs(4, 50)]


def test_one_run_is_replayable():
    spec = _cheap(0, 1)[0]
    a, b = run_one(spec), run_one(spec)
    a.pop("seconds"), b.pop("seconds")
    assert a == b
    assert a["spawn_key"] == f"{spec['set_id']},{spec['run']}" and a["seed"] == 0
    assert a["success"] == (a["match_rank"] > 0)


@pytest.mark.slow
def test_dask_and_in_process_give_identical_results(tmp_path):
    specs = _cheap(1, 4)
    local = ResultStore(tmp_path / "a")
    run_tasks(run_batch, specs, local, batch_size=2, progress=False)
    remote = ResultStore(tmp_path / "b")
    with dask_client(workers=1, processes=False) as client:
        run_tasks(run_batch, specs, remote, batch_size=2, client=client, progress=False)
    a = local.read().drop(columns="seconds").sort_values("task_id").reset_index(drop=True)
    b = remote.read().drop(columns="seconds").sort_values("task_id").reset_index(drop=True)
    pd.testing.assert_frame_equal(a, b)


def _fake_results(n=400, seed=0):
    rng = np.random.default_rng(seed)
    specs = study_specs(seed, n)
    rows = []
    for s in specs:
        p = _grid()[s["tuple_index"]]
        rows.append({**s, **dict(zip(("precision", "dmu_joint", "sigma_tp_joint", "sigma_fp_joint", "dmu_connection",
                                      "sigma_tp_connection", "sigma_fp_connection"), p.as_tuple(), strict=True)),
                     # success driven by the connection offset only
                     "success": bool(rng.random() < (0.9 if p.dmu_connection < 0 else 0.05)),
                     "match_rank": 1, "seconds": 0.1})
    return pd.DataFrame(rows)


def test_sensitivity_finds_the_driving_parameter():
    sens = sensitivity(_fake_results())
    assert sens["dmu_connection"] == 1.0
    assert max(v for k, v in sens.items() if k != "dmu_connection") < 0.5


def test_report_files(tmp_path):
    paths = write_report(_fake_results(), tmp_path, seed=0, total_runs=n_runs(), throughput=2.0)
    assert [p.name for p in paths] == ["figure4.png", "figure5.png", "summary.md"]
    assert all(p.stat().st_size > 1000 for p in paths[:2])
    text = paths[2].read_text()
    assert "Connection-strength parameters dominate" in text and "16.2 h" in text


def test_match_rank_is_the_rank_among_all_candidates():
    """run_one matches only the candidates with the truth's numbers of joints and edges: the same rank."""
    from mechrec.evolve import TABLE1, Problem, optimise, to_candidates
    from mechrec.experiments import parameterized_detections
    from mechrec.experiments._parameterized import DETECTION, truth_mechanism
    from mechrec.model import first_match, scaled_d_min

    ranks = []
    for spec in [run_spec(t, 0) for t in (87, 39684, 77888, 39685)] + _cheap(1, 3):  # ranks 7, 10, 1, 0 ...
        truth = truth_mechanism(spec["mechanism"])
        det = parameterized_detections(truth, _grid()[spec["tuple_index"]], settings=DETECTION,
                                       rng=np.random.SeedSequence(spec["seed"], spawn_key=(spec["set_id"],)))
        problem = Problem.from_detections(det.joint_strength, det.connection_strength, det.positions,
                                          d_min=scaled_d_min(DETECTION.width, DETECTION.height))
        rng = np.random.default_rng(np.random.SeedSequence(spec["seed"], spawn_key=(spec["set_id"], spec["run"])))
        genomes, f = optimise(problem, settings=TABLE1, runs=1, rng=rng)
        k = first_match([c.mechanism for c in to_candidates(genomes, f, det.positions)], truth)
        ranks.append(0 if k is None else k)
        assert run_one(spec)["match_rank"] == ranks[-1]
    assert ranks[:3] == [7, 10, 1]
