"""Render a mechanism as a textbook figure, with its exact annotation.

Drawing happens on a canvas ``SUPERSAMPLE`` times larger than the image and is
box-filtered down (anti-aliasing). Output pixel ``x`` (pixel centres at integers)
is canvas coordinate ``s * (x + 0.5) - 0.5``; joints are snapped to the canvas grid
first, so every pin is drawn exactly where the annotation says. The print
effects (:mod:`mechrec.synth._print`) then rotate the page, and the annotation is
moved by the same affine map.
"""

from __future__ import annotations

import numpy as np
from PIL import Image, ImageDraw

from mechrec.model import Annotation, Joint, Mechanism
from mechrec.synth import _draw as dr
from mechrec.synth._clutter import draw_clutter
from mechrec.synth._geometry import plate_order
from mechrec.synth._print import print_page
from mechrec.synth._style import ALL_STYLES, Style, sample_style

SUPERSAMPLE = 2


class Canvas:
    """What the drawing steps share: the canvas, the style in canvas pixels, the layout."""

    def __init__(self, mech: Mechanism, style: Style, width: int, height: int, rng):
        s = SUPERSAMPLE
        self.s, self.style, self.rng, self.mech = s, style, rng, mech
        self.width, self.height = width, height
        # Grey-ink styles are drawn on one channel ("L"): a third of the pixels to
        # draw, filter and shake; the paper colour comes in at print time.
        self.mono = all(len(set(col)) == 1 for col in (style.ink, style.plate_fill, *style.colours))
        self.img = Image.new("L" if self.mono else "RGB", (width * s, height * s), 255 if self.mono else (255,) * 3)
        self.draw = ImageDraw.Draw(self.img)
        self.pos = s * (mech.positions + 0.5) - 0.5
        self.r = float(max(2, round(style.pin_radius * s)))
        """Pin radius on the canvas, whole pixels (see :func:`_draw.disc`)."""
        self.pin_stroke = (style.pin_stroke or style.stroke) * s
        self.stroke = style.stroke * s
        self.bar = style.bar * s
        self.ink, self.paper = self.col(style.ink), self.col((255, 255, 255))
        self.ground = mech.ground_mask()
        self.segments = self._segments()
        self.seg_a = np.array([a for a, _ in self.segments]).reshape(-1, 2)
        self.seg_b = np.array([b for _, b in self.segments]).reshape(-1, 2)
        self.avoid: list[tuple[np.ndarray, float]] = [(p, self.r) for p in self.pos]
        """Discs (centre, radius) that labels and clutter keep away from."""
        self.distractors: list[list[float]] = []
        """Pin-like marks that are not joints, [x, y, r] in output pixels."""
        self.symbol_dirs: dict[int, np.ndarray] = {}

    def _segments(self):
        out = []
        for b in self.mech.bodies:
            pts = self.pos[list(b)]
            if len(b) == 2:
                out.append((pts[0], pts[1]))
            else:
                ring = pts[plate_order(pts)]
                out.extend((ring[k], ring[(k + 1) % len(ring)]) for k in range(len(ring)))
        return out

    def col(self, rgb):
        """A colour for this canvas: the grey level on a one-channel canvas."""
        return int(rgb[0]) if self.mono else tuple(rgb)

    def half_width(self) -> float:
        return (self.bar / 2 + (self.stroke if self.style.link != "line" else 0.0))

    def clearances(self, pts: np.ndarray) -> np.ndarray:
        """Per group of points ((m, k, 2)): the smallest distance of any of its k points
        to a drawn link (its outer edge) or to an avoided disc; (m,) array."""
        pts = np.asarray(pts, float)
        flat = pts.reshape(-1, 1, 2)
        a, b = self.seg_a[None], self.seg_b[None]
        ab = b - a
        t = np.clip(np.sum((flat - a) * ab, -1) / np.maximum(np.sum(ab * ab, -1), 1e-9), 0, 1)
        d = np.linalg.norm(flat - (a + t[..., None] * ab), axis=-1).min(axis=1) - self.half_width()
        if self.avoid:
            centres = np.array([c for c, _ in self.avoid])
            radii = np.array([r for _, r in self.avoid])
            d = np.minimum(d, (np.linalg.norm(flat - centres[None], axis=-1) - radii).min(axis=1))
        return d.reshape(pts.shape[:-1]).min(axis=-1)

    def clearance(self, pts: np.ndarray) -> float:
        """Smallest distance from any of ``pts`` ((k, 2)) to a drawn link or avoided disc."""
        return float(self.clearances(np.atleast_2d(pts)[None])[0])

    def to_output(self, p) -> list[float]:
        return [float((p[0] + 0.5) / self.s - 0.5), float((p[1] + 0.5) / self.s - 0.5)]


