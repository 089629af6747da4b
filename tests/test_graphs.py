"""Attachment and layer-adjacency graphs: hand cases and a brute-force pairwise check."""

import networkx as nx
import numpy as np
import scipy.sparse as sp
from hypothesis import given, settings

from legocp.graphs import (adjacency_graph, adjacency_pairs, attachment_graph,
                           attachment_pairs, components, to_networkx)
from legocp.layout import Layout

try:
    from strategies import layout_rows
except ImportError:  # tests/ imported as a package
    from tests.strategies import layout_rows


def edges(matrix) -> set[tuple[int, int]]:
    coo = sp.triu(matrix, k=1).tocoo()
    return set(zip(coo.row.tolist(), coo.col.tolist()))


def overlap(a0, a1, b0, b1) -> int:
    """Length of the intersection of the intervals [a0, a1) and [b0, b1)."""
    return max(0, min(a1, b1) - max(a0, b0))


def brute_force(rows) -> tuple[set, set]:
    att, adj = set(), set()
    rows = np.asarray(rows).tolist()
    for i, (xi, yi, zi, sxi, syi) in enumerate(rows):
        for j, (xj, yj, zj, sxj, syj) in enumerate(rows):
            if j <= i:
                continue
            ox = overlap(xi, xi + sxi, xj, xj + sxj)
            oy = overlap(yi, yi + syi, yj, yj + syj)
            if abs(zi - zj) == 1 and ox > 0 and oy > 0:
                att.add((i, j))
            if zi == zj:
                touch_x = (xi + sxi == xj or xj + sxj == xi) and oy > 0
                touch_y = (yi + syi == yj or yj + syj == yi) and ox > 0
                if touch_x or touch_y:
                    adj.add((i, j))
    return att, adj


def test_doctest_case():
    lay = Layout.from_bricks((2, 1, 2), [[0, 0, 0, 1, 1], [1, 0, 0, 1, 1], [0, 0, 1, 2, 1]])
    assert edges(attachment_graph(lay)) == {(0, 2), (1, 2)}
    assert edges(adjacency_graph(lay)) == {(0, 1)}
    assert components(lay)[0] == 1


def test_bridge_over_two_towers():
    # two 2x2 towers two layers high, joined by a 2x4 on top
    rows = [[0, 0, 0, 2, 2], [0, 2, 0, 2, 2], [0, 0, 1, 2, 2], [0, 2, 1, 2, 2],
            [0, 0, 2, 2, 4]]
    lay = Layout.from_bricks((2, 4, 3), rows)
    assert edges(attachment_graph(lay)) == {(0, 2), (1, 3), (2, 4), (3, 4)}
    assert edges(adjacency_graph(lay)) == {(0, 1), (2, 3)}
    n, labels = components(lay)
    assert n == 1 and labels.tolist() == [0] * 5
    # without the bridge: two towers
    n, labels = components(Layout.from_bricks((2, 4, 3), rows[:4]))
    assert n == 2 and labels[0] == labels[2] != labels[1] == labels[3]


def test_corner_contact_is_not_adjacency_and_offset_is_not_attachment():
    rows = [[0, 0, 0, 1, 1], [1, 1, 0, 1, 1],      # diagonal in one layer
            [2, 2, 1, 1, 1],                        # above neither
            [1, 1, 2, 1, 1]]                        # two layers above brick 1
    lay = Layout.from_bricks((3, 3, 3), rows)
    assert edges(adjacency_graph(lay)) == set()
    assert edges(attachment_graph(lay)) == set()
    assert components(lay)[0] == 4


def test_one_stud_in_common_attaches():
    rows = [[0, 0, 0, 2, 2], [1, 1, 1, 2, 2]]       # overlap of a single cell
    assert edges(attachment_graph(Layout.from_bricks((3, 3, 2), rows))) == {(0, 1)}


def test_a_long_brick_counts_once_per_neighbour():
    rows = [[0, 0, 0, 1, 8], [1, 0, 0, 1, 8], [0, 0, 1, 2, 8]]
    lay = Layout.from_bricks((2, 8, 2), rows)
    att = attachment_graph(lay)
    assert att.data.tolist() == [1, 1, 1, 1]         # no multi-edges
    assert edges(att) == {(0, 2), (1, 2)}
    assert attachment_pairs(lay.owner, 3).tolist() == [[0, 2], [1, 2]]
    assert adjacency_pairs(lay.owner, 3).tolist() == [[0, 1]]


def test_matrices_are_symmetric_csr_with_no_diagonal():
    lay = Layout.from_bricks((2, 2, 2), [[0, 0, 0, 2, 2], [0, 0, 1, 1, 2], [1, 0, 1, 1, 2]])
    for m in (attachment_graph(lay), adjacency_graph(lay)):
        assert sp.isspmatrix_csr(m) and m.shape == (3, 3)
        assert (m != m.T).nnz == 0
        assert m.diagonal().sum() == 0


def test_empty_and_single_brick_layouts():
    empty = Layout.from_bricks((2, 2, 2), [])
    assert attachment_graph(empty).shape == (0, 0)
    assert adjacency_graph(empty).shape == (0, 0)
    n, labels = components(empty)
    assert n == 0 and labels.shape == (0,)
    one = Layout.from_bricks((2, 2, 1), [[0, 0, 0, 2, 2]])
    assert components(one)[0] == 1
    assert attachment_graph(one).nnz == 0 and adjacency_graph(one).nnz == 0


