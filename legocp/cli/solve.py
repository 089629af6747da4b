"""``legocp solve``: turn a voxel grid (or mesh) into a brick layout."""

from __future__ import annotations

import argparse
from pathlib import Path
import sys

from .common import (EXIT_DISCONNECTED, EXIT_INTERRUPTED, EXIT_OK, EXIT_UNBUILDABLE,
                     EXIT_UNSTABLE, Progress, UserError, check_outputs, print_json,
                     raise_lazy_error)
from .inputs import default_model, load_coloured_input, load_input_source, wants_colour
from .options import (LDRAW_PATH, PNG_PATH, add_allow_open, add_colour_options, add_json,
                      add_physics_options, add_quiet, add_seed, add_up, add_volume,
                      int_at_least, nonnegative_float, positive_float)


#: ``solve``'s choices and limits, hard-coded so that building the parser imports nothing
#: (``legocp --help`` in under 0.3 s); tests/test_startup.py checks that they match
#: legocp.solve.WARM_CHOICES, legocp.solve.WINDOW_SOLVERS and
#: legocp.exact.whole.MAX_WHOLE_VOXELS.
WARM_CHOICES = ("op", "random", "layers", "tiling", "auto", "none")
WINDOW_CHOICES = ("exact", "greedy", "heuristic", "none")
MAX_WHOLE_VOXELS = 5000


