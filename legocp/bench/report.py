"""The paper's evaluation regenerated from ``OUT/jobs.jsonl``: Tables 1-4, statistics, plots.

Every table cell reads ``ours (paper)``, the paper's value from :mod:`legocp.bench.paper`
or ``-`` where it has none. Averages follow the paper: a per-model average over the runs
first, then the mean over models; "best" is a model's run with the fewest
(components, bricks); an "all" row is the mean of the resolution rows.

* Table 1: initial layouts (``random``, ``op``): time, average and best bricks, components
  and SNC, % of runs in one component.
* Table 2: secondary components of all runs of Table 1 pooled: bricks and voxels per
  component, % with a voxel on the surface.
* Table 3: after reassembly (``*+heuristic``, ``*+exact``): reassembly time, bricks,
  components, SNC, iterations (heuristic) or windows (exact). The paper's values are its
  heuristic reassembly from the same starting layout.
* Table 4: total time, bricks and components against Brickr, as measured on this data and
  as the paper reports it.
* Statistics: paired t-tests (scipy) of time, bricks, components and SNC between random
  and OP starts, paired by model and resolution; two-way ANOVA of SNC on method and
  resolution with interaction (:func:`anova2`, sums of squares by least squares).
* Figures 6, 7, 9, 10, 12, 13, 14, 15 and 17 of the paper as PNG box plots.

>>> import numpy as np
>>> y = [1.0, 2.0, 3.0, 4.0, 2.0, 3.0, 4.0, 6.0]
>>> a = ["r", "r", "o", "o"] * 2
>>> b = ["low"] * 4 + ["high"] * 4
>>> t = anova2(y, a, b)
>>> round(t["method"]["ss"], 3), t["method"]["df"], round(t["residual"]["ss"], 3)
(10.125, 1, 3.5)
"""

from __future__ import annotations

import csv
import io
import math
import os
import platform
import time
import warnings
from pathlib import Path

import numpy as np

from ..layout import atomic_write_text
from ..outputs import write_bytes
from . import paper
from .jobs import latest_records, read_records
from ..jsonio import dumps

__all__ = ["load_rows", "table1", "table2", "table3", "table4", "statistics", "anova2",
           "FIGURES", "write_figures", "write_report", "INITIAL", "REASSEMBLY"]

INITIAL = ("random", "op")
REASSEMBLY = ("random+heuristic", "op+heuristic", "random+exact", "op+exact")
#: The starting layout of each method: the paper's row it is compared with.
START = {"random": "random", "op": "op", "random+heuristic": "random",
         "op+heuristic": "op", "random+exact": "random", "op+exact": "op"}
PAIRS = (("random", "op"), ("random+heuristic", "op+heuristic"),
         ("random+exact", "op+exact"))
_RES_ORDER = {r: i for i, r in enumerate(paper.RESOLUTIONS)}


# ---------------------------------------------------------------------------------------
# records


def load_rows(out_dir, jobs=None) -> tuple[list[dict], dict]:
    """Finished records of ``OUT/jobs.jsonl`` (of ``jobs`` only, when given), and counts:
    ``jobs``, ``ok``, ``timeout``, ``error``, ``missing``, ``ignored_lines``."""
    records, ignored = read_records(Path(out_dir) / "jobs.jsonl")
    latest = latest_records(records)
    if jobs is not None:
        latest = {j.key(): latest.get(j.key()) for j in jobs}
    rows = [r for r in latest.values() if r is not None and r.get("status") == "ok"]
    status = [r.get("status") if r else "missing" for r in latest.values()]
    info = {"jobs": len(latest), "ok": len(rows), "timeout": status.count("timeout"),
            "missing": status.count("missing"), "ignored_lines": ignored,
            "failed": [r for r in latest.values() if r and r.get("status") != "ok"]}
    info["error"] = len(info["failed"]) - info["timeout"]
    return rows, info


def _resolutions(rows) -> list[str]:
    return sorted({r["resolution"] for r in rows}, key=lambda r: (_RES_ORDER.get(r, 99), r))


def _methods(rows, among) -> list[str]:
    present = {r["method"] for r in rows}
    return [m for m in among if m in present]


def _by_model(rows, res, method) -> dict[str, list[dict]]:
    out: dict[str, list[dict]] = {}
    for r in rows:
        if r["resolution"] == res and r["method"] == method:
            out.setdefault(r["model"], []).append(r)
    return out


def _best(runs: list[dict]) -> dict:
    return min(runs, key=lambda r: (r["components"], r["bricks"], r["run"]))


def _mean(values) -> float:
    values = [v for v in values if v is not None]
    return float(np.mean(values)) if values else math.nan


