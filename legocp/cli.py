"""The ``legocp`` command line: argument parsing, exit codes and progress display.

Each subcommand is a pair of functions, ``_add_NAME(parser)`` and ``_run_NAME(args)``,
listed in :data:`COMMANDS`; the run function returns the exit code. Stages are called
through :mod:`legocp.solve` and friends; nothing here computes layouts itself.

Exit codes: 0 success (one connected component), 2 bad input, 3 more than one component,
4 unbuildable proven, 130 interrupted.
"""

from __future__ import annotations

import argparse
import json
import signal
import sys
import time
from pathlib import Path

__all__ = ["main", "COMMANDS", "EXIT_OK", "EXIT_BAD_INPUT", "EXIT_DISCONNECTED",
           "EXIT_UNBUILDABLE", "EXIT_INTERRUPTED", "Progress"]

EXIT_OK = 0
EXIT_BAD_INPUT = 2
EXIT_DISCONNECTED = 3
EXIT_UNBUILDABLE = 4
EXIT_INTERRUPTED = 130



class UserError(Exception):
    """Bad input: reported as one line on stderr, exit code 2, nothing written."""


class Progress:
    """A one-line progress display on stderr that appears only once work has taken more
    than ``delay`` seconds, and only on a terminal unless ``force``."""

    def __init__(self, label: str, delay: float = 1.0, enabled: bool | None = None):
        self.label = label
        self.start = time.monotonic()
        self.delay = delay
        self.enabled = sys.stderr.isatty() if enabled is None else enabled
        self._shown = False
        self._last = 0.0

    def __call__(self, message: str) -> None:
        now = time.monotonic()
        if not self.enabled or now - self.start < self.delay or now - self._last < 0.2:
            return
        self._last = now
        self._shown = True
        sys.stderr.write(f"\r\x1b[K{self.label}: {message} [{now - self.start:.1f} s]")
        sys.stderr.flush()

    def done(self) -> None:
        if self._shown:
            sys.stderr.write("\r\x1b[K")
            sys.stderr.flush()


# ---------------------------------------------------------------------------------------
# solve


def default_model() -> Path:
    """The bundled default model (see data/README.md)."""
    from . import DEFAULT_MODEL

    return DEFAULT_MODEL


