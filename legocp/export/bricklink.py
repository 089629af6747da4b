"""BrickLink wanted lists: the parts of a layout as XML to paste into BrickLink.

The format (BrickLink's "Upload Wanted List" page, XML option): an ``INVENTORY`` of one
``ITEM`` per part and colour, each with ``ITEMTYPE`` ``P`` (a part), ``ITEMID`` (BrickLink's
part number; for the 11 bricks it is the LDraw number, e.g. ``3001``), ``COLOR``
(BrickLink's colour number, not LDraw's: see :mod:`legocp.colour.palette` for the table and
its source) and ``MINQTY`` (how many).

Examples
--------
>>> from legocp.layout import Layout
>>> lay = Layout.from_bricks((4, 2, 2), [[0, 0, 0, 4, 2], [0, 0, 1, 2, 2], [2, 0, 1, 2, 2]])
>>> print(wanted_list_xml(lay, [4, 15, 15]))
<INVENTORY>
  <ITEM><ITEMTYPE>P</ITEMTYPE><ITEMID>3003</ITEMID><COLOR>1</COLOR><MINQTY>2</MINQTY></ITEM>
  <ITEM><ITEMTYPE>P</ITEMTYPE><ITEMID>3001</ITEMID><COLOR>5</COLOR><MINQTY>1</MINQTY></ITEM>
</INVENTORY>
<BLANKLINE>
"""

from __future__ import annotations

import numpy as np

from ..layout import Layout, atomic_write_text
from .bom import parts_list

__all__ = ["UnknownColourError", "order_rows", "wanted_list_xml", "write_wanted_list"]


class UnknownColourError(ValueError):
    """An LDraw colour with no number in the shop's catalogue."""


def order_rows(layout: Layout, colors, shop: str, palette=None) -> list[tuple[str, int, int]]:
    """``(part, shop colour number, count)`` per part and colour, in parts-list order.

    ``colors`` are LDraw codes (one, or one per brick); ``shop`` is ``'bricklink'`` or
    ``'rebrickable'``; ``palette`` (default ``'current'``) holds the numbers.

    Raises
    ------
    UnknownColourError
        For a colour the palette has no number for in that shop.
    """
    from ..colour.palette import PaletteError, load_palette

    pal = load_palette(palette or "current")
    rows = [r for r in parts_list(layout, colors) if r["layer"] == "all"]
    codes = np.array([r["color"] for r in rows], dtype=np.int64)
    try:
        numbers = (pal.bricklink_of(codes) if shop == "bricklink"
                   else pal.rebrickable_of(codes)) if len(codes) else codes
    except PaletteError as exc:
        raise UnknownColourError(f"no {shop} colour number: {exc}") from None
    if (numbers < 0).any():
        bad = sorted(set(codes[numbers < 0].tolist()))
        raise UnknownColourError(f"no {shop} colour number for LDraw colour(s) {bad}")
    return [(r["part"], int(n), int(r["count"])) for r, n in zip(rows, numbers.tolist())]


def wanted_list_xml(layout: Layout, colors, palette=None) -> str:
    """The BrickLink wanted-list XML of ``layout`` with LDraw ``colors`` per brick."""
    from xml.sax.saxutils import escape  # here: it imports urllib and http (0.03 s CPU)

    items = [f"  <ITEM><ITEMTYPE>P</ITEMTYPE><ITEMID>{escape(part)}</ITEMID>"
             f"<COLOR>{colour}</COLOR><MINQTY>{count}</MINQTY></ITEM>"
             for part, colour, count in order_rows(layout, colors, "bricklink", palette)]
    return "\n".join(["<INVENTORY>", *items, "</INVENTORY>"]) + "\n"


def write_wanted_list(path, layout: Layout, colors, palette=None) -> None:
    """Write :func:`wanted_list_xml` to ``path`` atomically."""
    atomic_write_text(path, wanted_list_xml(layout, colors, palette))
