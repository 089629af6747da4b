"""More connecting windows for a coloured layout that the search left in pieces.

Colour makes connecting harder: a brick may not join two colours, so the bonds that tie a
layout together are fewer and the connecting windows need more tries. On a small model
the default budget (scaled to the voxels: 0.02 s at 70 voxels, ten times that while
disconnected) can end before the first CP-SAT window has done its work, and a shape the
colour classes let be connected comes out in pieces (a 67-voxel box with 2 x 2 colour
patches: 3 components at the default budget, 1 after 60 windows).

:func:`reconnect_coloured` runs, after the search, a fixed number of exact connecting
windows (:func:`legocp.lns.exact_lns` with ``max_windows``, no brick-saving phase), so it
is bounded by work, not by the clock. It is skipped when the layout is connected, or when
the prover's cheap arguments on the colour classes (isolated voxels and runs,
:mod:`legocp.prove`) already show every extra component unavoidable: then no window can
help (the diagonal bands of ``experiments/bench_colour.py`` at low and high).

The same bound stops the search's own connecting windows (:class:`ColourFloor`, given to
:func:`legocp.lns.exact_lns` as its ``component_floor``): computed once, and only when
the layout is still disconnected where the exact connecting windows would start, so a
layout that colour forces apart spends its budget on bricks.
"""

from __future__ import annotations

import numpy as np

__all__ = ["reconnect_coloured", "ColourFloor", "cheap_colour_bound", "RECONNECT_WINDOWS",
           "RECONNECT_WINDOW_TIME"]

#: Exact connecting windows of :func:`reconnect_coloured`.
RECONNECT_WINDOWS = 60

#: CP-SAT's deterministic time limit per window there.
RECONNECT_WINDOW_TIME = 0.5


def cheap_colour_bound(voxels: np.ndarray, labels: np.ndarray) -> int:
    """Components of every coloured layout by the prover's cheap arguments (islands,
    isolated voxels, isolated runs, on one-colour placements); no CP-SAT."""
    from ..bounds import component_lower_bound
    from ..prove import (attachable_cover, island_labels, isolated_run_proofs,
                         isolated_voxel_proofs)

    n_isl, isl = island_labels(voxels)
    pairs = attachable_cover(voxels, labels)
    proofs = isolated_voxel_proofs(voxels, isl, n_isl, pairs[0], labels)
    proofs += isolated_run_proofs(voxels, isl, n_isl, pairs, labels)
    return component_lower_bound(voxels, proofs, labels=isl)


class ColourFloor:
    """:func:`cheap_colour_bound` of one model, computed on the first call and kept (the
    search and :func:`reconnect_coloured` ask for it; on BRICKS bunny_alessia high it
    takes 0.6 to 0.7 CPU s).

    >>> lab = np.array([0, 1], np.int32).reshape(2, 1, 1)
    >>> floor = ColourFloor(np.ones((2, 1, 1), bool), lab); floor(), floor.value
    (2, 2)
    """

    def __init__(self, voxels: np.ndarray, labels: np.ndarray):
        self.voxels, self.labels = voxels, labels
        self.value: int | None = None

    def __call__(self) -> int:
        if self.value is None:
            self.value = int(cheap_colour_bound(self.voxels, self.labels))
        return self.value


def reconnect_coloured(voxels: np.ndarray, layout, labels: np.ndarray, *, seed: int = 0,
                       windows: int = RECONNECT_WINDOWS,
                       window_time: float = RECONNECT_WINDOW_TIME, optional=None,
                       floor: ColourFloor | None = None):
    """``(layout, stats)``: ``layout`` with fewer components when connecting windows find
    them (never more, never more bricks at equal components: the windows' acceptance rule),
    and what was done (``{"reconnect": "connected" | "proven" | "windows", ...}``).
    ``floor``: the model's :class:`ColourFloor`, when the search has one (its bound is
    then not computed again)."""
    from ..graphs import components
    from ..lns import exact_lns

    n = components(layout)[0]
    if n <= 1:
        return layout, {"reconnect": "connected"}
    bound = (floor or ColourFloor(voxels, labels))()
    if bound >= n:
        return layout, {"reconnect": "proven", "components_bound": int(bound)}
    out = exact_lns(voxels, layout, labels=labels, seed=seed, max_windows=windows,
                    window_time=window_time, time_limit=1e9, improve=False, greedy=False,
                    optional=optional, component_floor=int(bound))
    after = out.stats["components"]
    return out.layout, {"reconnect": "windows", "components_before": int(n),
                        "components_after": int(after),
                        "windows_tried": int(out.stats["windows_tried"]),
                        "interrupted": bool(out.interrupted)}
