"""``legocp solve --stable`` on the layouts that break: how many it makes stand, at what cost.

Usage::

    python experiments/bench_stable.py [--data DIR] [--cases constructed,bricks]
        [--resolutions low,medium] [--models A,B] [--supports table,plate]
        [--seeds 0,1,2,3] [--bricks-seeds 0,1,2] [--medium-seeds 0] [--stable-time S]
        [--physics-time S]
        [--runs N] [--process-cases K] [--hollow-cases K] [--out DIR]

Three parts, written to ``--out`` (default ``experiments/reports/stable``):

1. ``cases.csv``: every case (a constructed shape or a BRICKS model, a support, a seed):
   the default solve (``legocp.solve.solve``, windows exact, the automatic budget) and its
   force analysis (``--physics-time`` seconds); where the default layout fails,
   :func:`legocp.stable.make_stable` within ``--stable-time`` seconds from that layout:
   the result (repaired, unstable, impossible), failures and bricks before and after,
   windows, and its in-process wall clock and CPU seconds.
2. ``processes.csv``: for the first ``--process-cases`` failing cases, whole-process wall
   clock (median of ``--runs`` fresh processes) of ``legocp solve CASE.npy --support S
   --seed N --json --quiet`` without and with ``--stable``, and what each printed.
3. ``hollow.csv``: ``legocp solve CASE.npy --hollow 1 --stable`` on ``--hollow-cases``
   failing constructed cases beside the solid ``--stable`` (one process each).

The constructed shapes are those where a default layout can break (measured: the default
solve's layouts of 19 such shapes, 4 seeds each): ``arm``: a 2x2 (or 4x4) post six layers
high with a horizontal arm at its top, on a baseplate (on a table it tips whatever the
bricks: :func:`legocp.stable.cannot_stand`); ``tee``: a post under a centred bar (stands
on a table as a whole; its halves hang on the bonds across the post); ``neck``: a post, a
thin horizontal neck 2 wide and 2 high, and a heavy head, on a baseplate; ``tip``: arms on
a table (no layout stands).

Timing figures depend on the machine's load: the script prints the load average at the
start and the end (also in ``README.md``).
"""

from __future__ import annotations

import csv
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from common import load, model_names, parser

from legocp.layout import validate_layout
from legocp.solve import solve
from legocp.stable import make_stable

ROOT = Path(__file__).resolve().parents[1]
#: the console script beside this interpreter (a fresh process, as a user runs it)
LEGOCP = [str(Path(sys.executable).parent / "legocp")]


def arm(L, H, W, post=2, h=6):
    """A ``post`` x ``post`` post ``h`` layers high, an arm ``L`` long, ``W`` wide and ``H``
    high along x at its top."""
    v = np.zeros((post + L, max(W, post), h + H), bool)
    v[:post, :post] = True
    v[:, :W, h:] = True
    return v


def tee(L, H, W, post=2, h=3):
    """A post ``h`` layers high under a bar of ``2 L + post`` studs centred on it."""
    v = np.zeros((2 * L + post, max(W, post), h + H), bool)
    v[L:L + post, :post] = True
    v[:, :W, h:] = True
    return v


def neck(n, head, hh, post=2, h=4):
    """A 2x2 post, from its top a neck 2 wide, 2 high and ``n`` long, then a ``head`` x
    ``head`` x ``hh`` block."""
    v = np.zeros((post + n + head, head, h + hh), bool)
    v[:post, :post, :h + 2] = True
    v[:post + n, :2, h:h + 2] = True
    v[post + n:, :, h:] = True
    return v