def _snap(mech: Mechanism, s: int) -> Mechanism:
    pos = (np.round(s * (mech.positions + 0.5) - 0.5) + 0.5) / s - 0.5
    return Mechanism(tuple(Joint(float(x), float(y), j.ground) for (x, y), j in zip(pos, mech.joints, strict=True)),
                     mech.bodies)


# -- links and plates ---------------------------------------------------------------
def _colour(c: Canvas, k: int):
    return c.col(c.style.colours[k % len(c.style.colours)])


def _darker(rgb, f=0.55):
    return tuple(int(v * f) for v in rgb)


def _bar(c: Canvas, a, b, k: int):
    st, d = c.style, c.draw
    if st.link == "line":
        dr.capsule(d, a, b, c.bar, c.ink)
    elif st.link == "bar":
        dr.capsule(d, a, b, c.bar + 2 * c.stroke, c.ink)
        dr.capsule(d, a, b, c.bar, _colour(c, k))
    else:
        fill = _colour(c, k)
        if c.stroke > 0.5:
            dr.capsule(d, a, b, c.bar + 2 * c.stroke, _darker(fill))
        dr.capsule(d, a, b, c.bar, fill)


def _plate(c: Canvas, pts, k: int):
    st, d = c.style, c.draw
    ring = pts[plate_order(pts)]
    if st.plate == "bars":
        for m in range(len(ring)):
            _bar(c, ring[m], ring[(m + 1) % len(ring)], k)
        return
    poly = [tuple(p) for p in ring]
    fill = c.col(st.plate_fill) if st.plate == "shaded" else c.paper
    if st.link == "filled":
        fill = tuple(int(0.5 * v + 0.5 * 255) for v in _colour(c, k)) if len(st.colours) > 1 else st.plate_fill
    if st.link == "line":
        d.polygon(poly, fill=fill)
        if st.plate == "hatched":
            dr.hatch_polygon(c.img, ring, spacing=c.bar * 2.2, width=max(1, c.bar * 0.3), fill=c.ink)
        for m in range(len(ring)):
            dr.capsule(d, ring[m], ring[(m + 1) % len(ring)], c.bar, c.ink)
        return
    edge = c.ink if st.link == "bar" else _darker(_colour(c, k))
    outer = c.bar + 2 * c.stroke if (st.link == "bar" or c.stroke > 0.5) else 0
    if outer:
        d.polygon(poly, fill=edge)
        for m in range(len(ring)):
            dr.capsule(d, ring[m], ring[(m + 1) % len(ring)], outer, edge)
    d.polygon(poly, fill=fill)
    for m in range(len(ring)):
        dr.capsule(d, ring[m], ring[(m + 1) % len(ring)], c.bar, fill)
    if st.plate == "hatched":
        dr.hatch_polygon(c.img, ring, spacing=max(3.0, 0.45 * c.bar + 3 * c.stroke), width=max(1.0, c.stroke * 0.7),
                         fill=c.ink)


# -- ground symbols -----------------------------------------------------------------
def _away(c: Canvas, j: int) -> np.ndarray:
    """Unit vector at joint j pointing away from its links."""
    vec = np.zeros(2)
    for b in c.mech.bodies:
        if j in b:
            for i in b:
                if i != j:
                    v = c.pos[i] - c.pos[j]
                    vec += v / max(np.linalg.norm(v), 1e-9)
    n = np.linalg.norm(vec)
    return -vec / n if n > 1e-6 else np.array([0.0, 1.0])


def _symbol_size(c: Canvas) -> float:
    return max(3.2 * c.r, c.bar * 1.6 + 2 * c.r)


