"""A building booklet: one self-contained HTML file a builder can follow, on screen or paper.

The booklet is one ``.html`` file that needs nothing else (no server, no network): it opens
from disk in any current browser and prints. It holds

* a cover: the title, warnings (detached parts, a model or steps that do not stand), an
  interactive 3D viewer (:mod:`legocp.instructions.viewer`: rotate, zoom, a step slider,
  previous/next, the later steps' bricks as a ghost, click a brick for its part, colour
  and position), for print a picture of the finished model, and the parts list by colour;
* one ``<section class="step">`` per building step: the parts of the step as callouts (a
  picture of each part in its colour and the count) and a top-down plan of the step's
  layer on the stud grid (:mod:`legocp.instructions.plan`), which is what prints;
* at the end the parts list by colour again.

The layout is embedded once, as JSON for the viewer; the plans are SVG text sharing every
brick outline by reference, so the file grows with the bricks, not with steps x pictures.
Steps follow the layers from the bottom up (:mod:`legocp.instructions.order`).

Examples
--------
>>> from legocp.layout import Layout
>>> lay = Layout.from_bricks((4, 2, 2), [[0, 0, 0, 4, 2], [0, 0, 1, 2, 2], [2, 0, 1, 2, 2]])
>>> [s.bricks.tolist() for s in building_steps(lay, max_step_bricks=1)]
[[0], [1], [2]]
>>> html = booklet_html(lay, [4, 15, 15], size=(200, 150))
>>> html.count('<section class="step"'), html.count('<svg class="plan"')
(2, 2)
"""

from __future__ import annotations

import base64
import html as _html
import io
from pathlib import Path

import numpy as np

from ..bricks import LDRAW_PART, PART_NAME, SIZES
from ..jsonio import dumps
from ..layout import Layout, atomic_write_text
from ..text import plural
from .order import (MAX_STEP_BRICKS, Step, StepCheck, building_steps, check_steps, held_from,
                    standing_steps)
from .plan import PLAN_CSS, Plans

__all__ = ["booklet_html", "write_booklet", "model_warnings"]

_HERE = Path(__file__).resolve().parent


def _png_uri(img: np.ndarray) -> str:
    from PIL import Image  # Pillow comes with matplotlib

    buf = io.BytesIO()
    Image.fromarray(np.ascontiguousarray(img, dtype=np.uint8)).save(buf, format="PNG",
                                                                    compress_level=3)
    return "data:image/png;base64," + base64.b64encode(buf.getvalue()).decode("ascii")


def _size_keys(b: np.ndarray) -> np.ndarray:
    short, long_ = np.minimum(b[:, 3], b[:, 4]), np.maximum(b[:, 3], b[:, 4])
    index = {s: i for i, s in enumerate(SIZES)}
    return np.array([index[(int(a), int(c))] for a, c in zip(short, long_)], dtype=np.int64)


class _Colours:
    """Name and '#RRGGBB' of LDraw codes, looked up once each."""

    def __init__(self, palette):
        self.palette = palette
        self.cache: dict[int, tuple[str, str]] = {}

    def __call__(self, code: int) -> tuple[str, str]:
        code = int(code)
        if code not in self.cache:
            from ..colour.palette import PaletteError

            try:
                name, hex_rgb, _, _ = self.palette.entry(code)
                self.cache[code] = (name.replace("_", " "), hex_rgb)
            except PaletteError:
                self.cache[code] = (f"LDraw colour {code}", "#969696")
        return self.cache[code]


def _parts(keys: np.ndarray, codes: np.ndarray, rows) -> list[tuple[int, int, int]]:
    """``(colour code, size index, count)`` of bricks ``rows``, by colour then size."""
    pairs, counts = np.unique(np.column_stack([codes[rows], keys[rows]]), axis=0,
                              return_counts=True)
    return [(int(c), int(k), int(n)) for (c, k), n in zip(pairs.tolist(), counts.tolist())]


def _icon(k: int, hex_rgb: str) -> str:
    s, l = SIZES[k]
    return f'<svg class="i{s}x{l}"><use href="#lcp-p{s}x{l}" fill="{hex_rgb}"/></svg>'