def constructed() -> list[tuple[str, str, np.ndarray, str]]:
    """``(name, family, voxels, support)`` of the constructed cases."""
    out = []
    for L, H, W, p in ((16, 2, 2, 2), (24, 2, 2, 2), (24, 3, 2, 2), (32, 4, 4, 4)):
        out.append((f"arm{L}x{W}x{H}", "arm", arm(L, H, W, p), "plate"))
    for L, H, W in ((16, 2, 2), (20, 2, 2), (16, 3, 4)):
        v = tee(L, H, W, post=2 if W == 2 else 4)
        out.append((f"tee{L}x{W}x{H}", "tee", v, "table"))
    out.append(("tee20x2x2", "tee", tee(20, 2, 2), "plate"))
    for n, hd, hh in ((3, 8, 3), (2, 8, 4)):
        out.append((f"neck{n}_{hd}x{hh}", "neck", neck(n, hd, hh), "plate"))
    out.append(("arm16x4x4", "tip", arm(16, 4, 4, 4), "table"))
    return out


FIELDS = ("case", "family", "resolution", "support", "seed", "voxels", "bricks",
          "seconds", "stable", "physics_method", "failures", "result", "stable_after",
          "failures_after", "bricks_after", "rounds", "windows_tried", "windows_accepted",
          "cpsat_accepted", "greedy_accepted", "analyses", "stable_seconds", "stable_cpu")


def run_case(name, family, resolution, vox, support, seed, args) -> dict:
    r = solve(vox, windows="exact", seed=seed, physics=support, bounds=False,
              physics_time=args.physics_time)
    p = r.metrics["physics"]
    row = {"case": name, "family": family, "resolution": resolution, "support": support,
           "seed": seed, "voxels": int(vox.sum()), "bricks": r.metrics["bricks"],
           "seconds": round(r.seconds, 4), "stable": p["stable"],
           "physics_method": p["physics_method"],
           "failures": p["failing_joints"] + p["failing_bricks"]}
    if p["stable"] is False:
        c0 = time.process_time()
        lay, st = make_stable(vox, r.layout, support=support, time_limit=args.stable_time,
                              seed=seed, physics_time=args.physics_time)
        cpu = time.process_time() - c0
        validate_layout(vox, lay)
        row.update(result=st["result"], stable_after=st["stable_after"],
                   failures_after=st["failing_after"], bricks_after=st["bricks_after"],
                   rounds=st["rounds"], windows_tried=st["windows_tried"],
                   windows_accepted=st["windows_accepted"],
                   cpsat_accepted=st["cpsat_accepted"], greedy_accepted=st["greedy_accepted"],
                   analyses=st["analyses"], stable_seconds=st["seconds"],
                   stable_cpu=round(cpu, 3))
    return row


def process_wall(path: Path, extra: list[str], runs: int) -> tuple[float, dict]:
    """Median wall clock of ``runs`` fresh ``legocp solve`` processes, and the last JSON."""
    times, rec = [], {}
    for _ in range(runs):
        t = time.perf_counter()
        out = subprocess.run(LEGOCP + ["solve", str(path), "--json", "--quiet", *extra],
                             capture_output=True, text=True, cwd=ROOT)
        times.append(time.perf_counter() - t)
        rec = json.loads(out.stdout) if out.stdout.strip() else {"error": out.stderr}
    return statistics.median(times), rec


