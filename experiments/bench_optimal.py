"""Per BRICKS model: the best layout, the best bound, proven optimal or not, and the time.

Usage::

    python experiments/bench_optimal.py [--data DIR] [--resolution low] [--models a,b]
        [--time 60] [--bound-constraint] [--out experiments/reports/exact/optimal]

Per model: an OP warm start and the default search (``--windows exact``, automatic
budget), then :func:`legocp.exact.whole.prove_optimal` for ``--time`` seconds with the
search's layout as a complete hint (what ``legocp solve --prove-optimal`` runs). Reports
the LNS's bricks, the final bricks and components, the fast per-layer bound, the per-layer
CP-SAT bound (a third of the time), the certified bound (that or CP-SAT's whole-model
bound, whichever is higher, over layouts with the fewest components), the certified gap
``100 (bricks - bound) / bricks``, whether the layout is proven optimal, and the seconds
(in-process wall clock). Writes ``OUT.csv`` and ``OUT.md``. ``--layers-only`` skips the
whole model (for medium models, where it does not fit in the time): the certified bound
is then the per-layer CP-SAT bound within ``--time``.
"""

from __future__ import annotations

import csv
import sys
import time
from pathlib import Path

import numpy as np
from common import load, model_names, parser

from legocp.exact.whole import prove_optimal
from legocp.layout import validate_layout
from legocp.solve import WINDOW_SOLVERS
from legocp.warm import WARM_STARTS


def _layers_only(vox, lns, seconds):
    """The per-layer bounds alone (no whole model), shaped like prove_optimal's answer."""
    from types import SimpleNamespace

    from legocp.bounds import brick_lower_bound, component_lower_bound
    from legocp.graphs import owner_components

    t0 = time.perf_counter()
    fast = int(brick_lower_bound(vox, fast=True)["bound"])
    layer = max(fast, int(brick_lower_bound(vox, time_limit=seconds)["bound"]))
    comps = component_lower_bound(vox)
    ok = owner_components(lns.owner, lns.n_bricks)[0] == comps
    return SimpleNamespace(layout=lns, optimal=lns.n_bricks == layer and ok,
                           bricks_bound=layer if ok else None, components_bound=comps,
                           status="layers-only", seconds=time.perf_counter() - t0,
                           stats={"fast_brick_bound": fast, "layer_brick_bound": layer,
                                  "bound_kind": "layers"})


def run(vox, seconds, seed, bound_constraint, whole=True):
    t0 = time.perf_counter()
    lay = WARM_STARTS["op"](vox, seed=seed)
    lns = WINDOW_SOLVERS["exact"](vox, lay, seed=seed, warm="op").layout
    t_lns = time.perf_counter() - t0
    c0 = time.process_time()
    r = (prove_optimal(vox, lns, time_limit=seconds, seed=seed, force=True,
                       bound_constraint=bound_constraint) if whole
         else _layers_only(vox, lns, seconds))
    cpu = time.process_time() - c0
    validate_layout(vox, r.layout)
    from legocp.graphs import owner_components

    comps = int(owner_components(r.layout.owner, r.layout.n_bricks)[0])
    b = r.layout.n_bricks
    gap = None if r.bricks_bound is None else round(100 * (b - r.bricks_bound) / b, 2)
    fast_gap = round(100 * (b - r.stats["fast_brick_bound"]) / b, 2)
    return {"voxels": int(vox.sum()), "lns_bricks": lns.n_bricks, "bricks": b,
            "components": comps, "components_bound": r.components_bound,
            "fast_bound": r.stats["fast_brick_bound"],
            "layer_bound": r.stats["layer_brick_bound"],
            "connected_bound": r.stats.get("connected_brick_bound"),
            "certified_bound": r.bricks_bound, "bound_kind": r.stats.get("bound_kind"),
            "fast_gap_percent": fast_gap, "gap_percent": gap, "optimal": r.optimal,
            "status": r.status, "lns_seconds": round(t_lns, 3),
            "prove_seconds": round(r.seconds, 3), "prove_cpu_seconds": round(cpu, 3)}


def markdown(rows) -> str:
    out = ["| model | voxels | LNS bricks | bricks | CC | fast bound | layer bound | "
           "connected bound | certified bound (kind) | gap (fast) | gap (certified) | optimal | "
           "seconds |",
           "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        gap = "-" if r["gap_percent"] is None else f"{r['gap_percent']:.2f} %"
        cb = "-" if r["certified_bound"] is None else r["certified_bound"]
        out.append(f"| {r['model']} | {r['voxels']} | {r['lns_bricks']} | {r['bricks']} | "
                   f"{r['components']} | {r['fast_bound']} | {r['layer_bound']} | "
                   f"{'-' if r['connected_bound'] is None else r['connected_bound']} | "
                   f"{cb} ({r['bound_kind'] or '-'}) | "
                   f"{r['fast_gap_percent']:.2f} % | {gap} | "
                   f"{'yes' if r['optimal'] else 'no'} | "
                   f"{r['lns_seconds'] + r['prove_seconds']:.1f} |")
    gaps = [r["gap_percent"] for r in rows if r["gap_percent"] is not None]
    out.append("")
    out.append(f"{sum(r['optimal'] for r in rows)} of {len(rows)} proven optimal; certified "
               f"gap median {np.median(gaps) if gaps else float('nan'):.2f} %, max "
               f"{max(gaps) if gaps else float('nan'):.2f} % (fast per-layer bound alone: "
               f"median {np.median([r['fast_gap_percent'] for r in rows]):.2f} %); "
               f"{sum(g <= 3 for g in gaps)} of {len(rows)} within 3 %; "
               f"{sum(r['bricks'] < r['lns_bricks'] for r in rows)} layouts improved on "
               "the LNS's.")
    return "\n".join(out)


def main(argv=None) -> int:
    ap = parser(__doc__, resolution="low", models="", seed=1,
                out=Path("experiments/reports/exact/optimal"))
    ap.add_argument("--time", type=float, default=60.0)
    ap.add_argument("--bound-constraint", action="store_true")
    ap.add_argument("--layers-only", action="store_true",
                    help="no whole model: the per-layer CP-SAT bound gets all of --time")
    args = ap.parse_args(argv)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    rows = []
    with open(args.out.with_suffix(".csv"), "w", newline="") as fh:
        writer = None
        for name in model_names(args.data, args.models):
            vox, _ = load(args.data, name, args.resolution)
            r = {"model": name, "resolution": args.resolution,
                 **run(vox, args.time, args.seed, args.bound_constraint,
                       whole=not args.layers_only)}
            rows.append(r)
            if writer is None:
                writer = csv.DictWriter(fh, fieldnames=list(r))
                writer.writeheader()
            writer.writerow(r)
            fh.flush()
            print(f"{name}: {r['lns_bricks']} -> {r['bricks']} bricks, bound "
                  f"{r['certified_bound']}, gap {r['gap_percent']} %, optimal {r['optimal']}, "
                  f"{r['prove_seconds']:.1f} s", file=sys.stderr, flush=True)
    table = markdown(rows)
    args.out.with_suffix(".md").write_text(table + "\n")
    print(table)
    return 0


if __name__ == "__main__":
    sys.exit(main())
