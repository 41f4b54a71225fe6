"""Features of candidate joints for the second detection stage.

The HOG window of the first stage sees a pin as a blob of gradients, and so does a
letter O, a line crossing or a corner of a plate. What sets a revolute pin apart is
its *shape at the scale of the pin*: a round mark of one pin radius ``R`` with links
leaving it as straight bands of ink. These features describe that, rotation
invariantly, from the image itself around each candidate:

* **Polar profile.** Ink (``1 - gray``) is sampled on circles of ``RADII`` x ``R``
  around the candidate, ``ANGLES`` samples per circle, max-pooled into ``SECTORS``
  sectors (so a thin line crossing a large circle is never missed between two
  samples). Per circle: mean, max, min and standard deviation of the sectors, the
  number of ink runs (sectors above one half, counted cyclically) and the
  magnitudes of the first ``HARMONICS`` angular Fourier coefficients relative to
  the mean — all invariant to rotation and reflection.
* **Arms.** A link leaving the pin is ink along a ray over the whole annulus
  ``ARM_SPAN`` x ``R``: per sector the minimum ink over those circles; the number of
  such arms (runs above one half) and the two strongest.
* **Context from the first stage.** The candidate's HOG-SVM joint and ground scores,
  its score relative to the image's strongest candidate, its rank, and its pin
  radius relative to the median radius of the image's strongest candidates (the
  pins of one figure share one size).

Everything is computed from the working image and the candidates' positions and
radii in one vectorised pass of bilinear interpolation (:func:`mechrec.vision._bilinear.bilinear`,
the values of :func:`scipy.ndimage.map_coordinates`).
"""

from __future__ import annotations

import numpy as np

RADII = (0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0)
ANGLES = 96
SECTORS = 32
HARMONICS = 4
ARM_SPAN = (2.0, 5.0)
N_CONTEXT = 8  # strongest candidates whose radii set the image's pin size


def _runs(mask: np.ndarray) -> np.ndarray:
    """Cyclic runs of True along the last axis (a full circle of True counts as one)."""
    starts = mask & ~np.roll(mask, 1, axis=-1)
    n = starts.sum(axis=-1)
    return np.where(mask.all(axis=-1), 1, n)


def polar_ink(gray: np.ndarray, xy: np.ndarray, radius: np.ndarray) -> np.ndarray:
    """Max-pooled ink on circles around each candidate.

    Parameters
    ----------
    gray : (H, W) ndarray
        Ink dark, paper 1.
    xy : (n, 2) ndarray
        Candidate centres (x, y), pixels of ``gray``.
    radius : (n,) ndarray
        Pin radius of each candidate, pixels of ``gray``.

    Returns
    -------
    (n, len(RADII), SECTORS) float32 ndarray

    The circle of radius 0 is the centre itself, sampled once instead of ``ANGLES``
    times; the sectors pool the gray by a minimum before it is turned into ink
    (``1 - gray``, monotone, so the same values), on a third of the samples.
    """
    xy = np.asarray(xy, float).reshape(-1, 2)
    radius = np.broadcast_to(np.asarray(radius, float), (len(xy),))
    gray = np.asarray(gray, np.float32)
    out = np.empty((len(xy), len(RADII), SECTORS), np.float32)
    for s in range(0, len(xy), POLAR_CHUNK):  # each point's samples are its own: the chunks change no value
        out[s : s + POLAR_CHUNK] = _polar_chunk(gray, xy[s : s + POLAR_CHUNK], radius[s : s + POLAR_CHUNK])
    return out


POLAR_CHUNK = 256
"""Candidates per chunk of :func:`polar_ink`: their coordinates and samples (about
2 MB) stay in the processor's cache."""


