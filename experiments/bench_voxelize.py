"""Benchmark of the mesh voxelizer (legocp.mesh).

For every fitted BRICKS low mesh (``$LEGOCP_BRICKS_DIR/meshes_fitted_low``, default
``../shared/data/bricks``): the orientation angle our KDE finds (the meshes were already
turned by the authors' KDE, so it should be near 0 or 90 degrees), and the time to voxelize
at 0.7, 7 and 70 litres with orientation off, with a check against the published arrays.
For every mesh of ``../shared/data/meshes``: the time at 0.7 and 7 litres with orientation
on (y-up files turned z-up; open meshes with ``allow_open``).

Times are wall-clock seconds of :func:`legocp.mesh.mesh_to_voxels` on an already loaded
mesh (repair, orientation, scaling, subdivision, rounding, filling), best of ``--repeat``
runs; ``load_s`` is the file load. One process, one mesh at a time.

Writes ``experiments/results/bench_voxelize.csv`` and prints a table::

    python experiments/bench_voxelize.py            # everything (70 L takes a while)
    python experiments/bench_voxelize.py --quick    # no 70-litre runs
"""

from __future__ import annotations

import csv
import os
import sys
import time
from pathlib import Path

import numpy as np
from common import parser

from legocp import mesh as M

HERE = Path(__file__).resolve().parent
SHARED = HERE.parent.parent / "shared" / "data"
LEVELS = {0.7: "low", 7.0: "medium", 70.0: "high"}
# up axis of the shared meshes (their SOURCES.md): nearly all are Y-up OBJ files
Z_UP = {"plane", "sword", "cube", "sphere"}
COLUMNS = ["set", "mesh", "faces", "litres", "orient", "angle_deg", "grid", "voxels",
           "outside", "load_s", "voxelize_s", "matches_bricks", "note"]


def _time(fn, repeat: int):
    best, out = float("inf"), None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t)
    return best, out


def bench_fitted(bricks: Path, volumes, repeat: int, log) -> list[dict]:
    rows = []
    for path in sorted((bricks / "meshes_fitted_low").glob("*.ply_low.ply")):
        name = path.name[: -len(".ply_low.ply")]
        load_s, mesh = _time(lambda: M.load_mesh(path), 1)
        angle = M.orientation_angle(mesh)
        for litres in volumes:
            t, vox = _time(lambda: M.mesh_to_voxels(mesh, litres * M.LITRE, orient=False,
                                                    name=name), repeat)
            stem = bricks / "ndarrays" / f"{name}.ply_{LEVELS.get(litres, '')}"
            match = ""
            if litres in LEVELS and Path(f"{stem}_fill.npy").is_file():
                ref_f, ref_o = np.load(f"{stem}_fill.npy"), np.load(f"{stem}_out.npy")
                match = bool(ref_f.shape == vox.solid.shape and (ref_f == vox.solid).all()
                             and ref_o.shape == vox.shell.shape and (ref_o == vox.shell).all())
            rows.append(_row("bricks", name, mesh, litres, False, angle, vox, load_s, t,
                             match, ""))
            log(rows[-1])
    return rows


def bench_shared(folder: Path, volumes, repeat: int, log) -> list[dict]:
    rows = []
    for path in sorted(folder.glob("*.obj")):
        name = path.stem
        load_s, mesh = _time(lambda: M.load_mesh(path), 1)
        up = "z" if name in Z_UP else "y"
        for litres in volumes:
            try:
                t, vox = _time(lambda: M.mesh_to_voxels(mesh, litres * M.LITRE, up=up,
                                                        allow_open=True, name=name), repeat)
            except M.MeshError as exc:
                rows.append({"set": "shared", "mesh": name, "litres": litres, "note": str(exc)})
                log(rows[-1])
                continue
            note = f"up {up}" + ("; " + "; ".join(vox.repairs) if vox.repairs else "")
            rows.append(_row("shared", name, mesh, litres, True, vox.angle, vox, load_s, t,
                             "", note))
            log(rows[-1])
    return rows


