"""Proofs and lower bounds on the BRICKS models: how far from optimal are OP and Brickr?

Usage::

    python experiments/bench_prove.py [--data DIR] [--resolutions low,medium,high]
        [--models a,b] [--time-limit S] [--bound-region-time S] [--bound-time S]
        [--fast-bound] [--lns S] [--out CSV]

DIR defaults to ``$LEGOCP_BRICKS_DIR`` or ``../shared/data/bricks``. Per model and
resolution: the 6-connected islands, the OP layout's components
(``op_warm_start(voxels, seed=1, surface=shell)``), how many of its secondary components
``legocp.prove`` explains and how many extra components it proves unavoidable (the
component lower bound minus the islands), the prover's time, and the brick lower bound
(CP-SAT per layer region, ``--bound-region-time`` seconds each, the dual-ascent bound where
CP-SAT is not run or not optimal) with OP's gap to it. Per resolution: the averages, and
the gap of Brickr's published averages (448.7 / 3,263.0 / 27,955.1 bricks) to our average
bound (Brickr averages 33 models, this copy of BRICKS has 25). With ``--lns S`` the exact
window search (``legocp.solve``, ``--windows exact``) also runs for S seconds from the OP
layout, and the prover explains the components it leaves.
"""

from __future__ import annotations

import csv
import sys
import time
from pathlib import Path

import numpy as np
from common import parser

from legocp.bounds import brick_lower_bound
from legocp.graphs import components
from legocp.prove import prove
from legocp.warm import op_warm_start

BRICKR = {"low": 448.7, "medium": 3263.0, "high": 27955.1}


def models(data: Path) -> list[str]:
    return sorted(p.name.split(".ply_")[0] for p in (data / "ndarrays").glob("*.ply_low_fill.npy"))


def run_one(data: Path, name: str, res: str, args) -> dict:
    base = data / "ndarrays" / f"{name}.ply_{res}"
    vox = np.load(f"{base}_fill.npy", allow_pickle=False).astype(bool)
    shell = np.load(f"{base}_out.npy", allow_pickle=False).astype(bool)
    lay = op_warm_start(vox, seed=1, surface=shell)
    n_comp = components(lay)[0]
    t0 = time.perf_counter()
    pr = prove(vox, layout=lay, time_limit=args.time_limit,
               region_time_limit=args.region_time)
    prove_s = time.perf_counter() - t0
    bound = brick_lower_bound(vox, fast=args.fast_bound, time_limit=args.bound_time,
                              region_time_limit=args.bound_region_time)
    kinds = sorted({p.kind for p in pr.proofs if p.kind != "islands"})
    lns = {}
    if args.lns:
        from legocp.solve import solve

        try:
            sr = solve(vox, warm="op", windows="exact", seed=1, surface=shell,
                       time_limit=args.lns)
        except Exception as exc:  # the window search is another module's; keep the row
            print(f"{res} {name}: exact windows failed: {exc!r}", file=sys.stderr)
        else:
            pl = prove(vox, layout=sr.layout, time_limit=args.time_limit,
                       region_time_limit=args.region_time)
            lns = {"lns_components": sr.metrics["components"],
                   "lns_bricks": sr.metrics["bricks"],
                   "lns_explained": sum(c["proven"] for c in pl.components),
                   "lns_component_bound": pl.component_bound,
                   "lns_gap": round(sr.metrics["bricks"] / bound["bound"] - 1, 4)}
    return {
        "model": name, "resolution": res, "voxels": int(vox.sum()), "islands": pr.islands,
        "op_components": n_comp, "op_secondary": n_comp - pr.islands,
        "explained": sum(c["proven"] for c in pr.components),
        "unavoidable": pr.component_bound - pr.islands,
        "component_bound": pr.component_bound, "proofs": len(pr.proofs),
        "kinds": "+".join(kinds), "prove_seconds": round(prove_s, 3),
        "prove_timed_out": pr.timed_out,
        "op_bricks": lay.n_bricks, "brick_bound": bound["bound"],
        "fast_bound": bound["fast_bound"], "optimal_layers": bound["optimal_layers"],
        "layers": bound["layers"], "bound_seconds": round(bound["seconds"], 3),
        "op_gap": round(lay.n_bricks / bound["bound"] - 1, 4), **lns,
    }


