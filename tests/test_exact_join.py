"""legocp.exact.join: the windows that join the per-layer tilings' components."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from legocp.budget import WorkBudget
from legocp.exact.join import join_components
from legocp.graphs import components
from legocp.layout import Layout, validate_layout
from legocp.regions import island_labels


def _objective(vox, rows):
    lay = Layout.from_bricks(vox.shape, rows)
    validate_layout(vox, lay)
    return components(lay)[0], len(rows)


def test_two_towers_become_one_component():
    vox = np.ones((8, 4, 2), dtype=bool)
    rows = np.array([[0, 0, 0, 8, 2], [0, 2, 0, 8, 2], [0, 0, 1, 8, 2], [0, 2, 1, 8, 2]])
    assert _objective(vox, join_components(vox, rows)) == (1, 5)


@settings(max_examples=20, deadline=None)
@given(st.integers(0, 2**31 - 1))
def test_join_is_valid_never_worse_and_deterministic(seed):
    """From the per-layer tilings of a random shape (the layout it is made for): a valid
    layout, no worse in (components, bricks), never fewer components than islands, and
    the same answer and work twice with a seed and a work budget."""
    from legocp.bounds import cover_lp

    rng = np.random.default_rng(seed)
    shape = (int(rng.integers(2, 6)), int(rng.integers(2, 6)), int(rng.integers(2, 4)))
    vox = rng.random(shape) < rng.uniform(0.5, 0.95)
    if not vox.any():
        vox[0, 0, :] = True
    _, rows, _ = cover_lp(vox, with_part=True)  # the LP's integral part ...
    from legocp.layout import expand_cells
    from legocp.warm import op_warm_start

    left = vox.copy()
    _, x, y, z = expand_cells(rows)
    left[x, y, z] = False
    if left.any():  # ... and 1x1 bricks where it is fractional
        rest = np.argwhere(left)
        rows = np.concatenate([rows, np.column_stack([rest, np.ones((len(rest), 2), int)])])
    start = _objective(vox, rows)
    answers = []
    for _ in range(2):
        b = WorkBudget(float(rng.choice([0.01, 0.5])) if not answers else answers[0][0])
        out = join_components(vox, rows, budget=b, seed=3)
        got = _objective(vox, out)
        assert got <= start
        assert got[0] >= island_labels(vox)[0]
        answers.append((b.seconds, sorted(map(tuple, out.tolist())), round(b.used, 9)))
    assert answers[0] == answers[1]
    # an OP layout is an exact cover too
    op = op_warm_start(vox, seed=0).bricks
    assert _objective(vox, join_components(vox, op, budget=WorkBudget(0.2))) <= \
        _objective(vox, op)
