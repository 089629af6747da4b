"""A work budget: how long a search may run, measured in work done, not on the clock.

A search bounded by the clock does as many windows as the machine manages in the time, so
its layout changes with the load. A :class:`WorkBudget` is spent instead by *charges* for
the work done, each a count the search knows exactly (windows, cells, CP-SAT's
deterministic time), converted into estimated seconds of a quiet machine of this kind by
the rates of :data:`RATES`. The same input, seed, version and platform then give the same
answer however loaded the machine is; the rates only decide how long that answer takes.

Any stage may take a budget: the window search (:func:`legocp.lns.exact_lns`), the bounds
(:func:`legocp.bounds.connected_brick_bound`) and the certified default
(:mod:`legocp.certify`) charge the same object, so one figure bounds all of them. A wall
clock may still be set as a *cap* (``wall``): past it the budget reads as spent, which
only a runaway or an overloaded machine reaches, and which is then reported
(``capped``), since that run's answer depends on the clock.

Examples
--------
>>> b = WorkBudget(1.0)
>>> cost = b.charge("cpsat", det_time=0.2); round(b.used, 3), b.exhausted()
(0.4, False)
>>> cost = b.charge("reassembly", windows=10**5); b.exhausted(), round(b.left(), 3)
(True, 0.0)

A cap on the process's CPU time is not reached by waiting (as a process that other
processes keep from the cores waits), one on the wall clock is:

>>> b, w = WorkBudget(1.0, wall=0.05, cpu_cap=True), WorkBudget(1.0, wall=0.05)
>>> time.sleep(0.1); b.exhausted(), w.exhausted(), w.capped
(False, True, True)
"""

from __future__ import annotations

import time

__all__ = ["WorkBudget", "RATES", "DET_PER_SECOND", "REGION_DET_PER_SECOND",
           "STAND_DET_PER_SECOND", "cpsat_det_limit"]

#: CP-SAT's deterministic seconds per second of CPU on this kind of machine, for one
#: worker on legocp's window models (fitted with :data:`RATES`; :mod:`legocp.warm.layers`
#: measured 0.4 on its tiling models).
DET_PER_SECOND = 0.5

#: The same for :mod:`legocp.prove`'s region models (connectivity flows, no objective),
#: which CP-SAT gets through faster per deterministic second (fitted with
#: ``RATES["region"]``).
REGION_DET_PER_SECOND = 1.0 / 0.734

#: The stand phase's rates below were fitted on CPU seconds at a load of 11-21, where a
#: core runs slower than on a quiet machine (the unit of work): on a quiet machine every
#: case of ``experiments/bench_stand_work.py`` charged 1.34-1.65 x its CPU seconds
#: (median 1.45, load 1.0), so each rate is divided by that.
QUIET_STAND = 1.45

#: Seconds of a quiet machine per unit of each kind of work (fitted by
#: ``experiments/bench_default.py --calibrate`` on BRICKS low and medium: see
#: ``experiments/reports/default/``). Each kind is ``{count name: seconds per unit}``,
#: charged as the sum over its counts.
RATES: dict[str, dict[str, float]] = {
    # a CP-SAT solve: its deterministic time, the model's placements (building and
    # loading it), and a fixed part
    "cpsat": {"det_time": 1.0 / DET_PER_SECOND, "placements": 7.0e-6, "solves": 6.5e-3},
    # a greedy re-tiling call: the cells its windows re-tile, and per batch a pass over
    # the grid (compaction)
    "greedy": {"window_cells": 8.7e-8, "grid_passes": 4.3e-8, "calls": 2.0e-4},
    # tiling LPs (HiGHS) of windows: their cells; drawing a window: the bricks weighed;
    # a layer region's LP: its estimate (legocp.bounds.lp_region_work), in seconds
    "lp": {"cells": 6.0e-5, "draw_bricks": 1.0e-6, "region_work": 1.0},
    # Algorithm 2's windows
    "reassembly": {"windows": 1.0e-3},
    # the stand phase (legocp.stable.make_stable), each piece by what it counts: a force
    # analysis (legocp.stable.analysis_work: per analysis, the simplex LP's iterations x
    # nonzeros, Clarabel's maximin by nonzeros ** 1.5 and iterations x nonzeros ** 1.15,
    # the interior point's iterations x bricks ** 1.3), a greedy cover by the cells it
    # covers, cannot_stand per call, by its LPs and by the cells it scans, a CP-SAT window
    # by its deterministic time and placements. Fitted per piece on 7 runs of 10 `solve
    # --stable` cases (BRICKS low and medium, solid and --hollow 2, four constructed
    # shapes; experiments/bench_stand_work.py, load average 11-21, CPU seconds; the same
    # case's CPU seconds varied by up to 1.9 x between runs at that load), then divided
    # by QUIET_STAND for a quiet machine
    "stable": {k: v / QUIET_STAND for k, v in {
        "analyses": 4.4e-3, "analysis_bricks": 0.0, "simplex_work": 6.45e-9,
        "maximin_setup": 3.5e-9, "maximin_work": 2.4e-8, "ipm_work": 5.2e-6,
        "greedy_cells": 2.5e-5, "cut_calls": 2.2e-2, "cut_lps": 1.43e-3, "cut_cells": 1.0e-6,
        "window_det_time": 3.6, "window_placements": 9.0e-6, "windows": 1.0e-3}.items()},
    # a region solve of the prover (legocp.prove): its deterministic time, its LP
    # iterations (which CP-SAT's deterministic time undercounts: dragonstand's regions
    # ran up to 68,000), its placements (building the flow model in Python) and a fixed
    # part. Fitted on 11 solves of ellipsoid and dragonstand medium regions (125-1,400
    # cells, 900-19,630 placements, deterministic time 0.08-4.05, 0-67,677 LP
    # iterations): each solve within -13 % .. +10 % of its CPU seconds (load 25-37)
    "region": {"det_time": 1.0 / REGION_DET_PER_SECOND, "lp_iterations": 2.03e-5,
               "placements": 1.9e-5, "solves": 2.2e-2},
}

