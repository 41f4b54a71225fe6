"""The ``modern`` style family: linkages as the web draws them, with exact ground truth.

Real figures of linkages found in public repositories are mostly flat digital
drawings (matplotlib plots, simulator and app screenshots, CAD renders,
sketches), and they draw things the textbook families never draw. Each
``modern`` figure picks its own mix of the conventions of ``data/real/manifest.csv``
(:data:`MODERN_CONVENTIONS`): one pin glyph, one link drawing with its
modifiers, a frame, marks that are not joints and page effects, and records the
ones it drew in ``annotation.extra["conventions"]``.

Ground truth:

* joints are the mechanism's joints, at the drawn glyph centres;
* ``pin_radius`` is the drawn pin radius (for ``no-pins`` the bar half-width,
  at least 2.5 px: lines without pins are drawn 5 px wide or more; for
  ``tiny-dots`` their 3 px);
* ``ground_symbols[j]`` is True where a hatched, triangle or block symbol is drawn
  at ground joint ``j``; a ``frame-bar`` alone is not a ground symbol (False), as
  the real labels have it;
* ``distractors`` lists ``[x, y, r]`` of every pin-like mark that is not a joint:
  coupler points, centre-of-gravity marks, the pins of a ghost pose, the markers
  of a plot legend and the round knobs of GUI sliders. Arrowheads, arcs, dimension lines, labels, tables and
  grids are drawn clear of the joints and not listed (the real labels do not list
  them either), so a detector learns them as background.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from PIL import Image, ImageDraw

from mechrec.model import Annotation, Joint, Mechanism
from mechrec.synth import _draw as dr
from mechrec.synth._clutter import _crank, place
from mechrec.synth._geometry import plate_order
from mechrec.synth._print import print_page
from mechrec.synth._style import Style

PINS = ("filled-dots", "lettered-discs", "concentric-rings", "hollow-rings", "checker-discs", "tiny-dots",
        "hand-sketch", "no-pins")
"""Pin glyphs (one per figure); ``hand-sketch`` also draws the links as wobbly strokes."""
LINKS = ("line-schematic", "wide-bars", "outlined-bars", "shaded-bars")
"""Link drawings (one per figure)."""
LINK_EXTRAS = ("plates", "translucent-plates", "disc-crank", "overlapping-bars", "colour")
"""Modifiers of the link drawing (any number)."""
GROUNDS = ("no-ground-symbol", "hatched-ground", "triangle-ground", "block-ground")
"""Ground symbols (one per figure; ``triangle-ground`` may add ``hatched-ground``)."""
FRAMES = ("frame-bar",)
"""A frame drawn between the ground pivots (independent of the ground symbol)."""
MARKS = ("coupler-point", "path-curve", "centre-of-gravity", "vector-arrows", "angle-arcs", "dimension-lines",
         "labels", "table-or-text", "ghost-positions")
"""Marks that are not joints (any number)."""
PAGES = ("axes-grid", "gui", "low-resolution", "jpeg-artefacts")
"""Page conventions (any number)."""
MODERN_CONVENTIONS = PINS + LINKS + LINK_EXTRAS + GROUNDS + FRAMES + MARKS + PAGES
"""Every convention a ``modern`` figure can draw, named as in ``data/real/manifest.csv``."""

_P_PIN = (0.3, 0.12, 0.08, 0.2, 0.04, 0.08, 0.07, 0.11)
_P_LINK = (0.36, 0.38, 0.16, 0.10)
_P_GROUND = (0.55, 0.2, 0.19, 0.06)
_P_ON = {"plates": 0.4, "translucent-plates": 0.0, "disc-crank": 0.06, "overlapping-bars": 0.35, "colour": 0.78,
         "frame-bar": 0.55, "coupler-point": 0.4, "path-curve": 0.75, "centre-of-gravity": 0.08,
         "vector-arrows": 0.17, "angle-arcs": 0.2, "dimension-lines": 0.1, "labels": 0.58, "table-or-text": 0.22,
         "ghost-positions": 0.08, "axes-grid": 0.38, "gui": 0.2, "low-resolution": 0.12, "jpeg-artefacts": 0.1}
"""Probability of each modifier, mark and page convention, about as often as the real figures
use it (rare ones more often). ``path-curve`` is given a coupler point; translucency is given
plates (:data:`_P_TRANSLUCENT`)."""
_P_TRANSLUCENT = 0.45
"""Probability that the plates of a figure are translucent."""

_UNSKETCHED = ("gui", "low-resolution", "translucent-plates", "disc-crank", "overlapping-bars")
"""Conventions a hand sketch does not draw."""

_COLOURS = ((31, 119, 180), (255, 127, 14), (44, 160, 44), (214, 39, 40), (148, 103, 189), (23, 190, 207),
            (230, 60, 140), (235, 200, 30), (40, 80, 190), (200, 40, 40), (130, 80, 40), (90, 90, 90))
"""Link colours of plotting libraries and simulators."""


@dataclass(frozen=True)
class ModernStyle(Style):
    """The look of one ``modern`` figure (lengths in output pixels).

    ``link``, ``pin`` and ``ground`` hold convention names (:data:`LINKS`,
    :data:`PINS`, :data:`GROUNDS`).
    """

    conventions: tuple[str, ...] = ()
    """Conventions chosen for the figure; the annotation lists those actually drawn."""
    background: tuple[int, int, int] = (255, 255, 255)
    """Page colour under the drawing (dark for some simulator screenshots)."""
    pin_fill: tuple[int, int, int] = (40, 40, 40)
    """Fill of dots, lettered discs and checker quarters."""
    frame_colour: tuple[int, int, int] = (120, 90, 60)
    """Colour of the frame bar."""
    low_res: float = 1.0
    """Downscale factor of ``low-resolution`` (drawn this much smaller, then upscaled; 1 = none)."""


def _grey(v) -> tuple[int, int, int]:
    return (int(v),) * 3


def sample_modern(*, rng=None, width: int = 800, height: int = 600, conventions=None) -> ModernStyle:
    """Draw the look of one ``modern`` figure.

    Parameters
    ----------
    rng : int, Generator or None
    width, height : int
        Image size; widths and radii scale with ``min(width, height) / 600``.
    conventions : sequence of str, optional
        Conventions the figure must use: a pin glyph, link drawing or ground
        symbol replaces that group's random pick, any other name is switched on.
    """
    rng = np.random.default_rng(rng)
    force = tuple(conventions or ())
    bad = [c for c in force if c not in MODERN_CONVENTIONS]
    if bad:
        raise ValueError(f"unknown convention {bad[0]!r}; known: {', '.join(MODERN_CONVENTIONS)}")
    u = min(width, height) / 600.0

    def one(group, p):
        pick = group[int(rng.choice(len(group), p=p))]
        forced = [c for c in force if c in group]
        return forced[0] if forced else pick

    def on(name):
        return bool(rng.uniform() < _P_ON[name]) or name in force

    pin, link, ground = one(PINS, _P_PIN), one(LINKS, _P_LINK), one(GROUNDS, _P_GROUND)
    # A sketch is drawn by hand: wobbly lines, no screen, no CAD. A random sketch
    # gives way to forced conventions that a hand does not draw.
    unsketched = set(_UNSKETCHED) | set(LINKS) - {"line-schematic"}
    if pin == "hand-sketch" and "hand-sketch" not in force and unsketched & set(force):
        pin = "filled-dots"
    if pin == "hand-sketch":
        link = "line-schematic"
    elif link == "line-schematic" and "overlapping-bars" in force and not set(LINKS) & set(force):
        link = "wide-bars"  # lines do not show one bar lying over another
    tags = {pin, link, ground}
    for name in LINK_EXTRAS + FRAMES + MARKS + PAGES:
        if on(name):
            tags.add(name)
    if "translucent-plates" in tags:
        tags.add("plates")
    if "plates" in tags and "plates" not in force and rng.uniform() < _P_TRANSLUCENT:
        tags.add("translucent-plates")
    if "path-curve" in force:
        tags.add("coupler-point")
    elif "coupler-point" not in tags:
        tags.discard("path-curve")
    if pin == "hand-sketch":
        tags -= set(_UNSKETCHED)
    colour = "colour" in tags
    order = rng.permutation(len(_COLOURS))
    colours = tuple(_COLOURS[int(k)] for k in order[:4])
    dark = ("gui" in tags and rng.uniform() < 0.4) or ("axes-grid" in tags and rng.uniform() < 0.15) \
        or rng.uniform() < 0.04
    if not colour:
        colours = (_grey(rng.integers(0, 60)),) if rng.uniform() < 0.7 else (_grey(rng.integers(60, 140)),)
        if dark:
            colours = (_grey(255 - colours[0][0]),)
    elif rng.uniform() < 0.3:
        colours = colours[:1]
    background = _grey(rng.integers(20, 50)) if dark else _grey(rng.integers(236, 256))
    ink = _grey(rng.integers(200, 245)) if dark else _grey(rng.integers(0, 50))
    if link == "line-schematic":
        bar = rng.uniform(1.6, 4.5) * u
    elif link == "outlined-bars":
        bar = rng.uniform(9, 20) * u
    else:
        bar = rng.uniform(10, 26) * u
    if pin == "no-pins" and link == "line-schematic":
        # The bar half-width is the pin radius here; a detector scales figures by it.
        bar = max(5.0, rng.uniform(5.0, 8.0) * u)
    stroke = max(1.0, rng.uniform(1.0, 2.4) * u)
    half = bar / 2 + (stroke if link == "outlined-bars" else 0.0)
    line = link == "line-schematic"
    radius = {"filled-dots": (rng.uniform(2.0, 3.8) * half if line else rng.uniform(0.45, 0.9) * half),
              "lettered-discs": max(7.0 * u, 6.0, rng.uniform(0.9, 1.4) * half),
              "concentric-rings": max(5.0, rng.uniform(4, 9) * u if line else rng.uniform(0.7, 1.0) * half),
              "hollow-rings": (rng.uniform(4, 8) * u if line else rng.uniform(2.0, 3.0) * half),
              "checker-discs": (rng.uniform(4, 7) * u if line else rng.uniform(0.7, 1.0) * half),
              "tiny-dots": 3.0, "hand-sketch": rng.uniform(4, 8) * u, "no-pins": half}[pin]
    if pin not in ("tiny-dots", "no-pins"):
        radius = max(radius, 3.5)  # an inner ring needs 5 px (see concentric-rings)
    pin_fill = colours[int(rng.integers(len(colours)))] if colour and rng.uniform() < 0.4 else \
        (_grey(rng.integers(0, 150)) if not dark else _grey(rng.integers(150, 230)))
    frame = _COLOURS[int(rng.integers(len(_COLOURS)))] if colour else _grey(rng.integers(60, 160))
    plate_fill = tuple(int(0.35 * c + 0.65 * 255) for c in colours[0])
    low = float(rng.uniform(2.0, 3.5)) if "low-resolution" in tags else 1.0
    jpeg = int(rng.integers(18, 50)) if "jpeg-artefacts" in tags else 0
    kept = tuple(c for c in MODERN_CONVENTIONS if c in tags)
    ring = max(1.0, rng.uniform(0.07, 0.15) * radius) if pin == "hollow-rings" else stroke  # thin rims of large rings
    return ModernStyle(family="modern", link=link, plate="translucent" if "translucent-plates" in tags else "shaded",
                       pin=pin, ground=ground, stroke=float(stroke), bar=float(bar), pin_radius=float(radius),
                       ink=ink, colours=colours, plate_fill=plate_fill,
                       font="sans" if rng.uniform() < 0.75 else "serif", font_size=float(rng.uniform(12, 19) * u),
                       clutter=(), paper=(255, 255, 255), shading=0.0,
                       blur=float(rng.uniform(0.3, 0.7)) if pin == "hand-sketch" else 0.0,
                       noise=float(rng.uniform(1, 4)) if pin == "hand-sketch" else 0.0, jpeg=jpeg, rotation=0.0,
                       pin_stroke=float(ring),
                       conventions=kept, background=background, pin_fill=pin_fill, frame_colour=frame,
                       low_res=low)


# -- rendering ------------------------------------------------------------------------
def _unit(v):
    return np.asarray(v, float) / max(float(np.linalg.norm(v)), 1e-9)


def _mix(a, b, t: float):
    """Colour ``a`` blended towards ``b`` by ``t`` (0: a, 1: b)."""
    return tuple(round((1 - t) * x + t * y) for x, y in zip(a, b, strict=True))


def _poses(mech: Mechanism, topology, deltas) -> np.ndarray | None:
    """Poses ((K, n, 2), NaN where the chain does not close) of ``mech`` with its first
    dyad-plan input turned by each of ``deltas`` (radians); None without a plan."""
    from mechrec.model import get_topology
    from mechrec.synth._motion import _cross2, _intersect, drivers

    if topology is None:
        return None
    try:
        plans = [plan for _, plan, binary in drivers(get_topology(topology)) if plan is not None and binary]
    except (KeyError, ValueError):
        return None
    if not plans:
        return None
    pos = mech.positions
    p = np.repeat(pos[None].astype(float), len(deltas), axis=0)
    for st in plans[0]:
        j = st.joint
        if st.kind == "crank":
            (c,) = st.anchors
            d = pos[j] - pos[c]
            phi = np.arctan2(d[1], d[0]) + np.asarray(deltas)
            p[:, j] = p[:, c] + np.linalg.norm(d) * np.stack([np.cos(phi), np.sin(phi)], -1)
        elif st.kind == "fixed":
            a, c = st.anchors
            uu, w = pos[c] - pos[a], pos[j] - pos[a]
            along, across = (w @ uu) / (uu @ uu), _cross2(uu, w) / (uu @ uu)
            v = p[:, c] - p[:, a]
            p[:, j] = p[:, a] + along * v + across * np.stack([-v[:, 1], v[:, 0]], -1)
        elif st.kind == "rrr":
            a, c = st.anchors
            r0, r1 = np.linalg.norm(pos[j] - pos[a]), np.linalg.norm(pos[j] - pos[c])
            side = np.sign(_cross2(pos[c] - pos[a], pos[j] - pos[a]))
            p[:, j] = _intersect(p[:, a], np.full(len(deltas), r0), p[:, c], np.full(len(deltas), r1),
                                 np.full(len(deltas), side))
    return p


def _canvas_poses(c, topology, deltas) -> np.ndarray | None:
    """:func:`_poses` of the canvas's mechanism, in canvas pixels."""
    p = _poses(c.mech, topology, deltas)
    return None if p is None else c.s * (p + 0.5) - 0.5