def _model_mean(groups, fn) -> float:
    """Mean over models of the per-model mean of ``fn(run)``."""
    return _mean([_mean([fn(r) for r in runs]) for runs in groups.values()])


def _reassembly_time(r: dict) -> float:
    return r.get("reassembly_seconds") or (r["seconds"] - r["warm_seconds"])


# ---------------------------------------------------------------------------------------
# tables: each a list of row dicts plus the columns (key, header, format) to show


T1_COLUMNS = (("time", "Time s", "time"), ("avg_bricks", "Avg. bricks", ".1f"),
              ("best_bricks", "Best bricks", ".1f"), ("avg_cc", "Avg. CC", ".2f"),
              ("best_cc", "Best CC", ".2f"), ("avg_snc", "Avg. SNC", ".2f"),
              ("best_snc", "Best SNC", ".2f"), ("success", "% single", ".1f"))


def _all_row(rows: list[dict], columns, method: str, paper_values: dict | None) -> dict:
    out = {"resolution": "all", "method": method, "models": max(r["models"] for r in rows),
           "runs": sum(r["runs"] for r in rows)}
    for key, *_ in columns:
        out[key] = _mean([r[key] for r in rows])
        out[key + "_paper"] = (paper_values or {}).get(key)
    return out


def _with_all_rows(table, columns, methods, resolutions, overall: dict) -> list[dict]:
    """Append an "all" row per method when there is more than one resolution; it gets the
    paper's overall averages only when all three resolutions were run."""
    if len(resolutions) < 2:
        return table
    full = set(resolutions) == set(paper.RESOLUTIONS)
    for method in methods:
        rows = [r for r in table if r["method"] == method]
        if len(rows) == len(resolutions):
            table.append(_all_row(rows, columns, method,
                                  overall.get(method) if full else None))
    return table


def _per_method_table(rows: list[dict], kinds, columns, ours, reference) -> list[dict]:
    """One row per resolution and method of ``kinds`` present in ``rows``: the figures
    ``ours(runs by model, method)`` under ``columns``, each beside the paper's
    (``reference(resolution, method)``, a dict, as ``<key>_paper``)."""
    out = []
    for res in _resolutions(rows):
        for method in _methods(rows, kinds):
            g = _by_model(rows, res, method)
            if not g:
                continue
            figures, ref = ours(g, method), reference(res, method)
            row = {"resolution": res, "method": method, "models": len(g),
                   "runs": sum(len(v) for v in g.values())}
            for key, *_ in columns:
                row[key], row[key + "_paper"] = figures[key], ref.get(key)
            out.append(row)
    return out


def table1(rows: list[dict]) -> list[dict]:
    """The paper's Table 1 for the initial layouts (methods ``random`` and ``op``)."""
    def ours(g, method):
        best = {m: _best(runs) for m, runs in g.items()}
        return {"time": _model_mean(g, lambda r: r["seconds"]),
                "avg_bricks": _model_mean(g, lambda r: r["bricks"]),
                "best_bricks": _mean([b["bricks"] for b in best.values()]),
                "avg_cc": _model_mean(g, lambda r: r["components"]),
                "best_cc": _mean([b["components"] for b in best.values()]),
                "avg_snc": _model_mean(g, lambda r: r["snc"]),
                "best_snc": _mean([b["snc"] for b in best.values()]),
                "success": 100 * _model_mean(g, lambda r: float(r["components"] == 1))}

    out = _per_method_table(rows, INITIAL, T1_COLUMNS, ours,
                            lambda res, method: paper.TABLE1.get((res, method), {}))
    overall = {m: {"time": v["time"], "avg_bricks": v["bricks"], "avg_cc": v["cc"],
                   "avg_snc": v["snc"]} for (kind, m), v in paper.OVERALL.items()
               if kind == "initial"}
    return _with_all_rows(out, T1_COLUMNS, _methods(rows, INITIAL), _resolutions(rows),
                          overall)


T2_COLUMNS = (("secondary", "Secondary comps", ".0f"),
              ("bricks_per_component", "Bricks per comp.", ".2f"),
              ("voxels_per_component", "Voxels per comp.", ".2f"),
              ("surface", "% on surface", ".1f"))


