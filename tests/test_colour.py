"""Colour: palettes, CIEDE2000 matching, coloured inputs, labels and the colour rule."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from legocp.colour import (ColourError, assign_brick_colors, colour_labels, load_palette,
                           match_colors, split_mixed_bricks, validate_colors, visible_voxels)
from legocp.colour.colored import coloured_grid, colour_layout, height_bands
from legocp.colour.grid import load_colored_voxels, read_vox, save_colored_npz, write_vox
from legocp.colour.palette import BRICK_COLOURS, COLOURS, PaletteError, parse_ldconfig
from legocp.layout import Layout, validate_layout
from legocp.solve import solve
from legocp.voxels import VoxelError

from strategies import hollow_shells, random_grids, thin_walls



def _shared_data() -> Path:
    """The shared data folder: the one holding ``$LEGOCP_BRICKS_DIR``, else
    ``../shared/data`` beside the repository (as experiments/common.py finds BRICKS)."""
    root = os.environ.get("LEGOCP_BRICKS_DIR")
    return (Path(root).resolve().parent if root
            else Path(__file__).resolve().parents[2] / "shared" / "data")


#: bob, the textured test mesh (a test that needs it is skipped where it is absent)
BOB = _shared_data() / "meshes_textured" / "bob" / "bob_tri.obj"


# --- palette -----------------------------------------------------------------------------

def test_default_palette_is_the_documented_brick_colours():
    p = load_palette()
    assert p.name == "bricks" and p.codes.tolist() == sorted(BRICK_COLOURS)
    assert p.rgb.dtype == np.uint8 and p.rgb.shape == (12, 3)
    assert (p.bricklink > 0).all() and (p.rebrickable >= 0).all()


def test_palette_numbers_of_well_known_colours():
    p = load_palette("current")
    # LDraw -> BrickLink: white 1, black 11, red 5, light/dark bluish grey 86/85
    assert p.bricklink_of([15, 0, 4, 71, 72]).tolist() == [1, 11, 5, 86, 85]
    # Rebrickable keeps LDraw's numbers except for colours it numbered itself
    assert p.rebrickable_of([71, 353, 326, 330]).tolist() == [71, 1050, 158, 326]
    assert len({c[0] for c in COLOURS}) == len(COLOURS)


def test_palette_files_ldconfig_and_csv(tmp_path):
    ld = tmp_path / "LDConfig.ldr"
    ld.write_text("0 !COLOUR Red CODE 4 VALUE #B40000 EDGE #333333\n"
                  "0 !COLOUR Trans_Red CODE 36 VALUE #C91A09 EDGE #880000 ALPHA 128\n"
                  "0 !COLOUR Chrome_Gold CODE 334 VALUE #DFC176 EDGE #C29127 CHROME\n"
                  "0 !COLOUR Mystery CODE 9001 VALUE #123456 EDGE #333333\n")
    p = load_palette(str(ld))
    assert p.codes.tolist() == [4, 9001]
    assert p.entry(9001) == ("Mystery", "#123456", -1, -1)
    csv = tmp_path / "p.csv"
    csv.write_text("ldraw,name,rgb,bricklink\n15,White,#FFFFFF,\n1,Blue,#0000FF,7\n")
    q = load_palette(csv)
    assert q.codes.tolist() == [15, 1] and q.bricklink.tolist() == [1, 7]
    with pytest.raises(PaletteError, match="unknown palette"):
        load_palette("no-such-palette")
    bad = tmp_path / "bad.csv"
    bad.write_text("ldraw,name,rgb\n15,White,notacolour\n")
    with pytest.raises(PaletteError, match="line 2"):
        load_palette(bad)
    with pytest.raises(PaletteError):
        parse_ldconfig("0 nothing here")


# --- matching ----------------------------------------------------------------------------

def test_match_is_exact_on_palette_colours_and_perceptual_otherwise():
    p = load_palette("current")
    idx, de = match_colors(p.rgb, p)
    assert (p.codes[idx] == p.codes).all() and np.allclose(de, 0, atol=1e-6)
    # a slightly darker red is still red, a near-black still black
    idx, _ = match_colors(np.array([[170, 5, 5], [20, 30, 40]], np.uint8), p)
    assert p.codes[idx].tolist() == [4, 0]
    # floats in [0, 1] are the same colours as bytes
    i2, _ = match_colors(np.array([[170, 5, 5], [20, 30, 40]]) / 255.0, p)
    assert (i2 == idx).all()


def test_dithering_mixes_the_two_nearest_colours_in_proportion():
    p = parse_ldconfig("0 !COLOUR Black CODE 0 VALUE #1B2A34 EDGE #808080\n"
                       "0 !COLOUR White CODE 15 VALUE #F4F4F4 EDGE #333333")
    white, black = p.rgb_of([15])[0].astype(float), p.rgb_of([0])[0].astype(float)
    cells = np.argwhere(np.ones((8, 8, 4), bool))
    grey = np.broadcast_to(((white + black) / 2).astype(np.uint8), (len(cells), 3))
    plain, _ = match_colors(grey, p)
    assert len(np.unique(plain)) == 1
    mixed, _ = match_colors(grey, p, dither=True, cells=cells)
    share = float(np.mean(p.codes[mixed] == 15))
    assert 0.2 < share < 0.8  # a mix of both, not one of them


# --- visible voxels, labels, the colour rule ---------------------------------------------

def test_visible_voxels_ignore_enclosed_cavities():
    v = np.ones((5, 5, 5), bool)
    v[2, 2, 2] = False
    vis = visible_voxels(v, table=True)
    assert vis.sum() == 5 ** 3 - 3 ** 3 and not vis[2, 1, 2]
    # by default the bottom stands on the table: its 3 x 3 middle shows nothing
    low = visible_voxels(v)
    assert low.sum() == 5 ** 3 - 3 ** 3 - 9 and not low[1:4, 1:4, 0].any()


def test_assign_validate_and_split():
    lab = np.array([0, 0, 1, 1, -1, -1], np.int32).reshape(6, 1, 1)
    mixed = Layout.from_bricks((6, 1, 1), [[0, 0, 0, 4, 1], [4, 0, 0, 2, 1]])
    with pytest.raises(ColourError, match="two colours"):
        assign_brick_colors(mixed, lab)
    fixed = split_mixed_bricks(mixed, lab)
    validate_layout(np.ones((6, 1, 1), bool), fixed)
    colors = assign_brick_colors(fixed, lab)
    validate_colors(fixed, lab, colors)
    inner = int(np.flatnonzero(fixed.bricks[:, 0] == 4)[0])  # covers no label
    assert colors[inner] in (0, 1)  # it takes a colour already in use
    assert assign_brick_colors(fixed, lab, interior=7)[inner] == 7
    with pytest.raises(ColourError, match="another colour"):
        validate_colors(fixed, lab, np.zeros(fixed.n_bricks, np.int64))


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(shape=st.one_of(random_grids(), thin_walls(), hollow_shells()), seed=st.integers(0, 3),
       classes=st.integers(1, 4), warm=st.sampled_from(["op", "random"]),
       windows=st.sampled_from(["none", "heuristic", "greedy", "exact"]))
def test_coloured_solve_is_legal_and_keeps_colours(shape, seed, classes, warm, windows):
    rng = np.random.default_rng(seed)
    index = rng.integers(0, classes, size=shape.shape).astype(np.int32)
    labels = colour_labels(shape, index)
    options = {"max_windows": 3, "window_time": 0.2} if windows == "exact" else {}
    r = solve(shape, warm=warm, windows=windows, seed=seed, labels=labels, bounds=False,
              time_limit=0.2, **options)
    # every window kind keeps the colour classes: nothing is left to split afterwards
    assert r.metrics["colour"]["split_bricks"] == 0
    validate_layout(shape, r.layout)
    colors = assign_brick_colors(r.layout, labels)
    validate_colors(r.layout, labels, colors)
    vis = visible_voxels(shape)
    assert (colors[r.layout.owner[vis]] == index[vis]).all()


def test_colour_layout_reports_error_and_interior_colour():
    solid = np.ones((4, 4, 4), bool)
    rgb = height_bands(solid)
    shape = coloured_grid(solid, rgb, "bricks")
    r = solve(solid, warm="op", windows="none", labels=shape.labels, bounds=False)
    codes, stats = colour_layout(r.layout, shape, interior_code=72)
    assert stats["colors"] >= 4 and stats["delta_e_mean"] < 1e-6
    assert set(codes.tolist()) <= set(shape.palette.codes.tolist())
    with pytest.raises(PaletteError):
        colour_layout(r.layout, shape, interior_code=9999)


# --- coloured grid files ------------------------------------------------------------------

def test_vox_round_trip_and_errors(tmp_path):
    v = np.zeros((5, 4, 3), bool)
    v[1:4, :, :2] = True
    rgb = height_bands(v)
    path = tmp_path / "m.vox"
    write_vox(path, v, rgb)
    s, c = read_vox(path)
    assert (s == v).all() and (c[v] == rgb[v]).all()
    (tmp_path / "junk.vox").write_bytes(b"not a vox file at all")
    with pytest.raises(VoxelError, match="MagicaVoxel"):
        read_vox(tmp_path / "junk.vox")
    from legocp.voxels import load_voxels

    assert (load_voxels(path) == v).all()  # the solid of a .vox is a voxel input too


def test_coloured_npz_rgb_and_ldraw_codes(tmp_path):
    v = np.ones((2, 2, 1), bool)
    rgb = np.zeros((2, 2, 1, 3), np.uint8)
    rgb[0] = (244, 244, 244)
    save_colored_npz(tmp_path / "a.npz", v, rgb)
    s, c = load_colored_voxels(tmp_path / "a.npz")
    assert (c == rgb).all()
    np.savez(tmp_path / "b.npz", voxels=v, ldraw=np.array([4, 15, 1, 0]).reshape(2, 2, 1))
    s, c = load_colored_voxels(tmp_path / "b.npz")
    assert c[0, 0, 0].tolist() == load_palette("current").rgb_of([4])[0].tolist()
    np.savez(tmp_path / "c.npz", voxels=v)
    with pytest.raises(VoxelError, match="'rgb'"):
        load_colored_voxels(tmp_path / "c.npz")


# --- meshes --------------------------------------------------------------------------------

def _two_colour_box(tmp_path, suffix=".ply") -> Path:
    import trimesh

    box = trimesh.creation.box(extents=(32.0, 16.0, 19.2))
    box.apply_translation(-box.bounds[0])
    colours = np.where(box.vertices[:, 0:1] < 16.0, [[200, 0, 0, 255]], [[20, 60, 170, 255]])
    m = trimesh.Trimesh(box.vertices, box.faces, vertex_colors=colours.astype(np.uint8),
                        process=False)
    path = tmp_path / f"box{suffix}"
    m.export(path)
    return path


@pytest.mark.parametrize("suffix", [".ply", ".glb", ".obj"])
def test_vertex_coloured_mesh_gives_each_end_its_colour(tmp_path, suffix):
    from legocp.colour.sample import mesh_colors

    path = _two_colour_box(tmp_path, suffix)
    vox, rgb, info = mesh_colors(path, 32.0 * 16 * 19.2, orient=False)
    assert vox.solid.shape[0] >= 4 and info["in_shell"] > 0.9
    left, right = rgb[0][vox.solid[0]], rgb[-1][vox.solid[-1]]
    assert (left[:, 0] > left[:, 2]).all() and (right[:, 2] > right[:, 0]).all()


@pytest.mark.skipif(not BOB.is_file(), reason="textured test mesh bob not available")
def test_textured_bob_samples_its_texture():
    from legocp.colour.colored import coloured_input

    shape = coloured_input(BOB, palette="current", volume=0.3)
    assert shape.info["in_shell"] > 0.9 and shape.info["colors_used"] >= 2
    vis = shape.visible
    assert (shape.labels[vis] >= 0).all() and (shape.labels[~vis] == -1).all()


@settings(max_examples=40, deadline=None)
@given(shape=st.one_of(random_grids(), thin_walls()), seed=st.integers(0, 5),
       classes=st.integers(2, 5))
def test_split_mixed_bricks_makes_any_layout_colour_legal(shape, seed, classes):
    # an uncoloured layout (no labels given to the search), then the repair
    lay = solve(shape, warm="op", windows="none", seed=seed, bounds=False).layout
    index = np.random.default_rng(seed).integers(0, classes, shape.shape).astype(np.int32)
    labels = colour_labels(shape, index)
    fixed = split_mixed_bricks(lay, labels)
    validate_layout(shape, fixed)
    validate_colors(fixed, labels, assign_brick_colors(fixed, labels))
    assert fixed.n_bricks >= lay.n_bricks


def test_whole_model_keeps_colours():
    # --prove-optimal (alias --warm none) ends with one CP-SAT model of the whole shape:
    # its placements are colour-legal too, so nothing is split afterwards.
    shape = np.ones((4, 4, 2), dtype=bool)
    index = np.zeros(shape.shape, dtype=np.int32)
    index[2:] = 1
    # the bottom seen too: no hidden voxel in the bottom layer's middle to bridge them
    labels = colour_labels(shape, index, visible=visible_voxels(shape, table=True))
    r = solve(shape, warm="op", windows="greedy", labels=labels, bounds=False,
              physics=None, prove_optimal=20.0)
    assert r.metrics["colour"]["split_bricks"] == 0
    assert r.solver_info["window_stats"]["proven_optimal"]
    validate_colors(r.layout, labels, assign_brick_colors(r.layout, labels))
    # no brick may span the two colours, so the halves never attach: one 2x4 brick a
    # half and layer is the optimum
    assert r.layout.n_bricks == 4


def test_texture_stays_8_bit_and_lookup_decodes_the_four_texels():
    # the texture is kept as uint8 sRGB (a 2048^2 texture decoded whole in floats peaked
    # at 0.9 GB); a lookup decodes only its four texels, in linear light, then blends
    from legocp.colour.sample import _bilinear, _image_array, _to_linear

    rng = np.random.default_rng(0)
    img = _image_array(rng.integers(0, 256, (8, 8, 3)).astype(np.uint8))
    assert img.dtype == np.uint8
    uv = rng.random((50, 2))
    whole = _to_linear(img.astype(np.float32) / 255.0)  # the old way: decode everything
    H, W, _ = img.shape
    u = np.mod(uv[:, 0], 1.0) * W - 0.5
    v = (1.0 - np.mod(uv[:, 1], 1.0)) * H - 0.5
    x0, y0 = np.floor(u).astype(int), np.floor(v).astype(int)
    fx, fy = (u - x0)[:, None], (v - y0)[:, None]
    x1, x0 = np.mod(x0 + 1, W), np.mod(x0, W)
    y1, y0 = np.clip(y0 + 1, 0, H - 1), np.clip(y0, 0, H - 1)
    ref = ((whole[y0, x0] * (1 - fx) + whole[y0, x1] * fx) * (1 - fy)
           + (whole[y1, x0] * (1 - fx) + whole[y1, x1] * fx) * fy)
    assert np.allclose(_bilinear(img, uv), ref, atol=1e-5)


# --- connected in colour; proofs that know colour --------------------------------------

def _column_beside_block(column) -> tuple[np.ndarray, object]:
    """A blue 3 x 3 x 4 block and a red one-voxel column beside it at ``column``."""
    v = np.zeros((5, 4, 4), bool)
    v[0:3, 0:3, :] = True
    v[column[0], column[1], :] = True
    rgb = np.zeros(v.shape + (3,), np.uint8)
    rgb[:] = (30, 90, 168)
    rgb[3] = (180, 0, 0)
    return v, coloured_grid(v, rgb, "bricks")


@pytest.mark.parametrize("windows", ["none", "heuristic", "greedy", "exact"])
def test_hidden_voxels_take_the_colour_that_connects(windows):
    # the column stands against the middle of a face: the block voxels behind it show no
    # face, so one red brick may cover them and the column's voxel: connected in colour
    v, shape = _column_beside_block((3, 1))
    r = solve(v, warm="op", windows=windows, labels=shape.labels, physics=None)
    assert r.metrics["components"] == 1
    colors = assign_brick_colors(r.layout, shape.labels)
    validate_colors(r.layout, shape.labels, colors)
    from legocp.prove import prove

    assert prove(v, colour=shape.labels, time_limit=10).component_bound == 1


def test_colour_forced_split_is_proven_certified_and_named():
    from legocp.certificate import certificate_document, verify_certificate
    from legocp.colour.certify import colour_record
    from legocp.prove import prove

    # the column stands against an edge: the block voxels beside it show a face of their
    # own, so they are blue, and no brick may join red to blue
    v, shape = _column_beside_block((3, 0))
    r = solve(v, warm="op", windows="exact", labels=shape.labels, physics=None,
              colour_names=shape.palette.names)
    b = r.metrics["bounds"]
    assert r.metrics["components"] == 2 and b["components"] == 2 and b["unavoidable"]
    assert "Red against Blue" in b["proven"][0]["colour_boundary"]
    assert "Red against Blue" in r.human_summary("m")
    assert prove(v, time_limit=10).component_bound == 1  # the shape alone connects
    res = prove(v, colour=shape.labels, colour_names=shape.palette.names, time_limit=10)
    assert res.component_bound == 2
    doc = certificate_document(v, res, colour=colour_record(shape))
    rep = verify_certificate(doc, v, colour=shape.labels)
    assert rep["valid"] and rep["component_lower_bound"] == 2
    assert all(p["checks"]["statement"] for p in rep["proofs"])
    assert "coloured model" in verify_certificate(doc, v)["error"]
    other = shape.labels.copy()
    other[3, 0, :] = other[2, 0, 0]  # recoloured: another model
    assert "sha256" in verify_certificate(doc, v, colour=other)["error"]
    doc.pop("colour")  # the same proofs without colour do not hold
    assert not verify_certificate(doc, v)["valid"]


def test_lonely_colour_spot_is_an_isolated_voxel():
    from legocp.certificate import certificate_document, verify_certificate
    from legocp.colour.certify import colour_record
    from legocp.prove import prove

    # a red voxel at the end of a blue row, nothing above it: every brick that may cover
    # it is red, so covers it alone, with nothing above or below
    v = np.zeros((3, 1, 2), bool)
    v[:, 0, 0] = True
    v[0:2, 0, 1] = True
    rgb = np.zeros(v.shape + (3,), np.uint8)
    rgb[:] = (30, 90, 168)
    rgb[2, 0, 0] = (180, 0, 0)
    shape = coloured_grid(v, rgb, "bricks")
    res = prove(v, colour=shape.labels, colour_names=shape.palette.names, time_limit=10)
    assert res.component_bound == 2 and [p.kind for p in res.proofs] == ["isolated-voxel"]
    assert "(2, 0, 0) Red | (1, 0, 0) Blue" in res.proofs[0].statement
    rep = verify_certificate(certificate_document(v, res, colour=colour_record(shape)), v,
                             colour=shape.labels)
    assert rep["valid"] and rep["proofs"][0]["exhaustive"] == "no-connecting-cover"


@settings(max_examples=30, deadline=None)
@given(labels=st.integers(0, 2**32 - 1), sx=st.sampled_from([1, 2, 3, 4, 6, 8]),
       sy=st.sampled_from([1, 2, 3, 4, 6, 8]), classes=st.integers(1, 3))
def test_single_colour_origins_match_a_plain_check(labels, sx, sy, classes):
    from legocp.colour.classes import SingleColour, single_colour_rect

    rng = np.random.default_rng(labels)
    lab = rng.integers(-1, classes, size=(9, 7, 2)).astype(np.int32)
    got = SingleColour(lab).origins(sx, sy)
    assert got.shape == (max(10 - sx, 0), max(8 - sy, 0), 2)
    for x, y, z in np.ndindex(got.shape):
        assert got[x, y, z] == single_colour_rect(lab, x, y, z, sx, sy)


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(shape=st.one_of(random_grids(max_side=5, max_height=3),
                       thin_walls(max_side=5, max_height=3)),
       seed=st.integers(0, 3), classes=st.integers(2, 3))
def test_colour_bound_never_exceeds_a_coloured_layout(shape, seed, classes):
    # soundness: the components the prover proves for coloured layouts are at most what
    # a coloured solve reaches, and a certificate it writes verifies
    from legocp.certificate import certificate_document, verify_certificate
    from legocp.colour.classes import labels_hash
    from legocp.prove import prove

    index = np.random.default_rng(seed).integers(0, classes, shape.shape).astype(np.int32)
    labels = colour_labels(shape, index)
    res = prove(shape, colour=labels, time_limit=10)
    r = solve(shape, warm="op", windows="exact", labels=labels, seed=seed, physics=None,
              bounds=False, max_windows=20, window_time=0.2)
    assert res.component_bound <= r.metrics["components"]
    if res.unbuildable:
        doc = certificate_document(shape, res, colour={"classes_sha256": labels_hash(labels)})
        assert verify_certificate(doc, shape, colour=labels, time_limit=10)["valid"]


# --- colour tolerance -------------------------------------------------------------------

def _speckled(seed=0, side=8):
    """A box whose visible voxels are red with a speckle of a near red."""
    rng = np.random.default_rng(seed)
    solid = np.ones((side, side, 3), bool)
    rgb = np.zeros(solid.shape + (3,), np.uint8)
    rgb[:] = (200, 0, 0)
    rgb[rng.random(solid.shape) < 0.2] = (150, 20, 20)  # 6.9 from Red, nearest Red too?
    rgb[rng.random(solid.shape) < 0.1] = (120, 40, 20)  # Reddish Brown; Red 11.7 away
    return solid, rgb


def test_tolerance_zero_is_todays_colours_and_bounds_each_voxels_error():
    from legocp.colour.match import delta_e, rgb_to_lab

    solid, rgb = _speckled()
    base = coloured_grid(solid, rgb, "bricks")
    assert (coloured_grid(solid, rgb, "bricks", tolerance=0.0).labels == base.labels).all()
    with pytest.raises(ValueError, match=">= 0"):
        coloured_grid(solid, rgb, "bricks", tolerance=-1.0)
    for de in (2.0, 5.0, 15.0):
        shape = coloured_grid(solid, rgb, "bricks", tolerance=de, colour_choice="fixed")
        vis = shape.visible
        got = delta_e(rgb_to_lab(rgb[vis]), rgb_to_lab(shape.palette.rgb[shape.labels[vis]]))
        best = delta_e(rgb_to_lab(rgb[vis]), rgb_to_lab(base.palette.rgb[base.labels[vis]]))
        assert (got <= best + de + 1e-6).all()  # no voxel's error grows by more than DE
        info = shape.info["tolerance"]
        assert info["boundary_after"] <= info["boundary_before"]
    wide = coloured_grid(solid, rgb, "bricks", tolerance=15.0, colour_choice="fixed")
    assert wide.info["tolerance"]["boundary_after"] == 0  # the speckle is gone
    assert len(np.unique(wide.labels[wide.visible])) == 1


def test_one_voxel_islands_merge_into_their_neighbours_colour():
    from legocp.colour.tolerance import _layer_neighbours, merge_regions

    vis = np.ones((5, 1, 1), bool)
    cells = np.argwhere(vis)
    lab = np.array([0, 0, 1, 0, 2])  # an island of 1 inside 0s, an island of 2 at the end
    allowed = np.ones((5, 3), bool)
    allowed[4, 0] = False  # the last voxel may not become 0
    merges = merge_regions(lab, allowed, _layer_neighbours(vis, cells))
    assert lab.tolist() == [0, 0, 0, 0, 2] and merges == 1


@pytest.mark.parametrize("windows,choice", [("greedy", "search"), ("exact", "search"),
                                            ("exact", "fixed"), ("greedy", "fixed")])
def test_coloured_solve_with_tolerance_is_legal_and_saves_bricks(windows, choice):
    solid, rgb = _speckled(1, side=10)
    plain = coloured_grid(solid, rgb, "bricks")
    wide = coloured_grid(solid, rgb, "bricks", tolerance=15.0, colour_choice=choice)
    assert wide.chooses == (choice != "fixed")
    opts = dict(warm="op", windows=windows, bounds=False, physics=None, max_windows=30,
                window_time=0.2)
    a = solve(solid, labels=plain.search_colour(), **opts)
    b = solve(solid, labels=wide.search_colour(), **opts)
    for r, shape in ((a, plain), (b, wide)):
        validate_layout(solid, r.layout)
        codes, stats = colour_layout(r.layout, shape)
        assert r.metrics["colour"]["split_bricks"] == 0
    assert b.layout.n_bricks < a.layout.n_bricks


# --- the colour science, against colour-science -------------------------------------------

def test_cie_matches_colour_science_on_random_colours_greys_and_hue_wraps():
    colour = pytest.importorskip("colour")
    from legocp.colour.cie import ciede2000, linear_to_srgb, srgb_to_lab, srgb_to_linear

    rng = np.random.default_rng(0)
    rgb = rng.integers(0, 256, (4000, 3)).astype(np.uint8)
    rgb[:40] = np.repeat(rng.integers(0, 256, (40, 1)), 3, axis=1)  # greys: a = b = 0
    ref = colour.XYZ_to_Lab(colour.sRGB_to_XYZ(rgb / 255.0))
    assert np.abs(srgb_to_lab(rgb) - ref).max() < 1e-9
    lab1, lab2 = ref[:2000], ref[2000:]
    near = lab1 + rng.normal(0, 2, lab1.shape)  # small differences, hues across 0/360
    grey = lab1 * np.array([1, 0, 0])
    for a, b in ((lab1, lab2), (lab1, near), (grey, near), (grey, grey[::-1])):
        assert np.abs(ciede2000(a, b) - colour.delta_E(a, b, method="CIE 2000")).max() < 1e-9
    v = rng.random(1000)
    assert np.abs(srgb_to_linear(v) - colour.cctf_decoding(v, function="sRGB")).max() < 1e-12
    assert np.abs(linear_to_srgb(v) - colour.cctf_encoding(v, function="sRGB")).max() < 1e-12


def test_ciede2000_of_sharma_wu_dalal_test_pairs():
    # pairs 1, 7, 13, 17 and 25 of Sharma, Wu and Dalal (2005), Table 1
    from legocp.colour.cie import ciede2000

    pairs = [((50.0, 2.6772, -79.7751), (50.0, 0.0, -82.7485), 2.0425),
             ((50.0, 0.0, 0.0), (50.0, -1.0, 2.0), 2.3669),
             ((50.0, 2.49, -0.001), (50.0, -2.49, 0.0011), 7.2195),
             ((50.0, 2.5, 0.0), (73.0, 25.0, -18.0), 27.1492),
             ((60.2574, -34.0099, 36.2677), (60.4626, -34.1751, 39.4387), 1.2644)]
    for a, b, de in pairs:
        assert abs(float(ciede2000(a, b)) - de) < 5e-5
        assert abs(float(ciede2000(b, a)) - de) < 5e-5


def test_carries_colour_reads_headers_only(tmp_path):
    from legocp.colour.detect import carries_colour

    (tmp_path / "t.png").write_bytes(b"\x89PNG")  # only its existence is checked
    (tmp_path / "m.mtl").write_text("newmtl a\nKd 0.8 0.8 0.8\nmap_Kd t.png\n")
    (tmp_path / "grey.mtl").write_text("newmtl a\nKd 0.8 0.8 0.8\n")
    tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"
    files = {"tex.obj": ("mtllib m.mtl\n" + tri, True),
             "kd.obj": ("mtllib grey.mtl\n" + tri, False),
             "plain.obj": (tri, False),
             "vc.obj": ("v 0 0 0 1 0 0\nv 1 0 0 1 0 0\nv 0 1 0 1 0 0\nf 1 2 3\n", True),
             "c.ply": ("ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\n"
                       "property uchar red\nproperty uchar green\nproperty uchar blue\n"
                       "end_header\n", True),
             "g.ply": ("ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\n"
                       "end_header\n", False),
             "c.off": ("COFF\n0 0 0\n", True), "g.off": ("OFF\n0 0 0\n", False),
             "bad.npz": ("not a zip", False)}
    for name, (text, want) in files.items():
        (tmp_path / name).write_text(text)
        assert carries_colour(tmp_path / name) == want, name
    v = np.ones((2, 2, 1), bool)
    np.savez(tmp_path / "rgb.npz", voxels=v, rgb=np.zeros((2, 2, 1, 3), np.uint8))
    np.savez(tmp_path / "solid.npz", voxels=v)
    assert carries_colour(tmp_path / "rgb.npz") and not carries_colour(tmp_path / "solid.npz")
    assert carries_colour(tmp_path / "any.vox") and not carries_colour(tmp_path / "x.stl")


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 10_000), classes=st.integers(2, 3),
       holes=st.sampled_from([0.05, 0.15, 0.3]))
def test_coloured_solve_connects_whenever_the_colour_classes_admit_it(seed, classes, holes):
    # completeness on small islands: when the exact whole-island model finds a connected
    # coloured layout, the search finds one too (boxes with random holes)
    from legocp.prove import prove
    from legocp.regions import island_labels

    rng = np.random.default_rng(seed)
    shape = rng.random((int(rng.integers(3, 7)), int(rng.integers(3, 7)),
                        int(rng.integers(2, 4)))) >= holes
    if not shape.any() or island_labels(shape)[0] != 1:
        return
    # colour patches of 2 x 2 voxels in each layer (random colours voxel by voxel seldom
    # admit a connected layout)
    coarse = rng.integers(0, classes, (4, 4, shape.shape[2]))
    index = coarse[np.arange(shape.shape[0]) // 2][:, np.arange(shape.shape[1]) // 2]
    labels = colour_labels(shape, index.astype(np.int32))
    res = prove(shape, colour=labels, time_limit=10)
    if res.component_bound > 1 or res.layout is None:
        return
    # windows, not the clock, bound the search (a time limit that does not run out
    # first); it stops once connected (improve=False)
    r = solve(shape, warm="op", windows="exact", labels=labels, seed=seed % 4, physics=None,
              bounds=False, max_windows=60, window_time=0.5, time_limit=120, improve=False)
    assert r.metrics["components"] == 1
    validate_colors(r.layout, labels, assign_brick_colors(r.layout, labels))


def test_reconnect_coloured_connects_what_the_classes_allow_and_skips_proven_splits():
    from legocp.colour.connect import reconnect_coloured
    from legocp.graphs import components

    # a 6 x 6 x 2 box with holes and 2 x 2 colour patches, connectable in colour (the
    # exact whole-island model says so), which the OP warm start leaves in pieces
    rng = np.random.default_rng(8345)
    shape = rng.random((int(rng.integers(3, 7)), int(rng.integers(3, 7)),
                        int(rng.integers(2, 4)))) >= 0.05
    coarse = rng.integers(0, 2, (4, 4, shape.shape[2]))
    index = coarse[np.arange(shape.shape[0]) // 2][:, np.arange(shape.shape[1]) // 2]
    labels = colour_labels(shape, index.astype(np.int32))
    warm = solve(shape, warm="op", windows="none", labels=labels, bounds=False,
                 physics=None).layout
    assert components(warm)[0] > 1
    lay, stats = reconnect_coloured(shape, warm, labels, seed=0)
    validate_layout(shape, lay)
    validate_colors(lay, labels, assign_brick_colors(lay, labels))
    assert components(lay)[0] == 1 and stats["reconnect"] == "windows"
    # colour forces the red column apart: no window is tried
    v, col = _column_beside_block((3, 0))
    lay = solve(v, warm="op", windows="none", labels=col.labels, bounds=False,
                physics=None).layout
    assert reconnect_coloured(v, lay, col.labels)[1] == {"reconnect": "proven",
                                                         "components_bound": 2}


def test_connecting_windows_stop_at_the_components_colour_forces():
    from legocp.colour.connect import ColourFloor
    from legocp.lns import exact_lns

    v, col = _column_beside_block((3, 0))  # colour forces 2 components
    warm = solve(v, warm="op", windows="none", labels=col.labels, bounds=False,
                 physics=None).layout
    calls = []

    def floor():
        calls.append(1)
        return ColourFloor(v, col.labels)()

    kw = dict(labels=col.labels, seed=0, max_windows=20, time_limit=1e9, improve=False,
              greedy=False)
    without = exact_lns(v, warm, **kw)
    assert without.stats["windows_tried"] > 0 and "components_floor" not in without.stats
    out = exact_lns(v, warm, component_floor=floor, **kw)
    assert out.stats["windows_tried"] == 0 and out.stats["components_floor"] == 2
    assert calls == [1]
    validate_layout(v, out.layout)
    # the solve gives its search the floor and keeps it for the reconnection step
    r = solve(v, warm="op", windows="exact", labels=col.labels, bounds=False, physics=None)
    assert r.solver_info["window_stats"]["components_floor"] == 2
    assert r.metrics["colour"]["reconnect"] == {"reconnect": "proven", "components_bound": 2}
    validate_colors(r.layout, col.labels, assign_brick_colors(r.layout, col.labels))
    # a connected coloured solve never computes it
    v2, col2 = _column_beside_block((3, 1))
    r2 = solve(v2, warm="op", windows="exact", labels=col2.labels, bounds=False,
               physics=None)
    assert r2.metrics["components"] == 1
    assert "components_floor" not in r2.solver_info["window_stats"]
