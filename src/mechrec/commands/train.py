"""Train the joint and ground-pivot detector (HOG + linear SVM, paper §3.1.1).

Reads the annotated images of DIR (`mechrec synth` output: NNNN.json + NNNN.png),
or those a split file lists, samples positive windows on the joints in six
orientations and random non-overlapping negatives, fits a linear SVM (C = 0.01),
mines hard negatives and refits (the first stage, the paper's); then trains the
second stage, boosted trees that verify and re-centre the first stage's candidates
from the pin's shape (--no-second-stage to skip it), and last a classifier of which
detected joints share a rigid body, from ink along and beside the segment between
them and the paper's geodesic time (--no-links to skip it). Every stage also sees a
blurred, faded, noisy copy of each image (--degraded K for K copies, 0 for none).
With --real DIR the hand-labelled real figures of DIR (data/real; --real-split to
keep some out, such as its test part) are trained on as well, each counting
--real-weight times as much as a synthetic image. With --second-stage-from MODEL.npz
only the second stage is fitted, on MODEL's first stage; MODEL's connection
classifier is kept.
Writes an .npz model (no pickles). The same data and seed give the same model. The shipped model was
trained with

  mechrec synth --out /tmp/det-train --n 300 --seed 11
  mechrec train --data /tmp/det-train --out src/mechrec/data/detector.npz --seed 0
"""

from __future__ import annotations

from mechrec.limits import integer, number, seed


def configure(p):
    p.add_argument("--data", required=True, metavar="DIR", help="folder of annotations and images")
    p.add_argument("--split", metavar="FILE", default=None,
                   help="train only on the images listed (.txt one name a line, or .json list / {'train': [...]})")
    p.add_argument("--real", metavar="DIR", default=None,
                   help="also train on the labelled real figures of DIR (e.g. data/real)")
    p.add_argument("--real-split", metavar="FILE", default=None,
                   help="only the real figures this split file lists (e.g. data/real/splits/test.json: all but its "
                        "test part)")
    p.add_argument("--real-weight", type=number(0, 100, lo_open=True), default=3.0, metavar="W",
                   help="how much a real figure counts beside a synthetic one (default 3)")
    p.add_argument("--out", required=True, metavar="MODEL.npz", help="model file to write")
    p.add_argument("--seed", type=seed, default=0, metavar="S", help="random seed (default 0)")
    p.add_argument("--C", type=number(0, 1e6, lo_open=True), default=0.01,
                   help="SVM regularisation (default 0.01, the paper's)")
    p.add_argument("--hard-rounds", type=integer(0, 10), default=1, metavar="K",
                   help="rounds of hard-negative mining (0..10, default 1)")
    p.add_argument("--no-second-stage", action="store_true",
                   help="train the HOG-SVM stage only (the paper's detector; no connection classifier either)")
    p.add_argument("--no-links", action="store_true",
                   help="no connection classifier (recognition then uses the paper's geodesic strengths)")
    p.add_argument("--second-stage-from", metavar="MODEL.npz", default=None,
                   help="keep this model's first stage (HOG-SVM) and connection classifier; fit only the second "
                        "stage on the images")
    p.add_argument("--degraded", type=integer(0, 10), default=1, metavar="K",
                   help="also train on K blurred, faded, noisy copies of each image (default 1; 0: as drawn only)")
    p.add_argument("--force", action="store_true", help="overwrite MODEL.npz if it exists")
    p.add_argument("--no-progress", action="store_true", help="no progress bars")


def run(args) -> int:
    import shlex
    import sys

    from mechrec.errors import InputError
    from mechrec.inputs import load_second_stage_base, read_text
    from mechrec.outputs import check_target, staged
    from mechrec.vision import TrainSettings
    from mechrec.vision._data import load_dataset

    out = check_target(args.out, force=args.force, suffixes=(".npz",), what="model file")
    if args.real_split is not None and args.real is None:
        raise InputError("--real-split needs --real DIR", path=args.real_split)
    base = None
    if args.second_stage_from is not None:
        if args.no_second_stage:
            raise InputError("--second-stage-from fits the second stage; it cannot go with --no-second-stage",
                             path=args.second_stage_from)
        base = load_second_stage_base(args.second_stage_from)
    for split in (args.split, args.real_split):
        if split is not None:
            read_text(split, what="split file")  # a binary or unreadable file fails here, named
    images = load_dataset(args.data, args.split, progress=not args.no_progress)
    real = [] if args.real is None else load_dataset(args.real, args.real_split, weight=args.real_weight,
                                                     progress=not args.no_progress)
    images += real
    settings = TrainSettings(C=args.C, hard_rounds=args.hard_rounds)
    argv = ["mechrec", "train", *sys.argv[2:]] if len(sys.argv) > 1 and sys.argv[1] == "train" else None
    info = {"command": shlex.join(argv) if argv else None, "seed": args.seed, "n_images": len(images),
            "n_real": len(real), "real_weight": args.real_weight if real else None,
            "styles": sorted({im.style for im in images if im.style}), "C": args.C, "hard_rounds": args.hard_rounds}
    from mechrec.vision._stages import train_detector

    try:
        model = train_detector(images, settings=settings, second_stage=not args.no_second_stage,
                               links=not (args.no_second_stage or args.no_links), degraded=args.degraded,
                               rng=args.seed,
                               progress=not args.no_progress, info=info, base=base)
    except ValueError as exc:
        raise InputError(f"cannot train the model: {exc}", path=args.data) from None
    if "links_skipped" in model.info:
        print(f"mechrec: warning: no connection classifier ({model.info['links_skipped']})", file=sys.stderr)
    with staged(out) as tmp:
        model.save(tmp)
        size = tmp.stat().st_size
    real_note = f" ({len(real)} real)" if real else ""
    if base is not None:
        print(f"{out}: second stage trained on {len(images)} images{real_note}, on the first stage and connection "
              f"classifier of {args.second_stage_from}, {size / 1024:.0f} KB")
    else:
        print(f"{out}: trained on {len(images)} images{real_note}, {model.info['joint_windows']} joint and "
              f"{model.info['ground_windows']} ground windows"
              f"{'' if model.verifier is None else ', second stage'}"
              f"{'' if model.links is None else ', connection classifier'}, {size / 1024:.0f} KB")
    if model.verifier is not None:
        cal = model.verifier.calibration
        print("joint probability = sigmoid(a*s + b*s/s_max + c): "
              + ("a={:.3f} b={:.3f} c={:.3f}, fitted on the images the joint trees did not see".format(*cal)
                 if cal is not None else "too few calibration images, the default constant is used"))
    return 0