def _icon_defs() -> str:
    """The part pictures (a brick from above with its studs, filled by the ``<use>``)."""
    out = ['<svg class="lcp-defs" width="0" height="0" aria-hidden="true" '
           'style="position:absolute"><defs>']
    for s, l in SIZES:
        dots = "".join(f'<circle cx="{a + .5}" cy="{b + .5}" r=".3"/>'
                       for a in range(l) for b in range(s))
        out.append(f'<symbol id="lcp-p{s}x{l}" viewBox="-.1 -.1 {l + .2} {s + .2}">'
                   f'<rect width="{l}" height="{s}" rx=".06" stroke="#0008" '
                   f'stroke-width=".08"/><g stroke="#0006" stroke-width=".05">{dots}</g>'
                   "</symbol>")
    out.append("</defs></svg>")
    return "".join(out)


def _icon_css(mm: float = 3.2) -> str:
    return "".join(f".i{s}x{l}{{width:{(l + .2) * mm:.1f}mm;height:{(s + .2) * mm:.1f}mm;"
                   "display:block}" for s, l in SIZES)


def _callout(parts, colour_of, names: bool) -> str:
    items = []
    for code, k, count in parts:
        name, hx = colour_of(code)
        s, l = SIZES[k]
        label = f"<br><small>{_html.escape(name)}</small>" if names else ""
        items.append(f'<figure>{_icon(k, hx)}<figcaption><b>{count}x</b> {s}x{l}{label}'
                     "</figcaption></figure>")
    return f'<div class="callout">{"".join(items)}</div>'


def _parts_list(parts, colour_of) -> str:
    """The parts list grouped by colour: a heading line per colour, then its sizes."""
    by_colour: dict[int, list[tuple[int, int]]] = {}
    for code, k, count in parts:
        by_colour.setdefault(code, []).append((k, count))
    rows = []
    for code, items in sorted(by_colour.items(), key=lambda kv: -sum(c for _, c in kv[1])):
        name, hx = colour_of(code)
        total = sum(c for _, c in items)
        rows.append(f'<tr class="colour"><th colspan="4"><span class="sw" '
                    f'style="background:{hx}"></span>{_html.escape(name)} <small>(LDraw '
                    f"{code}, {plural(total, 'brick')})</small></th></tr>")
        for k, count in items:
            s = SIZES[k]
            rows.append(f"<tr><td>{_icon(k, hx)}</td><td>{PART_NAME[s]}</td>"
                        f"<td>{LDRAW_PART[s]}</td><td class=n>{count}</td></tr>")
    return ('<table class="parts"><thead><tr><th></th><th>brick</th><th>part</th>'
            f'<th class=n>count</th></tr></thead><tbody>{"".join(rows)}</tbody></table>')


_CSS = """
*{box-sizing:border-box}
body{font-family:system-ui,-apple-system,"Segoe UI",Helvetica,Arial,sans-serif;margin:0;
 color:#222;background:#fff}
section{max-width:820px;margin:0 auto;padding:20px 24px;break-inside:avoid}
section.step{break-before:page;page-break-before:always;border-top:1px solid #ddd;
 content-visibility:auto;contain-intrinsic-size:auto 900px}
section.end{break-before:page}
h1{font-size:28px;margin:0 0 6px}h2{font-size:21px;margin:0 0 6px}
h2 small{font-weight:normal;color:#555;font-size:15px}
p.meta{color:#555;margin:0 0 12px}
.warn{border-left:5px solid #d33;background:#fff3f3;padding:6px 10px;margin:8px 0}
.hand{border-left:5px solid #e90;background:#fff8e8;padding:4px 10px;margin:6px 0}
img.cover{max-width:100%;height:auto;display:none;margin:8px auto}
table{border-collapse:collapse;margin:8px 0;font-size:14px}
th,td{padding:2px 10px;border-bottom:1px solid #eee;text-align:left;vertical-align:middle}
tr.colour th{padding-top:10px;border-bottom:1px solid #bbb}
.n{text-align:right}
.sw{display:inline-block;width:14px;height:14px;border:1px solid #555;margin-right:6px;
 vertical-align:-2px}
.row{display:flex;gap:12px;align-items:flex-start}
.callout{flex:1;display:flex;flex-wrap:wrap;align-content:flex-start;gap:6px 14px;
 margin:6px 0 4px;padding:6px 8px;border:1px solid #cfd6df;border-radius:6px;
 background:#f7f9fb}
img.shot{width:300px;height:206px;border:1px solid #dde;border-radius:6px;margin-top:6px}
img.shot:not([src]){visibility:hidden}
.callout figure{margin:0;display:flex;align-items:center;gap:6px;font-size:13px}
.callout small{color:#555}
button.in3d{float:right;font-size:12px}
#lcp-viewer{margin:10px 0}
#lcp-canvas{width:100%;height:460px;display:block;border:1px solid #ccd;border-radius:6px;
 background:#f3f4f6;touch-action:none}
.controls{display:flex;flex-wrap:wrap;align-items:center;gap:6px 10px;margin:6px 0;
 font-size:14px}
#lcp-slider{flex:1 1 240px}
#lcp-info{font-size:14px;min-height:1.4em;color:#333}
@page{size:A4;margin:6mm 5mm}
@media screen and (min-width:1500px){
 body{padding-right:46vw}
 #lcp-viewer{position:fixed;right:0;top:0;width:45vw;height:100vh;margin:0;padding:10px;
  background:#fff;border-left:1px solid #ddd;display:flex;flex-direction:column}
 #lcp-canvas{flex:1;height:auto}
}
@media print{
 section{padding:0;max-width:none}section.step{border:none}
 #lcp-viewer,button.in3d{display:none}
 img.cover{display:block;max-height:150mm;width:auto}
 img.shot{width:50mm;height:auto}img.shot:not([src]){display:none}
 .callout{background:none}
}
"""