def add(p: argparse.ArgumentParser) -> None:
    p.add_argument("input", nargs="?", help="voxel grid (.npy, .npz, .binvox) or mesh; "
                   "default: the bundled model")
    p.add_argument("--warm", choices=WARM_CHOICES, default="auto",
                   help="warm start: op (outside-in priorities), random (the paper's "
                        "baseline), layers (each layer's fewest bricks by CP-SAT in half "
                        "the budget, OP where unsolved), tiling (block tiling LPs, layers "
                        "bonded by direction, its work charged to the budget), auto "
                        "(the default: tiling for the certified default above 5,000 "
                        "voxels, else op), or none: the old name of --prove-optimal, "
                        "with --time-limit its seconds")
    p.add_argument("--prove-optimal", type=positive_float, nargs="?", const=60.0,
                   default=None, metavar="S",
                   help="after the search, one CP-SAT model of the whole shape for S "
                        "seconds (default 60) from the search's layout: a proven optimum "
                        "or a certified gap, never a worse layout; refused above "
                        f"{MAX_WHOLE_VOXELS} voxels without --force")
    p.add_argument("--windows", choices=sorted(WINDOW_CHOICES), default="exact",
                   help="window re-solving after the warm start: exact (greedy and "
                        "CP-SAT windows), greedy (greedy re-tiling and Algorithm 2 only, "
                        "no CP-SAT), heuristic (the paper's Algorithm 2) or none "
                        "(default: exact)")
    p.add_argument("--time-limit", type=positive_float, default=None, metavar="S",
                   help="wall-clock mode: seconds for the window search (with --gap: for "
                        "the search and the bounds; 60 for --warm none). Default: a "
                        "budget of work, the same layout whatever the load")
    p.add_argument("--fast", action="store_true",
                   help="the quick budget: 0.4 of Brickr's time as work, no certificate "
                        "(default: search until the certified gap reaches 1%% or a "
                        "proof at low resolution, 3%% at medium, 5%% at high, within "
                        "about 3, 15 or 60 s)")
    p.add_argument("--gap", type=nonnegative_float, default=None, metavar="P",
                   help="stop once the certified gap (bricks - bound) / bricks is at "
                        "most P per cent (0: a proof), or at the default budget "
                        "(--time-limit: at S seconds of wall clock)")
    p.add_argument("--window-time", type=positive_float, default=1.0, metavar="S",
                   help="CP-SAT's limit per window (default: 1)")
    p.add_argument("--max-windows", type=int_at_least(0), default=None, metavar="N",
                   help="stop after N windows")
    p.add_argument("--patience", type=int_at_least(1), default=None, metavar="K",
                   help="stop after K windows in a row without improvement")
    p.add_argument("--workers", type=int_at_least(1), default=None, metavar="N",
                   help="CP-SAT workers per solve; more than one is not deterministic "
                        "(default: 1, and the certified default's bound in a second "
                        "thread beside the search; --workers 1: one thread, the bound "
                        "and the search in turn)")
    p.add_argument("--force", action="store_true",
                   help="go past the size limits: --warm none above its voxel limit, and "
                        "grids whose estimated memory is above what the machine can "
                        "spare (see legocp.limits)")
    p.add_argument("--no-bounds", dest="bounds", action="store_false",
                   help="skip the lower bounds on bricks and components (and the proofs)")
    p.add_argument("--bound-time", type=nonnegative_float, default=0.0, metavar="S",
                   help="seconds for the per-layer CP-SAT brick bound; 0 (default): the "
                        "fast bound, no solver")
    p.add_argument("--prove-time", type=nonnegative_float, default=10.0, metavar="S",
                   help="seconds of work (not of the clock) for proving detached "
                        "components unavoidable, when any remain (default: 10; 0 skips it)")
    p.add_argument("--greedy-share", type=positive_float, default=1.0, metavar="F",
                   help="share of the remaining time that greedy re-tiling cycles may use "
                        "before the exact windows; they stop sooner once a cycle saves "
                        "under 0.2%% (default: 1, until they stall)")
    p.add_argument("--schedule", choices=["full", "listing"], default="full",
                   help="Algorithm 1 merge schedule: all 11 sizes (full) or the listing's, "
                        "which stops at 2x4 partners (default: full)")
    add_seed(p)
    add_up(p)
    add_volume(p, "litres, for a mesh input: it is voxelized first as by 'legocp "
                  "voxelize' (default: 0.7)")
    add_allow_open(p)
    p.add_argument("--shell", help="surface voxels (.npy, e.g. BRICKS *_out.npy) for the "
                   "secondary-component statistics; default: filled voxels with an empty "
                   "6-neighbour")
    p.add_argument("--out", help="write the layout JSON here")
    add_json(p)
    add_quiet(p)
    p.add_argument("--ldraw", type=LDRAW_PATH, metavar="OUT.ldr|OUT.mpd",
                   help="also write an LDraw model, as by 'legocp export'")
    p.add_argument("--render", type=PNG_PATH, metavar="OUT.png",
                   help="also write a picture of the model, as by 'legocp render'")
    add_physics_options(p)
    g = p.add_argument_group("hollow models (legocp.hollow)")
    g.add_argument("--hollow", type=int_at_least(1), default=None, metavar="K",
                   help="build the shell of thickness K (every voxel within K cells of an "
                        "empty one, Brickr's pre-hollowing) and only the interior voxels "
                        "it needs as supports")
    g.add_argument("--hollow-objective", choices=["voxels", "bricks"], default="voxels",
                   help="with --hollow: 'voxels' (default) minimises (components, "
                        "stability failures, voxels built, bricks): the interior is "
                        "support only, used where connectivity or stability needs it; "
                        "'bricks' minimises (components, stability failures, bricks), "
                        "supports free")
    g.add_argument("--hollow-warm", choices=["pruned", "solid", "shell", "best"],
                   default=None,
                   help="with --hollow: the solid solved then pruned (fewest bricks "
                        "measured on BRICKS), OP on the solid then hollowed, OP on the "
                        "shell alone (fewest voxels), or solid and shell, the better after "
                        "connecting (default: shell for --hollow-objective voxels, "
                        "pruned for bricks)")
    g.add_argument("--hollow-interior-windows", action="store_true",
                   help="with --hollow: exact windows that may add and drop interior "
                        "voxels in the brick search (legocp.exact.optional; measured no "
                        "better on BRICKS at the default budget)")
    if "--stable" not in p._option_string_actions:  # the physics options may define it
        g.add_argument("--stable", action="store_true",
                       help="make the layout stand on --support: a solid's bricks are "
                            "re-bonded where the stability analysis finds it failing "
                            "(legocp.stable); with --hollow, supports are added under "
                            "failing bricks")
    p.add_argument("--stable-time", type=positive_float, default=None, metavar="S",
                   help="with --stable: seconds for the re-bonding search (on a hollow "
                        "model where no support column helps; default: 10; it stops "
                        "once the layout stands): seconds of work, the same layout "
                        "whatever the load; of the clock with --time-limit")
    p.add_argument("--no-physics", dest="physics", action="store_false",
                   help="skip the static stability analysis of the result")
    add_colour_options(p)


