"""``legocp export``: export a layout: LDraw model with build steps, parts list."""

from __future__ import annotations

import argparse

from ..text import plural
from .common import EXIT_OK, UserError, check_outputs
from .inputs import layout_inputs, load_checked_layout, stored_colors, warn_unknown_colours
from .options import BOM_PATH, LDRAW_PATH, add_layout_input, known_color_type, suffix_type


def add(p: argparse.ArgumentParser) -> None:
    add_layout_input(p)
    p.add_argument("--ldraw", type=LDRAW_PATH, metavar="OUT.ldr|OUT.mpd",
                   help="write an LDraw model of standard bricks, one build step per layer")
    p.add_argument("--bom", type=BOM_PATH, metavar="PARTS.csv|PARTS.json",
                   help="write the parts list, overall (layer 'all') and per layer")
    colors = p.add_mutually_exclusive_group()
    colors.add_argument("--color-components", action="store_true",
                        help="main component light bluish grey (71), each detached "
                             "component its own colour")
    colors.add_argument("--color", type=known_color_type, metavar="N", default=None,
                        help="LDraw colour code of every brick (default: the layout's own "
                             "colours when it has them, else 71)")
    p.add_argument("--bricklink", type=suffix_type("a BrickLink wanted list", (".xml",)),
                   metavar="OUT.xml", help="write a BrickLink wanted list (XML upload)")
    p.add_argument("--rebrickable", type=suffix_type("a Rebrickable parts list",
                                                      (".csv",)),
                   metavar="OUT.csv", help="write a Rebrickable parts CSV (Part,Color,Quantity)")


def run(args) -> int:
    from ..export import write_outputs
    from ..export.bricklink import UnknownColourError

    if not (args.ldraw or args.bom or args.bricklink or args.rebrickable):
        raise UserError("nothing to export: give --ldraw OUT.ldr, --bom PARTS.csv, "
                        "--bricklink OUT.xml and/or --rebrickable OUT.csv")
    check_outputs((args.ldraw, "--ldraw"), (args.bom, "--bom"),
                  (args.bricklink, "--bricklink"), (args.rebrickable, "--rebrickable"),
                  inputs=layout_inputs(args))
    layout = load_checked_layout(args)
    stored = None
    if args.color is None and not args.color_components:
        stored = stored_colors(args, layout)
        if not (args.bricklink or args.rebrickable):  # those refuse them: one line
            warn_unknown_colours(stored, "export")
    try:
        written = write_outputs(layout, ldraw=args.ldraw, bom=args.bom, color=args.color,
                                color_components=args.color_components, colors=stored,
                                bricklink=args.bricklink, rebrickable=args.rebrickable)
    except UnknownColourError as exc:
        raise UserError(str(exc)) from None
    for path in written:
        print(f"{path} written ({plural(layout.n_bricks, 'brick')})")
    return EXIT_OK
