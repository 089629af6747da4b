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