def booklet_html(layout: Layout, colors=None, *, title: str = "legocp model",
                 size=(640, 480), max_step_bricks: int = MAX_STEP_BRICKS,
                 palette=None, azimuth: float = -120.0, elevation: float = 30.0,
                 supersample: int = 2, steps: list[Step] | None = None,
                 support: str = "table", check: bool = True, physics_work: int = 0,
                 known_physics: dict | None = None,
                 warnings: list[str] | None = None) -> str:
    """The booklet of ``layout`` as one HTML string.

    Parameters
    ----------
    layout : Layout
    colors : int or (n,) int, optional
        LDraw colour code per brick (default: every brick 71, light bluish grey).
    title : str
    size : (width, height)
        Pixel size of the printed picture of the finished model (the only picture).
    max_step_bricks : int
        Split layers with more bricks into steps (when ``steps`` is not given).
    palette : optional
        Names and RGB of the colours (:func:`legocp.colour.palette.load_palette`
        spec; default ``'current'``).
    azimuth, elevation, supersample
        The camera and anti-aliasing of the printed picture
        (:func:`legocp.render.render_model`).
    steps : list of Step, optional
        The building steps (default: :func:`legocp.instructions.order.standing_steps`).
    support : str
        What the model stands on for the checks: ``"table"`` or ``"plate"``.
    check : bool
        Check the finished model (detached parts, :func:`legocp.physics.analyze`) and
        every step (:func:`legocp.instructions.order.check_steps`); the cover warns and
        the failing steps say so.
    physics_work : int
        Also analyse partial models with :mod:`legocp.physics`, up to this many bricks
        in all (:data:`legocp.instructions.order.PHYSICS_WORK`).
    known_physics : dict, optional
        The layout file's ``metrics.physics``: the finished model's stability, if decided
        for ``support``, is taken from it (see :func:`model_warnings`).
    warnings : list of str, optional
        More lines for the cover (HTML-escaped).
    """
    from ..colour.palette import load_palette
    from ..render import render_model

    if layout.n_bricks == 0:
        raise ValueError("no booklet for a layout without bricks")
    colour_of = _Colours(load_palette(palette or "current"))
    codes = np.broadcast_to(np.asarray(71 if colors is None else colors, np.int64),
                            (layout.n_bricks,)).copy()
    if steps is None:
        steps = standing_steps(layout, max_step_bricks)
    warnings = list(warnings or [])
    checked = None
    if check:
        found, model_note = model_warnings(layout, support, known_physics)
        warnings += found
        checked = check_steps(layout, steps, support, physics_work)
    until = held_from(layout, steps)
    b = np.asarray(layout.bricks, np.int64)
    keys = _size_keys(b)
    hex_of = {int(c): colour_of(c)[1] for c in np.unique(codes).tolist()}
    brick_hex = [hex_of[c] for c in codes.tolist()]
    rgb = np.array([[int(h[i:i + 2], 16) for i in (1, 3, 5)] for h in brick_hex], np.uint8)
    w, h = (int(v) for v in size)
    cover = render_model(layout, size=(w, h), azimuth=azimuth, elevation=elevation,
                         caption=False, brick_rgb=rgb, supersample=supersample)
    plans = Plans(layout, [s.bricks for s in steps], brick_hex)
    n_layers = len(np.unique(b[:, 2]))
    top = int(b[:, 2].max())
    esc = _html.escape
    all_parts = _parts_list(_parts(keys, codes, np.arange(layout.n_bricks)), colour_of)
    hands = [k for k, s in enumerate(steps, start=1) if s.hand]
    out = [
        "<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
        '<meta name="viewport" content="width=device-width, initial-scale=1">',
        f"<title>{esc(title)}</title><style>{_CSS}{PLAN_CSS}{_icon_css()}</style></head><body>",
        _icon_defs(), plans.defs_svg(),
        '<section class="cover">', f"<h1>{esc(title)}</h1>",
        f'<p class="meta">{plural(layout.n_bricks, "brick")}, {plural(n_layers, "layer")}, '
        f'{plural(len(steps), "step")}. Build each step on top of the previous one. The plan '
        "of a step shows its layer from above (x to the right, y up, a stud number every 5): "
        "the layer below faded, the layer's earlier bricks grey, the step's new bricks in "
        "their colour, outlined, with their size.</p>",
    ]
    for line in warnings:
        out.append(f'<p class="warn">{esc(line)}</p>')
    if hands:
        out.append(f'<p class="hand">{_listed(hands, "step")} need a hand to hold bricks '
                   "until later bricks lock them from above (each says until when).</p>")
    if checked is not None:
        out.append(f'<p class="meta">{_check_line(checked, support, model_note)}</p>')
    out += [
        '<div id="lcp-viewer"><canvas id="lcp-canvas" aria-label="3D view of the model">'
        "</canvas>",
        '<div class="controls"><button id="lcp-prev" type="button">&#9664; previous</button>'
        f'<input id="lcp-slider" type="range" min="1" max="{len(steps)}" '
        f'value="{len(steps)}" aria-label="step">'
        '<button id="lcp-next" type="button">next &#9654;</button>'
        '<span id="lcp-label"></span></div>',
        '<div class="controls"><label><input id="lcp-above" type="checkbox"> show the '
        'later steps as a ghost</label><label><input id="lcp-follow" type="checkbox" '
        "checked> frame the step</label><span>drag: rotate, wheel: zoom, right-drag: pan, "
        "&larr;/&rarr;: step</span></div>",
        '<div id="lcp-info">Click a brick to see its part, colour and position.</div>'
        "</div>",
        f'<img class="cover" alt="the finished model" src="{_png_uri(cover)}">',
        "<h2>Parts</h2>", all_parts, "</section>",
    ]
    for number, step in enumerate(steps, start=1):
        sub = f", part {step.part} of {step.parts}" if step.parts > 1 else ""
        tiles = plans.step_tiles(number)
        where = ""
        if len(plans.tiles) > 1:
            where = "; tile " + ", ".join(plans.tile_name(t) for t in tiles)
        out += [
            f'<section class="step" id="step-{number}" data-step="{number}">',
            f'<button class="in3d" type="button" data-step="{number}">show in 3D</button>',
            # layers are numbered from 0, as z in the layout, LDraw and the viewer
            f"<h2>Step {number} <small>(layer {step.layer} of 0-{top}{sub}{where}: "
            f"{plural(len(step.bricks), 'brick')})</small></h2>",
            '<div class="row">',
            _callout(_parts(keys, codes, step.bricks), colour_of, len(hex_of) > 1),
            f'<img class="shot" data-step="{number}" alt="3D view of step {number}"></div>',
        ]
        if step.below:
            out.append('<p class="hand">Press these bricks on from below: they hang under '
                       "the layer above.</p>")
        if step.hand and until[number - 1]:
            out.append('<p class="hand">Hold these bricks: they hang until step '
                       f"{until[number - 1]} locks them from above.</p>")
        elif step.hand:
            out.append('<p class="hand">Nothing holds these bricks (a part detached from '
                       "the model): glue them on or keep them aside.</p>")
        elif checked is not None and checked.stable[number - 1] is False:
            out.append('<p class="hand">The model does not stand by itself after this '
                       "step (legocp.physics): hold it until the next steps brace it.</p>")
        out += [plans.step_svg(number), "</section>"]
    out += ['<section class="end"><h2>Parts list</h2>', all_parts, "</section>",
            _viewer_data(layout, codes, steps, colour_of),
            f"<script>{(_HERE / 'vendor' / 'three.min.js').read_text()}</script>",
            f"<script>{(_HERE / 'viewer.js').read_text()}</script>",
            "</body></html>"]
    return "\n".join(out) + "\n"


