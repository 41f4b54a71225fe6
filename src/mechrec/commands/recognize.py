"""Recognize the mechanism in an image: joints, rigid bodies, ground, ranked candidates.

Runs the paper's pipeline (HOG + linear-SVM joints, geodesic connections, NSGA-II)
and prints a summary. Exit status 0 when a feasible mechanism was found, 1 when
none was, 2 for bad input.
"""

from __future__ import annotations

from pathlib import Path


def configure(p):
    p.add_argument("image", metavar="IMAGE", help="PNG, JPEG, GIF, BMP or TIFF figure")
    p.add_argument("--json", metavar="F", help="write the recognition result (mechrec.recognition/1) here")
    p.add_argument("--overlay", metavar="F.png", help="write a picture of detections and top candidates here")
    p.add_argument("--model", metavar="MODEL.npz", help="detector model (default: the shipped one)")
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.add_argument("--runs", type=int, default=1, metavar="R", help="independent NSGA-II runs merged (default 1)")
    p.add_argument("--top", type=int, default=10, metavar="K", help="candidates kept (default 10)")
    p.add_argument("--paper-connections", action="store_true",
                   help="connection strengths from the paper's geodesic time, not the model's connection classifier")


def run(args) -> int:
    from mechrec.errors import InputError
    from mechrec.model import save_recognition
    from mechrec.recognition import RecognitionSettings, recognize_image, save_overlay, summary
    from mechrec.vision import DetectorModel, load_image

    if args.runs < 1 or args.top < 1:
        raise InputError("--runs and --top must be at least 1")
    for out in (args.json, args.overlay):
        if out and Path(out).resolve() == Path(args.image).resolve():
            raise InputError("output would overwrite the input image", path=out)
        if out and not Path(out).resolve().parent.is_dir():
            raise InputError(f"folder {Path(out).parent} does not exist", path=out)
    model = DetectorModel.load(args.model) if args.model else None
    settings = RecognitionSettings(runs=args.runs, top=args.top, learned_links=not args.paper_connections)
    rec = recognize_image(args.image, model=model, settings=settings, rng=args.seed)
    print(summary(rec))
    if args.json:
        save_recognition(args.json, rec)
        print(f"result: {args.json}")
    if args.overlay:
        image = load_image(args.image, max_side=settings.max_side)
        scale = image.shape[1] / rec.width
        save_overlay(args.overlay, image, rec, scale=scale)
        print(f"overlay: {args.overlay}")
    if not rec.candidates:
        print("no feasible mechanism found", flush=True)
        return 1
    return 0