def _polar_chunk(gray: np.ndarray, xy: np.ndarray, radius: np.ndarray) -> np.ndarray:
    """:func:`polar_ink` of a few candidates (float32 ``gray``, float ``xy`` and ``radius``)."""
    from mechrec.vision._bilinear import bilinear

    n = len(xy)
    theta = np.arange(ANGLES) * (2 * np.pi / ANGLES)
    radii = np.asarray(RADII)
    ring = radii != 0
    coords = np.empty((2, n, int(ring.sum()), ANGLES))
    if n and np.all(radius == radius[0]):  # one radius (the second stage's figure radius): one ring of offsets
        rho = radii[ring][:, None] * radius[0]  # (R', 1)
        np.add(xy[:, 1, None, None], rho * np.sin(theta), out=coords[0])
        np.add(xy[:, 0, None, None], rho * np.cos(theta), out=coords[1])
    else:
        rho = radii[ring][None, :, None] * radius[:, None, None]  # (n, R', 1)
        np.multiply(rho, np.sin(theta), out=coords[0])
        coords[0] += xy[:, 1, None, None]
        np.multiply(rho, np.cos(theta), out=coords[1])
        coords[1] += xy[:, 0, None, None]
    samples = bilinear(gray, coords[0], coords[1], mode="constant", cval=1.0)
    samples = samples.reshape(n, coords.shape[2], SECTORS, ANGLES // SECTORS)
    lightest = samples[..., 0].copy()
    for k in range(1, ANGLES // SECTORS):
        np.minimum(lightest, samples[..., k], out=lightest)
    centre = bilinear(gray, xy[:, 1], xy[:, 0], mode="constant", cval=1.0)
    out = np.empty((n, len(RADII), SECTORS), np.float32)
    out[:, ring] = 1.0 - lightest
    out[:, ~ring] = (1.0 - centre)[:, None, None]
    return out


def shape_features(polar: np.ndarray) -> np.ndarray:
    """Rotation-invariant descriptors of polar profiles, ``(n, F)`` float32."""
    n, n_r, _ = polar.shape
    mean = polar.mean(-1)
    spectrum = np.abs(np.fft.rfft(polar, axis=-1))[..., 1 : HARMONICS + 1] / SECTORS
    rel = spectrum / np.maximum(mean, 0.05)[..., None]
    parts = [mean, polar.max(-1), polar.min(-1), polar.std(-1), _runs(polar > 0.5).astype(float),
             rel.reshape(n, n_r * HARMONICS)]
    radii = np.asarray(RADII)
    span = (radii >= ARM_SPAN[0]) & (radii <= ARM_SPAN[1])
    arms = polar[:, span].min(axis=1)  # (n, SECTORS)
    top2 = -np.sort(-arms, axis=1)[:, :2]
    parts += [_runs(arms > 0.5)[:, None].astype(float), top2]
    return np.concatenate(parts, axis=1).astype(np.float32)


def context_features(strength: np.ndarray, ground_strength: np.ndarray, radius: np.ndarray) -> np.ndarray:
    """First-stage scores and image-level context, ``(n, 6)`` float32."""
    strength = np.asarray(strength, float)
    n = len(strength)
    if n == 0:
        return np.zeros((0, 6), np.float32)
    order = np.argsort(-strength, kind="stable")
    rank = np.empty(n)
    rank[order] = np.arange(n)
    typical = float(np.median(np.asarray(radius, float)[order[:N_CONTEXT]]))
    return np.column_stack([strength, ground_strength, strength - strength.max(), np.log1p(rank),
                            np.log(np.asarray(radius, float) / typical), np.full(n, np.log(n))]).astype(np.float32)


def candidate_features(gray: np.ndarray, xy: np.ndarray, radius: np.ndarray, context: np.ndarray) -> np.ndarray:
    """Second-stage feature vectors.

    Parameters
    ----------
    gray : (H, W) ndarray
        The working image the candidates were found in (ink dark).
    xy : (n, 2) ndarray
        Where to describe (a candidate or a position near it).
    radius : (n,) ndarray
        Pin radius, pixels of ``gray``.
    context : (n, 6) ndarray
        :func:`context_features` of the candidate each position belongs to.

    Returns
    -------
    (n, N_FEATURES) float32 ndarray
    """
    polar = polar_ink(gray, xy, radius)
    return np.concatenate([shape_features(polar), np.asarray(context, np.float32).reshape(-1, 6)], axis=1)


N_FEATURES = (5 + HARMONICS) * len(RADII) + 3 + 6


GROUND_SCALE = 2.0  # the ground trees also see the rings at twice the pin-radius scale (to 12 R)


def ground_features(gray: np.ndarray, xy: np.ndarray, radius: np.ndarray, context: np.ndarray) -> np.ndarray:
    """Ground-tree feature vectors: :func:`candidate_features` followed by the shape of the
    ink on the same rings at :data:`GROUND_SCALE` times the radius, ``(n, N_GROUND_FEATURES)``.

    A frame is often drawn away from its pin: a short bar to a bracket, or a hanger
    line up to a hatched base line, beyond the 6 pin radii the joint features see.
    The wide rings come last, so trees trained on :func:`candidate_features` alone
    (older models) read the same columns.
    """
    wide = shape_features(polar_ink(gray, xy, GROUND_SCALE * np.asarray(radius, float)))
    return np.concatenate([candidate_features(gray, xy, radius, context), wide], axis=1)


N_GROUND_FEATURES = N_FEATURES + (5 + HARMONICS) * len(RADII) + 3
