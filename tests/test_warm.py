"""Warm starts: every layout is legal, seeds are reproducible, and the paper's toy case.

The toy case is the configuration of the paper's Figures 2-4 (section 3): a top layer of
four 1x1 bricks, numbered as in the paper, of which brick 1 has nothing below it and a
single neighbour (brick 2), and a bottom row of four 1x1 supporting bricks 2, 3 and 4::

    top (z = 1)          bottom (z = 0)
         y: 0 1 2 3           y: 0 1 2 3
    x = 0   . 1 . .      x = 0   . . . .
    x = 1   3 2 4 .      x = 1   # # # #

Merging 1-2 first (what OP does) connects everything; merging 2-3 or 2-4 first leaves
brick 1 with no legal partner, so it stays a lone unattached brick.
"""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from legocp.graphs import components
from legocp.layout import Layout, owner_grid, validate_layout
from legocp.voxels import load_voxels, surface_voxels
from legocp.warm import WARM_STARTS, op_warm_start, random_warm_start
from legocp.warm.merge import MODE_OP, MODE_RANDOM, merge_bricks, preferred_directions
from legocp.warm.op import unit_layout

try:
    import strategies as S
except ImportError:  # tests/ imported as a package
    from tests import strategies as S

SCHEDULE_NAMES = ("full", "listing")


# ---------------------------------------------------------------------------------------
# (a) every warm start returns a legal layout


def check_warm(vox: np.ndarray, seed: int) -> None:
    for name, warm in WARM_STARTS.items():
        for schedule in SCHEDULE_NAMES:
            lay = warm(vox, seed=seed, schedule=schedule)
            assert isinstance(lay, Layout)
            validate_layout(vox, lay)
            assert lay.bricks.dtype == np.int32
            assert 1 <= lay.n_bricks <= int(vox.sum())


PROPERTY = settings(max_examples=100, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow])


@PROPERTY
@given(S.random_grids(max_side=8, max_height=6), st.integers(0, 2**31 - 1))
def test_random_grids(vox, seed):
    check_warm(vox, seed)


@PROPERTY
@given(st.one_of(S.thin_walls(), S.hollow_shells(), S.single_columns(), S.overhangs(),
                 S.islands()), st.integers(0, 2**31 - 1))
def test_structured_grids(vox, seed):
    check_warm(vox, seed)


@pytest.mark.parametrize("shape", [(1, 1, 1), (1, 8, 1), (8, 1, 1), (2, 8, 1), (8, 8, 1),
                                   (1, 1, 6), (3, 17, 2), (17, 2, 3)])
def test_full_boxes(shape):
    vox = np.ones(shape, dtype=bool)
    check_warm(vox, seed=7)


def test_full_layer_gets_large_bricks():
    # A 2x8 layer grows bricks of 8 cells and more under the full schedule. Algorithm 1
    # does not always reach the single 2x8: as in the authors' implementation, a brick
    # served before its partner formed is not absorbed later in the same shape.
    vox = np.ones((2, 8, 1), dtype=bool)
    for warm in WARM_STARTS.values():
        layouts = [warm(vox, seed=s) for s in range(5)]
        assert min(lay.n_bricks for lay in layouts) <= 3
        assert max(int((lay.bricks[:, 3] * lay.bricks[:, 4]).max()) for lay in layouts) >= 8


def test_given_shell_is_accepted():
    vox = np.ones((4, 4, 3), dtype=bool)
    shell = np.zeros_like(vox)
    shell[0] = True
    for warm in WARM_STARTS.values():
        validate_layout(vox, warm(vox, seed=1, surface=shell))


def test_unknown_schedule_is_refused():
    with pytest.raises(ValueError, match="schedule"):
        op_warm_start(np.ones((2, 2, 2), dtype=bool), schedule="nope")


def test_merge_bricks_only_merges_active_bricks_as_servers():
    # nothing active: nothing is served, nothing merges
    vox = np.ones((2, 4, 1), dtype=bool)
    rows, owner = unit_layout(vox)
    out = merge_bricks(owner, rows, surface_voxels(vox)[vox], preferred_directions(vox),
                       active=np.zeros(len(rows), dtype=bool))
    assert sorted(out.tolist()) == sorted(rows.tolist())
    # the inputs are not modified
    assert (owner == unit_layout(vox)[1]).all()


# ---------------------------------------------------------------------------------------
# (b) determinism


