"""The paper's metrics: SNC against networkx, secondary-component statistics by hand."""

import itertools

import networkx as nx
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from legocp.graphs import attachment_pairs
from legocp.layout import Layout
from legocp.metrics import (layout_metrics, local_node_connectivity,
                            sampled_node_connectivity, secondary_components, split_graph)

try:
    from strategies import layout_rows
except ImportError:  # tests/ imported as a package
    from tests.strategies import layout_rows

nx_local_node_connectivity = nx.algorithms.connectivity.local_node_connectivity


@st.composite
def small_graphs(draw):
    n = draw(st.integers(2, 9))
    all_pairs = list(itertools.combinations(range(n), 2))
    chosen = draw(st.lists(st.sampled_from(all_pairs), unique=True, max_size=len(all_pairs)))
    return n, sorted(chosen)


@settings(max_examples=100, deadline=None)
@given(small_graphs())
def test_local_node_connectivity_equals_networkx(graph):
    n, pairs = graph
    g = nx.Graph()
    g.add_nodes_from(range(n))
    g.add_edges_from(pairs)
    net = split_graph(np.array(pairs, dtype=np.int64).reshape(-1, 2), n)
    for s, t in itertools.permutations(range(n), 2):   # adjacent pairs included
        assert local_node_connectivity(net, s, t) == nx_local_node_connectivity(g, s, t), (s, t)


@pytest.mark.parametrize("name, graph", [
    ("complete-5", nx.complete_graph(5)),
    ("cycle-6", nx.cycle_graph(6)),
    ("path-4", nx.path_graph(4)),
    ("petersen", nx.petersen_graph()),
    ("two-triangles", nx.disjoint_union(nx.complete_graph(3), nx.complete_graph(3))),
])
def test_known_graphs(name, graph):
    n = graph.number_of_nodes()
    net = split_graph(np.array(list(graph.edges), dtype=np.int64).reshape(-1, 2), n)
    for s, t in itertools.combinations(range(n), 2):
        assert local_node_connectivity(net, s, t) == nx_local_node_connectivity(graph, s, t)
    if name == "complete-5":       # one direct edge and three paths through the others
        assert local_node_connectivity(net, 0, 1) == 4


def test_split_graph_shape_and_no_edges():
    net = split_graph(np.zeros((0, 2), dtype=np.int64), 3)
    assert net.shape == (6, 6) and net.nnz == 3
    assert local_node_connectivity(net, 0, 2) == 0


def _nx_snc(layout: Layout, pairs: int, seed: int) -> float:
    """The SNC definition written out with networkx (the same draws as legocp's)."""
    g = nx.Graph()
    g.add_nodes_from(range(layout.n_bricks))
    g.add_edges_from(attachment_pairs(layout.owner, layout.n_bricks).tolist())
    cells = layout.owner[layout.owner >= 0]
    rng = np.random.default_rng(seed)
    values = []
    for _ in range(pairs):
        while True:
            a, b = cells[rng.integers(len(cells), size=2)]
            if a != b:
                values.append(nx_local_node_connectivity(g, int(a), int(b)))
                break
    return float(np.mean(values))


@settings(max_examples=40, deadline=None)
@given(layout_rows(max_side=5, max_height=4), st.integers(0, 1000))
def test_snc_equals_its_networkx_definition(case, seed):
    shape, rows = case
    lay = Layout.from_bricks(shape, rows)
    if lay.n_bricks < 2:
        assert sampled_node_connectivity(lay, seed=seed) == 0.0
        return
    assert sampled_node_connectivity(lay, pairs=10, seed=seed) == pytest.approx(
        _nx_snc(lay, 10, seed))


def test_snc_hand_cases():
    column = Layout.from_bricks((1, 1, 4), [[0, 0, z, 1, 1] for z in range(4)])
    assert sampled_node_connectivity(column, seed=3) == 1.0
    apart = Layout.from_bricks((3, 1, 1), [[x, 0, 0, 1, 1] for x in range(3)])
    assert sampled_node_connectivity(apart, seed=3) == 0.0
    one = Layout.from_bricks((2, 2, 1), [[0, 0, 0, 2, 2]])
    assert sampled_node_connectivity(one) == 0.0
    # a 2x2 on four 1x1 and under four 1x1: any two 1x1 of one layer are joined through
    # the 2x2 only (1 path); a 1x1 and the 2x2 by one direct edge.
    rows = [[0, 0, 1, 2, 2]] + [[x, y, z, 1, 1] for z in (0, 2) for x in (0, 1)
                                for y in (0, 1)]
    lay = Layout.from_bricks((2, 2, 3), rows)
    assert sampled_node_connectivity(lay, seed=0, pairs=25) == 1.0


