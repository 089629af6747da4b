"""The layered witness and its exact repair on prepared layouts: CPU and wall seconds.

For each layout JSON and support (table, plate), in one process, one after the other:
the witness of the previous commit (``--old PATH``: a copy of that witness.py, optional),
the witness alone, the repaired witness (:func:`legocp.physics.witness.repaired_witness`)
and, with ``--ipm``, the interior point feasibility LP over everything. A balanced answer
is checked again through the LP's own matrix (:func:`legocp.physics.lp.assemble`): the
worst brick's residual (``check``, units of T; stable needs <= 1e-5).

    .venv/bin/python experiments/reports/physics/witness/bench_witness.py \\
        --out rows.csv --ipm /tmp/s/kitten_high.json ...
"""

from __future__ import annotations

import argparse
import csv
import importlib.util
import sys
import time

import numpy as np

from legocp.graphs import components
from legocp.layout import read_layout
from legocp.physics.lp import assemble, solve_feasibility
from legocp.physics.model import contacts
from legocp.physics.witness import layered_witness, repaired_witness


def timed(f, *a, **k):
    c0, w0 = time.process_time(), time.perf_counter()
    r = f(*a, **k)
    return r, time.process_time() - c0, time.perf_counter() - w0


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("layouts", nargs="+")
    p.add_argument("--out", default="rows.csv")
    p.add_argument("--old", default="", help="a copy of the previous witness.py")
    p.add_argument("--ipm", action="store_true")
    p.add_argument("--time", type=float, default=60.0)
    a = p.parse_args()
    old = None
    if a.old:
        spec = importlib.util.spec_from_file_location("legocp.physics.witness_old", a.old)
        old = importlib.util.module_from_spec(spec)
        sys.modules[spec.name] = old
        spec.loader.exec_module(old)
    fields = ["layout", "support", "bricks", "old_cpu_s", "old_failing", "witness_cpu_s",
              "witness_failing", "repaired_cpu_s", "repaired_wall_s", "balanced",
              "repair_rounds", "max_utilisation", "check", "ipm_cpu_s", "ipm"]
    with open(a.out, "w", newline="") as fh:
        w = csv.DictWriter(fh, fields)
        w.writeheader()
        for path in a.layouts:
            lay, _ = read_layout(path)
            for sup in ("table", "plate"):
                c = contacts(lay, sup)
                z = lay.bricks[:, 2]
                row = {"layout": path.rsplit("/", 1)[-1].removesuffix(".json"),
                       "support": sup, "bricks": c.n_bricks}
                if old is not None:
                    wo, cpu, _ = timed(old.layered_witness, c, z, 0.98, a.time)
                    row.update(old_cpu_s=round(cpu, 2), old_failing=len(wo.failing))
                wl, cpu, _ = timed(layered_witness, c, z, 0.98, a.time)
                row.update(witness_cpu_s=round(cpu, 2), witness_failing=len(wl.failing))
                wr, cpu, wall = timed(repaired_witness, c, z, 0.98, a.time)
                row.update(repaired_cpu_s=round(cpu, 2), repaired_wall_s=round(wall, 2),
                           balanced=int(wr.balanced), repair_rounds=wr.repair_rounds)
                if wr.balanced:
                    _, A_eq, b_eq, *_ = assemble(c, np.zeros(c.n_bricks, np.int64))
                    x = np.concatenate([wr.press.ravel(), wr.pull])
                    res = np.abs(A_eq[:, :len(x)] @ x - b_eq).reshape(-1, 3).sum(axis=1)
                    assert wr.pull.min() >= 0 and wr.pull.max() <= 1 and wr.press.min() >= 0
                    row.update(max_utilisation=round(float(wr.joint_pull().max()), 4),
                               check=f"{res.max():.1e}")
                if a.ipm:
                    _, lab = components(lay)
                    sol, cpu, _ = timed(solve_feasibility, c, lab.astype(np.int64), 0.98,
                                        a.time)
                    verdict = ("undecided" if sol is None else
                               "stable" if (np.abs(sol.slack).sum(axis=1) <= 1e-5).all()
                               and (sol.over <= 1e-3).all() else "unstable")
                    row.update(ipm_cpu_s=round(cpu, 2), ipm=verdict)
                w.writerow(row)
                fh.flush()
                print(" ".join(f"{k}={v}" for k, v in row.items()), flush=True)


if __name__ == "__main__":
    main()
