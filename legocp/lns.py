"""The large-neighbourhood search: free a window of the layout, re-solve it, keep the best.

First, greedy re-tiling windows (:mod:`legocp.retile`), compiled and thousands of times
cheaper than an exact window, take the easy savings. Then two phases of exact windows:

1. While the layout has more than one component: pick a secondary component at random
   (never the largest) and centre the window on one of its bricks that touches another
   component in its layer (the paper's rule).
2. Once connected, while time remains: windows anywhere, centred on a brick drawn with
   probability inversely proportional to its area (small bricks are where bricks can be
   saved), to reduce the number of bricks.

A window's answer is accepted only if the re-validated whole layout is lexicographically
no worse in (components, bricks). Window sides adapt (the CP-SAT Primer's LNS chapter):
they grow while solves finish fast and nothing improves, and shrink when a solve hits its
time limit. The search stops on the time limit, an iteration limit, or ``patience``
windows without improvement; Ctrl-C returns the best layout so far.

Examples
--------
>>> import numpy as np
>>> from legocp.warm import op_warm_start
>>> vox = np.ones((6, 6, 4), dtype=bool)
>>> out = exact_lns(vox, op_warm_start(vox, seed=1), time_limit=5, seed=1)
>>> out.stats["components"], out.stats["bricks"] <= op_warm_start(vox, seed=1).n_bricks
(1, True)
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from .exact.placements import run_ids
from .exact.window import solve_region
from .graphs import adjacency_pairs, attachment_pairs
from .layout import Layout, owner_grid, validate_layout
from .retile import greedy_windows

__all__ = ["LnsState", "exact_lns", "auto_time_limit", "WindowSizer"]

#: (side, height) of the greedy windows, in the order they run; measured on BRICKS low
#: and medium models, one-layer windows harvest fastest and 10 x 10 x 2 ones go deepest.
GREEDY_SHAPES = ((8, 1), (10, 2), (6, 2))

# Brickr's mean time on BRICKS measured on this machine (low, medium, high resolution),
# against mean voxels: the default time budget is half of it, interpolated in log-log.
_BRICKR_VOXELS = np.log([1850.0, 14600.0, 128000.0])
_BRICKR_SECONDS = np.log([0.115, 0.91, 27.1])


def auto_time_limit(n_voxels: int, factor: float = 0.45) -> float:
    """Default time budget for a model of ``n_voxels``: ``factor`` x Brickr's time."""
    t = np.exp(np.interp(np.log(max(n_voxels, 1)), _BRICKR_VOXELS, _BRICKR_SECONDS,
                         left=-np.inf, right=None))
    if n_voxels > 128000:  # extrapolate the last segment
        slope = (_BRICKR_SECONDS[2] - _BRICKR_SECONDS[1]) / (_BRICKR_VOXELS[2] - _BRICKR_VOXELS[1])
        t = np.exp(_BRICKR_SECONDS[2] + slope * (np.log(n_voxels) - _BRICKR_VOXELS[2]))
    if n_voxels < 1850:
        t = 0.115 * n_voxels / 1850.0
    return float(max(factor * t, 0.02))


