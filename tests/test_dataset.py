"""``legocp dataset build``: BRICKS file layout, models.csv, skipping, parallel workers."""

from __future__ import annotations

import csv
import os
from pathlib import Path

import numpy as np
import pytest
import trimesh

from legocp import cli
from legocp import dataset as D
from legocp import mesh as M


@pytest.fixture()
def mesh_dir(tmp_path) -> Path:
    """Two small closed meshes in two formats."""
    d = tmp_path / "meshes"
    d.mkdir()
    trimesh.creation.box(extents=(3, 2, 1)).export(d / "box.ply")
    trimesh.creation.icosphere(subdivisions=2).export(d / "ball.stl")
    (d / "notes.txt").write_text("not a mesh")
    return d


def _read_csv(path: Path) -> list[dict]:
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def test_resolution_names():
    assert [D.resolution_name(v) for v in (0.7, 7, 70, 2.5, 700)] == \
        ["low", "medium", "high", "2.5L", "700L"]
    with pytest.raises(ValueError):
        D.parse_volumes("0.7,-1")
    with pytest.raises(ValueError):
        D.parse_volumes("a,b")


def test_build_layout_and_csv(mesh_dir, tmp_path, capsys):
    out = tmp_path / "out"
    rc = cli.main(["dataset", "build", str(mesh_dir), str(out), "--volumes", "0.7,0.2"])
    assert rc == 0
    captured = capsys.readouterr()
    assert "[2/2]" in captured.err  # progress on stderr
    names = sorted(p.name for p in (out / "ndarrays").iterdir())
    assert names == sorted(f"{m}_{r}_{k}.npy" for m in ("ball.stl", "box.ply")
                           for r in ("low", "0.2L") for k in ("fill", "out"))
    header = (out / "models.csv").read_text().splitlines()[0]
    assert header == ",model,resolution,volume,voxels,overhangs,unsupported,outside,surface"
    rows = _read_csv(out / "models.csv")
    assert [(r["model"], r["resolution"]) for r in rows] == [
        ("ball.stl", "low"), ("ball.stl", "0.2L"), ("box.ply", "low"), ("box.ply", "0.2L")]
    assert [r[""] for r in rows] == ["0", "1", "2", "3"]
    for r in rows:
        fill = np.load(out / "ndarrays" / f"{r['model']}_{r['resolution']}_fill.npy")
        shell = np.load(out / "ndarrays" / f"{r['model']}_{r['resolution']}_out.npy")
        assert fill.dtype == bool and fill.shape == shell.shape
        assert {k: int(r[k]) for k in M.STAT_COLUMNS} == M.voxel_stats(fill, shell)
        litres = 0.7 if r["resolution"] == "low" else 0.2
        assert float(r["volume"]) == pytest.approx(litres * 1e6, rel=1e-9)
    # the same as `legocp voxelize` of one mesh
    ref = M.mesh_to_voxels(mesh_dir / "box.ply", 0.7e6)
    assert np.array_equal(np.load(out / "ndarrays" / "box.ply_low_fill.npy"), ref.solid)
    assert not list((out / "ndarrays").glob(".*"))  # no temporary file left


def test_rerun_skips_and_redoes_missing(mesh_dir, tmp_path):
    out = tmp_path / "out"
    first = D.build_dataset(mesh_dir, out, volumes=[0.7])
    assert first["done"] == 2 and first["skipped"] == 0
    before = (out / "models.csv").read_text()
    stamp = (out / "ndarrays" / "box.ply_low_fill.npy").stat().st_mtime_ns
    (out / "ndarrays" / "ball.stl_low_out.npy").unlink()
    again = D.build_dataset(mesh_dir, out, volumes=[0.7])
    assert again["done"] == 1 and again["skipped"] == 1
    assert (out / "ndarrays" / "box.ply_low_fill.npy").stat().st_mtime_ns == stamp
    assert (out / "models.csv").read_text() == before


def test_parallel_equals_serial(mesh_dir, tmp_path):
    serial = D.build_dataset(mesh_dir, tmp_path / "a", volumes=[0.3])
    parallel = D.build_dataset(mesh_dir, tmp_path / "b", volumes=[0.3], jobs=2)
    assert serial["rows"] == parallel["rows"]
    for p in (tmp_path / "a" / "ndarrays").iterdir():
        assert np.array_equal(np.load(p), np.load(tmp_path / "b" / "ndarrays" / p.name))


def test_bad_mesh_is_reported_and_others_built(mesh_dir, tmp_path, capsys):
    s = trimesh.creation.icosphere(subdivisions=3)
    s.update_faces(s.triangles_center[:, 2] < 0.7)  # an open bowl
    s.export(mesh_dir / "bowl.obj")
    out = tmp_path / "out"
    rc = cli.main(["dataset", "build", str(mesh_dir), str(out), "--volumes", "0.5"])
    assert rc == 2
    err = capsys.readouterr().err
    assert "bowl.obj" in err and "open" in err
    assert [r["model"] for r in _read_csv(out / "models.csv")] == ["ball.stl", "box.ply"]
    # --allow-open caps the bowl
    assert cli.main(["dataset", "build", str(mesh_dir), str(out), "--volumes", "0.5",
                     "--allow-open"]) == 0
    assert (out / "ndarrays" / "bowl.obj_0.5L_fill.npy").is_file()


def test_user_errors(tmp_path, capsys):
    for argv in (["dataset", "build", str(tmp_path / "none"), str(tmp_path / "o")],
                 ["dataset", "build", str(tmp_path), str(tmp_path / "o")],
                 ["dataset", "build", str(tmp_path), str(tmp_path / "o"), "--volumes", "x"],
                 ["dataset", "build", str(tmp_path), str(tmp_path / "o"), "--jobs", "0"]):
        assert cli.main(argv) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith("legocp dataset: error:")


def test_save_npy_atomic(tmp_path):
    path = tmp_path / "sub" / "a.npy"
    D.save_npy_atomic(path, np.ones((2, 2, 2), dtype=bool))
    assert np.load(path, allow_pickle=False).all()
    assert [p.name for p in path.parent.iterdir()] == ["a.npy"]


def test_bricks_layout_reproduced(bricks_dir, tmp_path):
    """Two fitted BRICKS meshes through `dataset build --no-orient` at 0.7 litres give the
    published files and models.csv rows."""
    fitted = sorted((bricks_dir / "meshes_fitted_low").glob("*.ply_low.ply"))[:2]
    assert fitted, f"no fitted meshes in {bricks_dir}"
    src = tmp_path / "meshes"
    src.mkdir()
    for p in fitted:  # BRICKS names the models {name}.ply
        os.symlink(p, src / p.name.replace(".ply_low.ply", ".ply"))
    out = tmp_path / "out"
    assert cli.main(["dataset", "build", str(src), str(out), "--volumes", "0.7",
                     "--no-orient"]) == 0
    ref = {(r["model"], r["resolution"]): r for r in _read_csv(bricks_dir / "models.csv")}
    for r in _read_csv(out / "models.csv"):
        want = ref[(r["model"], r["resolution"])]
        assert {k: r[k] for k in M.STAT_COLUMNS} == {k: want[k] for k in M.STAT_COLUMNS}
        assert float(r["volume"]) == pytest.approx(float(want["volume"]), rel=1e-6)
        for kind in ("fill", "out"):
            name = f"{r['model']}_low_{kind}.npy"
            assert np.array_equal(np.load(out / "ndarrays" / name),
                                  np.load(bricks_dir / "ndarrays" / name))