def _layout(mech: Mechanism, style: ModernStyle, rng, width: int, height: int):
    """The page's drawing area (x0, y0, x1, y1) after GUI panels and plot margins, and the
    mechanism scaled into it."""
    tags = set(style.conventions)
    box = [0.0, 0.0, float(width), float(height)]
    gui = {}
    if "gui" in tags:
        title = max(14.0, 0.05 * height)
        box[1] += title
        gui["title"] = title
        if rng.uniform() < 0.6:
            panel = width * rng.uniform(0.16, 0.26)
            if rng.uniform() < 0.5:
                gui["left"] = panel
                box[0] += panel
            else:
                gui["right"] = panel
                box[2] -= panel
        else:
            gui["bar"] = max(16.0, 0.06 * height)
            box[1] += gui["bar"]
    if "axes-grid" in tags:
        box[0] += max(28.0, 0.08 * width)
        box[3] -= max(22.0, 0.07 * height)
        box[1] += 0.03 * height
        box[2] -= 0.03 * width
        if rng.uniform() < 0.4:  # a plot title above the axes, as matplotlib draws it
            gui["plot_title"] = max(14.0, 0.06 * height)
            box[1] += gui["plot_title"]
    pad = max(3.0 * style.pin_radius + style.bar, 0.06 * min(width, height))
    pos = mech.positions
    lo, hi = pos.min(axis=0), pos.max(axis=0)
    inner = np.array([box[2] - box[0] - 2 * pad, box[3] - box[1] - 2 * pad])
    scale = float(min(1.0, *(inner / np.maximum(hi - lo, 1.0))))
    scale = max(scale, 0.5)
    centre = np.array([(box[0] + box[2]) / 2, (box[1] + box[3]) / 2])
    new = centre + (pos - (lo + hi) / 2) * scale
    moved = Mechanism(tuple(Joint(float(x), float(y), j.ground) for (x, y), j in zip(new, mech.joints, strict=True)),
                      mech.bodies)
    return box, gui, moved


