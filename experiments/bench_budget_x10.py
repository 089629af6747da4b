"""The default solve against the same rule with 10 x its work budget, on BRICKS.

Usage::

    python experiments/bench_budget_x10.py [--data DIR] [--resolutions low,medium]
        [--models a,b] [--medium-models a,b] [--modes default,x10] [--seed 0]
        [--summarise] [--out experiments/reports/default/budget_x10]

The default (``legocp solve``) stops when the certified gap reaches its rule's target or
when its work budget is spent (:func:`legocp.certify.default_rule`: 2, 13 and 55 s of
work at low, medium and high, :mod:`legocp.budget`). Mode ``xK`` runs the same command
with every rule's budget multiplied by K (the rule's targets unchanged), in a fresh
process that scales :data:`legocp.certify.DEFAULT_RULES` before ``legocp.cli.main``;
mode ``default`` is the plain command. So the rows say what K times the work buys: fewer
bricks, a larger bound, a smaller certified gap, more proofs of optimality.

Per model, resolution and mode, one process at a time, ``--json --quiet --no-physics``.
Records the bricks, components, the bound and its kind, the certified gap, proven or not,
the work used and its budget, the process's wall clock and CPU seconds (user + system of
the child) and the load average at its start. Rows are appended to ``OUT.csv`` (a row
already there for the same model, resolution, mode and seed is skipped, so a rerun
resumes); ``OUT.md`` is the summary, rewritten after every row. Medium runs take the
models of ``--medium-models`` (default: every third model of the low list, 9 of the 25).
"""

from __future__ import annotations

import statistics as st
import sys
from pathlib import Path

from common import model_names, parser, read_rows, record_row, timed_json_run

from legocp.bench.jobs import find_arrays

FIELDS = ["model", "resolution", "mode", "seed", "voxels", "bricks", "components",
          "bound", "bound_kind", "gap_percent", "proven_optimal", "gap_reached",
          "work_used", "work_seconds", "wall_capped", "wall", "cpu", "load", "exit"]

#: The child process of a mode ``xK``: the rules' budgets times K, then the CLI.
CHILD = ("import sys, legocp.certify as c\n"
         "k = float(sys.argv[1])\n"
         "c.DEFAULT_RULES = tuple((v, t, g, s * k) for v, t, g, s in c.DEFAULT_RULES)\n"
         "from legocp.cli import main\n"
         "sys.exit(main(sys.argv[2:]))\n")


def command(fill: Path, mode: str, seed: int) -> list[str]:
    solve = ["solve", str(fill), "--json", "--quiet", "--no-physics", "--seed", str(seed)]
    if mode == "default":
        return [sys.executable, "-m", "legocp.cli", *solve]
    if mode.startswith("x"):
        return [sys.executable, "-c", CHILD, str(float(mode[1:])), *solve]
    raise SystemExit(f"unknown mode {mode!r} (default or xK)")


def run_one(fill: Path, mode: str, seed: int) -> dict:
    s, measured = timed_json_run(command(fill, mode, seed))
    return {"voxels": s["voxels"], "bricks": s["bricks"], "components": s["components"],
            "bound": s.get("bricks_bound"), "bound_kind": s.get("bound_kind"),
            "gap_percent": s.get("gap_percent"), "proven_optimal": s.get("proven_optimal"),
            "gap_reached": s.get("gap_reached"), "work_used": s.get("work_used"),
            "work_seconds": s.get("work_seconds"), "wall_capped": s.get("wall_capped"),
            **measured}


GOALS = {"low": 1.0, "medium": 3.0, "high": 5.0}
ORDER = ["low", "medium", "high"]