class LnsState:
    """The current layout as flat arrays: brick rows, owner grid, component labels."""

    def __init__(self, voxels: np.ndarray, layout: Layout):
        self.voxels = voxels
        self.runs = run_ids(voxels)
        self.set_rows(layout.bricks)

    def set_rows(self, rows: np.ndarray) -> None:
        from scipy.sparse import csr_matrix
        from scipy.sparse.csgraph import connected_components

        self.rows = np.asarray(rows, dtype=np.int32)
        self.owner = owner_grid(self.voxels.shape, self.rows)
        n = len(self.rows)
        pairs = attachment_pairs(self.owner, n)
        g = csr_matrix((np.ones(len(pairs), np.int8), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
        self.n_components, self.labels = connected_components(g, directed=False)

    @property
    def objective(self) -> tuple[int, int]:
        return (int(self.n_components), len(self.rows))

    def layout(self) -> Layout:
        return Layout.from_bricks(self.voxels.shape, self.rows)

    def box_bricks(self, lo, hi) -> np.ndarray:
        sub = self.owner[lo[0]:hi[0], lo[1]:hi[1], lo[2]:hi[2]]
        ids = np.unique(sub)
        return ids[ids >= 0]

    def try_region(self, freed_ids: np.ndarray, **solve_options):
        """Re-solve the cells of ``freed_ids``; apply the answer if no worse. Returns
        ``(accepted, improved, result)``."""
        is_freed = np.zeros(len(self.rows) + 1, dtype=bool)
        is_freed[freed_ids] = True
        freed = is_freed[self.owner]  # owner -1 maps to the last, False entry
        fixed_owner = np.where(freed, -1, self.owner)
        res = solve_region(self.voxels, self.runs, fixed_owner, freed,
                           hint_rows=self.rows[freed_ids], **solve_options)
        if res.rows is None:
            return False, False, res
        before = self.objective
        new_rows = np.concatenate([self.rows[~is_freed[:-1]], res.rows])
        if (res.components, len(new_rows)) > before:
            return False, False, res
        old = self.rows
        self.set_rows(new_rows)
        if self.objective > before:  # the model predicted wrongly: never accept worse
            self.set_rows(old)
            return False, False, res
        return True, self.objective < before, res


@dataclass
class WindowSizer:
    """Adaptive window sides (x = y = ``side``, z = ``height``)."""

    side: int = 6
    height: int = 4
    min_side: int = 3
    max_side: int = 16
    fast: float = 0.3

    def dims(self) -> tuple[int, int, int]:
        return self.side, self.side, self.height

    def update(self, res, time_limit: float, improved: bool) -> None:
        if res.status not in ("optimal",):
            self.side = max(self.min_side, self.side - 1)
            self.height = max(2, min(self.height, self.side // 2 + 1))
        elif not improved and res.seconds < self.fast * time_limit:
            self.side = min(self.max_side, self.side + 1)
            self.height = min(6, max(self.height, self.side // 2))


@dataclass
class _Trace:
    points: list = field(default_factory=list)

    def add(self, t, state):
        self.points.append((round(t, 4), int(state.n_components), len(state.rows)))


def _window_box(centre, dims, shape):
    lo = np.array([max(0, c - d // 2) for c, d in zip(centre, dims)])
    hi = np.minimum(lo + np.array(dims), shape)
    return lo, hi


def _connect_centre(state: LnsState, rng) -> tuple | None:
    """A cell of a brick of a random secondary component that touches another component."""
    labels = state.labels
    sizes = np.bincount(labels, weights=state.rows[:, 3] * state.rows[:, 4])
    main = int(np.argmax(sizes))
    adj = adjacency_pairs(state.owner, len(state.rows))
    cross = adj[labels[adj[:, 0]] != labels[adj[:, 1]]]
    cand = np.unique(cross.ravel())
    cand = cand[labels[cand] != main]
    if len(cand) == 0:
        cand = np.flatnonzero(labels != main)
    comps = np.unique(labels[cand])
    comp = rng.choice(comps)
    brick = state.rows[rng.choice(cand[labels[cand] == comp])]
    return (int(brick[0] + rng.integers(brick[3])), int(brick[1] + rng.integers(brick[4])),
            int(brick[2]))


def _improve_centre(state: LnsState, rng) -> tuple:
    area = (state.rows[:, 3] * state.rows[:, 4]).astype(float)
    w = 1.0 / area
    brick = state.rows[rng.choice(len(state.rows), p=w / w.sum())]
    return (int(brick[0]), int(brick[1]), int(brick[2]))


def exact_lns(voxels: np.ndarray, layout: Layout, *, time_limit: float | None = None,
              window_time: float = 1.0, workers: int = 1, seed: int = 0,
              max_windows: int | None = None, patience: int | None = None,
              progress=None, trace: bool = False, improve: bool = True,
              parameters: dict | None = None, sizer: "WindowSizer | None" = None,
              greedy: bool = True, greedy_share: float = 0.5, **_ignored):
    """Improve ``layout`` with exact CP-SAT windows. Returns a ``WindowOutcome``.

    Parameters
    ----------
    time_limit : float, optional
        Total seconds for the search (default :func:`auto_time_limit`).
    window_time : float
        Upper bound of CP-SAT's time per window.
    max_windows, patience : int, optional
        Stop after this many windows, or after this many windows in a row without
        improvement (default: no limit / 50 + windows so far).
    improve : bool
        Continue reducing bricks once connected (phase 2).
    greedy, greedy_share : bool, float
        First run greedy re-tiling windows (:mod:`legocp.retile`) for at most this share
        of the time, until they stop paying.
    """
    from .solve import WindowOutcome

    t0 = time.perf_counter()
    if time_limit is None:
        time_limit = auto_time_limit(int(voxels.sum()))
    rng = np.random.default_rng(seed)
    start_bricks = layout.n_bricks
    g_tried = g_accepted = 0
    interrupted = False
    if greedy:
        # Deterministic when the search is bounded by a window count: no clock then.
        g_limit = 1e9 if max_windows is not None else greedy_share * time_limit
        rows = layout.bricks
        try:
            for _cycle in range(3):
                before = len(rows)
                for side, height in GREEDY_SHAPES:
                    left = g_limit - (time.perf_counter() - t0)
                    if left <= 0:
                        break
                    rows, st = greedy_windows(voxels, rows, n_windows=max(1000, len(rows)),
                                              side=side, height=height, time_limit=left,
                                              seed=int(rng.integers(1 << 30)))
                    g_tried += st["windows"]
                    g_accepted += st["accepted"]
                    if progress:
                        progress(f"greedy windows: {st['components']} components, "
                                 f"{len(rows)} bricks")
                if len(rows) > 0.998 * before or time.perf_counter() - t0 >= g_limit:
                    break
        except KeyboardInterrupt:
            interrupted = True
        layout = Layout.from_bricks(voxels.shape, rows)
    state = LnsState(voxels, layout)
    sizer = sizer or WindowSizer()
    tried = accepted = improved_count = since = 0
    spent = 0.0
    t_connected = (time.perf_counter() - t0) if state.n_components == 1 else None
    tr = _Trace()
    tr.add(time.perf_counter() - t0, state)
    best_bound = None
    try:
        while not interrupted:
            elapsed = time.perf_counter() - t0
            remaining = time_limit - elapsed
            if remaining <= 0.005 or (max_windows is not None and tried >= max_windows):
                break
            if patience is not None and since >= patience:
                break
            if max_windows is None and remaining < (spent / tried if tried else 0.02):
                break  # too little time left for a window: do not overrun the budget
            connecting = state.n_components > 1
            if not connecting and not improve:
                break
            centre = _connect_centre(state, rng) if connecting else _improve_centre(state, rng)
            lo, hi = _window_box(centre, sizer.dims(), voxels.shape)
            freed_ids = state.box_bricks(lo, hi)
            wt = min(window_time, remaining)  # what the sizer compares solve times with
            ok, better, res = state.try_region(freed_ids, time_limit=window_time,
                                               wall_limit=remaining, workers=workers,
                                               seed=int(rng.integers(1 << 30)),
                                               parameters=parameters)
            tried += 1
            spent += res.seconds
            accepted += ok
            improved_count += better
            since = 0 if better else since + 1
            sizer.update(res, wt, better)
            if state.n_components == 1 and t_connected is None:
                t_connected = time.perf_counter() - t0
            if trace:
                tr.add(time.perf_counter() - t0, state)
            if progress:
                progress(f"{state.n_components} components, {len(state.rows)} bricks, "
                         f"windows {accepted}/{tried} accepted, side {sizer.side}")
    except KeyboardInterrupt:
        interrupted = True
    layout_out = state.layout()
    validate_layout(voxels, layout_out)
    stats = {"windows_tried": tried, "windows_accepted": accepted,
             "windows_improved": improved_count, "greedy_windows_tried": g_tried,
             "greedy_windows_accepted": g_accepted,
             "time_to_one_component": None if t_connected is None else round(t_connected, 4),
             "lns_seconds": round(time.perf_counter() - t0, 4), "time_limit": time_limit,
             "start_bricks": start_bricks,
             "components": int(state.n_components), "bricks": len(state.rows)}
    if best_bound is not None:
        stats["objective_bound"] = best_bound
    if trace:
        stats["trace"] = tr.points
    return WindowOutcome(layout_out, stats, interrupted)
