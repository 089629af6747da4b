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
