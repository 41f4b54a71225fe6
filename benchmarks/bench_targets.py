"""The speed targets of one figure, this checkout against another, side by side in one run.

    git worktree add /tmp/old f69e1a4
    python benchmarks/bench_targets.py --baseline /tmp/old/src [--repeats 7]

Each row runs alternately with this checkout's ``src`` and the baseline's on
``PYTHONPATH`` (medians of ``--repeats``; peak memory from ``/usr/bin/time -v``):

* ``mechrec --help``;
* ``mechrec recognize`` on an 800x600 rendered figure (the Stephenson plate of
  ``bench_recognize.py``), the whole command, wall time and peak memory;
* the same figure in process, warm: ``recognize_array`` after one call, median of
  ``--repeats`` calls;
* ``mechrec recognize`` on the squared-paper photo of ``bench_cliff.py`` (1140x800
  JPEG), wall time and peak memory.

The environment is the caller's, so ``MECHREC_NO_NUMBA`` applies to both sides, but
with bytecode caching on (``PYTHONDONTWRITEBYTECODE`` removed): an installed package
has its ``.pyc`` files, and compiling every module anew costs a command 0.1 s.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from _timing import installed_env, timed_command  # noqa: E402

SRC = HERE.parent / "src"
TARGETS = {"help": 0.25, "command": 0.8, "in-process": 0.4, "photo": 2.0}

_WARM = """
import statistics, sys, time
import numpy as np
from PIL import Image
from mechrec.recognition import recognize_array
a = np.asarray(Image.open(sys.argv[1]).convert("RGB"), np.float32) / 255.0
recognize_array(a, rng=0)
times = []
for k in range(int(sys.argv[2])):
    t = time.perf_counter(); recognize_array(a, rng=k); times.append(time.perf_counter() - t)
print(statistics.median(times))
"""


def _env(src: Path) -> dict:
    """The caller's environment with ``src`` on the path and bytecode caching on, as in an installed package."""
    return installed_env(PYTHONPATH=str(src))


def _timed(cmd: list[str], src: Path) -> tuple[float, float]:
    """Wall seconds and peak resident memory (MB) of ``cmd`` with ``src`` first on the path."""
    wall, rss, proc = timed_command(cmd, env=_env(src))
    if proc.returncode not in (0, 1):
        raise SystemExit(f"{' '.join(cmd)} failed with {src}:\n{proc.stderr[-2000:]}")
    return wall, rss


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline", type=Path, required=True, help="the other checkout's src directory")
    ap.add_argument("--repeats", type=int, default=7)
    args = ap.parse_args()
    from bench_cliff import squared_paper_photo
    from PIL import Image

    from mechrec.synth import render_example

    tmp = Path(tempfile.mkdtemp())
    image, _ = render_example("stephenson-ternary-ground", style="plate", rng=8, width=800, height=600)
    figure = tmp / "plate.png"
    Image.fromarray(np.asarray(image)).save(figure)
    photo = squared_paper_photo(tmp / "photo.jpg")
    py = sys.executable
    rows = {
        "help": [py, "-m", "mechrec", "--help"],
        "command": [py, "-m", "mechrec", "recognize", str(figure), "--json", str(tmp / "out.json")],
        "in-process": [py, "-c", _WARM, str(figure), str(args.repeats)],
        "photo": [py, "-m", "mechrec", "recognize", str(photo), "--json", str(tmp / "photo.json")],
    }
    trees = {"before": args.baseline.resolve(), "after": SRC}
    results = {row: {name: [] for name in trees} for row in rows}
    for row, cmd in rows.items():
        for k in range(1 if row == "in-process" else args.repeats):
            for name in (list(trees) if k % 2 == 0 else list(trees)[::-1]):
                if row == "in-process":
                    out = subprocess.run(cmd, capture_output=True, text=True, env=_env(trees[name]),
                                         check=True).stdout
                    results[row][name].append((float(out.split()[-1]), float("nan")))
                else:
                    results[row][name].append(_timed(cmd, trees[name]))
            print(f"\r{row}: {k + 1}", end="", file=sys.stderr, flush=True)
        print(file=sys.stderr)
    print(f"before: {trees['before']}; after: {trees['after']}; medians of {args.repeats}")
    print()
    print("| what | before s | after s | ratio | target s | before MB | after MB |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    for row in rows:
        s = {n: statistics.median(t for t, _ in results[row][n]) for n in trees}
        mb = {n: statistics.median(m for _, m in results[row][n]) for n in trees}
        mem = " | ".join("" if np.isnan(mb[n]) else f"{mb[n]:.0f}" for n in trees)
        print(f"| {row} | {s['before']:.3f} | {s['after']:.3f} | {s['after'] / s['before']:.2f} | "
              f"{TARGETS[row]} | {mem} |")


if __name__ == "__main__":
    main()
