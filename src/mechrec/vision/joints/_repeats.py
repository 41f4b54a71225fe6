"""Pins that repeat a confident detection's glyph: a second source of candidates (beyond the paper).

A figure draws its pins with one glyph, or a few: a lettered disc, a hollow ring, a
filled dot. Where the detector is sure of some pins and misses another drawn the same
way (a lettered disc beside a label, a pin under a grid line, a dot the first stage
never proposed), the missed one still looks like the ones it found. :func:`glyph_repeats`
cuts each confident detection's glyph out of the figure (a disc of ``mask_radius``
pin radii) and finds where else the figure draws it: the local maxima of the masked
normalised cross-correlation (Padfield, "Masked object registration in the Fourier
domain", IEEE TIP 2012), away from every existing detection.

A repeat is a candidate, not a joint: :func:`with_repeats` hands the most alike ones
to the second stage beside the first stage's candidates, each with the first-stage
strength of the candidate its glyph came from, and keeps what the second stage
verifies there. Letters, table cells and grid crossings that happen to look like a
pin are rejected there as they are everywhere else. A verified repeat only takes a
place among the joints the optimizer reads that the other detections leave free
(:attr:`JointDetections.repeated`), so it never displaces one of them. Measured on the real folds in
``docs/real/README.md``.

Only the glyph's disc is compared, not the links leaving it, which differ from pin to
pin. The correlation is computed on the figure shrunk so that the glyph's pin radius
is ``canonical_radius`` px, which bounds the cost whatever the pin size.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class RepeatSettings:
    """Where a glyph repeat is looked for, and how alike it must be."""

    min_similarity: float = 0.75
    """Masked normalised cross-correlation a place must reach to repeat a glyph (in [-1, 1])."""
    template_probability: float = 0.5
    """Only detections at least this probable lend their glyph."""
    max_templates: int = 6
    """At most this many glyphs (the most probable detections) are looked for."""
    mask_radius: float = 1.25
    """Radius of the compared disc, in the template's pin radii: the glyph and its rim."""
    canonical_radius: float = 5.0
    """Pin radius (px) the figure is shrunk to for the correlation (never enlarged)."""
    min_contrast: float = 0.05
    """A place whose ink variance under the disc is below this fraction of the glyph's
    is paper, not a glyph (its correlation is set to 0)."""
    separation: float = 2.0
    """A repeat closer than this many pin radii (and 8 px) to a detection or a stronger
    repeat is the same pin."""
    max_repeats: int = 6
    """At most this many repeats, the most alike, go to the second stage: a figure
    misses a few pins, not dozens, and each costs a verification."""


REPEATS = RepeatSettings()
"""The settings recognition detects with (measured in ``docs/real/README.md``)."""


def _fast_length(n: int) -> int:
    """The smallest 5-smooth integer (2^a 3^b 5^c) at least ``n``: a fast FFT length.

    ``scipy.fft.next_fast_len(n, real=True)`` gives the same (a test says so), but
    importing ``scipy.fft`` would cost a one-figure command about 0.2 s.
    """
    best = 1 << max(0, (n - 1).bit_length())
    p5 = 1
    while p5 < best:
        p35 = p5
        while p35 < best:
            q = p35
            while q < n:
                q *= 2
            best = min(best, q)
            p35 *= 3
        p5 *= 5
    return best


