"""``legocp voxelize``: voxelize a mesh BRICKS-style (8 x 8 x 9.6 mm cells)."""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from .common import EXIT_OK, Progress, UserError, check_outputs, print_json
from .options import add_json, add_mesh_options, positive_float


def add(p: argparse.ArgumentParser) -> None:
    p.add_argument("mesh", help="triangle mesh (.obj, .ply, .stl, .off)")
    p.add_argument("--volume", type=positive_float, required=True,
                   help="target volume in litres (BRICKS: 0.7, 7, 70)")
    add_mesh_options(p)
    p.add_argument("--out", required=True, help="solid voxels (.npy, BRICKS *_fill.npy)")
    p.add_argument("--shell", help="also write the surface voxels (.npy, BRICKS *_out.npy)")
    add_json(p)


def _voxelize_mesh(path, litres: float, orient: bool = True, up: str = "z",
                   allow_open: bool = False):
    """legocp.mesh.mesh_to_voxels with MeshError turned into UserError."""
    from ..mesh import LITRE, MeshError, mesh_to_voxels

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


def run(args) -> int:
    from ..dataset import save_npy_atomic

    t0 = time.monotonic()
    check_outputs((args.out, "--out"), (args.shell, "--shell"), inputs=[(args.mesh, None)])
    vox = _voxelize_mesh(args.mesh, args.volume, args.orient, args.up, args.allow_open)
    save_npy_atomic(args.out, vox.solid)
    if args.shell:
        save_npy_atomic(args.shell, vox.shell)
    stats = vox.stats()
    info = {"mesh": args.mesh, "volume_l": args.volume, "shape": list(vox.solid.shape),
            "angle": round(vox.angle, 4), **stats, "method": vox.method,
            "repairs": vox.repairs, "seconds": round(time.monotonic() - t0, 3)}
    if args.json:
        print_json(info)
    else:
        x, y, z = vox.solid.shape
        print(f"{args.mesh}: {args.volume:g} L, grid {x} x {y} x {z}, "
              f"rotated {0.0 - vox.angle:.2f} deg about z")  # 0.0 -: no "-0.00"
        for r in vox.repairs:
            print(f"  repair: {r}")
        from ..mesh import describe_stats

        for line in describe_stats(stats):  # each count says what it counts
            print(f"  {line}")
        print(f"solid written to {args.out}" + (f", shell to {args.shell}" if args.shell else ""))
    return EXIT_OK
