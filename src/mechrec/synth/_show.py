"""Pictures of ground truth: an overlay of one annotation, a contact sheet of many.

Used by ``mechrec show``; works on any file :func:`mechrec.model.load_mechanism`
reads (annotations, LabelMe files, recognition results) whose image can be found.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw

from mechrec.errors import InputError
from mechrec.model import Mechanism, load_mechanism
from mechrec.model._load import image_path
from mechrec.synth._draw import font

_BODY_COLOURS = ((230, 25, 75), (60, 180, 75), (0, 130, 200), (245, 130, 48), (145, 30, 180), (70, 200, 200),
                 (240, 50, 230), (128, 128, 0), (0, 0, 128), (170, 110, 40))


def image_of(path) -> tuple[Image.Image, Mechanism, object]:
    """The image an annotation (or recognition result) at ``path`` describes, its
    mechanism and the parsed document. The image is looked up next to the file."""
    from mechrec.inputs import check_image_file

    path = Path(path)
    mech, doc = load_mechanism(path)
    p = image_path(path, doc)
    if p is None:
        name = getattr(doc, "image", None)
        raise InputError(f"image {name or path.with_suffix('.png').name!r} not found next to the file", path=path)
    check_image_file(p)
    try:
        return Image.open(p).convert("RGB"), mech, doc
    except OSError:
        raise InputError("cannot read the image (not a PNG/JPEG?)", path=p) from None


def overlay(image, mech: Mechanism, *, pin_radius: float | None = None, distractors=(), title: str = "") -> Image.Image:
    """Draw the ground truth over ``image``: bodies (one colour each, plates
    tinted), joints with their index, ground joints in red with a frame mark,
    distractors (pin-like marks that are not joints) as grey crosses.

    Parameters
    ----------
    image : (H, W, 3) uint8 ndarray or PIL Image
    mech : Mechanism
    pin_radius : float, optional
        Drawn pin radius; sets the joint marker size (default 1.2 % of the image).

    Returns
    -------
    PIL.Image.Image
    """
    base = (Image.fromarray(np.asarray(image, np.uint8)) if not isinstance(image, Image.Image) else image)
    base = base.convert("RGBA")
    layer = Image.new("RGBA", base.size, (0, 0, 0, 0))
    d = ImageDraw.Draw(layer)
    size = min(base.size)
    r = max(4.0, (pin_radius or 0.012 * size) * 1.3)
    w = max(2, round(0.006 * size))
    pos = mech.positions
    for k, body in enumerate(mech.bodies):
        col = _BODY_COLOURS[k % len(_BODY_COLOURS)]
        pts = pos[list(body)]
        if len(body) > 2:
            c = pts.mean(axis=0)
            ring = pts[np.argsort(np.arctan2(pts[:, 1] - c[1], pts[:, 0] - c[0]))]
            d.polygon([tuple(p) for p in ring], fill=(*col, 70))
        for a in range(len(body)):
            for b in range(a + 1, len(body)):
                d.line([tuple(pts[a]), tuple(pts[b])], fill=(*col, 210), width=w)
    ground = mech.ground_mask()
    f = font("sans", max(10, round(0.025 * size)))
    for i, (x, y) in enumerate(pos):
        col = (220, 0, 0) if ground[i] else (0, 60, 220)
        d.ellipse([x - r, y - r, x + r, y + r], outline=(*col, 255), width=w)
        if ground[i]:
            h = 1.8 * r
            d.polygon([(x, y + r), (x - h / 2, y + r + h), (x + h / 2, y + r + h)], outline=(*col, 255), width=w)
        d.text((x + r + 2, y - r - 2), str(i), font=f, fill=(*col, 255), anchor="lb")
    for x, y, *_ in distractors:
        d.line([(x - r, y - r), (x + r, y + r)], fill=(90, 90, 90, 230), width=w)
        d.line([(x - r, y + r), (x + r, y - r)], fill=(90, 90, 90, 230), width=w)
    if title:
        d.rectangle([0, 0, d.textlength(title, font=f) + 8, f.size + 8], fill=(255, 255, 255, 200))
        d.text((4, 4), title, font=f, fill=(0, 0, 0, 255), anchor="lt")
    return Image.alpha_composite(base, layer).convert("RGB")


def overlay_file(path) -> Image.Image:
    """:func:`overlay` of the annotation (or recognition result) at ``path``."""
    from mechrec.model import instantaneous_mobility

    img, mech, doc = image_of(path)
    extra = getattr(doc, "extra", {}) or {}
    bits = [b for b in (getattr(doc, "topology", None), getattr(doc, "style", None)) if b]
    title = " · ".join([*bits, f"M = {instantaneous_mobility(mech)}"])
    pin_radius = extra.get("pin_radius") if isinstance(extra.get("pin_radius"), int | float) else None
    distractors = extra.get("distractors") if isinstance(extra.get("distractors"), list) else ()
    return overlay(img, mech, pin_radius=pin_radius, distractors=distractors, title=title)


def annotation_files(folder, *, style: str | None = None) -> list[Path]:
    """Annotation files (``*.json`` with joints) in ``folder``, sorted; optionally one style only."""
    import json

    folder = Path(folder)
    out = []
    for p in sorted(folder.glob("*.json")):
        try:
            data = json.loads(p.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            continue
        if isinstance(data, dict) and "joints" in data and (style is None or data.get("style") == style):
            out.append(p)
    return out


def contact_sheet(paths, *, cols: int = 4, cell: int = 320, with_overlay: bool = False) -> Image.Image:
    """Thumbnails of the images behind ``paths`` (annotation files) in a grid, each
    captioned with its name, topology and style."""
    paths = list(paths)
    if not paths:
        raise InputError("no annotation files to show")
    cols = max(1, min(cols, len(paths)))
    rows = -(-len(paths) // cols)
    label_h = max(12, cell // 20)
    sheet = Image.new("RGB", (cols * cell, rows * (cell * 3 // 4 + label_h)), (255, 255, 255))
    d = ImageDraw.Draw(sheet)
    f = font("sans", label_h - 4)
    ch = cell * 3 // 4
    for k, p in enumerate(paths):
        img, _, doc = image_of(p)
        if with_overlay:
            img = overlay_file(p)
        img.thumbnail((cell - 8, ch - 8), Image.Resampling.LANCZOS)
        x0, y0 = (k % cols) * cell, (k // cols) * (ch + label_h)
        sheet.paste(img, (x0 + (cell - img.width) // 2, y0 + (ch - img.height) // 2))
        d.rectangle([x0 + 3, y0 + 3, x0 + cell - 4, y0 + ch - 4], outline=(200, 200, 200))
        caption = " ".join(b for b in (p.stem, getattr(doc, "topology", None), getattr(doc, "style", None)) if b)
        while len(caption) > 3 and d.textlength(caption, font=f) > cell - 8:
            caption = caption[:-2] + "…"
        d.text((x0 + cell // 2, y0 + ch + label_h // 2), caption, font=f, fill=(60, 60, 60), anchor="mm")
    return sheet