def _row(kind, name, mesh, litres, orient, angle, vox, load_s, t, match, note) -> dict:
    return {"set": kind, "mesh": name, "faces": len(mesh.faces), "litres": litres,
            "orient": orient, "angle_deg": round(float(angle), 2),
            "grid": "x".join(str(s) for s in vox.solid.shape),
            "voxels": int(vox.solid.sum()), "outside": int(vox.shell.sum()),
            "load_s": round(load_s, 3), "voxelize_s": round(t, 3),
            "matches_bricks": match, "note": note}


def print_table(rows: list[dict]) -> None:
    """Times per mesh (rows) and volume (columns), then the angles."""
    for kind, title in (("bricks", "fitted BRICKS low meshes, --no-orient"),
                        ("shared", "shared meshes, orientation on")):
        sub = [r for r in rows if r["set"] == kind]
        if not sub:
            continue
        vols = sorted({r["litres"] for r in sub})
        print(f"\n{title}: voxelize seconds (voxels)")
        head = f"{'mesh':24s} {'faces':>7s} {'angle':>6s} " + " ".join(
            f"{v:>15g} L" for v in vols) + ("  exact" if kind == "bricks" else "")
        print(head)
        for name in dict.fromkeys(r["mesh"] for r in sub):
            rs = {r["litres"]: r for r in sub if r["mesh"] == name}
            first = next(iter(rs.values()))
            cells = " ".join(
                f"{rs[v]['voxelize_s']:7.2f} ({rs[v]['voxels']:>6d})" if "voxels" in rs.get(v, {})
                else f"{'-':>17s}" for v in vols)
            exact = ""
            if kind == "bricks":
                exact = "  " + ("yes" if all(r["matches_bricks"] is True for r in rs.values())
                                else "NO")
            print(f"{name:24s} {first.get('faces', 0):7d} {first.get('angle_deg', 0):6.2f} "
                  f"{cells}{exact}")
        for v in vols:
            ts = [r["voxelize_s"] for r in sub if r["litres"] == v and "voxelize_s" in r]
            if ts:
                print(f"  {v:g} L: median {np.median(ts):.2f} s, max {max(ts):.2f} s "
                      f"over {len(ts)} meshes")
        if kind == "bricks":
            ang = np.array([r["angle_deg"] for r in sub if r["litres"] == vols[0]])
            dev = np.minimum(ang, 90 - ang)
            print(f"  orientation: distance to 0 mod 90 degrees: median {np.median(dev):.2f},"
                  f" max {dev.max():.2f}")


def main(argv=None) -> int:
    p = parser(__doc__, data=False)
    p.add_argument("--bricks-dir", default=os.environ.get("LEGOCP_BRICKS_DIR",
                                                          str(SHARED / "bricks")))
    p.add_argument("--meshes-dir", default=str(SHARED / "meshes"))
    p.add_argument("--quick", action="store_true", help="skip the 70-litre runs")
    p.add_argument("--repeat", type=int, default=1, help="runs per case, best kept")
    p.add_argument("--out", default=str(HERE / "results" / "bench_voxelize.csv"))
    args = p.parse_args(argv)

    def log(row):
        print(f"{row['set']:6s} {row['mesh']:24s} {row['litres']:5g} L  "
              f"{row.get('voxelize_s', '-')} s  {row.get('note', '')}", file=sys.stderr,
              flush=True)

    fitted_vols = [0.7, 7.0] if args.quick else [0.7, 7.0, 70.0]
    rows = []
    bricks = Path(args.bricks_dir)
    if (bricks / "meshes_fitted_low").is_dir():
        rows += bench_fitted(bricks, fitted_vols, args.repeat, log)
    else:
        print(f"no fitted meshes under {bricks}; skipped", file=sys.stderr)
    if Path(args.meshes_dir).is_dir():
        rows += bench_shared(Path(args.meshes_dir), [0.7, 7.0], args.repeat, log)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    with open(out, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=COLUMNS)
        w.writeheader()
        w.writerows(rows)
    print_table(rows)
    print(f"\n{len(rows)} rows written to {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
