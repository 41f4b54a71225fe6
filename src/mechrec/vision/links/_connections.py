"""Connection strengths between detected joints: normalised geodesic time (§3.1.2).

For a pair of joints (i, j) the paper computes the geodesic time on the inverted
grayscale image (ink is cheap to travel along, paper is dear), with the patches of
the *other* detected joints lightened in proportion to their strength (so a path
that runs through a third pin pays for it) and a small disc around i and j darkened
(so small localisation errors cost nothing), then divides by the Euclidean
distance. A pair on one rigid body is joined by a continuous stroke, so its
normalised time is near the ink level; a pair on neighbouring bodies must cross a
third pin or blank paper.

Here ``cost = gray`` in [0, 1] (white 1, ink 0) and the geodesic time is the
minimum cumulative cost (``skimage.graph.MCP_Geometric``), which is the paper's
eq. 2–3 on the inverted image up to the sign. The normalised time
``tau = t / (d - 2 r_d)`` (``r_d`` the darkened disc radius, so only the stretch
outside the free discs counts) is the mean cost per pixel along the best path: 0 on
solid ink, the paper level (about 1) on blank paper. The strength is

    s = 1 - tau / paper

with ``paper`` the median gray of the image, clipped to [0, 1]: 1 for a path wholly
on ink, 0 for a path over blank paper. It is comparable across images whatever the
paper tone.

Two accelerations keep this well under a second for ten joints:

* One geodesic map per *source* joint, not per pair. With the source's disc
  darkened and every other joint lightened, the time to joint j is the least
  cumulative cost on the rim of j's darkened disc: a path ends as soon as it enters
  that free disc, and outside it the cost image equals the pair's own (j's lightened
  patch lies inside its disc). The map is computed on a region of interest around
  the source and its partners only, and stops once every partner rim is reached.
* The cost image is min-pooled to a working resolution where pins are about
  ``work_radius`` pixels across, keeping thin strokes (min keeps ink).

And one limit: the searches of one figure cover at most ``search_area`` pixels. A
plot whose axis ticks and legend draw pin-like marks in every corner would otherwise
flood nearly the whole image once per detection (``docs/recognition/settings.md``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from skimage.graph import MCP_Geometric

from mechrec.vision._bilinear import bilinear
from mechrec.vision._filters import fill_thin_holes, square_erosion


@dataclass(frozen=True)
class ConnectionSettings:
    """Parameters of the connection-strength stage (§3.1.2), lengths in pin radii.

    ``disc_radius`` is both the darkened disc around the pair and the lightened
    patch around every other joint (the paper's 16 px disc is about 2.5 pin radii on
    its scans; links drawn as wide outlined bars need the patch to cover the bar).
    """

    disc_radius: float = 2.6
    light_gain: float = 1.0
    """Other joints' patches: contrast-normalised cost += gain * strength, clipped to 1."""
    gamma: float = 2.0
    """Cost = (contrast-normalised gray) ** gamma: ink near 0, paper 1."""
    roi_margin: float = 0.35
    """Region of interest: the joints' bounding box grown by this fraction of its span."""
    work_radius: float = 2.5
    """Pin radius in pixels at the working resolution (min-pooling factor)."""
    work_side: int = 700
    """Largest side of the working image (further min-pooling beyond it)."""
    tau_scale: float = 0.08
    """Strength mapping: s = exp(-tau / tau_scale)."""
    fill_width: float = 2.0
    """Enclosed paper strips up to this half-width (pin radii) count as ink (line feature)."""
    band: float = 0.5
    """Half-width of the straight-segment tolerance band, pin radii (line feature)."""
    use_line: bool = True
    """Multiply the geodesic strength by the straight-segment coverage (beyond the paper)."""
    search_area: float = 1.5e6
    """Most pixels the least-cost searches of one figure may cover, summed over the
    sources' regions of interest (``inf``: no limit). A figure over it has its geodesic
    times computed on a coarser working image (the pooling factor times the smallest
    integer that brings the sum under it): a plot with joint-like marks in all four
    corners otherwise floods the whole image once per detection."""

    def __post_init__(self):
        if not self.search_area > 0:
            raise ValueError(f"search_area must be positive, got {self.search_area}")


