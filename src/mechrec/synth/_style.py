"""Style families: how different textbooks draw a linkage.

A family is a distribution over :class:`Style`, the concrete look of one image.
Each image draws its own style from its family, so a family has variety inside
(stroke widths, pin sizes, which ground symbol) while the families stay distinct.

``schematic``
    Shigley/Uicker-like stick figures: links as thick black lines, plates shaded
    grey or outlined, pins as open circles or black discs, ground as a hatched
    triangle or a hatched line under the pin; letters, link numbers, θ arcs.
``outline``
    Norton-like: links as outlined bars with rounded ends, plates as outlined
    rounded plates (sometimes hatched), pins as circles with a centre dot, ground
    as hatched triangles or brackets; ω arrows, θ arcs, dimension lines.
``colour``
    Myszka-like modern print: links as filled red / blue / green bars, plates as
    tinted plates, pins as white discs with a dark rim or double circles, ground
    as a grey hatched base line shared by the pivots or triangles; axes, coupler curves.
``plate``
    Erdman–Sandor-like: narrow outlined bars, hatched plates, double-circle pins,
    ground brackets or a shared base line; dimension lines, coupler curves, captions.
``scan``
    An old scanned page (Waldron-like): thin lines, plates as three bars or
    outlines, small pins of any kind, hatched base lines; yellowed paper, scan
    shading, blur, noise, JPEG artefacts, slight rotation, a fragment of the
    neighbouring figure and a caption.
``modern``
    What real figures of the web draw (matplotlib plots, simulator and app
    screenshots, CAD renders, sketches): each figure picks its own mix of pin
    glyphs, link drawings, frames, marks that are not joints and page effects
    from the conventions of ``data/real/manifest.csv`` (:data:`MODERN_CONVENTIONS`,
    drawn by :mod:`mechrec.synth._modern`). Not in the default mix
    (:data:`STYLES`): ask for it by name, e.g. ``--styles schematic ... modern``.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

STYLES = ("schematic", "outline", "colour", "plate", "scan")
"""Names of the style families of the default mix (and of the MECH130 preset)."""

EXTRA_STYLES = ("modern",)
"""Style families drawn only when asked for by name (not in the default mix)."""

ALL_STYLES = STYLES + EXTRA_STYLES
"""Every style family :func:`sample_style` and the renderer know."""

CLUTTER = ("letters", "link_numbers", "theta", "omega", "axes", "dimension", "coupler", "com",
           "fragment", "caption")
"""Kinds of clutter a style may draw."""

_PALETTE = {
    "red": (200, 40, 40), "blue": (40, 80, 190), "green": (40, 140, 70), "orange": (230, 130, 30),
    "purple": (120, 60, 160), "teal": (20, 130, 140), "grey": (110, 110, 110),
}


@dataclass(frozen=True)
class Style:
    """The concrete look of one image (lengths in output pixels)."""

    family: str
    link: str
    """{'line', 'bar', 'filled'}: stick line, outlined bar with round ends, coloured bar."""
    plate: str
    """{'outline', 'shaded', 'hatched', 'bars'}: how a body with three or more joints is drawn."""
    pin: str
    """{'open', 'dot', 'disc', 'double'}."""
    ground: str
    """{'triangle', 'bracket', 'hatch', 'base'}; 'base' is one hatched line for all pivots."""
    stroke: float
    bar: float
    """Bar width ('bar', 'filled') or line width ('line')."""
    pin_radius: float
    ink: tuple[int, int, int]
    colours: tuple[tuple[int, int, int], ...]
    """Fill colour per link, cycled; white for outlined bars."""
    plate_fill: tuple[int, int, int]
    font: str
    font_size: float
    clutter: tuple[str, ...]
    paper: tuple[int, int, int]
    shading: float
    blur: float
    noise: float
    jpeg: int
    """JPEG quality (0 = none)."""
    rotation: float
    """Rotation of the printed page, degrees."""
    pin_stroke: float = 0.0
    """Line width of a pin's rim (0: ``stroke``)."""

    def to_dict(self) -> dict:
        return asdict(self)


