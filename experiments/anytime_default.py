"""Anytime curves of the default solve: the best connected layout and the best bound
against CPU seconds (and work), one BRICKS model per resolution.

Usage::

    python experiments/anytime_default.py [--data DIR] [--runs low:kitten,medium:kitten,
        high:kitten] [--factors 1] [--seed 0] [--out experiments/reports/default/anytime.png]
        [--replot]

Each run is ``legocp.solve.solve`` as ``legocp solve`` runs it (OP warm start, the
certified search of :mod:`legocp.certify`; no physics), in this process, with the rule's
work budget times each of ``--factors`` (``1``: the default itself). The run is
instrumented from outside, without changing what it does: every layout the window
searches note (:class:`legocp.lns._Search`), the per-layer LP bound
(:func:`legocp.bounds.layer_lp_bound`), the connected bound
(:func:`legocp.bounds.connected_brick_bound`) and the certified search's start and end
are recorded with the process's CPU seconds since the solve began, the wall clock and
the work charged to the run's budget (:mod:`legocp.budget`). The curves are the fewest
bricks of a layout with one component per island found so far and the largest bound
proven so far (a lower bound on every such layout's bricks). Writes the PNG, and the
points as a CSV beside it; ``--replot`` redraws the PNG from the CSV.
"""

from __future__ import annotations

import csv
import os
import sys
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from common import load, parser  # noqa: E402

FIELDS = ["model", "resolution", "factor", "voxels", "event", "cpu", "wall", "work",
          "bricks", "components", "bound", "kind", "load"]


class Recorder:
    """The points of one run: what was found, when (CPU, wall, work)."""

    def __init__(self):
        self.rows: list[dict] = []
        self.main = None  # the run's WorkBudget (the first the certified search makes)
        self.cpu0 = self.wall0 = 0.0
        self.base: dict = {}

    def start(self, **base) -> None:
        self.main = None
        self.cpu0, self.wall0 = time.process_time(), time.perf_counter()
        self.base = base

    def add(self, event: str, *, work: float | None = None, **values) -> None:
        if work is None:
            work = 0.0 if self.main is None else self.main.used
        self.rows.append({**self.base, "event": event,
                          "cpu": round(time.process_time() - self.cpu0, 4),
                          "wall": round(time.perf_counter() - self.wall0, 4),
                          "work": round(work, 4), "bricks": "", "components": "",
                          "bound": "", "kind": "", **values})


REC = Recorder()


def instrument() -> None:
    """Wrap the stages the default calls so that each reports to :data:`REC`."""
    import legocp.bounds as bounds
    import legocp.certify as certify
    import legocp.lns as lns

    class RecordedBudget(certify.WorkBudget):
        def __init__(self, *a, **kw):
            super().__init__(*a, **kw)
            if REC.main is None:
                REC.main = self

    certify.WorkBudget = RecordedBudget

    note = lns._Search._note

    def _note(self, components, bricks):
        note(self, components, bricks)
        REC.add("layout", bricks=int(bricks), components=int(components))

    lns._Search._note = _note

    lp = bounds.layer_lp_bound

    def layer_lp_bound(voxels, budget=None, *a, **kw):
        r = lp(voxels, budget, *a, **kw)
        extra = 0.0 if budget is None or budget is REC.main else budget.used
        REC.add("bound", work=(0.0 if REC.main is None else REC.main.used) + extra,
                bound=int(r["bound"]), kind="layers-lp")
        return r

    bounds.layer_lp_bound = layer_lp_bound

    cb = bounds.connected_brick_bound

    def connected_brick_bound(*a, **kw):
        r = cb(*a, **kw)
        REC.add("bound", bound=int(r["layer_bound"]), kind="layers")
        REC.add("bound", bound=int(r["bound"]), kind="connected")
        return r

    bounds.connected_brick_bound = connected_brick_bound

    search = certify.certified_search

    def certified_search(voxels, layout, **kw):
        from legocp.graphs import owner_components

        REC.add("warm", bricks=layout.n_bricks,
                components=int(owner_components(layout.owner, layout.n_bricks)[0]))
        REC.add("bound", bound=int(kw.get("fast_bound", 0)), kind="layers-fast")
        out = search(voxels, layout, **kw)
        s = out.stats
        REC.add("end", bricks=s["bricks"], components=s["components"],
                bound="" if s["certified_bricks_bound"] is None
                else s["certified_bricks_bound"], kind=s["certified_bound_kind"] or "")
        return out

    certify.certified_search = certified_search


def run(vox: np.ndarray, factor: float, seed: int) -> dict:
    """One default solve with the rule's budgets times ``factor``; its summary."""
    import legocp.certify as certify
    from legocp.solve import solve

    rules = certify.DEFAULT_RULES
    certify.DEFAULT_RULES = tuple((v, t, g, s * factor) for v, t, g, s in rules)
    try:
        res = solve(vox, windows="exact", certify=True, physics=None, seed=seed)
    finally:
        certify.DEFAULT_RULES = rules
    return res.summary()


def curves(rows: list[dict], islands: int | None = None):
    """``(cpu, best bricks)`` and ``(cpu, best bound)`` step points of one run."""
    bricks, bound = [], []
    best_b, best_l = None, None
    for r in rows:
        t = float(r["cpu"])
        if r["bricks"] != "" and r["event"] in ("warm", "layout", "end") and (
                islands is None or int(r["components"]) == islands):
            b = int(r["bricks"])
            if best_b is None or b < best_b:
                best_b = b
                bricks.append((t, b))
        if r["bound"] != "":
            v = int(r["bound"])
            if best_l is None or v > best_l:
                best_l = v
                bound.append((t, v))
    return bricks, bound