def table2(rows: list[dict]) -> list[dict]:
    """The paper's Table 2: the secondary components of all initial-layout runs, pooled."""
    out = []
    for res in _resolutions(rows):
        for method in _methods(rows, INITIAL):
            runs = [r for r in rows if r["resolution"] == res and r["method"] == method]
            if not runs:
                continue
            count = sum(r["secondary_count"] for r in runs)
            per = (lambda k: sum(r[k] for r in runs) / count) if count else (lambda k: None)
            ref = paper.TABLE2.get((res, method), {})
            row = {"resolution": res, "method": method,
                   "models": len({r["model"] for r in runs}), "runs": len(runs),
                   "secondary": count, "secondary_paper": None,
                   "bricks_per_component": per("secondary_bricks"),
                   "voxels_per_component": per("secondary_voxels"),
                   "surface": None if not count else 100 * per("secondary_on_surface")}
            for key in ("bricks_per_component", "voxels_per_component", "surface"):
                row[key + "_paper"] = ref.get(key)
            out.append(row)
    return out


T3_COLUMNS = (("time", "Reassembly s", "time"), ("bricks", "Avg. bricks", ".1f"),
              ("cc", "Avg. CC", ".2f"), ("snc", "Avg. SNC", ".2f"),
              ("success", "% single", ".1f"), ("to_one", "Time to 1 CC s", "time"),
              ("iterations", "Iterations / windows", ".1f"))


def table3(rows: list[dict]) -> list[dict]:
    """The paper's Table 3: after reassembly (heuristic or exact), by starting layout."""
    def ours(g, method):
        heuristic = method.endswith("+heuristic")
        return {"time": _model_mean(g, _reassembly_time),
                "bricks": _model_mean(g, lambda r: r["bricks"]),
                "cc": _model_mean(g, lambda r: r["components"]),
                "snc": _model_mean(g, lambda r: r["snc"]),
                "success": 100 * _model_mean(g, lambda r: float(r["components"] == 1)),
                "to_one": _mean([r.get("time_to_one_component") for runs in g.values()
                                 for r in runs]),
                "iterations": _model_mean(g, lambda r: r.get(
                    "iterations" if heuristic else "windows_tried"))}

    out = _per_method_table(rows, REASSEMBLY, T3_COLUMNS, ours,
                            lambda res, method: paper.TABLE3.get((res, START[method]), {}))
    overall = {m: {"time": paper.OVERALL[("reassembly", START[m])]["time"],
                   "iterations": paper.OVERALL[("reassembly", START[m])]["iterations"]
                   if m.endswith("+heuristic") else None} for m in REASSEMBLY}
    return _with_all_rows(out, T3_COLUMNS, _methods(rows, REASSEMBLY), _resolutions(rows),
                          overall)


T4_COLUMNS = (("time", "Time s", "time"), ("bricks", "Bricks", ".1f"),
              ("components", "Conn. comp.", ".2f"), ("vs_brickr", "Bricks vs Brickr %", "+.1f"))


#: Brickr's per-model figures on the BRICKS voxelizations, next to the arrays (or their
#: parent folder): ``model,resolution,voxels,bricks_mean,components_mean,seconds_mean,runs``.
BRICKR_CSV = "brickr_measured.csv"


def find_brickr_csv(jobs) -> Path | None:
    """:data:`BRICKR_CSV` in the folder of the sweep's arrays or its parent, or None."""
    for job in jobs or ():
        folder = Path(job.fill).parent
        for candidate in (folder / BRICKR_CSV, folder.parent / BRICKR_CSV):
            if candidate.is_file():
                return candidate
        break
    return None


def read_brickr(path) -> dict[tuple[str, str], dict]:
    """``{(model, resolution): {"bricks", "components", "time"}}`` from a
    :data:`BRICKR_CSV` file (rows with a missing or non-numeric figure are skipped)."""
    out = {}
    with open(path, newline="", encoding="utf-8") as fh:
        for rec in csv.DictReader(fh):
            try:
                out[(rec["model"], rec["resolution"])] = {
                    "bricks": float(rec["bricks_mean"]),
                    "components": float(rec["components_mean"]),
                    "time": float(rec["seconds_mean"])}
            except (KeyError, TypeError, ValueError):
                continue
    return out


