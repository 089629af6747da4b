"""A brick bound computed beside the window search, in lock-step of work.

The certified default (:mod:`legocp.certify`) needs a sound bound and a good layout, and
the two compete for one budget when they take turns. :class:`BesideBound` runs the
per-layer LP bound (:func:`legocp.bounds.layer_lp_bound`) in a worker thread with a
:class:`legocp.budget.WorkBudget` of its own while the search runs in the calling thread
with another: HiGHS releases Python's lock while it solves (and CP-SAT while it
searches), so on two cores both make progress at once.

The answer stays the same whatever the load, because no clock decides anything; the two
threads meet in *work*, not in time:

- the bound thread solves its regions in a fixed order, charging each region's estimated
  work before its solve, and publishes after it the pair (work spent, bound so far), a
  sequence that depends on the shape and the budget only;
- the search asks for the bound at fixed checkpoints of its own work, ``w_k = k x
  every`` (:class:`Lockstep`, called by :func:`legocp.lns.exact_lns` wherever it checks
  its stop rule): :meth:`BesideBound.bound_at` waits until the bound thread has charged
  past ``w_k`` or finished, and answers the bound published at work ``<= w_k``.

A slow bound thread makes the search wait (wall clock), never changes what it sees. The
search's stop rule between two checkpoints uses the bound of the last one.

Examples
--------
>>> import numpy as np
>>> b = BesideBound(np.ones((4, 4, 2), dtype=bool), 1.0)
>>> b.bound_at(0.0), b.finish()  # the fast bound at no work; two layers of 2 bricks
(4, 4)
"""

from __future__ import annotations

import bisect
import threading
import time

import numpy as np

from .budget import WorkBudget

__all__ = ["BesideBound", "Lockstep", "CHECKPOINT_WORK"]

#: Work (seconds of a quiet machine, :mod:`legocp.budget`) between two of the search's
#: checkpoints: a region's LP at medium costs 0.01-0.6 s of work, so a finer step gains
#: little and a coarser one lets the search run on an older bound.
CHECKPOINT_WORK = 0.25


