"""A build order that stands: which bricks go in which step, and which steps need a hand.

A builder places a brick only on what is already built. In a layer-by-layer build a brick
of layer ``z`` rests on layer ``z - 1``; one that shares no stud with a brick below that
is itself held (a brick the finished model carries from above: an overhang) hangs in the
air until a brick of a later step locks it from above, so its step needs a hand. Whether
the partial model after a step also stands under its own weight, on the table or a
baseplate, is :func:`legocp.physics.analyze`'s answer.

:func:`standing_steps` orders the bricks so that

* every brick goes on held bricks: a brick that would hang (it rests on nothing held,
  only the layer above carries it) waits, and is pressed on from below in a step of its
  own after the layer that places a brick it hangs from (``Step.below``); only
  bricks that nothing ever holds (detached parts) are left, in steps marked ``hand``
  (:func:`held_from` names the step that locks a hanging step's bricks);
* a step is a compact patch: bricks in Morton (Z-curve) order of their position within
  the plan's tile (:func:`legocp.instructions.plan.tile_of`), cut into steps of at
  most ``max_step_bricks``, so a step's plan is one tile and one area.

:func:`check_steps` tells, for any steps, which partial models do not stand: bricks not
held (by connectivity to the support through placed bricks; every step), and, within a
work bound (:data:`PHYSICS_WORK`: the bricks of all analysed partial models together), the
physics analysis of every step's partial model, or of the layers' last steps (every
layer, or every k-th so that the work fits).

Examples
--------
A 2x2 on the table, a 1x4 over it hanging out on both sides, and a 1x1 under one end of
the 1x4 (layer 0, but not under anything else): it is placed first only because layer 0
is on the table, so nothing needs a hand:

>>> from legocp.layout import Layout
>>> lay = Layout.from_bricks((4, 2, 2), [[1, 0, 0, 2, 2], [0, 0, 1, 4, 1], [3, 1, 0, 1, 1]])
>>> [(s.bricks.tolist(), s.hand) for s in standing_steps(lay)]
[([0, 2], False), ([1], False)]

A 1x1 hanging under the end of a 1x4 (layer 1 of 3) is placed from below once the 1x4
above it is there:

>>> lay = Layout.from_bricks((4, 1, 3), [[0, 0, 0, 1, 1], [0, 0, 1, 1, 1], [3, 0, 1, 1, 1],
...                                      [0, 0, 2, 4, 1]])
>>> steps = standing_steps(lay)
>>> [(s.bricks.tolist(), s.layer) for s in steps], held_from(lay, steps)
([([0], 0), ([1], 1), ([3], 2), ([2], 1)], [None, None, None, None])
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ..layout import Layout
from .plan import tile_of, tiling

__all__ = ["Step", "building_steps", "standing_steps", "check_steps", "held_from", "StepCheck",
           "MAX_STEP_BRICKS", "PHYSICS_WORK"]

#: Default largest number of bricks in one step (more: the layer is split).
MAX_STEP_BRICKS = 20

@dataclass(frozen=True)
class Step:
    """One building step: ``bricks`` (row indices, in placing order) of layer ``layer``,
    sub-step ``part`` of ``parts``; ``below`` when they are pressed on from below (they
    hang under the layer above), ``hand`` when they hang on nothing held."""

    bricks: np.ndarray
    layer: int
    part: int
    parts: int
    hand: bool = False
    below: bool = False


def building_steps(layout: Layout, max_step_bricks: int = MAX_STEP_BRICKS) -> list[Step]:
    """The steps of ``layout`` in plain row order: layers bottom up, each split into
    ``ceil(n / max)`` parts of nearly equal size in (y, x) order.

    Raises ValueError for ``max_step_bricks < 1``.
    """
    if max_step_bricks < 1:
        raise ValueError(f"max_step_bricks must be at least 1, got {max_step_bricks}")
    b = layout.bricks
    order = np.lexsort((b[:, 0], b[:, 1], b[:, 2]))
    z = b[order, 2]
    layers, starts = np.unique(z, return_index=True)
    ends = np.append(starts[1:], len(order))
    steps = []
    for layer, s, e in zip(layers.tolist(), starts.tolist(), ends.tolist()):
        count = e - s
        parts = -(-count // max_step_bricks)
        for k, chunk in enumerate(np.array_split(order[s:e], parts)):
            steps.append(Step(chunk, int(layer), k + 1, parts))
    return steps

#: Default largest sum, over the analysed partial models, of their bricks for the physics
#: check (a bound on work, not time, so every machine checks the same steps): every
#: step's partial model when that fits, else the last step of every layer or of every
#: k-th. 0: none (the booklet's default: one analysis of 1,000 bricks takes about 0.5 s,
#: and a booklet of 2,000 bricks has 5 s in all).
PHYSICS_WORK = 0


def _pairs(layout: Layout) -> tuple[np.ndarray, np.ndarray]:
    """``(lower, upper)`` brick rows of every pair of attached bricks (unique)."""
    owner = layout.owner
    lo, up = owner[:, :, :-1], owner[:, :, 1:]
    m = (lo >= 0) & (up >= 0)
    n = max(layout.n_bricks, 1)
    key = np.unique(lo[m].astype(np.int64) * n + up[m])
    return key // n, key % n


def _morton(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Z-curve index of non-negative integer points (up to 2**16)."""
    def spread(v):
        v = v.astype(np.int64) & 0xFFFF
        v = (v | (v << 8)) & 0x00FF00FF
        v = (v | (v << 4)) & 0x0F0F0F0F
        v = (v | (v << 2)) & 0x33333333
        return (v | (v << 1)) & 0x55555555
    return spread(x) | (spread(y) << 1)