def table4(rows: list[dict], brickr: dict | None = None) -> list[dict]:
    """The paper's Table 4: the whole pipeline against Brickr (measured here; paper).

    Brickr is compared per model, on the models of this run that ``brickr`` (see
    :func:`read_brickr`) has: its row is the mean over those models, and each method's
    ``vs_brickr`` is its mean bricks over the same models against Brickr's. A model it
    lacks has no Brickr comparison (:func:`table4_models`), never an average of others.
    """
    brickr = brickr or {}
    out = []
    for res in _resolutions(rows):
        ref_b = paper.TABLE4.get((res, "brickr"), {})
        ref_op = paper.TABLE4.get((res, "op"), {})
        methods = [m for m in _methods(rows, REASSEMBLY) if _by_model(rows, res, m)]
        if not methods:
            continue
        ran = sorted({m for meth in methods for m in _by_model(rows, res, meth)})
        have = [m for m in ran if (m, res) in brickr]
        if have:
            out.append({"resolution": res, "method": "Brickr (measured here)",
                        "models": len(have), "runs": None,
                        "time": _mean(brickr[(m, res)]["time"] for m in have),
                        "time_paper": ref_b.get("time"),
                        "bricks": _mean(brickr[(m, res)]["bricks"] for m in have),
                        "bricks_paper": ref_b.get("bricks"),
                        "components": _mean(brickr[(m, res)]["components"] for m in have),
                        "components_paper": ref_b.get("components"),
                        "vs_brickr": None, "vs_brickr_paper": None})
        for method in methods:
            g = _by_model(rows, res, method)
            bricks = _model_mean(g, lambda r: r["bricks"])
            op_start = START[method] == "op"
            common = [m for m in g if (m, res) in brickr]
            ours = _mean(_mean(r["bricks"] for r in g[m]) for m in common)
            theirs = _mean(brickr[(m, res)]["bricks"] for m in common)
            row = {"resolution": res, "method": method, "models": len(g),
                   "runs": sum(len(v) for v in g.values()),
                   "time": _model_mean(g, lambda r: r["seconds"]),
                   "bricks": bricks, "components": _model_mean(g, lambda r: r["components"]),
                   "vs_brickr": 100 * (ours / theirs - 1) if common else None,
                   "brickr_models": len(common)}
            for key in ("time", "bricks", "components"):
                row[key + "_paper"] = ref_op.get(key) if op_start else None
            row["vs_brickr_paper"] = (100 * (ref_op["bricks"] / ref_b["bricks"] - 1)
                                      if op_start and ref_op and ref_b else None)
            out.append(row)
    return out


def table4_models(rows: list[dict], brickr: dict | None = None) -> list[dict]:
    """Per model, resolution and reassembly method: our mean bricks and components, and
    Brickr's on the same model where it has figures (else no Brickr value)."""
    brickr = brickr or {}
    out = []
    for res in _resolutions(rows):
        for method in _methods(rows, REASSEMBLY):
            for model, runs in sorted(_by_model(rows, res, method).items()):
                b = brickr.get((model, res))
                ours = _mean(r["bricks"] for r in runs)
                out.append({"model": model, "resolution": res, "method": method,
                            "runs": len(runs), "bricks": ours,
                            "components": _mean(r["components"] for r in runs),
                            "brickr_bricks": b["bricks"] if b else None,
                            "brickr_components": b["components"] if b else None,
                            "vs_brickr": 100 * (ours / b["bricks"] - 1) if b else None})
    return out


def _models_markdown(table: list[dict]) -> str:
    lines = ["| Model | Resolution | Method | Runs | Bricks | Conn. comp. | Brickr bricks | "
             "Brickr comp. | Bricks vs Brickr % |", "|" + "---|" * 9]
    for r in table:
        lines.append(f"| {r['model']} | {r['resolution']} | {r['method']} | {r['runs']} | "
                     f"{_fmt(r['bricks'], '.1f')} | {_fmt(r['components'], '.2f')} | "
                     f"{_fmt(r['brickr_bricks'], '.1f')} | "
                     f"{_fmt(r['brickr_components'], '.2f')} | "
                     f"{_fmt(r['vs_brickr'], '+.1f')} |")
    return "\n".join(lines)


# ---------------------------------------------------------------------------------------
# statistics


def anova2(y, a, b) -> dict:
    """Two-way ANOVA of ``y`` on factors ``a`` (method) and ``b`` (resolution) with their
    interaction: type II sums of squares from least-squares fits of dummy-coded models
    (equal to the textbook formulas on a balanced design; valid on unbalanced ones).

    Returns ``{"method" | "resolution" | "method x resolution" | "residual":
    {"ss", "df", "F", "p"}}``; a factor with one level has ``df`` 0 and ``p`` NaN.
    """
    from scipy.stats import f as f_dist

    y = np.asarray(y, dtype=float)
    a, b = np.asarray(a), np.asarray(b)
    n = len(y)

    def dummies(x):
        levels = sorted(set(x.tolist()))
        return np.column_stack([x == lv for lv in levels[1:]]).astype(float) if len(
            levels) > 1 else np.zeros((n, 0))

    da, db = dummies(a), dummies(b)
    dab = (np.column_stack([da[:, i] * db[:, j] for i in range(da.shape[1])
                            for j in range(db.shape[1])]) if da.shape[1] and db.shape[1]
           else np.zeros((n, 0)))

    def fit(*blocks):
        x = np.column_stack([np.ones(n), *blocks])
        beta, *_ = np.linalg.lstsq(x, y, rcond=None)
        resid = y - x @ beta
        return float(resid @ resid), int(np.linalg.matrix_rank(x))

    rss_full, rank_full = fit(da, db, dab)
    rss_ab, rank_ab = fit(da, db)
    rss_a, rank_a = fit(da)
    rss_b, rank_b = fit(db)
    df_e = n - rank_full
    mse = rss_full / df_e if df_e > 0 else math.nan
    out = {}
    for name, ss, df in (("method", rss_b - rss_ab, rank_ab - rank_b),
                         ("resolution", rss_a - rss_ab, rank_ab - rank_a),
                         ("method x resolution", rss_ab - rss_full, rank_full - rank_ab)):
        ss = max(ss, 0.0)
        if df > 0 and df_e > 0 and mse > 0:
            fval = (ss / df) / mse
            p = float(f_dist.sf(fval, df, df_e))
        else:
            fval = p = math.nan
        out[name] = {"ss": ss, "df": df, "F": fval, "p": p}
    out["residual"] = {"ss": rss_full, "df": df_e, "F": math.nan, "p": math.nan}
    return out