def summary_tables(rows: list[dict], procs: list[dict], hol: list[dict]) -> str:
    """Markdown tables of the three parts."""
    lines = ["| family | support | runs | default fails | repaired | still unstable | "
             "no layout stands | bricks after / before (median) | --stable s (median, max) "
             "| CPU s (median) |", "|---|---|---|---|---|---|---|---|---|---|"]
    keys = sorted({(r["family"] if r["family"] != "bricks" else f"BRICKS {r['resolution']}",
                    r["support"]) for r in rows})
    for fam, sup in keys:
        sel = [r for r in rows if (r["family"] if r["family"] != "bricks"
                                   else f"BRICKS {r['resolution']}") == fam
               and r["support"] == sup]
        bad = [r for r in sel if r["stable"] is False]
        und = sum(r["stable"] is None for r in sel)
        rep = sum(r.get("result") == "repaired" for r in bad)
        imp = sum(r.get("result") == "impossible" for r in bad)
        ratio = [r["bricks_after"] / r["bricks"] for r in bad if r.get("result") == "repaired"]
        secs = [r["stable_seconds"] for r in bad]
        cpu = [r["stable_cpu"] for r in bad]
        lines.append(
            f"| {fam} | {sup} | {len(sel)}{f' ({und} undecided)' if und else ''} | "
            f"{len(bad)} | {rep} | {len(bad) - rep - imp} | {imp} | "
            + (f"{statistics.median(ratio):.3f}" if ratio else "") + " | "
            + (f"{statistics.median(secs):.2f}, {max(secs):.2f}" if secs else "") + " | "
            + (f"{statistics.median(cpu):.2f}" if cpu else "") + " |")
    if procs:
        lines += ["", "| case | support | seed | wall s solve | wall s solve --stable | "
                  "stable (solve / --stable) | bricks (solve / --stable) | --stable result |",
                  "|---|---|---|---|---|---|---|---|"]
        for p in procs:
            lines.append(f"| {p['case']} | {p['support']} | {p['seed']} | {p['wall']:.2f} | "
                         f"{p['wall_stable']:.2f} | {p['stable']} / {p['stable_stable']} | "
                         f"{p['bricks']} / {p['bricks_stable']} | {p['result']} |")
    if hol:
        lines += ["", "| case | support | command | stable | bricks | voxels built | wall s |",
                  "|---|---|---|---|---|---|---|"]
        for h in hol:
            lines.append(f"| {h['case']} | {h['support']} | {h['command']} | {h['stable']} | "
                         f"{h['bricks']} | {h['built']} | {h['wall']:.2f} |")
    return "\n".join(lines)


