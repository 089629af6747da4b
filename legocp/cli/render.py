"""``legocp render``: draw a layout: shaded model and per-layer instruction pictures."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..text import plural
from .common import EXIT_OK, UserError, check_outputs
from .inputs import layout_inputs, load_checked_layout, stored_colors, warn_unknown_colours
from .options import PNG_PATH, add_layout_input, size_type


def add(p: argparse.ArgumentParser) -> None:
    add_layout_input(p)
    p.add_argument("--out", type=PNG_PATH, metavar="MODEL.png",
                   help="the shaded model, detached components red")
    p.add_argument("--layers", metavar="DIR",
                   help="one picture per layer (DIR/layer_000.png, ...): its bricks over "
                        "the faded layer below")
    p.add_argument("--size", type=size_type, default=None, metavar="WxH",
                   help="picture size in pixels (default: 1200x900)")
    p.add_argument("--azimuth", type=float, default=None,
                   help="view direction about the vertical, degrees (default: -120; with "
                        "--cut, facing the cut: -30 for x, 60 for y)")
    p.add_argument("--elevation", type=float, default=None,
                   help="view elevation, degrees (default: 30 for the model, 55 for layers)")
    p.add_argument("--cut", nargs="?", const="y", choices=["x", "y"], default=None,
                   help="section view: only the bricks on the low side of the middle of x "
                        "or y (default y), seen from the cut; a hollow layout's shell grey, "
                        "its supports (bricks using interior voxels) orange")


def run(args) -> int:
    from ..render import DEFAULT_SIZE, render_layers, render_model

    if not (args.out or args.layers):
        raise UserError("nothing to render: give --out MODEL.png and/or --layers DIR")
    check_outputs((args.out, "--out"), folders=[(args.layers, "--layers")],
                  inputs=layout_inputs(args))
    layout = load_checked_layout(args)
    if args.layers and Path(args.layers).is_dir():  # the pictures it will write, first
        check_outputs(*[(Path(args.layers) / f"layer_{z:03d}.png", "--layers")
                        for z in sorted(set(layout.bricks[:, 2].tolist()))],
                      inputs=layout_inputs(args))
    size = args.size or DEFAULT_SIZE
    brick_rgb = None  # a coloured layout (JSON with 'colors') is drawn in its colours
    if Path(args.layout).suffix.lower() not in (".ldr", ".mpd"):
        stored = stored_colors(args, layout)
        warn_unknown_colours(stored, "render")
        if stored is not None:
            from ..colour.colored import colour_rgb_of_codes

            brick_rgb = colour_rgb_of_codes(stored)
    azimuth = -120.0 if args.azimuth is None else args.azimuth
    caption: bool | str = True
    if args.cut:  # section view (legocp.hollow.cut_open): shell grey, supports orange
        from ..hollow import CUT_AZIMUTH, cut_open, layout_interior
        from ..source import SourceError

        axis = "xy".index(args.cut)
        try:
            interior = layout_interior(args.layout, args.voxels)
        except SourceError as exc:
            raise UserError(str(exc)) from None
        total = layout.n_bricks
        layout, brick_rgb = cut_open(layout, interior, axis)
        if not layout.n_bricks:
            raise UserError(f"--cut {args.cut}: no brick lies wholly below the middle")
        azimuth = CUT_AZIMUTH[axis] if args.azimuth is None else args.azimuth
        caption = (f"cut at the middle of {args.cut}: {layout.n_bricks} of {total} bricks"
                   + (", supports orange" if interior is not None else ""))
    if args.out:
        render_model(layout, args.out, size=size, azimuth=azimuth,
                     elevation=30.0 if args.elevation is None else args.elevation,
                     brick_rgb=brick_rgb, caption=caption)
        print(f"{args.out} written ({size[0]}x{size[1]})")
    if args.layers:
        paths = render_layers(layout, args.layers, size=size, azimuth=azimuth,
                              elevation=55.0 if args.elevation is None else args.elevation,
                              brick_rgb=brick_rgb)
        print(f"{plural(len(paths), 'layer picture')} written to {args.layers} "
              f"(layer_000.png is layer 0, the bottom one)")
    return EXIT_OK
