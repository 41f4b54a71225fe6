"""Export a mechanism for other tools: pylinkage script, DXF, SVG or PMKS/Pyslvs text.

FILE is an annotation (mechrec's or LabelMe's) or a recognition result (first
candidate unless --candidate). Pixel coordinates are multiplied by --scale
(units per pixel), y is flipped to point up, and the first ground joint becomes
the origin. Formats:

  pylinkage  a Python script that rebuilds the mechanism with pylinkage's
             Ground/Crank/RRRDyad/FixedDyad components (not for mechanisms that
             need a triad); the crank is the default input or --driver
  dxf        CAD drawing (layers LINKS, JOINTS, GROUND, LABELS)
  svg        vector drawing
  pmks       the PMKS/Pyslvs expression M[J[R, P[x, y], L[ground, link_0]], ...]

The result goes to --out PATH (overwritten if it exists, never the input file or its image)
or to stdout (also with --out -). --scale is a finite number in (0, 1e6].
"""

from __future__ import annotations

import sys
from pathlib import Path

from mechrec.limits import MAX_CANDIDATES, integer, nonempty, number

FORMATS = ("pylinkage", "dxf", "svg", "pmks")


def configure(p):
    p.add_argument("file", metavar="FILE.json", help="annotation, LabelMe file or recognition result")
    p.add_argument("--format", required=True, choices=FORMATS, help="output format")
    p.add_argument("--candidate", type=integer(1, MAX_CANDIDATES), default=1, metavar="K",
                   help="which candidate of a recognition result (1-based, default 1)")
    p.add_argument("--scale", type=number(0, 1e6, lo_open=True), default=1.0, metavar="S",
                   help="units per pixel (default 1)")
    p.add_argument("--driver", type=nonempty, default=None, metavar="PIVOT,JOINT",
                   help="input link of the pylinkage script (default: a crank if any)")
    p.add_argument("--out", default=None, metavar="PATH", help="output file (default stdout)")


def run(args) -> int:
    from mechrec.model import load_mechanism
    from mechrec.model._load import image_path
    from mechrec.outputs import STDOUT, check_target, write_text

    file = Path(args.file)
    out = check_target(args.out, inputs=[file], stdout=True) if args.out is not None else STDOUT
    mech, doc = load_mechanism(file, candidate=args.candidate)
    if out != STDOUT:  # nor the image the file describes
        check_target(out, inputs=[file, image_path(file, doc)], stdout=True)
    text = export_text(mech, args.format, scale=args.scale, driver=args.driver, name=file)
    write_text(out, text)
    if out != STDOUT:
        print(f"{file}: wrote {args.format} to {out}", file=sys.stderr)
    return 0


def export_text(mech, fmt: str, *, scale: float = 1.0, driver: str | None = None, name="mechanism") -> str:
    """The text of ``mech`` in export format ``fmt`` (the command's and the web API's)."""
    import math
    import re

    from mechrec.errors import InputError
    from mechrec.mechanics._export import WorldFrame, dxf_text, to_dxf, to_pmks, to_svg

    name = Path(name)
    frame = WorldFrame.for_mechanism(mech, scale=scale)
    world = frame.to_world(mech.positions)
    if not all(math.isfinite(float(v)) for v in world.ravel()):
        raise InputError("coordinates times --scale are not finite numbers", path=name)
    if fmt == "pmks":
        text = to_pmks(mech, frame)
    elif fmt == "svg":
        text = to_svg(mech, frame)
    elif fmt == "dxf":
        text = dxf_text(to_dxf(mech, frame))
    elif fmt == "pylinkage":
        text = _pylinkage(mech, frame, driver, name)
    else:
        raise InputError(f"unknown export format {fmt!r}")
    if fmt != "pylinkage" and re.search(r"\b(nan|inf)\b", text, flags=re.IGNORECASE):
        raise InputError(f"the {fmt} export would hold non-finite numbers", path=name)
    return text


def _pylinkage(mech, frame, driver_text, file) -> str:
    from mechrec.errors import InputError
    from mechrec.mechanics import NotMovableError, build_model, check_movable, choose_driver, dyad_plan, parse_driver
    from mechrec.mechanics._pylinkage import pylinkage_script

    try:
        check_movable(mech)
        driver = parse_driver(mech, driver_text) if driver_text is not None else choose_driver(mech)
    except NotMovableError as exc:
        raise InputError(f"cannot export to pylinkage: {exc}", path=file) from None
    model = build_model(mech, driver)
    plan = dyad_plan(model)
    if plan is None:
        raise InputError("cannot export to pylinkage: its dyad components cannot build this mechanism "
                         "(it contains a triad); use --format pmks, dxf or svg", path=file)
    return pylinkage_script(model, plan, frame.to_world(mech.positions), name=file.stem)
