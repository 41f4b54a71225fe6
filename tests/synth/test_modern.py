"""The ``modern`` style family: forced conventions are drawn, ground truth stays exact,
and the five textbook families are untouched."""

import hashlib
import json
import tempfile
from functools import cache
from pathlib import Path

import numpy as np
import pytest

from mechrec.synth import (
    ALL_STYLES,
    MODERN_CONVENTIONS,
    STYLES,
    make_dataset,
    render,
    render_example,
    sample_mechanism,
    sample_style,
)
from mechrec.synth._modern import GROUNDS, LINK_EXTRAS, LINKS, MARKS, PAGES, PINS

W, H = 360, 300
PIN_LIKE = ("coupler-point", "centre-of-gravity", "ghost-positions")


@cache
def _mech(top="watt-ternary-ground", seed=5):
    return sample_mechanism(top, rng=seed, width=W, height=H)


def _check(img, ann):
    """Ink at every joint, distractors away from the joints, conventions recorded."""
    bg = np.array(ann.extra["style_params"]["background"], float)
    r = ann.extra["pin_radius"]
    yy, xx = np.mgrid[0:H, 0:W]
    for j in ann.mechanism.joints:
        near = (xx - j.x) ** 2 + (yy - j.y) ** 2 <= (max(r, 1.5) + 1) ** 2
        diff = np.abs(img[near].astype(float) - bg).max(axis=-1)
        assert diff.max() > 40, f"no ink at joint ({j.x:.1f}, {j.y:.1f})"
    pos = ann.mechanism.positions
    for x, y, dr in ann.extra["distractors"]:
        assert dr > 0
        assert np.min(np.linalg.norm(pos - [x, y], axis=1)) >= 2 * r, (x, y, dr)
    assert set(ann.extra["conventions"]) <= set(MODERN_CONVENTIONS)
    assert len(ann.extra["ground_symbols"]) == len(pos)


def _render(conventions, *, top="watt-ternary-ground", seed=5, mseed=5):
    img, ann = render(_mech(top, mseed), style="modern", rng=seed, width=W, height=H, topology=top,
                      conventions=conventions)
    assert img.shape == (H, W, 3)
    _check(img, ann)
    return img, ann


@pytest.mark.parametrize("group", [PINS, LINKS, LINK_EXTRAS, GROUNDS, ("frame-bar",)])
def test_forced_pins_links_and_frames_are_drawn_with_ink_at_every_joint(group):
    for name in group:
        _, ann = _render([name])
        assert name in ann.extra["conventions"], name
        if name == "no-pins":
            st = ann.extra["style_params"]
            half = st["bar"] / 2 + (st["stroke"] if st["link"] == "outlined-bars" else 0.0)
            assert abs(ann.extra["pin_radius"] - half) <= 0.5
        if name == "tiny-dots":
            assert ann.extra["pin_radius"] == 3.0
        if name == "no-ground-symbol":
            assert not any(ann.extra["ground_symbols"])
        if name in ("hatched-ground", "triangle-ground", "block-ground"):
            ground = [j.ground for j in ann.mechanism.joints]
            assert ann.extra["ground_symbols"] == ground


@pytest.mark.parametrize("group", [MARKS, PAGES])
def test_forced_marks_and_page_conventions_are_drawn_and_their_pin_like_marks_listed(group):
    for name in group:
        _, ann = _render([name], top="four-bar", mseed=3)
        assert name in ann.extra["conventions"], name
        if name in PIN_LIKE:
            assert ann.extra["distractors"], name


def test_many_random_modern_figures_keep_exact_ground_truth():
    seen = set()
    for seed, top in enumerate(("four-bar", "stephenson-chain-ground", "watt-binary-ground") * 2):
        img, ann = render(_mech(top, 1), style="modern", rng=seed, width=W, height=H, topology=top)
        _check(img, ann)
        assert ann.style == "modern"
        seen.update(ann.extra["conventions"])
    assert len(seen) > 12


def test_modern_is_deterministic():
    a = render_example("four-bar", style="modern", rng=7, width=W, height=H)
    b = render_example("four-bar", style="modern", rng=7, width=W, height=H)
    assert a[0].tobytes() == b[0].tobytes()
    assert json.dumps(a[1].extra, sort_keys=True) == json.dumps(b[1].extra, sort_keys=True)
    s1 = sample_style("modern", rng=3, conventions=["gui", "hollow-rings"])
    s2 = sample_style("modern", rng=3, conventions=["gui", "hollow-rings"])
    assert s1 == s2 and s1.pin == "hollow-rings" and "gui" in s1.conventions


def test_unknown_convention_and_conventions_for_other_families_are_errors():
    with pytest.raises(ValueError, match="unknown convention"):
        sample_style("modern", rng=0, conventions=["squiggles"])
    with pytest.raises(ValueError, match="modern"):
        sample_style("outline", rng=0, conventions=["gui"])


def test_modern_is_not_in_the_default_mix_but_can_be_named():
    assert "modern" not in STYLES and "modern" in ALL_STYLES
    with tempfile.TemporaryDirectory() as d:
        anns = make_dataset(d, n=2, seed=1, styles=["modern"], size=(160, 128), progress=False)
    assert all(a.style == "modern" for a in anns)


# Computed with the code before the modern family existed: the textbook families and
# the default mix must keep drawing the same bytes (MECH130 is built from them).
_FAMILIES_SHA = "641253511e7faa591978393238593d9e6cf80bbf8e969d1aa0e1224cc00c32ad"
_DEFAULT_MIX_SHA = "d1a03ecf0feacb24a0d3ea2cae5909e93c745e3b9db42afc4c103de19929ed02"


def test_textbook_families_draw_the_same_bytes_as_before():
    h = hashlib.sha256()
    for k, style in enumerate(STYLES):
        img, ann = render_example("four-bar" if k % 2 else "watt-ternary-ground", style=style, rng=100 + k,
                                  width=240, height=180)
        h.update(img.tobytes())
        h.update(json.dumps(ann.extra, sort_keys=True).encode())
    assert h.hexdigest() == _FAMILIES_SHA


def test_default_mix_writes_the_same_files_as_before():
    with tempfile.TemporaryDirectory() as d:
        make_dataset(d, n=2, seed=5, size=(200, 160), progress=False)
        h = hashlib.sha256()
        for f in sorted(Path(d).iterdir()):
            h.update(f.name.encode())
            h.update(f.read_bytes())
    assert h.hexdigest() == _DEFAULT_MIX_SHA


@pytest.mark.parametrize("glyph", ["filled-dots", "concentric-rings", "hollow-rings"])
def test_modern_pins_are_centred_on_the_annotated_joints(glyph):
    from tests.synth.test_render import pin_errors

    errors = []
    for seed, top in enumerate(("four-bar", "watt-ternary-ground")):
        img, ann = render(_mech(top, 2), style="modern", rng=seed, width=W, height=H, topology=top,
                          conventions=[glyph, "line-schematic"], clutter=False, effects=False)
        errors += pin_errors(img, ann)
    errors = np.array(errors)
    assert np.median(errors) <= 0.25
    assert errors.max() <= 0.5
