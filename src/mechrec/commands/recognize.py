"""Recognize the mechanism in an image: joints, rigid bodies, ground, ranked candidates.

Runs the paper's pipeline (HOG + linear-SVM joints, geodesic connections, NSGA-II)
and prints a summary. Exit status 0 when a feasible mechanism was found, 1 when
none was, 2 for bad input.

Several images, a folder or a glob pattern with --out-dir DIR recognise a batch: the
model is loaded once, DIR/NAME.result.json (and DIR/NAME.overlay.png with --overlays)
is written per figure, with DIR/summary.csv and DIR/summary.json; a figure whose
result is already in DIR is kept unless --force, so an interrupted batch resumes; a
file that cannot be read gets a summary row saying why. A batch exits 0 when some
figure has a mechanism, 1 when none has, 2 when no figure could be read.
"""

from __future__ import annotations

from pathlib import Path

from mechrec.limits import MAX_CANDIDATES, integer, seed


def configure(p):
    p.add_argument("image", metavar="IMAGE", nargs="+",
                   help="PNG, JPEG, GIF, BMP or TIFF figure; several, a folder or a glob pattern for a batch")
    p.add_argument("--json", metavar="F",
                   help="write the recognition result (mechrec.recognition/1) here (- for stdout)")
    p.add_argument("--overlay", metavar="F.png",
                   help="write a picture of detections and top candidates here (PNG or JPEG)")
    p.add_argument("--out-dir", metavar="DIR", help="batch: write each figure's result and the summary here")
    p.add_argument("--overlays", action="store_true", help="batch: also write each figure's overlay picture")
    p.add_argument("--force", action="store_true", help="batch: recognise figures whose result is already there")
    p.add_argument("--workers", type=integer(1, 64), default=1, metavar="N",
                   help="batch: local processes (1..64, default 1)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="batch: run on this Dask scheduler instead")
    p.add_argument("--no-progress", action="store_true", help="batch: no progress bar")
    p.add_argument("--model", metavar="MODEL.npz", help="detector model (default: the shipped one)")
    p.add_argument("--seed", type=seed, default=0, help="random seed (default 0)")
    p.add_argument("--runs", type=integer(1, 100), default=1, metavar="R",
                   help="independent NSGA-II runs merged (1..100, default 1)")
    p.add_argument("--top", type=integer(1, MAX_CANDIDATES), default=10, metavar="K",
                   help="candidates kept (default 10)")
    p.add_argument("--paper-connections", action="store_true",
                   help="connection strengths from the paper's geodesic time, not the model's connection classifier")


def run(args) -> int:
    import sys

    from mechrec.inputs import check_image_file, load_detector
    from mechrec.model import save_recognition
    from mechrec.outputs import check_image_target, check_target, image_suffix, staged
    from mechrec.recognition import RecognitionSettings, recognize_image, save_overlay, summary
    from mechrec.vision import load_image

    if args.out_dir or len(args.image) > 1 or not Path(args.image[0]).exists():
        return run_batch(args)
    args.image = args.image[0]
    from mechrec.model import _compiled

    _compiled.prefer_plain()  # one figure: loading the compiled kernels costs more than they save
    if args.json:
        check_target(args.json, inputs=[args.image], stdout=True)
    if args.overlay:
        check_image_target(args.overlay, inputs=[args.image], what="overlay")
    check_image_file(args.image)
    model = load_detector(args.model) if args.model else None
    settings = RecognitionSettings(runs=args.runs, top=args.top, learned_links=not args.paper_connections)
    rec = recognize_image(args.image, model=model, settings=settings, rng=args.seed)
    say = sys.stderr if args.json == "-" else sys.stdout
    print(summary(rec), file=say)
    if args.json:
        save_recognition(args.json, rec)
        print(f"result: {args.json}", file=say)
    if args.overlay:
        image = load_image(args.image, max_side=settings.max_side)
        scale = image.shape[1] / rec.width
        with staged(args.overlay, suffix=image_suffix(args.overlay)) as tmp:
            save_overlay(tmp, image, rec, scale=scale)
        print(f"overlay: {args.overlay}", file=say)
    if not rec.candidates:
        print(no_linkage_message(rec), file=say, flush=True)
        return 1
    return 0


def no_linkage_message(rec) -> str:
    """What ``recognize`` says when it found no feasible mechanism."""
    reason = rec.extra.get("no_linkage") if isinstance(rec.extra, dict) else None
    return f"no linkage found: {reason}" if reason else "no feasible mechanism found"


def run_batch(args) -> int:
    import glob

    from mechrec.errors import InputError
    from mechrec.inputs import load_detector
    from mechrec.outputs import check_folder
    from mechrec.recognition import RecognitionSettings
    from mechrec.recognition._batch import collect_figures, counts, recognize_many, write_summary

    if args.json or args.overlay:
        raise InputError("--json and --overlay name one file: for several figures use --out-dir (and --overlays)")
    if not args.out_dir:
        if len(args.image) == 1 and not glob.has_magic(args.image[0]):
            raise InputError("no such file", path=args.image[0])
        raise InputError("several figures need --out-dir DIR for their results")
    out = check_folder(args.out_dir)
    figures = collect_figures(args.image)
    if any(f.path.parent.resolve() == out.resolve() for f in figures):
        raise InputError("the output folder holds input figures; choose another --out-dir", path=out)
    if args.model:
        load_detector(args.model)  # a bad model fails here, before any figure
    settings = RecognitionSettings(runs=args.runs, top=args.top, learned_links=not args.paper_connections)
    rows = recognize_many(figures, out, model_path=args.model, settings=settings, seed=args.seed,
                          overlay=args.overlays, force=args.force, workers=args.workers, scheduler=args.scheduler,
                          progress=not args.no_progress)
    csv_path, _ = write_summary(out, rows)
    n = counts(rows)
    for r in rows:
        if r["status"] == "error":
            print(r["message"])
    print(f"{len(rows)} figures: {n['found']} with a mechanism, {n['none']} without, {n['error']} unreadable; "
          f"summary: {csv_path}")
    if n["found"]:
        return 0
    return 1 if n["none"] else 2
