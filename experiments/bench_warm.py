"""Warm starts on every BRICKS model: the paper's Table 1, measured here.

Usage::

    python experiments/bench_warm.py [--data DIR] [--resolutions low,medium,high]
        [--methods op,random] [--seeds 1,2,3] [--schedule full|listing] [--out CSV]

DIR defaults to ``$LEGOCP_BRICKS_DIR`` or ``../shared/data/bricks``. Time is the warm
start alone (the paper's "time"); metrics are computed afterwards with the BRICKS shell
(``*_out.npy``) as the surface. Prints per-resolution averages in the layout of Table 1
with the paper's numbers beside ours, the peak resident memory, and writes one CSV row per
run.
"""

from __future__ import annotations

import csv
import resource
import sys
import time
from pathlib import Path

import numpy as np
from common import load, model_names, parser

from legocp.layout import validate_layout
from legocp.metrics import layout_metrics
from legocp.warm import WARM_STARTS

# The paper's Table 1 (33 models; this copy of BRICKS has 25 of them).
PAPER = {
    ("low", "random"): (0.45, 542.6, 531.8, 4.1, 3.5, 2.96, 3.53, 25.7),
    ("low", "op"): (0.39, 446.6, 441.1, 1.7, 1.3, 2.69, 3.09, 62.8),
    ("medium", "random"): (4.76, 4039.2, 3983.1, 6.6, 4.2, 3.61, 3.63, 13.3),
    ("medium", "op"): (4.08, 2982.0, 2957.9, 1.9, 1.4, 3.69, 3.47, 61.9),
    ("high", "random"): (141.6, 34335.5, 33853.0, 12.3, 9.3, 4.11, 3.88, 3.0),
    ("high", "op"): (114.8, 25023.8, 24925.8, 1.6, 1.3, 4.74, 4.74, 66.0),
}
COLUMNS = ("time s", "avg bricks", "best bricks", "avg CC", "best CC", "avg SNC", "best SNC",
           "% single")


def table(rows: list[dict], resolutions, methods) -> str:
    out = [f"{'res':7} {'method':7} " + " ".join(f"{c:>18}" for c in COLUMNS)]
    for res in resolutions:
        for method in methods:
            runs = [r for r in rows if r["resolution"] == res and r["method"] == method]
            if not runs:
                continue
            by_model: dict[str, list[dict]] = {}
            for r in runs:
                by_model.setdefault(r["model"], []).append(r)
            best = [min(rs, key=lambda r: (r["components"], r["bricks"])) for rs in by_model.values()]
            ours = (np.mean([r["seconds"] for r in runs]), np.mean([r["bricks"] for r in runs]),
                    np.mean([b["bricks"] for b in best]), np.mean([r["components"] for r in runs]),
                    np.mean([b["components"] for b in best]), np.mean([r["snc"] for r in runs]),
                    np.mean([b["snc"] for b in best]),
                    100 * np.mean([r["components"] == 1 for r in runs]))
            paper = PAPER.get((res, method))
            cells = []
            for i, v in enumerate(ours):
                p = f"{paper[i]:g}" if paper else "-"
                fmt = f"{v:.3f}" if i == 0 else f"{v:.1f}" if i in (1, 2, 7) else f"{v:.2f}"
                cells.append(f"{fmt + ' (' + p + ')':>18}")
            out.append(f"{res:7} {method:7} " + " ".join(cells))
    out.append("cells: ours (paper's Table 1); paper averages 33 models, ours the "
               f"{len({r['model'] for r in rows})} models of this BRICKS copy")
    return "\n".join(out)


def main(argv=None) -> int:
    ap = parser(__doc__, resolutions="low,medium,high", seeds="1,2,3", models="",
                out=Path("experiments/results/warm.csv"))
    ap.add_argument("--methods", default="op,random")
    ap.add_argument("--schedule", default="full")
    args = ap.parse_args(argv)
    resolutions = args.resolutions.split(",")
    methods = args.methods.split(",")
    seeds = [int(s) for s in args.seeds.split(",")]
    names = model_names(args.data, args.models)
    # Compile the merge kernel before timing anything.
    WARM_STARTS["op"](np.ones((2, 2, 2), bool), seed=0)
    rows = []
    args.out.parent.mkdir(parents=True, exist_ok=True)
    with open(args.out, "w", newline="") as fh:
        writer = None
        for res in resolutions:
            for name in names:
                vox, shell = load(args.data, name, res)
                for method in methods:
                    for seed in seeds:
                        t0 = time.perf_counter()
                        lay = WARM_STARTS[method](vox, seed=seed, schedule=args.schedule)
                        dt = time.perf_counter() - t0
                        validate_layout(vox, lay)
                        m = layout_metrics(vox, lay, surface=shell, seed=seed)
                        row = {"model": name, "resolution": res, "method": method,
                               "seed": seed, "voxels": m["voxels"], "bricks": m["bricks"],
                               "components": m["components"], "snc": m["snc"],
                               "seconds": dt, "secondary_bricks_per_component":
                               m["secondary"]["bricks_per_component"],
                               "secondary_voxels_per_component":
                               m["secondary"]["voxels_per_component"],
                               "secondary_on_surface": m["secondary"]["on_surface_share"]}
                        rows.append(row)
                        if writer is None:
                            writer = csv.DictWriter(fh, fieldnames=list(row))
                            writer.writeheader()
                        writer.writerow(row)
                        fh.flush()
                print(f"{res} {name}: " + ", ".join(
                    f"{r['method']} {r['bricks']}/{r['components']}" for r in rows[-len(methods) * len(seeds):]),
                    file=sys.stderr)
    print(table(rows, resolutions, methods))
    print(f"peak resident memory: {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f} MiB")
    print(f"rows written to {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
