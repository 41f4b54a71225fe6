import json
import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

from mechrec.model import first_match, load_recognition
from mechrec.recognition import RecognitionSettings, recognize_image
from mechrec.recognition._pipeline import Prepared, optimize
from mechrec.synth import render_example
from mechrec.vision import default_model


def cli(*args, timeout=300):
    return subprocess.run([sys.executable, "-m", "mechrec", *args], capture_output=True, text=True, timeout=timeout)


def _truth_prepared(image, ann, *, learned=False):
    """The deterministic stages with perfect detections: the true joints."""
    from mechrec.vision import default_model, ink_gray, paper_normalize
    from mechrec.vision.links._connections import connection_strengths

    m = ann.mechanism
    n = m.n_joints
    gray = ink_gray(np.asarray(image, np.float32) / 255.0)
    if learned:
        conn = default_model().links.strengths(paper_normalize(gray), m.positions, np.ones(n), ann.extra["pin_radius"])
    else:
        conn = connection_strengths(gray, m.positions, np.ones(n), ann.extra["pin_radius"])
    ground = np.array([j.ground for j in m.joints])
    conn[np.ix_(ground, ground)] = 0
    return Prepared(ann.width, ann.height, m.positions, np.ones(n), np.where(ground, 1.0, -1.0),
                    np.full(n, ann.extra["pin_radius"]), conn, np.full(n, 0.9), ground, {})


@pytest.mark.parametrize(("topology", "style", "seed"), [
    ("four-bar", "schematic", 5), ("four-bar", "colour", 2), ("watt-binary-ground", "outline", 4),
    ("stephenson-ternary-ground", "plate", 8), ("eight-bar-05", "scan", 1),
])
@pytest.mark.parametrize("learned", [False, True], ids=["paper-connections", "learned-connections"])
def test_connections_optimizer_and_ranking_find_the_truth_first(topology, style, seed, learned):
    # Stages 2-4 on rendered figures, given the true joints: the truth ranks first.
    image, ann = render_example(topology, style=style, rng=seed, width=800, height=600)
    cands = optimize(_truth_prepared(image, ann, learned=learned), rng=0)
    assert first_match([c.mechanism for c in cands], ann.mechanism) == 1


def test_paper_ranking_puts_small_hypotheses_first():
    # The paper's f2-first order prefers a strong sub-mechanism over the six-bar.
    image, ann = render_example("watt-binary-ground", style="outline", rng=4, width=800, height=600)
    prep = _truth_prepared(image, ann)
    paper = optimize(prep, settings=RecognitionSettings(ranking="paper", top=None), rng=0)
    ours = optimize(prep, settings=RecognitionSettings(top=None), rng=0)
    truth = ann.mechanism
    assert first_match([c.mechanism for c in ours], truth) == 1
    assert first_match([c.mechanism for c in paper], truth) > 1


def test_end_to_end_on_a_bundled_example():
    from mechrec.model import load_annotation

    rec = recognize_image("examples/four-bar.png", rng=0)
    truth = load_annotation("examples/four-bar.json").mechanism
    rank = first_match([c.mechanism for c in rec.candidates], truth)
    assert rank is not None and rank <= 5


def test_prepare_keeps_at_least_min_joints_detections(four_bar):
    from mechrec.recognition._pipeline import prepare
    from mechrec.vision import load_image

    image = load_image(four_bar[0])
    everything = prepare(image, settings=RecognitionSettings(max_joints=50, min_probability=0.0))
    assert len(everything.xy) > 6
    # no detection is probable enough: the min_joints most probable still reach the optimizer
    for k in (0, 5, 6):
        prep = prepare(image, settings=RecognitionSettings(min_probability=1.1, min_joints=k))
        assert len(prep.xy) == k
        assert np.all(prep.probability[:-1] >= prep.probability[1:])
        np.testing.assert_array_equal(np.sort(prep.probability), np.sort(everything.probability)[::-1][:k][::-1])


def test_same_seed_same_result(four_bar):
    path, _ = four_bar
    a = recognize_image(path, rng=3)
    b = recognize_image(path, rng=3)
    assert a.candidates == b.candidates


def test_recognize_command_writes_json_and_overlay(four_bar, tmp_path):
    path, _ann = four_bar
    out, ov = tmp_path / "r.json", tmp_path / "o.png"
    proc = cli("recognize", str(path), "--json", str(out), "--overlay", str(ov), "--seed", "1", "--top", "5")
    assert proc.returncode == 0, proc.stderr
    assert "#1:" in proc.stdout and str(out) in proc.stdout
    rec = load_recognition(out)
    assert rec.width == 800 and len(rec.candidates) <= 5
    assert [c.rank for c in rec.candidates] == list(range(1, len(rec.candidates) + 1))
    assert all(c.mechanism.n_joints >= 4 for c in rec.candidates)
    data = json.loads(out.read_text())
    assert set(data["timing_s"]) >= {"detect", "connect", "optimize", "total"}
    assert data["model_version"] == default_model().version is not None
    assert all(c["feasible"] and c["dof"] == 1 for c in data["candidates"])
    # the file says which joints are on the frame: no reader applies the graph rule
    for written, cand in zip(data["candidates"], rec.candidates, strict=True):
        assert tuple(k for k, j in enumerate(written["joints"]) if j["ground"]) == cand.mechanism.ground
        assert any(j["ground"] for j in written["joints"])
    assert Image.open(ov).size[0] > 800