class _NotifyingBudget(WorkBudget):
    """The bound thread's budget: each charge wakes the searches waiting for it, and a
    stop request reads as a spent budget (the LP loop then ends at its next region)."""

    def __init__(self, owner: "BesideBound", *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._owner = owner

    def charge(self, kind: str, **counts: float) -> float:
        with self._owner._cond:
            cost = super().charge(kind, **counts)
            self._owner._cond.notify_all()
        return cost

    def left(self) -> float:
        return 0.0 if self._owner._stop else super().left()


class BesideBound:
    """:func:`legocp.bounds.layer_lp_bound` of ``voxels`` with ``seconds`` of work, in a
    worker thread started at once. ``wall`` and ``cpu_cap``: as for
    :class:`legocp.budget.WorkBudget` (``wall`` with ``cpu_cap`` False is the clock mode,
    ``--time-limit``)."""

    def __init__(self, voxels: np.ndarray, seconds: float, *, wall: float | None = None,
                 cpu_cap: bool = False, colour=None):
        from .bounds import _layer_regions

        self._cond = threading.Condition()
        self._stop = False
        self._done = False
        self.budget = _NotifyingBudget(self, seconds, wall=wall, cpu_cap=cpu_cap)
        self._works: list[float] = [0.0]  # (work, bound) published, both nondecreasing
        self._bounds: list[int] = [0]
        self.result: dict | None = None
        self.error: BaseException | None = None
        self.colour = colour  # allowed colours: the bound over colour-legal placements
        self.waited = 0.0  # wall seconds the search spent waiting (a figure, not a rule)
        v = np.asarray(voxels, dtype=bool)
        # the layer regions of the LP, and each one's bound once solved (-1: not yet)
        self.labels, n = _layer_regions(v)
        self._region_bound = np.zeros(n, dtype=np.int64)
        self._region_work = np.full(n, np.inf)
        self._region_prev = np.zeros(n, dtype=np.int64)  # the bound before the LP's
        self._thread = threading.Thread(target=self._run, args=(v,), daemon=True,
                                        name="legocp-bound")
        self._thread.start()

    def _run(self, voxels: np.ndarray) -> None:
        from .bounds import _fast_per_region, layer_lp_bound
        from .cpsat import block_stop_signals

        block_stop_signals()  # Ctrl-C and SIGTERM are the main thread's
        try:
            # the fast bound of every region first, published at no work (a checkpoint
            # waits for it, since it comes before the first charge)
            per = _fast_per_region(voxels, self.colour)
            with self._cond:
                self._region_bound[:] = per
                self._region_work[:] = 0.0
                self._bounds[0] = int(per.sum())
            self.result = layer_lp_bound(voxels, self.budget, base={"per_region": per},
                                         on_region=self._publish, colour=self.colour)
        except BaseException as exc:  # handed to the search's thread by bound_at/finish
            self.error = exc
        finally:
            with self._cond:
                self._done = True
                self._cond.notify_all()

    def _publish(self, region: int, bound: int, total: int) -> None:
        with self._cond:
            self._region_prev[region] = self._region_bound[region]
            self._region_bound[region] = bound
            self._region_work[region] = self.budget.used
            self._works.append(self.budget.used)
            self._bounds.append(max(int(total), self._bounds[-1]))
            self._cond.notify_all()

    def _raise(self) -> None:
        if self.error is not None:
            raise self.error

    def bound_at(self, work: float) -> int:
        """The bound published at ``work`` or before, once that is decided: blocks until
        the thread has charged past ``work`` (its next publication comes after it) or
        finished. 0 before the first region."""
        t = time.perf_counter()
        with self._cond:
            while not (self._done or self.budget.used > work):
                self._cond.wait()
            self.waited += time.perf_counter() - t
            self._raise()
            return self._bounds[bisect.bisect_right(self._works, work) - 1]

    def region_bounds_at(self, work: float) -> np.ndarray:
        """Each layer region's bound published at ``work`` or before (its LP bound once
        solved, its fast bound before); call after :meth:`bound_at` of the same
        ``work``, which waits until that is decided."""
        with self._cond:
            return np.where(self._region_work <= work, self._region_bound,
                            self._region_prev)

    def ended_by(self, work: float) -> bool:
        """Whether the thread had ended by ``work`` (its last charge at ``work`` or
        before); call after :meth:`bound_at` of the same ``work``, which waits until
        that is decided."""
        with self._cond:
            return self._done and self.budget.used <= work

    def finish(self) -> int:
        """Wait for the thread to end (its budget spent or every region solved); the
        final bound."""
        self._thread.join()
        self._raise()
        return self._bounds[-1]

    def stop(self) -> None:
        """Ask the thread to end after its current region, and wait for it."""
        self._stop = True
        self._thread.join()

    def record(self, work: float = np.inf) -> dict:
        """The bound thread's figures up to ``work`` (default: all; a run that stopped
        it early gives the last checkpoint's work, so that the figures do not depend on
        how far the thread got meanwhile): ``bound_work`` (the work of its last region
        by then), ``bound_regions`` (regions solved by then), ``bound_wait_seconds``
        (the search's wall clock spent waiting for it: a figure, not a rule)."""
        with self._cond:
            k = bisect.bisect_right(self._works, work) - 1
            used = self.budget.used if work == np.inf and self._done else self._works[k]
            return {"bound_work": round(float(used), 4), "bound_regions": k,
                    "bound_wait_seconds": round(self.waited, 4)}


class Lockstep:
    """The search's checkpoints against a :class:`BesideBound`: called with the search's
    work so far (``budget.used``), it answers None between checkpoints, and at the first
    call past a checkpoint ``w_k = k x every`` the stop rule ``rule(bound)`` for the
    bound published at ``w_k`` (the largest ``w_k`` passed, when a single charge passes
    several).

    Once the bound thread has ended by a checkpoint (in work: its last charge at or
    before ``w_k``), its core is the search's: :attr:`spare` becomes a budget of the
    work the bound left of its own, and the search solves brick-saving windows two at a
    time while it lasts, the second one beside the first, charged to it
    (:func:`legocp.lns.exact_lns`). Each thread then spends at most the budget's
    seconds."""

    def __init__(self, beside: BesideBound, rule, every: float = CHECKPOINT_WORK,
                 bound: int = 0):
        self.beside = beside
        self.spare: WorkBudget | None = None
        self.rule = rule
        self.every = float(every)
        self.next = self.every
        self.bound = int(bound)
        self.checkpoints = 0
        self.seen = 0.0  # the last checkpoint's work
        # (layer region labels, each region's bound) at the last checkpoint: where the
        # layout's bricks are above their region's bound (legocp.lns._improve_centre)
        self.slack: tuple[np.ndarray, np.ndarray] | None = None

    def __call__(self, work: float):
        if work < self.next:
            return None
        k = int(work // self.every)
        self.next = (k + 1) * self.every
        self.checkpoints += 1
        self.seen = k * self.every
        self.bound = max(self.bound, self.beside.bound_at(self.seen))
        self.slack = (self.beside.labels, self.beside.region_bounds_at(self.seen))
        if self.spare is None and self.beside.ended_by(self.seen):
            b = self.beside.budget
            self.spare = WorkBudget(max(b.seconds - b.used, 0.0))
        return self.rule(self.bound)