def _check_size(voxels, args) -> None:
    """Refuse (UserError) a grid whose estimated memory is above what the machine can
    spare unless --force; above legocp.limits.WARN_VOXELS print the estimate first."""
    from ..limits import TooLarge, check_size, duration

    def warn(message: str) -> None:
        if not args.quiet:
            from ..lns import auto_time_limit

            n = int(voxels.sum())
            search = args.time_limit if args.time_limit is not None else auto_time_limit(n)
            print(f"legocp solve: {message}, then {duration(search)} of window search "
                  f"(--time-limit); Ctrl-C stops it with the best layout so far",
                  file=sys.stderr, flush=True)

    try:
        check_size(int(voxels.sum()), force=args.force, warn=warn,
                   physics=getattr(args, "physics", True), cells=int(voxels.size))
    except TooLarge as exc:
        raise UserError(str(exc)) from None


def _hollow_solver(args):
    """A stand-in for :func:`legocp.solve.solve` that solves the hollow model of
    ``--hollow K`` (:func:`legocp.hollow.solve_hollow`) with the solve's options."""
    if getattr(args, "colors", False):
        raise UserError("--hollow does not take coloured input (--colors) yet; without "
                        "--colors a coloured input is built in one colour")
    if args.warm not in ("op", "auto") or getattr(args, "prove_optimal", None) is not None:
        raise UserError("--hollow starts from OP (--hollow-warm); it takes neither --warm "
                        f"{args.warm} nor --prove-optimal")
    if args.windows not in ("exact", "none"):
        raise UserError(f"--hollow takes --windows exact or none, not {args.windows}")
    from ..hollow import solve_hollow

    def run(voxels, *, warm, windows, labels=None, physics="table", physics_time=None,
            prove_optimal=None, force=False, certify=False, workers=None, **options):
        # (one thread: the two-thread default is the certified search's, not hollow's)
        options["workers"] = 1 if workers is None else workers
        return solve_hollow(voxels, args.hollow, stable=args.stable,
                            support=physics or "table", physics=physics is not None,
                            physics_time=physics_time, warm_mode=args.hollow_warm,
                            objective=args.hollow_objective,
                            interior_windows=getattr(args, "hollow_interior_windows", False),
                            stable_time=getattr(args, "stable_time", None),
                            windows=windows, **options)

    return run


def _certify(args):
    """``legocp.solve.solve``'s ``certify``: the gap given (per cent), False for
    ``--fast`` and wherever the user chose another budget or strategy (``--time-limit``,
    ``--max-windows``, ``--patience``, windows other than exact, ``--warm none|layers``,
    ``--prove-optimal``, ``--hollow``), else True (the default rule)."""
    if args.gap is not None:
        if args.fast:
            raise UserError("--gap and --fast are two budgets: give one")
        return float(args.gap)
    if (args.fast or args.time_limit is not None or args.max_windows is not None
            or args.patience is not None or args.windows != "exact"
            or args.warm in ("none", "layers") or args.prove_optimal is not None
            or args.hollow is not None):
        return False
    return True


