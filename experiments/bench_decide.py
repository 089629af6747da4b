"""Does the physics of a default solve decide? Verdicts of ``legocp solve --json`` per model.

Usage::

    python experiments/bench_decide.py [--data DIR] [--resolutions low,medium]
        [--models a,b] [--meshes DIR] [--volumes 0.7,7] [--random 6] [--seed 0]
        [--summarise] [--out experiments/reports/decide/decide]

Per case, one fresh default ``legocp solve FILE --json --quiet --seed S`` process, one at a
time: the BRICKS arrays at each resolution; with ``--meshes``, every ``*.obj`` there,
voxelized by the solve itself at each ``--volumes`` litre figure; with ``--random N``,
``N`` random shapes at each resolution (one island of a union of boxes and ellipsoids,
standing on the table, drawn from the seed: voxel counts near the BRICKS ones, never
tuned on). Records the verdict (``stable``,
``unstable`` or ``undecided``), which step decided (``physics_method``), the utilisation's
kind and figure, bricks, voxels, the analysis's and the whole process's wall clock and
CPU seconds (user + system of the child), and the load average at the start. Rows are
appended to ``OUT.csv`` (a case already there is skipped, so a rerun resumes); ``OUT.md``
is the summary, rewritten after every row (``--summarise``: only that).
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import numpy as np
from common import model_names, parser, read_rows, record_row, timed_run

from legocp.bench.jobs import find_arrays
from legocp.jsonio import loads_strict

FIELDS = ["case", "kind", "size", "seed", "voxels", "bricks", "components", "verdict",
          "physics_method", "utilisation_kind", "max_utilisation", "failing_joints",
          "physics_seconds", "wall", "cpu", "load", "exit"]

#: The voxel count a random shape aims at, per resolution (BRICKS: about 2,000, 15,000
#: and 130,000).
RANDOM_VOXELS = {"low": 2_000, "medium": 15_000, "high": 130_000}


def random_shape(rng: np.random.Generator, voxels: int) -> np.ndarray:
    """A union of random boxes and ellipsoids in a cube of about ``2.5 * voxels`` cells,
    grown until its largest 6-connected piece holds at least ``voxels`` of them; that
    piece, lowered to stand on the table (one island that touches the support, with the
    overhangs the union gives it)."""
    from scipy import ndimage

    side = max(8, round((2.5 * voxels) ** (1 / 3)))
    dims = (side, side, max(6, round(side * rng.uniform(0.6, 1.4))))
    grid = np.zeros(dims, bool)
    x, y, z = np.ogrid[:dims[0], :dims[1], :dims[2]]
    while True:
        c = rng.uniform(0, 1, 3) * dims
        r = rng.uniform(0.1, 0.35, 3) * dims
        if rng.random() < 0.5:
            part = ((x - c[0]) / r[0]) ** 2 + ((y - c[1]) / r[1]) ** 2 \
                + ((z - c[2]) / r[2]) ** 2 <= 1
        else:
            part = (abs(x - c[0]) <= r[0]) & (abs(y - c[1]) <= r[1]) & (abs(z - c[2]) <= r[2])
        grid |= part
        labels, n = ndimage.label(grid)
        sizes = np.bincount(labels.ravel())[1:]
        if n and sizes.max() >= voxels:
            piece = labels == 1 + int(sizes.argmax())
            bottom = int(np.flatnonzero(piece.any(axis=(0, 1)))[0])
            return np.roll(piece, -bottom, axis=2)


def verdict(line: dict) -> str:
    stable = line.get("stable")
    return "undecided" if stable is None else "stable" if stable else "unstable"


def run_one(path: Path, seed: int, extra: list[str]) -> dict:
    cmd = [sys.executable, "-m", "legocp.cli", "solve", str(path), "--json", "--quiet",
           "--seed", str(seed), *extra]
    proc, row = timed_run(cmd)
    if proc.returncode not in (0, 3, 4) or not proc.stdout.strip():
        return {**row, "verdict": "error: " + (proc.stderr.strip().splitlines() or [""])[-1]}
    s = loads_strict(proc.stdout.strip().splitlines()[-1])
    util = s.get("max_utilisation")
    return {**row, "voxels": s["voxels"], "bricks": s["bricks"],
            "components": s["components"], "verdict": verdict(s),
            "physics_method": s.get("physics_method"),
            "utilisation_kind": s.get("utilisation_kind"),
            "max_utilisation": None if util is None else round(util, 4),
            "failing_joints": s.get("failing_joints"),
            "physics_seconds": s.get("physics_seconds")}


def cases(args, tmp: Path):
    """(case, kind, size, path, extra solve options) of every case asked for."""
    arrays = find_arrays(args.data)
    resolutions = [r for r in args.resolutions.split(",") if r]
    for res in resolutions:
        for name in model_names(args.data, args.models):
            if (name, res) in arrays:
                yield name, "bricks", res, arrays[(name, res)][0], []
    if args.meshes:
        for litres in [v for v in args.volumes.split(",") if v]:
            for mesh in sorted(Path(args.meshes).glob("*.obj")):
                # a mesh that does not close is filled as it is: a case, not a refusal
                yield mesh.stem, "mesh", f"{litres} L", mesh, ["--volume", litres,
                                                               "--allow-open"]
    for res in resolutions:
        rng = np.random.default_rng([args.seed, list(RANDOM_VOXELS).index(res)])
        for i in range(args.random):
            path = tmp / f"random{i}_{res}.npy"
            np.save(path, random_shape(rng, RANDOM_VOXELS[res]))
            yield f"random{i}", "random", res, path, []


def summarise(rows: list[dict], out: Path) -> None:
    import statistics as st

    lines = ["# Verdicts of the default solve's physics", "",
             "| kind | size | cases | stable | unstable | undecided | errors | kind of "
             "figure (exact / upper-bound / not-measured) | physics s max | wall s median "
             "| wall s max | CPU s median | CPU s max | load |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    groups = sorted({(r["kind"], r["size"]) for r in rows})
    for kind, size in groups:
        rs = [r for r in rows if r["kind"] == kind and r["size"] == size]
        v = [r["verdict"] for r in rs]
        uk = [r.get("utilisation_kind") for r in rs]
        ps = [float(r["physics_seconds"]) for r in rs if r.get("physics_seconds")]
        walls = [float(r["wall"]) for r in rs]
        cpus = [float(r["cpu"]) for r in rs]
        loads = [float(r["load"]) for r in rs]
        lines.append(
            f"| {kind} | {size} | {len(rs)} | {v.count('stable')} | {v.count('unstable')} "
            f"| {v.count('undecided')} | {sum(x.startswith('error') for x in v)} | "
            f"{uk.count('exact')} / {uk.count('upper-bound')} / {uk.count('not-measured')} "
            f"| {max(ps, default=0):.2f} | {st.median(walls):.2f} | {max(walls):.2f} | "
            f"{st.median(cpus):.2f} | {max(cpus):.2f} | {min(loads):.1f}-{max(loads):.1f} |")
    lines += ["", "Per case:", "",
              "| case | kind | size | voxels | bricks | CC | verdict | decided by | figure "
              "(kind) | failing joints | physics s | wall s | CPU s | load | exit |",
              "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in sorted(rows, key=lambda r: (r["kind"], r["size"], r["case"])):
        lines.append(
            f"| {r['case']} | {r['kind']} | {r['size']} | {r.get('voxels')} | "
            f"{r.get('bricks')} | {r.get('components')} | {r['verdict']} | "
            f"{r.get('physics_method')} | {r.get('max_utilisation')} "
            f"({r.get('utilisation_kind')}) | {r.get('failing_joints')} | "
            f"{r.get('physics_seconds')} | {r['wall']} | {r['cpu']} | {r['load']} | "
            f"{r['exit']} |")
    out.with_suffix(".md").write_text("\n".join(lines) + "\n")


def main() -> None:
    ap = parser(__doc__, models="", resolutions="low,medium", seed=0,
                out=Path("experiments/reports/decide/decide"))
    ap.add_argument("--meshes", type=Path, default=None, metavar="DIR",
                    help="also every *.obj in DIR, voxelized by the solve (default: none)")
    ap.add_argument("--volumes", default="0.7,7",
                    help="comma separated litres for --meshes (default: 0.7,7)")
    ap.add_argument("--random", type=int, default=0, metavar="N",
                    help="also N random shapes per resolution (default: 0)")
    ap.add_argument("--summarise", action="store_true")
    args = ap.parse_args()
    out = args.out
    path, rows = read_rows(out)
    if not args.summarise:
        done = {(r["case"], r["kind"], r["size"], str(r["seed"])) for r in rows}
        with tempfile.TemporaryDirectory() as tmp:
            for case, kind, size, file, extra in cases(args, Path(tmp)):
                if (case, kind, size, str(args.seed)) in done:
                    continue
                row = {"case": case, "kind": kind, "size": size, "seed": args.seed,
                       **run_one(file, args.seed, extra)}
                record_row(path, FIELDS, row, rows)
                summarise(rows, out)
    summarise(rows, out)


if __name__ == "__main__":
    main()