def plot(rows: list[dict], out: Path) -> None:
    keys = list(dict.fromkeys((r["resolution"], r["model"]) for r in rows))
    cols = len(keys) if len(keys) <= 3 else 2
    n_rows = -(-len(keys) // cols)
    fig, axes = plt.subplots(n_rows, cols, figsize=(5.6 * cols, 4.4 * n_rows), squeeze=False)
    for ax in axes.ravel()[len(keys):]:
        ax.axis("off")
    for ax, (res, model) in zip(axes.ravel(), keys):
        top, bottom, warm = 0, None, []
        part = [r for r in rows if r["resolution"] == res and r["model"] == model]
        factors = list(dict.fromkeys(r["factor"] for r in part))
        for factor, style in zip(factors, ("-", "--", ":")):
            rs = [r for r in part if r["factor"] == factor]
            end = [r for r in rs if r["event"] == "end"][-1]
            islands = int(end["components"])
            b, lb = curves(rs, islands)
            t_end = float(end["cpu"])
            # the scale: from the lowest bound to above the quick search's first layouts
            # (the OP warm start, often far above, is named in the legend instead)
            warm += [int(r["bricks"]) for r in rs if r["event"] == "warm"][:1]
            top = max(top, int(end["bricks"]) * 1.12)
            if lb:
                bottom = min(bottom or lb[0][1], lb[0][1])
            label = "default" if float(factor) == 1 else f"{float(factor):g} x budget"
            if b:
                ax.step([t for t, _ in b] + [t_end], [v for _, v in b] + [b[-1][1]],
                        where="post", color="tab:blue", ls=style,
                        label=f"bricks ({label})")
            if lb:
                ax.step([t for t, _ in lb] + [t_end], [v for _, v in lb] + [lb[-1][1]],
                        where="post", color="tab:orange", ls=style,
                        label=f"bound ({label})")
            gap = ("" if end["bound"] == "" else
                   f", gap {100 * (int(end['bricks']) - int(end['bound'])) / int(end['bricks']):.2f} %")
            ax.plot([t_end], [int(end["bricks"])], "o", color="tab:blue", ms=4)
            ax.annotate(f"{end['bricks']} bricks{gap}\n{t_end:.1f} CPU s, "
                        f"{float(end['work']):.1f} s work", (t_end, int(end["bricks"])),
                        textcoords="offset points", xytext=(-8, 8), ha="right",
                        fontsize=7, color="tab:blue")
        if bottom is not None:
            ax.set_ylim(bottom * 0.97, top)
        if warm and max(warm) > top:
            ax.plot([], [], " ", label=f"OP warm start: {max(warm)} bricks (off scale)")
        ax.set_xlabel("CPU seconds of the solve (warm start included)")
        ax.set_ylabel("bricks")
        ax.set_title(f"{model} {res} ({part[0]['voxels']} voxels)")
        ax.legend(loc="upper right", fontsize=7)
    fig.suptitle("legocp solve (the default): best connected layout and best bound", fontsize=10)
    fig.tight_layout()
    fig.savefig(out, dpi=110)


def main(argv=None) -> int:
    ap = parser(__doc__, seed=0, out=Path("experiments/reports/default/anytime.png"))
    ap.add_argument("--runs", default="low:kitten,medium:kitten,high:kitten",
                    help="resolution:model pairs, comma separated")
    ap.add_argument("--factors", default="1",
                    help="multiples of the rule's work budget, a run each")
    ap.add_argument("--replot", action="store_true")
    args = ap.parse_args(argv)
    csv_path = args.out.with_suffix(".csv")
    rows = list(csv.DictReader(csv_path.open())) if csv_path.exists() else []
    if not args.replot:
        instrument()
        args.out.parent.mkdir(parents=True, exist_ok=True)
        from legocp.warm import op_warm_start

        op_warm_start(np.ones((2, 2, 2), bool))  # imports before the first clock
        for pair in args.runs.split(","):
            res, model = pair.split(":")
            vox, _ = load(args.data, model, res)
            for factor in [float(f) for f in args.factors.split(",")]:
                rows = [r for r in rows if not (r["model"] == model and r["resolution"]
                                                == res and float(r["factor"]) == factor)]
                REC.rows = []
                REC.start(model=model, resolution=res, factor=factor,
                          voxels=int(vox.sum()), load=round(os.getloadavg()[0], 2))
                s = run(vox, factor, args.seed)
                rows += REC.rows
                print(f"{model} {res} x{factor:g}: {s['bricks']} bricks, bound "
                      f"{s.get('bricks_bound')} ({s.get('bound_kind')}), gap "
                      f"{s.get('gap_percent')} %, {REC.rows[-1]['cpu']} CPU s, "
                      f"{REC.rows[-1]['wall']} s wall, load {REC.base['load']}",
                      file=sys.stderr, flush=True)
                with csv_path.open("w", newline="") as fh:
                    w = csv.DictWriter(fh, FIELDS)
                    w.writeheader()
                    w.writerows(rows)
                plot(rows, args.out)
    plot(rows, args.out)
    print(f"written {args.out} and {csv_path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
