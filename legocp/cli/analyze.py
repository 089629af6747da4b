"""``legocp analyze``: static stability of a layout: forces, failing joints, heatmap."""

from __future__ import annotations

import argparse

from ..text import plural
from .common import EXIT_DISCONNECTED, EXIT_OK, UserError, check_outputs, print_json
from .inputs import layout_inputs, load_checked_layout
from .options import add_json, add_layout_input, add_physics_options, suffix_type


def add(p: argparse.ArgumentParser) -> None:
    add_layout_input(p)
    add_physics_options(p)
    add_json(p)
    p.add_argument("--heatmap", type=suffix_type("a heatmap", (".png", ".ldr", ".mpd")),
                   metavar="OUT.png|OUT.ldr",
                   help="write the bricks coloured by utilisation: a picture, or an LDraw "
                        "model (green to red by band; the bricks of a failing joint red, "
                        "out of equilibrium magenta, grey where no utilisation was "
                        "measured)")


def run(args) -> int:
    from ..physics import analyze
    from ..physics.report import write_heatmap

    check_outputs((args.heatmap, "--heatmap"), inputs=layout_inputs(args))
    layout = load_checked_layout(args)
    if layout.n_bricks == 0:
        raise UserError(f"{args.layout}: the layout has no bricks")
    report = analyze(layout, args.support, time_limit=args.physics_time)
    rec = report.record(layout.bricks)
    if args.heatmap:
        write_heatmap(layout, report, args.heatmap)
    if args.json:
        print_json({"layout": str(args.layout), "bricks": layout.n_bricks, **rec})
    else:
        from ..physics.report import describe

        print(f"{args.layout}: {plural(layout.n_bricks, 'brick')}")
        print("\n".join(describe(rec, limit=10)))
        if args.heatmap:
            print(f"heatmap written to {args.heatmap}")
    if report.stable is None:
        return EXIT_DISCONNECTED
    return EXIT_OK if report.stable else EXIT_DISCONNECTED
