"""No command writes an output over one of its own inputs: by the same path, through a
symbolic link to its folder, or through a hard link. One line, exit 2, nothing written."""

from __future__ import annotations

import os

import numpy as np
import pytest

from legocp.cli import main
from legocp.outputs import OutputError, check_outputs, same_file


@pytest.fixture
def work(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    np.save("g.npy", np.ones((4, 4, 2), dtype=bool))
    np.save("s.npy", np.ones((4, 4, 2), dtype=bool))
    assert main(["solve", "g.npy", "--out", "lay.json", "--quiet", "--no-physics",
                 "--fast"]) == 0
    assert main(["export", "lay.json", "--ldraw", "m.ldr"]) == 0
    os.link("lay.json", "hard.html")  # the layout under other names
    os.link("lay.json", "hard.png")
    os.symlink(".", "here")  # the same folder under another name
    (tmp_path / "mesh.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    return tmp_path


CASES = [
    ["solve", "g.npy", "--out", "g.npy"],
    ["solve", "g.npy", "--out", "here/g.npy"],
    ["solve", "g.npy", "--shell", "s.npy", "--out", "s.npy"],
    ["solve", "g.npy", "--ldraw", "m.ldr", "--out", "here/m.ldr"],
    ["export", "lay.json", "--bom", "lay.json"],
    ["export", "lay.json", "--bom", "here/lay.json"],
    ["export", "m.ldr", "--ldraw", "m.ldr"],
    ["export", "lay.json", "--voxels", "g.npy", "--bom", "parts.csv", "--ldraw", "m.ldr",
     "--rebrickable", "here/parts.csv"],
    ["analyze", "m.ldr", "--heatmap", "m.ldr"],
    ["instructions", "lay.json", "--out", "hard.html"],
    ["render", "lay.json", "--voxels", "g.npy", "--out", "here/hard.png"],
    ["prove", "g.npy", "--out", "g.npy"],
    ["prove", "g.npy", "--layout", "lay.json", "--out", "c.json", "--layout-out",
     "here/lay.json"],
    ["voxelize", "mesh.obj", "--volume", "0.01", "--out", "mesh.obj"],
]


@pytest.mark.parametrize("argv", CASES, ids=[" ".join(a) for a in CASES])
def test_an_output_over_an_input_is_refused(work, argv, capsys):
    before = {p.name: p.read_bytes() for p in work.iterdir() if p.is_file()}
    code = main(argv)
    err = capsys.readouterr().err
    assert code == 2, err
    assert len(err.strip().splitlines()) == 1, err
    assert "input" in err or "also given" in err, err
    after = {p.name: p.read_bytes() for p in work.iterdir() if p.is_file()}
    assert after == before  # nothing written, nothing replaced


def test_same_file_sees_links(tmp_path):
    a = tmp_path / "a"
    a.write_text("x")
    os.link(a, tmp_path / "b")
    os.symlink(tmp_path, tmp_path / "d")
    assert same_file(a, tmp_path / "b") and same_file(a, tmp_path / "d" / "a")
    assert not same_file(a, tmp_path / "c")
    with pytest.raises(OutputError, match="refusing to overwrite an input"):
        check_outputs((tmp_path / "b", "--out"), inputs=[(a, None)])
    with pytest.raises(OutputError, match="also given as --bom"):
        check_outputs((a, "--bom"), (tmp_path / "b", "--ldraw"))
    check_outputs((tmp_path / "c", "--out"), inputs=[(a, None)])
