"""The paper's heuristic window reassembly (Algorithm 2, section 3.1): the baseline.

While there is more than one component, for at most ``components + 20`` iterations: pick a
random component that is never the largest, a random brick of it that shares an edge with
a brick of another component, a window of sides drawn from {5, 7} x {5, 7} x {3, 5} centred
on that brick's first cell; reset every brick that intersects the window to 1x1 bricks and
rebuild them with Algorithm 1 (the warm start's own priorities). Every iteration is kept,
as in the paper; the search does not reject worse layouts.

Examples
--------
>>> import numpy as np
>>> from legocp.warm import op_warm_start
>>> from legocp.layout import validate_layout
>>> vox = np.ones((6, 6, 3), dtype=bool)
>>> out = heuristic_reassembly(vox, op_warm_start(vox, seed=0), seed=0)
>>> validate_layout(vox, out.layout)
"""

from __future__ import annotations

import time

import numpy as np

from .graphs import owner_components, touching_other_component
from .layout import Layout, expand_cells, owner_grid, validate_layout
from .outcome import WindowOutcome
from .text import plural
from .voxels import surface_voxels
from .warm.merge import MODE_OP, MODE_RANDOM, merge_bricks, preferred_directions

__all__ = ["heuristic_reassembly", "EXTRA_ITERATIONS", "WINDOW_XY", "WINDOW_Z"]

EXTRA_ITERATIONS = 20
WINDOW_XY = (5, 7)
WINDOW_Z = (3, 5)


def heuristic_reassembly(voxels: np.ndarray, layout: Layout, *, seed: int = 0,
                         surface: np.ndarray | None = None, schedule: str = "full",
                         warm: str = "op", progress=None, max_iterations: int | None = None,
                         monotone: bool = False, time_limit: float | None = None,
                         labels: np.ndarray | None = None, **_ignored):
    """Algorithm 2 on ``layout``; returns a ``WindowOutcome`` with the final layout.

    ``labels`` (colour classes per voxel, -1 any; see :mod:`legocp.colour.labels`) are
    kept by every rebuild: bricks of two classes never merge, so a colour-legal layout
    stays colour-legal.

    ``monotone`` keeps a rebuilt window only if the layout is no worse in (components,
    bricks): not the paper's rule, but how the exact LNS uses these windows, as a cheap
    first attempt at connecting before CP-SAT. ``time_limit`` (seconds) stops it early.
    """
    t0 = time.perf_counter()
    colour = labels  # the colour classes: below, ``labels`` are component labels
    rng = np.random.default_rng(seed)
    mode = MODE_RANDOM if warm == "random" else MODE_OP
    border_vox = surface_voxels(voxels) if surface is None else (np.asarray(surface, bool)
                                                                 & voxels)
    pref = preferred_directions(voxels)
    rows = layout.bricks.copy()
    owner = layout.owner
    n_comp, labels = owner_components(owner, len(rows))
    start = (n_comp, len(rows))
    limit = n_comp + EXTRA_ITERATIONS if max_iterations is None else max_iterations
    it = accepted = 0
    t_connected = 0.0 if n_comp == 1 else None
    interrupted = False
    try:
        while it < limit and n_comp > 1:
            if time_limit is not None and it and time.perf_counter() - t0 >= time_limit:
                break
            it += 1
            brick = _pick_brick(rows, owner, labels, rng)
            dims = (rng.choice(WINDOW_XY), rng.choice(WINDOW_XY), rng.choice(WINDOW_Z))
            centre = rows[brick, :3]
            lo = np.maximum(centre - np.array(dims) // 2, 0)
            hi = np.minimum(centre + np.array(dims) // 2 + 1, voxels.shape)
            sub = owner[lo[0]:hi[0], lo[1]:hi[1], lo[2]:hi[2]]
            freed = np.unique(sub[sub >= 0])
            new_rows = _rebuild(voxels, rows, freed, border_vox, pref, schedule, mode,
                                int(rng.integers(1 << 30)), colour=colour)
            new_owner = owner_grid(voxels.shape, new_rows)
            new_comp, new_labels = owner_components(new_owner, len(new_rows))
            if monotone and (new_comp, len(new_rows)) > (n_comp, len(rows)):
                continue
            rows, owner, n_comp, labels = new_rows, new_owner, new_comp, new_labels
            accepted += 1
            if n_comp == 1 and t_connected is None:
                t_connected = time.perf_counter() - t0
            if progress:
                progress(f"reassembly {it}/{limit}: {plural(n_comp, 'component')}, "
                         f"{plural(len(rows), 'brick')}")
    except KeyboardInterrupt:
        interrupted = True
    out = Layout.from_bricks(voxels.shape, rows)
    validate_layout(voxels, out)
    stats = {"windows_tried": it, "windows_accepted": accepted, "iterations": it,
             "time_to_one_component": None if t_connected is None else round(t_connected, 4),
             "lns_seconds": round(time.perf_counter() - t0, 4),
             "start_components": start[0], "start_bricks": start[1]}
    return WindowOutcome(out, stats, interrupted)


def _pick_brick(rows, owner, labels, rng) -> int:
    """A random brick of a random non-largest component, touching another component."""
    area = rows[:, 3] * rows[:, 4]
    sizes = np.bincount(labels, weights=area, minlength=len(rows))
    largest = int(np.argmax(sizes))
    comp = rng.choice(np.setdiff1d(np.unique(labels), [largest]))
    cand = np.flatnonzero(touching_other_component(owner, labels) & (labels == comp))
    if len(cand) == 0:  # an island of its own: any of its bricks
        cand = np.flatnonzero(labels == comp)
    return int(rng.choice(cand))


def _rebuild(voxels, rows, freed, border_vox, pref, schedule, mode, seed,
             colour=None) -> np.ndarray:
    """Reset the ``freed`` bricks to 1x1 and run Algorithm 1 with only those in the queues."""
    keep = np.ones(len(rows), dtype=bool)
    keep[freed] = False
    kept = rows[keep]
    _, x, y, z = expand_cells(rows[freed])
    unit_rows = np.column_stack([x, y, z, np.ones((len(x), 2), np.int64)]).astype(np.int32)
    all_rows = np.concatenate([kept, unit_rows])
    owner = owner_grid(voxels.shape, all_rows)
    flat = owner[voxels]
    border = np.bincount(flat, weights=border_vox[voxels], minlength=len(all_rows)) > 0
    active = np.zeros(len(all_rows), dtype=bool)
    active[len(kept):] = True
    return merge_bricks(owner, all_rows, border, pref, schedule=schedule, mode=mode,
                        seed=seed, active=active, labels=colour)