#: The same for the stand phase's windows (:mod:`legocp.stable`: a placement cost on top
#: of the bricks), slower per deterministic second: its rate in ``RATES["stable"]``.
STAND_DET_PER_SECOND = 1.0 / RATES["stable"]["window_det_time"]



class WorkBudget:
    """``seconds`` of work (estimated seconds of a quiet machine), spent by :meth:`charge`.

    ``wall`` (seconds, optional): a clock cap; past it :meth:`exhausted` is True and
    :attr:`capped` records that the clock, not the work, ended the run. ``cpu_cap``: the
    cap counts this process's CPU seconds (all its threads, :func:`time.process_time`)
    instead of the wall clock, so that it stops a runaway search but not one that is
    merely slow because other processes hold the cores (a wall-clock cap of 30 x a 2 s
    budget ended a BRICKS low solve beside four CPU-bound processes at a load of 23).
    """

    def __init__(self, seconds: float, wall: float | None = None, cpu_cap: bool = False):
        self.seconds = float(seconds)
        self.used = 0.0
        self.by_kind: dict[str, float] = {}
        self.counts: dict[str, dict[str, float]] = {}  # the raw counts, for calibration
        self.wall = wall
        self.capped = False
        self._clock = time.process_time if cpu_cap else time.perf_counter
        self._t0 = self._clock()

    def charge(self, kind: str, **counts: float) -> float:
        """Spend the work of ``counts`` of ``kind`` (see :data:`RATES`); returns it."""
        rates = RATES[kind]
        cost = sum(rates[name] * float(value) for name, value in counts.items())
        mine = self.counts.setdefault(kind, {})
        for name, value in counts.items():
            mine[name] = mine.get(name, 0.0) + float(value)
        self.used += cost
        self.by_kind[kind] = self.by_kind.get(kind, 0.0) + cost
        return cost

    def left(self) -> float:
        """Work left (0 once spent or past the clock cap)."""
        if self._past_cap():
            return 0.0
        return max(self.seconds - self.used, 0.0)

    def exhausted(self) -> bool:
        return self.left() <= 0.0

    def _past_cap(self) -> bool:
        if self.wall is not None and not self.capped:
            self.capped = self._clock() - self._t0 >= self.wall
        return self.capped

    def record(self) -> dict:
        """The budget's figures for a result: seconds, used, by kind, capped."""
        return {"work_seconds": round(self.seconds, 4), "work_used": round(self.used, 4),
                "work_by_kind": {k: round(v, 4) for k, v in sorted(self.by_kind.items())},
                "wall_capped": bool(self.capped)}


def cpsat_det_limit(budget: WorkBudget | None, limit: float,
                    per_second: float = DET_PER_SECOND) -> float:
    """CP-SAT's deterministic limit for a solve of at most ``limit`` deterministic
    seconds that must also fit in what is left of ``budget`` (``per_second``:
    deterministic seconds per second of work of this kind of model)."""
    if budget is None:
        return limit
    return max(min(float(limit), budget.left() * per_second), 0.001)
