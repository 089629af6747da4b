"""Quality measures of a layout, as the paper defines them (section 5).

* **bricks**: the number of bricks.
* **components**: connected components of the attachment graph; 1 means the model holds
  together. The largest component (by voxels) is the main body, the others are
  *secondary components*.
* **sampled node connectivity (SNC)**: 10 random pairs of filled voxels, each mapped to
  the bricks covering them (redrawn while both fall in one brick), and the local node
  connectivity of the two bricks in the attachment graph (the number of internally
  node-disjoint paths between them; 0 across components), averaged. Seeded.
* **secondary-component statistics**: bricks and voxels per secondary component and the
  share of them with a voxel on the surface.

Example: three bricks in a column are one component, and any two of them are joined by
exactly one node-disjoint path.

>>> import numpy as np
>>> from legocp.layout import Layout
>>> vox = np.ones((1, 2, 3), dtype=bool)
>>> lay = Layout.from_bricks(vox.shape, [[0, 0, 0, 1, 2], [0, 0, 1, 1, 2], [0, 0, 2, 1, 2]])
>>> m = layout_metrics(vox, lay, seed=0)
>>> m["bricks"], m["components"], m["snc"]
(3, 1, 1.0)
>>> split = Layout.from_bricks(vox.shape, [[0, 0, z, 1, 1] for z in range(3)]
...                                        + [[0, 1, z, 1, 1] for z in range(3)])
>>> s = layout_metrics(vox, split, seed=0)
>>> s["components"], s["secondary"]["count"], s["secondary"]["voxels_per_component"]
(2, 1, 3.0)
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from . import _kernels
from .graphs import attachment_pairs, components
from .layout import Layout
from .voxels import surface_voxels

if TYPE_CHECKING:
    import scipy.sparse as sp

__all__ = [
    "layout_metrics",
    "sampled_node_connectivity",
    "local_node_connectivity",
    "node_connectivities",
    "secondary_components",
    "split_graph",
]


def split_graph(pairs: np.ndarray, n: int) -> sp.csr_matrix:
    """The node-split flow network of an undirected graph on ``n`` nodes.

    Node i becomes ``2i`` (in) and ``2i + 1`` (out) joined by an arc of capacity 1; each
    edge {u, v} becomes arcs u_out -> v_in and v_out -> u_in of capacity 1. A maximum flow
    from s_out to t_in counts internally node-disjoint s-t paths (Menger), as networkx's
    ``local_node_connectivity`` does. (:func:`sampled_node_connectivity` runs the same
    network in compiled code without building this matrix.)
    """
    import scipy.sparse as sp

    u, v = pairs[:, 0].astype(np.int64), pairs[:, 1].astype(np.int64)
    rows = np.concatenate([2 * np.arange(n), 2 * u + 1, 2 * v + 1])
    cols = np.concatenate([2 * np.arange(n) + 1, 2 * v, 2 * u])
    data = np.ones(len(rows), dtype=np.int32)
    return sp.csr_matrix((data, (rows, cols)), shape=(2 * n, 2 * n))


def local_node_connectivity(flow_net: sp.csr_matrix, s: int, t: int) -> int:
    """Internally node-disjoint paths between bricks ``s != t`` (see :func:`split_graph`).

    Notes
    -----
    ``scipy.sparse.csgraph.maximum_flow`` (Dinic), on 2n nodes.
    """
    from scipy.sparse.csgraph import maximum_flow

    return int(maximum_flow(flow_net, 2 * s + 1, 2 * t, method="dinic").flow_value)


def node_connectivities(pairs: np.ndarray, n: int, sources, sinks) -> np.ndarray:
    """Internally node-disjoint paths between ``sources[k]`` and ``sinks[k]`` (bricks, each
    pair distinct) of the undirected graph on ``n`` bricks with the edges ``pairs``: the
    values :func:`local_node_connectivity` gives on :func:`split_graph`.

    >>> node_connectivities(np.array([[0, 1], [1, 2], [0, 2], [2, 3]]), 4, [0, 0], [1, 3])
    array([2, 1])

    Notes
    -----
    Shortest augmenting paths on the node-split network, compiled
    (``legocp/_kernels.c``): O(k (n + m)) per pair for k paths, the network built once for
    all pairs.
    """
    sources = np.ascontiguousarray(sources, dtype=np.int64)
    out = np.empty(len(sources), dtype=np.int64)
    _kernels.node_connectivity(np.ascontiguousarray(pairs, dtype=np.int64).reshape(-1, 2),
                               n, sources, np.ascontiguousarray(sinks, dtype=np.int64), out)
    return out


def sampled_node_connectivity(layout: Layout, pairs: int = 10, seed: int = 0,
                              attach: np.ndarray | None = None) -> float:
    """The paper's SNC: mean local node connectivity over ``pairs`` random voxel pairs."""
    n = layout.n_bricks
    if n < 2:
        return 0.0
    if attach is None:
        attach = attachment_pairs(layout.owner, n)
    cells = layout.owner[layout.owner >= 0]
    rng = np.random.default_rng(seed)
    sources, sinks = [], []
    for _ in range(pairs):
        for _attempt in range(1000):
            a, b = cells[rng.integers(len(cells), size=2)]
            if a != b:
                sources.append(int(a))
                sinks.append(int(b))
                break
    if not sources:
        return 0.0
    return float(np.mean(node_connectivities(attach, n, sources, sinks)))


