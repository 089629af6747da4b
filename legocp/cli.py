"""The ``legocp`` command line: argument parsing, exit codes and progress display.

Each subcommand is a pair of functions, ``_add_NAME(parser)`` and ``_run_NAME(args)``,
listed in :data:`COMMANDS`; the run function returns the exit code. Stages are called
through :mod:`legocp.solve` and friends; nothing here computes layouts itself.

Exit codes: 0 success (one connected component), 2 bad input, 3 more than one component
(or no layout at all: ``--warm none`` out of time), 4 unbuildable proven, 130 interrupted,
141 the reader of standard output went away (``legocp ... --json | head -c 100``).
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import sys
import threading
import time
from pathlib import Path

from .text import plural  # "1 brick", "2 bricks" in every message (imports nothing)

__all__ = ["main", "COMMANDS", "EXIT_OK", "EXIT_BAD_INPUT", "EXIT_DISCONNECTED",
           "EXIT_UNBUILDABLE", "EXIT_INTERRUPTED", "Progress"]

EXIT_OK = 0
EXIT_BAD_INPUT = 2
EXIT_DISCONNECTED = 3
EXIT_UNBUILDABLE = 4
EXIT_INTERRUPTED = 130
EXIT_BROKEN_PIPE = 141



class UserError(Exception):
    """Bad input: reported as one line on stderr, exit code 2, nothing written."""


def _check_outputs(*pairs, folders=()) -> None:
    """Refuse, before any work, output paths that must not or cannot be written:
    ``pairs`` of (path, option) for files, ``folders`` likewise for output folders
    (see legocp.outputs)."""
    from .outputs import OutputError, check_output_dir, check_outputs

    try:
        check_outputs(*pairs)
        for path, what in folders:
            if path is not None:
                check_output_dir(path, what)
    except OutputError as exc:
        raise UserError(str(exc)) from None


class Progress:
    """A one-line progress display on stderr that appears only once work has taken more
    than ``delay`` seconds, and only on a terminal unless ``enabled``.

    A daemon thread redraws the latest message with its clock (at ``delay``, then once a
    second), so the line is up from the first second and keeps counting through a long
    step that sends no message (preparing a 10^7-voxel grid, one CP-SAT solve). Call
    :meth:`done` when the work ends: it stops the thread and clears the line.
    """

    def __init__(self, label: str, delay: float = 1.0, enabled: bool | None = None):
        self.label = label
        self.start = time.monotonic()
        self.delay = delay
        self.enabled = sys.stderr.isatty() if enabled is None else enabled
        self._shown = False
        self._last = 0.0
        self._message: str | None = None
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._ticker: threading.Thread | None = None

    def __call__(self, message: str) -> None:
        if not self.enabled:
            return
        self._message = message
        if self._ticker is None:
            self._ticker = threading.Thread(target=self._tick, name="legocp-progress",
                                            daemon=True)
            self._ticker.start()
        now = time.monotonic()
        if now - self.start < self.delay or now - self._last < 0.2:
            return
        self._draw(now)

    def _tick(self) -> None:
        while not self._stop.wait(1.0 if self._shown else
                                  max(0.05, self.delay - (time.monotonic() - self.start))):
            self._draw(time.monotonic())

    def _draw(self, now: float) -> None:
        with self._lock:
            if self._stop.is_set() or self._message is None:
                return
            self._last = now
            self._shown = True
            sys.stderr.write(f"\r\x1b[K{self.label}: {self._message} "
                             f"[{now - self.start:.1f} s]")
            sys.stderr.flush()

    def done(self) -> None:
        self._stop.set()
        with self._lock:
            if self._shown:
                sys.stderr.write("\r\x1b[K")
                sys.stderr.flush()


# ---------------------------------------------------------------------------------------
# solve


def default_model() -> Path:
    """The bundled default model (see data/README.md)."""
    from . import DEFAULT_MODEL

    return DEFAULT_MODEL


#: ``solve``'s choices and limits, hard-coded so that building the parser imports nothing
#: (``legocp --help`` in under 0.3 s); tests/test_startup.py checks that they match
#: legocp.solve.WARM_CHOICES, legocp.solve.WINDOW_SOLVERS and
#: legocp.exact.whole.MAX_WHOLE_VOXELS.
WARM_CHOICES = ("op", "random", "layers", "none")
WINDOW_CHOICES = ("exact", "greedy", "heuristic", "none")
MAX_WHOLE_VOXELS = 5000


def _add_solve(p: argparse.ArgumentParser) -> None:
    p.add_argument("input", nargs="?", help="voxel grid (.npy, .npz, .binvox) or mesh; "
                   "default: the bundled model")
    p.add_argument("--warm", choices=WARM_CHOICES, default="op",
                   help="warm start: op (outside-in priorities), random (the paper's "
                        "baseline), layers (each layer's fewest bricks by CP-SAT in half "
                        "the budget, OP where unsolved), or none: the old name of "
                        "--prove-optimal, with "
                        "--time-limit its seconds (default: op)")
    p.add_argument("--prove-optimal", type=_positive_float, nargs="?", const=60.0,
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
    p.add_argument("--time-limit", type=_positive_float, default=None, metavar="S",
                   help="seconds for the window search (default: scaled to the shape, "
                        "0.4 of Brickr's time; 60 for --warm none)")
    p.add_argument("--window-time", type=_positive_float, default=1.0, metavar="S",
                   help="CP-SAT's limit per window (default: 1)")
    p.add_argument("--max-windows", type=_int_at_least(0), default=None, metavar="N",
                   help="stop after N windows")
    p.add_argument("--patience", type=_int_at_least(1), default=None, metavar="K",
                   help="stop after K windows in a row without improvement")
    p.add_argument("--workers", type=_int_at_least(1), default=1, metavar="N",
                   help="CP-SAT workers per solve; more than one is not deterministic "
                        "(default: 1)")
    p.add_argument("--force", action="store_true",
                   help="go past the size limits: --warm none above its voxel limit, and "
                        "grids whose estimated memory is above what the machine can "
                        "spare (see legocp.limits)")
    p.add_argument("--no-bounds", dest="bounds", action="store_false",
                   help="skip the lower bounds on bricks and components (and the proofs)")
    p.add_argument("--bound-time", type=_nonnegative_float, default=0.0, metavar="S",
                   help="seconds for the per-layer CP-SAT brick bound; 0 (default): the "
                        "fast bound, no solver")
    p.add_argument("--prove-time", type=_nonnegative_float, default=10.0, metavar="S",
                   help="seconds for proving detached components unavoidable, when any "
                        "remain (default: 10; 0 skips it)")
    p.add_argument("--greedy-share", type=_positive_float, default=1.0, metavar="F",
                   help="share of the remaining time that greedy re-tiling cycles may use "
                        "before the exact windows; they stop sooner once a cycle saves "
                        "under 0.2%% (default: 1, until they stall)")
    p.add_argument("--schedule", choices=["full", "listing"], default="full",
                   help="Algorithm 1 merge schedule: all 11 sizes (full) or the listing's, "
                        "which stops at 2x4 partners (default: full)")
    p.add_argument("--seed", type=int, default=0, help="random seed (default: 0)")
    p.add_argument("--up", choices=["x", "y", "z"], default=None,
                   help="up axis of the input file (default: z for numpy, y for binvox)")
    p.add_argument("--volume", type=_positive_float, default=0.7,
                   help="litres, for a mesh input: it is voxelized first as by "
                        "'legocp voxelize' (default: 0.7)")
    p.add_argument("--shell", help="surface voxels (.npy, e.g. BRICKS *_out.npy) for the "
                   "secondary-component statistics; default: filled voxels with an empty "
                   "6-neighbour")
    p.add_argument("--out", help="write the layout JSON here")
    p.add_argument("--json", action="store_true", help="print one JSON line on stdout")
    p.add_argument("--quiet", action="store_true", help="no progress display")
    p.add_argument("--ldraw", type=_LDRAW_PATH, metavar="OUT.ldr|OUT.mpd",
                   help="also write an LDraw model, as by 'legocp export'")
    p.add_argument("--render", type=_PNG_PATH, metavar="OUT.png",
                   help="also write a picture of the model, as by 'legocp render'")
    _add_physics_options(p)
    g = p.add_argument_group("hollow models (legocp.hollow)")
    g.add_argument("--hollow", type=_int_at_least(1), default=None, metavar="K",
                   help="build the shell of thickness K (every voxel within K cells of an "
                        "empty one, Brickr's pre-hollowing) and only the interior voxels "
                        "it needs as supports")
    g.add_argument("--hollow-warm", choices=["pruned", "solid", "shell", "best"],
                   default="pruned",
                   help="with --hollow: the solid solved then pruned (fewest bricks "
                        "measured on BRICKS), OP on the solid then hollowed, OP on the "
                        "shell alone (fewest voxels), or solid and shell, the better after "
                        "connecting (default: pruned)")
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
    p.add_argument("--stable-time", type=_positive_float, default=None, metavar="S",
                   help="with --stable: seconds for the re-bonding search (on a hollow "
                        "model where no support column helps; default: 10; it stops "
                        "once the layout stands)")
    p.add_argument("--no-physics", dest="physics", action="store_false",
                   help="skip the static stability analysis of the result")
    _add_colour_options(p)


def _add_physics_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--support", choices=["table", "plate"], default="table",
                   help="what the bottom layer stands on for the stability analysis: a "
                        "table (pushes only) or a baseplate (its studs hold it down too; "
                        "default: table)")
    p.add_argument("--physics-time", type=_positive_float, default=None, metavar="S",
                   help="seconds for the stability LP; past them the analysis is "
                        "undecided (default: analyze none, solve a fifth of its time)")


def _add_colour_options(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("colour (legocp.colour)")
    g.add_argument("--colors", action="store_true",
                   help="build in the input's colours: a textured or vertex-coloured mesh "
                        "(.obj+.mtl+image, .glb, .ply), a coloured .npz (voxels + rgb) or a "
                        "MagicaVoxel .vox (always coloured); visible voxels keep their "
                        "nearest palette colour (CIEDE2000), each brick has one colour")
    g.add_argument("--palette", default="bricks", metavar="NAME|FILE",
                   help="LEGO colours to match: bricks (default: 12 colours all 11 bricks "
                        "are made in), current (44 solid colours in production), grey, or "
                        "an LDConfig.ldr / CSV file (ldraw,name,rgb)")
    g.add_argument("--dither", action="store_true",
                   help="ordered dithering between the two nearest palette colours")
    g.add_argument("--interior-color", type=_color_type, default=None, metavar="N",
                   help="LDraw colour of bricks that show no face (default: the colour "
                        "most bricks have)")


def _load_coloured_input(args):
    """``(path, voxels, source record, ColouredShape)`` of a coloured input."""
    from .colour.colored import coloured_input
    from .colour.palette import PaletteError
    from .mesh import PITCH, MeshError
    from .source import MESH_KIND, source_record
    from .voxels import VoxelError

    src = Path(args.input) if args.input else default_model()
    progress = Progress("voxelize")
    try:
        shape = coloured_input(src, palette=args.palette, dither=args.dither, up=args.up,
                               volume=args.volume, progress=progress)
    except (VoxelError, MeshError, PaletteError) as exc:
        raise UserError(str(exc)) from None
    finally:
        progress.done()
    if shape.voxelization is not None:
        record = source_record(src, shape.solid, kind=MESH_KIND, up=args.up or "z",
                               volume=args.volume, orient=True,
                               angle=shape.voxelization.angle, pitch=PITCH)
    else:
        record = source_record(src, shape.solid, up=args.up)
    return src, shape.solid, record, shape


def _load_input(path: str | None, up: str | None, volume: float = 0.7):
    """``(path, voxels)`` of a grid file or mesh (voxelized at ``volume`` litres)."""
    src, voxels, _ = _load_input_source(path, up, volume)
    return src, voxels


def _load_input_source(path: str | None, up: str | None, volume: float = 0.7):
    """``(path, voxels, source record)``; the record goes into layout files so that
    ``export``, ``render``, ``prove`` and ``analyze`` re-create the same voxels
    (legocp.source)."""
    from .mesh import MeshError
    from .source import load_input
    from .voxels import VoxelError

    src = Path(path) if path else default_model()
    progress = Progress("voxelize")
    try:
        voxels, record = load_input(src, up=up, volume=volume, progress=progress)
    except (VoxelError, MeshError) as exc:
        raise UserError(str(exc)) from None
    finally:
        progress.done()
    return src, voxels, record


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not value > 0:
        raise argparse.ArgumentTypeError(f"must be positive, got {text}")
    return value


def _nonnegative_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not value >= 0:  # also refuses NaN
        raise argparse.ArgumentTypeError(f"must be 0 or more, got {text}")
    return value


def _int_at_least(low: int):
    """An argparse ``type``: an integer >= ``low``, refused at parse time (before any
    work) rather than failing later with a misleading message."""

    def check(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
        if value < low:
            raise argparse.ArgumentTypeError(f"must be at least {low}, got {value}")
        return value

    return check


def _check_size(voxels, args) -> None:
    """Refuse (UserError) a grid whose estimated memory is above what the machine can
    spare unless --force; above legocp.limits.WARN_VOXELS print the estimate first."""
    from .limits import TooLarge, check_size, duration

    def warn(message: str) -> None:
        if not args.quiet:
            from .lns import auto_time_limit

            n = int(voxels.sum())
            search = args.time_limit if args.time_limit is not None else auto_time_limit(n)
            print(f"legocp solve: {message}, then {duration(search)} of window search "
                  f"(--time-limit); Ctrl-C stops it with the best layout so far",
                  file=sys.stderr, flush=True)

    try:
        check_size(int(voxels.sum()), force=args.force, warn=warn,
                   physics=getattr(args, "physics", True))
    except TooLarge as exc:
        raise UserError(str(exc)) from None


def _hollow_solver(args):
    """A stand-in for :func:`legocp.solve.solve` that solves the hollow model of
    ``--hollow K`` (:func:`legocp.hollow.solve_hollow`) with the solve's options."""
    if getattr(args, "colors", False) or str(args.input or "").lower().endswith(".vox"):
        raise UserError("--hollow does not take coloured input (--colors, .vox) yet")
    if args.warm != "op" or getattr(args, "prove_optimal", None) is not None:
        raise UserError("--hollow starts from OP (--hollow-warm); it takes neither --warm "
                        f"{args.warm} nor --prove-optimal")
    if args.windows not in ("exact", "none"):
        raise UserError(f"--hollow takes --windows exact or none, not {args.windows}")
    from .hollow import solve_hollow

    def run(voxels, *, warm, windows, labels=None, physics="table", physics_time=None,
            prove_optimal=None, force=False, **options):
        return solve_hollow(voxels, args.hollow, stable=args.stable,
                            support=physics or "table", physics=physics is not None,
                            physics_time=physics_time, warm_mode=args.hollow_warm,
                            interior_windows=getattr(args, "hollow_interior_windows", False),
                            stable_time=getattr(args, "stable_time", None),
                            windows=windows, **options)

    return run


