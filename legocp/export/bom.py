"""Parts lists (bills of materials): how many of each brick, overall and per layer.

A parts list is a list of rows ``{layer, part, name, size, color, count}``: first the
totals (``layer`` is ``'all'``), then each layer from the bottom up, parts in the order of
:data:`legocp.bricks.SIZES` and then by colour. In the totals, and in each layer, the
counts sum to the number of bricks (of that layer).

Examples
--------
>>> from legocp.layout import Layout
>>> lay = Layout.from_bricks((4, 2, 2), [[0, 0, 0, 4, 2], [0, 0, 1, 1, 2], [1, 0, 1, 1, 2]])
>>> for row in parts_list(lay):
...     print(row["layer"], row["part"], row["name"], row["count"])
all 3004 Brick 1 x 2 2
all 3001 Brick 2 x 4 1
0 3001 Brick 2 x 4 1
1 3004 Brick 1 x 2 2
"""

from __future__ import annotations

import csv
import io
from pathlib import Path

import numpy as np

from ..bricks import LDRAW_PART, PART_NAME, SIZES
from ..layout import Layout, LayoutError, atomic_write_text
from .ldraw import MAIN_COLOR
from ..jsonio import dumps

__all__ = ["COLUMNS", "parts_list", "parts_csv", "parts_json", "write_parts_list"]

#: Columns of the CSV file, in order.
COLUMNS = ("layer", "part", "name", "size", "color", "count")

_SIZE_INDEX = np.full((9, 9), -1, dtype=np.int64)
for _i, (_a, _b) in enumerate(SIZES):
    _SIZE_INDEX[_a, _b] = _i


def parts_list(layout: Layout, colors=MAIN_COLOR) -> list[dict]:
    """Brick counts by part and colour, overall (``layer='all'``) and per layer.

    Parameters
    ----------
    layout : Layout
    colors : int or (n,) array of int
        LDraw colour code per brick (see :func:`legocp.export.ldraw.brick_colors`).

    Returns
    -------
    list of dict
        Rows with the keys of :data:`COLUMNS`; ``layer`` is ``'all'`` or an int.

    Notes
    -----
    One ``np.unique`` over ``(layer, size, colour)`` keys: O(n log n).
    """
    b = layout.bricks.astype(np.int64)
    n = len(b)
    colors = np.broadcast_to(np.asarray(colors, dtype=np.int64), (n,))
    short, long_ = np.minimum(b[:, 3], b[:, 4]), np.maximum(b[:, 3], b[:, 4])
    if n and (short.min() < 1 or long_.max() > 8 or (_SIZE_INDEX[short, long_] < 0).any()):
        raise LayoutError("the layout has bricks of illegal size")
    size = _SIZE_INDEX[short, long_] if n else np.zeros(0, np.int64)
    rows = []
    for layer, keys in (("all", np.column_stack([size, colors])),
                        (None, np.column_stack([b[:, 2], size, colors]))):
        uniq, counts = (np.unique(keys, axis=0, return_counts=True) if n
                        else (np.zeros((0, keys.shape[1]), np.int64), np.zeros(0, np.int64)))
        for key, count in zip(uniq.tolist(), counts.tolist()):
            z = layer if layer is not None else key[0]
            s, c = SIZES[key[-2]], key[-1]
            rows.append({"layer": z, "part": LDRAW_PART[s], "name": PART_NAME[s],
                         "size": f"{s[0]}x{s[1]}", "color": c, "count": count})
    return rows


def parts_csv(rows: list[dict]) -> str:
    """The CSV text of :func:`parts_list` rows, with a header line."""
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=COLUMNS, lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    return buf.getvalue()


def parts_json(rows: list[dict], layout: Layout) -> str:
    """The JSON text of :func:`parts_list` rows: ``{format, version, bricks, rows}``."""
    doc = {"format": "legocp-parts", "version": 1, "bricks": layout.n_bricks,
           "layers": int(len(np.unique(layout.bricks[:, 2]))), "rows": rows}
    return dumps(doc, indent=1) + "\n"


def write_parts_list(path, layout: Layout, colors=MAIN_COLOR) -> list[dict]:
    """Write the parts list as JSON when ``path`` ends in ``.json``, else as CSV.

    Returns the rows written.
    """
    rows = parts_list(layout, colors)
    path = Path(path)
    text = parts_json(rows, layout) if path.suffix.lower() == ".json" else parts_csv(rows)
    atomic_write_text(path, text)
    return rows
