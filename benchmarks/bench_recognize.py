"""Recognition speed and memory: in-process per run, the whole command, peak RSS.

    python benchmarks/bench_recognize.py [--repeats 3]
    python benchmarks/bench_recognize.py --baseline OTHER/src [--repeats 5]

Prints a table: median in-process time of `recognize_array` (detect, connect,
optimize) on rendered 800x600 figures, the median wall time of the whole
`mechrec recognize` command (start-up included), and the peak resident memory of
the command on a 1500x1100 figure and on a 10000x8000 one (downscaled for
detection), from /usr/bin/time -v when it exists, else resource.getrusage.
Then the local search's cost: `optimize` on the same prepared detections with
``RecognitionSettings(climb=0)`` and with the default, alternating, medians.

With ``--baseline``, only the in-process stages instead, of two versions side by
side: this checkout's ``src`` and another one's (e.g. a ``git worktree`` of an
earlier commit), each in its own process, the two alternating run by run (one busy at
a time), medians and their ratio; a loaded machine slows both alike.
"""

from __future__ import annotations

import argparse
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from PIL import Image

from mechrec.recognition import recognize_array
from mechrec.synth import render_example

FIGURES = [("four-bar", "schematic", 5), ("watt-binary-ground", "outline", 4),
           ("stephenson-ternary-ground", "plate", 8)]


def peak_rss_mb(cmd: list[str]) -> float:
    if Path("/usr/bin/time").exists():
        proc = subprocess.run(["/usr/bin/time", "-v", *cmd], capture_output=True, text=True)
        m = re.search(r"Maximum resident set size \(kbytes\): (\d+)", proc.stderr)
        return int(m.group(1)) / 1024 if m else float("nan")
    import resource

    subprocess.run(cmd, capture_output=True)
    return resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024


def _worker() -> None:
    """Serve ``figure seed`` lines from stdin: the stage timings of one run as a JSON line."""
    import json

    arrays = []
    for top, style, seed in FIGURES:
        image, _ = render_example(top, style=style, rng=seed, width=800, height=600)
        arrays.append(np.asarray(image, np.float32) / 255.0)
    recognize_array(arrays[0], rng=0)  # warm the model cache
    print("ready", flush=True)
    for line in sys.stdin:
        fig, seed = map(int, line.split())
        print(json.dumps(recognize_array(arrays[fig], rng=seed).timing_s), flush=True)


def side_by_side(baseline: Path, repeats: int) -> None:
    """Stage medians of the ``baseline`` source tree (before) and of this one (after), alternating."""
    import json
    import os

    trees = {"before": Path(baseline).resolve(), "after": Path(__file__).resolve().parents[1] / "src"}
    workers = {}
    for name, src in trees.items():
        env = {**os.environ, "PYTHONPATH": str(src)}
        workers[name] = subprocess.Popen([sys.executable, __file__, "--worker"], stdin=subprocess.PIPE,
                                         stdout=subprocess.PIPE, text=True, env=env)
        if workers[name].stdout.readline().strip() != "ready":
            raise SystemExit(f"the {name} worker ({src}) did not start")
    times = {name: [[] for _ in FIGURES] for name in trees}
    for k in range(repeats):
        for fig in range(len(FIGURES)):
            order = list(trees) if (k + fig) % 2 == 0 else list(trees)[::-1]
            for name in order:
                workers[name].stdin.write(f"{fig} {k}\n")
                workers[name].stdin.flush()
                times[name][fig].append(json.loads(workers[name].stdout.readline()))
    for w in workers.values():
        w.stdin.close()
        w.wait()
    stages = ("detect", "connect", "optimize", "total")
    print(f"before: {trees['before']}; after: {trees['after']}; medians of {repeats}")
    print()
    print("| figure | " + " | ".join(f"{s} s: before → after (ratio)" for s in stages) + " |")
    print("|---|" + "---|" * len(stages))
    for fig, (top, style, _) in enumerate(FIGURES):
        cells = []
        for s in stages:
            a, b = (statistics.median(t[s] for t in times[name][fig]) for name in ("before", "after"))
            cells.append(f"{a:.3f} → {b:.3f} ({b / a:.2f})")
        print(f"| {top} ({style}) | " + " | ".join(cells) + " |")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--baseline", type=Path, default=None,
                    help="another checkout's src directory: time its in-process stages beside this one's")
    ap.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.worker:
        return _worker()
    if args.baseline is not None:
        return side_by_side(args.baseline, args.repeats)
    tmp = Path(tempfile.mkdtemp())
    print("| figure | detections | detect s | connect s | optimize s | in-process s (median) | command s (median) |")
    print("|---|---|---|---|---|---|---|")
    for top, style, seed in FIGURES:
        image, _ = render_example(top, style=style, rng=seed, width=800, height=600)
        path = tmp / f"{top}.png"
        Image.fromarray(np.asarray(image)).save(path)
        arr = np.asarray(image, np.float32) / 255.0
        recognize_array(arr, rng=0)  # warm the model cache
        runs = [recognize_array(arr, rng=k) for k in range(args.repeats)]
        t = {k: statistics.median(r.timing_s[k] for r in runs) for k in ("detect", "connect", "optimize", "total")}
        wall = []
        for k in range(args.repeats):
            t0 = time.perf_counter()
            subprocess.run([sys.executable, "-m", "mechrec", "recognize", str(path), "--seed", str(k)],
                           capture_output=True)
            wall.append(time.perf_counter() - t0)
        print(f"| {top} ({style}) | {len(runs[0].detections.xy)} | {t['detect']:.2f} | {t['connect']:.2f} | "
              f"{t['optimize']:.2f} | {t['total']:.2f} | {statistics.median(wall):.2f} |")
    print()
    print("| image | peak RSS of `mechrec recognize` (MB) |")
    print("|---|---|")
    image, _ = render_example("watt-binary-ground", style="outline", rng=4, width=1500, height=1100)
    big = tmp / "1500.png"
    Image.fromarray(np.asarray(image)).save(big)
    print(f"| 1500x1100 | {peak_rss_mb([sys.executable, '-m', 'mechrec', 'recognize', str(big)]):.0f} |")
    huge = tmp / "10000.png"
    Image.fromarray(np.asarray(image)).resize((10000, 8000), Image.Resampling.NEAREST).save(huge)
    print(f"| 10000x8000 | {peak_rss_mb([sys.executable, '-m', 'mechrec', 'recognize', str(huge)]):.0f} |")
    print()
    local_search_table(args.repeats)


def local_search_table(repeats: int) -> None:
    from mechrec.recognition._pipeline import RecognitionSettings, optimize, prepare

    default = RecognitionSettings()
    print(f"| figure | detections | climb 0: optimize s | climb {default.climb}: optimize s | ratio |")
    print("|---|---|---|---|---|")
    for top, style, seed in FIGURES:
        image, _ = render_example(top, style=style, rng=seed, width=800, height=600)
        prep = prepare(np.asarray(image, np.float32) / 255.0)
        times = {0: [], default.climb: []}
        for k in range(repeats):
            for climb in times:
                t0 = time.perf_counter()
                optimize(prep, settings=RecognitionSettings(climb=climb), rng=k)
                times[climb].append(time.perf_counter() - t0)
        a, b = (statistics.median(v) for v in times.values())
        print(f"| {top} ({style}) | {len(prep.xy)} | {a:.3f} | {b:.3f} | {b / a:.2f} |")


if __name__ == "__main__":
    main()
