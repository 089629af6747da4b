"""``legocp prove``: prove a shape unbuildable (certificate) or find a connected layout."""

from __future__ import annotations

import argparse
import time

from ..text import plural
from .common import (EXIT_DISCONNECTED, EXIT_OK, EXIT_UNBUILDABLE, Progress, UserError,
                     check_outputs, print_json)
from .inputs import load_coloured_input, load_input_source, wants_colour
from .options import (add_allow_open, add_colour_options, add_json, add_quiet, add_seed,
                      add_up, add_volume, positive_float)

#: Share of ``--time-limit`` that the search for a connected layout may take before any
#: proof is tried (at most the default budget of a solve of the shape): a buildable shape
#: is answered by it, usually in a fraction of a second, where the proof search would
#: look for the whole budget for a proof that cannot exist.
FIRST_SEARCH_SHARE = 0.25

#: Seconds for the whole answer without ``--time-limit``, of *work* (:mod:`legocp.budget`:
#: estimated seconds of a quiet machine), not of the clock: the first search (the quick
#: budget of ``legocp solve --fast``), the proof search (:func:`legocp.prove.prove`, its
#: region solves stopped by CP-SAT's deterministic time) and the search after it spend
#: them, so the same input and seed give the same verdict, certificate and figures
#: whatever the machine's load.
DEFAULT_SECONDS = 60.0


def add(p: argparse.ArgumentParser) -> None:
    p.add_argument("input", help="voxel grid (.npy, .npz, .binvox) or mesh")
    p.add_argument("--layout", help="a layout of INPUT whose detached components are to be "
                   "explained (default: the OP warm start)")
    p.add_argument("--region", metavar="x0:x1,y0:y1,z0:z1",
                   help="also examine this box (half-open voxel ranges)")
    p.add_argument("--time-limit", type=positive_float, default=None, metavar="S",
                   help="seconds for the whole answer: a short search for a connected "
                        "layout first (a quarter at most), then the proof search, then "
                        "the search again with what is left (default: 60 seconds of work, "
                        "not of the clock: the same answer whatever the machine's load)")
    p.add_argument("--out", required=True,
                   help="write the certificate here (only when unbuildable is proven)")
    p.add_argument("--layout-out", help="write a connected layout here when one is found")
    add_seed(p)
    add_up(p)
    add_volume(p, "litres, for a mesh input (default: 0.7)")
    add_allow_open(p)
    add_json(p)
    add_quiet(p)
    add_colour_options(p, interior=False)


def _connected_layout(voxels, args, time_limit: float | None, label: str, labels=None,
                      work: float | None = None):
    """``(layout, work used)``: a connected layout of ``voxels`` (or None) found by a
    solve of ``time_limit`` seconds of the clock, or (None) of ``work`` seconds of work
    (None: the quick work budget); no bounds, no stability analysis: only the layout
    matters here. ``labels``: a coloured input's colour classes, which the layout
    keeps."""
    from ..graphs import components
    from ..layout import validate_layout
    from ..solve import WINDOW_SOLVERS, solve

    windows = "exact" if "exact" in WINDOW_SOLVERS else "none"
    progress = Progress(label, enabled=False if args.quiet else None)
    try:
        r = solve(voxels, warm="op", windows=windows,
                  seed=args.seed, time_limit=time_limit,
                  bounds=False, physics=None, progress=progress, labels=labels,
                  **({} if work is None else {"work_seconds": work}))
    finally:
        progress.done()
    used = float(r.solver_info["window_stats"].get("work_used", 0.0))
    if r.metrics["components"] != 1:
        return None, used
    validate_layout(voxels, r.layout)
    return (r.layout if components(r.layout)[0] == 1 else None), used


