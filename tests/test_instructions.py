"""The building booklet: steps, self-contained HTML, and a real browser opening it."""

from __future__ import annotations

import re

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from strategies import layout_rows

from legocp.instructions import booklet_html, building_steps, write_booklet
from legocp.instructions.order import check_steps, standing_steps
from legocp.instructions.plan import Plans
from legocp.layout import Layout
from legocp.solve import solve


def _layout() -> Layout:
    v = np.ones((8, 6, 3), bool)
    return solve(v, warm="op", windows="none", bounds=False).layout


def test_steps_cover_every_brick_once_bottom_up_and_respect_the_limit():
    lay = _layout()
    steps = building_steps(lay, max_step_bricks=2)
    bricks = np.concatenate([s.bricks for s in steps])
    assert sorted(bricks.tolist()) == list(range(lay.n_bricks))
    layers = [s.layer for s in steps]
    assert layers == sorted(layers) and all(len(s.bricks) <= 2 for s in steps)
    for s in steps:
        assert (lay.bricks[s.bricks, 2] == s.layer).all()
    with pytest.raises(ValueError):
        building_steps(lay, 0)


def test_booklet_is_self_contained_html():
    lay = _layout()
    text = booklet_html(lay, np.full(lay.n_bricks, 4), size=(160, 120), max_step_bricks=3)
    n_steps = len(building_steps(lay, 3))
    assert text.startswith("<!DOCTYPE html>") and text.count('<section class="step"') == n_steps
    # one picture (the printed cover), a plan per step, the layout once for the viewer
    assert text.count("data:image/png;base64,") == 1
    assert text.count('<svg class="plan"') == n_steps
    assert text.count('<script type="application/json" id="lcp-data">') == 1
    assert "OrbitControls" in text
    # nothing to fetch: no external URL
    assert not re.search(r'(src|href)="(https?:|//)', text)
    assert "import(" not in text
    assert "break-before:page" in text and "Red" in text


def test_every_brick_is_drawn_new_once_with_its_size_and_earlier_ones_by_reference():
    lay = _layout()
    steps = building_steps(lay, 2)
    hexes = ["#C91A09"] * lay.n_bricks
    plans = Plans(lay, [s.bricks for s in steps], hexes)
    labels = 0
    for k, s in enumerate(steps, start=1):
        svg = plans.step_svg(k)
        b = lay.bricks[s.bricks]
        sizes = sorted(f"{min(w, d)}x{max(w, d)}" for w, d in zip(b[:, 3], b[:, 4]))
        assert sorted(re.findall(r">(\d+x\d+)</text>", svg)) == sizes
        labels += len(sizes)
        earlier = [j + 1 for j, t in enumerate(steps[:k - 1]) if t.layer == s.layer]
        assert sorted(int(m) for m in re.findall(r'href="#lcp-s(\d+)"', svg)) == earlier
        assert (f'href="#lcp-L{s.layer - 1}" class="below"' in svg) == (s.layer > 0)
    assert labels == lay.n_bricks
    defs = plans.defs_svg()
    assert all(f'id="lcp-s{k}"' in defs for k in range(1, len(steps) + 1))


def test_plans_print_at_4mm_per_stud_up_to_48_studs_and_tile_wider_layers():
    lay = Layout.from_bricks((48, 30, 1), [[x, y, 0, 2, 2] for x in range(0, 48, 2)
                                            for y in range(0, 30, 2)])
    p = Plans(lay, [np.arange(lay.n_bricks)], ["#FFFFFF"] * lay.n_bricks)
    assert len(p.tiles) == 1 and p.mm >= 4.0
    wide = Layout.from_bricks((100, 50, 1), [[x, y, 0, 2, 1] for x in range(0, 100, 2)
                                              for y in range(50)])
    p = Plans(wide, [np.arange(wide.n_bricks)], ["#FFFFFF"] * wide.n_bricks)
    assert len(p.tiles) == 6 and p.mm >= 4.0
    assert all(x1 - x0 <= 48 and y1 - y0 <= 48 for x0, y0, x1, y1 in p.tiles)
    svg = p.step_svg(1)
    assert svg.count('<svg class="plan"') == 6 and svg.count('<svg class="overview"') == 6
    # every plan fits the width of A4 less 5 mm margins
    widths = [float(w) for w in re.findall(r'<svg class="plan"[^>]* width="([\d.]+)mm"', svg)]
    assert len(widths) == 6 and max(widths) <= 200.0
    # a step in one corner shows only its tile
    p = Plans(wide, [np.array([0]), np.arange(1, wide.n_bricks)], ["#FFFFFF"] * wide.n_bricks)
    assert p.step_tiles(1) == [0] and p.step_svg(1).count('<svg class="plan"') == 1