def _listed(items, noun: str, most: int = 30) -> str:
    shown = ", ".join(str(k) for k in items[:most]) + (" ..." if len(items) > most else "")
    return f"{plural(len(items), noun)} ({shown})"


def _brick_names(layout: Layout, rows, most: int = 8) -> str:
    b = layout.bricks
    names = [f"{min(b[i, 3], b[i, 4])}x{max(b[i, 3], b[i, 4])} at x {b[i, 0]}, y {b[i, 1]}, "
             f"layer {b[i, 2]}" for i in list(rows)[:most]]
    return "; ".join(names) + ("; ..." if len(rows) > most else "")


#: Largest model whose stability the booklet analyses itself (a bound on work: 0.6-1.5 CPU
#: s at 2,000 bricks, but 2.5 to 19 at 13,800, BRICKS bamboo pen and armadillo high, which
#: would break a booklet's time); larger ones use the layout file's stored answer.
MODEL_CHECK_BRICKS = 5_000


def model_warnings(layout: Layout, support: str = "table",
                   known: dict | None = None) -> tuple[list[str], str]:
    """Cover warnings for the finished model, and what was checked.

    Detached parts, with the bricks named; when the model is one piece, whether it stands
    on ``support``: the answer ``known`` (a layout file's ``metrics.physics``, as
    ``legocp solve`` stores it) when it is decided for that support, else
    :func:`legocp.physics.analyze` up to :data:`MODEL_CHECK_BRICKS` bricks.
    """
    from ..graphs import component_ranks

    ranks = component_ranks(layout)
    if ranks.max() > 0:
        detached = np.flatnonzero(ranks > 0)
        return [f"The model has {plural(int(ranks.max()), 'detached part')} "
                f"({plural(len(detached), 'brick')} not attached to the main part: "
                f"{_brick_names(layout, detached)}). Glue or support them."], \
            "the finished model has detached parts, so its balance was not analysed"
    if known and known.get("support") == support and isinstance(known.get("stable"), bool):
        if known["stable"]:
            return [], "the finished model stands, as legocp solve found"
        return [f"The finished model does not stand on the {support} by itself (legocp "
                f"solve found {plural(int(known.get('failing_bricks') or 0), 'brick')} out "
                "of balance or overloaded; legocp analyze names them)."], \
            "the finished model's balance as legocp solve found it"
    if layout.n_bricks > MODEL_CHECK_BRICKS:
        return [], (f"the finished model's balance not analysed, it has more than "
                    f"{MODEL_CHECK_BRICKS:,} bricks (legocp analyze does it)")
    from ..physics import analyze

    report = analyze(layout, support=support)
    done = "the finished model analysed with legocp.physics"
    if report.stable is False:
        return [f"The finished model does not stand on the {support} by itself "
                f"(legocp.physics: {plural(len(report.failing_bricks), 'brick')} out of "
                f"balance or overloaded: {_brick_names(layout, report.failing_bricks)})."], done
    if report.stable is None:
        return ["Whether the finished model stands could not be decided (legocp.physics)."], done
    return [], done


