"""The two graphs of a layout (paper, section 3), as edge lists or ``scipy.sparse``
matrices, and their connected components.

* The *attachment graph* joins two bricks in adjacent layers whose footprints share at
  least one stud cell: it decides whether the model holds together.
* The *layer adjacency graph* joins two bricks of one layer that share an edge: the pairs
  that could be merged.

Both are built from the owner grid by comparing it with itself shifted by one cell, in
time linear in the number of voxels: as ``(m, 2)`` pairs, or as symmetric ``csr_matrix``
of shape ``(n_bricks, n_bricks)`` with ones on the edges. Components are counted by the
compiled union-find of ``legocp/_kernels.c`` (numbered as
``scipy.sparse.csgraph.connected_components`` numbers them), so that a solve imports
neither ``scipy.sparse`` nor ``scipy.sparse.csgraph`` for them; only the matrices and
:func:`to_networkx` import ``scipy.sparse``.

Examples
--------
>>> import numpy as np
>>> from legocp.layout import Layout
>>> lay = Layout.from_bricks((2, 1, 2), [[0, 0, 0, 1, 1], [1, 0, 0, 1, 1], [0, 0, 1, 2, 1]])
>>> attachment_graph(lay).toarray().tolist()
[[0, 0, 1], [0, 0, 1], [1, 1, 0]]
>>> adjacency_graph(lay).toarray().tolist()
[[0, 1, 0], [1, 0, 0], [0, 0, 0]]
>>> components(lay)
(1, array([0, 0, 0], dtype=int32))
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from . import _kernels
from .layout import Layout

if TYPE_CHECKING:
    import scipy.sparse as sp

__all__ = [
    "attachment_pairs",
    "adjacency_pairs",
    "attachment_graph",
    "adjacency_graph",
    "components",
    "pair_components",
    "breadth_first_trees",
    "owner_components",
    "touching_other_component",
    "to_networkx",
    "component_ranks",
]


def _pairs(a: np.ndarray, b: np.ndarray, n: int) -> np.ndarray:
    """Distinct unordered pairs (i, j), i < j, of owners seen side by side in ``a`` and ``b``."""
    m = (a >= 0) & (b >= 0) & (a != b)
    i = a[m].astype(np.int64)
    j = b[m].astype(np.int64)
    lo, hi = np.minimum(i, j), np.maximum(i, j)
    key = np.unique(lo * n + hi)
    return np.column_stack([key // n, key % n]) if len(key) else np.zeros((0, 2), np.int64)


def attachment_pairs(owner: np.ndarray, n: int) -> np.ndarray:
    """``(m, 2)`` distinct pairs of bricks stacked on one another (a stud cell in common)."""
    return _pairs(owner[:, :, :-1], owner[:, :, 1:], n)


def adjacency_pairs(owner: np.ndarray, n: int) -> np.ndarray:
    """``(m, 2)`` distinct pairs of bricks of one layer that share an edge."""
    px = _pairs(owner[:-1, :, :], owner[1:, :, :], n)
    py = _pairs(owner[:, :-1, :], owner[:, 1:, :], n)
    both = np.unique(np.concatenate([px, py]), axis=0) if len(px) + len(py) else px
    return both


def _matrix(pairs: np.ndarray, n: int) -> sp.csr_matrix:
    import scipy.sparse as sp

    data = np.ones(2 * len(pairs), dtype=np.int8)
    rows = np.concatenate([pairs[:, 0], pairs[:, 1]])
    cols = np.concatenate([pairs[:, 1], pairs[:, 0]])
    return sp.csr_matrix((data, (rows, cols)), shape=(n, n))


def attachment_graph(layout: Layout) -> sp.csr_matrix:
    """The attachment graph of ``layout`` as a symmetric sparse matrix."""
    return _matrix(attachment_pairs(layout.owner, layout.n_bricks), layout.n_bricks)


def adjacency_graph(layout: Layout) -> sp.csr_matrix:
    """The layer adjacency graph of ``layout`` as a symmetric sparse matrix."""
    return _matrix(adjacency_pairs(layout.owner, layout.n_bricks), layout.n_bricks)


def components(layout: Layout) -> tuple[int, np.ndarray]:
    """Connected components of the attachment graph: ``(count, label per brick)``.

    Labels are 0..count-1, numbered by the lowest brick of each component (as
    ``scipy.sparse.csgraph.connected_components`` numbers them).

    Notes
    -----
    The compiled union-find of :func:`owner_components`, O(voxels), then one pass over the
    bricks.
    """
    n = layout.n_bricks
    if n == 0:
        return 0, np.zeros(0, dtype=np.int32)
    count, roots = owner_components(layout.owner, n)
    return count, _first_seen(roots, n).astype(np.int32)


def _first_seen(roots: np.ndarray, n: int) -> np.ndarray:
    """``roots`` (a representative per node) renumbered 0, 1, ... in order of each
    representative's first node."""
    first = np.full(n, n, dtype=np.int64)  # per representative, its first node
    np.minimum.at(first, roots, np.arange(n))
    rank = np.empty(n, dtype=np.int64)  # representatives first, by first node
    rank[np.argsort(first, kind="stable")] = np.arange(n)
    return rank[roots]


