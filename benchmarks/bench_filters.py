"""The NumPy filters of ``mechrec.vision._filters`` against the scipy.ndimage calls they replace.

    python benchmarks/bench_filters.py [--repeats 9]

Prints, per operation, the median time of each on the working images of one
recognition (the min-pooled cost image of the Stephenson plate figure of
``bench_recognize.py``, 800x600, and of one real figure), alternating the two, and
the cost of ``import scipy.ndimage`` in a fresh interpreter (median of
``--repeats``), which a one-figure command no longer pays. Both give the same values
(``tests/vision/test_filters.py``).
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from _timing import installed_env  # noqa: E402

sys.path.insert(0, str(HERE.parent / "tests" / "vision"))
from test_filters import scipy_thin_holes  # noqa: E402  (the code the NumPy form replaced)

ROOT = HERE.parent
REAL = ROOT / "data" / "real" / "vlfourbar-grashof.png"


def _working_image(gray: np.ndarray):
    """The min-pooled cost image, ink mask and pin radius that ``line_coverage`` works on (default detections)."""
    from mechrec.vision import default_model, detect, paper_normalize
    from mechrec.vision.links._connections import ConnectionSettings, _frame, _min_pool, cost_image

    det = detect(paper_normalize(gray), default_model(), normalized=True)
    settings = ConnectionSettings()
    f, _, _, r = _frame(gray, det.xy, det.radius, settings)
    cost = _min_pool(cost_image(gray, gamma=1.0), f)
    return cost, cost < 0.5, settings.fill_width * r, max(1, round(settings.band * r))


def _operations(cost, ink, width, band) -> dict:
    """Each operation of one working image: its NumPy and its scipy.ndimage call."""
    from scipy import ndimage as ndi

    from mechrec.vision import _filters as F

    box = np.ones((2 * band + 1,) * 2, bool)
    return {
        f"thin holes ({ink.shape[1]}x{ink.shape[0]})": (lambda: F.fill_thin_holes(ink, width),
                                                        lambda: scipy_thin_holes(ink, width)),
        "fill holes": (lambda: F.filled_holes(ink, None)[1], lambda: ndi.binary_fill_holes(ink)),
        f"square erosion, half {band}": (lambda: F.square_erosion(cost, band),
                                         lambda: ndi.grey_erosion(cost, footprint=box)),
        "3x3 maximum": (lambda: F.maximum_filter3(cost, -1.0),
                        lambda: ndi.maximum_filter(cost, size=3, mode="constant", cval=-1.0)),
    }


def _median_pair(ours, theirs, repeats: int) -> tuple[float, float]:
    a, b = [], []
    for _ in range(repeats):
        for fn, out in ((ours, a), (theirs, b)):
            t = time.perf_counter()
            fn()
            out.append(time.perf_counter() - t)
    return statistics.median(a), statistics.median(b)


def _import_cost(repeats: int) -> float:
    code = "import time, numpy; t = time.perf_counter(); import scipy.ndimage; print(time.perf_counter() - t)"
    return statistics.median(float(subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                                                  check=True, env=installed_env()).stdout) for _ in range(repeats))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=9)
    args = ap.parse_args()
    from PIL import Image

    from mechrec.synth import render_example
    from mechrec.vision._image import ink_gray

    plate, _ = render_example("stephenson-ternary-ground", style="plate", rng=8, width=800, height=600)
    figures = {"plate 800x600": ink_gray(np.asarray(plate, float) / 255.0)}
    if REAL.exists():
        figures[REAL.stem] = ink_gray(np.asarray(Image.open(REAL).convert("RGB"), float) / 255.0)
    print("| figure | operation | NumPy (ms) | scipy.ndimage (ms) | ratio |")
    print("|---|---|---:|---:|---:|")
    for name, gray in figures.items():
        cost, ink, width, band = _working_image(gray)
        rows = _operations(cost, ink, width, band)
        for op, (ours, theirs) in rows.items():
            a, b = _median_pair(ours, theirs, args.repeats)
            print(f"| {name} | {op} | {a * 1e3:.2f} | {b * 1e3:.2f} | {a / b:.2f} |")
    print(f"\n`import scipy.ndimage` after NumPy, fresh interpreter: {_import_cost(args.repeats) * 1e3:.0f} ms "
          f"(median of {args.repeats})")


if __name__ == "__main__":
    main()