def _run_solve(args) -> int:
    from .layout import write_layout
    from .solve import NoLayoutFound, solve
    from .voxels import VoxelError, load_voxels

    _check_outputs((args.out, "--out"), (args.ldraw, "--ldraw"), (args.render, "--render"))
    shape = None  # the coloured shape, with --colors or a .vox input
    if args.colors or str(args.input or "").lower().endswith(".vox"):
        src, voxels, record, shape = _load_coloured_input(args)
    else:
        src, voxels, record = _load_input_source(args.input, args.up, args.volume)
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
                       surface=shell, schedule=args.schedule, progress=progress,
                       time_limit=args.time_limit, workers=args.workers, force=args.force,
                       window_time=args.window_time, max_windows=args.max_windows,
                       patience=args.patience, greedy_share=args.greedy_share,
                       bounds=args.bounds, prove_time=args.prove_time,
                       bound_time=args.bound_time,
                       labels=None if shape is None else shape.labels,
                       physics=args.support if args.physics else None,
                       physics_time=args.physics_time, prove_optimal=args.prove_optimal,
                       **stable_options)
    except NoLayoutFound as exc:
        # a search that ran out of time is not bad input: the "no connected layout" code
        print(f"legocp solve: {exc}", file=sys.stderr)
        return EXIT_DISCONNECTED
    except ValueError as exc:
        # legocp.exact.whole (and OR-Tools with it) is imported only for --warm none
        whole = sys.modules.get("legocp.exact.whole")
        if whole is not None and isinstance(exc, whole.WholeModelTooLarge):
            raise UserError(str(exc)) from None
        raise
    finally:
        progress.done()
    codes = None  # LDraw colour per brick of a coloured solve
    if shape is not None:
        from .colour.colored import colour_layout
        from .colour.palette import PaletteError

        try:
            codes, colour_stats = colour_layout(result.layout, shape, args.interior_color)
        except PaletteError as exc:
            raise UserError(f"--interior-color: {exc}") from None
        result.metrics.setdefault("colour", {}).update(colour_stats)
    summary = {"input": str(src), **result.summary()}
    if args.out:
        from .outputs import OutputError

        try:
            write_layout(args.out, result.layout, metrics=result.metrics,
                         solver=result.solver_info, source=record, colors=codes,
                         hollow=args.hollow)
        except OutputError as exc:
            raise UserError(str(exc)) from None
        except OSError as exc:
            raise UserError(f"cannot write {args.out}: {exc.strerror or exc}") from None
    if args.ldraw or args.render:  # shortcuts for 'legocp export' and 'legocp render'
        from .export import write_outputs

        for path in write_outputs(result.layout, ldraw=args.ldraw, render=args.render,
                                  colors=codes):
            if not args.quiet:
                print(f"legocp solve: {path} written", file=sys.stderr)
    if args.json:
        print(json.dumps(summary, separators=(",", ":")))
    else:
        print(result.human_summary(str(src)))
        if args.out:
            print(f"layout written to {args.out}")
    if result.interrupted:
        print("legocp solve: interrupted; the best complete layout so far is the result",
              file=sys.stderr)
        return EXIT_INTERRUPTED
    if result.metrics["components"] == 1:
        return EXIT_OK
    return EXIT_UNBUILDABLE if result.metrics.get("bounds", {}).get("unavoidable") \
        else EXIT_DISCONNECTED


