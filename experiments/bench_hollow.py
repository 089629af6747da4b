"""Hollow models (``legocp solve --hollow K``) on BRICKS, next to the solid layouts.

Usage::

    python experiments/bench_hollow.py [--data DIR] [--models A,B] [--resolutions low,medium]
        [--ks 1,2,3] [--warm pruned|solid|shell|best] [--stable] [--physics-time S]
        [--seed N] [--out CSV] [--pictures DIR]
    python experiments/bench_hollow.py --summarize CSV [CSV ...]

For each model, resolution and K: voxels kept (shell + supports), bricks, components,
stable or not and the worst joint utilisation (the force analysis of :mod:`legocp.physics`
on a table, as every solve runs it: None when undecided in its time), the solve's
in-process time (``seconds``, without the analysis and bounds; ``wall``: the call with
them), and the bricks saved against the default solid solve of the same model and seed
(``legocp solve``, same budget rule).
Brickr's hollow figures quoted in issue 11 are printed beside ours where the issue gives
them; there is no Brickr hollow harness in this repository, so they are quoted, not
re-measured.
"""

from __future__ import annotations

import argparse
import csv
import sys
import time
from pathlib import Path

from common import default_data, load, model_names

from legocp.hollow import solve_hollow
from legocp.layout import validate_layout
from legocp.shell import hollow
from legocp.solve import solve

# Brickr's hollow mode as issue 11 quotes it: (model, resolution, K) -> (bricks, components)
BRICKR = {
    ("kitten", "medium", 1): (1479, 28), ("armadillo", "medium", 1): (2148, 1),
    ("kitten", "medium", 2): (1742, 1), ("armadillo", "medium", 2): (2402, 1),
    ("kitten", "low", 2): (347, 1), ("armadillo", "low", 2): (450, 1),
}

FIELDS = ("model", "resolution", "k", "voxels", "shell", "supports", "kept", "bricks",
          "components", "stable", "max_util", "seconds", "wall", "solid_bricks",
          "solid_components", "solid_seconds", "saved", "ratio", "brickr_bricks",
          "brickr_components")


def summarize(paths) -> None:
    """Print the per resolution and K tables (markdown) of the CSV files ``paths``."""
    import statistics as st

    for path in paths:
        rows = list(csv.DictReader(open(path)))
        print(f"{path}\n")
        print("| res | K | models | 1 component | stable yes/no/undecided | kept / solid "
              "voxels | bricks | solid bricks | hollow / solid (min-max) | s | solid s |")
        print("|---|---|---|---|---|---|---|---|---|---|---|")
        for res in ("low", "medium", "high"):
            for k in ("1", "2", "3"):
                g = [r for r in rows if r["resolution"] == res and r["k"] == k]
                if not g:
                    continue
                ratio = [float(r["ratio"]) for r in g]
                stab = [r["stable"] for r in g]
                yes, no = stab.count("True"), stab.count("False")
                print(f"| {res} | {k} | {len(g)} | {sum(r['components'] == '1' for r in g)} | "
                      f"{yes}/{no}/{len(g) - yes - no} | "
                      f"{st.mean(int(r['kept']) / int(r['voxels']) for r in g):.3f} | "
                      f"{st.mean(int(r['bricks']) for r in g):.1f} | "
                      f"{st.mean(int(r['solid_bricks']) for r in g):.1f} | "
                      f"{st.mean(ratio):.3f} ({min(ratio):.3f}-{max(ratio):.3f}) | "
                      f"{st.mean(float(r['seconds']) for r in g):.3f} | "
                      f"{st.mean(float(r['solid_seconds']) for r in g):.3f} |")
        print()
        for r in rows:
            if r["brickr_bricks"]:
                print(f"* {r['model']} {r['resolution']} K={r['k']}: {r['bricks']} bricks, "
                      f"{r['components']} component(s), {r['seconds']} s; Brickr (issue 11) "
                      f"{r['brickr_bricks']} bricks, {r['brickr_components']} component(s): "
                      f"ratio {int(r['bricks']) / int(r['brickr_bricks']):.3f}")
        print()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--data", type=Path, default=default_data())
    ap.add_argument("--models", default="")
    ap.add_argument("--resolutions", default="low,medium")
    ap.add_argument("--ks", default="1,2,3")
    ap.add_argument("--warm", default="pruned")
    ap.add_argument("--stable", action="store_true")
    ap.add_argument("--physics-time", type=float, default=None,
                    help="seconds per stability analysis (default: as solve_hollow)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, default=None)
    ap.add_argument("--summarize", nargs="+", type=Path, metavar="CSV",
                    help="only print the tables of these result files")
    ap.add_argument("--pictures", type=Path, default=None,
                    help="folder for cut-open pictures (supports orange) of every run")
    args = ap.parse_args(argv)
    if args.summarize:
        summarize(args.summarize)
        return 0
    rows = []
    print(" | ".join(FIELDS))
    for res in args.resolutions.split(","):
        for name in model_names(args.data, args.models):
            short = name.removesuffix(".ply")
            vox, _ = load(args.data, name, res)
            vox = vox.astype(bool)
            t = time.perf_counter()
            sol = solve(vox, windows="exact", seed=args.seed, bounds=False)
            solid_s = time.perf_counter() - t
            for k in (int(s) for s in args.ks.split(",")):
                t = time.perf_counter()
                r = solve_hollow(vox, k, seed=args.seed, warm_mode=args.warm,
                                 stable=args.stable, bounds=False,
                                 physics_time=args.physics_time)
                secs = time.perf_counter() - t
                validate_layout(vox, r.layout, optional=hollow(vox, k)[1])
                h = r.metrics["hollow"]
                brickr = BRICKR.get((short, res, k), (None, None))
                row = dict(model=short, resolution=res, k=k, voxels=int(vox.sum()),
                           shell=h["shell_voxels"], supports=h["support_voxels"],
                           kept=h["built_voxels"], bricks=r.metrics["bricks"],
                           components=r.metrics["components"], stable=h["stable"],
                           max_util=h["max_utilisation"], seconds=round(r.seconds, 3),
                           wall=round(secs, 3),
                           solid_bricks=sol.metrics["bricks"],
                           solid_components=sol.metrics["components"],
                           solid_seconds=round(sol.seconds, 3),
                           saved=sol.metrics["bricks"] - r.metrics["bricks"],
                           ratio=round(r.metrics["bricks"] / sol.metrics["bricks"], 3),
                           brickr_bricks=brickr[0], brickr_components=brickr[1])
                rows.append(row)
                if args.pictures:
                    from legocp.hollow import cut_open
                    from legocp.render import render_model

                    args.pictures.mkdir(parents=True, exist_ok=True)
                    half, rgb = cut_open(r.layout, hollow(vox, k)[1])
                    render_model(half, args.pictures / f"{short}_{res}_k{k}_cut.png",
                                 brick_rgb=rgb, size=(800, 600), azimuth=60.0,
                                 caption=f"{short} {res} K={k} cut open: {r.metrics['bricks']}"
                                         f" bricks, supports orange")
                print(" | ".join(str(row[f]) for f in FIELDS), flush=True)
    if args.out:
        with open(args.out, "w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=FIELDS)
            w.writeheader()
            w.writerows(rows)
    return 0


if __name__ == "__main__":
    sys.exit(main())