def _pick(rng, options, p=None):
    return options[int(rng.choice(len(options), p=p))]


def _clutter(rng, probs: dict[str, float]) -> tuple[str, ...]:
    return tuple(name for name in CLUTTER if rng.uniform() < probs.get(name, 0.0))


def _print(rng, *, clean: bool):
    if clean:
        tone = rng.uniform(245, 255)
        return {"paper": (int(tone), int(tone), int(tone)), "shading": rng.uniform(0, 0.04),
                "blur": rng.uniform(0, 0.6), "noise": rng.uniform(0, 3),
                "jpeg": int(rng.integers(60, 95)) if rng.uniform() < 0.3 else 0,
                "rotation": rng.normal(0, 0.7) if rng.uniform() < 0.3 else 0.0}
    base = rng.uniform(225, 248)
    paper = (int(base), int(base - rng.uniform(2, 10)), int(base - rng.uniform(10, 28)))
    return {"paper": paper, "shading": rng.uniform(0.05, 0.2), "blur": rng.uniform(0.6, 1.5),
            "noise": rng.uniform(4, 12), "jpeg": int(rng.integers(25, 65)), "rotation": rng.uniform(-3, 3)}


def sample_style(family: str, *, rng=None, width: int = 800, height: int = 600, conventions=None) -> Style:
    """Draw the look of one image from a style family.

    Parameters
    ----------
    family : {'schematic', 'outline', 'colour', 'plate', 'scan', 'modern'}
    rng : int, Generator or None
    width, height : int
        Image size; stroke widths and pin sizes scale with ``min(width, height)``.
    conventions : sequence of str, optional
        ``modern`` only: conventions (names of :data:`MODERN_CONVENTIONS`) the
        figure must use; each replaces the random pick of its group (a pin glyph,
        a link drawing, a frame) or is added to the random marks and page effects.
    """
    if family not in ALL_STYLES:
        raise ValueError(f"unknown style {family!r}; known: {', '.join(ALL_STYLES)}")
    if family == "modern":
        from mechrec.synth._modern import sample_modern

        return sample_modern(rng=rng, width=width, height=height, conventions=conventions)
    if conventions:
        raise ValueError(f"conventions are for the 'modern' family, not {family!r}")
    rng = np.random.default_rng(rng)
    u = min(width, height) / 600.0
    black = (int(rng.integers(0, 40)),) * 3
    white = ((255, 255, 255),)
    if family == "schematic":
        line = rng.uniform(2.5, 5.5) * u
        d = dict(link="line", plate=_pick(rng, ("shaded", "outline", "bars", "hatched"), [0.4, 0.3, 0.2, 0.1]),
                 pin=_pick(rng, ("open", "disc", "dot"), [0.5, 0.3, 0.2]),
                 ground=_pick(rng, ("hatch", "triangle"), [0.5, 0.5]),
                 stroke=max(1.0, line * rng.uniform(0.45, 0.7)), bar=line, pin_radius=rng.uniform(2.0, 3.2) * line,
                 ink=black, colours=white, plate_fill=(int(rng.integers(170, 225)),) * 3, font="sans",
                 clutter=_clutter(rng, {"letters": 0.9, "link_numbers": 0.6, "theta": 0.4, "omega": 0.25,
                                        "axes": 0.1, "caption": 0.3, "com": 0.1}),
                 **_print(rng, clean=True))
    elif family == "outline":
        bar = rng.uniform(11, 20) * u
        d = dict(link="bar", plate=_pick(rng, ("outline", "hatched"), [0.7, 0.3]),
                 pin=_pick(rng, ("dot", "open"), [0.7, 0.3]), ground=_pick(rng, ("triangle", "bracket")),
                 stroke=rng.uniform(1.4, 2.6) * u, bar=bar, pin_radius=bar * rng.uniform(0.3, 0.42),
                 ink=black, colours=white, plate_fill=(255, 255, 255), font="sans",
                 clutter=_clutter(rng, {"letters": 0.8, "link_numbers": 0.5, "theta": 0.45, "omega": 0.5,
                                        "dimension": 0.3, "com": 0.2, "caption": 0.4, "axes": 0.15}),
                 **_print(rng, clean=True))
    elif family == "colour":
        names = list(_PALETTE)
        first = _pick(rng, ("red", "blue"))
        colours = [_PALETTE[first]] + [_PALETTE[names[k]] for k in rng.permutation(len(names))]
        if rng.uniform() < 0.5:  # one colour for every link, as many books do
            colours = colours[:1]
        bar = rng.uniform(8, 16) * u
        d = dict(link="filled", plate="shaded", pin=_pick(rng, ("open", "double"), [0.75, 0.25]),
                 ground=_pick(rng, ("base", "triangle"), [0.6, 0.4]),
                 stroke=rng.uniform(0.0, 1.6) * u, bar=bar, pin_radius=bar * rng.uniform(0.32, 0.45),
                 ink=(int(rng.integers(20, 60)),) * 3, colours=tuple(colours),
                 plate_fill=tuple(int(0.45 * c + 0.55 * 255) for c in colours[0]), font="sans",
                 clutter=_clutter(rng, {"letters": 0.8, "link_numbers": 0.3, "axes": 0.4, "coupler": 0.45,
                                        "omega": 0.4, "theta": 0.25, "caption": 0.2}),
                 **_print(rng, clean=True))
    elif family == "plate":
        bar = rng.uniform(7, 12) * u
        d = dict(link="bar", plate="hatched", pin="double", ground=_pick(rng, ("bracket", "base")),
                 stroke=rng.uniform(1.2, 2.2) * u, bar=bar, pin_radius=max(5.0, bar * rng.uniform(0.5, 0.7)),
                 ink=black, colours=white, plate_fill=(255, 255, 255), font="serif",
                 clutter=_clutter(rng, {"letters": 0.7, "dimension": 0.55, "coupler": 0.4, "caption": 0.5,
                                        "link_numbers": 0.3, "com": 0.15, "theta": 0.2}),
                 **_print(rng, clean=rng.uniform() < 0.6))
    else:  # scan
        link = _pick(rng, ("line", "bar"), [0.65, 0.35])
        bar = rng.uniform(1.8, 3.5) * u if link == "line" else rng.uniform(7, 12) * u
        d = dict(link=link, plate=_pick(rng, ("bars", "outline", "shaded"), [0.4, 0.35, 0.25]),
                 pin=_pick(rng, ("open", "disc", "dot", "double")),
                 ground=_pick(rng, ("base", "hatch", "triangle"), [0.5, 0.3, 0.2]),
                 stroke=max(1.0, rng.uniform(1.0, 2.0) * u), bar=bar,
                 pin_radius=(rng.uniform(2.2, 3.5) * bar if link == "line" else bar * rng.uniform(0.35, 0.5)),
                 ink=(int(rng.integers(20, 70)),) * 3, colours=white, plate_fill=(int(rng.integers(190, 230)),) * 3,
                 font=_pick(rng, ("serif", "sans")),
                 clutter=_clutter(rng, {"letters": 0.9, "fragment": 0.5, "caption": 0.7, "coupler": 0.3,
                                        "theta": 0.4, "link_numbers": 0.4, "dimension": 0.2}),
                 **_print(rng, clean=False))
    # Pins stay visible on small pages; a double circle needs room for its inner ring.
    d["pin_radius"] = float(max(d["pin_radius"], 3.5, 0.009 * min(width, height)))
    if d["pin"] == "double" and d["pin_radius"] < 5.0:
        d["pin"] = "open"
    # A scan blurs, but its pins stay readable: rims outlast the blur.
    d["blur"] = float(min(d["blur"], 0.25 * d["pin_radius"]))
    d["pin_stroke"] = float(max(d["stroke"], 1.3 * u, 0.18 * d["pin_radius"], 1.2 * d["blur"]))
    return Style(family=family, font_size=float(rng.uniform(13, 20) * u), **d)
