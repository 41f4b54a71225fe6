"""Reading images robustly and turning them into ink-darkness grayscale.

One loader for every command that reads a picture (``detect``, ``recognize``):
PNG, JPEG, GIF (first frame), BMP, TIFF; grayscale, RGB, RGBA (transparent pixels
become white paper), palette and 16-bit images; EXIF orientation honoured. Anything
that is not a usable image raises :class:`~mechrec.errors.InputError` with one line
naming the file.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np

from mechrec.errors import InputError

MIN_SIDE = 8  # smaller images cannot hold a joint


def load_image(path, *, max_side: int | None = None) -> np.ndarray:
    """Read an image file as floats in [0, 1] (white paper = 1).

    With ``max_side``, an image larger than that on a side is reduced by an integer
    factor while it is decoded (Pillow's ``reduce``, a box filter), before any float
    copy exists, so a 10000 x 8000 figure never costs gigabytes; use
    :func:`load_image_scaled` to get the factor back.

    Parameters
    ----------
    path : str or Path
        The image file.

    Returns
    -------
    image : (H, W) or (H, W, 3) float32 ndarray
        Grayscale images stay 2-D; colour images are RGB. Alpha is composited over
        white; palette images are expanded; 16-bit images are scaled by 65535.

    Raises
    ------
    InputError
        The file is missing, empty, not an image, truncated, or smaller than
        ``MIN_SIDE`` pixels on a side.

    Examples
    --------
    >>> import tempfile, os
    >>> from PIL import Image
    >>> p = os.path.join(tempfile.mkdtemp(), "a.png")
    >>> Image.new("RGB", (20, 10), "white").save(p)
    >>> load_image(p).shape
    (10, 20, 3)
    """
    from PIL import Image, ImageOps, UnidentifiedImageError

    path = Path(path)
    if not path.exists():
        raise InputError("no such file", path=path)
    if path.is_dir():
        raise InputError("is a directory, not an image", path=path)
    if path.stat().st_size == 0:
        raise InputError("empty file, not an image", path=path)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error", Image.DecompressionBombWarning)
            with Image.open(path) as im:
                im.seek(0)  # first frame of an animation
                im.load()
                im = ImageOps.exif_transpose(im)
                if max_side is not None and max(im.size) > max_side:
                    factor = -(-max(im.size) // max_side)
                    if im.mode not in ("RGB", "RGBA", "L", "LA"):
                        im = im.convert("RGBA" if "A" in im.mode or "transparency" in im.info else "RGB")
                    im = im.reduce(factor)
                array = _to_array(im)
    except (UnidentifiedImageError, Image.DecompressionBombError, Image.DecompressionBombWarning) as exc:
        kind = "too large to decode safely" if "ecompression" in type(exc).__name__ else "not a readable image"
        raise InputError(kind, path=path) from None
    except (OSError, SyntaxError, ValueError, EOFError) as exc:
        raise InputError(f"corrupt or truncated image ({' '.join(str(exc).split())})", path=path) from None
    if min(array.shape[:2]) < MIN_SIDE:
        h, w = array.shape[:2]
        raise InputError(f"image is {w}x{h} pixels, too small (at least {MIN_SIDE} on each side)", path=path)
    return array


def load_image_scaled(path, *, max_side: int) -> tuple[np.ndarray, tuple[int, int]]:
    """:func:`load_image` with ``max_side``, and the file's own (width, height).

    Multiply coordinates in the returned array by ``width / array.shape[1]`` (and
    likewise for y) to report them in the file's pixels.
    """
    from PIL import Image

    image = load_image(path, max_side=max_side)
    with Image.open(path) as im:
        w, h = im.size
        if im.getexif().get(0x0112, 1) in (5, 6, 7, 8):  # EXIF says: displayed rotated by 90 degrees
            w, h = h, w
    return image, (int(w), int(h))


def _to_array(im) -> np.ndarray:
    """A PIL image as float32 in [0, 1], alpha composited over white."""
    mode = im.mode
    if mode in ("I;16", "I;16B", "I;16L", "I;16N", "I"):
        a = np.asarray(im, dtype=np.float64)
        top = 65535.0 if mode.startswith("I;16") or a.max() > 255 else 255.0
        return np.clip(a / top, 0, 1).astype(np.float32)
    if mode == "F":
        a = np.asarray(im, dtype=np.float64)
        top = max(float(np.nanmax(a)), 1.0) if a.size else 1.0
        return np.clip(np.nan_to_num(a, nan=top) / top, 0, 1).astype(np.float32)
    if mode == "1" or mode == "L":
        return np.asarray(im.convert("L"), dtype=np.float32) / 255.0
    has_alpha = mode in ("RGBA", "LA", "PA") or (mode == "P" and "transparency" in im.info)
    if has_alpha:
        rgba = np.asarray(im.convert("RGBA"), dtype=np.float32) / 255.0
        alpha = rgba[..., 3:]
        rgb = rgba[..., :3] * alpha + (1.0 - alpha)
        return _maybe_gray(rgb)
    return _maybe_gray(np.asarray(im.convert("RGB"), dtype=np.float32) / 255.0)


def _maybe_gray(rgb: np.ndarray) -> np.ndarray:
    if np.array_equal(rgb[..., 0], rgb[..., 1]) and np.array_equal(rgb[..., 1], rgb[..., 2]):
        return np.ascontiguousarray(rgb[..., 0])
    return rgb


DARK_PAGE = 0.5
"""Median brightness below which, in every channel, a page is read as drawn light on dark (default 0.5)."""


def ink_gray(image: np.ndarray) -> np.ndarray:
    """Grayscale that keeps coloured ink dark: the minimum over the channels.

    A luminance conversion maps pure red ink to 0.30 and pure yellow to 0.89, so
    coloured links fade; the channel minimum maps every saturated colour to dark and
    white paper to 1, which is what HOG and the geodesic cost need.

    A page whose median pixel is darker than :data:`DARK_PAGE` in every channel (a
    dark-themed simulator, plot or CAD view: light or coloured ink on black) is read
    inverted, ``1 -`` the maximum over the channels, so its ink is dark on light paper
    too. Light paper has a bright median pixel however much ink it carries, since line
    drawings are mostly paper. (Pins drawn darker than a dark page then come out
    lighter than it; reading every pixel by its distance from the paper colour instead
    did worse on the real set's dark figures, ``docs/real/``.)

    Parameters
    ----------
    image : (H, W) or (H, W, C) ndarray
        Values in [0, 1].

    Returns
    -------
    gray : (H, W) float32 ndarray
    """
    image = np.asarray(image, dtype=np.float32)
    if image.ndim == 3:
        # the channels' minimum as elementwise minima: a reduction over a short last
        # axis costs about ten times more, for the same values
        out = image[..., 0].copy()
        for k in range(1, min(image.shape[2], 3)):
            np.minimum(out, image[..., k], out=out)
        if out.size and np.median(out[::4, ::4]) < DARK_PAGE:
            top = image[..., 0].copy()
            for k in range(1, min(image.shape[2], 3)):
                np.maximum(top, image[..., k], out=top)
            if np.median(top[::4, ::4]) < DARK_PAGE:  # dark in every channel: read inverted
                np.subtract(np.float32(1.0), top, out=top)
                return top
        return out
    if image.ndim != 2:
        raise ValueError(f"expected a (H, W) or (H, W, C) image, got shape {image.shape}")
    if image.size and np.median(image[::4, ::4]) < DARK_PAGE:
        return np.float32(1.0) - image
    return image


def rescale(gray: np.ndarray, scale: float) -> np.ndarray:
    """Resize a grayscale image by ``scale`` (bilinear; anti-aliased when shrinking).

    Uses Pillow's resampling (a triangle filter widened by the shrink factor), about
    six times faster than :func:`skimage.transform.rescale` with anti-aliasing.
    The output has ``round(H * scale)`` x ``round(W * scale)`` pixels; pixel centres
    map as ``x_out = (x_in + 0.5) * scale - 0.5`` (up to rounding of the size).
    """
    gray = np.asarray(gray, dtype=np.float32)
    if scale == 1.0:
        return gray
    from PIL import Image

    h, w = gray.shape
    size = (max(1, round(w * scale)), max(1, round(h * scale)))
    return np.asarray(Image.fromarray(gray).resize(size, Image.Resampling.BILINEAR), dtype=np.float32)


def paper_normalize(gray: np.ndarray, *, ink_percentile: float = 0.5, min_span: float = 0.25) -> np.ndarray:
    """Stretch contrast so that paper is 1 and the darkest ink is 0.

    Scans and tinted paper put the paper at 0.8 and faint ink at 0.5; the detector
    was trained on stretched images, so it sees every figure at full contrast. Paper
    is the median gray value (line drawings are mostly paper), ink the
    ``ink_percentile`` percentile; the span is at least ``min_span`` so that a blank
    page's noise is not blown up.

    Parameters
    ----------
    gray : (H, W) ndarray

    Returns
    -------
    (H, W) float32 ndarray
    """
    gray = np.asarray(gray, dtype=np.float32)
    sample = gray[::3, ::3].ravel()
    paper = float(np.median(sample))
    ink = float(np.percentile(sample, ink_percentile))
    span = max(paper - ink, min_span)
    return np.clip(1.0 - (paper - gray) / np.float32(span), 0.0, 1.0).astype(np.float32)
