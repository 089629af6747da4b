"""Top-down SVG plans of the building steps on the stud grid.

A plan shows one step's layer seen from above, x to the right and y up (as in the layout
and the 3D viewer seen from above), one user unit per stud:

* the layer below, faded, to register the position on what is already built;
* the bricks of the same layer placed in earlier steps, in a mid grey;
* the step's new bricks in their colour, with a strong outline and their size ("2x4")
  written on them;
* stud rulers on the top and left edges, a number every 5 studs, and a faint line every
  5 studs across the plan.

Every brick's outline is written once in the document, as one ``<path>`` per step in a
hidden ``<svg>`` of definitions; a plan draws earlier steps and the layer below with
``<use>`` references, so the booklet grows with the bricks, not with steps x bricks.

Print scale: a plan, rulers included, is :data:`PLAN_MM` millimetres wide at most (A4 less
5 mm margins), so a layer up to 48 studs wide (or deep) prints at 4 mm per stud or more
(at most :data:`MAX_MM_PER_STUD`; with stud numbers below 100).
A wider model is cut into tiles of at most 40 studs a side (named A1, B1, ... as columns
and rows), each drawn with :data:`TILE_MARGIN` studs of its neighbours around it (48 in
all), so a brick whose centre is in a tile is drawn whole in it. A step shows the tiles
that hold its new bricks' centres (:func:`tile_of`; the build order keeps a step within
one tile where it can), each with a small map of which tile is which.

Examples
--------
>>> from legocp.layout import Layout
>>> lay = Layout.from_bricks((4, 2, 2), [[0, 0, 0, 4, 2], [0, 0, 1, 2, 2], [2, 0, 1, 2, 2]])
>>> p = Plans(lay, [np.array([0]), np.array([1]), np.array([2])], ["#C91A09"] * 3)
>>> svg = p.step_svg(3)
>>> svg.count("<svg"), '>2x2</text>' in svg, 'href="#lcp-s2"' in svg, 'href="#lcp-L0"' in svg
(1, True, True, True)
>>> p.tiles
[(0, 0, 4, 2)]
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["Plans", "TILE_STUDS", "TILE_MARGIN", "PLAN_MM", "MAX_MM_PER_STUD", "split_extent",
           "tiling", "tile_of", "text_colour"]

#: Largest tile side in studs; wider models are tiled.
TILE_STUDS = 48
#: Studs of the neighbouring tiles drawn around a tile (half the longest brick).
TILE_MARGIN = 4
#: Print width of a plan with its rulers in millimetres: A4's 210 less 5 mm margins; 48
#: studs and the rulers (1.8 studs with 2-digit numbers) make 4.02 mm per stud.
PLAN_MM = 200.0
#: Small models are drawn at most this large.
MAX_MM_PER_STUD = 8.0
#: Studs of margin above the grid for the ruler numbers (left: by the numbers' digits).
RULER = 1.3
#: Studs of margin right of the grid (half a ruler number).
RIGHT = 0.45


def split_extent(lo: int, hi: int, most: int = TILE_STUDS) -> list[tuple[int, int]]:
    """``[lo, hi)`` cut into the fewest pieces of at most ``most`` studs, of nearly equal
    size, ends on multiples of 5 where that keeps them within ``most``.

    >>> split_extent(0, 100)
    [(0, 35), (35, 65), (65, 100)]
    >>> split_extent(3, 20)
    [(3, 20)]
    """
    n = max(1, math.ceil((hi - lo) / most))
    cuts = [lo]
    for k in range(1, n):
        c = lo + round(k * (hi - lo) / n)
        r = 5 * round(c / 5)
        cuts.append(r if r - cuts[-1] <= most and hi - r <= most * (n - k) else c)
    cuts.append(hi)
    return list(zip(cuts[:-1], cuts[1:]))


def tiling(bricks) -> tuple[list[tuple[int, int]], list[tuple[int, int]]]:
    """The plans' tile columns (x ranges) and rows (y ranges) for ``(n, 5)`` bricks: one
    of each when the model fits :data:`TILE_STUDS`, else cores of at most
    ``TILE_STUDS - 2 * TILE_MARGIN`` studs."""
    b = np.asarray(bricks, np.int64)
    out = []
    for lo, hi in ((b[:, 0].min(), (b[:, 0] + b[:, 3]).max()),
                   (b[:, 1].min(), (b[:, 1] + b[:, 4]).max())):
        lo, hi = int(lo), int(hi)
        most = TILE_STUDS if hi - lo <= TILE_STUDS else TILE_STUDS - 2 * TILE_MARGIN
        out.append(split_extent(lo, hi, most))
    return out[0], out[1]


def tile_of(bricks, cols, rows) -> np.ndarray:
    """The tile (row-major index: rows from y low, then columns) of each brick's centre."""
    b = np.asarray(bricks, np.int64)
    cx, cy = 2 * b[:, 0] + b[:, 3], 2 * b[:, 1] + b[:, 4]  # twice the centre
    col = np.searchsorted([2 * e for _, e in cols], cx, side="right")
    row = np.searchsorted([2 * e for _, e in rows], cy, side="right")
    return np.minimum(row, len(rows) - 1) * len(cols) + np.minimum(col, len(cols) - 1)


