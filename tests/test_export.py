"""LDraw export and import, parts lists, and the export command line."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from legocp.bricks import FOOTPRINTS, LDRAW_PART, SIZES, canonical
from legocp.cli import main
from legocp.export import (ExportInputError, brick_colors, component_ranks, ldraw_text,
                           load_checked_layout, parts_list, read_ldraw, write_ldraw,
                           write_outputs, write_parts_list)
from legocp.export.ldraw import (AXIS_MAP, MAIN_COLOR, ROT_ALONG_Y, ROT_IDENTITY,
                                 SECONDARY_COLORS, LDrawError, brick_placements,
                                 read_ldraw_text)
from legocp.layout import Layout, layout_document, validate_layout, write_layout


def _sorted(layout: Layout) -> np.ndarray:
    b = layout.bricks
    return b[np.lexsort((b[:, 0], b[:, 1], b[:, 2]))]


def _tower() -> Layout:
    """Three layers on a 4 x 4 grid, both orientations, one detached 1x1."""
    return Layout.from_bricks((4, 4, 3), [
        [0, 0, 0, 4, 2], [0, 2, 0, 2, 2], [3, 3, 0, 1, 1],
        [1, 0, 1, 2, 3], [0, 0, 1, 1, 4],
        [0, 0, 2, 2, 4],
    ])


# ---------------------------------------------------------------------------------------
# Coordinates


def test_axis_map_and_rotations_are_proper_rotations():
    for m in (AXIS_MAP, ROT_IDENTITY, ROT_ALONG_Y):
        assert np.array_equal(m @ m.T, np.eye(3))
        assert round(np.linalg.det(m)) == 1
    # voxel +z (up) is LDraw -Y (up); voxel x, y are LDraw X, Z
    assert AXIS_MAP @ [0, 0, 1] == pytest.approx([0, -1, 0])
    assert AXIS_MAP @ [1, 0, 0] == pytest.approx([1, 0, 0])
    assert AXIS_MAP @ [0, 1, 0] == pytest.approx([0, 0, 1])
    # the quarter turn takes the part's long side (local X) to world Z
    assert ROT_ALONG_Y @ [1, 0, 0] == pytest.approx([0, 0, 1])


@pytest.mark.parametrize("sx,sy", FOOTPRINTS)
def test_every_part_and_orientation_lands_on_its_voxels(sx, sy):
    x, y, z = 3, 5, 2
    lay = Layout.from_bricks((12, 14, 4), [[x, y, z, sx, sy]])
    pos, rot, parts = brick_placements(lay.bricks)
    # Known values.
    assert parts == [LDRAW_PART[canonical(sx, sy)]]
    assert pos[0].tolist() == [20 * x + 10 * sx, -24 * (z + 1), 20 * y + 10 * sy]
    expected_rot = ROT_ALONG_Y if sy > sx else ROT_IDENTITY
    assert np.array_equal(rot[0], expected_rot)
    # Geometry: the part's box (long side along local X, top face at local Y = 0, bottom
    # at 24) placed by (rot, pos) is exactly the brick's voxel box mapped by AXIS_MAP.
    short, long_ = canonical(sx, sy)
    local = np.array([[ix * 10 * long_, iy, iz * 10 * short]
                      for ix in (-1, 1) for iy in (0, 24) for iz in (-1, 1)])
    world = local @ rot[0].T + pos[0]
    corners = np.array([[cx, cy, cz] for cx in (x, x + sx) for cy in (y, y + sy)
                        for cz in (z, z + 1)])
    mapped = (corners * [20, 20, 24]) @ AXIS_MAP.T
    assert sorted(map(tuple, world.tolist())) == sorted(map(tuple, mapped.tolist()))
    # The written line says the same.
    line = [ln for ln in ldraw_text(lay).splitlines() if ln.startswith("1 ")][0].split()
    assert line[0] == "1" and line[1] == str(MAIN_COLOR)
    assert [int(v) for v in line[2:5]] == pos[0].tolist()
    assert [int(v) for v in line[5:14]] == expected_rot.ravel().tolist()
    assert line[14] == f"{LDRAW_PART[canonical(sx, sy)]}.dat"


def test_known_line_of_a_2x4_along_y():
    lay = Layout.from_bricks((4, 8, 1), [[1, 2, 0, 2, 4]])
    line = [ln for ln in ldraw_text(lay, 4).splitlines() if ln.startswith("1 ")]
    assert line == ["1 4 40 -24 80 0 0 -1 0 1 0 1 0 0 3001.dat"]


# ---------------------------------------------------------------------------------------
# The file


def test_header_steps_and_line_endings():
    text = ldraw_text(_tower(), name="tower.ldr")
    lines = text.split("\r\n")
    assert lines[-1] == "" and "\n" not in text.replace("\r\n", "")
    assert lines[0].startswith("0 ") and "Name:" not in lines[0]
    assert "0 Name: tower.ldr" in lines
    assert any(ln.startswith("0 Author: ") for ln in lines)
    assert "0 !LDRAW_ORG Unofficial_Model" in lines
    assert lines.count("0 STEP") == 3
    # bottom up: every brick line of a step has the Y of that layer
    ys, layer = [], 0
    for ln in lines:
        if ln == "0 STEP":
            layer += 1
        elif ln.startswith("1 "):
            ys.append((layer, int(ln.split()[3])))
    assert all(y == -24 * (layer + 1) for layer, y in ys)


def test_mpd_wraps_the_model(tmp_path):
    path = tmp_path / "tower.mpd"
    write_ldraw(path, _tower())
    lines = path.read_text().splitlines()
    assert lines[0] == "0 FILE tower.ldr" and lines[-1] == "0 NOFILE"
    assert "0 Name: tower.ldr" in lines


def test_empty_layers_get_no_step():
    lay = Layout.from_bricks((2, 2, 5), [[0, 0, 0, 1, 1], [0, 0, 3, 2, 2]])
    assert ldraw_text(lay).count("0 STEP") == 2


def test_write_refuses_other_suffixes(tmp_path):
    with pytest.raises(LDrawError, match=".ldr or .mpd"):
        write_ldraw(tmp_path / "x.txt", _tower())


def test_component_colours():
    lay = _tower()
    ranks = component_ranks(lay)
    assert ranks.tolist() == [0, 0, 1, 0, 0, 0]  # the 1x1 at (3, 3, 0) is detached
    assert brick_colors(lay, color_components=True).tolist() == \
        [MAIN_COLOR] * 2 + [SECONDARY_COLORS[0]] + [MAIN_COLOR] * 3
    assert set(brick_colors(lay, 15).tolist()) == {15}
    assert brick_colors(lay, 15, color_components=True)[0] == 15
    # several secondary components get distinct colours, largest first
    many = Layout.from_bricks((9, 1, 2), [[0, 0, 0, 2, 1], [0, 0, 1, 2, 1], [3, 0, 0, 1, 1],
                                           [5, 0, 0, 1, 1], [7, 0, 0, 2, 1]])
    cols = brick_colors(many, color_components=True)
    assert cols[0] == cols[1] == MAIN_COLOR
    assert len(set(cols[2:].tolist())) == 3 and MAIN_COLOR not in cols[2:]
    assert cols[4] == SECONDARY_COLORS[0]  # the 2x1 is the larger secondary component
    with pytest.raises(ValueError):
        brick_colors(lay, -1)


# ---------------------------------------------------------------------------------------
# Reading back


@pytest.mark.parametrize("suffix", [".ldr", ".mpd"])
def test_round_trip_is_exact(tmp_path, suffix):
    lay = _tower()
    path = tmp_path / f"m{suffix}"
    write_ldraw(path, lay, color_components=True)
    back = read_ldraw(path)
    assert back.shape == lay.shape
    assert np.array_equal(back.bricks, _sorted(lay))
    validate_layout(lay.voxels(), back)


def test_reader_without_grid_comment_shifts_to_origin():
    text = "\n".join(ln for ln in ldraw_text(_tower()).splitlines() if "legocp grid" not in ln)
    lay = read_ldraw_text(text)
    assert lay.shape == (4, 4, 3)
    assert np.array_equal(lay.bricks, _sorted(_tower()))
    moved = "1 4 140 -96 60 1 0 0 0 1 0 0 0 1 3003.dat\n"  # a 2x2 at (6, 2, 3)
    assert read_ldraw_text(moved).bricks.tolist() == [[0, 0, 0, 2, 2]]
    assert read_ldraw_text(moved, shape=(8, 8, 4)).bricks.tolist() == [[6, 2, 3, 2, 2]]


def test_reader_accepts_other_tools_spelling():
    # float fields, upper-case part names with a folder, a half turn, LF endings,
    # a submodel of an .mpd placed one layer up and one stud over
    text = "\n".join([
        "0 FILE main.ldr", "0 Main", "0 // legocp grid 8 8 3",
        "1 71 40.000 -24.000 20.000 -1 0 0 0 1 0 0 0 -1 PARTS\\3001.DAT",
        "1 71 20 -24 0 1 0 0 0 1 0 0 0 1 sub.ldr", "0 NOFILE",
        "0 FILE sub.ldr", "0 Sub",
        "1 4 10 -24 50 0 0 1 0 1 0 -1 0 0 3622.dat", "0 NOFILE",
    ])
    lay = read_ldraw_text(text)
    assert lay.shape == (8, 8, 3)
    assert lay.bricks.tolist() == [[0, 0, 0, 4, 2], [1, 1, 1, 1, 3]]


@pytest.mark.parametrize("line,message", [
    ("1 71 40 -24 20 1 0 0 0 1 0 0 0 1 3039.dat", "not one of the 11"),
    ("1 71 45 -24 20 1 0 0 0 1 0 0 0 1 3001.dat", "not on the stud grid"),
    ("1 71 40 -30 20 1 0 0 0 1 0 0 0 1 3001.dat", "not on the stud grid"),
    ("1 71 40 -24 20 1 0 0 0 -1 0 0 0 -1 3001.dat", "not upright"),
    ("1 71 40 -24 20 0.7071 0 0.7071 0 1 0 -0.7071 0 0.7071 3001.dat", "not upright"),
    ("1 71 40 -24 20 1 0 0 0 1 0 3001.dat", "15 fields"),
    ("1 71 40 -24 x 1 0 0 0 1 0 0 0 1 3001.dat", "non-numeric"),
    ("0 just a comment", "no brick"),
])
def test_reader_errors(line, message):
    with pytest.raises(LDrawError, match=message):
        read_ldraw_text(line + "\n")


def test_reader_error_names_file_and_grid_overflow(tmp_path):
    path = tmp_path / "x.ldr"
    path.write_text("0 // legocp grid 2 2 1\n1 71 40 -24 20 1 0 0 0 1 0 0 0 1 3001.dat\n")
    with pytest.raises(LDrawError, match=r"x\.ldr: .*outside the grid"):
        read_ldraw(path)
    with pytest.raises(LDrawError, match="cannot read"):
        read_ldraw(tmp_path / "missing.ldr")


@st.composite
def layouts(draw):
    """Random valid layouts: random bricks dropped into a small grid where they fit."""
    shape = tuple(draw(st.integers(1, n)) for n in (7, 7, 4))
    owner = np.full(shape, -1, dtype=np.int32)
    rows = []
    for _ in range(draw(st.integers(1, 25))):
        sx, sy = draw(st.sampled_from(FOOTPRINTS))
        x = draw(st.integers(0, 6))
        y = draw(st.integers(0, 6))
        z = draw(st.integers(0, 3))
        if x + sx > shape[0] or y + sy > shape[1] or z >= shape[2]:
            continue
        if (owner[x:x + sx, y:y + sy, z] >= 0).any():
            continue
        owner[x:x + sx, y:y + sy, z] = len(rows)
        rows.append([x, y, z, sx, sy])
    return Layout.from_bricks(shape, rows)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(layouts(), st.booleans(), st.booleans())
def test_round_trip_property(lay, mpd, colour):
    validate_layout(lay.voxels(), lay)
    text = ldraw_text(lay, brick_colors(lay, color_components=colour), mpd=mpd)
    if lay.n_bricks == 0:
        with pytest.raises(LDrawError):
            read_ldraw_text(text)
        return
    back = read_ldraw_text(text)
    assert back.shape == lay.shape
    assert np.array_equal(back.bricks, _sorted(lay))
    assert np.array_equal(back.owner >= 0, lay.owner >= 0)


# ---------------------------------------------------------------------------------------
# Parts lists


def test_parts_list_sums_overall_and_per_layer():
    lay = _tower()
    rows = parts_list(lay)
    total = [r for r in rows if r["layer"] == "all"]
    assert sum(r["count"] for r in total) == lay.n_bricks
    for z in range(3):
        assert sum(r["count"] for r in rows if r["layer"] == z) == \
            int((lay.bricks[:, 2] == z).sum())
    by_part = {r["part"]: r["count"] for r in total}
    assert by_part == {"3005": 1, "3003": 1, "3002": 1, "3001": 2, "3010": 1}
    assert all(r["name"].startswith("Brick ") for r in rows)
    # parts in the order of SIZES
    order = [LDRAW_PART[s] for s in SIZES]
    assert [r["part"] for r in total] == sorted(by_part, key=order.index)


def test_parts_list_by_colour():
    lay = _tower()
    rows = parts_list(lay, brick_colors(lay, color_components=True))
    total = [(r["part"], r["color"], r["count"]) for r in rows if r["layer"] == "all"]
    assert ("3005", SECONDARY_COLORS[0], 1) in total
    assert sum(c for _, _, c in total) == lay.n_bricks


@settings(max_examples=30, deadline=None)
@given(layouts())
def test_parts_list_sums_property(lay):
    rows = parts_list(lay)
    assert sum(r["count"] for r in rows if r["layer"] == "all") == lay.n_bricks
    assert sum(r["count"] for r in rows if r["layer"] != "all") == lay.n_bricks


def test_parts_list_files(tmp_path):
    lay = _tower()
    write_parts_list(tmp_path / "p.csv", lay)
    with open(tmp_path / "p.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert {"layer", "part", "name", "count"} <= set(rows[0])
    assert sum(int(r["count"]) for r in rows if r["layer"] == "all") == lay.n_bricks
    write_parts_list(tmp_path / "p.json", lay)
    doc = json.loads((tmp_path / "p.json").read_text())
    assert doc["bricks"] == lay.n_bricks
    assert sum(r["count"] for r in doc["rows"] if r["layer"] == "all") == lay.n_bricks


def test_write_outputs(tmp_path):
    out = write_outputs(_tower(), ldraw=tmp_path / "a.ldr", bom=tmp_path / "a.csv")
    assert [p.name for p in out] == ["a.ldr", "a.csv"]
    assert read_ldraw(tmp_path / "a.ldr").n_bricks == 6


# ---------------------------------------------------------------------------------------
# Bad input and the command line


@pytest.fixture
def files(tmp_path):
    lay = _tower()
    vox = tmp_path / "tower.npy"
    np.save(vox, lay.voxels())
    good = tmp_path / "good.json"
    write_layout(good, lay, source={"path": str(vox)})
    return tmp_path, lay, vox, good


def test_load_checked_layout(files):
    tmp, lay, vox, good = files
    got, against = load_checked_layout(good)
    assert against == vox and np.array_equal(got.bricks, lay.bricks)
    # the recorded input is gone: its voxels cannot be re-created, said in one line
    vox.rename(tmp / "moved.npy")
    with pytest.raises(ExportInputError, match="is gone, so its voxels cannot be re-created"):
        load_checked_layout(good)
    assert load_checked_layout(good, tmp / "moved.npy")[1] == tmp / "moved.npy"
    # a layout that records no input is checked against the cells it covers
    write_layout(tmp / "bare.json", lay)
    assert load_checked_layout(tmp / "bare.json")[1] is None


def _bad_layouts(tmp, lay, vox):
    doc = layout_document(lay, source={"path": str(vox)})
    cases = {}
    cases["not_json.json"] = "this is not json"
    cases["format.json"] = json.dumps({**doc, "format": "something-else"})
    cases["version.json"] = json.dumps({**doc, "version": 99})
    cases["shape.json"] = json.dumps({**doc, "shape": [4, 4]})
    # one brick short: the source voxel grid has a voxel nobody covers
    cases["uncovered.json"] = json.dumps({**doc, "bricks": doc["bricks"][:-1]})
    # overlapping bricks, illegal sizes, outside the grid: wrong even without voxels
    cases["overlap.json"] = json.dumps({**doc, "source": {},
                                        "bricks": doc["bricks"] + [[0, 0, 0, 1, 1]]})
    cases["size.json"] = json.dumps({**doc, "source": {}, "bricks": [[0, 0, 0, 3, 3]]})
    cases["outside.json"] = json.dumps({**doc, "source": {}, "bricks": [[3, 3, 0, 2, 2]]})
    cases["empty.json"] = json.dumps({**doc, "source": {}, "bricks": []})
    cases["bad.ldr"] = "1 71 45 -24 20 1 0 0 0 1 0 0 0 1 3001.dat\n"
    for name, text in cases.items():
        (tmp / name).write_text(text)
    return sorted(cases)


def test_bad_layouts_raise_export_input_error(files):
    tmp, lay, vox, _ = files
    for name in _bad_layouts(tmp, lay, vox):
        with pytest.raises(ExportInputError):
            load_checked_layout(tmp / name)
    with pytest.raises(ExportInputError, match="no such"):
        load_checked_layout(tmp / "missing.json")
    # a grid the layout does not fit
    np.save(tmp / "other.npy", np.ones((4, 4, 3), dtype=bool))
    with pytest.raises(ExportInputError, match="not a legal layout"):
        load_checked_layout(tmp / "good.json", tmp / "other.npy")


def test_cli_export(files, capsys):
    tmp, lay, vox, good = files
    rc = main(["export", str(good), "--ldraw", str(tmp / "o.mpd"), "--bom",
               str(tmp / "o.json"), "--color-components"])
    assert rc == 0
    assert np.array_equal(read_ldraw(tmp / "o.mpd").bricks, _sorted(lay))
    assert json.loads((tmp / "o.json").read_text())["bricks"] == lay.n_bricks
    assert main(["export", str(tmp / "o.mpd"), "--bom", str(tmp / "o2.csv"),
                 "--color", "4"]) == 0  # LDraw in, parts list out
    assert "4" in (tmp / "o2.csv").read_text().splitlines()[1].split(",")


def test_cli_export_bad_input_exit_2(files, capsys):
    tmp, lay, vox, good = files
    for name in _bad_layouts(tmp, lay, vox):
        capsys.readouterr()
        assert main(["export", str(tmp / name), "--ldraw", str(tmp / "o.ldr")]) == 2, name
        err = capsys.readouterr().err.strip()
        assert err.startswith("legocp export: error: ") and "\n" not in err, (name, err)
    assert not (tmp / "o.ldr").exists()
    np.save(tmp / "other.npy", np.ones((4, 4, 3), dtype=bool))
    assert main(["export", str(good), "--voxels", str(tmp / "other.npy"),
                 "--ldraw", str(tmp / "o.ldr")]) == 2
    assert main(["export", str(good), "--voxels", str(tmp / "nothing.npy"),
                 "--ldraw", str(tmp / "o.ldr")]) == 2
    assert main(["export", str(good)]) == 2  # nothing to do
    for argv in (["--ldraw", "o.txt"], ["--bom", "o.xlsx"], ["--color", "-3"],
                 ["--color", "4", "--color-components", "--ldraw", "o.ldr"]):
        with pytest.raises(SystemExit) as exc:
            main(["export", str(good), *argv])
        assert exc.value.code == 2
    assert not (tmp / "o.ldr").exists()


def test_cli_solve_shortcuts(tmp_path):
    pytest.importorskip("legocp.solve")
    vox = tmp_path / "slab.npy"
    np.save(vox, np.ones((4, 3, 2), dtype=bool))
    rc = main(["solve", str(vox), "--quiet", "--windows", "none",
               "--ldraw", str(tmp_path / "s.ldr"),
               "--render", str(tmp_path / "s.png")])
    assert rc in (0, 3)
    back = read_ldraw(tmp_path / "s.ldr")
    validate_layout(np.ones((4, 3, 2), dtype=bool), back)
    assert (tmp_path / "s.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with pytest.raises(SystemExit) as exc:
        main(["solve", str(vox), "--ldraw", str(tmp_path / "s.obj")])
    assert exc.value.code == 2


def test_layers_are_numbered_from_0_everywhere(tmp_path, monkeypatch):
    """File names, picture titles, LDraw step comments and the parts list's layer column
    all use the layout rows' z (0 = bottom layer)."""
    import legocp.render as R

    lay = _tower()
    text = ldraw_text(lay)
    assert "0 // layer 0: 3 bricks" in text and "0 // layer 2: 1 brick\r\n" in text
    assert "layer 3" not in text
    layers = sorted({r["layer"] for r in parts_list(lay) if r["layer"] != "all"})
    assert layers == [0, 1, 2]
    captions = {}
    real = R._to_png

    def capture(img, path, caption):
        captions[path.name] = caption
        return real(img, path, caption)

    monkeypatch.setattr(R, "_to_png", capture)
    paths = R.render_layers(lay, tmp_path / "steps", size=(64, 48))
    assert [p.name for p in paths] == ["layer_000.png", "layer_001.png", "layer_002.png"]
    assert captions["layer_000.png"] == "layer 0 of 0-2: 3 new bricks"
    assert captions["layer_002.png"] == "layer 2 of 0-2: 1 new brick"
