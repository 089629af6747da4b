"""Join the per-layer minimum tilings into one component per island, a few bricks at a time.

The per-layer minimum tilings (:func:`legocp.bounds.connected_brick_bound`, step 1) meet
the per-layer bound ``L`` and are often all but connected: on BRICKS low the components
they leave beside each island's largest are tiny (2 to 5 bricks, a column of 1x1 bricks
at an edge, a corner of two layers). The window search's connecting phase
(:func:`legocp.lns.exact_lns`) joins them too, but with Algorithm 2's windows and random
exact windows first, which spend bricks where none need go (bamboo_pen low: 349 bricks
in 3 components became 356 in one).

:func:`join_components` instead solves, for each minor component in turn (smallest
first), the CP-SAT region model (:mod:`legocp.exact.window`: components first, then
bricks) on the bricks of a box around it: the component's bounding box grown by
``margin`` cells in x and y and one layer below and above, the margin growing
(:data:`JOIN_MARGINS`) where a window joined nothing. A window's answer is taken only if
the whole layout, re-validated, is no worse in (components, bricks)
(:meth:`legocp.lns.LnsState.try_region`), so the result is a valid layout with at most
the components and, at the same components, at most the bricks of the start. It proves
nothing: it is a search.
"""

from __future__ import annotations

import numpy as np

from ..layout import Layout, validate_layout

__all__ = ["JOIN_MARGINS", "JOIN_MAX_FREED", "JOIN_WINDOW_TIME", "join_components"]

#: Margins (cells in x and y around a minor component's bounding box) of its windows, in
#: turn while one joins nothing. Small first: larger windows joined at a higher price in
#: bricks, CP-SAT not finishing them (eight BRICKS low models, bricks after joining the
#: tilings: 2, 3, 5 and one layer: 2,011; 4, 6: 2,033 (two models left split); 4, 6
#: and two layers: 2,082; 3, 5, two layers and 0.3 deterministic s a window: 2,009 at
#: about three times the work).
JOIN_MARGINS = (2, 3, 5)

#: A window around a whole component frees at most this many bricks; a larger component
#: gets a box of ``2 margin + 5`` cells a side instead, centred on one of its bricks that
#: touches another component in its layer (meshes at 1.2 litres left components of 31
#: and 45 bricks whose boxes made CP-SAT run seconds past its deterministic limit).
JOIN_MAX_FREED = 40

#: CP-SAT's deterministic limit for one join window.
JOIN_WINDOW_TIME = 0.1


def _minor_components(state, island_of_brick: np.ndarray) -> list[np.ndarray]:
    """The brick ids of every component but the largest of its island, smallest first."""
    labels = np.asarray(state.labels)
    uniq, inv, sizes = np.unique(labels, return_inverse=True, return_counts=True)
    comp_island = np.zeros(len(uniq), dtype=np.int64)
    comp_island[inv] = island_of_brick
    minor = []
    for isl in np.unique(comp_island):
        members = np.flatnonzero(comp_island == isl)
        if len(members) > 1:
            keep = members[np.argmax(sizes[members])]
            minor.extend(int(c) for c in members if c != keep)
    minor.sort(key=lambda c: (int(sizes[c]), c))
    return [np.flatnonzero(inv == c) for c in minor]


def join_components(voxels: np.ndarray, rows: np.ndarray, *, budget=None, seed: int = 0,
                    margins: tuple = JOIN_MARGINS, window_time: float = JOIN_WINDOW_TIME,
                    max_windows: int = 60, zm: int = 1) -> np.ndarray:
    """``rows`` (an exact cover of ``voxels``) with its minor components joined where
    windows around them can: ``(k, 5)`` rows, no worse in (components, bricks).

    ``margins``: the windows' margins in x and y, in turn; ``zm``: their layers below
    and above the component's; ``window_time``: CP-SAT's deterministic limit a window.
    ``budget`` (:class:`legocp.budget.WorkBudget`): every window is charged to it and
    none starts once it is spent; ``max_windows`` bounds the windows in any case. One
    worker and a seed give the same answer however loaded the machine is.

    >>> from legocp.graphs import owner_components
    >>> vox = np.ones((8, 4, 2), dtype=bool)  # each layer's minimum: two 2x8 bricks
    >>> rows = np.array([[0, 0, 0, 8, 2], [0, 2, 0, 8, 2], [0, 0, 1, 8, 2],
    ...                  [0, 2, 1, 8, 2]])  # stacked, they make two towers
    >>> out = join_components(vox, rows)
    >>> lay = Layout.from_bricks(vox.shape, out)
    >>> owner_components(lay.owner, lay.n_bricks)[0], len(out)
    (1, 5)
    """
    from ..budget import DET_PER_SECOND
    from ..graphs import touching_other_component
    from ..lns import LnsState
    from ..regions import island_labels

    v = np.asarray(voxels, dtype=bool)
    state = LnsState(v, Layout.from_bricks(v.shape, np.asarray(rows, dtype=np.int64)))
    isl = island_labels(v)[1]
    rng = np.random.default_rng(seed)
    failed: set = set()  # (component's cells, margin) that joined nothing
    windows = 0
    while windows < max_windows:
        if budget is not None and budget.left() <= 0.005:
            break
        r = state.rows
        minor = _minor_components(state, isl[r[:, 0], r[:, 1], r[:, 2]])
        pick = None
        for ids in minor:
            key = np.packbits(np.isin(state.owner, ids)).tobytes()
            margin = next((m for m in margins if (key, m) not in failed), None)
            if margin is not None:
                pick = ids, key, margin
                break
        if pick is None:
            break
        ids, key, margin = pick
        b = state.rows[ids]
        lo = np.maximum(b[:, :3].min(axis=0) - [margin, margin, zm], 0)
        hi = np.minimum(np.max(b[:, :3] + np.column_stack([b[:, 3], b[:, 4],
                                                           np.ones(len(b), b.dtype)]),
                               axis=0) + [margin, margin, zm], v.shape)
        freed_ids = state.box_bricks(lo, hi)
        if len(freed_ids) > JOIN_MAX_FREED:
            # a large component: a box where it meets another one in a layer instead
            touch = ids[touching_other_component(state.owner, state.labels)[ids]]
            if not len(touch):
                failed.add((key, margin))
                continue
            c = state.rows[touch[int(rng.integers(len(touch)))]].astype(np.int64)
            centre = c[:3] + [c[3] // 2, c[4] // 2, 0]
            lo = np.maximum(centre - [margin + 2, margin + 2, zm], 0)
            hi = np.minimum(centre + [margin + 3, margin + 3, zm + 1], v.shape)
            freed_ids = state.box_bricks(lo, hi)
        limit = window_time
        if budget is not None:
            limit = max(min(window_time, budget.left() * DET_PER_SECOND), 0.001)
        before = state.n_components
        _, _, res = state.try_region(freed_ids, box=(lo, hi), time_limit=limit,
                                     wall_limit=1e9, seed=int(rng.integers(1 << 30)))
        windows += 1
        if budget is not None:
            budget.charge("cpsat", det_time=res.deterministic_time,
                          placements=res.n_placements, solves=1)
        if state.n_components >= before:
            failed.add((key, margin))
    out = state.rows.astype(np.int64)
    validate_layout(v, Layout.from_bricks(v.shape, out))
    return out