def pair_components(a: np.ndarray, b: np.ndarray, n: int) -> tuple[int, np.ndarray]:
    """Components of the undirected graph on ``n`` nodes with the edges ``a[k]``-``b[k]``:
    ``(count, label per node)``, labels 0..count-1 numbered by each component's lowest node,
    exactly as ``scipy.sparse.csgraph.connected_components(..., directed=False)``.

    >>> pair_components(np.array([3, 0]), np.array([1, 2]), 5)
    (3, array([0, 1, 0, 1, 2], dtype=int32))

    Notes
    -----
    A compiled union-find (``legocp/_kernels.c``), O(n + edges).
    """
    labels = np.empty(n, dtype=np.int64)
    count = _kernels.pair_components(np.ascontiguousarray(a, dtype=np.int64),
                                     np.ascontiguousarray(b, dtype=np.int64), n, labels)
    return int(count), labels.astype(np.int32)


def breadth_first_trees(a: np.ndarray, b: np.ndarray, n: int,
                        roots) -> list[tuple[np.ndarray, np.ndarray]]:
    """Breadth-first search from each of ``roots`` of the undirected graph on ``n`` nodes
    with the edges ``a[k]``-``b[k]``: per root ``(order, pred)``, the nodes reached in the
    order visited (each node's neighbours in increasing order) and each one's predecessor
    (-9999 for the root and the nodes not reached), exactly as
    ``scipy.sparse.csgraph.breadth_first_order(graph, root, directed=False)``.

    >>> [(o.tolist(), p.tolist()) for o, p in breadth_first_trees(
    ...     np.array([0, 0, 1]), np.array([2, 1, 3]), 5, [0, 4])]
    [([0, 1, 2, 3], [-9999, 0, 0, 1, -9999]), ([4], [-9999, -9999, -9999, -9999, -9999])]

    Notes
    -----
    The adjacency once as sorted CSR arrays (numpy), then a queue per root: O(n + edges)
    a root.
    """
    a = np.asarray(a, dtype=np.int64)
    b = np.asarray(b, dtype=np.int64)
    key = np.unique(np.concatenate([a * n + b, b * n + a]))  # both directions, sorted
    ptr = np.searchsorted(key // n, np.arange(n + 1)).tolist()
    nbr = (key % n).tolist()
    out = []
    for root in roots:
        root = int(root)
        pred = [-9999] * n
        seen = [False] * n
        seen[root] = True
        order = [root]
        for u in order:  # the list grows as the queue is read
            for v in nbr[ptr[u]:ptr[u + 1]]:
                if not seen[v]:
                    seen[v] = True
                    pred[v] = u
                    order.append(v)
        out.append((np.array(order, dtype=np.int32), np.array(pred, dtype=np.int32)))
    return out


def owner_components(owner: np.ndarray, n: int) -> tuple[int, np.ndarray]:
    """Components of the attachment graph straight from an owner grid of ``n`` bricks:
    ``(count, label per brick)``, labels being representatives, not 0..count-1.

    Notes
    -----
    A compiled union-find over vertically adjacent cells (``legocp/_kernels.c``), O(voxels):
    for the many small recounts of the search loops, where building a sparse graph costs
    more than the count.
    """
    own = np.ascontiguousarray(owner, dtype=np.int32)
    labels = np.empty(n, dtype=np.int64)
    count = _kernels.owner_components(own, own.shape, n, np.ones(n, dtype=np.bool_), labels)
    return int(count), labels


def touching_other_component(owner: np.ndarray, labels: np.ndarray) -> np.ndarray:
    """``(n,) bool``: bricks that share an edge, in their layer, with a brick of another
    component (``labels`` per brick). A compiled scan of the owner grid, O(voxels)."""
    out = np.zeros(len(labels), dtype=np.bool_)
    own = np.ascontiguousarray(owner, dtype=np.int32)
    _kernels.touching_other(own, own.shape, np.ascontiguousarray(labels, dtype=np.int64), out)
    return out


def to_networkx(matrix: sp.spmatrix):
    """A networkx Graph view of a sparse graph, for algorithms scipy lacks."""
    import networkx as nx
    import scipy.sparse as sp

    g = nx.Graph()
    g.add_nodes_from(range(matrix.shape[0]))
    coo = sp.triu(matrix, k=1).tocoo()
    g.add_edges_from(zip(coo.row.tolist(), coo.col.tolist()))
    return g


def component_ranks(layout: Layout) -> np.ndarray:
    """Per brick, the rank of its attachment component: 0 for the main (largest) one.

    Components are ranked by voxel count, largest first (ties: lowest label first), the
    main component being the one :func:`legocp.metrics.secondary_components` leaves out.

    Returns
    -------
    (n,) int32 array

    Examples
    --------
    >>> from legocp.layout import Layout
    >>> lay = Layout.from_bricks((4, 1, 2), [[0, 0, 0, 1, 1], [2, 0, 0, 2, 1], [2, 0, 1, 2, 1]])
    >>> component_ranks(lay).tolist()
    [1, 0, 0]
    """
    count, labels = components(layout)
    if count == 0:
        return np.zeros(0, dtype=np.int32)
    area = layout.bricks[:, 3].astype(np.int64) * layout.bricks[:, 4]
    volume = np.bincount(labels, weights=area, minlength=count)
    order = np.argsort(-volume, kind="stable")  # labels, largest first
    rank = np.empty(count, dtype=np.int32)
    rank[order] = np.arange(count, dtype=np.int32)
    return rank[labels]