def _check_line(c: StepCheck, support: str, model: str) -> str:
    what = ("every step for bricks hanging with nothing held under them; " + model
            + ("" if c.physics == "no step" else
               f"; the model after {c.physics} analysed with legocp.physics")
            + f"; standing on a {support}")
    if c.failing:
        head = f"{_listed(c.failing, 'step')} do not stand by themselves"
    elif c.physics == "every step":
        head = "Every step stands"
    else:
        head = "No step leaves a brick hanging"
    return f"{head}. Checked: {what}."


def _viewer_data(layout: Layout, codes: np.ndarray, steps: list[Step], colour_of) -> str:
    """The layout for the viewer, once: bricks in building order, colour indices, step
    ends, layers, LDraw parts by size."""
    order = np.concatenate([s.bricks for s in steps])
    used, idx = np.unique(codes[order], return_inverse=True)
    data = {
        "b": np.asarray(layout.bricks, np.int64)[order].ravel().tolist(),
        "c": idx.tolist(),
        "pal": [[colour_of(c)[1], colour_of(c)[0], int(c)] for c in used.tolist()],
        "ends": np.cumsum([len(s.bricks) for s in steps]).tolist(),
        "layers": [s.layer for s in steps],
        "parts": {f"{s}x{l}": LDRAW_PART[(s, l)] for s, l in SIZES},
    }
    text = dumps(data).replace("</", "<\\/")  # strict JSON, for JSON.parse
    return f'<script type="application/json" id="lcp-data">{text}</script>'


def write_booklet(path, layout: Layout, colors=None, **options) -> int:
    """Write :func:`booklet_html` to ``path`` atomically; returns the number of steps."""
    text = booklet_html(layout, colors, **options)
    atomic_write_text(path, text)
    return text.count('<section class="step"')