def test_to_networkx():
    lay = Layout.from_bricks((2, 1, 3), [[0, 0, 0, 2, 1], [0, 0, 1, 1, 1], [1, 0, 1, 1, 1],
                                         [0, 0, 2, 2, 1]])
    g = to_networkx(attachment_graph(lay))
    assert sorted(g.nodes) == [0, 1, 2, 3]
    assert sorted(map(sorted, g.edges)) == [[0, 1], [0, 2], [1, 3], [2, 3]]
    isolated = to_networkx(attachment_graph(Layout.from_bricks((2, 2, 1),
                                                               [[0, 0, 0, 1, 1]])))
    assert list(isolated.nodes) == [0] and isolated.number_of_edges() == 0


@settings(max_examples=80, deadline=None)
@given(layout_rows(max_side=7, max_height=4))
def test_graphs_agree_with_a_brute_force_pairwise_check(case):
    shape, rows = case
    lay = Layout.from_bricks(shape, rows)
    att, adj = brute_force(rows)
    assert edges(attachment_graph(lay)) == att
    assert edges(adjacency_graph(lay)) == adj
    g = nx.Graph()
    g.add_nodes_from(range(len(rows)))
    g.add_edges_from(att)
    expected = list(nx.connected_components(g))
    n, labels = components(lay)
    assert n == len(expected)
    for comp in expected:
        assert len({int(labels[i]) for i in comp}) == 1


# ---------------------------------------------------------------------------------------
# the compiled graph work stands in for scipy's exactly (same numbers, not just the same
# partition), so that a solve can leave scipy.sparse.csgraph and scipy.ndimage unimported


@settings(max_examples=80, deadline=None)
@given(layout_rows(max_side=7, max_height=4))
def test_components_number_like_scipy(case):
    from scipy.sparse.csgraph import connected_components

    shape, rows = case
    lay = Layout.from_bricks(shape, rows)
    n, labels = components(lay)
    want_n, want = connected_components(attachment_graph(lay), directed=False)
    assert n == want_n and labels.tolist() == want.tolist() and labels.dtype == np.int32


def test_pair_components_number_like_scipy():
    from scipy.sparse.csgraph import connected_components

    from legocp.graphs import pair_components

    rng = np.random.default_rng(0)
    for _ in range(200):
        n, m = int(rng.integers(1, 40)), int(rng.integers(0, 60))
        a, b = rng.integers(0, n, m), rng.integers(0, n, m)
        g = sp.csr_matrix((np.ones(m, np.int8), (a, b)), shape=(n, n))
        want_n, want = connected_components(g, directed=False)
        got_n, got = pair_components(a, b, n)
        assert got_n == want_n and got.tolist() == want.tolist() and got.dtype == want.dtype


@settings(max_examples=60, deadline=None)
@given(layout_rows(max_side=7, max_height=4))
def test_node_connectivity_equals_the_max_flow_of_scipy(case):
    from legocp.metrics import (local_node_connectivity, node_connectivities,
                                sampled_node_connectivity, split_graph)

    shape, rows = case
    lay = Layout.from_bricks(shape, rows)
    n = lay.n_bricks
    if n < 2:
        assert sampled_node_connectivity(lay) == 0.0
        return
    pairs = attachment_pairs(lay.owner, n)
    net = split_graph(pairs, n)
    src = np.arange(n).repeat(n)
    dst = np.tile(np.arange(n), n)
    keep = src != dst
    got = node_connectivities(pairs, n, src[keep], dst[keep])
    want = [local_node_connectivity(net, int(s), int(t))
            for s, t in zip(src[keep], dst[keep])]
    assert got.tolist() == want


def test_node_connectivity_counts_disjoint_paths():
    from legocp.metrics import node_connectivities

    # a 4-cycle 0-1-2-3 with the chord 0-2: 0 and 2 have three disjoint paths
    pairs = np.array([[0, 1], [1, 2], [2, 3], [0, 3], [0, 2]])
    assert node_connectivities(pairs, 4, [0, 1, 0], [2, 3, 1]).tolist() == [3, 2, 2]
    assert node_connectivities(np.zeros((0, 2)), 2, [0], [1]).tolist() == [0]


def test_breadth_first_trees_visit_like_scipy():
    from scipy.sparse.csgraph import breadth_first_order

    from legocp.graphs import breadth_first_trees

    rng = np.random.default_rng(2)
    for _ in range(200):
        n, m = int(rng.integers(1, 30)), int(rng.integers(0, 50))
        a, b = rng.integers(0, n, m), rng.integers(0, n, m)
        g = sp.csr_matrix((np.ones(2 * m, np.int8), (np.concatenate([a, b]),
                                                     np.concatenate([b, a]))), shape=(n, n))
        roots = rng.integers(0, n, 3)
        for root, (order, pred) in zip(roots, breadth_first_trees(a, b, n, roots)):
            want_order, want_pred = breadth_first_order(g, int(root), directed=False)
            assert order.tolist() == want_order.tolist()
            assert pred.tolist() == want_pred.tolist()
