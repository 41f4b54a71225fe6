"""Move a mechanism through its input's range: summary, animation or trajectory.

FILE is an annotation (mechrec's or LabelMe's) or a recognition result, whose
first candidate is moved unless --candidate says otherwise. The input is a
binary link on a ground pivot, a full-turn crank when there is one, or the link
named by --driver PIVOT,JOINT (joint indices of FILE). The position analysis
stays on the drawn assembly and stops at dead points, which are reported.

--out F writes, by suffix: .gif or .mp4 (the animation over the faded original
image, with joint paths traced), .html (a self-contained page with a slider),
.json (joints, bodies, driver, input_angles_deg, trajectory in pixels, range of
motion, dead points) or .csv (one row per step). Input angles are degrees,
counter-clockwise with y up; --out - prints the JSON. Exit status 2 for a
mechanism that cannot move.

Limits: at most 720 steps; --size 32..2048 px; --fps 1..100; an animation of at
most 300 million pixels in all (steps x size x size; 720 steps at 640 px).
"""

from __future__ import annotations

from pathlib import Path

from mechrec.limits import MAX_CANDIDATES, MAX_STEPS, integer, nonempty, number

SUFFIXES = (".gif", ".mp4", ".html", ".json", ".csv")
MAX_ANIMATION_PIXELS = 300_000_000
"""Frames x pixels of one animation (the frames are held in memory)."""


def configure(p):
    p.add_argument("file", metavar="FILE.json", help="annotation, LabelMe file or recognition result")
    p.add_argument("--candidate", type=integer(1, MAX_CANDIDATES), default=1, metavar="K",
                   help="which candidate of a recognition result (1-based, default 1)")
    p.add_argument("--steps", type=integer(2, MAX_STEPS), default=120, metavar="N",
                   help=f"positions over the range (2..{MAX_STEPS}, default 120)")
    p.add_argument("--driver", type=nonempty, default=None, metavar="PIVOT,JOINT",
                   help="input link: a ground joint and a moving joint of one body (default: a crank if any)")
    p.add_argument("--backend", choices=("auto", "pylinkage", "newton"), default="auto",
                   help="position solver: pylinkage's dyads where they apply, else Newton (default auto)")
    p.add_argument("--out", default=None, metavar="F",
                   help=f"write {', '.join(SUFFIXES)} (overwrites F), or - for the JSON on stdout")
    p.add_argument("--fps", type=number(1, 100), default=25.0, help="animation frames per second (1..100, default 25)")
    p.add_argument("--size", type=integer(32, 2048), default=640, metavar="PX",
                   help="animation's longer side (32..2048, default 640)")
    p.add_argument("--quiet", action="store_true", help="no summary on stdout")


def background_image(doc, file: Path):
    """The original image of an annotation/recognition (``image`` relative to FILE's folder), or None."""
    name = getattr(doc, "image", None)
    if not name:
        return None
    path = Path(name) if Path(name).is_absolute() else file.parent / name
    if not path.is_file():
        return None
    from PIL import Image, UnidentifiedImageError

    from mechrec.errors import InputError
    from mechrec.inputs import check_image_file

    try:
        check_image_file(path)
        with Image.open(path) as img:
            return img.convert("RGB")
    except (UnidentifiedImageError, OSError, InputError, Image.DecompressionBombError):
        return None


def run(args) -> int:
    import numpy as np
    from tqdm import tqdm

    from mechrec.errors import InputError
    from mechrec.mechanics import NotMovableError, parse_driver, simulate
    from mechrec.mechanics._output import format_summary, motion_csv, motion_html, motion_to_dict
    from mechrec.model import load_mechanism, write_json
    from mechrec.model._load import image_path
    from mechrec.outputs import STDOUT, check_target, staged, write_text

    file = Path(args.file)
    out = None
    if args.out is not None:
        out = check_target(args.out, inputs=[file], suffixes=SUFFIXES, stdout=True)
        args.quiet = args.quiet or out == STDOUT
    suffix = ".json" if out == STDOUT else (out.suffix.lower() if out is not None else None)
    if suffix in (".gif", ".mp4") and args.steps * args.size**2 > MAX_ANIMATION_PIXELS:
        raise InputError(f"an animation of {args.steps} frames of {args.size} px is too large; keep "
                         f"steps x size x size within {MAX_ANIMATION_PIXELS:.0e} (fewer --steps or a smaller --size)")
    mech, doc = load_mechanism(file, candidate=args.candidate)
    if out is not None and out != STDOUT:  # nor the image the file describes
        check_target(out, inputs=[file, image_path(file, doc)], suffixes=SUFFIXES, stdout=True)
    try:
        driver = parse_driver(mech, args.driver) if args.driver is not None else None
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            motion = simulate(mech, driver=driver, steps=args.steps, backend=args.backend)
    except NotMovableError as exc:
        raise InputError(f"cannot simulate: {exc}", path=file) from None
    except np.linalg.LinAlgError:
        raise InputError("cannot simulate: the drawn positions are degenerate (coinciding joints?)",
                         path=file) from None
    if not args.quiet:
        print(format_summary(motion, name=str(file)))
    if out is None:
        return 0
    if suffix == ".json":
        write_json(out, motion_to_dict(motion, source=file.name, image=getattr(doc, "image", None),
                                       width=getattr(doc, "width", None), height=getattr(doc, "height", None)))
    elif suffix == ".csv":
        write_text(out, motion_csv(motion))
    elif suffix == ".html":
        write_text(out, motion_html(motion, image=background_image(doc, file), title=file.name))
    else:
        from mechrec.mechanics._render import render_frames, write_gif, write_mp4

        image = background_image(doc, file)
        frames = render_frames(motion, image=image, max_size=args.size,
                               progress=lambda it: tqdm(it, desc="frames", unit="frame", leave=False))
        with staged(out) as tmp:
            (write_gif if suffix == ".gif" else write_mp4)(tmp, frames, fps=args.fps)
    if not args.quiet:
        print(f"  wrote {out}")
    return 0
