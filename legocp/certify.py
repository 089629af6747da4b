"""The default search: improve the layout until its gap to a sound bound is certified small.

``legocp solve`` without ``--fast`` or ``--time-limit`` runs the window search and the
brick bounds under one :class:`legocp.budget.WorkBudget` and stops as soon as the
*certified gap* ``(bricks - bound) / bricks`` reaches its target, or when the budget is
spent: the rule of :func:`default_rule` by size (low: 1 % or proven optimal in about 3 s;
medium: 3 % in about 15 s; high: 5 % in about 60 s; seconds of a quiet machine of this
kind, spent as work, so that the answer does not depend on the load).

Steps, each charged to the budget, each stopping the run once the target is met:

1. the quick search (:func:`legocp.lns.exact_lns` with ``--fast``'s work), against the
   fast per-layer bound;
2. up to :data:`legocp.exact.whole.MAX_WHOLE_VOXELS` voxels with one component per
   island: :func:`legocp.exact.whole.prove_optimal` (the per-layer minimum tilings, the
   window search from them, the connected bound's rounds), which proves most low models
   optimal;
3. larger, or when 2. did not reach the target: the per-layer LP bound
   (:func:`legocp.bounds.layer_lp_bound`) within a share of the budget, then the window
   search with the rest, stopping at the first layout within the target of the bound.

The bound reported is the largest sound one known, with its kind (``layers-fast``,
``layers-lp``, ``layers``, ``connected``, ``whole``).
"""

from __future__ import annotations

import math
import time

import numpy as np

from .budget import WorkBudget
from .layout import Layout
from .outcome import WindowOutcome

__all__ = ["DEFAULT_RULES", "default_rule", "certified_search", "LP_SHARES", "lp_share",
           "WALL_CAP"]

#: ``(voxels up to, stop gap, goal gap, budget seconds)``: the default rule by size. Low
#: models stop only on a proof of optimality (most are proven in a second or two), their
#: goal being 1 %; medium ones stop at 3 %, high ones at 5 %. The budgets are work
#: (seconds of a quiet machine of this kind, :mod:`legocp.budget`) for the search and
#: the bounds, under the whole command's 3, 15 and 60 s, which also imports, loads,
#: warm-starts, analyses and writes (about 1 CPU second at low: ``--fast``'s whole
#: process).
DEFAULT_RULES = ((5_000, 0.0, 0.01, 2.0), (50_000, 0.03, 0.03, 13.0),
                 (math.inf, 0.05, 0.05, 55.0))

#: The share of the budget the per-layer LP bound may take (step 3), by size: ``(voxels
#: up to, share)``. Up to medium all of it: there a region's LP raises the bound by about
#: 20 bricks a second of work, and the window search lowers the bricks by far fewer at
#: that stage (pierrot medium: the gap 7.0 % with the whole LP against 8.7 % with 0.6 of
#: the budget). At high 0.6 as before: its regions' LPs could take 40-48 of the 55 s of
#: work (3_holes, armadillo, kitten), and that trade is not measured there.
LP_SHARES = ((50_000, 1.0), (math.inf, 0.6))


def lp_share(n_voxels: int) -> float:
    """The share of the budget left that step 3's LP bound may take (:data:`LP_SHARES`).

    >>> lp_share(14000), lp_share(130000)
    (1.0, 0.6)
    """
    return next(share for limit, share in LP_SHARES if n_voxels <= limit)

#: The budget's cap, in multiples of its seconds (plus 5 s) of this process's CPU time
#: (not the wall clock, which a loaded machine stretches: see :class:`WorkBudget`): only
#: a runaway or a machine many times slower than this kind reaches it; the result then
#: says so (``wall_capped``), since that answer depends on the clock.
WALL_CAP = 30.0


def default_rule(n_voxels: int) -> tuple[float, float, float]:
    """``(stop gap, goal gap, budget seconds)`` for a shape of ``n_voxels``.

    >>> default_rule(1700), default_rule(14000), default_rule(130000)
    ((0.0, 0.01, 2.0), (0.03, 0.03, 13.0), (0.05, 0.05, 55.0))
    """
    for limit, target, goal, seconds in DEFAULT_RULES:
        if n_voxels <= limit:
            return target, goal, seconds
    raise AssertionError("unreachable")  # pragma: no cover - the last limit is infinite


def _gap(bricks: int, bound: int) -> float:
    return (bricks - bound) / bricks if bricks else 0.0