def main() -> int:
    ap = parser(__doc__, resolutions="low,medium", models="",
                out=ROOT / "experiments" / "reports" / "stable")
    ap.add_argument("--cases", default="constructed,bricks")
    ap.add_argument("--supports", default="table,plate")
    ap.add_argument("--seeds", default="0,1,2,3", help="seeds of the constructed cases")
    ap.add_argument("--bricks-seeds", default="0,1,2", help="seeds of the BRICKS low cases")
    ap.add_argument("--medium-seeds", default="0",
                    help="seeds of the BRICKS cases above low (each analysis takes seconds)")
    ap.add_argument("--stable-time", type=float, default=20.0)
    ap.add_argument("--physics-time", type=float, default=10.0)
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--process-cases", type=int, default=6)
    ap.add_argument("--hollow-cases", type=int, default=2)
    ap.add_argument("--overhead-models", default="kitten,armadillo",
                    help="BRICKS models whose whole-process wall clock is measured without "
                         "and with --stable at every --resolutions (table), whatever the "
                         "default layout does: the cost of --stable as a default")
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    load0 = os.getloadavg()
    print(f"load average at start: {load0[0]:.2f} {load0[1]:.2f} {load0[2]:.2f}", flush=True)
    rows, shapes = [], {}
    kinds = args.cases.split(",")
    if "constructed" in kinds:
        for name, family, vox, support in constructed():
            shapes[name] = vox
            for seed in (int(s) for s in args.seeds.split(",")):
                rows.append(run_case(name, family, "-", vox, support, seed, args))
                print(rows[-1], flush=True)
    if "bricks" in kinds:
        for res in args.resolutions.split(","):
            for model in model_names(args.data, args.models):
                vox, _ = load(args.data, model, res)
                shapes[f"{model}_{res}"] = vox
                for support in args.supports.split(","):
                    seeds = args.bricks_seeds if res == "low" else args.medium_seeds
                    for seed in (int(s) for s in seeds.split(",")):
                        rows.append(run_case(f"{model}_{res}", "bricks", res, vox, support,
                                             seed, args))
                        print(rows[-1], flush=True)
    with open(args.out / "cases.csv", "w", newline="") as f:
        w = csv.DictWriter(f, FIELDS)
        w.writeheader()
        w.writerows(rows)

    failing = [r for r in rows if r["stable"] is False]
    procs, hol = [], []
    with tempfile.TemporaryDirectory() as tmp:
        seen = set()
        for r in failing:
            if len(procs) >= args.process_cases:
                break
            if (r["case"], r["support"]) in seen:  # one seed per case and support
                continue
            seen.add((r["case"], r["support"]))
            path = Path(tmp) / f"{r['case']}.npy"
            np.save(path, shapes[r["case"]])
            base = ["--support", r["support"], "--seed", str(r["seed"]),
                    "--physics-time", str(args.physics_time)]
            wall, rec = process_wall(path, base, args.runs)
            wall_s, rec_s = process_wall(path, base + ["--stable", "--stable-time",
                                                       str(args.stable_time)], args.runs)
            procs.append({"case": r["case"], "support": r["support"], "seed": r["seed"],
                          "wall": wall, "wall_stable": wall_s, "stable": rec.get("stable"),
                          "stable_stable": rec_s.get("stable"), "bricks": rec.get("bricks"),
                          "bricks_stable": rec_s.get("bricks"),
                          "result": rec_s.get("stable_search", {}).get("result")})
            print(procs[-1], flush=True)
        for model in filter(None, args.overhead_models.split(",")):
            for res in args.resolutions.split(","):
                path = Path(tmp) / f"{model}_{res}.npy"
                np.save(path, load(args.data, model, res)[0])
                base = ["--support", "table", "--physics-time", str(args.physics_time)]
                wall, rec = process_wall(path, base, args.runs)
                wall_s, rec_s = process_wall(path, base + ["--stable", "--stable-time",
                                                           str(args.stable_time)], args.runs)
                procs.append({"case": f"{model}_{res}", "support": "table", "seed": 0,
                              "wall": wall, "wall_stable": wall_s,
                              "stable": rec.get("stable"),
                              "stable_stable": rec_s.get("stable"),
                              "bricks": rec.get("bricks"), "bricks_stable": rec_s.get("bricks"),
                              "result": rec_s.get("stable_search", {}).get("result")})
                print(procs[-1], flush=True)
        done = set()
        # hollow K=1 needs an interior: the larger failing shapes (4 wide and more)
        for r in sorted(failing, key=lambda r: -r["voxels"]):
            if len(done) >= args.hollow_cases:
                break
            if r["family"] in ("bricks", "tip") or r["case"] in done:
                continue
            done.add(r["case"])
            path = Path(tmp) / f"{r['case']}.npy"
            np.save(path, shapes[r["case"]])
            base = ["--support", r["support"], "--seed", str(r["seed"]),
                    "--physics-time", str(args.physics_time)]
            for label, extra in (("--stable", ["--stable", "--stable-time",
                                               str(args.stable_time)]),
                                 ("--hollow 1 --stable", ["--hollow", "1", "--stable"])):
                wall, rec = process_wall(path, base + extra, 1)
                hol.append({"case": r["case"], "support": r["support"], "command": label,
                            "stable": rec.get("stable"), "bricks": rec.get("bricks"),
                            "built": rec.get("voxels") if "hollow" not in rec
                            else rec["hollow"].get("built_voxels"), "wall": wall})
                print(hol[-1], flush=True)
    for name, part in (("processes.csv", procs), ("hollow.csv", hol)):
        if part:
            with open(args.out / name, "w", newline="") as f:
                w = csv.DictWriter(f, list(part[0]))
                w.writeheader()
                w.writerows(part)
    load1 = os.getloadavg()
    text = summary_tables(rows, procs, hol)
    print(text)
    print(f"load average at the end: {load1[0]:.2f} {load1[1]:.2f} {load1[2]:.2f}")
    (args.out / "tables.md").write_text(
        f"Load average at start {load0[0]:.2f}, at the end {load1[0]:.2f}.\n\n{text}\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
