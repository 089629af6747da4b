"""Static stability on BRICKS: analysis time against bricks, and the share of stable layouts.

For each model and resolution, three layouts: the OP warm start alone (``--windows
none``), the paper's heuristic reassembly (``--windows heuristic``) and legocp's default
solve (``--windows exact``); each is analysed on a table and on a plate by
:func:`legocp.physics.analyze` as a default solve does (``method="auto"``, the ladder
:data:`legocp.physics.LADDER` on its iteration budgets; ``--lp-time S`` adds a wall-clock
limit, past which the row is undecided). Times are in-process, the analysis alone: wall
clock (``analysis_s``) and CPU (``analysis_cpu_s``, ``time.process_time``, the better
figure on a loaded machine); ``decision_cpu_s`` is the interior point's decision alone
(``method="ipm"``), without the exact utilisation figure.

    .venv/bin/python experiments/bench_physics.py --resolutions low \\
        --out experiments/reports/physics

writes ``rows.csv`` (one row per model, resolution, method, support), ``summary.md`` (the
tables) and ``time_vs_bricks.png`` (with a power-law fit over the decided rows).
``--summarise A.csv,B.csv`` only re-reads earlier ``rows.csv`` files and writes the
summary and plot of all of them together. ``--layouts A.json,B.json --label high``
analyses saved layouts instead of solving (the "method" column is then ``file``).
"""

from __future__ import annotations

import csv
import sys
import time
from contextlib import contextmanager
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from common import load, model_names, parser  # noqa: E402

from legocp.physics import analyze  # noqa: E402
from legocp.solve import solve  # noqa: E402

METHODS = ("none", "heuristic", "exact")
FIELDS = ["model", "resolution", "method", "support", "bricks", "components", "solve_s",
          "analysis_s", "analysis_cpu_s", "answer", "stable", "max_utilisation",
          "utilisation_kind", "failing_joints", "failing_bricks", "decision_cpu_s"]


def decision(layout, support) -> dict:
    """``decision_cpu_s``: the CPU seconds of the interior point's answer alone
    (``analyze(method="ipm")``: what it takes to say stable or unstable)."""
    c0 = time.process_time()
    analyze(layout, support, method="ipm")
    return {"decision_cpu_s": round(time.process_time() - c0, 4)}


def run(args) -> list[dict]:
    data = Path(args.data)
    rows = []
    with _rows_csv(args.out) as (w, fh):
        for res in args.resolutions.split(","):
            for name in model_names(data, args.models)[: args.limit or None]:
                vox, _ = load(data, name, res)
                vox = vox.astype(bool)
                for method in args.methods.split(","):
                    t0 = time.perf_counter()
                    r = solve(vox, warm="op", windows=method, seed=0, bounds=False,
                              physics=None)
                    solve_s = time.perf_counter() - t0
                    rows += _analyse(r.layout, {
                        "model": name, "resolution": res, "method": method,
                        "components": r.metrics["components"], "solve_s": round(solve_s, 4)},
                        args.lp_time or None, w, fh)
    return rows


def run_files(args) -> list[dict]:
    """The analysis of layouts read from files (``--layouts``), e.g. earlier default solves
    saved with ``legocp solve ... --no-physics --out``: no solve; the resolution column is
    ``--label``, the method ``file``."""
    from legocp.layout import read_layout

    rows = []
    with _rows_csv(args.out) as (w, fh):
        for path in args.layouts.split(","):
            layout, _ = read_layout(path)
            from legocp.graphs import components

            ncomp, _ = components(layout)
            rows += _analyse(layout, {
                "model": Path(path).stem, "resolution": args.label, "method": "file",
                "components": int(ncomp), "solve_s": ""}, args.lp_time or None, w, fh)
    return rows


@contextmanager
def _rows_csv(out):
    """``(writer, file)`` of ``OUT/rows.csv``, header written, the folder made."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    with open(out / "rows.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, FIELDS)
        w.writeheader()
        yield w, fh


def _analyse(layout, base: dict, lp_time: float | None, w, fh) -> list[dict]:
    """One row per support: ``base`` (model, resolution, method, components, solve_s) and
    the analysis's answer, times and failing counts; each written and printed at once."""
    rows = []
    for support in ("table", "plate"):
        c0 = time.process_time()
        a = analyze(layout, support, time_limit=lp_time)
        cpu = time.process_time() - c0
        row = {**base, "support": support, "bricks": layout.n_bricks,
               "analysis_s": round(a.seconds, 4), "analysis_cpu_s": round(cpu, 4),
               "answer": a.method,
               "stable": "" if a.stable is None else int(a.stable),
               "max_utilisation": "" if not np.isfinite(a.max_utilisation)
               else round(a.max_utilisation, 5),
               "utilisation_kind": a.utilisation_kind,
               "failing_joints": len(a.failing_joints),
               "failing_bricks": len(a.failing_bricks),
               **decision(layout, support)}
        w.writerow(row)
        fh.flush()
        rows.append(row)
        print(" ".join(f"{k}={v}" for k, v in row.items()), flush=True)
    return rows


def _q(v, p):
    return f"{np.percentile(v, p):.4f}" if len(v) else "-"


def _decision(g: list[dict]) -> str:
    v = [float(r["decision_cpu_s"]) for r in g if r.get("decision_cpu_s") not in (None, "")]
    return f"{np.median(v):.3f} ({max(v):.3f})" if v else "-"


