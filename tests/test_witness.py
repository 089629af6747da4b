"""The layered witness and its exact repair (``legocp.physics.witness``, ``.local.repair``).

Soundness is checked through the sparse LP's own assembly (:func:`legocp.physics.lp.assemble`,
which shares no code with the witness or the repair): a "balanced" answer's press and pull
satisfy ``A_eq x = b_eq`` within :data:`SLACK_TOL` per brick, with press ``>= 0`` and every
pull in ``[0, 1]`` T. Agreement is checked against the exact maximin LP (``method="lp"``).
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from legocp.layout import Layout
from legocp.physics import analyze, contacts
from legocp.physics.lp import SLACK_TOL, assemble
from legocp.physics.witness import ground_distance, layered_witness, repaired_witness

#: Found by a search over random stacks (strategies.random_layout_rows, seed 2359, 4x2x4):
#: the plain witness leaves a brick short (0.004 T with focused rounds: brick 8, a 1x1 on
#: the table under the 3x1 and the 4x2 roof); the exact LP says the layout stands
#: (maximin 0.0086).
GREEDY_FAILS = [[1, 0, 2, 1, 1], [0, 1, 0, 1, 1], [0, 0, 3, 4, 2], [2, 1, 1, 1, 1],
                [0, 0, 2, 1, 1], [2, 1, 0, 1, 1], [0, 1, 2, 3, 1], [0, 1, 1, 1, 1],
                [1, 1, 0, 1, 1], [1, 0, 1, 1, 2], [3, 1, 0, 1, 1], [3, 0, 1, 1, 1],
                [3, 0, 2, 1, 1], [3, 1, 2, 1, 1], [3, 1, 1, 1, 1], [2, 0, 1, 1, 1],
                [2, 0, 2, 1, 1], [3, 0, 0, 1, 1]]


def lay(rows, shape=None) -> Layout:
    rows = np.asarray(rows, dtype=np.int64)
    if shape is None:
        shape = tuple(int(v) for v in
                      (np.max(rows[:, [0, 1]] + rows[:, [3, 4]], axis=0).tolist()
                       + [int(rows[:, 2].max()) + 1]))
    return Layout.from_bricks(shape, rows)


def assert_sound(c, w):
    """``w``'s forces balance every brick in the LP's own matrix, within their bounds."""
    _, A_eq, b_eq, *_ = assemble(c, np.zeros(c.n_bricks, np.int64))
    x = np.concatenate([w.press.ravel(), w.pull])
    per_brick = np.abs(A_eq[:, :len(x)] @ x - b_eq).reshape(-1, 3).sum(axis=1)
    assert per_brick.max() <= SLACK_TOL
    assert w.press.min() >= 0 and w.pull.min() >= 0 and w.pull.max() <= 1


def test_the_repair_balances_what_the_plain_witness_cannot():
    layout = lay(GREEDY_FAILS)
    c = contacts(layout, "table")
    for focused in (False, True):
        plain = layered_witness(c, layout.bricks[:, 2], focused=focused)
        assert not plain.balanced and len(plain.failing)
    exact = analyze(layout, "table", method="lp")
    assert exact.stable
    w = repaired_witness(c, layout.bricks[:, 2])
    assert w.balanced and w.repair_rounds >= 1 and len(w.failing) == 0
    assert_sound(c, w)
    # an upper bound on the least worst utilisation, as every stable distribution
    assert w.joint_pull().max() >= exact.max_utilisation - 1e-9


def test_the_repair_changes_only_joints_inside_its_regions():
    """Every joint whose forces moved has both ends in a region the repair solved (or is a
    region brick's joint to the support): bricks outside keep their balance untouched."""
    from legocp.physics.local import repair

    layout = lay(GREEDY_FAILS)
    c = contacts(layout, "table")
    z = layout.bricks[:, 2]
    plain = layered_witness(c, z)
    r = repair(c, plain.press, plain.pull, ground_distance(c, z), hops=((1, None),))
    assert r.rounds == 1
    inside = np.zeros(c.n_bricks, bool)
    inside[r.region[0]] = True
    moved = (np.abs(r.press - plain.press).sum(axis=1)
             + np.bincount(c.knob_joint, np.abs(r.pull - plain.pull), c.n_joints)) > 0
    lower_in = np.where(c.lower >= 0, inside[np.maximum(c.lower, 0)], True)
    assert (inside[c.upper] & lower_in)[moved].all()
    # the residuals it reports are measured: outside the region they are the plain ones
    assert np.allclose(r.residual[~inside], plain.residual[~inside])


def test_no_repair_without_time_or_for_a_part_in_the_air():
    from legocp.physics.local import repair

    layout = lay(GREEDY_FAILS)
    c = contacts(layout, "table")
    z = layout.bricks[:, 2]
    plain = layered_witness(c, z)
    r = repair(c, plain.press, plain.pull, ground_distance(c, z), time_limit=0.0)
    assert r.rounds == 0 and not r.balanced
    assert np.array_equal(r.press, plain.press) and np.array_equal(r.pull, plain.pull)
    floating = lay([[0, 0, 0, 2, 2], [0, 0, 1, 2, 2], [4, 0, 2, 1, 1]], shape=(5, 2, 3))
    w = repaired_witness(contacts(floating, "table"), floating.bricks[:, 2])
    assert not w.balanced and w.repair_rounds == 0 and w.failing.tolist() == [2]


@pytest.mark.parametrize("support", ["table", "plate"])
def test_a_layout_that_cannot_stand_is_never_repaired(support):
    """A 1x2 carrying k aligned 1x8s that overhang by seven studs: it tips on the table
    for every k and breaks on the plate from k = 6 (tests/test_physics.py)."""
    k = 6
    layout = lay([[0, 0, 0, 2, 1]] + [[1, 0, z, 8, 1] for z in range(1, k + 1)])
    c = contacts(layout, support)
    assert analyze(layout, support, method="lp").stable is False
    w = repaired_witness(c, layout.bricks[:, 2])
    assert not w.balanced and len(w.failing)


@st.composite
def stacks(draw):
    """Random small stacks: each layer's bricks placed over the previous layer's cells."""
    from strategies import random_layout_rows

    rng = np.random.default_rng(draw(st.integers(0, 10_000)))
    shape = draw(st.sampled_from([(6, 4, 4), (4, 2, 4), (5, 3, 5)]))
    return shape, random_layout_rows(rng, shape)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(stacks(), st.sampled_from(["table", "plate"]))
def test_the_repaired_witness_agrees_with_the_exact_lp_whenever_it_answers(case, support):
    shape, rows = case
    rows = np.asarray(rows)
    if len(rows) == 0:
        return
    layout = Layout.from_bricks(shape, rows)
    c = contacts(layout, support)
    z = layout.bricks[:, 2]
    plain = layered_witness(c, z)
    w = repaired_witness(c, z)
    if plain.balanced:  # nothing to repair: the same distribution
        assert w.balanced and w.repair_rounds == 0
    focused = layered_witness(c, z, focused=True)
    if focused.balanced:  # the focused rounds (large layouts) are as sound
        assert_sound(c, focused)
        assert analyze(layout, support, method="lp").stable
    if w.balanced:
        assert_sound(c, w)
        exact = analyze(layout, support, method="lp")
        assert exact.stable
        assert w.joint_pull().max() >= exact.max_utilisation - 1e-6
    else:
        # not balanced proves nothing; but the failing bricks it names are measured
        assert (w.residual[w.failing] > SLACK_TOL).all()


def test_analyze_falls_back_on_the_repaired_witness_when_the_interior_point_fails(monkeypatch):
    """When the interior point method neither converges nor certifies, ``analyze`` asks
    the repaired witness: "local" (stable, measured from its forces) where the plain
    witness alone leaves a brick short, "witness" where it balances alone."""
    import legocp.physics as physics

    monkeypatch.setattr(physics, "MAXIMIN_BRICKS", 10)  # the interior point first
    monkeypatch.setattr(physics, "solve_feasibility", lambda *a, **k: None)
    r = analyze(lay(GREEDY_FAILS), "table")
    assert r.method == "local" and r.stable and np.isfinite(r.max_utilisation)
    floor = [[x, y, 0, 1, 1] for x in range(4) for y in range(3)] + [[0, 0, 1, 2, 2]]
    ok = analyze(lay(floor), "table")
    assert ok.method == "witness" and ok.stable
