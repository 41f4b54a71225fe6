"""Draw ground truth (joints, ground flags, bodies) over images.

FILE.json is an annotation (or LabelMe file, or recognition result) whose image
lies next to it; DIR is a folder of annotations, e.g. from `mechrec synth`.

  mechrec show data/synth/0003.json --out overlay.png
  mechrec show data/synth --sheet sheet.png --style outline --max 12
  mechrec show data/synth --out overlays/        # one overlay per annotation

Pictures are PNG (or JPEG by a .jpg suffix). A contact sheet has at most 16
million pixels (--cell up to 1024 px, --cols up to 64, --max up to 1000); no
output is ever written over an annotation's own image; an overlay is drawn at its
image's size, at most 16 million pixels.
"""

from __future__ import annotations

from mechrec.limits import MAX_OUTPUT_PIXELS, integer


def configure(p):
    p.add_argument("source", metavar="FILE.json|DIR", help="an annotation file, or a folder of them")
    p.add_argument("--out", metavar="F.png|DIR", help="overlay image (for a folder: a folder of overlays)")
    p.add_argument("--sheet", metavar="F.png", help="contact sheet of the folder's images")
    p.add_argument("--overlay", action="store_true", help="draw the ground truth on the contact sheet too")
    p.add_argument("--style", metavar="STYLE", help="only annotations of this style family")
    p.add_argument("--max", type=integer(1, 1000), default=24, metavar="N",
                   help="at most N images on a sheet (default 24)")
    p.add_argument("--cols", type=integer(1, 64), default=4, metavar="C", help="sheet columns (default 4)")
    p.add_argument("--cell", type=integer(32, 1024), default=320, metavar="PX",
                   help="sheet cell width in pixels (32..1024, default 320)")
    p.add_argument("--force", action="store_true", help="overwrite existing output files")


def _sheet_pixels(n: int, cols: int, cell: int) -> int:
    cols = max(1, min(cols, n))
    rows = -(-n // cols)
    return cols * cell * rows * (cell * 3 // 4 + max(12, cell // 20))


def _images(files) -> list:
    from mechrec.model._load import image_path

    return [image_path(f) for f in files]


def _overlay_fits(files) -> None:
    """An overlay is drawn at its image's size: refuse images beyond the output limit."""
    from mechrec.inputs import check_image_file

    for image in _images(files):
        if image is not None:
            check_image_file(image, max_pixels=MAX_OUTPUT_PIXELS)


def run(args) -> int:
    from pathlib import Path

    from mechrec.errors import InputError
    from mechrec.outputs import check_image_target, save_image
    from mechrec.synth import annotation_files, contact_sheet, overlay_file

    src = Path(args.source)
    if not src.exists():
        raise InputError("no such file or folder", path=src)
    if not (args.out or args.sheet):
        raise InputError("say what to write: --out F.png (overlay) or --sheet F.png (contact sheet)", path=src)
    if src.is_file():
        inputs = [src, *_images([src])]
        if args.sheet:
            check_image_target(args.sheet, force=args.force, inputs=inputs, what="contact sheet")
        if args.out:
            check_image_target(args.out, force=args.force, inputs=inputs, what="overlay")
            _overlay_fits([src])
        if args.sheet:
            save_image(args.sheet, contact_sheet([src], cols=1, cell=args.cell, with_overlay=args.overlay))
        if args.out:
            save_image(args.out, overlay_file(src))
        return 0
    files = annotation_files(src, style=args.style)
    if not files:
        what = f" of style {args.style!r}" if args.style else ""
        raise InputError(f"no annotation files{what} in this folder", path=src)
    if args.sheet:
        shown = files[: args.max]
        pixels = _sheet_pixels(len(shown), args.cols, args.cell)
        if pixels > MAX_OUTPUT_PIXELS:
            raise InputError(f"a contact sheet of {len(shown)} images in cells of {args.cell} px has "
                             f"{pixels / 1e6:.0f} million pixels; the limit is {MAX_OUTPUT_PIXELS / 1e6:.0f} "
                             "(fewer --max or a smaller --cell)", path=args.sheet)
        check_image_target(args.sheet, force=args.force, inputs=[*shown, *_images(shown)], what="contact sheet")
    if args.out:
        out = Path(args.out)
        if out.exists() and not out.is_dir():
            raise InputError("exists and is not a folder; for a folder of annotations --out names a folder",
                             path=out)
        targets = [out / f"{f.stem}-overlay.png" for f in files]
        _overlay_fits(files)
        if out.is_dir():
            for f, target in zip(files, targets, strict=True):
                check_image_target(target, force=args.force, inputs=[f, *_images([f])], what="overlay")
    if args.sheet:
        save_image(args.sheet, contact_sheet(shown, cols=args.cols, cell=args.cell, with_overlay=args.overlay))
    if args.out:
        from tqdm import tqdm

        try:
            out.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise InputError(f"cannot create the folder: {(exc.strerror or str(exc)).lower()}", path=out) from None
        for f, target in tqdm(list(zip(files, targets, strict=True)), desc="show", unit="img"):
            save_image(check_image_target(target, force=args.force, inputs=[f, *_images([f])], what="overlay"),
                       overlay_file(f))
    return 0
