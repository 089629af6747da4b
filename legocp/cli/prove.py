"""``legocp prove``: prove a shape unbuildable (certificate) or find a connected layout."""

from __future__ import annotations

import argparse
import json
import time

from ..text import plural
from .common import (EXIT_DISCONNECTED, EXIT_OK, EXIT_UNBUILDABLE, Progress, UserError,
                     check_outputs)
from .inputs import load_coloured_input, load_input_source, wants_colour
from .options import (add_colour_options, add_json, add_quiet, add_seed, add_up, add_volume,
                      positive_float)


def add(p: argparse.ArgumentParser) -> None:
    p.add_argument("input", help="voxel grid (.npy, .npz, .binvox) or mesh")
    p.add_argument("--layout", help="a layout of INPUT whose detached components are to be "
                   "explained (default: the OP warm start)")
    p.add_argument("--region", metavar="x0:x1,y0:y1,z0:z1",
                   help="also examine this box (half-open voxel ranges)")
    p.add_argument("--time-limit", type=positive_float, default=60.0, metavar="S",
                   help="seconds for the proof search and, if nothing is proven, for "
                        "looking for a connected layout (default: 60)")
    p.add_argument("--out", required=True,
                   help="write the certificate here (only when unbuildable is proven)")
    p.add_argument("--layout-out", help="write a connected layout here when one is found")
    add_seed(p)
    add_up(p)
    add_volume(p, "litres, for a mesh input (default: 0.7)")
    add_json(p)
    add_quiet(p)
    add_colour_options(p, interior=False)


def run(args) -> int:
    import os

    from ..certificate import certificate_document, write_certificate
    from ..graphs import components
    from ..layout import LayoutError, LayoutFormatError, read_layout, validate_layout, \
        write_layout
    from ..prove import parse_region, prove

    t0 = time.monotonic()
    check_outputs((args.out, "--out"), (args.layout_out, "--layout-out"))
    shape = None  # a coloured input: the proofs are about coloured layouts
    if wants_colour(args):
        src, voxels, record, shape = load_coloured_input(args)
    else:
        src, voxels, record = load_input_source(args.input, args.up, args.volume)
    colour = {} if shape is None else {"colour": shape.labels,
                                       "colour_names": shape.palette.names}
    layout = None
    if args.layout:
        try:
            layout, doc = read_layout(args.layout)
            validate_layout(voxels, layout)
        except (LayoutFormatError, LayoutError) as exc:
            raise UserError(f"--layout {args.layout}: {exc}") from None
        made_for = doc["source"].get("sha256") if isinstance(doc.get("source"), dict) \
            else None
        if isinstance(made_for, str) and made_for != record["sha256"]:
            raise UserError(f"--layout {args.layout} was made for other voxels than "
                            f"{src} gives (sha256 {made_for[:12]}..., not "
                            f"{record['sha256'][:12]}...)")
    regions = []
    if args.region:
        try:
            regions = [parse_region(args.region, voxels.shape)]
        except ValueError as exc:
            raise UserError(str(exc)) from None
    progress = Progress("prove", enabled=False if args.quiet else None)
    try:
        res = prove(voxels, layout=layout, regions=regions, time_limit=args.time_limit,
                    seed=args.seed, progress=progress, **colour)
    finally:
        progress.done()
    kinds = sorted({p.kind for p in res.proofs})
    summary = {"input": str(src), "voxels": int(voxels.sum()), "islands": res.islands,
               "component_lower_bound": res.component_bound, "proofs": len(res.proofs),
               "kinds": kinds, "prove_seconds": round(res.seconds, 4)}
    if res.unbuildable:
        # paths relative to the certificate's folder, where 'legocp verify' looks
        rel = os.path.relpath(os.path.abspath(src), os.path.dirname(os.path.abspath(args.out)))
        colour_rec = None
        if shape is not None:
            from ..colour.certify import colour_record

            colour_rec = colour_record(shape)
        write_certificate(args.out, certificate_document(voxels, res, path=rel,
                                                         source={**record, "path": rel},
                                                         colour=colour_rec))
        summary.update(result="unbuildable", certificate=args.out)
        if args.json:
            print(json.dumps(summary, separators=(",", ":")))
        else:
            print(f"{src}: unbuildable: every layout has at least "
                  f"{plural(res.component_bound, 'component')} "
                  f"({plural(len(res.proofs), 'proof')}: {', '.join(kinds)}); "
                  f"certificate written to {args.out}")
        return EXIT_UNBUILDABLE
    found = res.layout
    left = args.time_limit - (time.monotonic() - t0)
    if found is None and left > 0:
        from ..solve import WINDOW_SOLVERS, solve

        windows = "exact" if "exact" in WINDOW_SOLVERS else "none"
        progress = Progress("prove: looking for a connected layout",
                            enabled=False if args.quiet else None)
        try:
            r = solve(voxels, warm="op", windows=windows, seed=args.seed, time_limit=left,
                      progress=progress,
                      labels=None if shape is None else shape.labels)
        finally:
            progress.done()
        if r.metrics["components"] == 1:
            found = r.layout
    codes = None
    if found is not None:
        validate_layout(voxels, found)
        if shape is not None:  # coloured: only a layout that keeps the colours counts
            from ..colour import ColourError
            from ..colour.colored import colour_layout

            try:
                codes = colour_layout(found, shape)[0]
            except ColourError:
                found = None
    if found is not None and components(found)[0] == 1:
        if args.layout_out:
            write_layout(args.layout_out, found, source=record,
                         solver={"name": "legocp prove"}, colors=codes)
        summary.update(result="connected", bricks=found.n_bricks)
        if args.json:
            print(json.dumps(summary, separators=(",", ":")))
        else:
            print(f"{src}: buildable: a connected layout of {plural(found.n_bricks, 'brick')}"
                  + (f" written to {args.layout_out}" if args.layout_out else ""))
        return EXIT_OK
    summary.update(result="undecided")
    if args.json:
        print(json.dumps(summary, separators=(",", ":")))
    else:
        print(f"{src}: undecided in {args.time_limit:g} s: no proof that the shape is "
              f"unbuildable and no connected layout found")
    return EXIT_DISCONNECTED