def secondary_components(layout: Layout, labels: np.ndarray,
                         surface: np.ndarray) -> list[dict]:
    """Per non-maximal component: its bricks, voxels and whether it touches the surface."""
    count = int(labels.max()) + 1 if len(labels) else 0
    if count <= 1:
        return []
    owner = layout.owner
    cell_label = labels[owner[owner >= 0]]
    voxels = np.bincount(cell_label, minlength=count)
    bricks = np.bincount(labels, minlength=count)
    on_surface = np.bincount(cell_label, weights=surface[owner >= 0], minlength=count) > 0
    main = int(np.argmax(voxels))
    return [{"component": c, "bricks": int(bricks[c]), "voxels": int(voxels[c]),
             "on_surface": bool(on_surface[c])} for c in range(count) if c != main]


def layout_metrics(voxels: np.ndarray, layout: Layout, *, surface: np.ndarray | None = None,
                   seed: int = 0, snc_pairs: int = 10) -> dict:
    """All the paper's metrics of ``layout`` as a JSON-ready dict.

    Keys: ``voxels``, ``bricks``, ``components``, ``snc``, ``bricks_by_size`` and
    ``secondary`` (``count``, ``bricks_per_component``, ``voxels_per_component``,
    ``on_surface_share``, ``components``: the list from :func:`secondary_components`).
    """
    voxels = np.asarray(voxels, dtype=bool)
    surface = surface_voxels(voxels) if surface is None else np.asarray(surface, dtype=bool)
    n_comp, labels = components(layout)
    sec = secondary_components(layout, labels, surface)
    sizes, counts = np.unique(np.sort(layout.bricks[:, 3:5], axis=1), axis=0,
                              return_counts=True)
    return {
        "voxels": int(voxels.sum()),
        "bricks": layout.n_bricks,
        "components": n_comp,
        "snc": sampled_node_connectivity(layout, pairs=snc_pairs, seed=seed),
        "bricks_by_size": {f"{a}x{b}": int(c) for (a, b), c in zip(sizes.tolist(), counts)},
        "secondary": {
            "count": len(sec),
            "bricks_per_component": float(np.mean([c["bricks"] for c in sec])) if sec else 0.0,
            "voxels_per_component": float(np.mean([c["voxels"] for c in sec])) if sec else 0.0,
            "on_surface_share": float(np.mean([c["on_surface"] for c in sec])) if sec else 0.0,
            "components": sec,
        },
    }
