"""Coloured exports: LDraw colour per brick, BrickLink wanted lists, Rebrickable CSV."""

from __future__ import annotations

import numpy as np
import pytest

from legocp.export.ldraw import read_ldraw, write_ldraw
from legocp.layout import Layout


def _two() -> Layout:
    return Layout.from_bricks((4, 2, 2), [[0, 0, 0, 4, 2], [0, 0, 1, 2, 2]])


def test_write_ldraw_takes_a_colour_per_brick(tmp_path):
    path = tmp_path / "m.ldr"
    write_ldraw(path, _two(), colors=np.array([4, 15]))
    lines = [ln for ln in path.read_text().splitlines() if ln.startswith("1 ")]
    assert [ln.split()[1] for ln in lines] == ["4", "15"]
    assert read_ldraw(path).n_bricks == 2
    with pytest.raises(ValueError, match="one per brick"):
        write_ldraw(path, _two(), colors=np.array([4]))


def test_wanted_list_and_rebrickable_csv_use_each_shops_numbers(tmp_path):
    import xml.etree.ElementTree as ET

    from legocp.export.bricklink import UnknownColourError, wanted_list_xml
    from legocp.export.rebrickable import parts_csv_text

    lay = Layout.from_bricks((4, 2, 3), [[0, 0, 0, 4, 2], [0, 0, 1, 2, 2], [2, 0, 1, 2, 2],
                                         [0, 0, 2, 4, 2]])
    colors = np.array([71, 353, 353, 0])
    root = ET.fromstring(wanted_list_xml(lay, colors))
    items = [(i.findtext("ITEMTYPE"), i.findtext("ITEMID"), int(i.findtext("COLOR")),
              int(i.findtext("MINQTY"))) for i in root.iter("ITEM")]
    assert root.tag == "INVENTORY"
    assert sorted(items) == [("P", "3001", 11, 1), ("P", "3001", 86, 1), ("P", "3003", 220, 2)]
    rows = parts_csv_text(lay, colors).splitlines()
    assert rows[0] == "Part,Color,Quantity"
    assert sorted(rows[1:]) == ["3001,0,1", "3001,71,1", "3003,1050,2"]
    with pytest.raises(UnknownColourError, match="9999"):
        wanted_list_xml(lay, np.array([9999, 4, 4, 4]))


def test_cli_coloured_solve_export_render_instructions(tmp_path):
    from legocp.cli import main
    from legocp.colour.colored import height_bands
    from legocp.colour.grid import write_vox
    from legocp.layout import read_layout, validate_layout

    v = np.zeros((6, 4, 4), bool)
    v[:, :, :] = True
    vox = tmp_path / "s.vox"
    write_vox(vox, v, height_bands(v))
    out = tmp_path / "lay.json"
    assert main(["solve", str(vox), "--out", str(out), "--windows", "none", "--no-bounds",
                 "--quiet", "--json", "--interior-color", "72"]) == 0
    lay, doc = read_layout(out)
    validate_layout(v, lay)
    assert len(doc["colors"]) == lay.n_bricks and {4, 14, 1, 15} <= set(doc["colors"])
    assert doc["metrics"]["colour"]["delta_e_mean"] < 1e-6
    xml, csv = tmp_path / "w.xml", tmp_path / "r.csv"
    assert main(["export", str(out), "--bricklink", str(xml), "--rebrickable", str(csv),
                 "--ldraw", str(tmp_path / "m.ldr")]) == 0
    assert "<COLOR>5</COLOR>" in xml.read_text() and csv.read_text().startswith("Part,")
    ldr = [ln.split()[1] for ln in (tmp_path / "m.ldr").read_text().splitlines()
           if ln.startswith("1 ")]
    assert sorted(map(int, ldr)) == sorted(doc["colors"])
    assert main(["render", str(out), "--out", str(tmp_path / "m.png"), "--size",
                 "160x120"]) == 0
    book = tmp_path / "b.html"
    assert main(["instructions", str(out), "--out", str(book), "--size", "160x120"]) == 0
    assert book.read_text().count('<section class="step"') == 4  # one per layer
    # bad palette and interior colour: one-line errors, exit 2
    assert main(["solve", str(vox), "--palette", "nope", "--quiet"]) == 2
    assert main(["solve", str(vox), "--interior-color", "9999", "--quiet",
                 "--windows", "none", "--no-bounds"]) == 2


def _column_vox(tmp_path, column) -> str:
    """A blue 3 x 3 x 4 block and a red column beside it (see tests/test_colour.py)."""
    from legocp.colour.grid import write_vox

    v = np.zeros((5, 4, 4), bool)
    v[0:3, 0:3, :] = True
    v[column[0], column[1], :] = True
    rgb = np.zeros(v.shape + (3,), np.uint8)
    rgb[:] = (30, 90, 168)
    rgb[3] = (180, 0, 0)
    path = tmp_path / f"c{column[1]}.vox"
    write_vox(path, v, rgb)
    return str(path)


