"""The CP-SAT region model: placements, runs, known optima, and the flow's component count."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from legocp.bricks import FOOTPRINTS
from legocp.exact.placements import enumerate_placements, never_attachable, run_ids
from legocp.exact.whole import MAX_WHOLE_VOXELS, WholeModelTooLarge, solve_whole
from legocp.exact.window import region_brick_bound, run_groups, solve_region
from legocp.graphs import components
from legocp.layout import Layout, expand_cells, owner_grid, validate_layout
from legocp.warm import op_warm_start, random_warm_start


def _brute_placements(mask):
    out = set()
    X, Y, Z = mask.shape
    for z in range(Z):
        for sx, sy in FOOTPRINTS:
            for x in range(X - sx + 1):
                for y in range(Y - sy + 1):
                    if mask[x:x + sx, y:y + sy, z].all():
                        out.add((x, y, z, sx, sy))
    return out


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1), st.floats(0.3, 1.0))
def test_placements_match_brute_force(seed, density):
    mask = np.random.default_rng(seed).random((6, 9, 2)) < density
    assert set(map(tuple, enumerate_placements(mask).tolist())) == _brute_placements(mask)


def test_runs_and_never_attachable():
    vox = np.zeros((3, 1, 3), dtype=bool)
    vox[0, 0, :] = True          # one run of height 3
    vox[1, 0, 1] = True          # a lone voxel beside it: attachable only through x=0
    vox[2, 0, 1] = True
    runs = run_ids(vox)
    assert len(np.unique(runs[vox])) == 3
    rows = np.array([[1, 0, 1, 2, 1], [0, 0, 1, 3, 1], [2, 0, 1, 1, 1]])
    assert never_attachable(vox, rows).tolist() == [True, False, True]


def _solve_from_scratch(vox, **kw):
    return solve_region(vox, run_ids(vox), np.full(vox.shape, -1, np.int32), vox, **kw)


def test_8x8_layers_known_optimum():
    # two 8x8 layers: four 2x8 a layer, crossing: 8 bricks, one component, proven
    vox = np.ones((8, 8, 2), dtype=bool)
    r = _solve_from_scratch(vox, time_limit=60, seed=1)
    assert r.status == "optimal"
    assert (len(r.rows), r.components) == (8, 1)
    validate_layout(vox, Layout.from_bricks(vox.shape, r.rows))


@pytest.mark.slow
def test_8x8x6_box_known_optimum():
    vox = np.ones((8, 8, 6), dtype=bool)
    r = _solve_from_scratch(vox, time_limit=300, seed=1)
    assert r.status == "optimal"
    assert (len(r.rows), r.components) == (24, 1)


def test_disconnected_optimum_counts_islands():
    # two separate 2x2x2 cubes: two components at best, 2 bricks each
    vox = np.zeros((5, 2, 2), dtype=bool)
    vox[0:2, :, :] = True
    vox[3:5, :, :] = True
    r = _solve_from_scratch(vox, time_limit=10, seed=0)
    assert r.status == "optimal"
    assert (len(r.rows), r.components) == (4, 2)


def test_whole_model_refuses_large_shapes():
    vox = np.ones((MAX_WHOLE_VOXELS + 1, 1, 1), dtype=bool)
    with pytest.raises(WholeModelTooLarge):
        solve_whole(vox)


def test_whole_model_small_shape_optimal():
    vox = np.ones((4, 4, 3), dtype=bool)
    lay, res = solve_whole(vox, time_limit=30, seed=0)
    assert res.status == "optimal"
    validate_layout(vox, lay)
    assert components(lay)[0] == 1
    assert lay.n_bricks == 6  # two 2x4 a layer is optimal for 16 cells


def test_whole_model_keeps_a_brick_that_is_an_island_alone():
    # a flat 1x2 with nothing above, below or beside it can attach to nothing, but it is
    # its whole island: the whole model must keep its placement (it was dropped as never
    # attachable, and the model had no layout)
    vox = np.zeros((6, 3, 3), dtype=bool)
    vox[0:2, 0, 1] = True
    vox[4:6, 0:2, :] = True
    lay, res = solve_whole(vox, time_limit=30, seed=1)
    assert res.status == "optimal"
    validate_layout(vox, lay)
    assert components(lay)[0] == 2 and lay.n_bricks == 4


def _random_shape(rng, shape=(6, 6, 4), density=0.7):
    vox = rng.random(shape) < density
    vox[0, 0, 0] = True
    return vox


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(0, 2**32 - 1), st.booleans(), st.integers(2, 5))
def test_flow_component_count_matches_layout(seed, use_random, side):
    """Whatever the window, the model's component count is the layout's."""
    rng = np.random.default_rng(seed)
    vox = _random_shape(rng)
    warm = random_warm_start if use_random else op_warm_start
    lay = warm(vox, seed=seed % 1000)
    owner = lay.owner
    c = np.argwhere(vox)[rng.integers(vox.sum())]
    lo = np.maximum(c - side // 2, 0)
    hi = np.minimum(lo + side, vox.shape)
    sub = owner[lo[0]:hi[0], lo[1]:hi[1], lo[2]:hi[2]]
    ids = np.unique(sub[sub >= 0])
    freed = np.isin(owner, ids)
    fixed = np.where(freed, -1, owner)
    r = solve_region(vox, run_ids(vox), fixed, freed, hint_rows=lay.bricks[ids],
                     time_limit=5, seed=1)
    assert r.rows is not None
    keep = np.ones(lay.n_bricks, dtype=bool)
    keep[ids] = False
    new = Layout.from_bricks(vox.shape, np.concatenate([lay.bricks[keep], r.rows]))
    validate_layout(vox, new)
    if r.status == "optimal":
        assert r.components == components(new)[0]
        # never worse than the hinted current layout
        assert (r.components, new.n_bricks) <= (components(lay)[0], lay.n_bricks)
    else:
        assert r.components >= components(new)[0]


def test_run_groups_contract_fixed_bricks():
    vox = np.ones((2, 1, 2), dtype=bool)
    lay = Layout.from_bricks(vox.shape, [[0, 0, 0, 2, 1], [0, 0, 1, 1, 1], [1, 0, 1, 1, 1]])
    count, group = run_groups(run_ids(vox), owner_grid(vox.shape, lay.bricks))
    assert count == 1 and len(group) == 2


# --- the proto-built model, colour classes --------------------------------------------


def _window_case(seed, shape=(7, 7, 4), density=0.8):
    rng = np.random.default_rng(seed)
    vox = rng.random(shape) < density
    vox[:, :, 0] = True
    lay = op_warm_start(vox, seed=seed)
    lo, hi = np.array([1, 1, 0]), np.array([6, 6, 3])
    sub = lay.owner[lo[0]:hi[0], lo[1]:hi[1], lo[2]:hi[2]]
    ids = np.unique(sub[sub >= 0])
    is_freed = np.zeros(lay.n_bricks + 1, dtype=bool)
    is_freed[ids] = True
    freed = is_freed[lay.owner]
    fixed = np.where(freed, -1, lay.owner).astype(np.int32)
    return vox, lay, freed, fixed, ids


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(0, 2**31 - 1))
def test_window_answer_is_no_worse_than_its_hint_and_predicts_components(seed):
    vox, lay, freed, fixed, ids = _window_case(seed)
    r = solve_region(vox, run_ids(vox), fixed, freed, hint_rows=lay.bricks[ids],
                     time_limit=5, seed=1)
    assert r.status in ("optimal", "feasible")
    validate_layout(freed, Layout.from_bricks(vox.shape, r.rows))
    keep = np.ones(lay.n_bricks, dtype=bool)
    keep[ids] = False
    new = Layout.from_bricks(vox.shape, np.concatenate([lay.bricks[keep], r.rows]))
    validate_layout(vox, new)
    before = components(Layout.from_bricks(vox.shape, lay.bricks))[0]
    after = components(new)[0]
    assert after == r.components  # the flow's count is the whole layout's
    assert (after, new.n_bricks) <= (before, lay.n_bricks)


def test_labels_none_changes_nothing_and_labels_split_placements():
    mask = np.ones((4, 4, 2), dtype=bool)
    free = np.full(mask.shape, -1, dtype=np.int32)
    assert np.array_equal(enumerate_placements(mask), enumerate_placements(mask, labels=free))
    lab = free.copy()
    lab[:2] = 0
    lab[2:, :, 0] = 1          # x < 2: class 0, x >= 2 on layer 0: class 1, else any
    rows = enumerate_placements(mask, labels=lab)
    _, x, y, z = expand_cells(rows)
    idx = np.repeat(np.arange(len(rows)), rows[:, 3] * rows[:, 4])
    for p in range(len(rows)):
        cls = set(lab[x[idx == p], y[idx == p], z[idx == p]].tolist()) - {-1}
        assert len(cls) <= 1
    # on layer 1 a 4x? brick across x = 2 is legal (classes 0 and "any"), on layer 0 not
    wide = rows[rows[:, 3] == 4]
    assert len(wide) and set(wide[:, 2].tolist()) == {1}


@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(0, 2**31 - 1))
def test_window_with_labels_uses_one_class_per_brick(seed):
    rng = np.random.default_rng(seed)
    vox = np.ones((4, 4, 2), dtype=bool)
    lab = rng.integers(-1, 2, size=vox.shape).astype(np.int32)
    r = solve_region(vox, run_ids(vox), np.full(vox.shape, -1, np.int32), vox,
                     time_limit=10, seed=1, labels=lab)
    assert r.rows is not None
    validate_layout(vox, Layout.from_bricks(vox.shape, r.rows))
    row, x, y, z = expand_cells(r.rows)
    v = lab[x, y, z]
    for p in range(len(r.rows)):
        assert len(set(v[row == p].tolist()) - {-1}) <= 1


def test_objective_bound_is_a_constraint_that_cuts_nothing():
    vox = np.ones((4, 4, 2), dtype=bool)
    # 2x4 crossing 2x4: 4 bricks and one component; objective (voxels + 1) * 1 + 4
    r = _solve_from_scratch(vox, time_limit=30, seed=1, objective_bound=33 + 4)
    assert r.status == "optimal" and (len(r.rows), r.components) == (4, 1)


@settings(max_examples=10, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(0, 2**31 - 1))
def test_region_brick_bound_never_exceeds_a_window_optimum(seed):
    # the bound holds for every cover of the freed voxels, whatever the fixed bricks; a
    # window solved with it as brick_bound reaches the same optimum as without it
    vox, lay, freed, fixed, ids = _window_case(seed)
    bound = region_brick_bound(freed)
    runs = run_ids(vox)
    plain = solve_region(vox, runs, fixed, freed, hint_rows=lay.bricks[ids], time_limit=5,
                         seed=1)
    bounded = solve_region(vox, runs, fixed, freed, hint_rows=lay.bricks[ids],
                           time_limit=5, seed=1, brick_bound=bound)
    free = solve_region(vox, runs, fixed, freed, hint_rows=lay.bricks[ids], time_limit=5,
                        seed=1, connectivity=False)  # fewest bricks, connected or not
    assert bound <= free.bricks <= plain.bricks
    if plain.status == bounded.status == "optimal":
        assert (bounded.components, bounded.bricks) == (plain.components, plain.bricks)
    validate_layout(freed, Layout.from_bricks(vox.shape, bounded.rows))


def test_region_brick_bound_of_known_layers():
    assert region_brick_bound(np.zeros((3, 3, 2), dtype=bool)) == 0
    assert region_brick_bound(np.ones((8, 8, 2), dtype=bool)) == 8  # four 2x8 a layer
    L = np.zeros((4, 4, 1), dtype=bool)
    L[0, :2, 0] = L[1, 0, 0] = True
    assert region_brick_bound(L) == 2  # an L of three cells: no 3-cell brick
