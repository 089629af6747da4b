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
   With two threads (``threads``; the CLI's default, ``--workers 1`` for one), where
   step 2 does not apply, that LP bound runs instead beside the search from the start,
   with a budget of its own, in lock-step of work (:mod:`legocp.beside`).

The bound reported is the largest sound one known, with its kind (``layers-fast``,
``layers-lp``, ``layers``, ``connected``, ``whole``). A coloured search (``labels``:
allowed-colour masks or labels) is certified against the bounds over the colour-legal
placements (:func:`legocp.bounds.layer_lp_bound` with ``colour``, in turn or beside),
kinds ``layers-fast-colour`` (when ``fast_bound`` is the coloured fast bound:
``fast_colour``) and ``layers-lp-colour``.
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
                     threads: int = 1, fast_colour: bool = False, start_work: float = 0.0,
                     **window_options
                     ) -> WindowOutcome:
    """Improve ``layout`` until its certified gap is at most ``target`` or ``seconds`` of
    work are spent (:mod:`legocp.budget`; ``wall``: the clock instead, nondeterministic).

    ``fast_bound`` is a bound already known (the fast per-layer one); ``fast_seconds``
    the quick search's work (default :func:`legocp.lns.auto_time_limit`). Returns the
    search's outcome with, in its stats, ``certified_bricks_bound``,
    ``certified_bound_kind``, ``proven_optimal``, ``certified_gap_percent``,
    ``target_gap_percent``, ``goal_gap_percent``, ``gap_reached`` (within ``goal``,
    default ``target``) and the budget's record, with ``search_work`` and
    ``bound_work`` (the work of the search and of step 3's LP bound).

    ``threads`` 2 or more, where step 2 does not apply (above its size, or with
    ``labels``): step 3's LP bound runs beside the search from the start
    (:class:`legocp.beside.BesideBound`: a worker thread with ``seconds`` of work of its
    own), and the search reads it at fixed checkpoints of its own work
    (:class:`legocp.beside.Lockstep`), so that the search keeps its whole budget and the
    answer still does not depend on the load; ``bound_wait_seconds`` is the wall clock
    it waited for the bound. 1: the steps in turn.

    ``start_work``: the work the warm start already spent (:mod:`legocp.warm.tiling`),
    charged to the budget first.
    """
    goal = target if goal is None else goal
    from .exact.whole import MAX_WHOLE_VOXELS
    from .regions import island_labels

    t0 = time.perf_counter()
    n = int(np.count_nonzero(voxels))
    # with ``wall`` (--time-limit): that many seconds of work and of the clock, whichever
    # ends first (CP-SAT's limits come from the work left, so no solve runs far past it)
    budget = WorkBudget(seconds if wall is None else wall,
                        wall=(WALL_CAP * seconds + 5.0) if wall is None else wall,
                        cpu_cap=wall is None)
    if start_work:
        budget.charge("lp", region_work=float(start_work))
    run = _Run(voxels, budget, target=target, bound=int(fast_bound),
               islands=island_labels(voxels)[0], cpu_cap=wall is None, colour=labels,
               fast_colour=fast_colour)
    if threads > 1 and not (n <= MAX_WHOLE_VOXELS and labels is None):
        from .beside import BesideBound, Lockstep

        if progress:
            progress("certificate: per-layer LP bound beside the search")
        run.beside = BesideBound(voxels, budget.seconds, wall=budget.wall,
                                 cpu_cap=wall is None, colour=labels)
        run.lock = Lockstep(run.beside, run.at_checkpoint, bound=run.bound)
    try:
        out = run.steps(layout, seed=seed, workers=workers, progress=progress, warm=warm,
                        fast_seconds=fast_seconds, labels=labels, **window_options)
    finally:
        if run.beside is not None:
            run.beside.stop()  # (ended already, unless an error or an interrupt came first)
    best, bound, comps, islands = out.layout, run.bound, run.comps, run.islands
    bound = min(bound, best.n_bricks) if comps == islands else bound
    optimal = run.optimal or (comps == islands and best.n_bricks <= bound)
    gap = _gap(best.n_bricks, bound)
    stats = out.stats
    stats.update({"bricks": best.n_bricks, "components": comps,
                  "certified_bricks_bound": int(bound) if comps == islands else None,
                  "certified_bound_kind": run.kind if comps == islands else None,
                  "proven_optimal": bool(optimal),
                  "certified_gap_percent": round(100 * gap, 2) if comps == islands else None,
                  "target_gap_percent": round(100 * target, 2),
                  "goal_gap_percent": round(100 * goal, 2),
                  "gap_reached": bool(comps == islands and gap <= goal + 1e-12),
                  "certify_seconds": round(time.perf_counter() - t0, 4),
                  "threads": 2 if run.beside is not None else 1,
                  **budget.record()})
    if run.beside is None:  # one thread: the LP bound's share of the one budget
        lp_work = budget.counts.get("lp", {}).get("region_work", 0.0)
        stats.update({"search_work": round(budget.used - lp_work, 4),
                      "bound_work": round(lp_work, 4)})
    else:
        stats["search_work"] = round(budget.used, 4)
    stats.update(run.bound_record)
    return WindowOutcome(best, stats, out.interrupted)


