"""A building booklet: one self-contained HTML file of steps a builder can follow.

The booklet is one ``.html`` file with every picture embedded as a ``data:image/png``
URI, no script and no external resource, so it opens offline in any browser and can be
mailed or printed as it is. It holds

* a cover: the finished model and the whole parts list (part, colour, count), and
* one ``<section class="step">`` per building step: a picture of the model so far with
  the step's new bricks in full colour over the earlier ones faded, and the parts of that
  step by colour.

Steps follow the layers from the bottom up; a layer with more than ``max_step_bricks``
bricks is split into sub-steps of about equal size, in rows (y, then x) so each sub-step is
a compact patch. For print, each step starts a new page (``break-before: page``) and
pictures are kept whole (``break-inside: avoid``).

Examples
--------
>>> from legocp.layout import Layout
>>> lay = Layout.from_bricks((4, 2, 2), [[0, 0, 0, 4, 2], [0, 0, 1, 2, 2], [2, 0, 1, 2, 2]])
>>> [s.bricks.tolist() for s in building_steps(lay, max_step_bricks=1)]
[[0], [1], [2]]
>>> html = booklet_html(lay, [4, 15, 15], size=(200, 150))
>>> html.count('<section class="step"'), "data:image/png;base64," in html
(2, True)
"""

from __future__ import annotations

import base64
import html as _html
import io
from dataclasses import dataclass

import numpy as np

from ..bricks import LDRAW_PART, PART_NAME, SIZES
from ..layout import Layout, atomic_write_text
from ..text import plural

__all__ = ["Step", "building_steps", "booklet_html", "write_booklet", "MAX_STEP_BRICKS"]

#: Default largest number of bricks in one step (more: the layer is split).
MAX_STEP_BRICKS = 20


@dataclass(frozen=True)
class Step:
    """One building step: ``bricks`` (row indices) of layer ``layer``, sub-step ``part`` of
    ``parts``."""

    bricks: np.ndarray
    layer: int
    part: int
    parts: int


