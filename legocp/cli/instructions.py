"""``legocp instructions``: write a building booklet (legocp.instructions): one offline
HTML file with a plan per step, a 3D viewer and the parts lists."""

from __future__ import annotations

import argparse
from pathlib import Path

from .common import EXIT_OK, check_outputs
from .inputs import layout_inputs, load_checked_layout, stored_colors, warn_unknown_colours
from .options import (add_layout_input, int_at_least, known_color_type, size_type,
                      suffix_type)


def add(p: argparse.ArgumentParser) -> None:
    add_layout_input(p)
    p.add_argument("--out", required=True, type=suffix_type("a booklet", (".html",)),
                   metavar="BOOKLET.html", help="the booklet: one self-contained HTML file")
    p.add_argument("--title", default=None, help="title on the cover (default: the file name)")
    p.add_argument("--max-step-bricks", type=int_at_least(1), default=20, metavar="N",
                   help="at most N bricks a step (default: 20)")
    p.add_argument("--size", type=size_type, default=(640, 480), metavar="WxH",
                   help="size in pixels of the printed picture of the finished model "
                        "(default: 640x480)")
    p.add_argument("--support", choices=["table", "plate"], default="table",
                   help="what the model stands on for the checks: a table or a baseplate "
                        "(default: table)")
    p.add_argument("--no-check", action="store_true",
                   help="no stability check of the model and its steps (no cover warnings)")
    p.add_argument("--check-steps", type=int_at_least(0), default=0, metavar="BRICKS",
                   help="also analyse the partial models with legocp.physics: every "
                        "step's, or the last of every layer (or of every k-th) so that "
                        "BRICKS bricks are analysed in all (default: 0, none; about 0.5 s "
                        "an analysis of 1,000 bricks)")
    p.add_argument("--color", type=known_color_type, metavar="N", default=None,
                   help="LDraw colour of every brick (default: the layout's own colours "
                        "when it has them, else 71)")


def _stored_physics(path) -> dict | None:
    """``metrics.physics`` of a layout file (the stability ``legocp solve`` found)."""
    import json

    try:
        with open(path) as f:
            physics = json.load(f).get("metrics", {}).get("physics")
    except (OSError, ValueError, AttributeError):
        return None
    return physics if isinstance(physics, dict) else None


def run(args) -> int:
    from ..instructions import write_booklet

    check_outputs((args.out, "--out"), inputs=layout_inputs(args))
    layout = load_checked_layout(args)
    colors = args.color
    if colors is None:
        colors = stored_colors(args, layout)
        warn_unknown_colours(colors, "instructions")
    title = args.title or Path(args.layout).stem
    steps = write_booklet(args.out, layout, colors, title=title, size=args.size,
                          max_step_bricks=args.max_step_bricks, support=args.support,
                          check=not args.no_check, physics_work=args.check_steps,
                          known_physics=_stored_physics(args.layout))
    print(f"{args.out} written ({steps} steps, {layout.n_bricks} bricks)")
    return EXIT_OK