@pytest.mark.parametrize("name", sorted(WARM_STARTS))
@pytest.mark.parametrize("schedule", SCHEDULE_NAMES)
def test_same_seed_same_bricks(name, schedule):
    rng = np.random.default_rng(11)
    vox = rng.random((8, 8, 5)) < 0.7
    warm = WARM_STARTS[name]
    for seed in (0, 1, 12345, 2**31 - 1):
        a = warm(vox, seed=seed, schedule=schedule).bricks
        b = warm(vox, seed=seed, schedule=schedule).bricks
        np.testing.assert_array_equal(a, b)
    # and the seed matters: some two seeds differ (not for the tiling, whose LPs run to
    # their optimum: its layout depends on the shape alone)
    layouts = {warm(vox, seed=s, schedule=schedule).bricks.tobytes() for s in range(6)}
    assert len(layouts) == 1 if name == "tiling" else len(layouts) > 1


# ---------------------------------------------------------------------------------------
# (c) the paper's Figures 2-4


TOP = {1: (0, 1), 2: (1, 1), 3: (1, 0), 4: (1, 2)}        # brick number -> (x, y), z = 1
BOTTOM = [(1, 0), (1, 1), (1, 2), (1, 3)]                  # z = 0


def toy_voxels() -> np.ndarray:
    vox = np.zeros((2, 4, 2), dtype=bool)
    for x, y in TOP.values():
        vox[x, y, 1] = True
    for x, y in BOTTOM:
        vox[x, y, 0] = True
    return vox


def test_toy_voxels_match_the_paper():
    vox = toy_voxels()
    rows, owner = unit_layout(vox)
    lay = Layout.from_bricks(vox.shape, rows)
    from legocp.graphs import adjacency_graph, attachment_graph
    top_id = {k: int(owner[x, y, 1]) for k, (x, y) in TOP.items()}
    adj = adjacency_graph(lay)
    att = attachment_graph(lay)
    # the top layer's adjacency graph is the star 1-2, 2-3, 2-4
    pairs = {(a, b) for a in TOP for b in TOP if a < b and adj[top_id[a], top_id[b]]}
    assert pairs == {(1, 2), (2, 3), (2, 4)}
    # brick 1 has no attachment, bricks 2-4 one each
    assert [int(att[top_id[k]].sum()) for k in (1, 2, 3, 4)] == [0, 1, 1, 1]


def test_op_connects_the_toy_case_for_every_seed():
    vox = toy_voxels()
    for seed in range(20):
        lay = op_warm_start(vox, seed=seed)
        validate_layout(vox, lay)
        assert components(lay)[0] == 1, seed
        # brick 1 was merged with brick 2 (a 2x1 across x at y = 1)
        assert [0, 1, 1, 2, 1] in lay.bricks.tolist(), seed


def toy_state_after_first_merge(first: tuple[int, int]) -> np.ndarray:
    """Rows of the toy case after the top bricks ``first`` were merged, others 1x1."""
    a, b = (TOP[k] for k in first)
    assert a[0] == b[0] == 1
    y0 = min(a[1], b[1])
    rows = [(1, y0, 1, 1, 2)]
    rows += [(x, y, 1, 1, 1) for k, (x, y) in TOP.items() if k not in first]
    rows += [(x, y, 0, 1, 1) for x, y in BOTTOM]
    return np.array(rows, dtype=np.int32)


@pytest.mark.parametrize("first", [(2, 3), (2, 4)], ids=["2-3 first", "2-4 first"])
@pytest.mark.parametrize("mode", [MODE_OP, MODE_RANDOM], ids=["op", "random"])
@pytest.mark.parametrize("schedule", SCHEDULE_NAMES)
def test_a_wrong_first_merge_strands_brick_1(first, mode, schedule):
    vox = toy_voxels()
    rows = toy_state_after_first_merge(first)
    owner = owner_grid(vox.shape, rows)
    surf = surface_voxels(vox)
    border = np.array([surf[x:x + sx, y:y + sy, z].any() for x, y, z, sx, sy in rows])
    lay0 = Layout.from_bricks(vox.shape, rows)
    validate_layout(vox, lay0)
    for seed in range(20):
        out = merge_bricks(owner, rows, border, preferred_directions(vox), schedule=schedule,
                           mode=mode, seed=seed)
        lay = Layout.from_bricks(vox.shape, out)
        validate_layout(vox, lay)
        assert [0, 1, 1, 1, 1] in out.tolist(), seed          # brick 1 alone, a 1x1
        assert components(lay)[0] > 1, seed


def test_random_aggregation_sometimes_disconnects_the_toy_case():
    vox = toy_voxels()
    counts = []
    for seed in range(50):
        lay = random_warm_start(vox, seed=seed)
        validate_layout(vox, lay)
        counts.append(components(lay)[0])
    assert max(counts) > 1


# ---------------------------------------------------------------------------------------
# BRICKS data


def test_op_on_bricks_bunny_low(bricks_dir):
    path = bricks_dir / "ndarrays" / "bunny_alessia.ply_low_fill.npy"
    vox = load_voxels(path)
    lay = op_warm_start(vox, seed=0)
    validate_layout(vox, lay)
    assert components(lay)[0] <= 3