_QUANTITIES = {"time": None, "bricks": lambda r: r["bricks"],
               "components": lambda r: r["components"], "snc": lambda r: r["snc"]}


def statistics(rows: list[dict]) -> list[dict]:
    """Paired t-tests between random and OP starts (per-model means, paired by model and
    resolution), per resolution and pooled ("all"); then the two-way ANOVA of SNC."""
    from scipy.stats import ttest_rel

    out = []
    resolutions = _resolutions(rows)
    for a, b in PAIRS:
        if not (_methods(rows, [a]) and _methods(rows, [b])):
            continue
        comparison = f"{a} vs {b}"
        for quantity, fn in _QUANTITIES.items():
            if fn is None:
                fn = (lambda r: r["seconds"]) if a in INITIAL else _reassembly_time
            pairs = {}
            for res in resolutions:
                ga, gb = _by_model(rows, res, a), _by_model(rows, res, b)
                pairs[res] = [(_mean([fn(r) for r in ga[m]]), _mean([fn(r) for r in gb[m]]))
                              for m in sorted(set(ga) & set(gb))]
            pairs["all"] = [p for res in resolutions for p in pairs[res]]
            full = set(resolutions) == set(paper.RESOLUTIONS)
            for res in [*resolutions, "all"] if len(resolutions) > 1 else resolutions:
                xs = np.array(pairs[res], dtype=float).reshape(-1, 2)
                row = {"comparison": comparison, "test": "paired t", "quantity": quantity,
                       "resolution": res, "n": len(xs), "mean_a": math.nan,
                       "mean_b": math.nan, "statistic": math.nan, "p": math.nan}
                if len(xs):
                    row["mean_a"], row["mean_b"] = float(xs[:, 0].mean()), float(xs[:, 1].mean())
                if len(xs) >= 2 and np.ptp(xs[:, 0] - xs[:, 1]) > 0:
                    with warnings.catch_warnings():
                        warnings.simplefilter("ignore")
                        res_t = ttest_rel(xs[:, 0], xs[:, 1])
                    row["statistic"], row["p"] = float(res_t.statistic), float(res_t.pvalue)
                # the paper pooled all three resolutions: its "all" p only for the same
                row["paper_p"] = (paper.TESTS.get((comparison, quantity, res))
                                  if res != "all" or full else None)
                out.append(row)
        sub = [r for r in rows if r["method"] in (a, b)]
        table = anova2([r["snc"] for r in sub], [r["method"] for r in sub],
                       [r["resolution"] for r in sub])
        for factor, v in table.items():
            out.append({"comparison": f"anova {a}/{b}", "test": "two-way ANOVA of SNC",
                        "quantity": factor, "resolution": "all", "n": len(sub),
                        "mean_a": v["ss"], "mean_b": v["df"], "statistic": v["F"],
                        "p": v["p"],
                        "paper_p": paper.TESTS.get((f"anova {a}/{b}", factor, "all"))})
    return out


# ---------------------------------------------------------------------------------------
# figures


def _initial_runs(rows, fn):
    return {res: {m: [fn(r) for runs in _by_model(rows, res, m).values() for r in runs]
                  for m in _methods(rows, INITIAL)} for res in _resolutions(rows)}


def _initial_best(rows, fn):
    return {res: {m: [fn(_best(runs)) for runs in _by_model(rows, res, m).values()]
                  for m in _methods(rows, INITIAL)} for res in _resolutions(rows)}