def run(args) -> int:
    from ..layout import write_layout
    from ..solve import NoLayoutFound, solve
    from ..voxels import VoxelError, load_voxels

    palette_file = args.palette if Path(args.palette).is_file() else None
    check_outputs((args.out, "--out"), (args.ldraw, "--ldraw"), (args.render, "--render"),
                  inputs=[(args.input or default_model(), None), (args.shell, "--shell"),
                          (palette_file, "--palette")])
    shape = None  # the coloured shape: an input that carries colour, or --colors
    if wants_colour(args):
        src, voxels, record, shape = load_coloured_input(args)
    else:
        src, voxels, record = load_input_source(args.input, args.up, args.volume,
                                                args.allow_open)
    shell = None
    if args.shell:
        try:
            shell = load_voxels(args.shell)
        except VoxelError as exc:
            raise UserError(str(exc)) from None
        if shell.shape != voxels.shape:
            raise UserError(f"--shell grid {shell.shape} != input grid {voxels.shape}")
    _check_size(voxels, args)
    if args.hollow is not None:  # --hollow K: legocp.hollow, with the same options
        solve = _hollow_solver(args)
    if args.stable and not args.physics:
        raise UserError("--stable needs the stability analysis: drop --no-physics")
    # --stable on a solid: legocp.stable inside legocp.solve.solve (hollow: its own stand)
    stable_options = ({"stable": True, "stable_time": args.stable_time}
                      if args.stable and args.hollow is None else {})
    progress = Progress("solve", enabled=False if args.quiet else None)
    try:
        result = solve(voxels, warm=args.warm, windows=args.windows, seed=args.seed,
                       certify=_certify(args),
                       surface=shell, schedule=args.schedule, progress=progress,
                       time_limit=args.time_limit, workers=args.workers, force=args.force,
                       window_time=args.window_time, max_windows=args.max_windows,
                       patience=args.patience, greedy_share=args.greedy_share,
                       bounds=args.bounds, prove_time=args.prove_time,
                       bound_time=args.bound_time,
                       labels=None if shape is None else shape.search_colour(),
                       **({} if shape is None else {"colour_names": shape.colour_names()}),
                       physics=args.support if args.physics else None,
                       physics_time=args.physics_time, prove_optimal=args.prove_optimal,
                       **stable_options)
    except NoLayoutFound as exc:
        # a search that ran out of time is not bad input: the "no connected layout" code
        print(f"legocp solve: {exc}", file=sys.stderr)
        return EXIT_DISCONNECTED
    except ValueError as exc:
        # legocp.exact.whole (and OR-Tools with it) is imported only for --warm none
        raise_lazy_error(exc, "legocp.exact.whole", "WholeModelTooLarge")
        raise
    finally:
        progress.done()
    codes = None  # LDraw colour per brick of a coloured solve
    if shape is not None:
        from ..colour.colored import colour_layout
        from ..colour.palette import PaletteError

        try:
            codes, colour_stats = colour_layout(result.layout, shape, args.interior_color)
        except PaletteError as exc:
            raise UserError(f"--interior-color: {exc}") from None
        result.metrics.setdefault("colour", {}).update(colour_stats)
        if "tolerance" in shape.info:  # --colour-tolerance: what the colour choice did
            result.metrics["colour"]["tolerance"] = shape.info["tolerance"]
    summary = {"input": str(src), **result.summary()}
    if args.out:
        from ..outputs import OutputError

        try:
            write_layout(args.out, result.layout, metrics=result.metrics,
                         solver=result.solver_info, source=record, colors=codes,
                         hollow=args.hollow)
        except OutputError as exc:
            raise UserError(str(exc)) from None
        except OSError as exc:
            raise UserError(f"cannot write {args.out}: {exc.strerror or exc}") from None
    if args.ldraw or args.render:  # shortcuts for 'legocp export' and 'legocp render'
        from ..export import write_outputs

        for path in write_outputs(result.layout, ldraw=args.ldraw, render=args.render,
                                  colors=codes):
            if not args.quiet:
                print(f"legocp solve: {path} written", file=sys.stderr)
    if args.json:
        print_json(summary)
    else:
        print(result.human_summary(str(src)))
        if args.out:
            print(f"layout written to {args.out}")
    if result.interrupted:
        print("legocp solve: interrupted; the best complete layout so far is the result",
              file=sys.stderr)
        return EXIT_INTERRUPTED
    if result.metrics["components"] == 1:
        if args.stable and not result.metrics.get("physics", {}).get("stable"):
            # --stable asked for a layout that stands: one that does not (or undecided)
            # is not a success
            print("legocp solve: --stable: the layout does not stand on "
                  f"--support {args.support}", file=sys.stderr)
            return EXIT_UNSTABLE
        return EXIT_OK
    return EXIT_UNBUILDABLE if result.metrics.get("bounds", {}).get("unavoidable") \
        else EXIT_DISCONNECTED
