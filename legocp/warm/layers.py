"""The *layers* warm start: every layer tiled with its fewest bricks, ignoring connectivity.

Bricks are one layer high, so the per-layer minimum tilings are a lower bound on the
bricks of any layout (:func:`legocp.bounds.brick_lower_bound`). Handed to the window
search as its start they are often a few bonds from one component: on BRICKS low models
the window search from them ended 0-2 bricks above the per-layer bound, where it ended
5-14 % above from the OP warm start (experiments/reports/exact/optimal_low_60s.csv). The
search's acceptance rules put components first, so it reconnects before it saves bricks.

Method. Each 4-connected region of each layer is one small exact-cover model: a Boolean
per legal all-filled placement, exactly one per cell, minimising the count. The OP warm
start's bricks of the region are the fallback: a region keeps them unless CP-SAT found
fewer (they are not given as a hint: measured, that slowed CP-SAT down). Regions where OP
already meets the fractional bound, or that are one brick, skip the solver. The model is
built from numpy arrays straight into CP-SAT's protocol buffer (no Python call per
variable). The time is split over the remaining regions in proportion to their cells,
biggest first; what a region leaves unused passes on to the next. Solving the regions
of a model together as one CP-SAT model (side by side on one canvas) was measured and
dropped: on BRICKS pug low it saved no brick in 0.5 deterministic seconds, where the
regions solved one by one saved 5 in 0.02. Every limit is CP-SAT's *deterministic* time, so with one worker a seed gives the same layout however
loaded the machine (a wall-clock guard of :data:`WALL_GUARD` times the limit only stops
runaway solves; past it the regions left keep their OP bricks).

Examples
--------
>>> import numpy as np
>>> from legocp.layout import validate_layout
>>> vox = np.ones((6, 4, 2), dtype=bool)
>>> lay = layers_warm_start(vox, time_limit=1.0, seed=1)
>>> validate_layout(vox, lay); lay.n_bricks  # each 6 x 4 layer: 2x6 + 2x6
4
"""

from __future__ import annotations

import time
from typing import Callable

import numpy as np

from ..bricks import FOOTPRINTS, LEGAL, MAX_SIDE
from ..layout import Layout, validate_layout
from ..voxels import check_voxels
from .op import op_warm_start

__all__ = ["layers_warm_start", "op_then_layers", "tile_region", "LAYERS_SHARE", "WALL_GUARD",
           "DET_PER_SECOND", "SOLVE_OVERHEAD", "CELL_OVERHEAD"]

#: Share of the solve's budget the ``layers`` warm start takes when ``legocp.solve`` gives
#: it one (the window search gets the rest).
LAYERS_SHARE = 0.5

#: CP-SAT's deterministic seconds per CPU second on these models, and the CPU seconds
#: of a solve beyond them (measured on the 2-core machine: a 95-cell region 11 ms of CPU
#: for 0.0045 deterministic seconds, a 14-cell one 1.5 ms). ``time_limit`` is spent in
#: these estimated seconds, so that the warm start keeps to about its share of the CPU.
#: The overhead grows faster than the region (loading the model and its LP): fitted as
#: ``CELL_OVERHEAD * cells ** 2`` to a 415-cell region of 3_holes medium (0.03 s of CPU
#: for 0.003 deterministic seconds) and the 95-cell one of 3_holes low above.
DET_PER_SECOND = 0.4
SOLVE_OVERHEAD = 0.001
CELL_OVERHEAD = 1.3e-7

#: A region's solve is also stopped after this many times its deterministic limit in
#: wall-clock seconds (plus 0.5 s), and the whole warm start after this many times
#: ``time_limit`` (plus 1 s): past it, the regions left keep their fallback bricks.
WALL_GUARD = 4.0