# ---------------------------------------------------------------------------------------
# voxelize, dataset (meshes to BRICKS-style voxel grids; see legocp.mesh, legocp.dataset)


def _add_mesh_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--no-orient", dest="orient", action="store_false",
                   help="do not rotate about z to line the dominant side faces up with x/y")
    p.add_argument("--up", choices=["x", "y", "z"], default="z",
                   help="up axis of the mesh file, turned to +z (default: z)")
    p.add_argument("--allow-open", action="store_true",
                   help="accept a surface that stays open after repair: voxelize it and "
                        "fill what the voxels enclose")


def _add_voxelize(p: argparse.ArgumentParser) -> None:
    p.add_argument("mesh", help="triangle mesh (.obj, .ply, .stl, .off)")
    p.add_argument("--volume", type=_positive_float, required=True,
                   help="target volume in litres (BRICKS: 0.7, 7, 70)")
    _add_mesh_options(p)
    p.add_argument("--out", required=True, help="solid voxels (.npy, BRICKS *_fill.npy)")
    p.add_argument("--shell", help="also write the surface voxels (.npy, BRICKS *_out.npy)")
    p.add_argument("--json", action="store_true", help="print one JSON line on stdout")


def _voxelize_mesh(path, litres: float, orient: bool = True, up: str = "z",
                   allow_open: bool = False):
    """legocp.mesh.mesh_to_voxels with MeshError turned into UserError."""
    from .mesh import LITRE, MeshError, mesh_to_voxels

    if not (litres > 0 and litres < float("inf")):
        raise UserError(f"--volume must be a positive number of litres, got {litres}")
    progress = Progress("voxelize")
    try:
        return mesh_to_voxels(Path(path), litres * LITRE, orient=orient, up=up,
                              allow_open=allow_open, progress=progress)
    except MeshError as exc:
        raise UserError(str(exc)) from None
    finally:
        progress.done()


