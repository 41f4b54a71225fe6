"""Draw textbook-style linkage figures with exact annotations.

Writes NNNN.png and NNNN.json (design.md annotation format, with topology,
style, pin_radius, ground_symbols and distractors) to DIR. The same seed writes
the same bytes; image k is rebuilt alone from child k of SeedSequence(seed).
Existing files are never replaced unless --force.

  mechrec synth --out data/synth --n 500 --seed 1
  mechrec synth --out data/synth --n 50 --styles outline colour --topologies four-bar
  mechrec synth --out data/mix --n 600 --styles schematic outline colour plate scan modern
  mechrec synth --preset mech130 --out data/mech130   # 130 images + splits/
"""

from __future__ import annotations

import re

from mechrec.limits import integer, seed


def _size(text: str):
    m = re.fullmatch(r"(\d+)[x×](\d+)", text)
    if not m or not (16 <= int(m[1]) <= 8000 and 16 <= int(m[2]) <= 8000):
        import argparse

        raise argparse.ArgumentTypeError(f"expected WIDTHxHEIGHT in pixels (16-8000), got {text!r}")
    return int(m[1]), int(m[2])


def configure(p):
    p.add_argument("--out", required=True, metavar="DIR", help="output folder (created if missing)")
    p.add_argument("--n", type=integer(1, 100_000), default=None, metavar="N",
                   help="number of images (1..100000; not with --preset)")
    p.add_argument("--seed", type=seed, default=0, metavar="S", help="random seed (default 0)")
    p.add_argument("--styles", nargs="+", metavar="STYLE",
                   help="style families to draw from: schematic outline colour plate scan, and modern "
                        "(web figures: plots, simulators, CAD; only when named) (default the first five)")
    p.add_argument("--topologies", nargs="+", metavar="NAME",
                   help="atlas topologies, e.g. four-bar watt-ternary-ground eight-bar-03 "
                        "(default: 55%% four-bars, 35%% six-bars, 10%% eight-bars)")
    p.add_argument("--size", type=_size, default=None, metavar="WxH",
                   help="fixed image size, e.g. 800x600 (default: random, 320-1500 px across)")
    p.add_argument("--crossings", type=integer(0, 10), default=0, metavar="K",
                   help="allow up to K pairs of crossing links per figure, as textbooks sometimes draw (default 0)")
    p.add_argument("--preset", choices=["mech130"], default=None,
                   help="mech130: 130 images, 5 style families x 26, with split files in DIR/splits/")
    p.add_argument("--force", action="store_true", help="overwrite existing files in DIR")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")


def run(args) -> int:
    from mechrec.errors import InputError
    from mechrec.outputs import check_folder
    from mechrec.synth import make_dataset, make_preset

    check_folder(args.out)
    if args.preset:
        if args.n is not None or args.styles or args.topologies or args.size or args.crossings:
            raise InputError("--preset fixes the images: do not combine it with --n, --styles, --topologies, "
                             "--size, --crossings")
        make_preset(args.preset, args.out, seed=args.seed, progress=not args.no_progress, force=args.force)
        return 0
    if args.n is None:
        raise InputError("give --n N (or --preset mech130)")
    if not 0 <= args.crossings <= 10:
        raise InputError(f"--crossings must be 0..10, got {args.crossings}")
    from mechrec.synth import GeometrySettings

    make_dataset(args.out, n=args.n, seed=args.seed, styles=args.styles, topologies=args.topologies,
                 size=args.size, progress=not args.no_progress, force=args.force,
                 geometry=GeometrySettings(max_crossings=args.crossings))
    return 0
