"""Linkage-like drawings for the detector tests: pins, links, ground symbols.

Loaded by path from tests/conftest.py (the test folders are not packages); its fixtures
serve the vision and the command tests.
"""

import numpy as np
from skimage.draw import disk, line_aa, polygon_perimeter

from mechrec.vision import TrainingImage


def draw(joints, links, ground, *, shape=(240, 320), radius=5.0, ink=(0.0, 0.0, 0.0)):
    """RGB drawing: ``links`` as 2-px lines, pins as rings, hatched triangles under ground joints."""
    img = np.ones((*shape, 3), np.float32)
    ink = np.asarray(ink, np.float32)

    def stroke(r0, c0, r1, c1):
        for d in (0, 1):
            rr, cc, _ = line_aa(int(r0) + d, int(c0), int(r1) + d, int(c1))
            ok = (rr >= 0) & (rr < shape[0]) & (cc >= 0) & (cc < shape[1])
            img[rr[ok], cc[ok]] = ink

    for a, b in links:
        (xa, ya), (xb, yb) = joints[a], joints[b]
        stroke(ya, xa, yb, xb)
    for k, (x, y) in enumerate(joints):
        if ground[k]:
            h = 3 * radius
            tri = np.array([[y, x], [y + h, x - h], [y + h, x + h]])
            rr, cc = polygon_perimeter(tri[:, 0], tri[:, 1], shape=shape)
            img[rr, cc] = ink
            stroke(y + h, x - 1.6 * h, y + h, x + 1.6 * h)
            for t in np.linspace(-1.5 * h, 1.3 * h, 6):
                stroke(y + h, x + t, y + h + radius * 1.5, x + t - radius)
        rr, cc = disk((y, x), radius + 1.2, shape=shape)
        img[rr, cc] = ink
        rr, cc = disk((y, x), radius - 0.8, shape=shape)
        img[rr, cc] = 1.0
    return img


def four_bar(rng, *, shape=(240, 320), radius=5.0, ink=(0.0, 0.0, 0.0)):
    """A randomly placed four-bar with two ground pivots, as (rgb, TrainingImage)."""
    h, w = shape
    m = 6 * radius
    while True:
        base = rng.uniform([m, h * 0.5], [w * 0.5, h - m])
        span = rng.uniform(w * 0.3, w * 0.45)
        p0 = base
        p3 = base + [span, rng.uniform(-10, 10)]
        p1 = p0 + rng.uniform([-20, -h * 0.45], [40, -h * 0.25])
        p2 = p3 + rng.uniform([-40, -h * 0.45], [20, -h * 0.25])
        pts = np.array([p0, p1, p2, p3])
        d = np.hypot(*(pts[:, None] - pts[None]).transpose(2, 0, 1))
        if (pts.min(0) > m / 2).all() and (pts[:, 0] < w - m).all() and (pts[:, 1] < h - m).all() \
                and d[np.triu_indices(4, 1)].min() > 8 * radius:
            break
    ground = np.array([True, False, False, True])
    img = draw(pts, [(0, 1), (1, 2), (2, 3)], ground, shape=shape, radius=radius, ink=ink)
    gray = img.min(axis=2)
    return img, TrainingImage(gray, pts, ground, radius, name="drawn", edges=((0, 1), (1, 2), (2, 3)))


def drawn_training_set():
    """Six drawn four-bars and a small model trained on them."""
    from mechrec.vision import TrainSettings, train

    rng = np.random.default_rng(5)
    imgs = [four_bar(rng, radius=float(r))[1] for r in (4, 5, 6, 4, 5, 6)]
    model = train(imgs, settings=TrainSettings(negatives_per_image=60, hard_per_image=60), rng=0)
    return imgs, model


def neighbour_pairs(mech):
    """Pairs on two bodies that share a joint, but not on one body themselves."""
    edges = set(mech.edges)
    out = set()
    for a in mech.bodies:
        for b in mech.bodies:
            if a < b and set(a) & set(b):
                for i in a:
                    for k in b:
                        p = tuple(sorted((i, k)))
                        if i != k and p not in edges:
                            out.add(p)
    return sorted(out)