class _Held:
    """Which placed bricks are held (connected to the support through placed bricks),
    updated brick by brick."""

    def __init__(self, layout: Layout):
        lower, upper = _pairs(layout)
        n = layout.n_bricks
        self.nbr = [[] for _ in range(n)]
        for a, c in zip(lower.tolist(), upper.tolist()):
            self.nbr[a].append(c)
            self.nbr[c].append(a)
        self.ground = layout.bricks[:, 2] == layout.bricks[:, 2].min()
        self.placed = np.zeros(n, bool)
        self.held = np.zeros(n, bool)

    def would_hold(self, i: int) -> bool:
        return bool(self.ground[i]) or any(self.held[j] for j in self.nbr[i])

    def place(self, i: int) -> None:
        self.placed[i] = True
        if not self.would_hold(i):
            return
        self.held[i] = True
        stack = [i]
        while stack:
            k = stack.pop()
            for j in self.nbr[k]:
                if self.placed[j] and not self.held[j]:
                    self.held[j] = True
                    stack.append(j)


def standing_steps(layout: Layout, max_step_bricks: int = MAX_STEP_BRICKS) -> list[Step]:
    """Steps bottom up, each a compact patch of at most ``max_step_bricks`` bricks that all
    rest on held bricks; a brick that rests on nothing held (it hangs under the layer
    above) is placed, from below, in a step of its own after the layer that places the
    brick it hangs from. Bricks that nothing ever holds (detached parts) come last, in
    steps marked ``hand``.

    Raises ValueError for ``max_step_bricks < 1``.

    Notes
    -----
    O(n log n + pairs): one pass over the bricks in layer order; the held bricks grow by
    depth-first search, and the waiting ones are looked at again when a neighbour of
    theirs is placed.
    """
    if max_step_bricks < 1:
        raise ValueError(f"max_step_bricks must be at least 1, got {max_step_bricks}")
    b = np.asarray(layout.bricks, np.int64)
    if not len(b):
        return []
    tile = tile_of(b, *tiling(b))
    cx, cy = 2 * b[:, 0] + b[:, 3], 2 * b[:, 1] + b[:, 4]  # twice the centre
    key = _morton(cx - cx.min(), cy - cy.min())
    held = _Held(layout)
    waiting: set[int] = set()
    steps: list[Step] = []

    def patches(group: np.ndarray) -> list[np.ndarray]:
        # by tile, then along the Z-curve; cut where the tile changes (a step's plan is
        # one tile) and into nearly equal steps, then join neighbours that fit one step
        group = group[np.lexsort((key[group], tile[group]))]
        out: list[np.ndarray] = []
        for piece in np.split(group, np.flatnonzero(np.diff(tile[group])) + 1):
            for c in np.array_split(piece, -(-len(piece) // max_step_bricks)):
                if out and len(out[-1]) + len(c) <= max_step_bricks:
                    out[-1] = np.concatenate([out[-1], c])
                else:
                    out.append(c)
        return out

    def emit(chunks, layer, hand=False):
        for k, chunk in enumerate(chunks):
            steps.append(Step(chunk, int(layer), k + 1, len(chunks), hand))
            for i in chunk.tolist():
                held.place(i)

    def press_from_below():
        # the waiting bricks that what was placed now holds, until none is left
        while True:
            ready = np.array(sorted(j for j in waiting if held.would_hold(j)), np.int64)
            if not len(ready):
                return
            waiting.difference_update(ready.tolist())
            for z in np.unique(b[ready, 2]).tolist():
                chunks = patches(ready[b[ready, 2] == z])
                for k, c in enumerate(chunks):
                    steps.append(Step(c, int(z), k + 1, len(chunks), below=True))
                    for i in c.tolist():
                        held.place(i)

    for z in np.unique(b[:, 2]).tolist():
        members = np.flatnonzero(b[:, 2] == z)
        ok = np.array([held.would_hold(int(i)) for i in members], bool)
        waiting.update(members[~ok].tolist())
        if ok.any():
            emit(patches(members[ok]), z)
        if waiting:
            press_from_below()
    if waiting:  # never held: parts detached from the support
        rest = np.array(sorted(waiting), np.int64)
        for z in np.unique(b[rest, 2]).tolist():
            emit(patches(rest[b[rest, 2] == z]), z, hand=True)
    return steps


def held_from(layout: Layout, steps: list[Step]) -> list[int | None]:
    """For each step whose bricks hang when placed, the first step (1-based) after which
    all of them are held; None for the others."""
    held = _Held(layout)
    out: list[int | None] = [None] * len(steps)
    waiting: dict[int, np.ndarray] = {}
    for k, step in enumerate(steps):
        for i in step.bricks.tolist():
            held.place(i)
        if not held.held[step.bricks].all():
            waiting[k] = step.bricks
        for j in [j for j, rows in waiting.items() if held.held[rows].all()]:
            out[j] = k + 1
            del waiting[j]
    return out


@dataclass(frozen=True)
class StepCheck:
    """What :func:`check_steps` found: per step, ``hanging`` (bricks not held after the
    step) and ``stable`` (the physics answer for the partial model: True, False, or None
    when not analysed or undecided); ``physics`` says which steps were analysed
    (``"every step"``, ``"every layer"`` or ``"one layer in k"``: the last step of
    each, or ``"no step"``); ``seconds`` the time taken."""

    hanging: list[int]
    stable: list[bool | None]
    physics: str
    seconds: float

    @property
    def failing(self) -> list[int]:
        """Steps (1-based) whose partial model does not stand."""
        return [k + 1 for k, (h, s) in enumerate(zip(self.hanging, self.stable))
                if h or s is False]


def check_steps(layout: Layout, steps: list[Step], support: str = "table",
                physics_work: int = PHYSICS_WORK) -> StepCheck:
    """Which steps' partial models do not stand (see the module's description)."""
    from ..physics import analyze

    t0 = time.perf_counter()
    held = _Held(layout)
    hanging, sizes = [], []
    for step in steps:
        for i in step.bricks.tolist():
            held.place(i)
        hanging.append(int((held.placed & ~held.held).sum()))
        sizes.append(int(held.placed.sum()))
    last_of_layer = [k for k in range(len(steps))
                     if k + 1 == len(steps) or steps[k + 1].layer != steps[k].layer]
    if physics_work <= 0:
        which, mode = [], "no step"
    elif sum(sizes) <= physics_work:
        which, mode = list(range(len(steps))), "every step"
    else:
        stride = -(-sum(sizes[k] for k in last_of_layer) // max(physics_work, 1))
        which = last_of_layer[stride - 1::stride]
        mode = "every layer" if stride == 1 else f"one layer in {stride}"
    stable: list[bool | None] = [None] * len(steps)
    order = np.concatenate([s.bricks for s in steps])
    for k in which:
        if hanging[k]:
            continue  # a hand holds those bricks: counted as hanging, not analysed
        part = Layout.from_bricks(layout.shape, layout.bricks[np.sort(order[:sizes[k]])])
        stable[k] = analyze(part, support=support).stable
    return StepCheck(hanging, stable, mode, time.perf_counter() - t0)