class _Run:
    """The state of one certified search: the bound, its kind, the best layout's
    components; with a bound beside the search, that bound and the search's lock-step."""

    def __init__(self, voxels, budget, *, target, bound, islands, cpu_cap, colour=None,
                 fast_colour=False):
        self.voxels = voxels
        self.budget = budget
        self.cpu_cap = cpu_cap
        self.target = target
        # a coloured search's bounds are over the colour-legal placements (kind *-colour)
        self.colour = colour
        self.lp_kind = "layers-lp" if colour is None else "layers-lp-colour"
        self.bound, self.kind = bound, "layers-fast-colour" if fast_colour else "layers-fast"
        self.islands = islands
        self.comps = 0
        self.optimal = False
        self.beside = self.lock = None
        self.bound_record: dict = {}

    def stop_at(self) -> tuple[int, int]:
        # the most bricks a layout with one component per island may have within target
        n = int(np.count_nonzero(self.voxels))
        return self.islands, (int(math.floor(self.bound / (1.0 - self.target) + 1e-9))
                              if self.target < 1 else n)

    def at_checkpoint(self, lp_bound: int) -> tuple[int, int]:
        """:class:`legocp.beside.Lockstep`'s rule: the bound beside at a checkpoint."""
        if lp_bound > self.bound:
            self.bound, self.kind = int(lp_bound), self.lp_kind
        return self.stop_at()

    def reached(self, best: Layout) -> bool:
        return self.optimal or (self.comps == self.islands
                                and _gap(best.n_bricks, self.bound) <= self.target)

    def steps(self, layout: Layout, *, seed, workers, progress, warm, fast_seconds, labels,
              **window_options) -> WindowOutcome:
        """Steps 1 to 3 of the module's docstring."""
        from .exact.whole import MAX_WHOLE_VOXELS, prove_optimal
        from .graphs import owner_components
        from .lns import auto_time_limit, exact_lns

        voxels, budget = self.voxels, self.budget
        n = int(np.count_nonzero(voxels))
        fast = auto_time_limit(n) if fast_seconds is None else float(fast_seconds)
        stats: dict = {}

        def search(start: Layout, work: float) -> WindowOutcome:
            return exact_lns(voxels, start, budget=budget, work=work, seed=seed,
                             workers=workers, progress=progress, warm=warm,
                             connect_extra=True, labels=labels, stop_at=self.stop_at(),
                             checkpoint=self.lock, **window_options)

        def components(lay: Layout) -> int:
            return int(owner_components(lay.owner, lay.n_bricks)[0])

        # 1. the quick search
        out = search(layout, min(fast, budget.left()))
        stats.update(out.stats)
        best = out.layout
        self.comps = components(best)

        def done() -> bool:
            return self.reached(best) or budget.exhausted() or out.interrupted

        # 2. low: the whole-shape certificate (tilings, window search from them, cut rounds)
        whole = False
        if not done() and n <= MAX_WHOLE_VOXELS and labels is None:
            whole = True
            if progress:
                progress("certificate: per-layer tilings and connected bound")
            try:
                po = prove_optimal(voxels, best, workers=workers, seed=seed, budget=budget,
                                   target=self.target, repair_first=fast,
                                   brick_bound=self.bound)
            except KeyboardInterrupt:
                out.interrupted = True
            else:
                best = po.layout
                self.comps = components(best)
                if po.bricks_bound is not None and po.bricks_bound > self.bound:
                    self.bound = int(po.bricks_bound)
                    self.kind = po.stats.get("bound_kind") or self.kind
                self.optimal = bool(po.optimal)
                stats.update({"whole_status": po.status, "whole_improved": po.improved,
                              "whole_seconds": round(po.seconds, 4)})
        # 3. the per-layer LP bound (unless 2. has solved every region's LP already: the
        # connected bound's first step; beside the search: running since the start),
        # then the search with what is left
        if not done() and not whole and self.beside is None:
            if progress:
                progress("certificate: per-layer LP bound")
            self._lp_bound()
            if self.comps == self.islands and best.n_bricks <= self.bound:
                self.optimal = True
        while not done():
            before = budget.used
            more = search(best, budget.left())
            best = more.layout
            self.comps = components(best)
            out.interrupted = more.interrupted
            for k in ("windows_tried", "windows_accepted", "windows_improved",
                      "windows_paired", "greedy_windows_tried", "greedy_windows_accepted"):
                stats[k] = stats.get(k, 0) + more.stats.get(k, 0)
            if budget.used - before < 1e-3 or more.stats.get("target_reached"):
                break  # nothing more to do, or the target is met
        if self.beside is not None:
            self._end_beside(best, out.interrupted)
        return WindowOutcome(best, stats, out.interrupted)

    def _lp_bound(self) -> None:
        """Step 3's LP bound in turn: within its share of the budget left."""
        from .bounds import layer_lp_bound

        budget = self.budget
        n = int(np.count_nonzero(self.voxels))
        lp_budget = WorkBudget(lp_share(n) * budget.left(), wall=budget.wall,
                               cpu_cap=self.cpu_cap)
        lp = layer_lp_bound(self.voxels, lp_budget, colour=self.colour)
        budget.charge("lp", region_work=lp_budget.used)
        self.bound_record = {"lp_regions": lp["lp_regions"],
                             "lp_regions_total": lp["regions"]}
        if lp["bound"] > self.bound:
            self.bound, self.kind = int(lp["bound"]), self.lp_kind

    def _end_beside(self, best: Layout, interrupted: bool) -> None:
        """The search has ended: at its target (or interrupted), the bound thread stops
        and the result keeps the bound of the last checkpoint; otherwise the thread runs
        to its end (its own budget) and its final bound counts."""
        if self.reached(best) or interrupted:
            self.beside.stop()
            self.bound_record = self.beside.record(self.lock.seen)
        else:
            final = self.beside.finish()
            if final > self.bound:
                self.bound, self.kind = int(final), self.lp_kind
            self.bound_record = self.beside.record()
        spare = self.lock.spare
        self.bound_record.update({"spare_work": 0.0 if spare is None else round(spare.used, 4),
                                  "lp_regions": self.bound_record["bound_regions"],
                                  "lp_regions_total": int(self.beside.labels.max()),
                                  "checkpoints": self.lock.checkpoints})