def _best_direction(c: Canvas, j: int, h: float) -> np.ndarray:
    p = c.pos[j]
    base = _away(c, j)
    t = np.linspace(0, 2 * np.pi, 16, endpoint=False)
    u = np.vstack([base, np.stack([np.cos(t), np.sin(t)], -1)])
    n = np.stack([-u[:, 1], u[:, 0]], -1)
    tip = p + u * (c.r + h)
    probe = np.stack([p + u * (c.r + 0.5 * h), tip, tip + n * 0.7 * h, tip - n * 0.7 * h], axis=1)
    score = c.clearances(probe) + 0.4 * h * u[:, 1] + 0.2 * h * (u @ base)
    return u[int(np.argmax(score))]


def _ground_symbol(c: Canvas, j: int, u: np.ndarray, h: float):
    d, st, p = c.draw, c.style, c.pos[j]
    n = np.array([-u[1], u[0]])
    w = max(c.stroke, 1.0)
    kind = st.ground if st.ground != "base" else "triangle"
    if kind == "hatch":
        foot = p + u * c.r
        half = 1.3 * c.r + 0.3 * h
    else:
        foot = p + u * (c.r + h * 0.8)
        half = 0.75 * h
        if kind == "triangle":
            tri = [tuple(p), tuple(foot + n * 0.55 * h), tuple(foot - n * 0.55 * h)]
            d.polygon(tri, fill=c.paper if st.link != "filled" else (225, 225, 225), outline=c.ink,
                      width=max(1, round(w)))
        else:  # bracket: a clevis around the pin
            rr = c.r * 1.45
            poly = [tuple(p + n * rr), tuple(foot + n * rr), tuple(foot - n * rr), tuple(p - n * rr)]
            d.polygon(poly, fill=c.paper, outline=c.ink, width=max(1, round(w)))
            dr.disc(d, p, rr, fill=c.paper, outline=c.ink, width=w)
            d.line([tuple(p + n * (rr - w / 2)), tuple(p - n * (rr - w / 2))], fill=c.paper, width=1)
    dr.capsule(d, foot + n * half, foot - n * half, w * 1.3, c.ink)
    dr.hatch_lines(d, foot + n * half, foot - n * half, u, length=0.35 * h, spacing=max(0.22 * h, 3 * w),
                   width=w, fill=c.ink)
    c.avoid.append((foot, half))
    c.avoid.append((p + u * (c.r + h * 0.4), 0.5 * h))


def _shared_base(c: Canvas, joints, h: float) -> bool:
    """One hatched base line under all ground pivots; False when the layout does not allow it."""
    pts = c.pos[joints]
    centred = pts - pts.mean(axis=0)
    axis = np.linalg.svd(centred)[2][0]
    normal = np.array([-axis[1], axis[0]])
    others = [i for i in range(len(c.pos)) if i not in joints]
    side = np.sign(np.sum((c.pos[others] - pts.mean(axis=0)) @ normal)) if others else 1.0
    normal = -normal * (side if side != 0 else 1.0)
    if others and np.max((c.pos[others] - pts.mean(axis=0)) @ normal) > -2 * h:
        return False
    for j in joints:
        if _away(c, j) @ normal < 0.2:
            return False
    off = float(np.max(pts @ normal)) + c.r + h * 0.8
    t = pts @ axis
    lo, hi = t.min() - h, t.max() + h
    a, b = axis * lo + normal * off, axis * hi + normal * off
    d, w = c.draw, max(c.stroke, 1.0)
    fill = c.paper if c.style.link != "filled" else (225, 225, 225)
    for p in pts:
        foot = p - normal * (p @ normal) + normal * off
        d.polygon([tuple(p), tuple(foot + axis * 0.5 * h), tuple(foot - axis * 0.5 * h)], fill=fill, outline=c.ink,
                  width=max(1, round(w)))
    dr.capsule(d, a, b, w * 1.3, c.ink)
    dr.hatch_lines(d, a, b, normal, length=0.35 * h, spacing=max(0.22 * h, 3 * w), width=w, fill=c.ink)
    for k in range(9):
        c.avoid.append((a + (b - a) * k / 8, 0.4 * h))
    for j in joints:
        c.symbol_dirs[j] = normal
    return True


