"""Datasets of synthetic figures: ``NNNN.png`` + ``NNNN.json``, and the MECH130 preset.

Image ``k`` of a dataset with seed ``S`` is drawn from child ``k`` of
``np.random.SeedSequence(S).spawn(n)``: its topology, style family, size, pose and
look all come from that child, so one image can be rebuilt alone and the same
seed writes the same bytes.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from PIL import Image

from mechrec.errors import InputError
from mechrec.model import atlas, save_annotation
from mechrec.synth._geometry import GeometrySettings, sample_mechanism
from mechrec.synth._render import render
from mechrec.synth._style import ALL_STYLES, STYLES

PRESETS = ("mech130",)

# Topology mix "like the paper's textbooks": mostly four-bars and six-bars.
_SIX = ("watt-ternary-ground", "watt-binary-ground", "stephenson-ternary-ground", "stephenson-bridge-ground",
        "stephenson-chain-ground")


def default_mix() -> dict[str, float]:
    """Topology probabilities: 55 % four-bar, 35 % six-bars (equal inversions), 10 % eight-bars."""
    eights = [name for name in atlas() if name.startswith("eight-bar")]
    mix = {"four-bar": 0.55}
    mix.update({name: 0.35 / len(_SIX) for name in _SIX})
    mix.update({name: 0.10 / len(eights) for name in eights})
    return mix


def image_size(rng) -> tuple[int, int]:
    """A page size: about 300–1500 px across (log-uniform), aspect 0.6–1.0."""
    width = round(np.exp(rng.uniform(np.log(320), np.log(1500))))
    return width, round(width * rng.uniform(0.6, 1.0))


def render_example(topology: str, *, style: str, rng=None, width: int = 800, height: int = 600,
                   geometry: GeometrySettings | None = None, **kw):
    """Sample a pose of ``topology`` (with ``geometry`` rules) and draw it in ``style``:
    (image, annotation). Other keywords go to :func:`render`."""
    rng = np.random.default_rng(rng)
    mech = sample_mechanism(topology, rng=rng, width=width, height=height, settings=geometry)
    return render(mech, style=style, rng=rng, width=width, height=height, topology=topology, **kw)


def _check(names, known, what):
    bad = [n for n in names if n not in known]
    if bad:
        raise InputError(f"unknown {what} {bad[0]!r}; known: {', '.join(known)}")


def _plan(n: int, seed: int, styles, topologies, size):
    """Per image: (child seed, style, topology, width, height); deterministic in ``seed``."""
    children = np.random.SeedSequence(seed).spawn(n)
    mix = default_mix()
    tops = list(topologies) if topologies else list(mix)
    p = np.array([mix.get(t, 1.0) for t in tops]) if not topologies else np.full(len(tops), 1.0)
    p /= p.sum()
    plan = []
    for child in children:
        rng = np.random.default_rng(child)
        style = styles[int(rng.integers(len(styles)))]
        top = tops[int(rng.choice(len(tops), p=p))]
        w, h = size if size else image_size(rng)
        plan.append((child, rng, style, top, w, h))
    return plan


def _outputs(out_dir: Path, names, force: bool):
    if not force:
        for name in names:
            if (out_dir / name).exists():
                raise InputError("exists already (use --force to overwrite)", path=out_dir / name)


def _write(out_dir: Path, stem: str, child, rng, style, top, w, h, geometry=None):
    """Render one planned image (``rng`` continues the child's stream) and save both files."""
    from dataclasses import replace

    image, ann = render_example(top, style=style, rng=rng, width=w, height=h, geometry=geometry)
    seed = {"entropy": int(child.entropy), "spawn_key": [int(v) for v in child.spawn_key]}
    ann = replace(ann, image=f"{stem}.png", extra={**ann.extra, "seed": seed})
    Image.fromarray(image).save(out_dir / f"{stem}.png", format="PNG", compress_level=1)
    save_annotation(out_dir / f"{stem}.json", ann, overwrite=True)
    return ann


def make_dataset(out_dir, *, n: int, seed: int = 0, styles=None, topologies=None, progress: bool = True,
                 size: tuple[int, int] | None = None, force: bool = False, start: int = 0,
                 geometry: GeometrySettings | None = None):
    """Write ``n`` figures with annotations to ``out_dir``.

    Parameters
    ----------
    out_dir : path
        Created if missing. Existing ``NNNN.png`` / ``NNNN.json`` are an
        :class:`~mechrec.errors.InputError` unless ``force``.
    n : int
    seed : int
        Image k uses child k of ``np.random.SeedSequence(seed).spawn(n)``.
    styles : sequence of str, optional
        Style families to draw from (uniformly), any of :data:`ALL_STYLES`; default
        the five of :data:`STYLES` (``modern`` only when named).
    topologies : sequence of str, optional
        Atlas names (uniformly); default :func:`default_mix`.
    size : (width, height), optional
        Fixed image size; default a random page size per image (:func:`image_size`).
    progress : bool
        A tqdm bar on stderr.
    force : bool
        Overwrite existing files.
    start : int
        Number of the first file (``start`` -> ``NNNN``), to extend a dataset.
    geometry : GeometrySettings, optional
        Drawing rules of the pose sampler, e.g. ``max_crossings=2``.

    Returns
    -------
    list of Annotation
    """
    styles = list(styles) if styles else list(STYLES)
    _check(styles, ALL_STYLES, "style")
    if topologies:
        _check(topologies, list(atlas()), "topology")
    if n < 1:
        raise InputError(f"--n must be at least 1, got {n}")
    out_dir = Path(out_dir)
    if out_dir.exists() and not out_dir.is_dir():
        raise InputError("is not a folder", path=out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    stems = [f"{start + k:04d}" for k in range(n)]
    _outputs(out_dir, [f"{s}.{e}" for s in stems for e in ("png", "json")], force)
    from tqdm import tqdm

    plan = _plan(n, seed, styles, topologies, size)
    return [_write(out_dir, stem, *item, geometry=geometry)
            for stem, item in zip(tqdm(stems, disable=not progress, desc="synth", unit="img"), plan, strict=True)]


def _mech130_plan(seed: int):
    """130 (style, topology) pairs: per family 14 four-bars, 9 six-bars, 3 eight-bars."""
    rng = np.random.default_rng(np.random.SeedSequence(seed).spawn(1)[0])
    eights = [name for name in atlas() if name.startswith("eight-bar")]
    items = []
    for style in STYLES:
        tops = ["four-bar"] * 14 + [_SIX[k % 5] for k in range(9)]
        tops += [eights[int(k)] for k in rng.choice(len(eights), 3, replace=False)]
        items.extend((style, t) for t in tops)
    return items, rng


def mech130_splits(items, rng, stems) -> dict:
    """The paper's split (3 test images per family: a four-bar, a six-bar, an
    eight-bar; 115 training) and one held-out split per style family."""
    n = len(items)
    test = []
    for style in STYLES:
        idx = [k for k, (s, _) in enumerate(items) if s == style]
        four = [k for k in idx if items[k][1] == "four-bar"]
        six = [k for k in idx if items[k][1] in _SIX]
        eight = [k for k in idx if items[k][1].startswith("eight-bar")]
        test += [int(rng.choice(four)), int(rng.choice(six)), int(rng.choice(eight))]
    test = sorted(test)
    held = {s: {"train": [stems[k] for k in range(n) if items[k][0] != s],
                "test": [stems[k] for k in range(n) if items[k][0] == s]} for s in STYLES}
    return {"train": [stems[k] for k in range(n) if k not in test], "test": [stems[k] for k in test],
            "held_out": held}


def make_preset(name: str, out_dir, *, seed: int = 0, progress: bool = True, force: bool = False):
    """Build a named dataset; ``'mech130'`` is the paper's protocol (§4.1, §4.2.2).

    130 images, 26 per style family (14 four-bars, 9 six-bars covering the five
    inversions, 3 eight-bars), each at a random page size. Split files in
    ``out_dir/splits/``:

    * ``mech130.json``: ``{"train": [...115 stems], "test": [...15 stems],
      "held_out": {family: {"train": [...104], "test": [...26]}}}``, stems like ``"0007"``;
    * ``train.txt`` / ``test.txt``: the 115 / 15 stems, one per line (3 test images
      per family: a four-bar, a six-bar and an eight-bar);
    * ``held-out-<family>-train.txt`` / ``-test.txt``: train on four families,
      test on every image of the fifth (one pair per family).
    """
    if name not in PRESETS:
        raise InputError(f"unknown preset {name!r}; known: {', '.join(PRESETS)}")
    out_dir = Path(out_dir)
    items, rng = _mech130_plan(seed)
    n = len(items)
    stems = [f"{k:04d}" for k in range(n)]
    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / "splits").mkdir(exist_ok=True)
    split_names = ["mech130.json", "train.txt", "test.txt"]
    split_names += [f"held-out-{s}-{part}.txt" for s in STYLES for part in ("train", "test")]
    _outputs(out_dir, [f"{s}.{e}" for s in stems for e in ("png", "json")]
             + [f"splits/{f}" for f in split_names], force)
    from tqdm import tqdm

    # Child 0 chose the plan and the test images; image k uses child k + 1.
    children = np.random.SeedSequence(seed).spawn(n + 1)[1:]
    for stem, child, (style, top) in zip(tqdm(stems, disable=not progress, desc="mech130", unit="img"), children,
                                         items, strict=True):
        img_rng = np.random.default_rng(child)
        w, h = image_size(img_rng)
        _write(out_dir, stem, child, img_rng, style, top, w, h)
    splits = mech130_splits(items, rng, stems)
    sd = out_dir / "splits"
    (sd / "mech130.json").write_text(json.dumps(splits, indent=1) + "\n", encoding="utf-8")
    (sd / "train.txt").write_text("".join(f"{s}\n" for s in splits["train"]), encoding="utf-8")
    (sd / "test.txt").write_text("".join(f"{s}\n" for s in splits["test"]), encoding="utf-8")
    for s, parts in splits["held_out"].items():
        for part, names in parts.items():
            (sd / f"held-out-{s}-{part}.txt").write_text("".join(f"{x}\n" for x in names), encoding="utf-8")
    return splits