def _placements(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """All legal all-filled placements of a 2-D ``mask``: ``(rows, pl, cell)``, ``rows``
    ``(m, 4)`` as ``(x, y, sx, sy)``, and the incidence pairs placement ``pl`` covers cell
    ``cell`` (cells numbered in ``np.argwhere`` order)."""
    X, Y = mask.shape
    idx = np.full(mask.shape, -1, dtype=np.int64)
    idx[mask] = np.arange(int(mask.sum()))
    p = np.zeros((X + 1, Y + 1), dtype=np.int32)
    p[1:, 1:] = mask.cumsum(0, dtype=np.int32).cumsum(1, dtype=np.int32)
    rows, pls, cells = [], [], []
    m = 0
    for sx, sy in FOOTPRINTS:
        if sx > X or sy > Y:
            continue
        s = p[sx:, sy:] - p[:-sx, sy:] - p[sx:, :-sy] + p[:-sx, :-sy]
        ox, oy = np.nonzero(s == sx * sy)
        k = len(ox)
        if not k:
            continue
        rows.append(np.column_stack([ox, oy, np.full(k, sx), np.full(k, sy)]))
        dx, dy = np.meshgrid(np.arange(sx), np.arange(sy), indexing="ij")
        cells.append(idx[ox[:, None] + dx.ravel(), oy[:, None] + dy.ravel()].ravel())
        pls.append(np.repeat(np.arange(m, m + k), sx * sy))
        m += k
    return (np.concatenate(rows).astype(np.int64), np.concatenate(pls),
            np.concatenate(cells))


def tile_region(mask: np.ndarray, hint: np.ndarray | None = None, *,
                time_limit: float = 1.0, seed: int = 0, workers: int = 1,
                wall_limit: float | None = None) -> tuple[np.ndarray | None, bool, float]:
    """The fewest legal bricks tiling a 2-D ``mask`` exactly, within ``time_limit``
    deterministic seconds of CP-SAT: ``(rows, optimal, deterministic_time)``, ``rows``
    ``(k, 4)`` as ``(x, y, sx, sy)`` (None when CP-SAT found no tiling).

    ``hint`` (``(k, 4)`` rows tiling ``mask``) is given as a complete hint.

    >>> tile_region(np.ones((2, 8), dtype=bool))[0].tolist()
    [[0, 0, 2, 8]]
    """
    from ortools.sat.python import cp_model_helper as cmh  # the C++ layer: no pandas

    from ..cpsat import run_solver  # Ctrl-C stops a solve

    mask = np.asarray(mask, dtype=bool)
    rows, pl, cell = _placements(mask)
    m, n = len(rows), int(mask.sum())
    proto = cmh.CpModelProto()
    first = proto.variables.add()
    first.domain.extend([0, 1])
    if m > 1:
        proto.variables.extend([first] * (m - 1))
    order = np.argsort(cell, kind="stable")
    cuts = np.searchsorted(cell[order], np.arange(1, n))
    for lits in np.split(pl[order], cuts):
        proto.constraints.add().exactly_one.literals.extend(lits.tolist())
    proto.objective.vars.extend(range(m))
    proto.objective.coeffs.extend([1] * m)
    if hint is not None and len(hint):
        # placement number of each hinted row: rows are unique, so one int64 key each
        side = MAX_SIDE + 1
        key = lambda r: ((r[:, 0] * mask.shape[1] + r[:, 1]) * side  # noqa: E731
                         + r[:, 2]) * side + r[:, 3]
        all_keys = key(rows)
        srt = np.argsort(all_keys)
        pos = np.searchsorted(all_keys[srt], key(np.asarray(hint, dtype=np.int64)))
        on = srt[np.minimum(pos, m - 1)]
        if np.array_equal(all_keys[on], key(np.asarray(hint, dtype=np.int64))):
            val = np.zeros(m, dtype=np.int64)
            val[on] = 1
            proto.solution_hint.vars.extend(range(m))
            proto.solution_hint.values.extend(val.tolist())
    prm = cmh.SatParameters()
    prm.max_deterministic_time = max(float(time_limit), 0.001)
    # the wall clock only guards against runaway solves (a loaded machine, a cold start):
    # generous, so that the deterministic limit decides and a seed gives one answer
    prm.max_time_in_seconds = max(float(WALL_GUARD * time_limit + 0.5 if wall_limit is None
                                        else wall_limit), 0.001)
    prm.num_workers = int(workers)
    prm.random_seed = int(seed)
    prm.catch_sigint_signal = False  # Ctrl-C is Python's: run_solver stops the search
    # Measured on the biggest regions of BRICKS 3_holes (CPU seconds to the optimum, low:
    # 102 cells, medium: 410): CP-SAT's defaults 0.09 / 1.8, no presolve 0.03 / 0.6, no
    # presolve and no probing 0.01-0.02 / 0.4-0.7. Presolve and probing pay off on long
    # solves; these models are small.
    prm.cp_model_presolve = False
    prm.cp_model_probing_level = 0
    wrapper = cmh.SolveWrapper()
    wrapper.set_parameters(prm)
    resp = run_solver(wrapper, proto)
    if resp.status not in (cmh.CpSolverStatus.OPTIMAL, cmh.CpSolverStatus.FEASIBLE):
        return None, False, float(resp.deterministic_time)
    sol = np.asarray(resp.solution, dtype=np.int64)[:m]
    return (rows[sol > 0], resp.status == cmh.CpSolverStatus.OPTIMAL,
            float(resp.deterministic_time))


def _is_one_brick(mask: np.ndarray) -> bool:
    sx, sy = mask.shape
    return sx <= MAX_SIDE and sy <= MAX_SIDE and bool(LEGAL[sx, sy]) and bool(mask.all())


def layers_warm_start(voxels: np.ndarray, *, time_limit: float | None = None, seed: int = 0,
                      workers: int = 1, surface: np.ndarray | None = None,
                      schedule: str = "full", progress: Callable[[str], None] | None = None,
                      stats: dict | None = None, fallback: Layout | None = None) -> Layout:
    """Every 4-connected region of every layer tiled with its fewest bricks.

    Parameters
    ----------
    voxels : (X, Y, Z) bool
    time_limit : float, optional
        Seconds for the tilings, spent as estimated from CP-SAT's deterministic time
        (:data:`DET_PER_SECOND`, :data:`SOLVE_OVERHEAD`, :data:`CELL_OVERHEAD`; default:
        :data:`LAYERS_SHARE` of :func:`legocp.lns.auto_time_limit`). The OP warm start
        (hint and fallback) comes on top.
    seed, workers : int
        CP-SAT's seed and workers; with one worker the layout depends on the seed only.
    surface, schedule
        For the OP warm start (:func:`legocp.warm.op.op_warm_start`).
    progress : callable(str), optional
        Receives a line before the OP warm start and before the tilings.
    stats : dict, optional
        Filled with ``regions``, ``solved`` (regions given to CP-SAT), ``optimal``
        (of those, proven), ``improved`` (regions with fewer bricks than OP),
        ``op_bricks``, ``bricks``, ``deterministic_time``, ``seconds``.
    fallback : Layout, optional
        A layout of ``voxels`` whose bricks a region keeps unless CP-SAT finds fewer,
        instead of the OP warm start's (for example the window search's answer from OP,
        whose regions are far better tiled than OP's).

    Returns
    -------
    Layout
        Valid (:func:`legocp.layout.validate_layout`), never more bricks than the OP
        warm start of the same seed (or ``hint``) in any region.
    """
    from ..bounds import fractional_bound
    from ..regions import bounding_boxes, layer_labels

    t0 = time.perf_counter()
    voxels = check_voxels(voxels)
    if time_limit is None:
        from ..lns import auto_time_limit

        time_limit = LAYERS_SHARE * auto_time_limit(int(voxels.sum()))
    if progress:
        progress("warm start layers: OP bricks (the fallback)")
    op = fallback if fallback is not None else op_warm_start(voxels, seed=seed, surface=surface,
                                                     schedule=schedule)
    # regions: 4-connected within a layer
    n_reg, reg = layer_labels(voxels)
    bricks = op.bricks.astype(np.int64)
    # every OP brick lies in one region (a filled rectangle of one layer): its origin's
    brick_reg = reg[bricks[:, 0], bricks[:, 1], bricks[:, 2]]
    order_b = np.argsort(brick_reg, kind="stable")
    bounds_b = np.searchsorted(brick_reg[order_b], np.arange(1, n_reg + 2))
    slices = bounding_boxes(reg, n_reg)
    cells = np.bincount(reg.ravel(), minlength=n_reg + 1)[1:]
    n_op = np.diff(bounds_b)
    todo = []
    for i in range(n_reg):
        if n_op[i] <= 1:
            continue  # one brick: nothing fewer
        sl = slices[i]
        mask = reg[sl][:, :, 0] == i + 1
        if n_op[i] <= fractional_bound(mask):
            continue  # OP meets a lower bound: optimal already
        todo.append(i)
    # biggest regions first; each takes its share of what is left, by cells
    # (measured on BRICKS pug, 3_holes and armadillo low at 0.02-0.5 s: biggest first
    # saved more bricks than smallest first or most bricks above the bound per cell
    # first in 10 of 12 cases, e.g. 8 of 363 against 0 and 0 on pug at 0.02 s; on
    # armadillo at 0.5 s 99 of 519 against 97 and 100)
    todo.sort(key=lambda i: (-cells[i], i))
    left_time = float(time_limit)
    left_cells = int(cells[todo].sum()) if todo else 0
    wall_end = t0 + WALL_GUARD * float(time_limit) + 1.0
    if progress and todo:
        progress(f"warm start layers: tiling {len(todo)} of {n_reg} regions")
    new_rows = {}
    cache: dict[bytes, tuple] = {}
    info = {"regions": int(n_reg), "solved": 0, "optimal": 0, "improved": 0,
            "deterministic_time": 0.0}
    for i in todo:
        share = left_time * cells[i] / max(left_cells, 1)
        left_cells -= int(cells[i])
        overhead = SOLVE_OVERHEAD + CELL_OVERHEAD * int(cells[i]) ** 2
        det = (share - overhead) * DET_PER_SECOND  # CP-SAT's deterministic share
        if det < 1e-3 or time.perf_counter() > wall_end:
            continue
        sl = slices[i]
        mask = reg[sl][:, :, 0] == i + 1
        own = bricks[order_b[bounds_b[i]:bounds_b[i + 1]]]
        key = mask.shape, np.packbits(mask).tobytes()
        if key in cache:  # same region shape again: the same tiling
            rows, opt = cache[key]
        else:
            # No hint: measured on BRICKS 3_holes, pug and armadillo low with 0.2-0.4 s,
            # the OP bricks as a complete hint left 331-435 bricks where CP-SAT alone
            # reached 241-388 in the same time (3_holes 241 = its per-layer optimum):
            # without presolve, the search stays near the hint's poor tiling.
            rows, opt, used = tile_region(mask, None, time_limit=det, seed=seed,
                                          workers=workers)
            # charged in estimated seconds, from deterministic figures only: the same
            # regions are solved however loaded the machine
            left_time = max(left_time - used / DET_PER_SECOND - overhead, 0.0)
            info["deterministic_time"] += used
            info["solved"] += 1
            info["optimal"] += bool(opt)
            cache[key] = rows, opt
        if rows is not None and len(rows) < len(own):
            new_rows[i] = np.column_stack([rows[:, 0] + sl[0].start, rows[:, 1] + sl[1].start,
                                           np.full(len(rows), sl[2].start), rows[:, 2:]])
            info["improved"] += 1
    keep = ~np.isin(brick_reg, np.fromiter(new_rows, dtype=np.int64) + 1)
    out_rows = np.concatenate([bricks[keep], *new_rows.values()]) if new_rows else bricks
    layout = Layout.from_bricks(voxels.shape, out_rows)
    validate_layout(voxels, layout)
    info.update(op_bricks=int(op.n_bricks), bricks=int(layout.n_bricks),
                seconds=time.perf_counter() - t0)
    if stats is not None:
        stats.update(info)
    return layout


def op_then_layers(voxels: np.ndarray, *, time_limit: float, seed: int = 0,
                   workers: int = 1, first_share: float = 0.4, tiling_share: float = 0.3,
                   search: Callable | None = None, stats: dict | None = None) -> Layout:
    """OP and the window search for the first component count, then the tilings from its
    layout, then the search again: the better of the two searched layouts.

    The window search (``search``, default :func:`legocp.lns.exact_lns`) from the OP warm
    start gets ``first_share`` of ``time_limit`` (components come first); its layout is
    then the fallback of :func:`layers_warm_start` within ``tiling_share`` (its regions
    are far better tiled than OP's, so regions CP-SAT does not solve lose less), and the
    search runs again from the tilings in what is left. The second answer is kept only
    if no worse in (components, bricks) than the first, so the components are never
    worse than the first search's. ``time_limit`` is strict (``time.perf_counter``).
    """
    from ..graphs import owner_components

    if search is None:
        from ..lns import exact_lns as search
    t0 = time.perf_counter()
    first = search(voxels, op_warm_start(voxels, seed=seed), seed=seed, workers=workers,
                   time_limit=first_share * time_limit).layout
    st: dict = {}
    tiled = layers_warm_start(voxels, time_limit=tiling_share * time_limit, seed=seed,
                              workers=workers, fallback=first, stats=st)
    second = search(voxels, tiled, seed=seed, workers=workers,
                    time_limit=max(time_limit - (time.perf_counter() - t0),
                                   0.05 * time_limit)).layout

    def objective(lay):
        return int(owner_components(lay.owner, lay.n_bricks)[0]), lay.n_bricks

    best = second if objective(second) <= objective(first) else first
    if stats is not None:
        stats.update(first_bricks=first.n_bricks, tiled_bricks=st["bricks"],
                     regions_solved=st["solved"], regions_optimal=st["optimal"],
                     second_bricks=second.n_bricks, seconds=time.perf_counter() - t0)
    return best