def table(rows: list[dict]) -> str:
    head = (f"{'model':24} {'res':6} {'voxels':>7} {'isl':>3} {'OP cc':>5} {'sec':>4} "
            f"{'expl':>4} {'unav':>4} {'prove s':>8} {'kinds':28} {'OP br':>6} "
            f"{'bound':>6} {'opt':>7} {'gap':>6}")
    out = [head]
    for r in rows:
        out.append(f"{r['model'][:24]:24} {r['resolution']:6} {r['voxels']:7d} "
                   f"{r['islands']:3d} {r['op_components']:5d} {r['op_secondary']:4d} "
                   f"{r['explained']:4d} {r['unavoidable']:4d} {r['prove_seconds']:8.2f} "
                   f"{r['kinds'][:28]:28} {r['op_bricks']:6d} {r['brick_bound']:6d} "
                   f"{str(r['optimal_layers']) + '/' + str(r['layers']):>7} "
                   f"{100 * r['op_gap']:5.1f}%")
    for r in rows:
        if "lns_components" in r:
            out.append(f"{r['model']} {r['resolution']}: exact windows {r['lns_bricks']} "
                       f"bricks (+{100 * r['lns_gap']:.1f}%), {r['lns_components']} "
                       f"components, {r['lns_explained']} of the "
                       f"{r['lns_components'] - r['islands']} secondary explained, at least "
                       f"{r['lns_component_bound']} components proven")
    for res in dict.fromkeys(r["resolution"] for r in rows):
        rs = [r for r in rows if r["resolution"] == res]
        b = float(np.mean([r["brick_bound"] for r in rs]))
        op = float(np.mean([r["op_bricks"] for r in rs]))
        total = {k: sum(r[k] for r in rs) for k in ("op_secondary", "explained",
                                                     "unavoidable")}
        line = (f"{res}: {len(rs)} models, mean bound {b:.1f} bricks (fast bound "
                f"{np.mean([r['fast_bound'] for r in rs]):.1f}), OP {op:.1f} "
                f"(+{100 * (op / b - 1):.1f}%), secondary components "
                f"{total['op_secondary']}, explained {total['explained']}, proven "
                f"unavoidable {total['unavoidable']}, prover "
                f"{np.mean([r['prove_seconds'] for r in rs]):.1f} s/model")
        if res in BRICKR:
            line += (f"; Brickr {BRICKR[res]:g} (+{100 * (BRICKR[res] / b - 1):.1f}% over "
                     f"our mean bound)")
        out.append(line)
    out.append("columns: isl = 6-connected islands, OP cc = OP components, sec = secondary "
               "(cc - islands), expl = secondary components a proof explains, unav = extra "
               "components proven unavoidable, opt = layers solved to optimality")
    return "\n".join(out)


def main(argv=None) -> int:
    ap = parser(__doc__, resolutions="low", models="")
    ap.add_argument("--time-limit", type=float, default=60.0,
                    help="prover seconds per model (default 60)")
    ap.add_argument("--region-time", type=float, default=5.0,
                    help="CP-SAT seconds per prover region (default 5)")
    ap.add_argument("--bound-region-time", type=float, default=2.0,
                    help="CP-SAT seconds per layer region of the brick bound (default 2)")
    ap.add_argument("--bound-time", type=float, default=None,
                    help="total CP-SAT seconds of the brick bound per model (default none)")
    ap.add_argument("--fast-bound", action="store_true", help="the brick bound without CP-SAT")
    ap.add_argument("--lns", type=float, default=0.0, metavar="S",
                    help="also run the exact window search for S seconds (default: off)")
    ap.add_argument("--out", type=Path, default=None, help="write one CSV row per model")
    args = ap.parse_args(argv)
    names = args.models.split(",") if args.models else models(args.data)
    op_warm_start(np.ones((2, 2, 2), bool), seed=0)  # compile before timing
    brick_lower_bound(np.ones((3, 3, 1), bool), fast=True)
    rows = []
    writer = fh = None
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        fh = open(args.out, "w", newline="")
    try:
        for res in args.resolutions.split(","):
            for name in names:
                row = run_one(args.data, name, res, args)
                rows.append(row)
                print(f"{res} {name}: {row['op_components']} components, "
                      f"{row['unavoidable']} unavoidable, bound {row['brick_bound']}, "
                      f"OP {row['op_bricks']} ({row['prove_seconds']:.1f} + "
                      f"{row['bound_seconds']:.1f} s)", file=sys.stderr, flush=True)
                if fh:
                    if writer is None:
                        writer = csv.DictWriter(fh, fieldnames=list(row))
                        writer.writeheader()
                    writer.writerow(row)
                    fh.flush()
    finally:
        if fh:
            fh.close()
    print(table(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
