"""legocp.stable: layouts that break are re-bonded until they stand, never made worse.

The failing layouts are written out brick by brick: the search starts from them, not from
whatever the solver would have produced, so each test says which weak joint it repairs.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from strategies import layout_rows

from legocp.cli import EXIT_BAD_INPUT, EXIT_OK, main
from legocp.graphs import components
from legocp.layout import Layout, validate_layout
from legocp.physics import analyze
from legocp.stable import (cannot_stand, crossing_cost, greedy_cover, make_stable,
                           physics_score)


def arm_on_a_post() -> tuple[np.ndarray, Layout]:
    """A 2x2 post six layers high carrying a 2-wide, 2-high arm of 26 studs. The seams of
    the two arm layers sit one stud apart at x = 7-8, so the 2x8 of layer 7 over x 0-7
    holds the whole arm beyond through 2 knobs (x = 7): 1.9 times their capacity on a
    baseplate."""
    vox = np.zeros((26, 2, 8), bool)
    vox[:2, :2] = True
    vox[:, :, 6:] = True
    rows = [[0, 0, z, 2, 2] for z in range(6)]
    rows += [[0, 0, 6, 1, 2], [1, 0, 6, 6, 2], [7, 0, 6, 8, 2], [15, 0, 6, 8, 2],
             [23, 0, 6, 3, 2], [0, 0, 7, 8, 2], [8, 0, 7, 8, 2], [16, 0, 7, 8, 2],
             [24, 0, 7, 2, 2]]
    return vox, Layout.from_bricks(vox.shape, rows)


def tee_on_a_table() -> tuple[np.ndarray, Layout]:
    """A symmetric T on a table: a 2x2 post three layers high (x 10-11) under a 2-wide,
    2-high bar of 22 studs. The T as a whole stands (its centre of mass is over the post),
    but this layout bonds its left half to the post through a weak joint."""
    vox = np.zeros((22, 2, 5), bool)
    vox[10:12, :2] = True
    vox[:, :, 3:] = True
    rows = [[0, 0, 4, 8, 2], [10, 0, 3, 8, 2], [11, 0, 4, 8, 2], [0, 0, 3, 6, 2],
            [6, 0, 3, 4, 2], [18, 0, 3, 3, 2], [19, 0, 4, 3, 2], [10, 0, 2, 2, 2],
            [10, 0, 1, 2, 2], [8, 1, 4, 3, 1], [8, 0, 4, 2, 1], [21, 0, 3, 1, 2],
            [10, 0, 0, 1, 2], [11, 0, 0, 1, 2], [10, 0, 4, 1, 1]]
    return vox, Layout.from_bricks(vox.shape, rows)


def head_on_a_neck() -> tuple[np.ndarray, Layout]:
    """A 2x2 post six layers high; from its top a neck 2 wide, 2 high and 2 long runs out
    to a 6 x 6 x 3 head. This layout (a random greedy cover) hangs the head from the neck
    through a joint that breaks on a baseplate; other layouts of the same voxels hold."""
    vox = np.zeros((10, 6, 7), bool)
    vox[:2, :2, :6] = True
    vox[:4, :2, 4:6] = True
    vox[4:, :, 4:] = True
    rows = [[1, 0, 5, 8, 2], [1, 0, 4, 8, 2], [4, 3, 4, 6, 2], [4, 4, 6, 6, 2],
            [4, 0, 6, 6, 2], [6, 2, 6, 4, 2], [6, 3, 5, 4, 2], [4, 5, 5, 6, 1],
            [4, 5, 4, 6, 1], [0, 0, 2, 2, 2], [4, 2, 5, 4, 1], [0, 0, 3, 2, 2],
            [5, 2, 4, 4, 1], [0, 0, 0, 2, 2], [9, 0, 5, 1, 3], [0, 0, 1, 1, 2],
            [5, 3, 5, 1, 2], [0, 0, 4, 1, 2], [5, 2, 6, 1, 2], [9, 0, 4, 1, 1],
            [4, 2, 6, 1, 1], [8, 2, 5, 1, 1], [4, 3, 5, 1, 2], [1, 0, 1, 1, 2],
            [0, 1, 5, 1, 1], [9, 2, 4, 1, 1], [4, 2, 4, 1, 1], [9, 1, 4, 1, 1],
            [4, 3, 6, 1, 1], [0, 0, 5, 1, 1]]
    return vox, Layout.from_bricks(vox.shape, rows)


def _objective(vox, layout, support):
    rep = analyze(layout, support)
    assert rep.stable is not None
    return components(layout)[0], physics_score(rep)[0]


@pytest.mark.parametrize("case, support", [(arm_on_a_post, "plate"),
                                           (head_on_a_neck, "plate"),
                                           (tee_on_a_table, "table")])
def test_a_weak_joint_is_rebonded_until_the_layout_stands(case, support):
    vox, weak = case()
    validate_layout(vox, weak)
    before = analyze(weak, support)
    assert before.stable is False and len(before.failing_joints) >= 1
    lay, stats = make_stable(vox, weak, support=support, time_limit=60, seed=0)
    validate_layout(vox, lay)
    after = analyze(lay, support)
    assert after.stable
    assert components(lay)[0] == components(weak)[0] == 1
    assert stats["result"] == "repaired" and stats["stable_after"] is True
    assert stats["stable_before"] is False and stats["failing_before"] >= 1
    assert stats["failing_after"] == 0 and stats["windows_accepted"] >= 1
    assert stats["windows_accepted"] <= stats["windows_tried"]
    assert stats["bricks_after"] == lay.n_bricks


def test_the_arm_breaks_on_its_weak_joint_and_the_repair_rebuilds_it():
    """The failing joint is the 2-knob one at x = 7; the repaired layout no longer has
    it."""
    vox, weak = arm_on_a_post()
    rep = analyze(weak, "plate")
    (j,) = rep.failing_joints
    assert weak.bricks[rep.joint_lower[j]].tolist() == [7, 0, 6, 8, 2]
    assert weak.bricks[rep.joint_upper[j]].tolist() == [0, 0, 7, 8, 2]
    assert rep.joint_knobs[j] == 2
    lay, _ = make_stable(vox, weak, support="plate", time_limit=60, seed=0)
    assert analyze(lay, "plate").stable
    rows = lay.bricks.tolist()
    assert not ([7, 0, 6, 8, 2] in rows and [0, 0, 7, 8, 2] in rows)


def test_a_layout_that_stands_is_returned_as_it_is():
    vox, weak = arm_on_a_post()
    lay, _ = make_stable(vox, weak, support="plate", time_limit=60, seed=0)
    again, stats = make_stable(vox, lay, support="plate", time_limit=60, seed=0)
    assert stats["result"] == "stable" and stats["windows_tried"] == 0
    assert np.array_equal(again.bricks, lay.bricks)


def test_a_cantilever_that_tips_on_a_table_is_reported_impossible():
    """The same arm on a table: its centre of mass is 10 studs beyond the 2x2 post, so no
    layout stands. The search says so without trying windows; the layout is unchanged and
    its failing brick is named by the analysis."""
    vox, weak = arm_on_a_post()
    (why,) = cannot_stand(vox, "table")
    assert "centre of mass" in why["reason"]
    assert cannot_stand(vox, "plate") == []
    lay, stats = make_stable(vox, weak, support="table", time_limit=60, seed=0)
    assert stats["result"] == "impossible" and stats["windows_tried"] == 0
    assert stats["impossible"][0]["voxels"] == int(vox.sum())
    assert np.array_equal(lay.bricks, weak.bricks)
    rep = analyze(lay, "table")
    assert rep.stable is False and len(rep.failing_bricks) + len(rep.failing_joints) >= 1


def test_a_post_too_thin_for_its_arm_is_reported_on_a_plate():
    """A 2x2 post carrying a 3-high arm of 24 studs: its 4 knobs on the baseplate hold at
    most 0.98 N x (2 x 1.5 + 2 x 0.5) studs = 3.9 N stud, the arm weighs at least
    144 x 0.269 g at a lever of about 13 studs (5 N stud)."""
    vox = np.zeros((26, 2, 9), bool)
    vox[:2, :2] = True
    vox[:, :, 6:] = True
    (why,) = cannot_stand(vox, "plate")
    assert why["layer"] == -1 and "baseplate" in why["reason"]
    lay = Layout.from_owner(np.where(vox, np.arange(vox.size).reshape(vox.shape), -1))
    _, stats = make_stable(vox, lay, support="plate", time_limit=60)
    assert stats["result"] == "impossible" and stats["windows_tried"] == 0


def test_a_one_knob_neck_under_a_heavy_arm_is_reported_at_its_layer():
    """A 16x4 base two layers high (so the whole stands over it), a 1x1 neck at its corner
    (layers 2-3), then a 2-wide arm of 16 studs over the base: the one knob between layers
    1 and 2 cannot hold the arm, on either support."""
    vox = np.zeros((16, 4, 6), bool)
    vox[:, :, :2] = True
    vox[0, 0, 2:4] = True
    vox[:, :2, 4:] = True
    for support in ("table", "plate"):
        (why,) = cannot_stand(vox, support)
        assert why["layer"] == 1 and "1 knob(s) between layers 1 and 2" in why["reason"]


@settings(max_examples=40, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(layout_rows(max_side=6, max_height=4), st.sampled_from(["table", "plate"]))
def test_cannot_stand_never_contradicts_the_analysis(drawn, support):
    """Whenever some cut is reported, the analysis of a random layout of those voxels
    does not find it stable."""
    shape, rows = drawn
    layout = Layout.from_bricks(shape, rows)
    vox = layout.voxels()
    if vox.any() and cannot_stand(vox, support):
        assert analyze(layout, support).stable is not True


def test_cannot_stand_is_sound_on_shapes_that_stand():
    """A T whose bar is centred over its post, and a box, are never reported; a floating
    island is."""
    vox, _ = tee_on_a_table()
    assert cannot_stand(vox, "table") == []
    assert cannot_stand(np.ones((4, 2, 3), bool), "table") == []
    # the widest overhang a 2-stud base can carry at the most favourable densities
    vox = np.zeros((3, 1, 2), bool)
    vox[:2, 0, 0] = True
    vox[:, 0, 1] = True
    assert cannot_stand(vox, "table") == []  # centre over the base whatever the bricks
    floating = np.zeros((3, 3, 3), bool)
    floating[0, 0, 0] = True
    floating[2, 2, 2] = True
    (why,) = cannot_stand(floating, "table")
    assert "floats" in why["reason"]


def test_crossing_cost_prefers_bricks_that_run_past_the_joint():
    P = np.array([[0, 0, 7, 8, 2],    # ends on the joint (x 7): margin 0
                  [4, 0, 7, 8, 2],    # x 4-11: 3 studs past it on both sides
                  [6, 0, 6, 4, 2],    # x 6-9: 1 on the left
                  [7, 0, 6, 1, 2],    # the joint's cells only
                  [0, 0, 5, 8, 2]])   # another layer
    assert crossing_cost(P, (7, 8, 0, 2), layers=(6, 7)).tolist() == [3, 0, 2, 3, 0]


def test_greedy_cover_is_an_exact_cover_that_follows_its_cost():
    vox, weak = arm_on_a_post()
    rng = np.random.default_rng(1)
    rows = greedy_cover(vox, rng=rng)
    validate_layout(vox, Layout.from_bricks(vox.shape, rows))
    # cost 1 on every brick crossing x = 7 | 8 in layer 7: the cover puts a seam there
    rows = greedy_cover(vox, lambda P: ((P[:, 2] == 7) & (P[:, 0] < 8)
                                        & (P[:, 0] + P[:, 3] > 8)).astype(int), rng=rng)
    lay = Layout.from_bricks(vox.shape, rows)
    validate_layout(vox, lay)
    assert lay.owner[7, 0, 7] != lay.owner[8, 0, 7]


@settings(max_examples=15, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(layout_rows(max_side=6, max_height=4), st.sampled_from(["table", "plate"]),
       st.integers(0, 3))
def test_never_worse_in_components_and_failures(drawn, support, seed):
    """Random legal layouts (most of them with loose or tipping bricks): the result is a
    legal layout of the same voxels, never worse in (components, failures)."""
    shape, rows = drawn
    layout = Layout.from_bricks(shape, rows)
    vox = layout.voxels()
    if not vox.any():
        return
    rep = analyze(layout, support)
    if rep.stable is None:
        return
    lay, stats = make_stable(vox, layout, support=support, time_limit=2, seed=seed,
                             report=rep)
    validate_layout(vox, lay)
    comps, fails = _objective(vox, lay, support)
    assert (comps, fails) <= (components(layout)[0], physics_score(rep)[0])
    assert stats["failing_after"] <= stats["failing_before"]


def test_solve_stable_on_the_command_line(tmp_path, capsys):
    vox, _ = arm_on_a_post()
    src = tmp_path / "arm.npy"
    np.save(src, vox)
    out = tmp_path / "arm.json"
    code = main(["solve", str(src), "--fast", "--support", "plate", "--stable",
                 "--stable-time", "60", "--quiet", "--json", "--out", str(out)])
    assert code == EXIT_OK
    rec = json.loads(capsys.readouterr().out)
    search = rec["stable_search"]
    assert search["result"] in ("stable", "repaired") and rec["stable"] is True
    assert search["bricks_after"] == rec["bricks"]
    for key in ("rounds", "windows_tried", "windows_accepted", "failing_before",
                "failing_after", "seconds"):
        assert key in search
    assert main(["analyze", str(out), "--support", "plate"]) == EXIT_OK  # it stands
    capsys.readouterr()
    # on a table the arm tips whatever the bricks: said in the summary, and with --stable
    # a layout that does not stand exits with its own code
    from legocp.cli import EXIT_UNSTABLE

    assert main(["solve", str(src), "--stable", "--quiet", "--fast"]) == EXIT_UNSTABLE
    text = capsys.readouterr().out
    assert "no layout of this shape stands" in text and "UNSTABLE" in text
    assert main(["solve", str(src), "--stable", "--no-physics", "--quiet"]) == EXIT_BAD_INPUT
    assert "--stable needs the stability analysis" in capsys.readouterr().err


def test_solve_region_counts_a_placement_cost_in_bricks():
    """The hook of legocp.exact.window.solve_region that the crossing cost uses, on two
    rows of four: a cost of 2 on a 1x4 in the top row makes two bricks there (cost 2)
    cheaper than it (3); a cost of 1 ties; a cost times (freed voxels + 1) outweighs any
    count of bricks. Components still come first."""
    from legocp.exact.placements import run_ids
    from legocp.exact.window import solve_region

    vox = np.ones((4, 1, 2), bool)
    free = np.full(vox.shape, -1, np.int32)

    def run(cost):
        r = solve_region(vox, run_ids(vox), free, vox, time_limit=5, seed=0,
                         placement_cost=lambda P: np.where((P[:, 3] == 4) & (P[:, 2] == 1),
                                                           cost, 0))
        validate_layout(vox, Layout.from_bricks(vox.shape, r.rows))
        top = r.rows[r.rows[:, 2] == 1]
        return int((top[:, 3] == 4).sum()), len(r.rows), r.components

    assert run(0) == (1, 2, 1)
    assert run(2) == (0, 3, 1)
    assert run(9) == (0, 3, 1)


def test_cannot_stand_tests_each_part_above_a_cut_on_its_own():
    """Two posts on a slab, each carrying a flag that overhangs outwards: the two parts
    above the slab balance each other as one body (their joint centre of mass lies between
    the posts), but no brick joins them, so each must hang on its own post's one knob,
    which cannot hold it for any choice of bricks."""
    vox = np.zeros((24, 1, 12), bool)
    vox[:, 0, :2] = True  # the slab
    vox[10, 0, 2:4] = vox[13, 0, 2:4] = True  # the posts
    vox[0:11, 0, 4:12] = True  # a flag over the left post, outwards
    vox[13:24, 0, 4:12] = True  # and its mirror image
    found = cannot_stand(vox, "table")
    assert found and found[0]["layer"] == 1
    assert "the part of" in found[0]["reason"]
    # one flag alone (a single part above the cut) is refused as before
    one = vox.copy()
    one[13:, 0, 2:] = False
    assert cannot_stand(one, "table")[0]["layer"] == 1
