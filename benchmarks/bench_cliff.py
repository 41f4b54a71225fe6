"""No figure falls off a cliff: the whole `mechrec recognize` command on every figure, wall time and peak memory.

    python benchmarks/bench_cliff.py [--mech130 DIR] [--split held-out-scan-test] [--out report.json]

Runs ``mechrec recognize FIG --json ...`` once per figure, in its own process under
``/usr/bin/time -v`` (wall clock and maximum resident set size; without it, wall time
from Python and ``getrusage``), on:

* every figure of ``data/real/`` (PNG);
* with ``--mech130 DIR`` (``mechrec synth --preset mech130 --out DIR``), the images
  of the split file ``DIR/splits/SPLIT.txt``;
* a photo of a pen sketch on squared paper (:func:`squared_paper_photo`, 1140x800
  JPEG: a grid of light lines under the drawing, uneven light, camera noise, blur,
  a slight turn), the kind of page with many pin-like crossings.

Prints the worst five by wall time and by memory, the photo's row, and how many
figures exceed the limits of 3 s and 600 MB (the photo's: 2 s and 500 MB). The
in-process stage times come from each result's ``timing_s``.
"""

from __future__ import annotations

import argparse
import io
import json
import sys
import tempfile
from pathlib import Path

import numpy as np
from _timing import installed_env, timed_command

ROOT = Path(__file__).resolve().parents[1]
LIMIT_S, LIMIT_MB = 3.0, 600.0
PHOTO_LIMIT_S, PHOTO_LIMIT_MB = 2.0, 500.0


def squared_paper_photo(path: Path, *, seed: int = 3, width: int = 1140, height: int = 800) -> Path:
    """Write a photo-like JPEG of a six-bar drawn in pen on squared paper; the same seed, the same bytes."""
    from PIL import Image, ImageFilter

    from mechrec.synth import render_example

    rng = np.random.default_rng(seed)
    img, _ = render_example("watt-binary-ground", style="schematic", rng=rng, width=width, height=height,
                            effects=False)
    ink = 1.0 - np.asarray(img, np.float32).mean(axis=2, keepdims=True) / 255.0
    paper = np.ones((height, width, 3), np.float32) * np.array([245, 243, 236], np.float32)
    gap, line = 24, np.array([170, 195, 225], np.float32)  # 5 mm squares, every fifth line bolder
    for i, x in enumerate(range(7, width, gap)):
        paper[:, x : x + 1 + (i % 5 == 0)] = line
    for i, y in enumerate(range(11, height, gap)):
        paper[y : y + 1 + (i % 5 == 0), :] = line
    page = paper * (1 - ink) + np.array([40, 45, 90], np.float32) * ink  # blue-black ballpoint
    yy, xx = np.mgrid[0:height, 0:width]
    light = 0.78 + 0.22 * xx / width - 0.12 * (((xx - 0.6 * width) / width) ** 2 + ((yy - 0.4 * height) / height) ** 2)
    page = page * light[..., None] + rng.normal(0, 6, page.shape)
    im = Image.fromarray(np.clip(page, 0, 255).astype(np.uint8))
    im = im.rotate(2.5, resample=Image.BICUBIC, fillcolor=(90, 80, 70)).filter(ImageFilter.GaussianBlur(0.8))
    buf = io.BytesIO()
    im.save(buf, "JPEG", quality=70)
    path.write_bytes(buf.getvalue())
    return path


def run_one(figure: Path, tmp: Path) -> dict:
    """Wall seconds, peak RSS (MB) and stage times of one `mechrec recognize` command on ``figure``."""
    out = tmp / "result.json"
    out.unlink(missing_ok=True)
    cmd = [sys.executable, "-m", "mechrec", "recognize", str(figure), "--json", str(out)]
    wall, rss, proc = timed_command(cmd, env=installed_env())
    row = {"figure": figure.name, "wall_s": wall, "rss_mb": rss, "status": proc.returncode}
    if out.exists():
        rec = json.loads(out.read_text())
        row.update({k: rec["timing_s"].get(k) for k in ("detect", "connect", "optimize", "total")})
        row["detections"] = len(rec["detections"]["joints"])
        row["size"] = f"{rec['width']}x{rec['height']}"
    return row


def _table(rows: list[dict], key: str, title: str, k: int = 5) -> None:
    print(f"\n{title}\n")
    print("| figure | size | detections | wall s | peak MB | detect s | connect s | optimize s |")
    print("|---|---|---:|---:|---:|---:|---:|---:|")
    for r in sorted(rows, key=lambda r: -r[key])[:k]:
        print(f"| {r['figure']} | {r.get('size', '?')} | {r.get('detections', '?')} | {r['wall_s']:.2f} | "
              f"{r['rss_mb']:.0f} | {r.get('detect') or 0:.2f} | {r.get('connect') or 0:.2f} | "
              f"{r.get('optimize') or 0:.2f} |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--mech130", type=Path, help="a mech130 folder (mechrec synth --preset mech130)")
    ap.add_argument("--split", default="held-out-scan-test", help="split file of DIR/splits (default %(default)s)")
    ap.add_argument("--out", type=Path, help="write every row here (JSON)")
    args = ap.parse_args()
    tmp = Path(tempfile.mkdtemp())
    groups = {"real": sorted((ROOT / "data" / "real").glob("*.png"))}
    if args.mech130:
        names = (args.mech130 / "splits" / f"{args.split}.txt").read_text().split()
        groups[f"mech130 {args.split}"] = [args.mech130 / f"{n}.png" for n in names]
    groups["photo"] = [squared_paper_photo(tmp / "squared-paper-photo.jpg")]
    rows = {}
    for name, figures in groups.items():
        rows[name] = []
        for k, fig in enumerate(figures):
            rows[name].append(run_one(fig, tmp))
            print(f"\r{name}: {k + 1}/{len(figures)}", end="", file=sys.stderr, flush=True)
        print(file=sys.stderr)
    every = [r for name in rows if name != "photo" for r in rows[name]]
    for name in rows:
        if name == "photo":
            continue
        rs = rows[name]
        walls = sorted(r["wall_s"] for r in rs)
        print(f"\n{name}: {len(rs)} figures, median wall {np.median(walls):.2f} s, worst {walls[-1]:.2f} s, "
              f"peak memory worst {max(r['rss_mb'] for r in rs):.0f} MB; over {LIMIT_S:.0f} s: "
              f"{sum(w > LIMIT_S for w in walls)}, over {LIMIT_MB:.0f} MB: {sum(r['rss_mb'] > LIMIT_MB for r in rs)}")
    _table(every, "wall_s", "Worst five by wall time (real set and mech130 split)")
    _table(every, "rss_mb", "Worst five by peak memory (real set and mech130 split)")
    _table(rows["photo"], "wall_s", f"Squared-paper photo (limits {PHOTO_LIMIT_S:.0f} s, {PHOTO_LIMIT_MB:.0f} MB)", 1)
    if args.out:
        args.out.write_text(json.dumps(rows, indent=1) + "\n")


if __name__ == "__main__":
    main()
