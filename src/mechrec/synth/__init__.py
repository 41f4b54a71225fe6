"""Synthetic textbook figures of planar linkages, with exact ground truth.

mechrec cannot get the paper's MECH130 images (§4.1), so it draws its own: a pose
sampler for every topology of :func:`mechrec.model.atlas`, a renderer with five
style families that imitate how textbooks draw linkages, and dataset builders.

Public API
----------
sample_mechanism(topology, *, rng, width, height, settings=None) -> Mechanism
    A pose a designer would draw (joints apart, bodies not degenerate, links
    clear of foreign joints, Grashof crank–rockers for four-bars), inside the
    image; its instantaneous mobility is 1, and it moves: the mechanics package's
    default driver turns fully (most six- and eight-bars are built along a dyad
    plan for it, ``mechrec.synth._motion``) or through at least 60°, and the
    drawn pose is clear of dead points.
render(mechanism, *, style, rng, width, height, topology=None, effects=True, clutter=True)
    -> (image (H, W, 3) uint8, Annotation)
    The figure and its annotation (design.md format plus ``pin_radius``,
    ``ground_symbols``, ``distractors``, ``rotation``, ``style_params``).
render_example(topology, *, style, rng, width, height) -> (image, Annotation)
    Both steps for one image.
make_dataset(out_dir, *, n, seed, styles=None, topologies=None, progress=True, ...)
    ``NNNN.png`` + ``NNNN.json``; image k uses child seed k of
    ``np.random.SeedSequence(seed).spawn(n)`` so it can be rebuilt alone.
make_preset(name, out_dir, *, seed=0, ...)
    ``'mech130'``: the paper's protocol (§4.2.2), 130 images, 5 families × 26,
    with split files (see :func:`make_preset`).
STYLES
    Names of the style families: ``schematic``, ``outline``, ``colour``,
    ``plate``, ``scan`` (described in :mod:`mechrec.synth._style`): the default mix.
EXTRA_STYLES, ALL_STYLES
    ``modern`` (what real figures on the web draw, :mod:`mechrec.synth._modern`),
    drawn only when named; ALL_STYLES is both.
MODERN_CONVENTIONS
    The conventions a ``modern`` figure picks from (``render(..., conventions=[...])``
    forces some); each figure lists those it drew in ``extra["conventions"]``.
sample_style(family, *, rng, width, height, conventions=None) -> Style
    The concrete look of one image, drawn from its family.
overlay(image, mechanism, *, pin_radius, distractors, title) -> PIL image
overlay_file(path) / contact_sheet(paths, *, cols, cell, with_overlay) / annotation_files(folder, *, style)
    Pictures of the ground truth, for ``mechrec show``.

Examples
--------
>>> from mechrec.synth import sample_mechanism, render
>>> mech = sample_mechanism("four-bar", rng=1, width=400, height=300)
>>> image, ann = render(mech, style="outline", rng=1, width=400, height=300)
>>> image.shape, ann.style
((300, 400, 3), 'outline')
"""

from mechrec.synth._dataset import PRESETS, default_mix, image_size, make_dataset, make_preset, render_example
from mechrec.synth._geometry import GeometrySettings, four_bar_path, sample_mechanism
from mechrec.synth._modern import MODERN_CONVENTIONS, ModernStyle
from mechrec.synth._render import SUPERSAMPLE, render
from mechrec.synth._show import annotation_files, contact_sheet, overlay, overlay_file
from mechrec.synth._style import ALL_STYLES, CLUTTER, EXTRA_STYLES, STYLES, Style, sample_style

__all__ = [
    "ALL_STYLES",
    "CLUTTER",
    "EXTRA_STYLES",
    "MODERN_CONVENTIONS",
    "PRESETS",
    "STYLES",
    "SUPERSAMPLE",
    "GeometrySettings",
    "ModernStyle",
    "Style",
    "annotation_files",
    "contact_sheet",
    "default_mix",
    "four_bar_path",
    "image_size",
    "make_dataset",
    "make_preset",
    "overlay",
    "overlay_file",
    "render",
    "render_example",
    "sample_mechanism",
    "sample_style",
]