def _reassembly_runs(rows, fn):
    return {res: {m: [fn(r) for runs in _by_model(rows, res, m).values() for r in runs]
                  for m in _methods(rows, REASSEMBLY)} for res in _resolutions(rows)}


def _per_secondary(r):
    return r["secondary_voxels"] / r["secondary_count"] if r["secondary_count"] else 0.0


#: ``(file name, paper figure caption, y label, data)``; data maps rows to
#: ``{resolution: {method: values}}``.
FIGURES = (
    ("figure06_components.png", "Figure 6: connected components per run",
     "components", lambda rows: _initial_runs(rows, lambda r: r["components"])),
    ("figure07_best_components.png",
     "Figure 7: components of each model's best run", "components",
     lambda rows: _initial_best(rows, lambda r: r["components"])),
    ("figure09_secondary_voxels_best.png",
     "Figure 9: total voxels in secondary components, best runs", "voxels",
     lambda rows: _initial_best(rows, lambda r: r["secondary_voxels"])),
    ("figure10_voxels_per_secondary_best.png",
     "Figure 10: average voxels per secondary component, best runs (0: none)", "voxels",
     lambda rows: _initial_best(rows, _per_secondary)),
    ("figure12_time.png", "Figure 12: time to build a layout, per run", "seconds",
     lambda rows: _initial_runs(rows, lambda r: r["seconds"])),
    ("figure13_bricks.png", "Figure 13: bricks per run", "bricks",
     lambda rows: _initial_runs(rows, lambda r: r["bricks"])),
    ("figure14_best_bricks.png", "Figure 14: bricks of each model's best run", "bricks",
     lambda rows: _initial_best(rows, lambda r: r["bricks"])),
    ("figure15_reassembly_time.png", "Figure 15: reassembly time per run", "seconds",
     lambda rows: _reassembly_runs(rows, _reassembly_time)),
    ("figure17_bricks_after_reassembly.png", "Figure 17: bricks after reassembly, per run",
     "bricks", lambda rows: _reassembly_runs(rows, lambda r: r["bricks"])),
)


def _boxplot(path: Path, title: str, ylabel: str, groups: dict) -> bool:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    groups = {res: {m: v for m, v in g.items() if v} for res, g in groups.items()}
    groups = {res: g for res, g in groups.items() if g}
    if not groups:
        return False
    width = sum(1.4 + 0.9 * len(g) for g in groups.values())
    fig = Figure(figsize=(max(width, 5.5), 4.2), layout="constrained")
    FigureCanvasAgg(fig)
    axes = np.atleast_1d(fig.subplots(1, len(groups), squeeze=False)[0])
    for ax, (res, g) in zip(axes, groups.items()):
        ax.boxplot(list(g.values()), showmeans=True)
        ax.set_xticks(range(1, len(g) + 1), list(g), rotation=20)
        ax.set_title(f"{res} resolution")
        ax.set_ylabel(ylabel)
        ax.grid(axis="y", alpha=0.3)
    fig.suptitle(title)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100)
    write_bytes(path, buf.getvalue())
    return True