def text_colour(hex_rgb: str) -> str:
    """Black or white, whichever reads better on ``hex_rgb`` ('#RRGGBB').

    >>> text_colour("#FFFFFF"), text_colour("#05131D")
    ('#000', '#fff')
    """
    r, g, b = (int(hex_rgb[i:i + 2], 16) / 255 for i in (1, 3, 5))
    return "#000" if 0.299 * r + 0.587 * g + 0.114 * b > 0.5 else "#fff"


def _fmt(v: float) -> str:
    return f"{v:.2f}".rstrip("0").rstrip(".")


class Plans:
    """The plans of ``steps`` (arrays of brick rows, in building order, each within one
    layer) of ``layout``; ``hex_rgb`` is each brick's colour as '#RRGGBB'."""

    def __init__(self, layout, steps, hex_rgb):
        b = np.asarray(layout.bricks, dtype=np.int64)
        self.b = b
        self.steps = [np.asarray(s, dtype=np.int64) for s in steps]
        self.hex = list(hex_rgb)
        self.x0, self.y0 = int(b[:, 0].min()), int(b[:, 1].min())
        self.x1 = int((b[:, 0] + b[:, 3]).max())
        self.y1 = int((b[:, 1] + b[:, 4]).max())
        self.cols, self.rows = tiling(b)
        #: ``(x0, y0, x1, y1)`` of each tile, rows from the bottom (y) then columns (x).
        self.tiles = [(a, c, b_, d) for c, d in self.rows for a, b_ in self.cols]
        mx = TILE_MARGIN if len(self.cols) > 1 else 0
        my = TILE_MARGIN if len(self.rows) > 1 else 0
        #: What each tile's plan shows: the tile and a margin of its neighbours.
        self.views = [(max(self.x0, a - mx), max(self.y0, c - my), min(self.x1, b_ + mx),
                       min(self.y1, d + my)) for a, c, b_, d in self.tiles]
        self.tile = tile_of(b, self.cols, self.rows)
        side = max(max(x1 - x0, y1 - y0) for x0, y0, x1, y1 in self.views)
        self.ruler_left = 0.7 + 0.32 * len(str(self.y1))
        #: Millimetres per stud in print.
        self.mm = min(MAX_MM_PER_STUD, PLAN_MM / (side + self.ruler_left + RIGHT))
        self.layer_of = [int(b[s[0], 2]) for s in self.steps]
        self.steps_of_layer: dict[int, list[int]] = {}
        for k, z in enumerate(self.layer_of):
            self.steps_of_layer.setdefault(z, []).append(k)

    # -- coordinates: svg x = stud x, svg y = y1 - y (y up on paper) --------------------
    def _rect_path(self, rows) -> str:
        b = self.b[rows]
        return "".join(f"M{x} {self.y1 - y - d}h{w}v{d}h-{w}z"
                       for x, y, w, d in zip(b[:, 0].tolist(), b[:, 1].tolist(),
                                             b[:, 3].tolist(), b[:, 4].tolist()))

    def tile_name(self, t: int) -> str:
        r, c = divmod(t, len(self.cols))
        return f"{chr(ord('A') + c) if c < 26 else 'C' + str(c + 1)}{r + 1}"

    def defs_svg(self) -> str:
        """The hidden ``<svg>`` of shared definitions: stud and grid patterns, each
        step's brick outlines, each layer, each tile's rulers."""
        out = ['<svg class="lcp-defs" width="0" height="0" aria-hidden="true" '
               'style="position:absolute"><defs>',
               '<pattern id="lcp-studs" patternUnits="userSpaceOnUse" width="1" height="1">'
               '<circle cx=".5" cy=".5" r=".3" fill="#e3e3e3"/></pattern>',
               f'<pattern id="lcp-grid5" patternUnits="userSpaceOnUse" width="5" height="5" '
               f'x="{self.x0 % 5}" y="{self.y1 % 5}"><path d="M0 0H5M0 0V5" fill="none" '
               'stroke="#b9c6d6" stroke-width=".07"/></pattern>']
        for k, rows in enumerate(self.steps):
            out.append(f'<path id="lcp-s{k + 1}" d="{self._rect_path(rows)}"/>')
        for z, ks in self.steps_of_layer.items():
            out.append(f'<g id="lcp-L{z}">'
                       + "".join(f'<use href="#lcp-s{k + 1}"/>' for k in ks) + "</g>")
        for t, (x0, y0, x1, y1) in enumerate(self.views):
            out.append(f'<g id="lcp-R{t}">{self._ruler((x0, y0, x1, y1))}</g>')
            if len(self.tiles) > 1:  # a tile's plan shows nothing beyond its view
                out.append(f'<clipPath id="lcp-C{t}"><rect x="{x0}" y="{self.y1 - y1}" '
                           f'width="{x1 - x0}" height="{y1 - y0}"/></clipPath>')
        if len(self.tiles) > 1:
            out.append(f'<g id="lcp-map">{self._map()}</g>')
        out.append("</defs></svg>")
        return "\n".join(out)

    def _ruler(self, tile) -> str:
        x0, y0, x1, y1 = tile
        top, bottom = self.y1 - y1, self.y1 - y0
        parts = [f'<path d="M{x0} {top}H{x1}V{bottom}H{x0}z" class="lcp-frame"/>']
        ticks = []
        # every multiple of 5; the first stud too where the plan holds no multiple of 5
        bare_x = not any(v % 5 == 0 for v in range(x0, x1 + 1))
        bare_y = not any(v % 5 == 0 for v in range(y0, y1 + 1))
        for x in range(x0, x1 + 1):
            if x % 5 == 0 or (bare_x and x == x0):
                ticks.append(f"M{x} {top}v-.45")
                parts.append(f'<text x="{x}" y="{_fmt(top - .55)}" class="lcp-rx">{x}</text>')
            else:
                ticks.append(f"M{x} {top}v-.2")
        for y in range(y0, y1 + 1):
            v = self.y1 - y
            if y % 5 == 0 or (bare_y and y == y0):
                ticks.append(f"M{x0} {v}h-.45")
                parts.append(f'<text x="{_fmt(x0 - .55)}" y="{v}" class="lcp-ry">{y}</text>')
            else:
                ticks.append(f"M{x0} {v}h-.2")
        parts.insert(1, f'<path d="{"".join(ticks)}" class="lcp-tick"/>')
        return "".join(parts)

    def step_tiles(self, k: int) -> list[int]:
        """The tiles that hold the centres of step ``k``'s (1-based) bricks."""
        return sorted(set(self.tile[self.steps[k - 1]].tolist()))

    def step_svg(self, k: int) -> str:
        """The plan of step ``k`` (1-based): one ``<svg>`` per tile it touches."""
        return "".join(self._tile_svg(k, t) for t in self.step_tiles(k))

    def _tile_svg(self, k: int, t: int) -> str:
        x0, y0, x1, y1 = self.views[t]
        z = self.layer_of[k - 1]
        w, h = x1 - x0, y1 - y0
        left = self.ruler_left
        vx, vy = x0 - left, self.y1 - y1 - RULER
        vw, vh = w + left + RIGHT, h + RULER + 0.4
        out = [f'<svg class="plan" viewBox="{_fmt(vx)} {_fmt(vy)} {_fmt(vw)} {_fmt(vh)}" '
               f'width="{_fmt(vw * self.mm)}mm" height="{_fmt(vh * self.mm)}mm" '
               f'role="img" aria-label="plan of step {k}, layer {z}">',
               f'<g clip-path="url(#lcp-C{t})">' if len(self.tiles) > 1 else "<g>",
               f'<rect x="{x0}" y="{self.y1 - y1}" width="{w}" height="{h}" '
               'fill="url(#lcp-studs)"/>']
        if z - 1 in self.steps_of_layer:
            out.append(f'<use href="#lcp-L{z - 1}" class="below"/>')
        out.append(f'<rect x="{x0}" y="{self.y1 - y1}" width="{w}" height="{h}" '
                   'fill="url(#lcp-grid5)"/>')
        earlier = [j for j in self.steps_of_layer[z] if j < k - 1]
        if earlier:
            out.append('<g class="done">'
                       + "".join(f'<use href="#lcp-s{j + 1}"/>' for j in earlier) + "</g>")
        out.append(self._new_bricks(self.steps[k - 1]))
        if len(self.tiles) > 1:  # the tile itself, within the margin of its neighbours
            a, c, b_, d = self.tiles[t]
            out.append(f'<rect x="{a}" y="{self.y1 - d}" width="{b_ - a}" height="{d - c}" '
                       'class="core"/>')
        out.append(f'</g><use href="#lcp-R{t}"/></svg>')
        if len(self.tiles) > 1:
            out.append(self._overview(t, z))
        return "".join(out)

    def _new_bricks(self, rows) -> str:
        by_colour: dict[str, list[int]] = {}
        for r in rows.tolist():
            by_colour.setdefault(self.hex[r], []).append(r)
        out = ['<g class="new">']
        for hx, rs in by_colour.items():
            out.append(f'<path fill="{hx}" d="{self._rect_path(rs)}"/>')
        for hx, rs in by_colour.items():
            b = self.b[rs]
            ink = text_colour(hx)
            labels = "".join(
                f'<text x="{_fmt(x + w / 2)}" y="{_fmt(self.y1 - y - d / 2)}">'
                f"{min(w, d)}x{max(w, d)}</text>"
                for x, y, w, d in zip(b[:, 0].tolist(), b[:, 1].tolist(),
                                      b[:, 3].tolist(), b[:, 4].tolist()))
            out.append(f'<g fill="{ink}">{labels}</g>')
        out.append("</g>")
        return "".join(out)

    def _map(self) -> str:
        out = []
        for i, (a, c, b_, d) in enumerate(self.tiles):
            out.append(f'<rect x="{a}" y="{self.y1 - d}" width="{b_ - a}" height="{d - c}" '
                       f'class="lcp-tile"/><text x="{_fmt((a + b_) / 2)}" '
                       f'y="{_fmt(self.y1 - (c + d) / 2)}" class="lcp-tname">'
                       f"{self.tile_name(i)}</text>")
        return "".join(out)

    def _overview(self, t: int, z: int) -> str:
        W, H = self.x1 - self.x0, self.y1 - self.y0
        scale = 24.0 / max(W, H)  # mm: the map's longer side
        a, c, b_, d = self.tiles[t]
        return (f'<svg class="overview" viewBox="{self.x0 - 1} -1 {W + 2} {H + 2}" '
                f'width="{_fmt((W + 2) * scale)}mm" height="{_fmt((H + 2) * scale)}mm" '
                f'role="img" aria-label="tile {self.tile_name(t)} of the layer">'
                f'<use href="#lcp-L{z}" class="ov"/><rect x="{a}" y="{self.y1 - d}" '
                f'width="{b_ - a}" height="{d - c}" class="cur"/><use href="#lcp-map"/></svg>')