def building_steps(layout: Layout, max_step_bricks: int = MAX_STEP_BRICKS) -> list[Step]:
    """The steps of ``layout``: layers bottom up, each split into ``ceil(n / max)`` parts
    of nearly equal size in (y, x) order.

    Raises ValueError for ``max_step_bricks < 1``.
    """
    if max_step_bricks < 1:
        raise ValueError(f"max_step_bricks must be at least 1, got {max_step_bricks}")
    b = layout.bricks
    order = np.lexsort((b[:, 0], b[:, 1], b[:, 2]))
    z = b[order, 2]
    layers, starts = np.unique(z, return_index=True)
    ends = np.append(starts[1:], len(order))
    steps = []
    for layer, s, e in zip(layers.tolist(), starts.tolist(), ends.tolist()):
        count = e - s
        parts = -(-count // max_step_bricks)
        for k, chunk in enumerate(np.array_split(order[s:e], parts)):
            steps.append(Step(chunk, int(layer), k + 1, parts))
    return steps


def _png_uri(img: np.ndarray) -> str:
    from PIL import Image  # Pillow comes with matplotlib

    buf = io.BytesIO()
    # level 3: about as small as the default 6 for these flat-shaded pictures, 2x faster
    Image.fromarray(np.ascontiguousarray(img, dtype=np.uint8)).save(buf, format="PNG",
                                                                    compress_level=3)
    return "data:image/png;base64," + base64.b64encode(buf.getvalue()).decode("ascii")


def _parts_rows(layout: Layout, codes: np.ndarray, rows: np.ndarray, palette) -> list[tuple]:
    """``(part, name, colour name, '#RRGGBB', count)`` of bricks ``rows``, by part order
    then colour."""
    b = layout.bricks[rows]
    short, long_ = np.minimum(b[:, 3], b[:, 4]), np.maximum(b[:, 3], b[:, 4])
    size_index = {s: i for i, s in enumerate(SIZES)}
    keys = np.array([size_index[(int(a), int(c))] for a, c in zip(short, long_)],
                    dtype=np.int64)
    pairs, counts = np.unique(np.column_stack([keys, codes[rows]]), axis=0,
                              return_counts=True)
    out = []
    for (k, code), count in zip(pairs.tolist(), counts.tolist()):
        name, hex_rgb = _colour_name(code, palette)
        s = SIZES[k]
        out.append((LDRAW_PART[s], PART_NAME[s], name, hex_rgb, int(count)))
    return out


def _colour_name(code: int, palette) -> tuple[str, str]:
    from ..colour.palette import PaletteError

    try:
        name, hex_rgb, _, _ = palette.entry(int(code))
    except PaletteError:
        return f"LDraw colour {code}", "#969696"
    return name.replace("_", " "), hex_rgb


def _table(rows: list[tuple]) -> str:
    body = "".join(
        f'<tr><td><span class="sw" style="background:{hx}"></span>{_html.escape(cname)}</td>'
        f"<td>{_html.escape(name)}</td><td>{part}</td><td class=n>{count}</td></tr>"
        for part, name, cname, hx, count in rows)
    return ("<table><thead><tr><th>colour</th><th>brick</th><th>part</th><th class=n>count"
            f"</th></tr></thead><tbody>{body}</tbody></table>")


_CSS = """
body{font-family:system-ui,-apple-system,"Segoe UI",Helvetica,Arial,sans-serif;margin:0;
 color:#222;background:#fff}
section{max-width:900px;margin:0 auto;padding:24px 28px;break-inside:avoid}
section.step{break-before:page;page-break-before:always;border-top:1px solid #ddd}
h1{font-size:28px;margin:0 0 6px}h2{font-size:22px;margin:0 0 8px}
p.meta{color:#555;margin:0 0 14px}
img{max-width:100%;height:auto;display:block;margin:8px auto;break-inside:avoid}
table{border-collapse:collapse;margin:10px 0;font-size:14px}
th,td{padding:3px 10px;border-bottom:1px solid #eee;text-align:left}
.n{text-align:right}
.sw{display:inline-block;width:14px;height:14px;border:1px solid #555;margin-right:6px;
 vertical-align:-2px}
@page{margin:12mm}
@media print{section{padding:0}section.step{border:none}}
"""


def booklet_html(layout: Layout, colors=None, *, title: str = "legocp model",
                 size=(640, 480), max_step_bricks: int = MAX_STEP_BRICKS,
                 palette=None, azimuth: float = -120.0, elevation: float = 35.0,
                 supersample: int = 2) -> str:
    """The booklet of ``layout`` as one HTML string.

    Parameters
    ----------
    layout : Layout
    colors : int or (n,) int, optional
        LDraw colour code per brick (default: every brick 71, light bluish grey). With
        one colour for all bricks, the step pictures show new bricks yellow.
    title : str
    size : (width, height)
        Pixel size of the step pictures (the cover's is 1.25 times larger).
    max_step_bricks : int
        Split layers with more bricks into sub-steps.
    palette : optional
        Names and RGB of the colours (:func:`legocp.colour.palette.load_palette`
        spec; default ``'current'``).
    azimuth, elevation, supersample
        The camera and anti-aliasing of :func:`legocp.render.render_steps`.
    """
    from ..colour.colored import colour_rgb_of_codes
    from ..colour.palette import load_palette
    from ..render import render_model, render_steps

    if layout.n_bricks == 0:
        raise ValueError("no booklet for a layout without bricks")
    pal = load_palette(palette or "current")
    codes = np.broadcast_to(np.asarray(71 if colors is None else colors, np.int64),
                            (layout.n_bricks,)).copy()
    # one colour for every brick: the steps show new bricks yellow over faded grey ones
    coloured = len(np.unique(codes)) > 1
    rgb = colour_rgb_of_codes(codes)
    steps = building_steps(layout, max_step_bricks)
    w, h = (int(v) for v in size)
    cover = render_model(layout, size=(int(w * 1.25), int(h * 1.25)), azimuth=azimuth,
                         elevation=30.0, caption=False, brick_rgb=rgb,
                         supersample=supersample)
    all_rows = np.arange(layout.n_bricks)
    n_layers = len(np.unique(layout.bricks[:, 2]))
    top = int(layout.bricks[:, 2].max()) if layout.n_bricks else 0
    esc = _html.escape
    parts = [
        "<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
        '<meta name="viewport" content="width=device-width, initial-scale=1">',
        f"<title>{esc(title)}</title><style>{_CSS}</style></head><body>",
        '<section class="cover">', f"<h1>{esc(title)}</h1>",
        f'<p class="meta">{layout.n_bricks} bricks, {n_layers} layers, {len(steps)} steps. '
        "Build each step on top of the previous one; "
        + ("new bricks are shown in full colour, earlier ones faded.</p>" if coloured else
           "new bricks are shown in yellow, earlier ones in faded grey (every brick is "
           f"{esc(_colour_name(int(codes[0]), pal)[0])}).</p>"),
        f'<img alt="the finished model" src="{_png_uri(cover)}">',
        "<h2>Parts</h2>", _table(_parts_rows(layout, codes, all_rows, pal)), "</section>",
    ]
    for number, (step, img) in enumerate(zip(steps, render_steps(
            layout, [s.bricks for s in steps], size=(w, h), azimuth=azimuth,
            elevation=elevation, supersample=supersample,
            brick_rgb=rgb if coloured else None)), start=1):
        sub = f", part {step.part} of {step.parts}" if step.parts > 1 else ""
        parts += [
            f'<section class="step" id="step-{number}">',
            # layers are numbered from 0, as z in the layout, LDraw and the pictures
            f"<h2>Step {number} <small>(layer {step.layer} of 0-{top}{sub}: "
            f"{plural(len(step.bricks), 'brick')})</small></h2>",
            f'<img alt="step {number}" src="{_png_uri(img)}">',
            _table(_parts_rows(layout, codes, step.bricks, pal)), "</section>",
        ]
    parts.append("</body></html>")
    return "\n".join(parts) + "\n"


def write_booklet(path, layout: Layout, colors=None, **options) -> int:
    """Write :func:`booklet_html` to ``path`` atomically; returns the number of steps."""
    text = booklet_html(layout, colors, **options)
    atomic_write_text(path, text)
    return text.count('<section class="step"')
