"""One CP-SAT model of the whole shape: ``--prove-optimal`` (alias ``--warm none``).

The region model of :mod:`legocp.exact.window` with every voxel freed. Whole models grow
fast (about 11 placements a voxel and a flow node per run), so the model is never solved
from nothing: :func:`prove_optimal` gives it the LNS's layout as a complete hint, so
CP-SAT starts from a feasible solution and spends its time improving it and raising its
bound. The answer is never worse than the hint: CP-SAT's solution is taken only if it is
lexicographically no worse in (components, bricks), after :func:`validate_layout`.

What it certifies (see README, "Certified gaps"): CP-SAT's proven bound ``L`` on the
objective ``(voxels + 1) x components + bricks`` and the per-layer brick bound ``B``
(:func:`legocp.bounds.brick_lower_bound`). When the layout has as many components as the
proven minimum ``C`` (the islands, for a layout with one component per island), every
layout at least as good has ``C`` components too, so its bricks are at least
``max(B, L - (voxels + 1) C)``: the *certified* brick bound, and the gap is measured
against it. Shapes above :data:`MAX_WHOLE_VOXELS` are refused unless forced.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ..layout import Layout, validate_layout
from .placements import run_ids
from .window import RegionResult, solve_region

__all__ = ["MAX_WHOLE_VOXELS", "WholeModelTooLarge", "check_size", "solve_whole", "prove_optimal",
           "OptimalityResult"]

#: With a work budget, the share of it the per-layer CP-SAT tilings may take in
#: :func:`prove_optimal` (regions whose LP is integral need none; on BRICKS low one or two
#: regions a model are fractional, and a 2-s budget spent on one of them left armadillo
#: and pierrot at their quick layout). None: on BRICKS low every fractional region's LP
#: bound rounded up is its minimum tiling (HiGHS's MIP, all 25 models), so the tilings
#: raise no bound, and the window search from the other regions' tilings and the quick
#: layout's bricks there did better with that work (the 15 models not proven: 3,891
#: bricks and 1 proven against 3,896 and 0 at 0.3).
TILING_SHARE = 0.0

#: Largest shape the whole model accepts without ``--force``.
MAX_WHOLE_VOXELS = 5000


class WholeModelTooLarge(ValueError):
    """The shape is above :data:`MAX_WHOLE_VOXELS` and the solve was not forced."""


def check_size(voxels: np.ndarray, force: bool = False, option: str = "--warm none") -> int:
    """The voxel count; raises :class:`WholeModelTooLarge` above the limit unless forced.

    ``option`` is how the user asked for the whole model, for the advice: ``--warm none``
    (a search from nothing; ``--warm op``, the default, is the alternative) or
    ``--prove-optimal`` (after the search, which runs without it)."""
    n = int(np.count_nonzero(voxels))
    if n > MAX_WHOLE_VOXELS and not force:
        instead = ("leave it out (the search alone runs from the OP warm start)"
                   if option == "--prove-optimal" else "use --warm op (the default)")
        raise WholeModelTooLarge(
            f"{n} voxels is above the whole-model limit of {MAX_WHOLE_VOXELS} for "
            f"{option}; {instead}, give a smaller model (a coarser grid), or --force to "
            f"try anyway")
    return n


def solve_whole(voxels: np.ndarray, *, time_limit: float = 60.0, workers: int = 1,
                seed: int = 0, force: bool = False) -> tuple[Layout | None, RegionResult]:
    """Solve the whole shape from nothing; the layout is None when CP-SAT found none in
    time (on BRICKS low models it usually finds none in 20 s: use :func:`prove_optimal`)."""
    check_size(voxels, force)
    res = solve_region(voxels, run_ids(voxels), np.full(voxels.shape, -1, np.int32), voxels,
                       time_limit=time_limit, wall_limit=time_limit, workers=workers,
                       seed=seed, drop_unattachable=True, presolve=True)
    layout = None if res.rows is None else Layout.from_bricks(voxels.shape, res.rows)
    return layout, res


@dataclass
class OptimalityResult:
    """The outcome of :func:`prove_optimal`.

    ``layout`` is the best layout (the hint's or better); ``optimal`` that it is proven a
    lexicographic optimum (components, then bricks); ``bricks_bound`` the certified lower
    bound on the bricks of any layout with as few components (None when the layout has
    more components than the proven minimum: then no brick bound is certified here);
    ``objective_bound`` CP-SAT's bound on ``weight x components + bricks``.
    """

    layout: Layout
    optimal: bool
    bricks_bound: int | None
    components_bound: int
    objective_bound: float | None
    status: str
    seconds: float
    improved: bool
    stats: dict = field(default_factory=dict)


def prove_optimal(voxels: np.ndarray, layout: Layout, *, time_limit: float = 60.0,
                  workers: int = 1, seed: int = 0, force: bool = False,
                  brick_bound: int | None = None, components_bound: int | None = None,
                  bound_constraint: bool = False,
                  labels: np.ndarray | None = None, budget=None, target: float = 0.0,
                  repair_first: float | None = None) -> OptimalityResult:
    """Prove ``layout`` optimal or improve it and certify the gap, within ``time_limit``
    seconds (wall clock).

    Parameters
    ----------
    voxels : (X, Y, Z) bool
    layout : Layout
        A complete layout (the LNS's): the complete hint, and the fallback answer.
    brick_bound, components_bound : int, optional
        Known lower bounds on bricks and components (default: the per-layer CP-SAT
        bound within a third of ``time_limit``, and the islands, :mod:`legocp.bounds`).
    bound_constraint : bool
        Also add ``objective >= weight x components_bound + brick_bound`` to the model.
        Off by default: it cuts nothing off, but on a from-scratch 8 x 8 x 2 box it
        made the solve 57 s instead of seconds (a bound constraint slows CP-SAT's own
        bound down, as noted in :func:`legocp.bounds.min_tiling`);
        ``experiments/bench_optimal.py --bound-constraint`` measures it on BRICKS.
    labels : (X, Y, Z) int, optional
        Colour classes (-1 any, see :mod:`legocp.colour.labels`): only placements of one
        colour enter the model, so optimality is over colour-legal layouts. The per-layer
        brick bound ignores colours and stays a valid (weaker) bound.
    budget : legocp.budget.WorkBudget, optional
        Work instead of the clock (``time_limit`` is then ignored): every CP-SAT solve has
        a deterministic limit within it and is charged to it, so with one worker a seed
        gives the same answer however loaded the machine (:mod:`legocp.budget`).
    target : float
        Stop once the layout is certified within this share of its bound
        (:func:`legocp.bounds.connected_brick_bound`'s ``target``); 0: go on to a proof.
    repair_first : float, optional
        With ``budget``: the work of the first window search from the per-layer tilings.

    Examples
    --------
    >>> from legocp.warm import op_warm_start
    >>> vox = np.ones((4, 4, 2), dtype=bool)
    >>> r = prove_optimal(vox, op_warm_start(vox, seed=1), time_limit=20)
    >>> r.optimal, r.layout.n_bricks, r.bricks_bound
    (True, 4, 4)
    """
    from ..bounds import brick_lower_bound, component_lower_bound
    from ..graphs import owner_components
    from ..regions import island_labels

    t0 = time.perf_counter()
    n = check_size(voxels, force)
    weight = n + 1
    fast_bound = int(brick_lower_bound(voxels, fast=True)["bound"])
    if components_bound is None:
        components_bound = int(component_lower_bound(voxels))
    comps0 = int(owner_components(layout.owner, layout.n_bricks)[0])
    islands = island_labels(voxels)[0]
    if comps0 == islands:
        return _prove_connected(voxels, layout, t0, time_limit, workers, seed, fast_bound,
                                brick_bound, labels, budget, target, repair_first)
    if brick_bound is None and budget is not None:
        brick_bound = fast_bound  # the CP-SAT per-layer bound has a clock limit
    if brick_bound is None:
        # the per-layer CP-SAT minimum tilings, in up to a third of the time: on Spot 216
        # against 188 for the fast bound (see legocp.solve.add_bounds)
        brick_bound = int(brick_lower_bound(voxels, time_limit=time_limit / 3)["bound"])
    brick_bound = max(int(brick_bound), fast_bound)
    before = (comps0, layout.n_bricks)
    left = max(float(time_limit) - (time.perf_counter() - t0), 0.01)
    wall = left
    if budget is not None:
        from ..budget import DET_PER_SECOND

        left, wall = max(budget.left() * DET_PER_SECOND, 0.001), 1e9
    res = solve_region(voxels, run_ids(voxels), np.full(voxels.shape, -1, np.int32), voxels,
                       hint_rows=layout.bricks, time_limit=left, wall_limit=wall,
                       workers=workers, seed=seed, presolve=True, tuned=False,
                       labels=labels,
                       # every placement: leaving out those that never attach (as the
                       # windows do) restricts the model, and its bound would be no proof
                       drop_unattachable=False,
                       objective_bound=(weight * components_bound + brick_bound
                                        if bound_constraint else None))
    if budget is not None:
        budget.charge("cpsat", det_time=res.deterministic_time, placements=res.n_placements,
                      solves=1)
    best, improved = layout, False
    if res.rows is not None:
        cand = Layout.from_bricks(voxels.shape, res.rows)
        validate_layout(voxels, cand)
        comps = int(owner_components(cand.owner, cand.n_bricks)[0])
        if (comps, cand.n_bricks) < before:
            best, improved = cand, True
    comps = int(owner_components(best.owner, best.n_bricks)[0])
    obj = weight * comps + best.n_bricks
    optimal = (res.status == "optimal" and res.objective is not None
               and obj <= round(res.objective))
    # CP-SAT's bound over every layout; one over layouts with the fewest components
    obj_bound = res.bound if res.bound is not None else None
    bricks_bound = None
    kind = "layers"
    if comps == components_bound:  # no layout has fewer components: bound its bricks
        cp_bound = (int(np.ceil(obj_bound - 1e-6)) - weight * comps
                    if obj_bound is not None else 0)
        bricks_bound = max(int(brick_bound), cp_bound)
        kind = "whole" if cp_bound > brick_bound else "layers"
        if optimal:
            bricks_bound = best.n_bricks
    elif optimal:
        # proven lexicographic optimum with more components than islands
        components_bound = comps
        bricks_bound = best.n_bricks
        kind = "whole"
    return OptimalityResult(best, optimal, bricks_bound, int(components_bound), obj_bound,
                            res.status, time.perf_counter() - t0, improved,
                            {"placements": res.n_placements, "free": res.n_free,
                             "fast_brick_bound": fast_bound,
                             "layer_brick_bound": int(brick_bound), "bound_kind": kind})


def _prove_connected(voxels, layout, t0, time_limit, workers, seed, fast_bound,
                     brick_bound, labels, budget=None, target=0.0,
                     repair_first=None) -> OptimalityResult:
    """:func:`prove_optimal` for a layout with one component per island (the usual
    case): no layout has fewer components, so only its bricks need a bound, and
    :func:`legocp.bounds.connected_brick_bound` gives one (per-layer tilings, then exact
    covers under connectivity cuts) from the layout as a complete hint. Its layout is
    taken only if it is valid, has one component per island and fewer bricks; with
    colour ``labels`` it is not taken (it ignores colours; its bound stays valid)."""
    from ..bounds import connected_brick_bound
    from ..graphs import owner_components
    from ..regions import island_labels

    islands = island_labels(voxels)[0]
    left = max(float(time_limit) - (time.perf_counter() - t0), 0.01)
    def repair(rows, seconds):
        """The window search from the per-layer tilings (colour-blind, so not with
        ``labels``): they are optimal layer by layer and often a few bonds from one
        component, where the OP warm start is 5-10 % above the optimum. ``seconds``:
        a time limit, None (the default budget) or a work budget."""
        from ..budget import WorkBudget
        from ..lns import exact_lns

        start = Layout.from_bricks(voxels.shape, rows)
        if isinstance(seconds, WorkBudget):
            return exact_lns(voxels, start, budget=seconds, workers=workers, seed=seed,
                             warm="op").layout.bricks
        return exact_lns(voxels, start, time_limit=seconds, workers=workers, seed=seed,
                         warm="op").layout.bricks

    def join(rows, work):
        """The tilings' components joined by windows around them (colour-blind too)."""
        from .join import join_components

        return join_components(voxels, rows, budget=work, seed=seed)

    r = connected_brick_bound(voxels, left, hint=layout.bricks, workers=workers, seed=seed,
                              repair=None if labels is not None else repair,
                              join=None if labels is not None else join,
                              budget=budget, target=target, repair_first=repair_first,
                              # on a budget the tilings that CP-SAT cannot finish fast
                              # must leave the rest to the search from them
                              tiling_share=1.0 if budget is None else TILING_SHARE)
    best, improved = layout, False
    if labels is None and r["rows"] is not None and len(r["rows"]) < layout.n_bricks:
        cand = Layout.from_bricks(voxels.shape, r["rows"])
        validate_layout(voxels, cand)
        if int(owner_components(cand.owner, cand.n_bricks)[0]) == islands:
            best, improved = cand, True
    layer = max(int(r["layer_bound"]), fast_bound, int(brick_bound or 0))
    bound = max(int(r["bound"]), layer)
    bound = min(bound, best.n_bricks)  # never above a layout that exists
    kind = "connected" if r["bound"] > layer else (
        "layers" if layer > fast_bound else "layers-fast")
    optimal = best.n_bricks <= bound
    return OptimalityResult(best, optimal, bound, int(islands), None,
                            "optimal" if optimal else r["status"],
                            time.perf_counter() - t0, improved,
                            {"fast_brick_bound": fast_bound, "layer_brick_bound": layer,
                             "connected_brick_bound": int(r["bound"]), "bound_kind": kind,
                             "rounds": r["rounds"], "cuts": r["cuts"],
                             "connected_status": r["status"],
                             "repaired_bricks": r.get("repaired"),
                             "joined_bricks": r.get("joined")})
