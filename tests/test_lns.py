"""The LNS driver, the paper's heuristic reassembly, and solve() with every strategy."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import legocp.lns as lns
from legocp.graphs import components
from legocp.layout import Layout, validate_layout
from legocp.lns import LnsState, auto_time_limit, exact_lns
from legocp.reassembly import heuristic_reassembly
from legocp.solve import WINDOW_SOLVERS, solve
from legocp.warm import op_warm_start, random_warm_start


def _blob(seed, shape=(8, 8, 5), density=0.75):
    rng = np.random.default_rng(seed)
    vox = rng.random(shape) < density
    vox[:, :, 0] |= rng.random(shape[:2]) < 0.5
    return vox


def test_exact_lns_improves_and_stays_valid():
    vox = np.ones((8, 6, 4), dtype=bool)
    warm = op_warm_start(vox, seed=1)
    # bounded by a window count, not the clock: compiling the kernels on a cold numba
    # cache must not eat the budget before any exact window runs
    out = exact_lns(vox, warm, time_limit=120, max_windows=5, seed=1)
    validate_layout(vox, out.layout)
    assert components(out.layout)[0] == 1
    assert out.layout.n_bricks < warm.n_bricks
    assert out.stats["windows_tried"] >= 1
    assert out.stats["bricks"] == out.layout.n_bricks


def test_exact_lns_connects_random_warm_start():
    vox = np.ones((10, 10, 4), dtype=bool)
    vox[4:6, 4:6, 1:3] = False
    warm = random_warm_start(vox, seed=3)
    out = exact_lns(vox, warm, time_limit=10, seed=0)
    assert components(out.layout)[0] == 1
    assert out.stats["time_to_one_component"] is not None


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(0, 2**32 - 1))
def test_every_accepted_window_keeps_layout_valid(seed):
    vox = _blob(seed)
    state = LnsState(vox, random_warm_start(vox, seed=seed % 100))
    rng = np.random.default_rng(seed)
    for _ in range(5):
        c = np.argwhere(vox)[rng.integers(vox.sum())]
        before = state.objective
        ok, better, _ = state.try_region(state.box_bricks(np.maximum(c - 2, 0), c + 3),
                                         time_limit=2, seed=1)
        validate_layout(vox, state.layout())
        assert state.objective <= before
        assert components(state.layout())[0] == state.n_components


def test_interruption_returns_valid_best_layout(monkeypatch):
    vox = np.ones((8, 8, 3), dtype=bool)
    warm = op_warm_start(vox, seed=0)
    calls = {"n": 0}
    real = lns.solve_region

    def interrupt_on_third(*args, **kwargs):
        calls["n"] += 1
        if calls["n"] == 3:
            raise KeyboardInterrupt
        return real(*args, **kwargs)

    monkeypatch.setattr(lns, "solve_region", interrupt_on_third)
    # a solid box meets its region bound almost everywhere: solve every window drawn
    monkeypatch.setattr(lns.LnsState, "region_bound", lambda self, ids: 0)
    out = exact_lns(vox, warm, time_limit=30, seed=0, window_lp=False)
    assert out.interrupted
    validate_layout(vox, out.layout)
    assert out.layout.n_bricks <= warm.n_bricks


def test_heuristic_reassembly_respects_iteration_limit():
    vox = _blob(7)
    warm = random_warm_start(vox, seed=2)
    n0 = components(warm)[0]
    out = heuristic_reassembly(vox, warm, seed=1, warm="random")
    validate_layout(vox, out.layout)
    assert out.stats["iterations"] <= n0 + 20
    if components(out.layout)[0] > 1:
        assert out.stats["iterations"] == n0 + 20


@settings(max_examples=10, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(0, 2**32 - 1), st.sampled_from(["op", "random"]),
       st.sampled_from(sorted(WINDOW_SOLVERS)))
def test_solve_every_strategy_returns_valid_layouts(seed, warm, windows):
    vox = _blob(seed, shape=(6, 6, 4))
    r = solve(vox, warm=warm, windows=windows, seed=seed % 100, time_limit=1.0)
    validate_layout(vox, r.layout)
    assert r.metrics["bricks"] == r.layout.n_bricks


def test_solve_same_seed_same_layout():
    vox = _blob(11)
    a = solve(vox, windows="exact", seed=4, max_windows=6, time_limit=30)
    b = solve(vox, windows="exact", seed=4, max_windows=6, time_limit=30)
    assert np.array_equal(a.layout.bricks, b.layout.bricks)


def test_warm_none_proven_optimum():
    vox = np.ones((4, 4, 2), dtype=bool)
    r = solve(vox, warm="none", windows="exact", time_limit=30)
    assert r.solver_info["window_stats"]["whole_status"] == "optimal"
    assert (r.metrics["bricks"], r.metrics["components"]) == (4, 1)


def test_auto_time_limit_is_under_half_brickr():
    assert auto_time_limit(1850) == pytest.approx(0.40 * 0.115)
    assert auto_time_limit(14600) == pytest.approx(0.40 * 0.91)
    assert auto_time_limit(128000) == pytest.approx(0.40 * 27.1)
    assert auto_time_limit(500) < auto_time_limit(1850) < auto_time_limit(300000)


def test_bricks_model_connects_with_exact_windows(bricks_dir):
    vox = np.load(bricks_dir / "ndarrays" / "bunny_alessia.ply_low_fill.npy")
    r = solve(vox, warm="random", windows="exact", seed=1, time_limit=10)
    validate_layout(vox, r.layout)
    assert r.metrics["components"] == 1


def test_invalid_window_answer_is_refused(monkeypatch):
    """A window answer that is not an exact cover never reaches the layout."""
    vox = np.ones((6, 6, 3), dtype=bool)
    state = LnsState(vox, op_warm_start(vox, seed=0))
    before = state.rows.copy()
    real = lns.solve_region

    def broken(*args, **kwargs):
        res = real(*args, **kwargs)
        if res.rows is not None and len(res.rows):
            res.rows = res.rows[1:]  # drop a brick: voxels left uncovered
        return res

    monkeypatch.setattr(lns, "solve_region", broken)
    ok, better, _ = state.try_region(state.box_bricks((0, 0, 0), (6, 6, 3)), time_limit=5)
    assert not ok and not better and state.rejected_invalid == 1
    assert np.array_equal(state.rows, before)


def test_greedy_windows_solver_runs_no_cp_sat():
    vox = _blob(3)
    warm = op_warm_start(vox, seed=1)
    out = WINDOW_SOLVERS["greedy"](vox, warm, time_limit=2, seed=1)
    validate_layout(vox, out.layout)
    assert out.stats["windows_tried"] == 0
    assert out.layout.n_bricks <= warm.n_bricks


@pytest.mark.parametrize("target", ["gap", "area"])
def test_exact_lns_targets_stay_valid(target):
    vox = _blob(5)
    warm = op_warm_start(vox, seed=2)
    out = exact_lns(vox, warm, time_limit=60, max_windows=6, seed=2, target=target)
    validate_layout(vox, out.layout)
    assert out.stats["windows_tried"] == 6
    with pytest.raises(ValueError):
        exact_lns(vox, warm, max_windows=1, target="nowhere")


def test_brick_saving_windows_stop_where_the_layout_meets_its_bound():
    # a solid 8 x 8 x 2 box tiled by 2x8 bricks crossing between layers is optimal and
    # meets its region bound in every window: the search skips them all and ends early
    rows = [(0, 2 * i, 0, 8, 2) for i in range(4)] + [(2 * i, 0, 1, 2, 8) for i in range(4)]
    vox = np.ones((8, 8, 2), dtype=bool)
    lay = Layout.from_bricks(vox.shape, np.array(rows, dtype=np.int32))
    out = exact_lns(vox, lay, time_limit=60, seed=1)
    validate_layout(vox, out.layout)
    assert out.stats["bricks"] == 8 and out.stats["components"] == 1
    assert out.stats["windows_closed"] == out.stats["windows_tried"] >= lns.CLOSED_STOP
    assert out.stats["lns_seconds"] < 30


def test_brick_saving_windows_with_the_adaptive_sizer():
    vox = np.ones((8, 6, 4), dtype=bool)
    warm = op_warm_start(vox, seed=1)
    out = exact_lns(vox, warm, time_limit=120, max_windows=4, seed=1, improve_shapes=None,
                    candidates=1)
    validate_layout(vox, out.layout)
    assert out.stats["bricks"] <= warm.n_bricks and out.stats["components"] == 1


@settings(max_examples=10, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(0, 2**32 - 1))
def test_accepted_windows_update_owner_and_run_graph_as_a_rebuild_would(seed):
    vox = _blob(seed)
    state = LnsState(vox, random_warm_start(vox, seed=seed % 100))
    rng = np.random.default_rng(seed)
    for _ in range(4):
        c = np.argwhere(vox)[rng.integers(vox.sum())]
        ids = state.box_bricks(np.maximum(c - 2, 0), c + 3)
        state.try_region(ids, time_limit=2, seed=1)
        fresh = LnsState(vox, state.layout())
        assert np.array_equal(state.owner, fresh.owner)
        assert state.objective == fresh.objective
        assert np.array_equal(state.labels, fresh.labels)
        none = np.zeros(len(state.rows) + 1, dtype=bool)
        if state._pairs is not None:  # the same edges, whatever their order
            def edges(s):
                a, b, who = s._pairs
                return sorted(zip(a.tolist(), b.tolist(), who.tolist()))
            fresh.fixed_groups(none)
            assert edges(state) == edges(fresh)
        # groups of the fixed bricks, as run_groups computes them from the grids
        from legocp.exact.window import run_groups
        free = np.zeros(len(state.rows) + 1, dtype=bool)
        free[ids[ids < len(state.rows)]] = True
        fixed = np.where(free[state.owner], -1, state.owner)
        n, lab = run_groups(state.runs, fixed)
        m, lab2 = state.fixed_groups(free)
        assert n == m
        assert len(set(zip(lab.tolist(), lab2.tolist()))) == n  # the same partition


def _tower_state():
    """1 x 4 x 2: two 1x2 bricks below, a 1x2 bridge and two 1x1 above (5 bricks, one
    component)."""
    vox = np.ones((1, 4, 2), dtype=bool)
    rows = np.array([[0, 0, 0, 1, 2], [0, 2, 0, 1, 2],
                     [0, 1, 1, 1, 2], [0, 0, 1, 1, 1], [0, 3, 1, 1, 1]], dtype=np.int32)
    state = LnsState(vox, Layout.from_bricks(vox.shape, rows))
    assert state.objective == (1, 5)
    return vox, state


def test_try_rows_accepts_a_better_cover_and_refuses_worse_or_illegal_ones():
    vox, state = _tower_state()
    top = np.array([2, 3, 4])
    before = (state.rows.copy(), state.owner.copy())
    # two 1x2 bricks stacked on the lower ones: two towers, two components -> refused
    split = np.array([[0, 0, 1, 1, 2], [0, 2, 1, 1, 2]], dtype=np.int32)
    assert state.try_rows(top, split) == (False, False)
    assert np.array_equal(state.rows, before[0]) and np.array_equal(state.owner, before[1])
    # not a cover of the freed cells (one cell left out) -> refused by the validator
    assert state.try_rows(top, split[:1]) == (False, False)
    assert state.rejected_invalid == 1
    # one 1x4 brick bonding both lower bricks: accepted, one brick fewer than before
    assert state.try_rows(top, np.array([[0, 0, 1, 1, 4]], dtype=np.int32)) == (True, True)
    validate_layout(vox, state.layout())
    assert state.objective == (1, 3)
    assert components(state.layout())[0] == 1


def test_region_lp_caches_by_cells_and_marks_closed_windows():
    vox = np.ones((8, 8, 2), dtype=bool)
    state = LnsState(vox, op_warm_start(vox, seed=1))
    state.checked = np.zeros(vox.shape, dtype=bool)
    ids = state.box_bricks(np.array([0, 0, 0]), np.array([8, 8, 1]))
    b1, rows = state.region_lp(ids)
    b2, _ = state.region_lp(ids)
    assert b1 == b2 == 4 and state.lp_solved == 1  # an 8 x 8 layer: four 2 x 8 bricks
    assert rows is not None and len(rows) == 4
    if len(ids) == 4:  # already at the bound: its cells are marked as tried
        assert state.checked[:, :, 0].all()


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(0, 2**31 - 1), st.booleans())
def test_lp_windows_keep_every_layout_legal_and_no_worse(seed, colour):
    """The default brick-saving windows (tiling LP, its covers applied directly, CP-SAT
    otherwise) on random height maps (one island: the search reaches its brick-saving
    phase), with and without colour classes: every layout passes the validator and is no
    worse than the warm start in (components, bricks)."""
    heights = np.random.default_rng(seed).integers(1, 5, size=(10, 9))
    vox = np.arange(4)[None, None, :] < heights[:, :, None]
    warm = op_warm_start(vox, seed=1)
    labels = None
    if colour:  # stripes of two colours, 3 wide in x, shifted by one a layer (so that
        # bricks can bond across them); the warm start made colour-legal first
        from legocp.colour.labels import brick_label_range, split_mixed_bricks

        x, _, z = np.indices(vox.shape)
        labels = np.where(vox, (x + z) // 3 % 2, -1).astype(np.int32)
        warm = split_mixed_bricks(warm, labels)
    out = exact_lns(vox, warm, time_limit=60, max_windows=12, seed=seed % 7,
                    labels=labels, window_lp=True, window_time=0.3)
    validate_layout(vox, out.layout)
    start = (components(warm)[0], warm.n_bricks)
    assert (components(out.layout)[0], out.layout.n_bricks) <= start
    assert out.stats["bricks"] == out.layout.n_bricks
    if colour:  # LP covers are never applied under colour classes: still one class a brick
        lo, hi = brick_label_range(out.layout, labels)
        assert np.array_equal(lo, hi)
        assert out.stats["windows_lp"] == 0


def test_lp_windows_grow_when_every_draw_meets_its_bound(monkeypatch):
    """Every LP window at its bound: after CLOSED_STOP closed draws the sides grow by
    LP_GROW up to LP_MAX_SIDE, then the phase ends (not the time limit)."""
    vox = np.ones((30, 30, 2), dtype=bool)
    monkeypatch.setattr(lns.LnsState, "region_lp", lambda self, ids: (len(ids), None))
    seen = []
    real = lns._window_box

    def spy(centre, dims, shape):
        seen.append(tuple(dims))
        return real(centre, dims, shape)

    monkeypatch.setattr(lns, "_window_box", spy)
    out = exact_lns(vox, op_warm_start(vox, seed=1), time_limit=60, seed=1, window_lp=True)
    validate_layout(vox, out.layout)
    steps = (lns.LP_MAX_SIDE - lns.IMPROVE_SHAPES[0][0] + lns.LP_GROW - 1) // lns.LP_GROW
    assert out.stats["windows_closed"] == lns.CLOSED_STOP * (steps + 1)
    assert max(d[0] for d in seen) == lns.LP_MAX_SIDE
    assert out.stats["lns_seconds"] < 60


def _two_boxes():
    vox = np.zeros((14, 6, 3), dtype=bool)
    vox[:6, :, :] = True
    vox[8:, :, :] = True
    return vox


def test_island_floor_counts_islands_with_a_voxel_to_cover():
    vox = _two_boxes()
    assert lns.island_floor(vox) == 2
    optional = np.zeros_like(vox)
    optional[8:] = True  # the second box may stay empty: one component suffices
    assert lns.island_floor(vox, optional) == 1
    assert lns.island_floor(np.ones((3, 3, 2), dtype=bool)) == 1


def test_separate_islands_spend_no_work_on_connecting_windows():
    """Two separate boxes: each island one component is the best any layout can do, so
    the search spends its budget saving bricks (the default floor is the islands),
    exactly as with the floor given by hand."""
    from legocp.budget import WorkBudget

    vox = _two_boxes()
    warm = op_warm_start(vox, seed=0)

    def run(**kw):
        return exact_lns(vox, warm, budget=WorkBudget(auto_time_limit(int(vox.sum()))),
                         connect_extra=True, seed=0, **kw)

    out, given = run(), run(component_floor=2)
    validate_layout(vox, out.layout)
    assert components(out.layout)[0] == 2
    assert out.stats["components_floor"] == 2
    assert out.layout.bricks.tolist() == given.layout.bricks.tolist()
    assert out.stats["work_used"] <= 1.5 * auto_time_limit(int(vox.sum()))


def test_one_island_default_floor_is_the_search_without_one():
    from legocp.budget import WorkBudget

    from legocp.regions import island_labels

    _, lab = island_labels(_blob(7))
    vox = lab == np.argmax(np.bincount(lab.ravel())[1:]) + 1  # its largest island
    assert lns.island_floor(vox) == 1
    warm = op_warm_start(vox, seed=0)
    outs = [exact_lns(vox, warm, budget=WorkBudget(0.05), connect_extra=True, seed=0,
                      **kw) for kw in ({}, {"component_floor": 1})]
    assert outs[0].layout.bricks.tolist() == outs[1].layout.bricks.tolist()
    assert "components_floor" not in outs[0].stats