def test_cli_colour_forced_split_exits_4_with_a_certificate_verify_checks(tmp_path, capsys):
    import json

    from legocp.cli import main

    edge = _column_vox(tmp_path, (3, 0))  # colour forces the red column apart
    assert main(["solve", edge, "--quiet", "--json", "--no-physics", "--fast"]) == 4
    line = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert line["components"] == 2 and line["components_bound"] == 2
    cert = tmp_path / "edge.cert.json"
    assert main(["prove", edge, "--out", str(cert), "--quiet"]) == 4
    doc = json.loads(cert.read_text())
    assert doc["colour"]["palette"] == "bricks"
    assert "Red against Blue" in doc["proofs"][0]["statement"]
    assert main(["verify", str(cert)]) == 0
    tol = tmp_path / "tol.cert.json"  # the tolerance that made the classes is recorded
    assert main(["prove", edge, "--colour-tolerance", "3", "--out", str(tol), "--quiet"]) == 4
    assert json.loads(tol.read_text())["colour"]["tolerance"] == 3.0
    assert main(["verify", str(tol)]) == 0
    # grey, the same shape connects: no certificate, a connected layout
    assert main(["prove", edge, "--no-colors", "--out", str(tmp_path / "g.json"),
                 "--quiet"]) == 0
    face = _column_vox(tmp_path, (3, 1))  # hidden voxels bridge the two colours
    assert main(["solve", face, "--quiet", "--no-physics", "--fast"]) == 0


def test_cli_colours_by_default_no_colors_makes_grey_and_tolerance(tmp_path, capsys):
    import json

    import trimesh

    from legocp.cli import main
    from legocp.layout import read_layout

    box = trimesh.creation.box(extents=(32.0, 16.0, 19.2))
    box.apply_translation(-box.bounds[0])
    colours = np.where(box.vertices[:, 0:1] < 16.0, [[200, 0, 0, 255]], [[20, 60, 170, 255]])
    ply = tmp_path / "box.ply"
    trimesh.Trimesh(box.vertices, box.faces, vertex_colors=colours.astype(np.uint8),
                    process=False).export(ply)
    stl = tmp_path / "box.stl"
    box.export(stl)
    volume = str(32.0 * 16 * 19.2 / 1e6)
    common = ["--volume", volume, "--windows", "none", "--no-bounds", "--quiet",
              "--no-physics"]
    for path, extra, coloured in ((ply, [], True), (ply, ["--no-colors"], False),
                                  (stl, [], False)):
        out = tmp_path / "lay.json"
        assert main(["solve", str(path), "--out", str(out), *common, *extra]) in (0, 3)
        assert ("colors" in read_layout(out)[1]) == coloured, (path, extra)
    assert main(["solve", str(stl), "--colors", *common]) == 2  # no colour to use
    capsys.readouterr()
    assert main(["solve", str(ply), "--json", "--colour-tolerance", "5", *common]) in (0, 3)
    line = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert line["colour"]["tolerance"]["tolerance"] == 5.0
    for bad in (["--colour-tolerance", "-1"], ["--colors", "--no-colors"]):
        with pytest.raises(SystemExit) as err:  # argparse: a usage line, exit 2
            main(["solve", str(ply), *bad, *common])
        assert err.value.code == 2


def test_recorded_colour_remakes_a_meshs_colour_classes(tmp_path):
    # what 'legocp verify' does for a certificate of a coloured mesh: re-voxelize with the
    # recorded volume, up axis and palette, and get the same colour classes (hash)
    import trimesh

    from legocp.colour.certify import colour_record, recorded_colour
    from legocp.colour.classes import labels_hash
    from legocp.colour.colored import coloured_input
    from legocp.mesh import PITCH
    from legocp.source import MESH_KIND, source_record

    box = trimesh.creation.box(extents=(32.0, 16.0, 19.2))
    box.apply_translation(-box.bounds[0])
    colours = np.where(box.vertices[:, 0:1] < 16.0, [[200, 0, 0, 255]], [[20, 60, 170, 255]])
    ply = tmp_path / "box.ply"
    trimesh.Trimesh(box.vertices, box.faces, vertex_colors=colours.astype(np.uint8),
                    process=False).export(ply)
    litres = 32.0 * 16 * 19.2 / 1e6
    shape = coloured_input(ply, palette="current", volume=litres, tolerance=4.0)
    doc = {"colour": colour_record(shape),
           "source": source_record(ply, shape.solid, kind=MESH_KIND, up="z", volume=litres,
                                   orient=True, angle=shape.voxelization.angle, pitch=PITCH)}
    labels, names = recorded_colour(doc, ply)
    assert labels_hash(labels) == doc["colour"]["classes_sha256"]
    # with a tolerance the classes are the allowed-colour masks, named per bit
    assert doc["colour"]["classes"] == "masks" and labels.dtype == np.uint64
    assert names == shape.colour_names() == [shape.palette.names[b] for b in shape.bits]
