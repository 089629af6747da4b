"""Allowed colours per voxel (legocp.colour.masks): the search chooses a brick's colour.

Property tests on random coloured shapes: every layout the searches return under masks is
legal (legocp.layout.validate_layout with the colour rule on masks), each brick's colour
is allowed on every cell it covers and is the least-error one among those, the masks of a
label grid give exactly the label rule, and the prover's placements on masks are those
the search may use.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from strategies import random_grids, thin_walls

from legocp.colour.classes import SingleColour, colour_boundary, single_colour_rect
from legocp.colour.colored import coloured_grid, colour_layout
from legocp.colour.labels import ColourError, split_mixed_bricks
from legocp.colour.masks import (ALL, as_masks, brick_colours, brick_masks, cell_and,
                                 label_masks, tolerance_masks)
from legocp.exact.placements import enumerate_placements, single_label
from legocp.layout import Layout, LayoutError, validate_layout
from legocp.solve import solve

# colours close to each other (red, dark red, reddish brown, orange) and far ones
_RGB = np.array([(200, 0, 0), (150, 20, 20), (120, 40, 20), (230, 90, 20), (30, 90, 168),
                 (244, 244, 244)], np.uint8)


def _coloured(solid: np.ndarray, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    rgb = _RGB[rng.integers(0, len(_RGB), solid.shape)]
    rgb[~solid] = 0
    return rgb


def _random_masks(solid: np.ndarray, seed: int, bits: int = 5) -> np.ndarray:
    rng = np.random.default_rng(seed)
    m = rng.integers(1, 1 << bits, solid.shape).astype(np.uint64)
    m[rng.random(solid.shape) < 0.3] = ALL  # hidden voxels
    return m


def _check_colours(layout: Layout, masks: np.ndarray) -> None:
    bm = brick_masks(layout, masks)
    assert (bm != 0).all()


@settings(max_examples=30, deadline=None)
@given(shape=st.one_of(random_grids(), thin_walls()), seed=st.integers(0, 2**16))
def test_label_masks_give_exactly_the_label_rule(shape, seed):
    rng = np.random.default_rng(seed)
    labels = rng.integers(-1, 4, shape.shape).astype(np.int32)
    rows = enumerate_placements(shape)
    masks, bits = label_masks(labels)
    assert ((cell_and(rows, masks) != 0) == single_label(rows, labels)).all()
    assert len(enumerate_placements(shape, labels=labels)) == \
        len(enumerate_placements(shape, labels=masks))
    one = SingleColour(labels)
    two = SingleColour(masks)
    for sx, sy in ((1, 2), (2, 2), (3, 1), (2, 4)):
        assert (one.origins(sx, sy) == two.origins(sx, sy)).all()


@settings(max_examples=30, deadline=None)
@given(shape=st.one_of(random_grids(), thin_walls()), seed=st.integers(0, 2**16))
def test_prover_placements_on_masks_are_the_searchs(shape, seed):
    masks = _random_masks(shape, seed)
    rows = enumerate_placements(shape, labels=masks)
    assert (cell_and(rows, masks) != 0).all()
    one = SingleColour(masks)
    for sx, sy in ((1, 2), (2, 1), (2, 2), (1, 4), (2, 3)):
        ok = one.origins(sx, sy)
        for x, y, z in np.argwhere(ok)[:20]:
            assert single_colour_rect(masks, x, y, z, sx, sy)
        sel = rows[(rows[:, 3] == sx) & (rows[:, 4] == sy)]
        assert ok[sel[:, 0], sel[:, 1], sel[:, 2]].all()
    pairs = colour_boundary(masks, shape, np.argwhere(shape))
    assert pairs == []  # a container of the whole shape has no outside


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(shape=st.one_of(random_grids(max_side=6, max_height=4), thin_walls(6, 4)),
       seed=st.integers(0, 2**16), windows=st.sampled_from(["greedy", "exact"]))
def test_searches_under_masks_return_colour_legal_layouts(shape, seed, windows):
    masks = _random_masks(shape, seed)
    r = solve(shape, labels=masks, warm="op", windows=windows, bounds=False, physics=None,
              max_windows=6, window_time=0.05, seed=seed % 7)
    validate_layout(shape, r.layout)
    _check_colours(r.layout, masks)
    bits = np.arange(5)
    colours = brick_colours(r.layout, masks, bits)
    validate_layout(shape, r.layout, colour_masks=masks, colour_bits=bits, colours=colours)


@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(shape=random_grids(max_side=5, max_height=3), seed=st.integers(0, 2**16),
       de=st.sampled_from([0.0, 5.0, 20.0]), choice=st.sampled_from(["search", "fixed"]))
def test_tolerance_solves_keep_every_visible_voxels_error_within_de(shape, seed, de, choice):
    from legocp.colour.match import delta_e, rgb_to_lab

    rgb = _coloured(shape, seed)
    base = coloured_grid(shape, rgb, "bricks")
    wide = coloured_grid(shape, rgb, "bricks", tolerance=de, colour_choice=choice)
    r = solve(shape, labels=wide.search_colour(), warm="op",
              windows="exact", bounds=False, physics=None, max_windows=6, window_time=0.05)
    validate_layout(shape, r.layout)
    codes, stats = colour_layout(r.layout, wide)  # validates the colour rule on masks
    index = wide.palette.index_of(codes)
    vis = np.argwhere(wide.visible)
    got = delta_e(rgb_to_lab(rgb[tuple(vis.T)]),
                  rgb_to_lab(wide.palette.rgb[index[r.layout.owner[tuple(vis.T)]]]))
    best = delta_e(rgb_to_lab(rgb[tuple(vis.T)]),
                   rgb_to_lab(base.palette.rgb[base.labels[tuple(vis.T)]]))
    assert (got <= best + de + 1e-6).all()


def test_a_brick_takes_its_least_error_allowed_colour_ties_the_lowest():
    solid = np.ones((2, 1, 1), bool)
    masks = np.array([0b011, 0b111], np.uint64).reshape(2, 1, 1)
    lay = Layout.from_bricks((2, 1, 1), [[0, 0, 0, 2, 1]])
    cells = np.array([[0, 0, 0], [1, 0, 0]])
    cost = np.array([[3.0, 1.0, 0.0], [1.0, 2.0, 0.0]])  # bit 2 best but not on cell 0
    assert brick_colours(lay, masks, [10, 11, 12], cells, cost).tolist() == [11]
    tie = np.array([[1.0, 1.0, 0.0], [1.0, 1.0, 0.0]])
    assert brick_colours(lay, masks, [10, 11, 12], cells, tie).tolist() == [10]
    validate_layout(solid, lay, colour_masks=masks, colour_bits=[10, 11, 12], colours=[11])
    with pytest.raises(LayoutError, match="does not allow"):
        validate_layout(solid, lay, colour_masks=masks, colour_bits=[10, 11, 12],
                        colours=[12])
    bad = np.array([0b001, 0b010], np.uint64).reshape(2, 1, 1)
    with pytest.raises(ColourError, match="no colour in common"):
        brick_colours(lay, bad, [10, 11])
    split = split_mixed_bricks(lay, bad)
    assert split.n_bricks == 2 and (brick_masks(split, bad) != 0).all()


def test_hidden_bricks_take_the_commonest_colour_and_masks_of_labels_round_trip():
    lab = np.array([3, 3, -1, 9], np.int32).reshape(4, 1, 1)
    masks, bits = label_masks(lab)
    assert bits.tolist() == [3, 9] and masks[2, 0, 0] == ALL
    assert (as_masks(masks) == masks).all() and (as_masks(lab) == masks).all()
    lay = Layout.from_bricks((4, 1, 1), [[0, 0, 0, 1, 1], [1, 0, 0, 1, 1], [2, 0, 0, 1, 1],
                                         [3, 0, 0, 1, 1]])
    assert brick_colours(lay, masks, bits).tolist() == [3, 3, 3, 9]


def test_tolerance_masks_keep_the_matched_colour_and_at_most_64_bits():
    rng = np.random.default_rng(0)
    vis = np.ones((10, 10, 1), bool)
    lab = (np.arange(100) % 70).reshape(vis.shape).astype(np.int32)
    allowed = rng.random((100, 80)) < 0.5
    with pytest.raises(ValueError, match="64 at most"):
        tolerance_masks(lab, allowed, vis)
    lab = rng.integers(0, 30, vis.shape).astype(np.int32)
    masks, bits = tolerance_masks(lab, allowed, vis)
    assert len(bits) <= 64 and set(np.unique(lab).tolist()) <= set(bits.tolist())
    pos = np.searchsorted(bits, lab.ravel())
    assert ((masks.ravel() >> pos.astype(np.uint64)) & np.uint64(1)).all()


def test_masks_let_one_brick_cover_two_matched_colours():
    # two voxels matched to Red and to Reddish Brown (Red 11.7 away): at 15 one 1x2
    solid = np.ones((2, 1, 1), bool)
    rgb = np.array([(200, 0, 0), (120, 40, 20)], np.uint8).reshape(2, 1, 1, 3)
    plain = coloured_grid(solid, rgb, "bricks")
    wide = coloured_grid(solid, rgb, "bricks", tolerance=15.0)
    assert len(np.unique(plain.labels)) == 2 and wide.chooses
    a = solve(solid, labels=plain.search_colour(), windows="exact", bounds=False,
              physics=None, max_windows=4)
    b = solve(solid, labels=wide.search_colour(), windows="exact", bounds=False,
              physics=None, max_windows=4)
    assert a.layout.n_bricks == 2 and b.layout.n_bricks == 1
    colour_layout(b.layout, wide)


def test_cli_tolerance_solve_prove_and_verify_on_masks(tmp_path, capsys):
    # a red column beside a blue block, the column's voxels speckled red / reddish brown:
    # at tolerance 15 the column allows several colours (masks) but never blue, so the
    # prover on the masks still proves it apart, and verify re-makes the masks
    import json

    from legocp.cli import main
    from legocp.colour.grid import save_colored_npz

    v = np.zeros((5, 4, 4), bool)
    v[0:3, 0:3, :] = True
    v[3, 0, :] = True
    rgb = np.zeros(v.shape + (3,), np.uint8)
    rgb[:] = (30, 90, 168)
    rgb[3, 0, ::2] = (200, 0, 0)
    rgb[3, 0, 1::2] = (120, 40, 20)
    path = tmp_path / "col.npz"
    save_colored_npz(path, v, rgb)
    assert main(["solve", str(path), "--no-physics", "--fast", "--colour-tolerance", "15",
                 "--out", str(tmp_path / "l.json")]) == 4
    out = capsys.readouterr().out
    assert "tolerance 15" in out and "voxels -> " in out
    doc = json.loads((tmp_path / "l.json").read_text())
    assert doc["metrics"]["colour"]["tolerance"]["choice"] == "search"
    cert = tmp_path / "c.json"
    assert main(["prove", str(path), "--colour-tolerance", "15", "--out", str(cert),
                 "--quiet"]) == 4
    rec = json.loads(cert.read_text())["colour"]
    assert rec["classes"] == "masks" and rec["tolerance"] == 15.0
    assert main(["verify", str(cert)]) == 0