def _add_solve(p: argparse.ArgumentParser) -> None:
    from .exact.whole import MAX_WHOLE_VOXELS
    from .solve import WARM_CHOICES, WINDOW_SOLVERS

    p.add_argument("input", nargs="?", help="voxel grid (.npy, .npz, .binvox) or mesh; "
                   "default: the bundled model")
    p.add_argument("--warm", choices=WARM_CHOICES, default="op",
                   help="warm start: op (outside-in priorities), random (the paper's "
                        "baseline), or none: one exact CP-SAT model of the whole shape, "
                        f"refused above {MAX_WHOLE_VOXELS} voxels without --force "
                        "(default: op)")
    p.add_argument("--windows", choices=sorted(WINDOW_SOLVERS), default="exact",
                   help="window re-solving after the warm start: exact (CP-SAT LNS), "
                        "heuristic (the paper's Algorithm 2) or none (default: exact)")
    p.add_argument("--time-limit", type=_positive_float, default=None, metavar="S",
                   help="seconds for the window search (default: scaled to the shape, "
                        "0.4 of Brickr's time; 60 for --warm none)")
    p.add_argument("--window-time", type=_positive_float, default=1.0, metavar="S",
                   help="CP-SAT's limit per window (default: 1)")
    p.add_argument("--max-windows", type=int, default=None, metavar="N",
                   help="stop after N windows")
    p.add_argument("--patience", type=int, default=None, metavar="K",
                   help="stop after K windows in a row without improvement")
    p.add_argument("--workers", type=int, default=1, metavar="N",
                   help="CP-SAT workers per solve; more than one is not deterministic "
                        "(default: 1)")
    p.add_argument("--force", action="store_true",
                   help="allow --warm none on shapes above its size limit")
    p.add_argument("--no-bounds", dest="bounds", action="store_false",
                   help="skip the lower bounds on bricks and components (and the proofs)")
    p.add_argument("--bound-time", type=float, default=0.0, metavar="S",
                   help="seconds for the per-layer CP-SAT brick bound; 0 (default): the "
                        "fast bound, no solver")
    p.add_argument("--prove-time", type=float, default=10.0, metavar="S",
                   help="seconds for proving detached components unavoidable, when any "
                        "remain (default: 10; 0 skips it)")
    p.add_argument("--greedy-share", type=_positive_float, default=0.5, metavar="F",
                   help="share of the time for greedy re-tiling windows before the exact "
                        "ones (default: 0.5)")
    p.add_argument("--schedule", choices=["full", "listing"], default="full",
                   help="Algorithm 1 merge schedule: all 11 sizes (full) or the listing's, "
                        "which stops at 2x4 partners (default: full)")
    p.add_argument("--seed", type=int, default=0, help="random seed (default: 0)")
    p.add_argument("--up", choices=["x", "y", "z"], default=None,
                   help="up axis of the input file (default: z for numpy, y for binvox)")
    p.add_argument("--volume", type=float, default=0.7,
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


def _load_input(path: str | None, up: str | None, volume: float = 0.7):
    from .mesh import MESH_SUFFIXES
    from .voxels import VoxelError, load_voxels

    src = Path(path) if path else default_model()
    if src.suffix.lower() in MESH_SUFFIXES:  # a mesh: voxelize it at `volume` litres first
        return src, _voxelize_mesh(src, volume, up=up or "z").solid
    try:
        return src, load_voxels(src, up=up)
    except VoxelError as exc:
        raise UserError(str(exc)) from None


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not value > 0:
        raise argparse.ArgumentTypeError(f"must be positive, got {text}")
    return value


def _run_solve(args) -> int:
    from .exact.whole import WholeModelTooLarge
    from .layout import write_layout
    from .solve import NoLayoutFound, solve
    from .voxels import VoxelError, load_voxels

    if args.out and Path(args.out).is_dir():
        raise UserError(f"--out {args.out} is a directory; give a file name")
    src, voxels = _load_input(args.input, args.up, args.volume)
    shell = None
    if args.shell:
        try:
            shell = load_voxels(args.shell)
        except VoxelError as exc:
            raise UserError(str(exc)) from None
        if shell.shape != voxels.shape:
            raise UserError(f"--shell grid {shell.shape} != input grid {voxels.shape}")
    progress = Progress("solve", enabled=False if args.quiet else None)
    try:
        result = solve(voxels, warm=args.warm, windows=args.windows, seed=args.seed,
                       surface=shell, schedule=args.schedule, progress=progress,
                       time_limit=args.time_limit, workers=args.workers, force=args.force,
                       window_time=args.window_time, max_windows=args.max_windows,
                       patience=args.patience, greedy_share=args.greedy_share,
                       bounds=args.bounds, prove_time=args.prove_time,
                       bound_time=args.bound_time)
    except (WholeModelTooLarge, NoLayoutFound) as exc:
        raise UserError(str(exc)) from None
    finally:
        progress.done()
    summary = {"input": str(src), **result.summary()}
    if args.out:
        try:
            write_layout(args.out, result.layout, metrics=result.metrics,
                         solver=result.solver_info, source={"path": str(src)})
        except OSError as exc:
            raise UserError(f"cannot write {args.out}: {exc.strerror or exc}") from None
    if args.ldraw or args.render:  # shortcuts for 'legocp export' and 'legocp render'
        from .export import write_outputs

        for path in write_outputs(result.layout, ldraw=args.ldraw, render=args.render):
            if not args.quiet:
                print(f"legocp solve: {path} written", file=sys.stderr)
    if args.json:
        print(json.dumps(summary, separators=(",", ":")))
    else:
        print(result.human_summary(str(src)))
        if args.out:
            print(f"layout written to {args.out}")
    if result.interrupted:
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
    p.add_argument("--volume", type=float, required=True,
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
              f"rotated {-vox.angle:.2f} deg about z")
        for r in vox.repairs:
            print(f"  repair: {r}")
        print("  " + ", ".join(f"{k} {v}" for k, v in stats.items()))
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

    def progress(message: str) -> None:
        print(message, file=sys.stderr, flush=True)

    try:
        res = build_dataset(args.mesh_dir, args.out_dir, volumes, jobs=args.jobs,
                            orient=args.orient, up=args.up, allow_open=args.allow_open,
                            progress=progress)
    except MeshError as exc:
        raise UserError(str(exc)) from None
    print(f"{res['done']} voxelizations made, {res['skipped']} already there, "
          f"{len(res['failed'])} meshes failed; table in {res['csv']}")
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
                        help="LDraw colour code of every brick (default: 71)")


def _run_export(args) -> int:
    from .export import write_outputs

    if not (args.ldraw or args.bom):
        raise UserError("nothing to export: give --ldraw OUT.ldr and/or --bom PARTS.csv")
    layout = _load_checked_layout(args)
    for path in write_outputs(layout, ldraw=args.ldraw, bom=args.bom, color=args.color,
                              color_components=args.color_components):
        print(f"{path} written ({layout.n_bricks} bricks)")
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
    p.add_argument("--azimuth", type=float, default=-120.0,
                   help="view direction about the vertical, degrees (default: -120)")
    p.add_argument("--elevation", type=float, default=None,
                   help="view elevation, degrees (default: 30 for the model, 55 for layers)")