class _Correlator:
    """Masked normalised cross-correlation of small templates over one image.

    The image's spectra are computed once, and the masked sums of each distinct mask
    once (a figure's pins share one radius, so its templates share one mask); each
    template then costs one forward and one inverse FFT of the padded image size.
    """

    def __init__(self, image: np.ndarray, pad: int):
        from numpy.fft import rfft2

        self.image = np.asarray(image, np.float64)
        h, w = self.image.shape
        self.shape = (_fast_length(h + pad), _fast_length(w + pad))
        self.spectrum = rfft2(self.image, self.shape)
        self.spectrum2 = rfft2(self.image ** 2, self.shape)
        self._variance: dict[bytes, np.ndarray] = {}  # masked ink variance (times n), per mask

    def _corr(self, spectrum, kernel: np.ndarray) -> np.ndarray:
        from numpy.fft import irfft2, rfft2

        kh, kw = kernel.shape
        h, w = self.image.shape
        out = irfft2(spectrum * rfft2(kernel[::-1, ::-1], self.shape), self.shape)
        return out[kh // 2: kh // 2 + h, kw // 2: kw // 2 + w]

    def ncc(self, template: np.ndarray, mask: np.ndarray, min_contrast: float) -> np.ndarray:
        """``(H, W)`` in [-1, 1], indexed by the template's centre pixel; places whose
        masked ink variance is below ``min_contrast`` times the template's are 0."""
        mask = np.asarray(mask, bool)
        n = max(int(mask.sum()), 1)
        t = np.where(mask, template - template[mask].mean(), 0.0)
        energy = float((t ** 2).sum())
        if energy <= 0:
            return np.zeros(self.image.shape)
        key = mask.tobytes() + bytes(mask.shape)
        if key not in self._variance:
            m = mask.astype(float)
            s1, s2 = self._corr(self.spectrum, m), self._corr(self.spectrum2, m)
            self._variance[key] = np.maximum(s2 - s1 ** 2 / n, 0.0)
        var = self._variance[key]
        num = self._corr(self.spectrum, t)
        return np.where(var > min_contrast * energy, num / np.sqrt(np.maximum(var * energy, 1e-12)), 0.0)


def masked_ncc(image: np.ndarray, template: np.ndarray, mask: np.ndarray, *, min_contrast: float = 0.05) -> np.ndarray:
    """Normalised cross-correlation of ``template`` over ``mask`` at every pixel of ``image``.

    Output ``(H, W)`` in [-1, 1], indexed by the template's centre pixel (odd template
    sides); places whose masked ink variance is below ``min_contrast`` times the
    template's are 0.
    """
    return _Correlator(image, max(template.shape)).ncc(np.asarray(template, float), mask, min_contrast)


def glyph_repeats(gray: np.ndarray, xy: np.ndarray, radius: np.ndarray, probability: np.ndarray,
                  existing: np.ndarray, settings: RepeatSettings = RepeatSettings()):
    """Places that repeat the glyph of a probable detection, most alike first (at most
    ``settings.max_repeats``).

    Parameters
    ----------
    gray : (H, W) ndarray
        The stretched ink gray (paper 1, ink 0).
    xy, radius, probability : (n, 2), (n,), (n,) ndarrays
        The selected detections (pixels, pin radii in px, calibrated probabilities).
    existing : (m, 2) ndarray
        Every detection: no repeat is reported near one.

    Returns
    -------
    xy : (k, 2) ndarray
    similarity : (k,) ndarray
    template : (k,) int ndarray
        Index into ``xy`` of the detection whose glyph each place repeats.
    """
    from mechrec.vision._filters import maximum_filter3
    from mechrec.vision._image import rescale

    xy = np.asarray(xy, float).reshape(-1, 2)
    radius = np.asarray(radius, float)
    order = np.argsort(-np.asarray(probability, float), kind="stable")
    sources = [i for i in order if probability[i] >= settings.template_probability][:settings.max_templates]
    found = []  # (x, y, similarity, template, radius)
    correlators: dict[float, _Correlator] = {}  # one per working scale
    for i in sources:
        s = min(1.0, settings.canonical_radius / max(radius[i], 1e-6))
        if s not in correlators:  # padded for the largest template this scale can hold
            cap = int(np.ceil(max(radius) * s * settings.mask_radius)) + 1
            correlators[s] = _Correlator(rescale(gray, s) if s < 1 else gray, 2 * cap + 1)
        g = correlators[s].image
        rr = radius[i] * s * settings.mask_radius
        half = int(np.ceil(rr)) + 1
        cx, cy = (xy[i] + 0.5) * s - 0.5
        ix, iy = round(cx), round(cy)
        if iy - half < 0 or ix - half < 0 or iy + half >= g.shape[0] or ix + half >= g.shape[1]:
            continue  # the glyph is cut by the border
        patch = g[iy - half: iy + half + 1, ix - half: ix + half + 1]
        oy, ox = np.mgrid[-half: half + 1, -half: half + 1]
        mask = (ox + ix - cx) ** 2 + (oy + iy - cy) ** 2 <= rr ** 2
        ncc = correlators[s].ncc(patch, mask, settings.min_contrast)
        peaks = (ncc >= settings.min_similarity) & (ncc == maximum_filter3(ncc, -1.0))
        py, px = np.nonzero(peaks)
        for y, x in zip(py, px, strict=True):
            found.append(((x + 0.5) / s - 0.5, (y + 0.5) / s - 0.5, float(ncc[y, x]), int(i), float(radius[i])))
    found.sort(key=lambda f: -f[2])
    taken = [tuple(p) for p in np.asarray(existing, float).reshape(-1, 2)]
    out = []
    for x, y, c, i, r in found:
        if len(out) == settings.max_repeats:
            break
        if taken:
            pts = np.asarray(taken)
            if np.hypot(pts[:, 0] - x, pts[:, 1] - y).min() < max(settings.separation * r, 8.0):
                continue
        taken.append((x, y))
        out.append((x, y, c, i))
    if not out:
        return np.zeros((0, 2)), np.zeros(0), np.zeros(0, int)
    arr = np.asarray(out)
    return arr[:, :2], arr[:, 2], arr[:, 3].astype(int)


def with_repeats(gray: np.ndarray, first, verified, verifier, ground_at, calibration,
                 settings: RepeatSettings = RepeatSettings()):
    """The verified detections with those the second stage confirms at glyph repeats.

    Parameters
    ----------
    gray : (H, W) ndarray
        The working image (ink dark).
    first : tuple of (n, 2), (n,), (n,) ndarrays
        The first stage's candidates: positions, strengths and level radii.
    verified : tuple of (m, 2), (m,), (m,), (m,) ndarrays
        The second stage's detections: positions, strengths, ground strengths, radii.
    verifier : mechrec.vision.joints._verify.Verifier
    ground_at : callable
        First-stage ground scores at any points (as for :func:`verify`).
    calibration : tuple
        The model's joint calibration: which detections lend their glyph.

    Returns
    -------
    xy, strength, ground_strength, radius : the detections, strongest first
    repeated : (k,) bool ndarray
        Which of them were found at a repeat.
    """
    from mechrec.vision.joints._verify import verify
    from mechrec.vision.links._classifier import joint_probability

    fxy, fstrength, fradius = first
    xy, strength, ground, radius = verified
    unchanged = (*verified, np.zeros(len(xy), bool))
    if not len(xy) or not len(fxy):
        return unchanged
    probability = joint_probability(strength, calibration=calibration)
    rxy, _, source = glyph_repeats(gray, xy, radius, probability, np.vstack([xy, fxy]), settings)
    if not len(rxy):
        return unchanged
    # each repeat enters with the first-stage strength of the candidate its glyph came from
    origin = np.argmin(np.hypot(*(xy[source][:, None, :] - fxy[None]).transpose(2, 0, 1)), axis=1)
    # verified beside the first stage's candidates, which set the figure's context and pin radius
    vxy, vs, vg, vr = verify(gray, np.vstack([fxy, rxy]), np.concatenate([fstrength, fstrength[origin]]),
                             np.concatenate([fradius, fradius[origin]]), verifier, ground_at,
                             only=np.arange(len(fxy), len(fxy) + len(rxy)))
    if not len(vxy):
        return unchanged
    from_known = np.hypot(*(vxy[:, None, :] - xy[None]).transpose(2, 0, 1)).min(axis=1)
    from_repeat = np.hypot(*(vxy[:, None, :] - rxy[None]).transpose(2, 0, 1)).min(axis=1)
    new = (from_known > settings.separation * vr) & (from_repeat <= 1.5 * vr)
    if not new.any():
        return unchanged
    repeated = np.r_[np.zeros(len(xy), bool), np.ones(int(new.sum()), bool)]
    xy, strength = np.vstack([xy, vxy[new]]), np.concatenate([strength, vs[new]])
    ground, radius = np.concatenate([ground, vg[new]]), np.concatenate([radius, vr[new]])
    order = np.argsort(-strength, kind="stable")
    return xy[order], strength[order], ground[order], radius[order], repeated[order]