def test_paper_connections_option_uses_the_geodesic_strengths(four_bar, tmp_path):
    path, ann = four_bar
    learned = recognize_image(path, rng=0)
    paper = recognize_image(path, rng=0, settings=RecognitionSettings(learned_links=False))
    c_learned = np.array([c for *_, c in learned.detections.connections])
    c_paper = np.array([c for *_, c in paper.detections.connections])
    assert len(c_learned) == len(c_paper) and not np.allclose(c_learned, c_paper)
    assert first_match([c.mechanism for c in paper.candidates], ann.mechanism) == 1
    out = tmp_path / "p.json"
    proc = cli("recognize", str(path), "--paper-connections", "--json", str(out))
    assert proc.returncode == 0, proc.stderr
    got = np.array([c[2] for c in json.loads(out.read_text())["detections"]["connections"]])
    np.testing.assert_allclose(got, c_paper, atol=1e-9)


def test_blank_image_exits_1(tmp_path):
    path = tmp_path / "blank.png"
    Image.new("RGB", (640, 480), "white").save(path)
    proc = cli("recognize", str(path))
    assert proc.returncode == 1
    assert "no feasible mechanism" in proc.stdout


@pytest.mark.parametrize("kind", ["empty", "text", "corrupt", "tiny"])
def test_bad_images_exit_2_with_one_line(tmp_path, four_bar, kind):
    path = tmp_path / "bad.png"
    if kind == "empty":
        path.write_bytes(b"")
    elif kind == "text":
        path.write_text("this is not an image\n")
    elif kind == "corrupt":
        path.write_bytes(four_bar[0].read_bytes()[:200])
    else:
        Image.new("L", (1, 1), 255).save(path)
    proc = cli("recognize", str(path))
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and str(path) in lines[0] and "Traceback" not in proc.stderr


@pytest.mark.parametrize("fmt", ["jpeg", "gif", "bmp", "tiff", "gray", "rgba", "palette", "gray16", "exif"])
def test_every_image_kind_is_recognised(tmp_path, four_bar, fmt):
    src, ann = four_bar
    im = Image.open(src).convert("RGB")
    if fmt == "exif":
        # Stored rotated by 90 degrees with an EXIF tag saying so: coordinates must
        # come out in the upright image.
        rotated = im.transpose(Image.Transpose.ROTATE_90)
        exif = Image.Exif()
        exif[0x0112] = 6  # rotate 90 CW to display
        path = tmp_path / "x.jpg"
        rotated.save(path, exif=exif, quality=95)
    else:
        ext = {"jpeg": "jpg", "gif": "gif", "bmp": "bmp", "tiff": "tif"}.get(fmt, "png")
        path = tmp_path / f"x.{ext}"
        if fmt == "gray":
            im = im.convert("L")
        elif fmt == "rgba":
            rgba = im.convert("RGBA")
            arr = np.asarray(rgba).copy()
            white = (arr[..., :3] > 240).all(axis=2)
            arr[white, 3] = 0  # transparent paper, must become white
            arr[white, :3] = 0
            im = Image.fromarray(arr, "RGBA")
        elif fmt == "palette":
            im = im.convert("P", palette=Image.Palette.ADAPTIVE, colors=64)
        elif fmt == "gray16":
            im = Image.fromarray(np.asarray(im.convert("L"), np.uint16) * 257)
            assert im.mode.startswith("I;16")
        im.save(path, quality=95) if ext == "jpg" else im.save(path)
    rec = recognize_image(path, rng=0)
    ref = recognize_image(src, rng=0)
    assert (rec.width, rec.height) == (800, 600)
    # The pins are found where they are in the PNG, in upright input pixels (lossy
    # JPEG and palette quantisation move detections a little, never elsewhere).
    truth = ann.mechanism.positions

    def found(r):
        d = np.hypot(*(truth[:, None] - r.detections.xy[None]).transpose(2, 0, 1)).min(axis=1)
        return int((d <= 8).sum())

    assert len(rec.detections.xy) and found(rec) >= max(found(ref) - 1, 3), (fmt, found(rec), found(ref))



def test_large_image_is_downscaled_with_coordinates_in_original_pixels(tmp_path, four_bar):
    src, ann = four_bar
    big = Image.open(src).convert("RGB").resize((3200, 2400), Image.Resampling.BICUBIC)
    path = tmp_path / "big.png"
    big.save(path)
    rec = recognize_image(path, rng=0)
    assert (rec.width, rec.height) == (3200, 2400)
    # Detected in a downscaled copy, reported in the original pixels: the truth's
    # joints (scaled by 4) each have a detection nearby.
    scaled = ann.mechanism.positions * 4.0
    d = np.hypot(*(scaled[:, None] - rec.detections.xy[None]).transpose(2, 0, 1)).min(axis=1)
    assert np.median(d) < 40


def test_a_figure_drawn_light_on_dark_is_recognised_as_its_light_paper_print():
    """A dark-themed screenshot: the negative of a rendered figure gives the same detections and candidates."""
    from mechrec.recognition import recognize_array

    image, ann = render_example("four-bar", style="colour", rng=5, width=800, height=600)
    light = (np.asarray(image, np.float32) + 1) / 256  # k / 256: 1 - (1 - v) is v exactly
    on_dark = recognize_array((255 - np.asarray(image, np.float32)) / 256, rng=0)
    on_light = recognize_array(light, rng=0)
    np.testing.assert_array_equal(on_dark.detections.xy, on_light.detections.xy)
    assert [c.mechanism for c in on_dark.candidates] == [c.mechanism for c in on_light.candidates]
    assert first_match([c.mechanism for c in on_dark.candidates], ann.mechanism) == 1
