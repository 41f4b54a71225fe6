import json

import numpy as np
import pandas as pd
import pytest

from mechrec.errors import InputError
from mechrec.experiments._real import group_measures, read_folds, source_folds


def _rows(counts):
    return [{"id": f"{repo.replace('/', '-')}-{k}", "repository": repo} for repo, n in counts.items()
            for k in range(n)]


def test_folds_keep_each_owner_in_one_part_and_balance_the_sizes():
    rows = _rows({"a/x": 5, "a/y": 2, "b/z": 4, "c/w": 3, "d/v": 3, "e/u": 1, "t/q": 4})
    spec = source_folds(rows, k=3, test_sources=["t"])
    assert spec["test"] == [f"t-q-{k}" for k in range(4)]
    owner_part = {}
    for k, fold in enumerate(spec["folds"]):
        for stem in fold:
            owner_part.setdefault(spec["sources"][stem].split("/")[0], set()).add(k)
    assert all(len(parts) == 1 for parts in owner_part.values())
    assert "t" not in owner_part
    # owner a has 7 images: alone in one fold; the other 11 split 4+3 / 3+1 or similar, never above 7
    assert sorted(len(f) for f in spec["folds"]) == [5, 6, 7]
    assert source_folds(rows, k=3, test_sources=["t"]) == spec
    with pytest.raises(ValueError, match="not in the manifest: nobody"):
        source_folds(rows, k=3, test_sources=["nobody"])


def test_read_folds_refuses_an_owner_in_two_parts(tmp_path):
    path = tmp_path / "folds.json"
    path.write_text(json.dumps({"sources": {"i1": "a/x", "i2": "a/y", "i3": "b/z"},
                                "folds": [["i1", "i3"], ["i2"]], "test": []}))
    with pytest.raises(InputError, match="source 'a' has images in two parts"):
        read_folds(path)
    path.write_text(json.dumps({"sources": {}, "folds": [["i1"], ["i1"]]}))
    with pytest.raises(InputError, match="image 'i1' is in two parts"):
        read_folds(path)
    path.write_text(json.dumps({"folds": "i1"}))
    with pytest.raises(InputError, match="'folds' is a list of lists"):
        read_folds(path)


def test_group_measures_count_a_run_under_each_of_its_tags():
    frame = pd.DataFrame({"image": ["A", "A", "B", "B"], "rank": [1, 3, -1, 1],
                          "conventions": ["dots;labels", "dots;labels", "labels", "labels"]})
    rows = {r["group"]: r for r in group_measures(frame, "conventions", multi=True)}
    assert rows["dots"]["images"] == 1 and rows["dots"]["success"] == 1.0 and rows["dots"]["top1"] == 0.5
    assert rows["labels"]["images"] == 2 and rows["labels"]["success"] == 0.75
    assert rows["labels"]["top5"] == 0.75


def test_each_fold_is_scored_by_a_model_trained_without_it(tmp_path, monkeypatch):
    from dataclasses import replace

    from PIL import Image

    import mechrec.vision._stages as stages
    from mechrec.experiments._vision import run_vision_folds
    from mechrec.model import save_annotation
    from mechrec.synth import render_example
    from mechrec.vision import DetectorModel, default_model_path

    data, synth = tmp_path / "real", tmp_path / "synth"
    for folder, names in ((data, ("a", "b", "c")), (synth, ("s",))):
        folder.mkdir()
        for k, name in enumerate(names):
            image, ann = render_example("four-bar", style="schematic", rng=k + 10 * len(names), width=640,
                                        height=480)
            Image.fromarray(image).save(folder / f"{name}.png")
            save_annotation(folder / f"{name}.json", replace(ann, image=f"{name}.png", style="schematic",
                                                             extra={"conventions": ["line-schematic"]}))
    folds = tmp_path / "folds.json"
    folds.write_text(json.dumps({"sources": {"a": "x/1", "b": "y/1", "c": "z/1"}, "folds": [["a"], ["b", "c"]]}))
    trained, bases = [], []

    def fake_train(images, **kw):
        trained.append(sorted((im.name, im.weight) for im in images))
        bases.append(kw.get("base"))
        return DetectorModel.load(default_model_path())

    monkeypatch.setattr(stages, "train_detector", fake_train)
    info = run_vision_folds(data, folds, tmp_path / "out", runs=1, synthetic=synth, workers=0, progress=False)
    assert trained == [[("b", 3.0), ("c", 3.0), ("s", 1.0)], [("a", 3.0), ("s", 1.0)]]  # real figures count 3
    assert all((tmp_path / "out" / f"fold-{k}" / "model.npz").is_file() for k in (1, 2))
    md = info["table3"].read_text()
    assert "| fold 1 | 1 |" in md and "| fold 2 | 2 |" in md and "| line-schematic | 3 |" in md
    assert info["n_runs"] == 3
    run_vision_folds(data, folds, tmp_path / "out", runs=1, synthetic=synth, workers=0, progress=False)
    assert len(trained) == 2  # the fold models are reused: a study resumes
    diagnosis = json.loads((tmp_path / "out" / "diagnosis.json").read_text())
    assert sorted(diagnosis) == ["a", "b", "c"] and diagnosis["a"]["true_joints"] == 4
    # a second study beside the first: every measure as baseline -> this study
    again = run_vision_folds(data, folds, tmp_path / "again", runs=1, model=default_model_path(), workers=0,
                             progress=False, baseline=tmp_path / "out")
    comparison = again["comparison"].read_text()
    assert "| all | 3 |" in comparison and "| fold 2 | 2 |" in comparison and "| line-schematic | 3 |" in comparison
    assert comparison.count("→") >= 3 * 5
    assert "## Beside the baseline" in again["table3"].read_text()
    # fold models that fit only the second stage get the given model to keep the first of
    assert bases == [None, None]
    run_vision_folds(data, folds, tmp_path / "second", runs=1, synthetic=synth, workers=0, progress=False,
                     second_stage_from=default_model_path())
    assert len(bases) == 4 and all(b is not None for b in bases[2:])
    np.testing.assert_array_equal(bases[2].joint_weights, DetectorModel.load(default_model_path()).joint_weights)

    with pytest.raises(InputError, match="no results"):
        run_vision_folds(data, folds, tmp_path / "x", runs=1, model=default_model_path(), baseline=tmp_path)


def test_group_measures_give_the_detectors_recall_and_precision_over_the_groups_images():
    frame = pd.DataFrame({"image": ["A", "B", "C"], "rank": [1, -1, 2], "style": ["plot", "plot", "cad"]})
    diagnosis = {"A": {"true_joints": 4, "missed_joints": 0, "detections": 8},
                 "B": {"true_joints": 6, "missed_joints": 2, "detections": 4},
                 "C": {"true_joints": 4, "missed_joints": 1, "detections": 3}}
    rows = {r["group"]: r for r in group_measures(frame, "style", diagnosis=diagnosis)}
    assert rows["plot"]["recall"] == 0.8 and rows["plot"]["precision"] == 8 / 12
    assert rows["cad"]["recall"] == 0.75 and rows["cad"]["precision"] == 1.0