def write_figures(rows: list[dict], folder) -> list[Path]:
    """The box plots of :data:`FIGURES` that have data, as PNGs in ``folder``."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    for name, title, ylabel, data in FIGURES:
        if _boxplot(folder / name, title, ylabel, data(rows)):
            written.append(folder / name)
    return written


# ---------------------------------------------------------------------------------------
# the report


def _fmt(value, fmt: str) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "-"
    if isinstance(value, str):
        return value
    if fmt == "time":
        return f"{value:.4f}" if abs(value) < 0.1 else f"{value:.3f}" if abs(
            value) < 10 else f"{value:.1f}"
    return format(value, fmt)


def _markdown(table: list[dict], columns) -> str:
    head = ["Resolution", "Method", "Models", "Runs"] + [h for _, h, _ in columns]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for row in table:
        cells = [row["resolution"], row["method"], _fmt(row["models"], "d"),
                 _fmt(row["runs"], "d")]
        cells += [f"{_fmt(row[k], f)} ({_fmt(row.get(k + '_paper'), f)})"
                  for k, _, f in columns]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _csv(table: list[dict]) -> str:
    buf = io.StringIO()
    if table:
        fields = list(dict.fromkeys(k for row in table for k in row))
        w = csv.DictWriter(buf, fieldnames=fields, lineterminator="\n")
        w.writeheader()
        for row in table:
            w.writerow({k: ("" if v is None or (isinstance(v, float) and math.isnan(v))
                            else dumps(v) if isinstance(v, dict) else v)
                        for k, v in row.items()})
    return buf.getvalue()


def _p(p) -> str:
    if p is None or (isinstance(p, float) and math.isnan(p)):
        return "-"
    return f"{p:.2g}"


def _stats_markdown(stats: list[dict]) -> str:
    tests = [s for s in stats if s["test"] == "paired t"]
    anova = [s for s in stats if s["test"] != "paired t"]
    lines = []
    if tests:
        lines += ["Paired t-tests (per-model means, paired by model and resolution):", "",
                  "| Comparison | Quantity | Resolution | Pairs | Mean A | Mean B | t | p "
                  "(paper) |", "|---|---|---|---|---|---|---|---|"]
        for s in tests:
            lines.append(f"| {s['comparison']} | {s['quantity']} | {s['resolution']} | "
                         f"{s['n']} | {_fmt(s['mean_a'], '.4g')} | {_fmt(s['mean_b'], '.4g')}"
                         f" | {_fmt(s['statistic'], '.3g')} | {_p(s['p'])} "
                         f"({s['paper_p'] or '-'}) |")
    if anova:
        lines += ["", "Two-way ANOVA of SNC on method and resolution with interaction "
                  "(type II sums of squares; one observation per run):", "",
                  "| Methods | Source | Runs | SS | df | F | p (paper) |",
                  "|---|---|---|---|---|---|---|"]
        for s in anova:
            lines.append(f"| {s['comparison'][6:]} | {s['quantity']} | {s['n']} | "
                         f"{_fmt(s['mean_a'], '.4g')} | {_fmt(s['mean_b'], 'd')} | "
                         f"{_fmt(s['statistic'], '.3g')} | {_p(s['p'])} "
                         f"({s['paper_p'] or '-'}) |")
    return "\n".join(lines) if lines else "No pair of methods to compare in this sweep."


_CAPTIONS = {
    1: "Initial layouts, averaged over models (each model: the mean of its runs). Time is "
       "the warm start alone. Best = each model's run with the fewest (components, bricks). "
       "% single = share of runs in one connected component.",
    2: "Secondary (non-maximal) components of all runs, pooled; % on surface = share with "
       "at least one voxel in the shell (`*_out.npy`). '-' in our cells: no secondary "
       "component at all.",
    3: "After reassembly. Time is the reassembly alone (Table 4 has the total). Paper "
       "values are its heuristic reassembly (Algorithm 2) from the same starting layout, "
       "shown beside our heuristic and exact rows alike. Iterations: the heuristic's "
       "windows (Algorithm 2 iterations); for exact, CP-SAT windows tried. Time to 1 CC: "
       "mean over the runs that became connected.",
    4: "The whole pipeline (warm start + reassembly) against Brickr [TSP13]. Brickr row: "
       "its per-model figures on these voxelizations (`brickr_measured.csv` of the data "
       "folder), averaged over the models of this run that it has (Models column; paper's "
       "Table 4 in brackets). Paper values for our rows are its OP row, given for "
       "OP-started methods only. Bricks vs Brickr: our mean bricks against Brickr's on "
       "the same models, model by model (paper: its OP against its Brickr); the per-model "
       "table below has each model, without a Brickr value where it has none.",
}


def _code_version() -> str:
    """The git commit of the legocp source, and how many of its files differ from it."""
    import subprocess

    root = Path(__file__).resolve().parents[2]
    try:
        head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=root, text=True,
                              capture_output=True, timeout=10)
        dirty = subprocess.run(["git", "status", "--porcelain", "--", "legocp"], cwd=root,
                               text=True, capture_output=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return "not a git checkout"
    if head.returncode:
        return "not a git checkout"
    changed = len(dirty.stdout.splitlines())
    return f"git {head.stdout.strip()}" + (f" with {changed} changed or new files under "
                                           f"legocp/" if changed else "")


def write_report(out_dir, jobs=None, meta: dict | None = None, brickr=None) -> list[Path]:
    """Write ``OUT/report.md``, ``OUT/table{1..4}.csv``, ``OUT/table4_models.csv``,
    ``OUT/statistics.csv``, ``OUT/runs.csv`` and ``OUT/figures/*.png`` from
    ``OUT/jobs.jsonl``. Returns the paths.

    ``brickr``: Brickr's per-model figures (:func:`read_brickr`), or a path to them;
    default: :data:`BRICKR_CSV` next to the jobs' arrays (:func:`find_brickr_csv`)."""
    out = Path(out_dir)
    rows, info = load_rows(out, jobs)
    if brickr is None:
        brickr = find_brickr_csv(jobs)
    brickr_path = brickr if isinstance(brickr, (str, os.PathLike)) else None
    brickr = read_brickr(brickr) if brickr_path is not None else (brickr or {})
    rows.sort(key=lambda r: (_RES_ORDER.get(r["resolution"], 99), r["model"], r["method"],
                             r["run"]))
    meta = dict(meta or {})
    tables = {1: (table1(rows), T1_COLUMNS), 2: (table2(rows), T2_COLUMNS),
              3: (table3(rows), T3_COLUMNS), 4: (table4(rows, brickr), T4_COLUMNS)}
    per_model = table4_models(rows, brickr)
    stats = statistics(rows)
    written = []
    for n, (table, _) in tables.items():
        atomic_write_text(out / f"table{n}.csv", _csv(table))
        written.append(out / f"table{n}.csv")
    atomic_write_text(out / "table4_models.csv", _csv(per_model))
    written.append(out / "table4_models.csv")
    atomic_write_text(out / "statistics.csv", _csv(stats))
    atomic_write_text(out / "runs.csv", _csv(rows))
    written += [out / "statistics.csv", out / "runs.csv"]
    figures = write_figures(rows, out / "figures")
    written += figures

    models = sorted({r["model"] for r in rows})
    methods = sorted({r["method"] for r in rows})
    lines = ["# legocp bench: the paper's evaluation on BRICKS", "",
             f"Generated {time.strftime('%Y-%m-%d %H:%M:%S %z')} by legocp "
             f"{rows[0]['legocp'] if rows else '-'}; Python {platform.python_version()}, "
             f"{os.cpu_count()} cores, {platform.machine()}.", ""]
    meta.setdefault("code", _code_version())
    for key, value in meta.items():
        lines.append(f"- {key}: {value}")
    lines += [f"- models: {len(models)} ({', '.join(models)})",
              f"- resolutions: {', '.join(_resolutions(rows)) or '-'}; methods: "
              f"{', '.join(methods) or '-'}",
              f"- jobs: {info['jobs']} in this sweep, {info['ok']} finished, "
              f"{info['timeout']} timed out, {info['error']} failed, {info['missing']} not "
              f"run yet; {info['ignored_lines']} unreadable lines ignored in jobs.jsonl", "",
              f"**Cells read `ours (paper)`; `-` where there is no value.** The paper averages "
              f"its {paper.MODELS} models; this data has {len(models)}, so averages are over "
              f"different model sets (and a different machine: times are not comparable "
              f"one to one).", ""]
    titles = {1: "Table 1: initial layouts, random vs OP",
              2: "Table 2: secondary components of the initial layouts",
              3: "Table 3: after reassembly", 4: "Table 4: against Brickr"}
    for n, (table, columns) in tables.items():
        lines += [f"## {titles[n]}", "", _CAPTIONS[n], ""]
        lines.append(_markdown(table, columns) if table else
                     "No runs of the methods this table needs in this sweep.")
        lines += ["", f"CSV: `table{n}.csv`", ""]
        if n == 4 and per_model:
            lacking = sorted({r["model"] for r in per_model if r["brickr_bricks"] is None})
            lines += ["Per model (Brickr: " + (f"`{brickr_path}`" if brickr_path else
                      "its per-model figures") + "; " +
                      (f"no Brickr figures for {', '.join(lacking)}" if lacking else
                       "every model has Brickr figures") + "):", "",
                      _models_markdown(per_model), "", "CSV: `table4_models.csv`", ""]
    lines += ["## Statistics", "", _stats_markdown(stats), "",
              "Paper (section 5.1): time p = 2.2e-10 (pooled); SNC p = .007 pooled, 8e-8 low, "
              ".34 medium, 2e-9 high; ANOVA of SNC: method, resolution and interaction all "
              "p < .05. Section 5.2, after heuristic reassembly: SNC p = .07; the starting "
              "layout matters only with the resolution (interaction). With one resolution "
              "the ANOVA's resolution and interaction rows are `-`.", "",
              "CSV: `statistics.csv` (for ANOVA rows, `mean_a` is the sum of squares and "
              "`mean_b` the degrees of freedom)", "", "## Figures", ""]
    for name, title, *_ in FIGURES:
        if out / "figures" / name in figures:
            lines += [f"![{title}](figures/{name})", "", f"*{title}*", ""]
        else:
            lines += [f"*{title}: no data in this sweep.*", ""]
    if info["failed"]:
        lines += ["## Jobs not finished", "", "| Model | Resolution | Method | Run | Status "
                  "| Message |", "|---|---|---|---|---|---|"]
        for r in info["failed"]:
            lines.append(f"| {r['model']} | {r['resolution']} | {r['method']} | {r['run']} | "
                         f"{r['status']} | {str(r.get('error', '')).replace('|', '/')} |")
        lines.append("")
    atomic_write_text(out / "report.md", "\n".join(lines))
    written.insert(0, out / "report.md")
    return written
