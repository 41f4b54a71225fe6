"""Checks of the files a command reads, made where they enter (commands, web API).

Images are checked from their header before anything is decoded (pixel count and
shape within :mod:`mechrec.limits`), so a pixel bomb or a picture no drawing of a
linkage can be is refused in one line; detector models and text files are read
with every failure turned into an :class:`~mechrec.errors.InputError`.
"""

from __future__ import annotations

import warnings
from pathlib import Path

from mechrec.errors import InputError
from mechrec.limits import MAX_ASPECT, MAX_IMAGE_PIXELS


def check_image_file(path, *, max_pixels: int = MAX_IMAGE_PIXELS) -> tuple[int, int]:
    """The (width, height) of the image file at ``path``, read from its header.

    Raises
    ------
    InputError
        Not a readable image, more than ``max_pixels`` pixels, or one side more
        than :data:`~mechrec.limits.MAX_ASPECT` times the other.
    """
    from PIL import Image, UnidentifiedImageError

    path = Path(path)
    if not path.is_file():
        raise InputError("no such file" if not path.exists() else "is not a regular file", path=path)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", Image.DecompressionBombWarning)
            with Image.open(path) as im:
                w, h = im.size
    except (UnidentifiedImageError, Image.DecompressionBombError):
        raise InputError("not a readable image (or too large to decode safely)", path=path) from None
    except (OSError, SyntaxError, ValueError, EOFError) as exc:
        raise InputError(f"corrupt or truncated image ({' '.join(str(exc).split())})", path=path) from None
    if w * h > max_pixels:
        raise InputError(f"image is {w}x{h} = {w * h / 1e6:.1f} megapixels; the limit is "
                         f"{max_pixels / 1e6:.0f}", path=path)
    if min(w, h) > 0 and max(w, h) > MAX_ASPECT * min(w, h):
        raise InputError(f"image is {w}x{h} pixels, one side more than {MAX_ASPECT} times the other; "
                         "crop it to the figure", path=path)
    return int(w), int(h)


def load_detector(path):
    """The detector model at ``path``; an empty, truncated or foreign file is an InputError."""
    from mechrec.vision import DetectorModel

    path = Path(path)
    if path.is_file() and path.stat().st_size == 0:
        raise InputError("empty file, not a detector model", path=path)
    try:
        return DetectorModel.load(path)
    except InputError:
        raise
    except Exception as exc:  # a damaged archive fails in many ways inside numpy and zipfile
        raise InputError(f"not a detector model file ({type(exc).__name__})", path=path) from None


def load_second_stage_base(path):
    """The detector model at ``path`` whose first stage a second stage is fitted on
    (``--second-stage-from``); a model without a second stage is an InputError, since its
    candidate threshold and calibration are the second stage's."""
    model = load_detector(path)
    if model.verifier is None:
        raise InputError("a model without a second stage cannot lend its first stage to one (its "
                         "candidate threshold and calibration are the second stage's)", path=path)
    return model


def read_text(path, *, what: str = "file", max_bytes: int = 16 * 1024 * 1024) -> str:
    """The UTF-8 text of ``path`` (a byte-order mark allowed); anything else is an InputError."""
    path = Path(path)
    try:
        with open(path, "rb") as fh:
            raw = fh.read(max_bytes + 1)
    except FileNotFoundError:
        raise InputError(f"no such {what}", path=path) from None
    except IsADirectoryError:
        raise InputError(f"is a directory, not a {what}", path=path) from None
    except OSError as exc:
        raise InputError(f"cannot read: {exc.strerror or exc}", path=path) from None
    if len(raw) > max_bytes:
        raise InputError(f"larger than {max_bytes / 2**20:.0f} MB; is it a {what}?", path=path)
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError:
        raise InputError(f"not UTF-8 text (is it a {what}?)", path=path) from None