def summarise(rows: list[dict], out: Path) -> None:
    for r in rows:  # rows read back from CSV are strings
        for k in ("bricks", "failing_joints", "failing_bricks"):
            r[k] = int(r[k])
        for k in ("analysis_s", "analysis_cpu_s"):
            r[k] = float(r[k])
        r["stable"] = "" if r["stable"] in ("", None) else int(r["stable"])
    lines = ["# Static stability on BRICKS", "",
             "Share of stable layouts (undecided = no answer within the budgets), which "
             "step of the ladder decided, how many rows have the exact maximin figure, and "
             "that figure (median, p90, max) over them.", "",
             "| resolution | method | support | layouts | stable | unstable | undecided | "
             "lp | ipm | maximin | floating | exact figure | worst util. median | p90 | max "
             "| median analysis s (CPU s) | max analysis s | decision CPU s median (max) |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    order = {"low": 0, "medium": 1, "high": 2}
    keys = sorted({(r["resolution"], r["method"], r["support"]) for r in rows},
                  key=lambda k: (order.get(k[0], 9), k[1], k[2]))
    for key in keys:
        g = [r for r in rows if (r["resolution"], r["method"], r["support"]) == key]
        dec = [r for r in g if r["stable"] != ""]
        util = [float(r["max_utilisation"]) for r in g
                if r["max_utilisation"] != "" and r.get("utilisation_kind") == "exact"]
        st = sum(int(r["stable"]) for r in dec)
        ans = [sum(r["answer"] == a for r in g) for a in ("lp", "ipm", "maximin", "floating")]
        ans.append(len(util))
        lines.append(
            f"| {key[0]} | {key[1]} | {key[2]} | {len(g)} | {st} | {len(dec) - st} | "
            f"{len(g) - len(dec)} | " + " | ".join(str(a) for a in ans) + " | "
            f"{_q(util, 50)} | {_q(util, 90)} | {_q(util, 100)} | "
            f"{np.median([r['analysis_s'] for r in g]):.3f} "
            f"({np.median([r['analysis_cpu_s'] for r in g]):.3f}) | "
            f"{max(r['analysis_s'] for r in g):.2f} | {_decision(g)} |")
    dec = [r for r in rows if r["stable"] != ""]
    fits = {}
    for name, sel in (("all decided", dec),
                      ("decision alone", [dict(r, analysis_cpu_s=r["decision_cpu_s"])
                                          for r in dec if r.get("decision_cpu_s")])):
        if len(sel) >= 3:
            x = np.log([r["bricks"] for r in sel])
            y = np.log([max(float(r["analysis_cpu_s"]), 1e-4) for r in sel])
            k, c = np.polyfit(x, y, 1)
            fits[name] = (k, c)
            lines += ["", f"Power-law fit over the {len(sel)} {name} rows (CPU seconds): "
                      f"{np.exp(c):.3g} * bricks^{k:.2f}; at 300 / 2,000 / 13,000 bricks: "
                      + ", ".join(f"{np.exp(c) * b ** k:.3f} s" for b in (300, 2000, 13000))]
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(6.5, 4.2))
        for ans, mk in (("ipm", "^"), ("lp", "v"), ("maximin", "o"), ("floating", "s"),
                        ("undecided", "x"), ("lp-timeout", "+")):
            g = [r for r in rows if r["answer"] == ans]
            if g:
                ax.loglog([r["bricks"] for r in g], [r["analysis_cpu_s"] for r in g], mk,
                          label=ans, alpha=0.6, ms=4)
        bx = np.geomspace(min(r["bricks"] for r in rows), 30000, 50)
        for name, (k, c) in fits.items():
            ax.loglog(bx, np.exp(c) * bx ** k, "-", label=f"fit {name} ~ n^{k:.2f}")
        ax.loglog([300, 2000, 13000], [0.1, 1, 10], "k*", ms=9, label="targets")
        ax.set_xlabel("bricks")
        ax.set_ylabel("analysis CPU seconds (in-process)")
        ax.legend(fontsize=7)
        fig.tight_layout()
        fig.savefig(out / "time_vs_bricks.png", dpi=120)
    except ImportError:  # pragma: no cover
        pass
    (out / "summary.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


def main() -> None:
    p = parser(__doc__, resolutions="low")
    p.add_argument("--models", default="", help="comma separated (default: all)")
    p.add_argument("--limit", type=int, default=0, help="first N models only")
    p.add_argument("--methods", default=",".join(METHODS))
    p.add_argument("--lp-time", type=float, default=0.0,
                   help="wall-clock seconds per analysis (default: none, the iteration "
                        "budgets only)")
    p.add_argument("--out", default="experiments/reports/physics")
    p.add_argument("--layouts", default="",
                   help="comma-separated layout files: analyse these instead of solving")
    p.add_argument("--label", default="files", help="the resolution column for --layouts")
    p.add_argument("--summarise", default="",
                   help="comma-separated rows.csv files: only summarise them")
    args = p.parse_args()
    if args.summarise:
        rows = []
        for f in args.summarise.split(","):
            with open(f) as fh:
                rows += list(csv.DictReader(fh))
        Path(args.out).mkdir(parents=True, exist_ok=True)
        summarise(rows, Path(args.out))
        return
    rows = run_files(args) if args.layouts else run(args)
    summarise([{k: str(v) for k, v in r.items()} for r in rows], Path(args.out))


if __name__ == "__main__":
    main()
