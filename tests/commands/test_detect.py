import json

import numpy as np
from PIL import Image

from mechrec.cli import main


def _png(tmp_path, rgb, name="fig.png"):
    p = tmp_path / name
    Image.fromarray((np.clip(rgb, 0, 1) * 255).astype(np.uint8)).save(p)
    return p


def test_detect_writes_detections_and_heatmap(tmp_path, drawn_set, make_four_bar, capsys):
    _, model = drawn_set
    mpath = model.save(tmp_path / "m.npz")
    rgb, truth = make_four_bar(np.random.default_rng(3), radius=5.0)
    img = _png(tmp_path, rgb)
    out, heat = tmp_path / "d.json", tmp_path / "h.png"
    assert main(["detect", str(img), "--model", str(mpath), "--json", str(out), "--heatmap", str(heat)]) == 0
    doc = json.loads(out.read_text())
    joints = doc["detections"]["joints"]
    assert doc["width"] == rgb.shape[1] and len(joints) >= len(truth.joints)
    assert {"x", "y", "strength", "ground_strength", "radius"} <= set(joints[0])
    assert Image.open(heat).size[0] > 100
    assert f"{len(joints)} joints" in capsys.readouterr().out
    # never overwritten silently
    assert main(["detect", str(img), "--model", str(mpath), "--json", str(out)]) == 2


def test_not_an_image_exits_2_with_one_line(tmp_path, capsys):
    bad = tmp_path / "notes.png"
    bad.write_text("this is text, not a picture\n")
    assert main(["detect", str(bad)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "notes.png" in err and err.startswith("mechrec: error:")


def test_blank_page_has_no_joints_with_the_shipped_model(tmp_path, capsys):
    img = _png(tmp_path, np.ones((300, 400, 3)))
    assert main(["detect", str(img)]) == 0
    assert ": 0 joints" in capsys.readouterr().out