def _run_voxelize(args) -> int:
    from .dataset import save_npy_atomic

    t0 = time.monotonic()
    _check_outputs((args.out, "--out"), (args.shell, "--shell"))
    vox = _voxelize_mesh(args.mesh, args.volume, args.orient, args.up, args.allow_open)
    save_npy_atomic(args.out, vox.solid)
    if args.shell:
        save_npy_atomic(args.shell, vox.shell)
    stats = vox.stats()
    info = {"mesh": args.mesh, "volume_l": args.volume, "shape": list(vox.solid.shape),
            "angle": round(vox.angle, 4), **stats, "method": vox.method,
            "repairs": vox.repairs, "seconds": round(time.monotonic() - t0, 3)}
    if args.json:
        print(json.dumps(info, separators=(",", ":")))
    else:
        x, y, z = vox.solid.shape
        print(f"{args.mesh}: {args.volume:g} L, grid {x} x {y} x {z}, "
              f"rotated {0.0 - vox.angle:.2f} deg about z")  # 0.0 -: no "-0.00"
        for r in vox.repairs:
            print(f"  repair: {r}")
        from .mesh import describe_stats

        for line in describe_stats(stats):  # each count says what it counts
            print(f"  {line}")
        print(f"solid written to {args.out}" + (f", shell to {args.shell}" if args.shell else ""))
    return EXIT_OK


def _add_dataset(p: argparse.ArgumentParser) -> None:
    sub = p.add_subparsers(dest="dataset_command", required=True)
    b = sub.add_parser("build", help="voxelize a folder of meshes in the BRICKS layout",
                       description="Voxelize every mesh of MESH_DIR at every volume into "
                       "OUT_DIR/ndarrays/{name}_{low,medium,high}_{fill,out}.npy and "
                       "OUT_DIR/models.csv; pairs already there are skipped.")
    b.add_argument("mesh_dir", help="folder of meshes (.obj, .ply, .stl, .off)")
    b.add_argument("out_dir", help="output folder")
    b.add_argument("--volumes", default="0.7,7,70",
                   help="litres, comma separated (default: 0.7,7,70 = low,medium,high)")
    b.add_argument("--jobs", type=int, default=1, help="worker processes (default: 1)")
    _add_mesh_options(b)


def _run_dataset(args) -> int:
    from .dataset import build_dataset, parse_volumes
    from .mesh import MeshError

    try:
        volumes = parse_volumes(args.volumes)
    except ValueError as exc:
        raise UserError(str(exc)) from None
    if args.jobs < 1:
        raise UserError(f"--jobs must be at least 1, got {args.jobs}")
    _check_outputs(folders=[(args.out_dir, "output folder")])

    def progress(message: str) -> None:
        print(message, file=sys.stderr, flush=True)

    try:
        res = build_dataset(args.mesh_dir, args.out_dir, volumes, jobs=args.jobs,
                            orient=args.orient, up=args.up, allow_open=args.allow_open,
                            progress=progress)
    except MeshError as exc:
        raise UserError(str(exc)) from None
    print(f"{plural(res['done'], 'voxelization')} made, {res['skipped']} already there, "
          f"{plural(len(res['failed']), 'mesh', 'meshes')} failed; table in {res['csv']}")
    for name, msg in res["failed"].items():
        print(f"  failed: {msg}", file=sys.stderr)
    return EXIT_BAD_INPUT if res["failed"] else EXIT_OK


# ---------------------------------------------------------------------------------------
# export, render (LDraw models, parts lists and pictures; see legocp.export, legocp.render)


def _suffix_type(label: str, suffixes: tuple[str, ...]):
    """An argparse ``type`` that accepts a path ending in one of ``suffixes``."""

    def check(text: str) -> str:
        if Path(text).suffix.lower() not in suffixes:
            raise argparse.ArgumentTypeError(
                f"{label} file name must end in {' or '.join(suffixes)}: {text!r}")
        return text

    return check


