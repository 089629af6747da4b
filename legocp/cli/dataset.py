"""``legocp dataset``: build a BRICKS-style benchmark from a folder of meshes."""

from __future__ import annotations

import argparse
import sys

from ..text import plural
from .common import EXIT_BAD_INPUT, EXIT_OK, UserError, check_outputs
from .options import add_mesh_options


def add(p: argparse.ArgumentParser) -> None:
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
    add_mesh_options(b)


def run(args) -> int:
    from ..dataset import build_dataset, parse_volumes
    from ..mesh import MeshError

    try:
        volumes = parse_volumes(args.volumes)
    except ValueError as exc:
        raise UserError(str(exc)) from None
    if args.jobs < 1:
        raise UserError(f"--jobs must be at least 1, got {args.jobs}")
    check_outputs(folders=[(args.out_dir, "output folder")])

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