class _Page:
    """What the drawing steps of a ``modern`` figure share (on top of the renderer's canvas)."""

    def __init__(self, c, style: ModernStyle, box, gui, topology):
        self.c, self.st, self.box, self.gui, self.topology = c, style, box, gui, topology
        self.tags = set(style.conventions)
        self.drawn: set[str] = {style.pin, style.link}
        self.bg = tuple(style.background)
        self.dark = self.bg[0] < 128

    def colour(self, k: int):
        return tuple(self.st.colours[k % len(self.st.colours)])

    def line_colour(self):
        return (60, 60, 60) if not self.dark else (200, 200, 200)


def _wobbly(c, a, b, width, fill, rng, amp):
    """A hand-drawn stroke from ``a`` to ``b``: ends exact, the middle wanders by ``amp``."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    n = _unit([-(b - a)[1], (b - a)[0]])
    t = np.linspace(0, 1, 24)
    f, ph = rng.uniform(1, 3), rng.uniform(0, 2 * np.pi)
    off = amp * np.sin(np.pi * t) * np.sin(2 * np.pi * f * t + ph)
    over = rng.uniform(0, 0.06)
    t2 = np.linspace(-over, 1 + over, 24)
    pts = a + (b - a) * t2[:, None] + n * off[:, None]
    dr.polyline(c.draw, pts, width, fill)


def _wobbly_circle(c, p, r, width, fill, rng):
    t = np.linspace(0, 2 * np.pi * rng.uniform(1.02, 1.15), 40)
    ph = rng.uniform(0, 2 * np.pi)
    rr = r * (1 + 0.07 * np.sin(2 * t + ph) + 0.04 * np.sin(3 * t + 2 * ph))
    t = t + rng.uniform(0, 2 * np.pi)
    pts = np.asarray(p)[None] + rr[:, None] * np.stack([np.cos(t), np.sin(t)], -1)
    dr.polyline(c.draw, pts, width, fill)


def _glyph(pg: _Page, p, r: float, kind: str, letter: str = ""):
    """A pin glyph of outer radius ``r`` (canvas px) centred on ``p``."""
    c, st, d = pg.c, pg.st, pg.c.draw
    fill, ink, w = tuple(st.pin_fill), tuple(st.ink), max(1.0, c.pin_stroke)
    if kind == "filled-dots":
        dr.disc(d, p, r, fill=fill)
    elif kind == "tiny-dots":
        dr.disc(d, p, r, fill=fill if not pg.dark else (230, 230, 230))
    elif kind == "lettered-discs":
        dr.disc(d, p, r, fill=fill if fill[0] < 120 or len(set(fill)) > 1 else (20, 20, 20))
        if letter:
            f = dr.font("sans", 1.3 * r)
            d.text((float(p[0]), float(p[1])), letter, font=f, fill=(255, 255, 255), anchor="mm")
    elif kind == "concentric-rings":
        dr.disc(d, p, r, fill=pg.bg if pg.dark else (255, 255, 255), outline=ink, width=w)
        dr.disc(d, p, 0.55 * r, outline=ink, width=w)
        if r > 8 * c.s and pg.c.rng.uniform() < 0.5:
            dr.disc(d, p, 0.18 * r, fill=ink)
    elif kind == "hollow-rings":
        if pg.c.rng.uniform() < 0.5:
            dr.disc(d, p, r, fill=pg.bg, outline=ink, width=w)
        else:
            dr.disc(d, p, r, outline=ink, width=w)
    elif kind == "checker-discs":
        dr.com_mark(d, p, r, stroke=w, ink=fill if fill[0] < 150 else ink, paper=(255, 255, 255))
    elif kind == "hand-sketch":
        _wobbly_circle(c, p, r, max(1.0, c.stroke), ink, pg.c.rng)


# -- page ---------------------------------------------------------------------------
def _axes(pg: _Page):
    c, rng = pg.c, pg.c.rng
    s = c.s
    x0, y0, x1, y1 = (v * s for v in pg.box)
    grid = _mix(pg.bg, (128, 128, 128), rng.uniform(0.12, 0.3))
    step = min(x1 - x0, y1 - y0) / rng.integers(4, 9)
    xs, ys = np.arange(x0, x1 + 1, step), np.arange(y1, y0 - 1, -step)
    dots = rng.uniform() < 0.25
    for x in xs:
        if dots:
            for y in ys:
                dr.disc(c.draw, (x, y), 1.2 * s, fill=grid)
        else:
            c.draw.line([(x, y0), (x, y1)], fill=grid, width=max(1, s // 2 + 1))
    if not dots:
        for y in ys:
            c.draw.line([(x0, y), (x1, y)], fill=grid, width=max(1, s // 2 + 1))
    ink = pg.line_colour()
    c.draw.rectangle([x0, y0, x1, y1], outline=ink, width=max(1, s))
    size = max(9.0, 0.8 * pg.st.font_size) * s
    f = dr.font("sans", size)
    dv = float(rng.choice([10, 20, 25, 0.5, 1, 0.2]))
    v0 = dv * int(rng.integers(-6, 1))  # ticks at round numbers
    for k, x in enumerate(xs):
        c.draw.line([(x, y1), (x, y1 + 4 * s)], fill=ink, width=max(1, s))
        c.draw.text((float(x), float(y1 + 6 * s)), f"{v0 + k * dv:g}", font=f, fill=ink, anchor="mt")
    for k, y in enumerate(ys):
        c.draw.line([(x0 - 4 * s, y), (x0, y)], fill=ink, width=max(1, s))
        c.draw.text((float(x0 - 6 * s), float(y)), f"{v0 + k * dv:g}", font=f, fill=ink, anchor="rm")
    if "plot_title" in pg.gui:
        title = str(rng.choice(["Four-bar linkage" if len(c.pos) == 4 else "Six-bar linkage" if len(c.pos) == 7
                                 else "Linkage", "Linkage Animation", "Mechanism", "Position analysis"]))
        if rng.uniform() < 0.5:
            title = f"θ = {rng.integers(0, 360)}°" if rng.uniform() < 0.5 else f"t = {rng.uniform(0, 5):.2f} s"
        c.draw.text(((x0 + x1) / 2, y0 - 0.5 * pg.gui["plot_title"] * s), title,
                    font=dr.font("sans", 0.7 * pg.gui["plot_title"] * s), fill=ink, anchor="mm")
    pg.drawn.add("axes-grid")


def _legend(pg: _Page):
    """A plot legend in a free corner of the axes: a line in each link colour with the
    pin glyph on it (the glyphs are pin-like: distractors)."""
    c, s = pg.c, pg.c.s
    names = ["Ground", "Crank", "Coupler", "Follower", "Rocker"][: min(4, len(c.mech.bodies) + 1)]
    size = max(9.0, 0.8 * pg.st.font_size) * s
    f = dr.font("sans", size)
    row = max(1.5 * size, 2.6 * c.r)
    line = max(2.2 * size, 3 * c.r)
    W = line + 0.6 * size + max(c.draw.textlength(n, font=f) for n in names) + 0.8 * size
    H = row * len(names) + 0.4 * size
    x0, y0, x1, y1 = (v * s for v in pg.box)
    m = 5 * s
    cands = [(x1 - W - m, y0 + m), (x0 + m, y0 + m), (x1 - W - m, y1 - H - m), (x0 + m, y1 - H - m)]
    grid = np.stack(np.meshgrid(np.linspace(0, W, 6), np.linspace(0, H, 4)), -1).reshape(-1, 2)
    score = c.clearances(np.array([np.array(p) + grid for p in cands]))
    best = int(np.argmax(score))
    if score[best] < 3 * c.r + 4 * s:
        return
    px, py = cands[best]
    c.draw.rectangle([px, py, px + W, py + H], fill=pg.bg, outline=_mix(pg.line_colour(), pg.bg, 0.6),
                     width=max(1, s // 2 + 1))
    marker = pg.st.pin if pg.st.pin in ("filled-dots", "hollow-rings", "concentric-rings", "tiny-dots") else None
    for k, name in enumerate(names):
        y = py + 0.2 * size + (k + 0.5) * row
        a, b = np.array([px + 0.4 * size, y]), np.array([px + 0.4 * size + line, y])
        col = tuple(pg.st.frame_colour) if k == 0 else pg.colour(k - 1)
        dr.capsule(c.draw, a, b, max(1.0, min(c.bar, 0.5 * row)), col)
        if marker:
            mid = (a + b) / 2
            _glyph(pg, mid, c.r, marker)
            c.distractors.append([*c.to_output(mid), c.r / s])
        c.draw.text((float(b[0] + 0.6 * size), float(y)), name, font=f, fill=pg.line_colour(), anchor="lm")
    c.avoid.append((np.array([px + W / 2, py + H / 2]), float(np.hypot(W, H) / 2)))


def _gui(pg: _Page):
    c, rng, s, g = pg.c, pg.c.rng, pg.c.s, pg.gui
    W, H = c.img.size
    d = c.draw
    bar = _COLOURS[int(rng.integers(len(_COLOURS)))] if rng.uniform() < 0.5 else _grey(rng.integers(40, 90))
    t = g["title"] * s
    d.rectangle([0, 0, W, t], fill=bar)
    f = dr.font("sans", 0.55 * t)
    d.text((0.02 * W, t / 2), str(rng.choice(["Linkage Simulator", "Four-bar GUI", "Mechanism", "Figure 1",
                                                "Simulation"])), font=f, fill=(255, 255, 255), anchor="lm")
    for k in range(3):
        cx = W - (0.6 + 1.1 * k) * t
        d.rectangle([cx - 0.22 * t, t * 0.3, cx + 0.22 * t, t * 0.7], outline=(255, 255, 255), width=max(1, s))
    panel_fill = _mix(pg.bg, (128, 128, 128), 0.15)
    knob = (40, 120, 220) if rng.uniform() < 0.5 else (90, 90, 90)
    ink = pg.line_colour()
    fs = dr.font("sans", max(9.0, 0.75 * pg.st.font_size) * s)
    if "left" in g or "right" in g:
        wpan = g.get("left", g.get("right")) * s
        xa = 0 if "left" in g else W - wpan
        d.rectangle([xa, t, xa + wpan, H], fill=panel_fill)
        y = t + 0.04 * H
        for k in range(int(rng.integers(2, 5))):
            d.text((xa + 0.08 * wpan, y), str(rng.choice(["Crank", "θ2", "Speed", "Length", "Angle"])) + f" {k + 1}",
                   font=fs, fill=ink, anchor="lm")
            y += 0.04 * H
            a, b = (xa + 0.1 * wpan, y), (xa + 0.9 * wpan, y)
            d.line([a, b], fill=_mix(ink, panel_fill, 0.5), width=max(1, round(0.4 * s * 3)))
            kx = a[0] + rng.uniform(0.1, 0.9) * (b[0] - a[0])
            kr = max(4.0, 0.012 * min(W, H))
            dr.disc(d, (kx, y), kr, fill=knob)
            c.distractors.append([*c.to_output((kx, y)), float(round(kr) / s)])
            y += 0.06 * H
        for name in ("Play", "Reset"):
            d.rounded_rectangle([xa + 0.1 * wpan, y, xa + 0.9 * wpan, y + 0.05 * H], radius=4 * s, fill=knob)
            d.text((xa + 0.5 * wpan, y + 0.025 * H), name, font=fs, fill=(255, 255, 255), anchor="mm")
            y += 0.07 * H
    else:
        b = g["bar"] * s
        d.rectangle([0, t, W, t + b], fill=panel_fill)
        x = 0.02 * W
        for name in ("File", "Edit", "View", "Run", "Help"):
            d.text((x, t + b / 2), name, font=fs, fill=ink, anchor="lm")
            x += d.textlength(name, font=fs) + 0.025 * W
    pg.drawn.add("gui")


# -- links and frame ----------------------------------------------------------------
def _edge(rgb, dark: bool):
    return _mix(rgb, (0, 0, 0) if not dark else (255, 255, 255), 0.45)


def _bar(pg: _Page, a, b, k: int, *, outline_pass: bool | None = None, width: float | None = None, colour=None):
    """One link bar; ``outline_pass`` True/False draws only the outline/fill (merged outlines)."""
    c, st = pg.c, pg.st
    col = tuple(colour or pg.colour(k))
    w = c.bar if width is None else width
    if st.pin == "hand-sketch":
        _wobbly(c, a, b, w, col, c.rng, amp=_wobble(c))
        return
    if st.link == "line-schematic":
        dr.capsule(c.draw, a, b, w, col)
    elif st.link == "outlined-bars":
        fill = _mix(col, (255, 255, 255), 0.75) if "colour" in pg.tags else (255, 255, 255)
        edge = col if "colour" in pg.tags else tuple(st.ink)
        if outline_pass is not False:
            dr.capsule(c.draw, a, b, w + 2 * c.stroke, edge)
        if outline_pass is not True:
            dr.capsule(c.draw, a, b, w, fill)
    elif st.link == "shaded-bars":
        for m, f in enumerate(np.linspace(0, 1, 5)):
            shade = _mix(_edge(col, False), _mix(col, (255, 255, 255), 0.6), f)
            dr.capsule(c.draw, a, b, w * (1 - 0.15 * m), shade)
    else:
        if "overlapping-bars" in pg.tags:
            dr.capsule(c.draw, a, b, w + 2 * max(1.0, 0.6 * c.stroke), _edge(col, pg.dark))
        dr.capsule(c.draw, a, b, w, col)


def _wobble(c) -> float:
    """How far a hand-drawn stroke wanders from the straight line: 0.5-1.5 output px, in canvas px."""
    return float(c.rng.uniform(0.5, 1.5) * c.s)


def _edges(pts):
    ring = pts[plate_order(pts)]
    return ring, [(ring[m], ring[(m + 1) % len(ring)]) for m in range(len(ring))]


def _plate(pg: _Page, pts, k: int):
    c, st = pg.c, pg.st
    ring, edges = _edges(pts)
    col = pg.colour(k)
    if "plates" not in pg.tags:
        return edges
    poly = [tuple(p) for p in ring]
    w = max(c.bar, 2.0) if st.link != "line-schematic" else 0.0
    if "translucent-plates" in pg.tags:
        mask = Image.new("L", c.img.size, 0)
        md = ImageDraw.Draw(mask)
        md.polygon(poly, fill=255)
        for a, b in edges:
            if w:
                dr.capsule(md, a, b, w, 255)
        alpha = c.rng.uniform(0.25, 0.55)
        mask = mask.point(lambda v, al=alpha: int(v * al))
        c.img.paste(col, (0, 0), mask)
        pg.drawn.add("translucent-plates")
    else:
        fill = _mix(col, pg.bg, 0.55)
        c.draw.polygon(poly, fill=fill)
        for a, b in edges:
            if w:
                dr.capsule(c.draw, a, b, w, fill)
    pg.drawn.add("plates")
    # Plates keep their edges as bars or lines, half the time.
    return edges if c.rng.uniform() < 0.5 or st.link == "line-schematic" else []


def _frame_bar(pg: _Page):
    c = pg.c
    g = [int(j) for j in np.flatnonzero(c.ground)]
    if len(g) < 2:
        return
    pts = c.pos[g]
    _, edges = _edges(pts) if len(g) > 2 else (None, [(pts[0], pts[1])])
    col = tuple(pg.st.frame_colour)
    for a, b in edges:
        if pg.st.link == "line-schematic" and c.rng.uniform() < 0.4:
            dr.dashed(c.draw, [a, b], max(1.0, c.bar * 0.8), col, dash=6 * c.s, gap=4 * c.s)
        else:
            _bar(pg, a, b, 0, colour=col)
    c.seg_a = np.vstack([c.seg_a, [a for a, _ in edges]])
    c.seg_b = np.vstack([c.seg_b, [b for _, b in edges]])
    pg.drawn.add("frame-bar")


def _ground(pg: _Page) -> list[bool]:
    from mechrec.synth._render import _best_direction, _symbol_size

    c, st = pg.c, pg.st
    out = [False] * len(c.pos)
    if st.ground == "no-ground-symbol":
        pg.drawn.add("no-ground-symbol")
        return out
    h = _symbol_size(c)
    ink = tuple(st.ink)
    w = max(c.stroke, 1.0)
    hatch = st.ground == "hatched-ground" or (st.ground == "triangle-ground" and c.rng.uniform() < 0.6)
    tri_fill = _mix(pg.colour(0), pg.bg, 0.5) if "colour" in pg.tags and c.rng.uniform() < 0.5 else pg.bg
    for j in np.flatnonzero(c.ground):
        j = int(j)
        u = _best_direction(c, j, h)
        c.symbol_dirs[j] = u
        p, n = c.pos[j], np.array([-u[1], u[0]])
        if st.ground == "hatched-ground":
            foot, half = p + u * c.r, 1.3 * c.r + 0.3 * h
        elif st.ground == "triangle-ground":
            foot, half = p + u * (c.r + 0.8 * h), 0.75 * h
            c.draw.polygon([tuple(p), tuple(foot + n * 0.55 * h), tuple(foot - n * 0.55 * h)], fill=tri_fill,
                           outline=ink, width=max(1, round(w)))
        else:  # block-ground
            foot, half = p + u * (c.r + 0.6 * h), 0.6 * h
            blk = [tuple(p + n * 0.45 * h), tuple(foot + n * 0.45 * h), tuple(foot - n * 0.45 * h),
                   tuple(p - n * 0.45 * h)]
            c.draw.polygon(blk, fill=_mix(ink, pg.bg, 0.4))
        dr.capsule(c.draw, foot + n * half, foot - n * half, w * 1.3, ink)
        if hatch:
            dr.hatch_lines(c.draw, foot + n * half, foot - n * half, u, length=0.35 * h,
                           spacing=max(0.22 * h, 3 * w), width=w, fill=ink)
        c.avoid.append((foot, half))
        c.avoid.append((p + u * (c.r + h * 0.4), 0.5 * h))
        out[j] = True
    pg.drawn.add(st.ground)
    if hatch:
        pg.drawn.add("hatched-ground")
    return out


def _links(pg: _Page):
    c = pg.c
    order = [int(k) for k in c.rng.permutation(len(c.mech.bodies))]
    crank = _crank(c)
    rad = 0.0
    if crank is not None:
        g, o, _ = crank
        rad = np.linalg.norm(c.pos[o] - c.pos[g]) + max(c.bar / 2, c.r) + 3 * c.s
    lo, hi = np.array(pg.box[:2]) * c.s, np.array(pg.box[2:]) * c.s
    inside = crank is not None and np.all(c.pos[crank[0]] - rad >= lo) and np.all(c.pos[crank[0]] + rad <= hi)
    if "disc-crank" in pg.tags and inside:
        col = pg.colour(0)
        dr.disc(c.draw, c.pos[g], rad, fill=_mix(col, pg.bg, 0.6), outline=_edge(col, pg.dark),
                width=max(1.0, c.stroke))
        pg.drawn.add("disc-crank")
    bars = []
    for k in order:
        body = c.mech.bodies[k]
        pts = c.pos[list(body)]
        if len(body) == 2:
            bars.append((pts[0], pts[1], k))
        else:
            bars.extend((a, b, k) for a, b in _plate(pg, pts, k))
    merged = pg.st.link == "outlined-bars" and "overlapping-bars" not in pg.tags
    if merged:
        for a, b, k in bars:
            _bar(pg, a, b, k, outline_pass=True)
        for a, b, k in bars:
            _bar(pg, a, b, k, outline_pass=False)
    else:
        for a, b, k in bars:
            _bar(pg, a, b, k)
    if "overlapping-bars" in pg.tags and pg.st.link != "line-schematic" and pg.st.pin != "hand-sketch":
        pg.drawn.add("overlapping-bars")
    if "colour" in pg.tags:
        pg.drawn.add("colour")


# -- marks that are not joints ------------------------------------------------------
def _far(c, p, k: float = 3.0) -> bool:
    """``p`` lies at least ``k`` pin radii from every joint and inside the page."""
    inside = np.all(p > 2 * c.r) and np.all(p < np.array(c.img.size) - 2 * c.r)
    return bool(inside and np.min(np.linalg.norm(c.pos - p, axis=1)) >= k * c.r + 4 * c.s)


def _ghost(pg: _Page):
    c = pg.c
    deltas = np.radians(c.rng.choice([-1, 1]) * c.rng.uniform(25, 70, size=4))
    poses = _canvas_poses(c, pg.topology, deltas)
    if poses is None:
        return
    ok = [k for k in range(len(poses)) if np.isfinite(poses[k]).all()]
    if not ok:
        return
    q = poses[ok[0]]
    faint = _mix(pg.colour(0) if "colour" in pg.tags else tuple(pg.st.ink), pg.bg, c.rng.uniform(0.55, 0.75))
    for b in c.mech.bodies:
        pts = q[list(b)]
        for a, e in (_edges(pts)[1] if len(b) > 2 else [(pts[0], pts[1])]):
            if c.rng.uniform() < 0.5:
                dr.dashed(c.draw, [a, e], max(1.0, min(c.bar, 3 * c.s)), faint, dash=6 * c.s, gap=4 * c.s)
            else:
                dr.capsule(c.draw, a, e, max(1.0, min(c.bar, 3 * c.s)), faint)
    rg = max(c.r, 3 * c.s)
    for j in range(len(q)):
        if pg.st.pin == "no-pins" or c.ground[j] or not _far(c, q[j], 2.5):
            continue
        dr.disc(c.draw, q[j], rg, fill=faint)
        c.distractors.append([*c.to_output(q[j]), float(round(rg) / c.s)])
        c.avoid.append((q[j], rg))
    pg.drawn.add("ghost-positions")


def _coupler(pg: _Page):
    """A coupler point on a moving body (and, with ``path-curve``, its path) drawn behind the links."""
    c = pg.c
    moving = [k for k, b in enumerate(c.mech.bodies) if not any(c.ground[j] for j in b)]
    if not moving:
        return
    k = moving[int(c.rng.integers(len(moving)))]
    body = list(c.mech.bodies[k])
    for _ in range(10):
        i, j = c.rng.choice(len(body), 2, replace=False)
        a, b = c.pos[body[i]], c.pos[body[j]]
        n = np.array([-(b - a)[1], (b - a)[0]])
        p = a + (b - a) * c.rng.uniform(0.25, 0.75) + n * c.rng.choice([-1, 1]) * c.rng.uniform(0.25, 0.7)
        if _far(c, p, 3.5) and c.clearance(p[None]) > -c.half_width() + 0:
            break
    else:
        return
    pg.coupler = (p, body, k)
    if "path-curve" not in pg.tags:
        return
    poses = _canvas_poses(c, pg.topology, np.radians(np.arange(0, 360, 3.0)))
    if poses is None:
        return
    pa, pb = poses[:, body[i]], poses[:, body[j]]
    u = b - a
    local = np.array([(p - a) @ u, u[0] * (p - a)[1] - u[1] * (p - a)[0]]) / (u @ u)
    w = pb - pa
    path = pa + local[0] * w + local[1] * np.stack([-w[:, 1], w[:, 0]], -1)
    good = np.isfinite(path).all(axis=1)
    if good.sum() < 10:
        return
    col = pg.colour(1) if "colour" in pg.tags else _mix(tuple(pg.st.ink), pg.bg, 0.3)
    col = _COLOURS[3] if "colour" in pg.tags and c.rng.uniform() < 0.4 else col
    width = max(1.0, c.s * c.rng.uniform(0.8, 1.8))
    runs, run = [], []
    for q, g in zip(path, good, strict=True):
        if g:
            run.append(q)
        elif run:
            runs.append(run)
            run = []
    if run:
        runs.append(run)
    full = bool(good.all())
    dashed = c.rng.uniform() < 0.35
    for r in runs:
        pts = np.array(r + ([r[0]] if full else []))
        if len(pts) < 2:
            continue
        if dashed:
            dr.dashed(c.draw, pts, width, col, dash=6 * c.s, gap=4 * c.s)
        else:
            dr.polyline(c.draw, pts, width, col)
    pg.drawn.add("path-curve")


def _coupler_point(pg: _Page):
    if not hasattr(pg, "coupler"):
        return
    c = pg.c
    p, body, k = pg.coupler
    col = pg.colour(k)
    for j in body[:2]:
        _bar(pg, c.pos[j], p, k, width=max(1.0, 0.6 * c.bar) if pg.st.link != "line-schematic" else c.bar)
    kind = pg.st.pin if pg.st.pin not in ("no-pins", "lettered-discs") else "filled-dots"
    r = float(round(c.r if pg.st.pin != "no-pins" else max(c.r, 3 * c.s)))
    if kind == "filled-dots" and c.rng.uniform() < 0.4:
        dr.disc(c.draw, p, r, fill=col if "colour" in pg.tags else tuple(pg.st.pin_fill))
    else:
        _glyph(pg, p, r, kind)
    c.distractors.append([*c.to_output(p), r / c.s])
    c.avoid.append((p, r))
    pg.drawn.add("coupler-point")


def _cog(pg: _Page):
    c = pg.c
    done = False
    for k in c.rng.permutation(len(c.mech.bodies)):
        p = c.pos[list(c.mech.bodies[int(k)])].mean(axis=0)
        r = float(round(max(0.8 * c.r, 4 * c.s, 0.4 * c.bar)))
        if not _far(c, p, 2.5) or any(np.linalg.norm(p - q) < r + rq for q, rq in c.avoid[len(c.pos):]):
            continue
        dr.com_mark(c.draw, p, r, stroke=max(1.0, 0.8 * c.stroke), ink=tuple(pg.st.ink), paper=(255, 255, 255))
        c.distractors.append([*c.to_output(p), r / c.s])
        c.avoid.append((p, r))
        done = True
        if c.rng.uniform() < 0.5:
            break
    if done:
        pg.drawn.add("centre-of-gravity")


def _arrows(pg: _Page):
    c = pg.c
    moving = [j for j in range(len(c.pos)) if not c.ground[j]]
    n = 0
    for j in c.rng.permutation(moving)[: int(c.rng.integers(1, 4))]:
        p = c.pos[int(j)]
        for _ in range(6):
            t = c.rng.uniform(0, 2 * np.pi)
            u = np.array([np.cos(t), np.sin(t)])
            length = max(4 * c.r, 30 * c.s) * c.rng.uniform(1, 2)
            tip = p + u * length
            if _far(c, tip, 2.0) and _far(c, p + u * 0.5 * length, 1.5):
                break
        else:
            continue
        col = _COLOURS[int(c.rng.choice([2, 3, 8]))] if "colour" in pg.tags else tuple(pg.st.ink)
        w = max(1.0, c.s * c.rng.uniform(1, 2.2))
        size = max(7 * c.s, 3 * w)
        c.draw.line([tuple(p), tuple(tip - u * size * 0.8)], fill=col, width=round(w))
        dr.arrow_head(c.draw, tip, u, size, col)
        c.avoid.append((tip, size))
        n += 1
    if n:
        pg.drawn.add("vector-arrows")


def _angle_arc(pg: _Page):
    c = pg.c
    crank = _crank(c)
    if crank is None:
        return
    g, o, _ = crank
    p = c.pos[g]
    arm = _unit(c.pos[o] - p)
    ref = np.array([1.0, 0.0]) if c.rng.uniform() < 0.6 else -arm[::-1] * [1, -1]
    radius = max(2.2 * c.r, 0.4 * np.linalg.norm(c.pos[o] - p))
    a0, a1 = np.arctan2(ref[1], ref[0]), np.arctan2(arm[1], arm[0])
    delta = (a1 - a0 + np.pi) % (2 * np.pi) - np.pi
    end = a0 + delta + np.sign(delta or 1) * np.radians(c.rng.uniform(12, 25))  # past the link: the arc crosses it
    t = np.linspace(a0, end, 30)
    pts = p + radius * np.stack([np.cos(t), np.sin(t)], -1)
    col = _COLOURS[3] if "colour" in pg.tags and c.rng.uniform() < 0.5 else tuple(pg.st.ink)
    w = max(1.0, c.s * c.rng.uniform(0.8, 1.6))
    dr.dashed(c.draw, [p, p + ref * radius * 1.3], w, col, dash=5 * c.s, gap=3 * c.s)
    dr.polyline(c.draw, pts, w, col)
    if c.rng.uniform() < 0.6:
        dr.arrow_head(c.draw, pts[-1], pts[-1] - pts[-3], 3 * c.s + 2.5 * w, col)
    pg.theta = pts[len(pts) // 2] + _unit(pts[len(pts) // 2] - p) * pg.st.font_size * c.s * 0.8
    pg.drawn.add("angle-arcs")


def _dimension(pg: _Page):
    c = pg.c
    k = int(c.rng.integers(len(c.mech.bodies)))
    body = c.mech.bodies[k]
    a, b = c.pos[body[0]], c.pos[body[1]]
    u = _unit(b - a)
    n = np.array([-u[1], u[0]])
    if (c.pos.mean(axis=0) - a) @ n > 0:
        n = -n
    off = 2.5 * c.r + 6 * c.s + c.bar
    a2, b2 = a + n * off, b + n * off
    col = tuple(pg.st.ink)
    w = max(1, round(0.8 * c.s))
    for p, q in ((a, a2), (b, b2)):
        c.draw.line([tuple(p + n * (c.r + 3 * c.s)), tuple(q + n * 4 * c.s)], fill=col, width=w)
    c.draw.line([tuple(a2), tuple(b2)], fill=col, width=w)
    size = max(6.0 * c.s, 1.0 * c.r)
    dr.arrow_head(c.draw, a2, a2 - b2, size, col)
    dr.arrow_head(c.draw, b2, b2 - a2, size, col)
    length = np.linalg.norm(b - a) / c.s * c.rng.uniform(0.1, 0.5)
    pg.dim = ((a2 + b2) / 2, f"{length:.0f}" if c.rng.uniform() < 0.5 else f"{length:.1f} mm")
    for m in range(5):
        c.avoid.append((a2 + (b2 - a2) * m / 4, 2 * c.s))
    pg.drawn.add("dimension-lines")


def _labels(pg: _Page):
    c = pg.c
    size = pg.st.font_size * c.s
    col = tuple(pg.st.ink)
    kind = "sans" if pg.st.font == "sans" else "italic"
    near = c.r + 0.35 * size
    if "labels" in pg.tags:
        scheme = int(c.rng.integers(4))
        for j in range(len(c.pos)):
            name = pg.names[j] if scheme < 2 else (f"q{j + 1}" if scheme == 2 else f"J{j + 1}")
            sub = ""
            if len(name) > 1 and scheme == 0:
                name, sub = name[0], name[1:]
            box = np.array([size * (0.7 * len(name) + 0.45 * len(sub)), size * 1.1])
            prefer = -c.symbol_dirs[j] if j in c.symbol_dirs else None
            centre = place(c, c.pos[j], box, near=near, prefer=prefer)
            dr.text(c.draw, centre, name, size=size, kind=kind, fill=col, sub=sub)
        if c.rng.uniform() < 0.35:
            for k, b in enumerate(c.mech.bodies):
                mid = c.pos[list(b)].mean(axis=0)
                pts = c.pos[list(b)]
                length = float(np.linalg.norm(pts[1] - pts[0]) / c.s * c.rng.uniform(0.05, 0.3))
                label = (f"Link{k + 2}", str(k + 2), f"{length:.1f}")[int(c.rng.integers(3))]
                centre = place(c, mid, np.array([size * 0.6 * len(label), size]), near=c.half_width() + 0.2 * size)
                dr.text(c.draw, centre, label, size=size * 0.9, kind="sans", fill=col)
        if hasattr(pg, "coupler") and "coupler-point" in pg.drawn:
            centre = place(c, pg.coupler[0], np.array([size, size * 1.1]), near=c.r + 0.3 * size)
            dr.text(c.draw, centre, "P", size=size, kind=kind, fill=col)
        pg.drawn.add("labels")
    if hasattr(pg, "theta"):
        dr.text(c.draw, pg.theta, "θ", size=size, kind="italic", fill=col, sub="2" if c.rng.uniform() < 0.5 else "")
    if hasattr(pg, "dim"):
        dr.text(c.draw, pg.dim[0], pg.dim[1], size=0.85 * size, kind="sans", fill=col)


def _table(pg: _Page):
    """A block of numbers (a table or lines of values) where the page has room."""
    c, rng = pg.c, pg.c.rng
    size = max(9.0, 0.8 * pg.st.font_size) * c.s
    f = dr.font("sans", size)
    if rng.uniform() < 0.5:
        rows = [["Link", "Length", "θ", "ω"]] + [[f"r{k + 1}", f"{rng.uniform(20, 120):.0f}",
                                                    f"{rng.uniform(0, 360):.1f}", f"{rng.uniform(-5, 5):.2f}"]
                                                   for k in range(int(rng.integers(2, 5)))]
    else:
        lines = (f"θ2 = {rng.uniform(0, 360):.1f}°", f"ω2 = {rng.uniform(1, 20):.2f} rad/s",
                 f"x = {rng.uniform(-50, 50):.3f}", f"t = {rng.uniform(0, 5):.2f} s")
        rows = [[s] for s in lines[: int(rng.integers(2, 5))]]
    cw = [max(c.draw.textlength(r[m], font=f) for r in rows) + 0.8 * size for m in range(len(rows[0]))]
    W, H = sum(cw), 1.5 * size * len(rows)
    x0, y0, x1, y1 = (v * c.s for v in pg.box)
    cands = [(x0 + 6 * c.s, y0 + 6 * c.s), (x1 - W - 6 * c.s, y0 + 6 * c.s), (x0 + 6 * c.s, y1 - H - 6 * c.s),
             (x1 - W - 6 * c.s, y1 - H - 6 * c.s), ((x0 + x1 - W) / 2, y1 - H - 6 * c.s)]
    grid = np.stack(np.meshgrid(np.linspace(0, W, 6), np.linspace(0, H, 4)), -1).reshape(-1, 2)
    score = c.clearances(np.array([np.array(p) + grid for p in cands]))
    best = int(np.argmax(score))
    if score[best] < 4 * c.s:
        return
    px, py = cands[best]
    col = tuple(pg.st.ink)
    lined = len(rows[0]) > 1
    for r, row in enumerate(rows):
        x = px
        for m, cell in enumerate(row):
            c.draw.text((x + 0.4 * size, py + (r + 0.5) * 1.5 * size), cell, font=f, fill=col, anchor="lm")
            if lined:
                c.draw.rectangle([x, py + r * 1.5 * size, x + cw[m], py + (r + 1) * 1.5 * size], outline=col,
                                 width=max(1, c.s // 2))
            x += cw[m]
    c.avoid.append((np.array([px + W / 2, py + H / 2]), float(np.hypot(W, H) / 2)))
    pg.drawn.add("table-or-text")


def _joint_names(c) -> list[str]:
    names, letter = [], 0
    for j in range(len(c.pos)):
        if c.ground[j] and c.rng.uniform() < 0.5:
            names.append(f"O{j + 1}")
        else:
            names.append(chr(ord("A") + letter))
            letter += 1
    return names


def _sketch_paper(pg: _Page):
    c = pg.c
    if c.rng.uniform() < 0.5:
        return
    blue = (170, 190, 225)
    gap = c.img.height / c.rng.integers(14, 26)
    for y in np.arange(gap, c.img.height, gap):
        c.draw.line([(0, float(y)), (c.img.width, float(y))], fill=blue, width=max(1, c.s // 2 + 1))
    if c.rng.uniform() < 0.5:
        c.draw.line([(0.1 * c.img.width, 0), (0.1 * c.img.width, c.img.height)], fill=(230, 150, 150),
                    width=max(1, c.s))



def _draw_tagged(pg, tags, steps) -> None:
    """Draw, in order, each ``(tag, draw)`` of ``steps`` whose tag the figure uses."""
    for tag, draw in steps:
        if tag in tags:
            draw(pg)

def render_modern(mechanism: Mechanism, style: ModernStyle, *, rng, width: int, height: int,
                  topology: str | None = None, effects: bool = True, clutter: bool = True):
    """Draw ``mechanism`` as a ``modern`` figure: (image (H, W, 3) uint8, Annotation).

    The mechanism is scaled (by at most 2x down) into the page's drawing area
    when GUI panels or plot margins take room; the annotation has the drawn
    positions. ``clutter=False`` leaves out the marks that are not joints (a
    coupler point, arrows, labels, tables, a ghost pose), ``effects=False`` the
    JPEG artefacts and the low resolution. See :func:`mechrec.synth.render`.
    """
    from mechrec.synth._render import SUPERSAMPLE, Canvas, _snap

    box, gui, mech = _layout(mechanism, style, rng, width, height)
    mech = _snap(mech, SUPERSAMPLE)
    # Pins of neighbouring joints do not overlap: a large ring shrinks to 0.3 of the
    # closest joint spacing (an inner ring keeps its 5 px).
    pos = mech.positions
    spacing = float(np.min(np.linalg.norm(pos[:, None] - pos[None], axis=-1) + 1e9 * np.eye(len(pos))))
    cap = max(3.5, 0.3 * spacing, 5.0 if style.pin == "concentric-rings" else 0.0)
    if style.pin not in ("tiny-dots", "no-pins") and style.pin_radius > cap:
        style = replace(style, pin_radius=cap, pin_stroke=min(style.pin_stroke, max(1.0, 0.2 * cap)))
    c = Canvas(mech, style, width, height, rng)
    c.mono = False
    c.img = Image.new("RGB", c.img.size, tuple(style.background))
    c.draw = ImageDraw.Draw(c.img)
    c.ink, c.paper = tuple(style.ink), tuple(style.background)
    pg = _Page(c, style, box, gui, topology)
    pg.names = _joint_names(c)
    tags = pg.tags
    if not clutter:
        tags -= set(MARKS)
    if style.pin == "hand-sketch":
        _sketch_paper(pg)
    _draw_tagged(pg, tags, (("axes-grid", _axes), ("gui", _gui), ("frame-bar", _frame_bar)))
    ground_symbols = _ground(pg)
    _draw_tagged(pg, tags, (("ghost-positions", _ghost), ("coupler-point", _coupler), ("dimension-lines", _dimension)))
    _links(pg)
    _coupler_point(pg)
    _draw_tagged(pg, tags, (("centre-of-gravity", _cog), ("angle-arcs", _angle_arc), ("vector-arrows", _arrows)))
    letters = [n[0] if style.pin == "lettered-discs" else "" for n in pg.names]
    for p, letter in zip(c.pos, letters, strict=True):
        _glyph(pg, p, c.r, style.pin, letter)
    _labels(pg)
    if "axes-grid" in tags and rng.uniform() < 0.3 and len(style.colours) > 1:  # a legend tells colours apart
        _legend(pg)
    if "table-or-text" in tags:
        _table(pg)
    small = c.img.reduce(SUPERSAMPLE)
    if effects and style.low_res > 1.0:
        lw, lh = max(8, round(width / style.low_res)), max(8, round(height / style.low_res))
        small = small.resize((lw, lh), Image.Resampling.BOX).resize((width, height), Image.Resampling.BILINEAR)
        pg.drawn.add("low-resolution")
    image, _ = print_page(small, style, rng=rng, effects=effects)
    if effects and style.jpeg:
        pg.drawn.add("jpeg-artefacts")
    joints = tuple(Joint(float(x), float(y), j.ground) for (x, y), j in zip(mech.positions, mech.joints, strict=True))
    used = [name for name in MODERN_CONVENTIONS if name in pg.drawn]
    extra = {"pin_radius": c.r / SUPERSAMPLE, "ground_symbols": ground_symbols,
             "distractors": [[round(float(v), 3) for v in p] for p in c.distractors],
             "rotation": 0.0, "conventions": used, "style_params": style.to_dict()}
    ann = Annotation(Mechanism(joints, mech.bodies), width=width, height=height, topology=topology,
                     style="modern", extra=extra)
    return image, ann