def certified_search(voxels: np.ndarray, layout: Layout, *, target: float, seconds: float,
                     seed: int = 0, workers: int = 1, progress=None, warm: str = "op",
                     fast_seconds: float | None = None, fast_bound: int = 0,
                     wall: float | None = None, labels=None, goal: float | None = None,
                     **window_options
                     ) -> WindowOutcome:
    """Improve ``layout`` until its certified gap is at most ``target`` or ``seconds`` of
    work are spent (:mod:`legocp.budget`; ``wall``: the clock instead, nondeterministic).

    ``fast_bound`` is a bound already known (the fast per-layer one); ``fast_seconds``
    the quick search's work (default :func:`legocp.lns.auto_time_limit`). Returns the
    search's outcome with, in its stats, ``certified_bricks_bound``,
    ``certified_bound_kind``, ``proven_optimal``, ``certified_gap_percent``,
    ``target_gap_percent``, ``goal_gap_percent``, ``gap_reached`` (within ``goal``,
    default ``target``) and the budget's record.
    """
    goal = target if goal is None else goal
    from .graphs import owner_components
    from .lns import auto_time_limit, exact_lns
    from .regions import island_labels

    t0 = time.perf_counter()
    n = int(np.count_nonzero(voxels))
    # with ``wall`` (--time-limit): that many seconds of work and of the clock, whichever
    # ends first (CP-SAT's limits come from the work left, so no solve runs far past it)
    budget = WorkBudget(seconds if wall is None else wall,
                        wall=(WALL_CAP * seconds + 5.0) if wall is None else wall,
                        cpu_cap=wall is None)
    islands = island_labels(voxels)[0]
    fast = auto_time_limit(n) if fast_seconds is None else float(fast_seconds)
    stats: dict = {}
    bound, kind = int(fast_bound), "layers-fast"

    def stop_at() -> tuple[int, int]:
        # the most bricks a layout with one component per island may have within target
        return islands, int(math.floor(bound / (1.0 - target) + 1e-9)) if target < 1 else n

    def search(start: Layout, work: float) -> WindowOutcome:
        return exact_lns(voxels, start, budget=budget, work=work, seed=seed, workers=workers,
                         progress=progress, warm=warm, connect_extra=True, labels=labels,
                         stop_at=stop_at(), **window_options)

    # 1. the quick search
    out = search(layout, min(fast, budget.left()))
    stats.update(out.stats)
    best = out.layout
    optimal = False
    comps = int(owner_components(best.owner, best.n_bricks)[0])

    def done() -> bool:
        return optimal or (comps == islands and _gap(best.n_bricks, bound) <= target) \
            or budget.exhausted() or out.interrupted

    # 2. low: the whole-shape certificate (tilings, window search from them, cut rounds)
    from .exact.whole import MAX_WHOLE_VOXELS, prove_optimal

    whole = False
    if not done() and n <= MAX_WHOLE_VOXELS and labels is None:
        whole = True
        if progress:
            progress("certificate: per-layer tilings and connected bound")
        try:
            po = prove_optimal(voxels, best, workers=workers, seed=seed, budget=budget,
                               target=target, repair_first=fast, brick_bound=bound)
        except KeyboardInterrupt:
            out.interrupted = True
        else:
            best = po.layout
            comps = int(owner_components(best.owner, best.n_bricks)[0])
            if po.bricks_bound is not None and po.bricks_bound > bound:
                bound = int(po.bricks_bound)
                kind = po.stats.get("bound_kind") or kind
            optimal = bool(po.optimal)
            stats.update({"whole_status": po.status, "whole_improved": po.improved,
                          "whole_seconds": round(po.seconds, 4)})
    # 3. the per-layer LP bound (unless 2. has solved every region's LP already: the
    # connected bound's first step), then the search with what is left
    if not done():
        if not whole:
            if progress:
                progress("certificate: per-layer LP bound")
            from .bounds import layer_lp_bound

            lp_budget = WorkBudget(lp_share(n) * budget.left(), wall=budget.wall,
                                   cpu_cap=wall is None)
            lp = layer_lp_bound(voxels, lp_budget)
            budget.charge("lp", region_work=lp_budget.used)
            stats.update({"lp_regions": lp["lp_regions"],
                          "lp_regions_total": lp["regions"]})
            if lp["bound"] > bound:
                bound, kind = int(lp["bound"]), "layers-lp"
            if comps == islands and best.n_bricks <= bound:
                optimal = True
        while not done():
            before = budget.used
            more = search(best, budget.left())
            best = more.layout
            comps = int(owner_components(best.owner, best.n_bricks)[0])
            out.interrupted = more.interrupted
            for k in ("windows_tried", "windows_accepted", "windows_improved",
                      "greedy_windows_tried", "greedy_windows_accepted"):
                stats[k] = stats.get(k, 0) + more.stats.get(k, 0)
            if budget.used - before < 1e-3 or more.stats.get("target_reached"):
                break  # nothing more to do, or the target is met
    bound = min(bound, best.n_bricks) if comps == islands else bound
    optimal = optimal or (comps == islands and best.n_bricks <= bound)
    gap = _gap(best.n_bricks, bound)
    stats.update({"bricks": best.n_bricks, "components": comps,
                  "certified_bricks_bound": int(bound) if comps == islands else None,
                  "certified_bound_kind": kind if comps == islands else None,
                  "proven_optimal": bool(optimal),
                  "certified_gap_percent": round(100 * gap, 2) if comps == islands else None,
                  "target_gap_percent": round(100 * target, 2),
                  "goal_gap_percent": round(100 * goal, 2),
                  "gap_reached": bool(comps == islands and gap <= goal + 1e-12),
                  "certify_seconds": round(time.perf_counter() - t0, 4),
                  **budget.record()})
    return WindowOutcome(best, stats, out.interrupted)