def _run_render(args) -> int:
    from .render import DEFAULT_SIZE, render_layers, render_model

    if not (args.out or args.layers):
        raise UserError("nothing to render: give --out MODEL.png and/or --layers DIR")
    if args.layers and Path(args.layers).exists() and not Path(args.layers).is_dir():
        raise UserError(f"--layers {args.layers}: exists and is not a folder")
    layout = _load_checked_layout(args)
    size = args.size or DEFAULT_SIZE
    if args.out:
        render_model(layout, args.out, size=size, azimuth=args.azimuth,
                     elevation=30.0 if args.elevation is None else args.elevation)
        print(f"{args.out} written ({size[0]}x{size[1]})")
    if args.layers:
        paths = render_layers(layout, args.layers, size=size, azimuth=args.azimuth,
                              elevation=55.0 if args.elevation is None else args.elevation)
        print(f"{len(paths)} layer pictures written to {args.layers}")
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
    p.add_argument("--volume", type=float, default=0.7,
                   help="litres, for a mesh input (default: 0.7)")
    p.add_argument("--json", action="store_true", help="print one JSON line on stdout")
    p.add_argument("--quiet", action="store_true", help="no progress display")


def _run_prove(args) -> int:
    from .certificate import certificate_document, write_certificate
    from .graphs import components
    from .layout import LayoutError, LayoutFormatError, read_layout, validate_layout, \
        write_layout
    from .prove import parse_region, prove

    t0 = time.monotonic()
    for opt in (args.out, args.layout_out):
        if opt and Path(opt).is_dir():
            raise UserError(f"{opt} is a directory; give a file name")
    src, voxels = _load_input(args.input, args.up, args.volume)
    layout = None
    if args.layout:
        try:
            layout, _ = read_layout(args.layout)
            validate_layout(voxels, layout)
        except (LayoutFormatError, LayoutError) as exc:
            raise UserError(f"--layout {args.layout}: {exc}") from None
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
        write_certificate(args.out, certificate_document(voxels, res, path=str(src)))
        summary.update(result="unbuildable", certificate=args.out)
        if args.json:
            print(json.dumps(summary, separators=(",", ":")))
        else:
            print(f"{src}: unbuildable: every layout has at least {res.component_bound} "
                  f"components ({len(res.proofs)} proofs: {', '.join(kinds)}); "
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
            write_layout(args.layout_out, found, source={"path": str(src)},
                         solver={"name": "legocp prove"})
        summary.update(result="connected", bricks=found.n_bricks)
        if args.json:
            print(json.dumps(summary, separators=(",", ":")))
        else:
            print(f"{src}: buildable: a connected layout of {found.n_bricks} bricks"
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
    from .certificate import CertificateError, read_certificate, verify_certificate

    try:
        doc = read_certificate(args.certificate)
    except CertificateError as exc:
        raise UserError(str(exc)) from None
    path = args.voxels or doc["shape"].get("path")
    if not path:
        raise UserError("the certificate records no voxel file; give --voxels FILE")
    src, voxels = _load_input(path, args.up)
    rep = verify_certificate(doc, voxels, time_limit=args.time_limit,
                             exhaustive=not args.no_exhaustive)
    if args.json:
        print(json.dumps(rep, separators=(",", ":")))
    else:
        state = "valid" if rep["valid"] else f"INVALID ({rep.get('error', '')})"
        print(f"{args.certificate} for {src}: {state}; at least "
              f"{rep.get('component_lower_bound', '?')} components")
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
    p.add_argument("--runs", type=int, default=10, help="runs per model and method; run r "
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
    p.add_argument("--jobs", type=int, default=None, metavar="N",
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
    if Path(args.out).exists() and not Path(args.out).is_dir():
        raise UserError(f"--out {args.out} exists and is not a folder")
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
                    f"{rec['bricks']} bricks, {rec['components']} components, "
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
        return "?"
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
    "prove": ("Prove a shape unbuildable (certificate) or find a connected layout.",
              _add_prove, _run_prove),
    "verify": ("Re-check an unbuildability certificate from scratch.", _add_verify,
               _run_verify),
    "bench": ("Reproduce the paper's evaluation on BRICKS: jobs, tables, statistics, plots.",
              _add_bench, _run_bench),
}


def build_parser() -> argparse.ArgumentParser:
    from . import __version__

    parser = argparse.ArgumentParser(prog="legocp", description="Connected LEGO layouts of "
                                     "voxel shapes, with exact CP-SAT improvement and proofs.")
    parser.add_argument("--version", action="version", version=f"legocp {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    for name, (help_text, add, run) in COMMANDS.items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        add(p)
        p.set_defaults(_run=run)
    return parser


def _sigterm(signum, frame):  # pragma: no cover - exercised by a subprocess test
    raise KeyboardInterrupt


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    # A terminated run ends like Ctrl-C: the best layout so far is returned and written.
    try:
        previous = signal.signal(signal.SIGTERM, _sigterm)
    except ValueError:  # not the main thread: leave signals alone
        previous = None
    try:
        return int(args._run(args))
    except UserError as exc:
        print(f"legocp {args.command}: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print(f"legocp {args.command}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