def _draw_ground(c: Canvas) -> list[bool]:
    joints = [int(j) for j in np.flatnonzero(c.ground)]
    h = _symbol_size(c)
    if not (c.style.ground == "base" and len(joints) >= 2 and _shared_base(c, joints, h)):
        for j in joints:
            u = _best_direction(c, j, h)
            c.symbol_dirs[j] = u
            _ground_symbol(c, j, u, h)
    return [bool(g) for g in c.ground]


def render(mechanism: Mechanism, *, style: str | Style = "schematic", rng=None, width: int = 800,
           height: int = 600, topology: str | None = None, effects: bool = True, clutter: bool = True,
           conventions=None):
    """Draw ``mechanism`` as a textbook figure.

    Parameters
    ----------
    mechanism : Mechanism
        Joint positions in pixels of the ``width`` x ``height`` image (e.g. from
        :func:`~mechrec.synth.sample_mechanism`).
    style : str or Style
        A family in :data:`~mechrec.synth.ALL_STYLES` (the look is drawn from it with
        ``rng``), or a concrete :class:`Style`.
    rng : int, Generator or None
    width, height : int
    topology : str, optional
        Recorded in the annotation.
    effects, clutter : bool
        Turn off the print effects (paper, blur, noise, JPEG, rotation) or the
        clutter (labels, arrows, dimension lines, ...), e.g. for tests.
    conventions : sequence of str, optional
        ``style='modern'`` only: conventions the figure must use (names of
        :data:`mechrec.synth._modern.MODERN_CONVENTIONS`); the annotation of a
        ``modern`` figure lists those it drew in ``extra["conventions"]``.

    Returns
    -------
    image : (height, width, 3) uint8 ndarray
    annotation : Annotation
        Joints exactly at the drawn pin centres (after the page rotation). Extra
        keys: ``pin_radius`` (px, outer radius of every pin), ``ground_symbols``
        (per joint, whether a ground symbol is drawn at it), ``distractors``
        (``[x, y, r]`` of pin-like marks that are not joints: coupler points,
        centre-of-mass marks, pins of a neighbouring figure), ``rotation``
        (degrees), ``style_params`` (the concrete :class:`Style`).
    """
    rng = np.random.default_rng(rng)
    if isinstance(style, str):
        if style not in ALL_STYLES:
            raise ValueError(f"unknown style {style!r}; known: {', '.join(ALL_STYLES)}")
        style = sample_style(style, rng=rng, width=width, height=height, conventions=conventions)
    elif conventions:
        raise ValueError("conventions go with a family name, not with a concrete Style")
    if style.family == "modern":
        from mechrec.synth._modern import render_modern

        return render_modern(mechanism, style, rng=rng, width=width, height=height, topology=topology,
                             effects=effects, clutter=clutter)
    mech = _snap(mechanism, SUPERSAMPLE)
    c = Canvas(mech, style, width, height, rng)
    if clutter:
        draw_clutter(c, "behind")
    ground_symbols = _draw_ground(c)
    order = rng.permutation(len(mech.bodies))
    for k in order:
        body = mech.bodies[k]
        pts = c.pos[list(body)]
        if len(body) == 2:
            _bar(c, pts[0], pts[1], int(k))
        else:
            _plate(c, pts, int(k))
    if clutter:
        draw_clutter(c, "over")
    for p in c.pos:
        dr.pin(c.draw, p, c.r, style.pin, stroke=c.pin_stroke, ink=c.ink, paper=c.paper)
    if clutter:
        draw_clutter(c, "labels")
    small = c.img.reduce(SUPERSAMPLE)
    image, affine = print_page(small, style, rng=rng, effects=effects)
    pos = mech.positions @ affine[:, :2].T + affine[:, 2]
    joints = tuple(Joint(float(x), float(y), j.ground) for (x, y), j in zip(pos, mech.joints, strict=True))
    distractors = [[*(np.array(p[:2]) @ affine[:, :2].T + affine[:, 2]).tolist(), p[2]] for p in c.distractors]
    extra = {"pin_radius": c.r / SUPERSAMPLE, "ground_symbols": ground_symbols,
             "distractors": [[round(v, 3) for v in p] for p in distractors],
             "rotation": float(style.rotation if effects else 0.0), "style_params": style.to_dict()}
    ann = Annotation(Mechanism(joints, mech.bodies), width=width, height=height, topology=topology,
                     style=style.family, extra=extra)
    return image, ann