def _min_pool(gray: np.ndarray, f: int) -> np.ndarray:
    """Minimum over each ``f`` x ``f`` tile (the last ones padded by the edge values).

    Taken as ``f * f`` elementwise minima of strided views, several times faster
    than a reduction over two short axes, for the same values.
    """
    if f <= 1:
        return gray
    h, w = gray.shape
    hh, ww = -(-h // f) * f, -(-w // f) * f
    pad = np.pad(gray, ((0, hh - h), (0, ww - w)), mode="edge") if (hh, ww) != (h, w) else gray
    out = pad[0::f, 0::f].copy()
    for dy in range(f):
        for dx in range(f):
            if dy or dx:
                np.minimum(out, pad[dy::f, dx::f], out=out)
    return out


def _disc_mask(shape, cy, cx, r):
    h, w = shape
    y0, y1 = max(0, int(np.floor(cy - r))), min(h, int(np.ceil(cy + r)) + 1)
    x0, x1 = max(0, int(np.floor(cx - r))), min(w, int(np.ceil(cx + r)) + 1)
    yy, xx = np.ogrid[y0:y1, x0:x1]
    return (slice(y0, y1), slice(x0, x1)), (yy - cy) ** 2 + (xx - cx) ** 2 <= r * r


def cost_image(gray: np.ndarray, *, gamma: float = 2.0) -> np.ndarray:
    """Contrast-normalised travel cost: 0 on the darkest ink, 1 on the paper.

    The paper level is the median of the image and the ink level the median of the
    pixels clearly darker than paper (by 0.2), so a toned or shaded scan costs the
    same as a clean print however little ink the figure has.
    """
    gray = np.asarray(gray, dtype=np.float32)
    paper = float(np.median(gray))
    dark = gray[gray < paper - 0.2]
    ink = float(np.median(dark)) if dark.size >= 20 else float(gray.min())
    span = max(paper - ink, 0.05)
    return np.clip((gray - ink) / span, 0.0, 1.0) ** gamma


def _frame(gray, xy, radius, settings, coarsen: int = 1):
    """Working resolution: min-pooling factor, joints, free-disc radii and pin radius (working px).

    ``coarsen`` multiplies the factor the settings give (default 1): a coarser image for
    the geodesic searches of a figure over ``settings.search_area``.
    """
    xy = np.asarray(xy, float).reshape(-1, 2)
    radius = np.broadcast_to(np.asarray(radius, float), (len(xy),))
    h0, w0 = np.shape(gray)[:2]
    f = max(1, int(np.floor(np.median(radius) / settings.work_radius)), int(np.ceil(max(h0, w0) / settings.work_side)))
    f *= coarsen
    return f, xy / f, np.maximum(settings.disc_radius * radius / f, 1.5), float(np.median(radius)) / f


def _lighten(cost, pts, rd, strength, gain):
    """Other joints' patches: cost += gain * strength inside each free disc, in place."""
    light = np.clip(np.asarray(strength, float), 0.0, 1.0) * gain
    for k in range(len(pts)):
        sl, m = _disc_mask(cost.shape, pts[k, 1], pts[k, 0], rd[k])
        patch = cost[sl]
        patch[m] = np.minimum(1.0, patch[m] + light[k])
    return cost


class _RimSearch(MCP_Geometric):
    """Least-cost map from one source that stops once every partner's rim is reached.

    Dijkstra settles pixels in order of cumulative cost, so the first pixel of a rim
    to be settled holds that rim's least time, and no other rim pixel (settled later,
    or not at all) holds less: the search stops when each rim has had one, instead of
    settling every rim pixel (the far side of a partner's lightened disc is among the
    last pixels reached, often with most of the region of interest). Set ``rim_of``
    (flat Fortran-order pixel index, as the search reports it, -> partners whose rim
    holds it) and ``waiting`` (partners with a non-empty rim) before each search.
    """

    def goal_reached(self, index, cumcost):
        owners = self.rim_of.get(index)
        if owners is not None:
            self.waiting.difference_update(owners)
            if not self.waiting:
                return 2  # stop the search
        return 0


def _rim_times(roi: np.ndarray, start: tuple[int, int], rims: list) -> np.ndarray:
    """Least cumulative costs from ``start`` over ``roi``, as far as every rim needs (inf beyond).

    Compiled (:func:`mechrec.vision._compiled.rim_times`: no Python call
    per settled pixel) when Numba is in use, ``_RimSearch`` otherwise; the same values.
    """
    from mechrec.vision import _compiled

    if _compiled.available():
        return _compiled.rim_times(roi, start, rims)
    mcp = _RimSearch(roi, fully_connected=True)
    mcp.rim_of = {}
    for k, (ys, xs) in enumerate(rims):
        for flat in (ys + xs * roi.shape[0]).tolist():
            mcp.rim_of.setdefault(flat, []).append(k)
    mcp.waiting = {k for k, (ys, _) in enumerate(rims) if len(ys)}
    times, _ = mcp.find_costs([start])
    return times


def _roi(pts, rd, i, settings, h, w) -> tuple[slice, slice]:
    """Region of interest of the search from joint ``i``: the bounding box of ``i`` and
    its partners ``i+1 ...`` grown by ``roi_margin`` of its span and the largest free
    disc, inside the ``h`` x ``w`` working image."""
    group = pts[i:]
    lo, hi = group.min(axis=0), group.max(axis=0)
    span = max(float((hi - lo).max()), 1.0)
    margin = settings.roi_margin * span + rd.max() + 2
    x0, y0 = (np.maximum(lo - margin, 0)).astype(int)
    x1, y1 = (np.minimum(hi + margin + 1, (w, h))).astype(int)
    return slice(y0, y1), slice(x0, x1)


def search_area(gray, xy, radius, settings: ConnectionSettings, coarsen: int = 1) -> int:
    """Pixels the least-cost searches of :func:`geodesic_times` may cover: the summed
    areas of every source's region of interest, on the working image of :func:`_frame`
    (coarsened by ``coarsen``)."""
    f, pts, rd, _ = _frame(gray, xy, radius, settings, coarsen)
    h, w = -(-np.shape(gray)[0] // f), -(-np.shape(gray)[1] // f)
    area = 0
    for i in range(len(pts) - 1):
        ys, xs = _roi(pts, rd, i, settings, h, w)
        area += (ys.stop - ys.start) * (xs.stop - xs.start)
    return area


def geodesic_times(
    gray: np.ndarray,
    xy: np.ndarray,
    strength: np.ndarray,
    radius: np.ndarray | float,
    *,
    settings: ConnectionSettings = ConnectionSettings(),
    cost: np.ndarray | None = None,
) -> np.ndarray:
    """Normalised geodesic time ``tau`` of every pair, (N, N), diagonal 0.

    ``tau = t / d``: the least cumulative cost between the rims of the two free
    discs divided by the rim-to-rim distance, i.e. the mean cost per pixel along the
    best path (0 on ink, 1 on paper). Pairs whose discs overlap get 0. Parameters as
    :func:`connection_strengths`; ``cost`` is ``cost_image(gray, gamma=settings.gamma)``
    when the caller has it (default None: computed here; its medians are a good part
    of the cost of a small figure). A figure whose searches would cover more than
    ``settings.search_area`` pixels (:func:`search_area`) is searched on a working
    image coarser by the smallest integer factor that keeps them within it.
    """
    n = len(np.asarray(xy).reshape(-1, 2))
    tau = np.zeros((n, n))
    if n < 2:
        return tau
    k = 1  # the coarsening that keeps the searches within settings.search_area
    while k < max(np.shape(gray)[:2]) and search_area(gray, xy, radius, settings, k) > settings.search_area:
        k += 1
    f, pts, rd, _ = _frame(gray, xy, radius, settings, k)
    base = _min_pool(cost_image(gray, gamma=settings.gamma) if cost is None else cost, f)
    lit = _lighten(base.copy(), pts, rd, strength, settings.light_gain)
    h, w = base.shape
    for i in range(n - 1):
        partners = np.arange(i + 1, n)
        window = _roi(pts, rd, i, settings, h, w)
        y0, x0 = window[0].start, window[1].start
        roi = lit[window].copy()
        # The source's disc is free; so is each target's (its lit patch is the same
        # disc), which is why one map per source serves all its pairs.
        sl, m = _disc_mask(roi.shape, pts[i, 1] - y0, pts[i, 0] - x0, rd[i])
        roi[sl][m] = 0.0
        start = (int(np.clip(round(pts[i, 1] - y0), 0, roi.shape[0] - 1)),
                 int(np.clip(round(pts[i, 0] - x0), 0, roi.shape[1] - 1)))
        rims = []
        for j in partners:
            cy, cx = pts[j, 1] - y0, pts[j, 0] - x0
            sl, m = _disc_mask(roi.shape, cy, cx, rd[j] + 1.0)
            yy, xx = np.ogrid[sl[0], sl[1]]
            ys, xs = np.nonzero(m & ((yy - cy) ** 2 + (xx - cx) ** 2 > rd[j] ** 2))
            rims.append((ys + sl[0].start, xs + sl[1].start))
        dist = np.hypot(*(pts[partners] - pts[i]).T) - rd[i] - rd[partners]
        times = _rim_times(roi, start, rims)
        for j, (ys, xs), d in zip(partners, rims, dist, strict=True):
            t = float(np.min(times[ys, xs])) if len(ys) else np.inf
            tau[i, j] = tau[j, i] = 0.0 if d <= 1.0 else min(t / d, 1.0)
    return tau


def line_coverage(
    gray: np.ndarray,
    xy: np.ndarray,
    strength: np.ndarray,
    radius: np.ndarray | float,
    *,
    settings: ConnectionSettings = ConnectionSettings(),
) -> np.ndarray:
    """Ink coverage of the straight segment between each pair, (N, N) in [0, 1].

    Beyond the paper: the geodesic time cannot tell a pair on one body from a pair
    on two neighbouring bodies whose outlines touch near the shared pin (the best
    path simply runs along both), but the straight segment of such a pair crosses
    paper. Coverage is the mean of ``1 - cost`` along the segment between the two
    free discs, on the cost image with thin enclosed strips filled (bars drawn as
    outlines become solid), other joints' discs lightened, and a tolerance band of
    ``band`` pin radii (a min filter) so slightly bent or offset strokes count.
    """
    n = len(np.asarray(xy).reshape(-1, 2))
    out = np.zeros((n, n))
    if n < 2:
        return out
    f, pts, rd, r = _frame(gray, xy, radius, settings)
    cost = _min_pool(cost_image(gray, gamma=1.0), f)
    # bars drawn as outlines enclose a thin strip of paper: filled, they are solid; wide enclosed
    # regions (a loop closed by a drawn base line, an outlined plate) stay paper
    ink = fill_thin_holes(cost < 0.5, max_half_width=settings.fill_width * r)
    cost = np.where(ink, np.minimum(cost, 0.0), cost)
    band = max(1, round(settings.band * r))
    cost = square_erosion(cost, band)
    cost = _lighten(cost, pts, rd, strength, settings.light_gain)
    for i in range(n - 1):
        for j in range(i + 1, n):
            d = float(np.hypot(*(pts[j] - pts[i])))
            if d <= rd[i] + rd[j] + 1:
                out[i, j] = out[j, i] = 1.0
                continue
            t = np.linspace(rd[i] / d, 1 - rd[j] / d, max(4, int(d - rd[i] - rd[j])))
            line = pts[i] + t[:, None] * (pts[j] - pts[i])
            vals = bilinear(cost, line[:, 1], line[:, 0], mode="nearest")
            out[i, j] = out[j, i] = float(np.mean(1.0 - np.clip(vals, 0.0, 1.0)))
    return out


def connection_strengths(
    gray: np.ndarray,
    xy: np.ndarray,
    strength: np.ndarray,
    radius: np.ndarray | float,
    *,
    settings: ConnectionSettings = ConnectionSettings(),
) -> np.ndarray:
    """Symmetric (N, N) matrix of connection strengths in [0, 1], zero diagonal.

    ``s = exp(-tau / tau_scale)`` of the normalised geodesic time
    (:func:`geodesic_times`): 1 for a path wholly on ink, about 0.3 when a quarter
    of the path's length... crosses paper, near 0 over blank paper.

    Parameters
    ----------
    gray : (H, W) float ndarray
        Grayscale image in [0, 1], white 1, ink 0.
    xy : (N, 2) float ndarray
        Joint positions (x, y) in pixels of ``gray``.
    strength : (N,) float ndarray
        Detection strengths; positive values lighten the joints' patches.
    radius : float or (N,) float ndarray
        Detected pin radius of each joint in pixels.
    """
    tau = geodesic_times(gray, xy, strength, radius, settings=settings)
    s = np.exp(-tau / settings.tau_scale)
    if settings.use_line:
        s = s * line_coverage(gray, xy, strength, radius, settings=settings)
    np.fill_diagonal(s, 0.0)
    return s
