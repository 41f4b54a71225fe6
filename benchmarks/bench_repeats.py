"""What glyph repeats cost the detector: ``detect`` with and without them, side by side, per figure.

    python benchmarks/bench_repeats.py [--mech130 DIR] [--split held-out-scan-test] [--repeats 3]

For every figure of ``data/real/`` (and, with ``--mech130 DIR``, the images of
``DIR/splits/SPLIT.txt``), in process and warm, ``detect`` as recognition calls it
(detections down to -3) runs ``--repeats`` times with ``repeats=None`` and with the
default repeats, alternating. Prints per set the median of the per-figure ratios
(with / without), the median and largest added seconds, the slowest five figures with
repeats, and on how many figures the repeats added a detection.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def figures(mech130: str | None, split: str) -> dict[str, list[Path]]:
    sets = {"data/real": sorted((ROOT / "data" / "real").glob("*.png"))}
    if mech130:
        names = (Path(mech130) / "splits" / f"{split}.txt").read_text().split()
        sets[f"mech130 {split}"] = [Path(mech130) / f"{n}.png" for n in names]
    return sets


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--mech130", default=None, help="a `mechrec synth --preset mech130` folder")
    ap.add_argument("--split", default="held-out-scan-test")
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args(argv)

    from mechrec.vision import default_model, detect, ink_gray, load_image
    from mechrec.vision._image import paper_normalize
    from mechrec.vision.links._classifier import DETECTION_FLOOR

    model = default_model()
    print(f"{'set':28s} {'figures':>7s} {'ratio':>6s} {'added s, median':>15s} {'largest':>8s} "
          f"{'with more detections':>20s}")
    slow = []
    for name, paths in figures(args.mech130, args.split).items():
        ratios, added, more = [], [], 0
        for path in paths:
            gray = paper_normalize(ink_gray(load_image(path)))
            times = {False: [], True: []}
            counts = {}
            run = {False: lambda g=gray: detect(g, model, min_strength=DETECTION_FLOOR, normalized=True, repeats=None),
                   True: lambda g=gray: detect(g, model, min_strength=DETECTION_FLOOR, normalized=True)}
            for on in (False, True):
                counts[on] = len(run[on]())  # warm
            for _ in range(args.repeats):
                for on in (False, True):
                    t0 = time.perf_counter()
                    run[on]()
                    times[on].append(time.perf_counter() - t0)
            off, on = np.median(times[False]), np.median(times[True])
            ratios.append(on / off)
            added.append(on - off)
            more += counts[True] > counts[False]
            slow.append((on, off, path.name))
        print(f"{name:28s} {len(paths):7d} {np.median(ratios):6.2f} {np.median(added):15.3f} {max(added):8.3f} "
              f"{more:20d}")
    print("\nslowest with repeats (s): with, without")
    for on, off, fig in sorted(slow, reverse=True)[:5]:
        print(f"  {fig:48s} {on:6.3f} {off:6.3f}")


if __name__ == "__main__":
    main()