def test_snc_is_seeded():
    rows = [[0, 0, 0, 2, 2], [0, 0, 1, 1, 2], [1, 0, 1, 1, 2], [0, 0, 2, 2, 1],
            [0, 1, 2, 2, 1]]
    lay = Layout.from_bricks((2, 2, 3), rows)
    a = [sampled_node_connectivity(lay, seed=s) for s in range(5)]
    b = [sampled_node_connectivity(lay, seed=s) for s in range(5)]
    assert a == b


# ---------------------------------------------------------------------------------------
# secondary components


def hand_case():
    """Main body: two 1x4 (8 voxels); a 2-brick column (2 voxels); a lone 1x1."""
    vox = np.ones((6, 1, 2), dtype=bool)
    vox[5, 0, 1] = False
    rows = [[0, 0, 0, 4, 1], [0, 0, 1, 4, 1],      # main body
            [4, 0, 0, 1, 1], [4, 0, 1, 1, 1],      # secondary, 2 bricks
            [5, 0, 0, 1, 1]]                       # secondary, 1 brick
    return vox, Layout.from_bricks(vox.shape, rows)


def test_secondary_statistics_hand_case():
    vox, lay = hand_case()
    m = layout_metrics(vox, lay, seed=0)
    assert m["voxels"] == 11 and m["bricks"] == 5 and m["components"] == 3
    assert m["bricks_by_size"] == {"1x1": 3, "1x4": 2}
    sec = m["secondary"]
    assert sec["count"] == 2
    assert sec["bricks_per_component"] == 1.5
    assert sec["voxels_per_component"] == 1.5
    assert sec["on_surface_share"] == 1.0            # a one-voxel-thick model: all surface
    assert sorted((c["bricks"], c["voxels"]) for c in sec["components"]) == [(1, 1), (2, 2)]


def test_secondary_statistics_with_a_given_shell():
    vox, lay = hand_case()
    shell = np.zeros_like(vox)
    shell[5, 0, 0] = True                            # only the lone brick is on the shell
    m = layout_metrics(vox, lay, surface=shell, seed=0)
    comps = {c["voxels"]: c["on_surface"] for c in m["secondary"]["components"]}
    assert comps == {2: False, 1: True}
    assert m["secondary"]["on_surface_share"] == 0.5


def test_main_body_is_the_largest_by_voxels_not_bricks():
    # a tower of five 1x1 (more bricks) and two stacked 2x4 (more voxels)
    vox = np.zeros((4, 4, 5), dtype=bool)
    vox[0, 0, :] = True
    vox[2:4, 0:4, 0:2] = True
    rows = [[0, 0, z, 1, 1] for z in range(5)] + [[2, 0, 0, 2, 4], [2, 0, 1, 2, 4]]
    lay = Layout.from_bricks(vox.shape, rows)
    from legocp.graphs import components
    _, labels = components(lay)
    sec = secondary_components(lay, labels, np.zeros_like(vox))
    assert [(c["bricks"], c["voxels"], c["on_surface"]) for c in sec] == [(5, 5, False)]


def test_connected_layout_has_no_secondary_components():
    vox = np.ones((1, 2, 3), dtype=bool)
    lay = Layout.from_bricks(vox.shape, [[0, 0, z, 1, 2] for z in range(3)])
    m = layout_metrics(vox, lay)
    assert m["components"] == 1 and m["secondary"]["count"] == 0
    assert m["secondary"]["components"] == []
    assert m["secondary"]["bricks_per_component"] == 0.0


def test_metrics_are_json_ready():
    import json
    vox, lay = hand_case()
    m = layout_metrics(vox, lay)
    assert json.loads(json.dumps(m)) == m


@settings(max_examples=50, deadline=None)
@given(layout_rows(max_side=6, max_height=4), st.integers(0, 1000))
def test_metrics_are_consistent(case, seed):
    shape, rows = case
    lay = Layout.from_bricks(shape, rows)
    vox = lay.voxels()
    m = layout_metrics(vox, lay, seed=seed)
    assert m["voxels"] == int(vox.sum()) and m["bricks"] == len(rows)
    assert sum(m["bricks_by_size"].values()) == len(rows)
    sec = m["secondary"]
    assert m["components"] == 1 + sec["count"]
    secondary_voxels = sum(c["voxels"] for c in sec["components"])
    secondary_bricks = sum(c["bricks"] for c in sec["components"])
    main_voxels = m["voxels"] - secondary_voxels
    assert all(c["voxels"] <= main_voxels for c in sec["components"])
    assert secondary_bricks < m["bricks"]
    assert 0.0 <= m["snc"] <= 20.0
    if m["components"] > 1:
        assert m["snc"] < 20.0


def test_metrics_of_an_empty_layout():
    vox = np.zeros((2, 2, 2), dtype=bool)
    m = layout_metrics(vox, Layout.from_bricks(vox.shape, []))
    assert (m["voxels"], m["bricks"], m["components"], m["snc"]) == (0, 0, 0, 0.0)
    assert m["bricks_by_size"] == {} and m["secondary"]["count"] == 0
