"""The vision-based study (paper §4.2.2): Table 3 on a split of a dataset.

Trains the detector on the split's training images (or uses --model), runs the whole
recognizer --runs times per test image with different seeds on Dask, and writes
DIR/table3.md (Table 3's measures beside the paper's, per-image results and the
stage that loses each image), DIR/figure6.png and DIR/lost-K.png (every figure with a
run not at rank 1). With --folds (a source-split set such as data/real/) each fold is
scored with a model trained on the other folds (each real figure counting --real-weight
times) plus --synthetic, or with --model; the fold models train --workers at a time.
Results go to DIR/results/ (Parquet), so the same command resumes an interrupted study.
With --baseline OLD (an earlier study's folder) DIR/comparison.md puts every measure
beside OLD's, overall and per fold, style and drawing convention.
"""

from __future__ import annotations


def configure(p):
    from mechrec.experiments.commands._args import add_runner_arguments, positive
    from mechrec.limits import number, seed

    p.add_argument("--data", required=True, metavar="DIR", help="dataset folder (mechrec synth output)")
    part = p.add_mutually_exclusive_group(required=True)
    part.add_argument("--split", metavar="FILE",
                      help="splits/mech130.json (train/test lists) or a *train*.txt with its *test*.txt beside it")
    part.add_argument("--folds", metavar="FILE",
                      help="a folds file (data/real/splits/folds.json): score every fold, no source in two folds")
    p.add_argument("--synthetic", default=None, metavar="DIR",
                   help="with --folds and no --model: synthetic training images added to each fold's training")
    p.add_argument("--synthetic-split", default=None, metavar="FILE",
                   help="with --synthetic: only the images this split file lists (e.g. splits/train.txt)")
    p.add_argument("--real-weight", type=number(0, 100, lo_open=True), default=3.0, metavar="W",
                   help="with --folds, when training: how much a real figure counts beside a synthetic one "
                        "(default 3, as mechrec train --real)")
    p.add_argument("--second-stage-from", default=None, metavar="MODEL.npz",
                   help="with --folds, when training: keep this model's first stage and connection classifier "
                        "and fit only each fold's second stage (as mechrec train --second-stage-from)")
    p.add_argument("--held-out", default=None, metavar="FAMILY",
                   help="with a mech130.json split: train on four style families, test on this one")
    p.add_argument("--runs", type=positive, default=None, metavar="R",
                   help="recognizer runs per test image (default 100; 5 with --folds)")
    p.add_argument("--seed", type=seed, default=0, metavar="S", help="study seed (default 0)")
    p.add_argument("--model", default=None, metavar="MODEL.npz", help="use this detector instead of training one")
    p.add_argument("--degraded", type=int, default=1, metavar="K",
                   help="when training: also on K degraded copies of each image (default 1, as mechrec train)")
    p.add_argument("--baseline", default=None, metavar="DIR",
                   help="an earlier study's --out folder: the report puts its numbers beside these "
                        "(also written to OUT/comparison.md)")
    p.add_argument("--out", default="vision-study", metavar="DIR", help="output directory (default ./vision-study)")
    add_runner_arguments(p, batch_size=10)


def run(args) -> int:
    from pathlib import Path

    from mechrec.errors import InputError
    from mechrec.experiments._vision import run_vision, run_vision_folds

    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise InputError("exists and is not a directory", path=out)
    if args.degraded < 0:
        raise InputError(f"--degraded must be at least 0, got {args.degraded}")
    if not Path(args.data).is_dir():
        raise InputError("no such dataset folder", path=args.data)
    if args.model is not None and not Path(args.model).is_file():
        raise InputError("no such model file", path=args.model)
    common = dict(seed=args.seed, model=args.model, degraded=args.degraded, scheduler=args.scheduler,
                  baseline=args.baseline,
                  workers=args.workers, batch_size=args.batch_size, progress=not args.no_progress)
    if args.folds:
        if args.held_out:
            raise InputError("--held-out goes with --split, not --folds")
        if args.synthetic is not None and not Path(args.synthetic).is_dir():
            raise InputError("no such dataset folder", path=args.synthetic)
        if args.second_stage_from is not None:
            from mechrec.inputs import load_second_stage_base

            load_second_stage_base(args.second_stage_from)  # an unusable model fails before any training
        info = run_vision_folds(args.data, args.folds, out, runs=args.runs or 5, synthetic=args.synthetic,
                                synthetic_split=args.synthetic_split, real_weight=args.real_weight,
                                second_stage_from=args.second_stage_from, **common)
    else:
        if args.second_stage_from is not None:
            raise InputError("--second-stage-from goes with --folds")
        info = run_vision(args.data, args.split, out, runs=args.runs or 100, held_out=args.held_out, **common)
    for k, v in info["measures"].items():
        print(f"{k}: {v}")
    print(f"{info['n_runs']} runs, {info['wall_s']:.1f} s wall")
    print(info["table3"])
    print(info["figure6"])
    for sheet in info["lost_sheets"]:
        print(sheet)
    if "comparison" in info:
        print(info["comparison"])
    return 0