def summarise(rows: list[dict], out: Path) -> None:
    """``OUT.md``: per resolution and mode, then model by model side by side."""
    lines = ["# The default against 10 x its work budget", "",
             "| resolution | mode | models | bricks (sum) | gap median | gap max | within "
             "goal | proven optimal | work s median | CPU s median | CPU s max | wall s "
             "median | load |", "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    keys = sorted({(r["resolution"], r["mode"]) for r in rows},
                  key=lambda k: (ORDER.index(k[0]), k[1] != "default", k[1]))
    for res, mode in keys:
        rs = [r for r in rows if r["resolution"] == res and r["mode"] == mode]
        gaps = [float(r["gap_percent"]) for r in rs]
        loads = [float(r["load"]) for r in rs]
        goal = GOALS[res]
        lines.append(
            f"| {res} | {mode} | {len(rs)} | {sum(int(r['bricks']) for r in rs)} | "
            f"{st.median(gaps):.2f} % | {max(gaps):.2f} % | "
            f"{sum(g <= goal + 1e-9 for g in gaps)} of {len(rs)} (<= {goal:g} %) | "
            f"{sum(str(r['proven_optimal']) == 'True' for r in rs)} | "
            f"{st.median(float(r['work_used']) for r in rs):.2f} | "
            f"{st.median(float(r['cpu']) for r in rs):.2f} | "
            f"{max(float(r['cpu']) for r in rs):.2f} | "
            f"{st.median(float(r['wall']) for r in rs):.2f} | "
            f"{min(loads):.1f}-{max(loads):.1f} |")
    modes = sorted({r["mode"] for r in rows}, key=lambda m: (m != "default", m))
    head = " | ".join(f"{m} bricks / bound (kind) / gap / proven / work s / CPU s"
                      for m in modes)
    lines += ["", "Per model (the same seed; load: the 1-minute average at each run's start):",
              "", f"| model | resolution | voxels | {head} | load |",
              "|---|---|---|" + "---|" * len(modes) + "---|"]
    by = {(r["model"], r["resolution"], r["mode"]): r for r in rows}
    for name, res in sorted({(r["model"], r["resolution"]) for r in rows},
                            key=lambda k: (ORDER.index(k[1]), k[0])):
        cells, loads, voxels = [], [], ""
        for m in modes:
            r = by.get((name, res, m))
            if r is None:
                cells.append("")
                continue
            voxels = r["voxels"]
            loads.append(float(r["load"]))
            cells.append(f"{r['bricks']} / {r['bound']} ({r['bound_kind']}) / "
                         f"{float(r['gap_percent']):.2f} % / {r['proven_optimal']} / "
                         f"{r['work_used']} / {r['cpu']}")
        lines.append(f"| {name} | {res} | {voxels} | " + " | ".join(cells)
                     + f" | {min(loads):.1f}-{max(loads):.1f} |")
    out.with_suffix(".md").write_text("\n".join(lines) + "\n")


def main() -> None:
    ap = parser(__doc__, models="", resolutions="low,medium", seed=0,
                out=Path("experiments/reports/default/budget_x10"))
    ap.add_argument("--medium-models", default="",
                    help="comma separated models at medium and high (default: every third "
                         "model of the low list)")
    ap.add_argument("--modes", default="default,x10")
    ap.add_argument("--summarise", action="store_true")
    args = ap.parse_args()
    out = args.out
    path, rows = read_rows(out)
    if not args.summarise:
        done = {(r["model"], r["resolution"], r["mode"], str(r["seed"])) for r in rows}
        arrays = find_arrays(args.data)
        names = model_names(args.data, args.models)
        for res in args.resolutions.split(","):
            models = names if res == "low" else (
                args.medium_models.split(",") if args.medium_models else names[::3])
            for name in models:
                for mode in args.modes.split(","):
                    if (name, res, mode, str(args.seed)) in done or (name, res) not in arrays:
                        continue
                    row = {"model": name, "resolution": res, "mode": mode,
                           "seed": args.seed, **run_one(arrays[(name, res)][0], mode,
                                                        args.seed)}
                    record_row(path, FIELDS, row, rows)
                    summarise(rows, out)
    if rows:
        summarise(rows, out)


if __name__ == "__main__":
    main()