def run(args) -> int:
    import os

    from ..certificate import certificate_document, write_certificate
    from ..graphs import components
    from ..layout import LayoutError, LayoutFormatError, read_layout, validate_layout, \
        write_layout
    from ..prove import parse_region, prove

    t0 = time.monotonic()
    by_work = args.time_limit is None  # the default: work, not the clock
    seconds = DEFAULT_SECONDS if by_work else args.time_limit
    check_outputs((args.out, "--out"), (args.layout_out, "--layout-out"),
                  inputs=[(args.input, None), (args.layout, "--layout")])
    shape = None  # a coloured input: the proofs are about coloured layouts
    if wants_colour(args):
        src, voxels, record, shape = load_coloured_input(args)
    else:
        src, voxels, record = load_input_source(args.input, args.up, args.volume,
                                                args.allow_open)
    colour = {} if shape is None else {"colour": shape.search_colour(),
                                       "colour_names": shape.colour_names()}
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
    from ..lns import auto_time_limit
    from ..regions import island_labels

    def coloured(found):
        """``(found, LDraw codes)``: on a coloured input the layout with its colours, or
        ``(None, None)`` where it does not keep them; ``(found, None)`` uncoloured."""
        if found is None or shape is None:
            return found, None
        from ..colour import ColourError
        from ..colour.colored import colour_layout

        try:
            return found, colour_layout(found, shape)[0]
        except ColourError:
            return None, None

    def connected(found, codes) -> int:
        if args.layout_out:
            write_layout(args.layout_out, found, source=record,
                         solver={"name": "legocp prove"}, colors=codes)
        summary.update(result="connected", bricks=found.n_bricks)
        worked()
        if args.json:
            print_json(summary)
        else:
            print(f"{src}: buildable: a connected layout of {plural(found.n_bricks, 'brick')}"
                  + (f" written to {args.layout_out}" if args.layout_out else ""))
        return EXIT_OK

    n_islands = island_labels(voxels)[0]
    summary = {"input": str(src), "voxels": int(voxels.sum()), "islands": n_islands,
               "budget": "work" if by_work else "wall-clock"}
    used = 0.0  # work spent (without --time-limit)

    def left() -> float:
        """What is left of the whole answer's seconds: work, or the clock's."""
        return seconds - (used if by_work else time.monotonic() - t0)

    def worked():
        if by_work:
            summary.update(work_seconds=round(seconds, 4), work_used=round(used, 4))

    # A connected layout first, if one may exist (one island): the given layout, or a
    # short search.
    found = None
    search_labels = None if shape is None else shape.search_colour()
    if layout is not None and components(layout)[0] == 1:
        found = layout
    elif n_islands == 1:
        first = None if by_work else \
            min(auto_time_limit(int(voxels.sum())), FIRST_SEARCH_SHARE * args.time_limit)
        found, spent = _connected_layout(voxels, args, first, "prove: looking for a "
                                         "connected layout", labels=search_labels)
        used += spent
    found, codes = coloured(found)
    if found is not None:
        summary.update(component_lower_bound=1, proofs=0, kinds=[], prove_seconds=0.0,
                       search_seconds=round(time.monotonic() - t0, 4))
        return connected(found, codes)
    progress = Progress("prove", enabled=False if args.quiet else None)
    try:
        res = prove(voxels, layout=layout, regions=regions, time_limit=max(left(), 0.01),
                    seed=args.seed, progress=progress, wall_clock=not by_work, **colour)
    finally:
        progress.done()
    used += float(res.budget.get("work_used", 0.0))
    kinds = sorted({p.kind for p in res.proofs})
    summary.update({"islands": res.islands, "component_lower_bound": res.component_bound,
                    "proofs": len(res.proofs), "kinds": kinds,
                    "prove_seconds": round(res.seconds, 4),
                    "timed_out": bool(res.timed_out)})
    if by_work:
        summary["wall_capped"] = bool(res.budget.get("wall_capped", False))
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
        worked()
        if args.json:
            print_json(summary)
        else:
            print(f"{src}: unbuildable: every layout has at least "
                  f"{plural(res.component_bound, 'component')} "
                  f"({plural(len(res.proofs), 'proof')}: {', '.join(kinds)}); "
                  f"certificate written to {args.out}")
        return EXIT_UNBUILDABLE
    found = res.layout
    if found is None and left() > 0:
        # the search again with what is left (work: a longer run of the first search)
        found, spent = _connected_layout(
            voxels, args, None if by_work else left(), "prove: looking for a connected "
            "layout", labels=search_labels, work=left() if by_work else None)
        used += spent
    if found is not None:
        validate_layout(voxels, found)
    found, codes = coloured(found)
    if found is not None and components(found)[0] == 1:
        return connected(found, codes)
    summary.update(result="undecided")
    worked()
    if args.json:
        print_json(summary)
    else:
        unit = " of work" if by_work else ""
        print(f"{src}: undecided in {seconds:g} s{unit}: no proof that the shape is "
              f"unbuildable and no connected layout found")
    return EXIT_DISCONNECTED
