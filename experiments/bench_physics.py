"""Static stability on BRICKS: analysis time against bricks, and the share of stable layouts.

For each model and resolution, three layouts: the OP warm start alone (``--windows
none``), the paper's heuristic reassembly (``--windows heuristic``) and legocp's default
solve (``--windows exact``); each is analysed on a table and on a plate by
:func:`legocp.physics.analyze` (the load-path screen, then the LP within ``--lp-time``
seconds; past them the row is "undecided"). Times are in-process (the analysis alone).

    .venv/bin/python experiments/bench_physics.py --resolutions low --lp-time 30 \\
        --out experiments/reports/physics

writes ``rows.csv`` (one row per model, resolution, method, support), ``summary.md`` (the
tables) and ``time_vs_bricks.png`` (with a power-law fit over the decided LP rows).
"""

from __future__ import annotations

import argparse
import csv
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from common import default_data, load, model_names  # noqa: E402

from legocp.physics import analyze  # noqa: E402
from legocp.solve import solve  # noqa: E402

METHODS = ("none", "heuristic", "exact")
FIELDS = ["model", "resolution", "method", "support", "bricks", "components", "solve_s",
          "analysis_s", "answer", "stable", "max_utilisation", "failing_joints",
          "failing_bricks"]


def run(args) -> list[dict]:
    data = Path(args.data)
    rows = []
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    with open(out / "rows.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, FIELDS)
        w.writeheader()
        for res in args.resolutions.split(","):
            for name in model_names(data, args.models)[: args.limit or None]:
                vox, _ = load(data, name, res)
                vox = vox.astype(bool)
                for method in args.methods.split(","):
                    t0 = time.perf_counter()
                    r = solve(vox, warm="op", windows=method, seed=0, bounds=False,
                              physics=None)
                    solve_s = time.perf_counter() - t0
                    for support in ("table", "plate"):
                        a = analyze(r.layout, support, time_limit=args.lp_time)
                        row = {"model": name, "resolution": res, "method": method,
                               "support": support, "bricks": r.layout.n_bricks,
                               "components": r.metrics["components"],
                               "solve_s": round(solve_s, 4), "analysis_s": round(a.seconds, 4),
                               "answer": a.method,
                               "stable": "" if a.stable is None else int(a.stable),
                               "max_utilisation": "" if a.stable is None
                               else round(a.max_utilisation, 5),
                               "failing_joints": len(a.failing_joints),
                               "failing_bricks": len(a.failing_bricks)}
                        w.writerow(row)
                        fh.flush()
                        rows.append(row)
                        print(" ".join(f"{k}={v}" for k, v in row.items()), flush=True)
    return rows


def summarise(rows: list[dict], out: Path) -> None:
    lines = ["# Static stability on BRICKS", "",
             "Share of stable layouts (decided rows only; undecided = the LP ran out of "
             "its time), and the worst joint utilisation (median, max) of the decided "
             "layouts.", "",
             "| resolution | method | support | layouts | stable | unstable | undecided | "
             "screen answered | median worst util. | max worst util. | median analysis s |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    keys = sorted({(r["resolution"], r["method"], r["support"]) for r in rows})
    for key in keys:
        g = [r for r in rows if (r["resolution"], r["method"], r["support"]) == key]
        dec = [r for r in g if r["stable"] != ""]
        util = [float(r["max_utilisation"]) for r in dec]
        st = sum(int(r["stable"]) for r in dec)
        lines.append(
            f"| {key[0]} | {key[1]} | {key[2]} | {len(g)} | {st} | {len(dec) - st} | "
            f"{len(g) - len(dec)} | {sum(r['answer'] == 'screen' for r in g)} | "
            f"{np.median(util) if util else float('nan'):.4f} | "
            f"{max(util) if util else float('nan'):.4f} | "
            f"{np.median([r['analysis_s'] for r in g]):.3f} |")
    lp = [r for r in rows if r["answer"] == "lp"]
    if len(lp) >= 3:
        x = np.log([r["bricks"] for r in lp])
        y = np.log([r["analysis_s"] for r in lp])
        k, c = np.polyfit(x, y, 1)
        lines += ["", f"Power-law fit over the {len(lp)} decided LP rows: seconds = "
                  f"{np.exp(c):.3g} * bricks^{k:.2f} (in-process, this 2-core machine "
                  f"shared with other jobs); at 300 / 2,000 / 13,000 bricks: "
                  + ", ".join(f"{np.exp(c) * b ** k:.2f} s" for b in (300, 2000, 13000))]
        try:
            import matplotlib
            matplotlib.use("Agg")
            import matplotlib.pyplot as plt

            fig, ax = plt.subplots(figsize=(6, 4))
            for ans, mk in (("lp", "o"), ("screen", "s"), ("lp-timeout", "x")):
                g = [r for r in rows if r["answer"] == ans]
                if g:
                    ax.loglog([r["bricks"] for r in g], [r["analysis_s"] for r in g], mk,
                              label=ans, alpha=0.7)
            bx = np.geomspace(min(r["bricks"] for r in rows), 13000, 50)
            ax.loglog(bx, np.exp(c) * bx ** k, "-", label=f"fit ~ n^{k:.2f}")
            ax.set_xlabel("bricks")
            ax.set_ylabel("analysis seconds (in-process)")
            ax.legend()
            fig.tight_layout()
            fig.savefig(out / "time_vs_bricks.png", dpi=120)
        except ImportError:  # pragma: no cover
            pass
    (out / "summary.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--data", default=str(default_data()))
    p.add_argument("--models", default="", help="comma separated (default: all)")
    p.add_argument("--limit", type=int, default=0, help="first N models only")
    p.add_argument("--resolutions", default="low")
    p.add_argument("--methods", default=",".join(METHODS))
    p.add_argument("--lp-time", type=float, default=30.0)
    p.add_argument("--out", default="experiments/reports/physics")
    args = p.parse_args()
    rows = run(args)
    summarise(rows, Path(args.out))


if __name__ == "__main__":
    main()
