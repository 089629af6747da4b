"""legocp.source: layouts record how their voxels were made, and commands re-create and
check them (export, render, prove)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from legocp import cli
from legocp.layout import Layout, read_layout, write_layout
from legocp.source import SourceError, load_input, load_layout, source_voxels
from legocp.voxels import shape_hash


@pytest.fixture
def mesh(tmp_path):
    trimesh = pytest.importorskip("trimesh")
    m = trimesh.creation.icosphere(subdivisions=2, radius=30.0)
    m.apply_scale([1.5, 1.0, 1.0])
    path = tmp_path / "cat.obj"
    m.export(path)
    return path


def test_the_mesh_round_trip_of_the_issue(mesh, tmp_path, monkeypatch, capsys):
    # legocp solve cat.obj --up y --out cat.json && legocp export cat.json --ldraw c.ldr
    monkeypatch.chdir(tmp_path)
    assert cli.main(["solve", "cat.obj", "--fast", "--up", "y", "--volume", "0.05", "--out",
                     "cat.json", "--quiet", "--no-bounds"]) == 0
    _, doc = read_layout("cat.json")
    src = doc["source"]
    vox, _ = load_input(mesh, up="y", volume=0.05)
    assert src["kind"] == "mesh" and src["path"] == "cat.obj"
    assert src["absolute"] == str(mesh) and src["up"] == "y" and src["volume"] == 0.05
    assert src["orient"] is True and src["pitch"] == [8.0, 8.0, 9.6]
    assert src["sha256"] == shape_hash(vox) and src["shape"] == list(vox.shape)
    assert cli.main(["export", "cat.json", "--ldraw", "c.ldr"]) == 0
    assert cli.main(["render", "cat.json", "--out", "c.png"]) == 0
    # from another folder, the absolute path is used
    monkeypatch.chdir(tmp_path.parent)
    assert load_layout(tmp_path / "cat.json").voxels.sum() == vox.sum()


def test_a_changed_or_missing_input_is_said_in_one_line(tmp_path, capsys):
    vox = np.ones((4, 2, 2), dtype=bool)
    np.save(tmp_path / "v.npy", vox)
    lay = Layout.from_bricks(vox.shape, [[0, 0, z, 4, 2] for z in range(2)])
    _, rec = load_input(tmp_path / "v.npy")
    write_layout(tmp_path / "l.json", lay, source=rec)
    assert load_layout(tmp_path / "l.json").against == tmp_path / "v.npy"
    other = vox.copy()
    other[0, 0, 1] = False
    np.save(tmp_path / "v.npy", other)
    with pytest.raises(SourceError, match="differ from the ones the layout was made for"):
        source_voxels(rec)
    assert cli.main(["export", str(tmp_path / "l.json"), "--ldraw",
                     str(tmp_path / "a.ldr")]) == cli.EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert "sha256" in err and err.count("\n") == 1
    (tmp_path / "v.npy").unlink()
    assert cli.main(["render", str(tmp_path / "l.json"), "--out",
                     str(tmp_path / "a.png")]) == cli.EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert "is gone" in err and err.count("\n") == 1
    assert not (tmp_path / "a.ldr").exists() and not (tmp_path / "a.png").exists()


def test_version_1_source_records_are_still_read(tmp_path):
    vox = np.ones((2, 2, 1), dtype=bool)
    np.save(tmp_path / "v.npy", vox)
    write_layout(tmp_path / "l.json", Layout.from_bricks(vox.shape, [[0, 0, 0, 2, 2]]),
                 source={"path": "v.npy"})  # relative to the layout's folder
    got = load_layout(tmp_path / "l.json")
    assert got.against == tmp_path / "v.npy" and got.voxels.all()
    doc = json.loads((tmp_path / "l.json").read_text())
    doc["source"] = {"path": "gone.obj"}
    (tmp_path / "m.json").write_text(json.dumps(doc))
    with pytest.raises(SourceError, match="gone"):
        load_layout(tmp_path / "m.json")


def test_the_up_axis_of_a_voxel_file_is_recorded(tmp_path):
    vox = np.zeros((2, 3, 4), dtype=bool)
    vox[:, 0, :] = True  # y up: one layer of 2 x 4
    np.save(tmp_path / "v.npy", vox)
    grid, rec = load_input(tmp_path / "v.npy", up="y")
    assert rec["up"] == "y" and source_voxels(rec).shape == grid.shape


def test_prove_refuses_a_layout_of_other_voxels(tmp_path, capsys):
    vox = np.ones((4, 2, 2), dtype=bool)
    np.save(tmp_path / "v.npy", vox)
    lay = Layout.from_bricks(vox.shape, [[0, 0, z, 4, 2] for z in range(2)])
    write_layout(tmp_path / "l.json", lay, source={"path": "v.npy", "sha256": "0" * 64})
    assert cli.main(["prove", str(tmp_path / "v.npy"), "--layout", str(tmp_path / "l.json"),
                     "--out", str(tmp_path / "c.json")]) == cli.EXIT_BAD_INPUT
    assert "made for other voxels" in capsys.readouterr().err
