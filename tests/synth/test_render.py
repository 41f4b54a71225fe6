from dataclasses import replace

import numpy as np
import pytest
from scipy.ndimage import map_coordinates

from mechrec.model import instantaneous_mobility
from mechrec.synth import STYLES, render, render_example, sample_mechanism, sample_style

TOPS = ("four-bar", "watt-binary-ground", "stephenson-chain-ground", "eight-bar-02")


def locate_pin(gray, x, y, r, *, search=1.0, step=0.25):
    """Centre of the drawn pin near (x, y), found from the picture alone.

    Inside its radius a pin is opaque and rotationally symmetric about its true
    centre, whatever its kind (open, dot, disc, double): the centre minimises the
    spread of intensities around circles of radius < r, among points whose radial
    profile (out to 1.25 r) has contrast (a uniform bar or blank paper has none).
    """
    offs = np.arange(-search * r, search * r + 1e-9, step)
    cx, cy = np.meshgrid(x + offs, y + offs)
    rho = np.array([0.25, 0.45, 0.65, 0.8, 0.92, 1.25]) * r
    t = np.linspace(0, 2 * np.pi, 32, endpoint=False)
    px = cx[..., None, None] + rho[:, None] * np.cos(t)
    py = cy[..., None, None] + rho[:, None] * np.sin(t)
    v = map_coordinates(gray, [py.ravel(), px.ravel()], order=1, mode="nearest").reshape(px.shape)
    spread = v[..., :-1, :].var(axis=-1).mean(axis=-1)
    profile = v.mean(axis=-1)
    spread = np.where(np.ptp(profile, axis=-1) > 0.15, spread, np.inf)
    k = np.unravel_index(np.argmin(spread), spread.shape)
    return cx[k], cy[k]


def pin_errors(img, ann) -> list[float]:
    """Distance (px) from each annotated joint of a render to the centre of the pin drawn there."""
    gray = img.mean(axis=2) / 255.0
    r = ann.extra["pin_radius"]
    return [float(np.hypot(*(np.subtract(locate_pin(gray, j.x, j.y, r), (j.x, j.y))))) for j in ann.mechanism.joints]


@pytest.mark.parametrize("style", STYLES)
def test_pins_are_drawn_exactly_at_the_annotated_joints(style):
    errors = []
    for seed, top in enumerate(TOPS):
        img, ann = render_example(top, style=style, rng=100 + seed, width=640, height=480)
        assert instantaneous_mobility(ann.mechanism) == 1
        errors += pin_errors(img, ann)
    errors = np.array(errors)
    # Print effects (rotation, blur, JPEG) move the found centre by a fraction of a pixel.
    assert np.median(errors) <= 0.3
    assert errors.max() <= 1.0


def test_a_shifted_annotation_is_caught_by_the_pin_locator():
    # The oracle can fail: moving a joint by 2 px is seen.
    img, ann = render_example("four-bar", style="outline", rng=3, width=640, height=480, effects=False)
    j = ann.mechanism.joints[2]
    fx, fy = locate_pin(img.mean(axis=2) / 255.0, j.x + 2.0, j.y, ann.extra["pin_radius"])
    assert abs(fx - j.x) <= 0.25 and abs(fy - j.y) <= 0.25


def _saturation(img):
    img = img.astype(float)
    return (img.max(axis=2) - img.min(axis=2)) / 255.0


@pytest.mark.parametrize("style", STYLES)
def test_each_style_family_has_its_look(style):
    img, ann = render_example("watt-ternary-ground", style=style, rng=8, width=640, height=480)
    sp = ann.extra["style_params"]
    assert img.shape == (480, 640, 3) and img.dtype == np.uint8
    assert ann.style == style and sp["family"] == style
    assert ann.extra["ground_symbols"] == [bool(g) for g in ann.mechanism.ground_mask()]
    ink = (img.mean(axis=2) < 128).mean()
    assert 0.003 < ink < 0.4
    sat = (_saturation(img) > 0.3).mean()
    if style == "colour":
        assert sp["link"] == "filled" and sat > 0.005
    else:
        assert sat < 0.002
    if style == "outline":
        assert sp["link"] == "bar" and sp["pin"] in ("dot", "open")
    if style == "plate":
        assert sp["plate"] == "hatched" and sp["pin"] == "double"
    if style == "schematic":
        assert sp["link"] == "line"
    if style == "scan":
        assert sp["jpeg"] > 0 and sp["noise"] >= 4 and abs(sp["rotation"]) > 0
        paper = np.median(img.reshape(-1, 3), axis=0)
        assert paper[2] < paper[0] - 3  # yellowed paper


def test_render_is_deterministic():
    m = sample_mechanism("stephenson-bridge-ground", rng=4, width=500, height=400)
    a, ann_a = render(m, style="scan", rng=9, width=500, height=400)
    b, ann_b = render(m, style="scan", rng=9, width=500, height=400)
    c, _ = render(m, style="scan", rng=10, width=500, height=400)
    assert np.array_equal(a, b) and ann_a.to_dict() == ann_b.to_dict()
    assert not np.array_equal(a, c)


def test_rotation_moves_the_annotation_with_the_page():
    m = sample_mechanism("four-bar", rng=1, width=640, height=480)
    st = replace(sample_style("outline", rng=1, width=640, height=480), rotation=8.0, blur=0.0, noise=0.0, jpeg=0)
    img, ann = render(m, style=st, rng=1, width=640, height=480, clutter=False)
    moved = np.abs(ann.mechanism.positions - m.positions).max()
    assert moved > 5 and ann.extra["rotation"] == 8.0
    gray = img.mean(axis=2) / 255.0
    for j in ann.mechanism.joints:
        fx, fy = locate_pin(gray, j.x, j.y, ann.extra["pin_radius"])
        assert np.hypot(fx - j.x, fy - j.y) <= 0.75


def test_clean_render_without_clutter_has_no_distractors_and_white_paper():
    img, ann = render_example("four-bar", style="colour", rng=2, width=400, height=300, effects=False, clutter=False)
    assert ann.extra["distractors"] == [] and ann.extra["rotation"] == 0.0
    assert np.all(img[0, 0] == 255)


def test_unknown_style_is_rejected():
    m = sample_mechanism("four-bar", rng=0)
    with pytest.raises(ValueError, match="unknown style"):
        render(m, style="watercolour", rng=0)
