import json

import numpy as np
from PIL import Image

from mechrec.cli import main
from mechrec.vision import DetectorModel


def _dataset(tmp_path, make_four_bar, n=3):
    rng = np.random.default_rng(0)
    d = tmp_path / "data"
    d.mkdir()
    for k in range(n):
        rgb, t = make_four_bar(rng, radius=5.0)
        Image.fromarray((rgb * 255).astype(np.uint8)).save(d / f"{k:04d}.png")
        pairs = zip(t.joints, t.ground, strict=True)
        joints = [{"x": float(x), "y": float(y), "ground": bool(g)} for (x, y), g in pairs]
        ann = {"image": f"{k:04d}.png", "width": rgb.shape[1], "height": rgb.shape[0], "style": "drawn",
               "joints": joints,
               "bodies": [[0, 1], [1, 2], [2, 3]], "pin_radius": 5.0}
        (d / f"{k:04d}.json").write_text(json.dumps(ann))
    return d


def test_train_writes_a_deterministic_model(tmp_path, make_four_bar, capsys):
    d = _dataset(tmp_path, make_four_bar)
    (tmp_path / "split.txt").write_text("0000\n0001\n")
    a, b = tmp_path / "a.npz", tmp_path / "b.npz"
    for out in (a, b):
        assert main(["train", "--data", str(d), "--split", str(tmp_path / "split.txt"), "--out", str(out),
                     "--seed", "3", "--no-progress"]) == 0
    ma, mb = DetectorModel.load(a), DetectorModel.load(b)
    np.testing.assert_array_equal(ma.joint_weights, mb.joint_weights)
    assert ma.info["n_images"] == 2 and ma.info["degraded_copies"] == 1  # one degraded copy of each by default
    out = capsys.readouterr().out
    assert "trained on 2 images" in out and "joint probability = sigmoid" in out
    # an existing model is not replaced without --force
    assert main(["train", "--data", str(d), "--out", str(a), "--no-progress"]) == 2


def test_train_adds_the_connection_classifier_unless_told_not_to(tmp_path, make_four_bar, capsys):
    d = _dataset(tmp_path, make_four_bar)
    a, b = tmp_path / "a.npz", tmp_path / "b.npz"
    assert main(["train", "--data", str(d), "--out", str(a), "--no-progress"]) == 0
    assert "connection classifier" in capsys.readouterr().out
    assert main(["train", "--data", str(d), "--out", str(b), "--no-progress", "--no-links"]) == 0
    ma, mb = DetectorModel.load(a), DetectorModel.load(b)
    assert ma.links is not None and mb.links is None
    # the detector stages come from the same random stream either way
    np.testing.assert_array_equal(ma.joint_weights, mb.joint_weights)
    np.testing.assert_array_equal(ma.verifier.joint.value, mb.verifier.joint.value)


def test_bad_inputs_exit_2(tmp_path, make_four_bar, capsys):
    assert main(["train", "--data", str(tmp_path / "nowhere"), "--out", str(tmp_path / "m.npz")]) == 2
    d = _dataset(tmp_path, make_four_bar, n=1)
    (tmp_path / "split.txt").write_text("0007\n")
    assert main(["train", "--data", str(d), "--split", str(tmp_path / "split.txt"),
                 "--out", str(tmp_path / "m.npz")]) == 2
    err = capsys.readouterr().err
    assert "split.txt" in err and "0007" in err
    assert main(["train", "--data", str(d), "--out", str(tmp_path / "m.npz"), "--degraded", "-1"]) == 2
    assert "--degraded: must be at least 0" in capsys.readouterr().err
    assert not (tmp_path / "m.npz").exists()


def test_train_adds_real_figures_of_their_own_weight(tmp_path, make_four_bar, capsys):
    d = _dataset(tmp_path, make_four_bar)
    real = tmp_path / "real"
    real.mkdir()
    for k in (0, 1):  # two of the figures again, as a labelled real set
        for ext in ("png", "json"):
            (real / f"r{k}.{ext}").write_bytes((d / f"{k:04d}.{ext}").read_bytes())
        ann = json.loads((real / f"r{k}.json").read_text())
        (real / f"r{k}.json").write_text(json.dumps({**ann, "image": f"r{k}.png"}))
    (tmp_path / "test.json").write_text(json.dumps({"train": ["r1"], "test": ["r0"]}))
    out = tmp_path / "m.npz"
    assert main(["train", "--data", str(d), "--real", str(real), "--real-split", str(tmp_path / "test.json"),
                 "--real-weight", "2.5", "--out", str(out), "--no-progress", "--no-second-stage"]) == 0
    m = DetectorModel.load(out)
    assert m.info["n_images"] == 4 and m.info["n_real"] == 1 and m.info["real_weight"] == 2.5
    assert "trained on 4 images (1 real)" in capsys.readouterr().out
    assert main(["train", "--data", str(d), "--real-split", str(tmp_path / "test.json"),
                 "--out", str(tmp_path / "n.npz"), "--no-progress"]) == 2
    assert "--real-split needs --real" in capsys.readouterr().err


def test_train_fits_only_the_second_stage_on_a_given_first_stage(tmp_path, make_four_bar, capsys):
    d = _dataset(tmp_path, make_four_bar)
    base, again, other = tmp_path / "base.npz", tmp_path / "again.npz", tmp_path / "other.npz"
    assert main(["train", "--data", str(d), "--out", str(base), "--no-progress", "--seed", "1"]) == 0
    for out, seed in ((again, "2"), (other, "3")):
        assert main(["train", "--data", str(d), "--out", str(out), "--no-progress", "--seed", seed,
                     "--second-stage-from", str(base)]) == 0
    assert "second stage trained on 3 images, on the first stage" in capsys.readouterr().out
    mb, ma, mo = (DetectorModel.load(p) for p in (base, again, other))
    # the first stage and the connection classifier are the base's, bit for bit
    np.testing.assert_array_equal(ma.joint_weights, mb.joint_weights)
    np.testing.assert_array_equal(ma.ground_weights, mb.ground_weights)
    np.testing.assert_array_equal(ma.links.trees.value, mb.links.trees.value)
    # the second stage is fitted anew: another seed, other trees
    assert not np.array_equal(ma.verifier.joint.value, mo.verifier.joint.value)
    assert ma.info["second_stage_training"]["seed"] == 2 and ma.info["joint_windows"] == mb.info["joint_windows"]
    # a model without a second stage lends none, and the two flags contradict each other
    paper = tmp_path / "paper.npz"
    assert main(["train", "--data", str(d), "--out", str(paper), "--no-progress", "--no-second-stage"]) == 0
    assert main(["train", "--data", str(d), "--out", str(tmp_path / "x.npz"), "--no-progress",
                 "--second-stage-from", str(paper)]) == 2
    assert "paper.npz" in capsys.readouterr().err
    assert main(["train", "--data", str(d), "--out", str(tmp_path / "y.npz"), "--no-progress",
                 "--second-stage-from", str(base), "--no-second-stage"]) == 2
    assert main(["train", "--data", str(d), "--out", str(tmp_path / "z.npz"), "--no-progress",
                 "--second-stage-from", str(tmp_path / "nowhere.npz")]) == 2
    assert not any((tmp_path / n).exists() for n in ("x.npz", "y.npz", "z.npz"))
