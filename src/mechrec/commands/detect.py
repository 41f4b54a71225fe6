"""Find the joints of a linkage image (HOG + linear SVM heat map, mean shift).

Prints one line per joint (x, y in image pixels, strength, ground strength, pin
radius, and "pivot" where the detector calls it a ground pivot), strongest first.
--json writes the `detections` object of the recognition format (design.md), each
joint with `strength`, `ground_strength`, `radius` and `ground`;
--heatmap draws the heat map with its maxima, as Figure 1 of the paper.
Images larger than 2000 px on a side are read downscaled, as `recognize` reads
them; coordinates and radii are given in the file's own pixels.

  mechrec detect figure.png --json joints.json --heatmap heat.png
"""

from __future__ import annotations


def configure(p):
    p.add_argument("image", metavar="IMAGE", help="PNG, JPEG, GIF, BMP or TIFF")
    p.add_argument("--json", metavar="F", default=None, help="write the detections as JSON (- for stdout)")
    p.add_argument("--heatmap", metavar="F.png", default=None, help="write the heat-map figure (PNG or JPEG)")
    p.add_argument("--model", metavar="M.npz", default=None, help="detector model (default: the shipped one)")
    p.add_argument("--force", action="store_true", help="overwrite existing output files")


def run(args) -> int:
    from pathlib import Path

    from mechrec.inputs import check_image_file, load_detector
    from mechrec.model import write_json
    from mechrec.outputs import check_image_target, check_target, image_suffix, staged
    from mechrec.vision import default_model, detect, load_image_scaled

    if args.json is not None:
        check_target(args.json, force=args.force, inputs=[args.image], stdout=True)
    if args.heatmap is not None:
        check_image_target(args.heatmap, force=args.force, inputs=[args.image], what="heat map")
    from dataclasses import replace

    import numpy as np

    from mechrec.recognition import RecognitionSettings

    check_image_file(args.image)
    from mechrec.model import _compiled

    _compiled.prefer_plain()  # one figure: loading the compiled kernels costs more than they save
    image, (w, h) = load_image_scaled(args.image, max_side=RecognitionSettings.max_side)
    model = load_detector(args.model) if args.model else default_model()
    shown, heat = detect(image, model, return_heat=True)
    sx, sy = w / image.shape[1], h / image.shape[0]
    det = shown if (sx, sy) == (1.0, 1.0) else replace(shown, xy=shown.xy * np.array([sx, sy]),
                                                       radius=shown.radius * (sx + sy) / 2)
    if args.json:
        doc = {"image": Path(args.image).name, "width": w, "height": h, "detections": det.to_dict(),
               **({} if model.version is None else {"model_version": model.version})}
        write_json(args.json, doc)
    if args.heatmap:
        from mechrec.vision.joints._figure import heatmap_figure

        with staged(args.heatmap, suffix=image_suffix(args.heatmap)) as tmp:
            heatmap_figure(image, heat, shown, tmp, title=Path(args.image).name)
    if args.json == "-":
        return 0
    print(f"{args.image}: {len(det)} joints" + ("" if model.version is None else f" (model {model.version})"))
    rows = zip(det.xy, det.strength, det.ground_strength, det.radius, det.ground, strict=True)
    for k, ((x, y), s, g, r, pivot) in enumerate(rows):
        print(f"{k:3d}  x={x:7.1f}  y={y:7.1f}  strength={s:6.3f}  ground={g:6.3f}  radius={r:5.1f}"
              + ("  pivot" if pivot else ""))
    return 0