def test_booklet_size_grows_with_bricks_not_steps():
    lay = _layout()
    few = booklet_html(lay, size=(80, 60), max_step_bricks=50)
    many = booklet_html(lay, size=(80, 60), max_step_bricks=1)
    per_step = (len(many) - len(few)) / (lay.n_bricks - len(building_steps(lay, 50)))
    assert per_step < 3000


def test_step_headings_number_layers_from_0_like_every_other_output():
    import numpy as np

    from legocp.instructions.booklet import booklet_html
    from legocp.layout import Layout

    lay = Layout.from_bricks((2, 2, 2), [[0, 0, 0, 2, 2], [0, 0, 1, 2, 1], [0, 1, 1, 2, 1]])
    html = booklet_html(lay, size=(120, 90))
    assert "(layer 0 of 0-1: 1 brick)" in html and "(layer 1 of 0-1: 2 bricks)" in html


def _check_order(lay: Layout, steps) -> None:
    """Every brick once; every step within one layer; a step not marked ``hand`` puts each
    brick on the support or next to a brick placed before it that is held."""
    from legocp.graphs import component_ranks
    from legocp.instructions.order import _Held

    bricks = np.concatenate([s.bricks for s in steps])
    assert sorted(bricks.tolist()) == list(range(lay.n_bricks))
    held = _Held(lay)
    for s in steps:
        assert (lay.bricks[s.bricks, 2] == s.layer).all() and len(s.bricks)
        if not s.hand:
            assert all(held.would_hold(int(i)) for i in s.bricks)
        for i in s.bricks.tolist():
            held.place(i)
    # only parts detached from the support need a hand
    if component_ranks(lay).max() == 0:
        assert not any(s.hand for s in steps)


@settings(max_examples=40, deadline=None)
@given(rows=layout_rows(max_side=7, max_height=5), limit=st.integers(1, 6))
def test_standing_steps_place_every_brick_on_held_bricks(rows, limit):
    shape, bricks = rows
    lay = Layout.from_bricks(shape, bricks)
    if lay.n_bricks == 0:
        return
    steps = standing_steps(lay, limit)
    assert all(len(s.bricks) <= limit for s in steps)
    _check_order(lay, steps)
    check = check_steps(lay, steps)
    assert check.physics == "no step" and len(check.hanging) == len(steps)
    # after the last step every brick connected to the support is held
    assert check.failing == [] or any(s.hand for s in steps)


def test_standing_steps_of_a_solved_model_need_no_hand_and_check_with_physics():
    lay = _layout()
    steps = standing_steps(lay, 4)
    _check_order(lay, steps)
    check = check_steps(lay, steps, physics_work=10_000)
    assert check.physics == "every step" and check.failing == []
    assert all(s is True for s in check.stable)


def test_the_cover_warns_of_detached_parts_and_a_model_that_does_not_stand():
    from legocp.instructions import model_warnings

    tips = Layout.from_bricks((9, 1, 2), [[0, 0, 0, 2, 1], [1, 0, 1, 8, 1]])
    found, note = model_warnings(tips, "table")
    assert len(found) == 1 and "does not stand on the table" in found[0] and "1x8" in found[0]
    assert model_warnings(tips, "plate")[0] == []
    # a decided answer stored by legocp solve is used as it is
    assert model_warnings(tips, "table", {"support": "table", "stable": True}) == (
        [], "the finished model stands, as legocp solve found")
    apart = Layout.from_bricks((4, 2, 3), [[0, 0, 0, 2, 2], [0, 0, 2, 2, 2]])
    found, _ = model_warnings(apart)
    assert "1 detached part" in found[0] and "2x2 at x 0, y 0, layer 2" in found[0]
    html = booklet_html(apart, size=(80, 60))
    assert '<p class="warn">The model has 1 detached part' in html
    # its floating brick needs a hand: nothing ever holds it
    assert "need a hand" in html