_LDRAW_PATH = _suffix_type("an LDraw", (".ldr", ".mpd"))
_PNG_PATH = _suffix_type("a picture", (".png",))
_BOM_PATH = _suffix_type("a parts list", (".csv", ".json"))


def _size_type(text: str) -> tuple[int, int]:
    from .render import parse_size

    try:
        return parse_size(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _color_type(text: str) -> int:
    try:
        code = int(text)
    except ValueError:
        code = -1
    if code < 0:
        raise argparse.ArgumentTypeError(f"an LDraw colour code is an integer >= 0, "
                                         f"e.g. 71 (light bluish grey), got {text!r}")
    return code


def _add_layout_input(p: argparse.ArgumentParser) -> None:
    p.add_argument("layout", help="layout file (legocp JSON from 'solve --out', or LDraw "
                   ".ldr/.mpd)")
    p.add_argument("--voxels", help="voxel grid the layout must be a legal layout of "
                   "(default: the layout's source file, when it exists)")


def _load_checked_layout(args):
    from .export import ExportInputError, load_checked_layout

    try:
        return load_checked_layout(args.layout, args.voxels)[0]
    except ExportInputError as exc:
        raise UserError(str(exc)) from None


def _add_export(p: argparse.ArgumentParser) -> None:
    _add_layout_input(p)
    p.add_argument("--ldraw", type=_LDRAW_PATH, metavar="OUT.ldr|OUT.mpd",
                   help="write an LDraw model of standard bricks, one build step per layer")
    p.add_argument("--bom", type=_BOM_PATH, metavar="PARTS.csv|PARTS.json",
                   help="write the parts list, overall (layer 'all') and per layer")
    colors = p.add_mutually_exclusive_group()
    colors.add_argument("--color-components", action="store_true",
                        help="main component light bluish grey (71), each detached "
                             "component its own colour")
    colors.add_argument("--color", type=_color_type, metavar="N", default=None,
                        help="LDraw colour code of every brick (default: the layout's own "
                             "colours when it has them, else 71)")
    p.add_argument("--bricklink", type=_suffix_type("a BrickLink wanted list", (".xml",)),
                   metavar="OUT.xml", help="write a BrickLink wanted list (XML upload)")
    p.add_argument("--rebrickable", type=_suffix_type("a Rebrickable parts list",
                                                      (".csv",)),
                   metavar="OUT.csv", help="write a Rebrickable parts CSV (Part,Color,Quantity)")


def _stored_colors(args, layout):
    """The layout file's own LDraw colour per brick (a coloured solve), or None."""
    from .colour.colored import read_layout_colors

    return read_layout_colors(args.layout, layout.n_bricks)


def _run_export(args) -> int:
    from .export import write_outputs
    from .export.bricklink import UnknownColourError

    if not (args.ldraw or args.bom or args.bricklink or args.rebrickable):
        raise UserError("nothing to export: give --ldraw OUT.ldr, --bom PARTS.csv, "
                        "--bricklink OUT.xml and/or --rebrickable OUT.csv")
    _check_outputs((args.ldraw, "--ldraw"), (args.bom, "--bom"),
                   (args.bricklink, "--bricklink"), (args.rebrickable, "--rebrickable"))
    layout = _load_checked_layout(args)
    stored = None
    if args.color is None and not args.color_components:
        stored = _stored_colors(args, layout)
    try:
        written = write_outputs(layout, ldraw=args.ldraw, bom=args.bom, color=args.color,
                                color_components=args.color_components, colors=stored,
                                bricklink=args.bricklink, rebrickable=args.rebrickable)
    except UnknownColourError as exc:
        raise UserError(str(exc)) from None
    for path in written:
        print(f"{path} written ({plural(layout.n_bricks, 'brick')})")
    return EXIT_OK


def _add_render(p: argparse.ArgumentParser) -> None:
    _add_layout_input(p)
    p.add_argument("--out", type=_PNG_PATH, metavar="MODEL.png",
                   help="the shaded model, detached components red")
    p.add_argument("--layers", metavar="DIR",
                   help="one picture per layer (DIR/layer_000.png, ...): its bricks over "
                        "the faded layer below")
    p.add_argument("--size", type=_size_type, default=None, metavar="WxH",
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


def _run_render(args) -> int:
    from .render import DEFAULT_SIZE, render_layers, render_model

    if not (args.out or args.layers):
        raise UserError("nothing to render: give --out MODEL.png and/or --layers DIR")
    _check_outputs((args.out, "--out"), folders=[(args.layers, "--layers")])
    layout = _load_checked_layout(args)
    if args.layers and Path(args.layers).is_dir():  # the pictures it will write, first
        _check_outputs(*[(Path(args.layers) / f"layer_{z:03d}.png", "--layers")
                         for z in sorted(set(layout.bricks[:, 2].tolist()))])
    size = args.size or DEFAULT_SIZE
    brick_rgb = None  # a coloured layout (JSON with 'colors') is drawn in its colours
    if Path(args.layout).suffix.lower() not in (".ldr", ".mpd"):
        stored = _stored_colors(args, layout)
        if stored is not None:
            from .colour.colored import colour_rgb_of_codes

            brick_rgb = colour_rgb_of_codes(stored)
    azimuth = -120.0 if args.azimuth is None else args.azimuth
    caption: bool | str = True
    if args.cut:  # section view (legocp.hollow.cut_open): shell grey, supports orange
        from .hollow import CUT_AZIMUTH, cut_open, layout_interior
        from .source import SourceError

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


def _add_analyze(p: argparse.ArgumentParser) -> None:
    _add_layout_input(p)
    _add_physics_options(p)
    p.add_argument("--json", action="store_true", help="print one JSON line on stdout")
    p.add_argument("--heatmap", type=_suffix_type("a heatmap", (".png", ".ldr", ".mpd")),
                   metavar="OUT.png|OUT.ldr",
                   help="write the bricks coloured by utilisation: a picture, or an LDraw "
                        "model (green to red by band, magenta out of equilibrium)")


def _run_analyze(args) -> int:
    from .physics import analyze
    from .physics.report import write_heatmap

    _check_outputs((args.heatmap, "--heatmap"))
    layout = _load_checked_layout(args)
    if layout.n_bricks == 0:
        raise UserError(f"{args.layout}: the layout has no bricks")
    report = analyze(layout, args.support, time_limit=args.physics_time)
    rec = report.record(layout.bricks)
    if args.heatmap:
        write_heatmap(layout, report, args.heatmap)
    if args.json:
        print(json.dumps({"layout": str(args.layout), "bricks": layout.n_bricks, **rec},
                         separators=(",", ":")))
    else:
        from .physics.report import describe

        print(f"{args.layout}: {plural(layout.n_bricks, 'brick')}")
        print("\n".join(describe(rec, limit=10)))
        if args.heatmap:
            print(f"heatmap written to {args.heatmap}")
    if report.stable is None:
        return EXIT_DISCONNECTED
    return EXIT_OK if report.stable else EXIT_DISCONNECTED


def _add_instructions(p: argparse.ArgumentParser) -> None:
    _add_layout_input(p)
    p.add_argument("--out", required=True, type=_suffix_type("a booklet", (".html",)),
                   metavar="BOOKLET.html", help="the booklet: one self-contained HTML file")
    p.add_argument("--title", default=None, help="title on the cover (default: the file name)")
    p.add_argument("--max-step-bricks", type=_int_at_least(1), default=20, metavar="N",
                   help="split a layer with more bricks into sub-steps (default: 20)")
    p.add_argument("--size", type=_size_type, default=(640, 480), metavar="WxH",
                   help="step picture size in pixels (default: 640x480)")
    p.add_argument("--color", type=_color_type, metavar="N", default=None,
                   help="LDraw colour of every brick (default: the layout's own colours "
                        "when it has them, else 71)")


def _run_instructions(args) -> int:
    from .instructions import write_booklet

    _check_outputs((args.out, "--out"))
    layout = _load_checked_layout(args)
    colors = args.color if args.color is not None else _stored_colors(args, layout)
    title = args.title or Path(args.layout).stem
    steps = write_booklet(args.out, layout, colors, title=title, size=args.size,
                          max_step_bricks=args.max_step_bricks)
    print(f"{args.out} written ({steps} steps, {layout.n_bricks} bricks)")
    return EXIT_OK


# ---------------------------------------------------------------------------------------
# prove, verify (unbuildability proofs and their certificates; see legocp.prove)

#: ``legocp verify``: the certificate does not check out.
EXIT_CERTIFICATE_INVALID = 1


def _add_prove(p: argparse.ArgumentParser) -> None:
    p.add_argument("input", help="voxel grid (.npy, .npz, .binvox) or mesh")
    p.add_argument("--layout", help="a layout of INPUT whose detached components are to be "
                   "explained (default: the OP warm start)")
    p.add_argument("--region", metavar="x0:x1,y0:y1,z0:z1",
                   help="also examine this box (half-open voxel ranges)")
    p.add_argument("--time-limit", type=_positive_float, default=60.0, metavar="S",
                   help="seconds for the proof search and, if nothing is proven, for "
                        "looking for a connected layout (default: 60)")
    p.add_argument("--out", required=True,
                   help="write the certificate here (only when unbuildable is proven)")
    p.add_argument("--layout-out", help="write a connected layout here when one is found")
    p.add_argument("--seed", type=int, default=0, help="random seed (default: 0)")
    p.add_argument("--up", choices=["x", "y", "z"], default=None,
                   help="up axis of the input file (default: z for numpy, y for binvox)")
    p.add_argument("--volume", type=_positive_float, default=0.7,
                   help="litres, for a mesh input (default: 0.7)")
    p.add_argument("--json", action="store_true", help="print one JSON line on stdout")
    p.add_argument("--quiet", action="store_true", help="no progress display")


def _run_prove(args) -> int:
    import os

    from .certificate import certificate_document, write_certificate
    from .graphs import components
    from .layout import LayoutError, LayoutFormatError, read_layout, validate_layout, \
        write_layout
    from .prove import parse_region, prove

    t0 = time.monotonic()
    _check_outputs((args.out, "--out"), (args.layout_out, "--layout-out"))
    src, voxels, record = _load_input_source(args.input, args.up, args.volume)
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
                    seed=args.seed, progress=progress)
    finally:
        progress.done()
    kinds = sorted({p.kind for p in res.proofs})
    summary = {"input": str(src), "voxels": int(voxels.sum()), "islands": res.islands,
               "component_lower_bound": res.component_bound, "proofs": len(res.proofs),
               "kinds": kinds, "prove_seconds": round(res.seconds, 4)}
    if res.unbuildable:
        # paths relative to the certificate's folder, where 'legocp verify' looks
        rel = os.path.relpath(os.path.abspath(src), os.path.dirname(os.path.abspath(args.out)))
        write_certificate(args.out, certificate_document(voxels, res, path=rel,
                                                         source={**record, "path": rel}))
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
        from .solve import WINDOW_SOLVERS, solve

        windows = "exact" if "exact" in WINDOW_SOLVERS else "none"
        progress = Progress("prove: looking for a connected layout",
                            enabled=False if args.quiet else None)
        try:
            r = solve(voxels, warm="op", windows=windows, seed=args.seed, time_limit=left,
                      progress=progress)
        finally:
            progress.done()
        if r.metrics["components"] == 1:
            found = r.layout
    if found is not None:
        validate_layout(voxels, found)
    if found is not None and components(found)[0] == 1:
        if args.layout_out:
            write_layout(args.layout_out, found, source=record,
                         solver={"name": "legocp prove"})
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


def _add_verify(p: argparse.ArgumentParser) -> None:
    p.add_argument("certificate", help="a certificate written by 'legocp prove'")
    p.add_argument("--voxels", help="the voxel grid it is about (default: the path the "
                   "certificate records)")
    p.add_argument("--up", choices=["x", "y", "z"], default=None,
                   help="up axis of the voxel file (default: z for numpy, y for binvox)")
    p.add_argument("--time-limit", type=_positive_float, default=60.0, metavar="S",
                   help="CP-SAT seconds per proof (default: 60)")
    p.add_argument("--no-exhaustive", action="store_true",
                   help="skip the second check by exhaustive enumeration on small regions")
    p.add_argument("--json", action="store_true", help="print the report as JSON")


def _run_verify(args) -> int:
    from .certificate import (CertificateError, certificate_voxels, read_certificate,
                              verify_certificate)

    try:
        doc = read_certificate(args.certificate)
    except CertificateError as exc:
        raise UserError(str(exc)) from None
    if args.voxels:
        src, voxels = _load_input(args.voxels, args.up)
    else:
        try:
            src, voxels = certificate_voxels(doc, args.certificate, up=args.up)
        except CertificateError as exc:
            raise UserError(str(exc)) from None
    rep = verify_certificate(doc, voxels, time_limit=args.time_limit,
                             exhaustive=not args.no_exhaustive)
    if args.json:
        print(json.dumps(rep, separators=(",", ":")))
    else:
        state = "valid" if rep["valid"] else f"INVALID ({rep.get('error', '')})"
        bound = rep.get("component_lower_bound")  # absent when the shape did not match
        print(f"{args.certificate} for {src}: {state}"
              + (f"; at least {plural(bound, 'component')}" if bound is not None else ""))
        for i, r in enumerate(rep["proofs"]):
            checks = ", ".join(f"{k} {'ok' if v else 'FAILED'}"
                               for k, v in r.get("checks", {}).items()) or r.get("error", "")
            print(f"  proof {i}: {r.get('kind')} {r.get('claim')}: "
                  f"{'ok' if r['ok'] else 'FAILED'} ({checks})")
    return EXIT_OK if rep["valid"] else EXIT_CERTIFICATE_INVALID


# ---------------------------------------------------------------------------------------
# bench (the paper's evaluation on BRICKS; see legocp.bench)


def _add_bench(p: argparse.ArgumentParser) -> None:
    from .bench.jobs import (DEFAULT_JOB_TIMEOUT, DEFAULT_METHODS, DEFAULT_RESOLUTIONS,
                             EXECUTORS, METHODS)

    p.epilog = ("One job per (model, resolution, method, run), run r with seed r, each in "
                "its own process; one JSON line per finished job in OUT/jobs.jsonl, so a "
                "rerun resumes. Then OUT/report.md, OUT/table{1..4}.csv, "
                "OUT/statistics.csv and OUT/figures/*.png. Exit 0 when every job finished "
                "or timed out, 1 when some failed, 2 on bad input.")
    p.add_argument("--data", required=True, metavar="DIR",
                   help="BRICKS arrays ({name}.ply_{resolution}_fill.npy and _out.npy), "
                        "or the folder holding ndarrays/")
    p.add_argument("--models", metavar="A,B", help="only these models (default: all)")
    p.add_argument("--resolutions", default=",".join(DEFAULT_RESOLUTIONS),
                   help=f"comma separated (default: {','.join(DEFAULT_RESOLUTIONS)})")
    p.add_argument("--runs", type=_int_at_least(1), default=10, help="runs per model and method; run r "
                   "uses seed r (default: 10)")
    p.add_argument("--methods", default=",".join(DEFAULT_METHODS),
                   help=f"comma separated, from {', '.join(METHODS)} "
                        f"(default: {','.join(DEFAULT_METHODS)})")
    p.add_argument("--time-limit", type=_positive_float, default=None, metavar="S",
                   help="window-search budget of each solve (default: legocp's, scaled "
                        "to the shape)")
    p.add_argument("--executor", choices=sorted(EXECUTORS), default="local",
                   help="local: child processes on this machine; dask: tasks on a "
                        "dask.distributed cluster (pip install 'legocp[cluster]') "
                        "(default: local)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="dask scheduler, e.g. "
                   "tcp://host:8786 (default with --executor dask: a LocalCluster)")
    p.add_argument("--jobs", type=_int_at_least(1), default=None, metavar="N",
                   help="jobs at a time: local processes or LocalCluster workers "
                        "(default: all cores)")
    p.add_argument("--job-timeout", type=_positive_float, default=DEFAULT_JOB_TIMEOUT,
                   metavar="S", help="kill a job after S seconds and record it as timed "
                   f"out; a rerun with a larger value retries it (default: "
                   f"{DEFAULT_JOB_TIMEOUT:g})")
    p.add_argument("--out", required=True, metavar="OUT", help="output folder")
    p.add_argument("--report-only", action="store_true",
                   help="run nothing: write the report from OUT/jobs.jsonl as it is")
    p.add_argument("--quiet", action="store_true", help="no progress display")


def _run_bench(args) -> int:
    import os

    from .bench import BenchError, make_jobs, run_sweep, write_report

    def names(text: str) -> list[str]:
        return [t.strip() for t in text.split(",") if t.strip()]

    if args.jobs is not None and args.jobs < 1:
        raise UserError(f"--jobs must be at least 1, got {args.jobs}")
    if args.scheduler and args.executor != "dask":
        raise UserError("--scheduler needs --executor dask")
    _check_outputs(folders=[(args.out, "--out")])
    n_jobs = args.jobs or os.cpu_count() or 1
    tty = sys.stderr.isatty()
    shown = [False]

    def progress(rec: dict, c: dict) -> None:
        if args.quiet:
            return
        done = c["ok"] + c["timeout"] + c["error"]
        line = (f"bench: {c['skipped'] + done}/{c['total']} done, {c['timeout']} timed out, "
                f"{c['error']} failed, {_clock(time.monotonic() - c['start'])} elapsed, "
                f"ETA {_clock(c['eta'])} | {rec['model']} {rec['resolution']} "
                f"{rec['method']} run {rec['run']}: " + (
                    f"{plural(rec['bricks'], 'brick')}, "
                    f"{plural(rec['components'], 'component')}, "
                    f"{rec['seconds']:.2f} s" if rec.get("status") == "ok"
                    else f"{rec.get('status')}: {rec.get('error', '')}"))
        shown[0] = True
        sys.stderr.write(f"\r\x1b[K{line}" if tty else line + "\n")
        sys.stderr.flush()

    t0 = time.monotonic()
    counts = None
    try:
        jobs = make_jobs(args.data, models=names(args.models) if args.models else None,
                         resolutions=names(args.resolutions), methods=names(args.methods),
                         runs=args.runs, time_limit=args.time_limit)
        if not args.report_only:
            counts = run_sweep(jobs, args.out, executor=args.executor, n_jobs=n_jobs,
                               scheduler=args.scheduler, job_timeout=args.job_timeout,
                               progress=progress)
    except BenchError as exc:
        raise UserError(str(exc)) from None
    finally:
        if shown[0] and tty:
            sys.stderr.write("\n")
    wall = time.monotonic() - t0
    meta = {"data": args.data, "time limit (window search)":
            f"{args.time_limit:g} s" if args.time_limit else "legocp's default "
            "(legocp.lns.auto_time_limit, scaled to the shape)",
            "runs per model and method": args.runs, "job timeout": f"{args.job_timeout:g} s"}
    if counts is not None:
        meta["this invocation"] = (
            f"{args.executor} executor, {n_jobs if not args.scheduler else args.scheduler} "
            f"at a time; {counts['todo']} jobs run ({counts['skipped']} already done) in "
            f"{_clock(wall)} wall time")
    try:
        write_report(args.out, jobs, meta)
    except OSError as exc:
        raise UserError(f"cannot write the report in {args.out}: {exc}") from None
    if counts is not None:
        print(f"{counts['ok']} jobs finished, {counts['timeout']} timed out, "
              f"{counts['error']} failed, {counts['skipped']} already done; "
              f"{_clock(wall)} wall time")
    print(f"report written to {Path(args.out) / 'report.md'}")
    return 1 if counts is not None and counts["error"] else EXIT_OK


def _clock(seconds: float) -> str:
    if seconds != seconds:  # NaN: nothing to estimate from yet
        return "not known yet"
    seconds = max(0, int(round(seconds)))
    h, rest = divmod(seconds, 3600)
    return f"{h}:{rest // 60:02d}:{rest % 60:02d}" if h else f"{rest // 60}:{rest % 60:02d}"


COMMANDS = {
    "solve": ("Turn a voxel grid (or mesh) into a brick layout.", _add_solve, _run_solve),
    "voxelize": ("Voxelize a mesh BRICKS-style (8 x 8 x 9.6 mm cells).", _add_voxelize,
                 _run_voxelize),
    "dataset": ("Build a BRICKS-style benchmark from a folder of meshes.", _add_dataset,
                _run_dataset),
    "export": ("Export a layout: LDraw model with build steps, parts list.", _add_export,
               _run_export),
    "render": ("Draw a layout: shaded model and per-layer instruction pictures.",
               _add_render, _run_render),
    "instructions": ("Write a building booklet: one offline HTML file, a step per layer.",
                     _add_instructions, _run_instructions),
    "analyze": ("Static stability of a layout: forces, failing joints, heatmap.",
                _add_analyze, _run_analyze),
    "prove": ("Prove a shape unbuildable (certificate) or find a connected layout.",
              _add_prove, _run_prove),
    "verify": ("Re-check an unbuildability certificate from scratch.", _add_verify,
               _run_verify),
    "bench": ("Reproduce the paper's evaluation on BRICKS: jobs, tables, statistics, plots.",
              _add_bench, _run_bench),
}


class _Parser(argparse.ArgumentParser):
    """argparse with its errors on one line, like every other legocp error (exit 2); the
    usage is one ``--help`` away. Subcommand parsers inherit the class."""

    def error(self, message: str):
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message} (see {self.prog} "
                                  f"--help)\n")


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The whole parser, or with ``command`` one whose only subcommand with its options is
    ``command`` (the others are listed, without options; "" for none): :func:`main` builds
    just what the command line names, so ``legocp --help`` imports nothing of legocp's
    stages and ``legocp solve`` nothing of ``bench``'s."""
    from . import __version__

    parser = _Parser(prog="legocp", description="Connected LEGO layouts of "
                                     "voxel shapes, with exact CP-SAT improvement and proofs.")
    parser.add_argument("--version", action="version", version=f"legocp {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    for name, (help_text, add, run) in COMMANDS.items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        if command is None or command == name:
            add(p)
        p.set_defaults(_run=run)
    return parser


def _named_command(argv: list[str]) -> str:
    """The subcommand ``argv`` names ("" if none): the first word that is not an option
    (the top-level options, -h and --version, take no value)."""
    word = next((a for a in argv if not a.startswith("-")), "")
    return word if word in COMMANDS else ""


def _sigterm(signum, frame):  # pragma: no cover - exercised by a subprocess test
    raise KeyboardInterrupt


def main(argv: list[str] | None = None) -> int:
    code = _main(sys.argv[1:] if argv is None else list(argv))
    cpsat = sys.modules.get("legocp.cpsat")
    if argv is None and cpsat is not None and cpsat.stopped_by_interrupt:
        # A process whose CP-SAT search was stopped by a signal sometimes aborted at exit,
        # in OR-Tools' static destructors ("terminate called without an active
        # exception", exit 134 instead of 130). Everything is written and flushed by now,
        # so a command-line run leaves without them.
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(code)
    return code


def _main(argv: list[str]) -> int:
    parser = build_parser(_named_command(argv))
    args = parser.parse_args(argv)
    # A terminated run ends like Ctrl-C: the best layout so far is returned and written.
    try:
        previous = signal.signal(signal.SIGTERM, _sigterm)
    except ValueError:  # not the main thread: leave signals alone
        previous = None
    from .outputs import OutputError  # standard library only: costs nothing at start-up

    try:
        return int(args._run(args))
    except (UserError, OutputError) as exc:  # OutputError: an output changed mid-run
        print(f"legocp {args.command}: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print(f"legocp {args.command}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:
        # The reader of stdout is gone: leave quietly with the shell's code for SIGPIPE,
        # and point stdout at /dev/null so that the flush at exit does not fail again.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_BROKEN_PIPE
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