#: The plans' style (part of the booklet's CSS).
PLAN_CSS = """
svg.plan{display:block;margin:6px 0;font-family:system-ui,Helvetica,Arial,sans-serif}
svg.plan .below{fill:#ebebeb;stroke:#c2c2c2;stroke-width:.06}
svg.plan .done{fill:#d2d2d2;stroke:#858585;stroke-width:.08}
svg.plan .new path{stroke:#000;stroke-width:.16;stroke-linejoin:round}
svg.plan .new text{font-size:.5px;text-anchor:middle;dominant-baseline:central;
 font-weight:600}
.lcp-frame{fill:none;stroke:#666;stroke-width:.05}
.lcp-tick{fill:none;stroke:#333;stroke-width:.06}
.lcp-rx,.lcp-ry{font-size:.55px;fill:#333;font-family:system-ui,Helvetica,Arial,sans-serif}
.lcp-rx{text-anchor:middle}
.lcp-ry{text-anchor:end;dominant-baseline:central}
svg.plan .core{fill:none;stroke:#d00;stroke-width:.1;stroke-dasharray:.5 .3}
svg.overview{display:block;margin:4px 0;font-family:system-ui,sans-serif}
svg.overview .ov{fill:#cfcfcf}
svg.overview .cur{fill:#ffd500;fill-opacity:.55;stroke:#d00;stroke-width:1.2}
.lcp-tile{fill:none;stroke:#555;stroke-width:.4}
.lcp-tname{font-size:6px;text-anchor:middle;dominant-baseline:central;fill:#333;
 font-family:system-ui,sans-serif}
"""
