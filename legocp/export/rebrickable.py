"""Rebrickable parts lists: the parts of a layout as CSV to import into Rebrickable.

Rebrickable's "Import parts" accepts a CSV with the header ``Part,Color,Quantity``: the
part number (for the 11 bricks, the LDraw number), Rebrickable's colour number (mostly the
LDraw code; see :mod:`legocp.colour.palette` for the exceptions and the source) and the
count.

Examples
--------
>>> from legocp.layout import Layout
>>> lay = Layout.from_bricks((4, 2, 1), [[0, 0, 0, 2, 2], [2, 0, 0, 2, 2]])
>>> print(parts_csv_text(lay, [330, 330]), end="")
Part,Color,Quantity
3003,326,2
"""

from __future__ import annotations

import csv
import io

from ..layout import Layout, atomic_write_text
from .bricklink import order_rows

__all__ = ["parts_csv_text", "write_rebrickable_csv"]


def parts_csv_text(layout: Layout, colors, palette=None) -> str:
    """The Rebrickable CSV of ``layout`` with LDraw ``colors`` per brick."""
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(["Part", "Color", "Quantity"])
    writer.writerows(order_rows(layout, colors, "rebrickable", palette))
    return buf.getvalue()


def write_rebrickable_csv(path, layout: Layout, colors, palette=None) -> None:
    """Write :func:`parts_csv_text` to ``path`` atomically."""
    atomic_write_text(path, parts_csv_text(layout, colors, palette))
