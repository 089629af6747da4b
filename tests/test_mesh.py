"""Mesh voxelization (legocp.mesh, ``legocp voxelize``): BRICKS reproduction voxel for voxel,
orientation, loading, repair and errors."""

from __future__ import annotations

import csv
import os
from pathlib import Path

import numpy as np
import pytest
import trimesh
from hypothesis import given, settings
from hypothesis import strategies as st

from legocp import cli
from legocp import mesh as M
from legocp.cli.inputs import load_input
from legocp.voxels import MAX_CELLS

SHARED_MESHES = Path(__file__).resolve().parents[2] / "shared" / "data" / "meshes"
LEVELS = {"low": 0.7, "medium": 7.0, "high": 70.0}


def _fitted_names() -> list[str]:
    """Fitted low meshes present under $LEGOCP_BRICKS_DIR, or one placeholder so that the
    ``bricks_dir`` fixture decides (skip if unset, fail if the data is missing)."""
    root = os.environ.get("LEGOCP_BRICKS_DIR")
    folder = Path(root) / "meshes_fitted_low" if root else None
    names = sorted(p.name[: -len(".ply_low.ply")] for p in folder.glob("*.ply_low.ply")) \
        if folder is not None and folder.is_dir() else []
    return names or ["<no fitted mesh>"]


FITTED = _fitted_names()


def _voxelize_cli(mesh_path, litres, tmp_path, *extra) -> tuple[np.ndarray, np.ndarray]:
    """Run the real command, ``legocp voxelize``, and read back its two arrays."""
    solid, shell = tmp_path / "solid.npy", tmp_path / "shell.npy"
    rc = cli.main(["voxelize", str(mesh_path), "--volume", str(litres), *extra,
                   "--out", str(solid), "--shell", str(shell)])
    assert rc == 0
    return np.load(solid, allow_pickle=False), np.load(shell, allow_pickle=False)


def _check_reproduction(bricks_dir: Path, name: str, level: str, tmp_path) -> None:
    mesh_path = bricks_dir / "meshes_fitted_low" / f"{name}.ply_low.ply"
    assert mesh_path.is_file(), f"no fitted meshes in {bricks_dir / 'meshes_fitted_low'}"
    solid, shell = _voxelize_cli(mesh_path, LEVELS[level], tmp_path, "--no-orient")
    ref_fill = np.load(bricks_dir / "ndarrays" / f"{name}.ply_{level}_fill.npy")
    ref_out = np.load(bricks_dir / "ndarrays" / f"{name}.ply_{level}_out.npy")
    assert solid.dtype == bool and shell.dtype == bool
    assert solid.shape == ref_fill.shape and shell.shape == ref_out.shape
    assert np.array_equal(solid, ref_fill), f"{int((solid != ref_fill).sum())} voxels differ"
    assert np.array_equal(shell, ref_out), f"{int((shell != ref_out).sum())} voxels differ"


# ---------------------------------------------------------------------------------------
# BRICKS reproduction (needs LEGOCP_BRICKS_DIR)


@pytest.mark.parametrize("level", ["low", "medium"])
@pytest.mark.parametrize("name", FITTED)
def test_reproduces_bricks(bricks_dir, name, level, tmp_path):
    _check_reproduction(bricks_dir, name, level, tmp_path)


@pytest.mark.slow
@pytest.mark.parametrize("name", FITTED)
def test_reproduces_bricks_high(bricks_dir, name, tmp_path):
    _check_reproduction(bricks_dir, name, "high", tmp_path)


def test_stats_match_models_csv(bricks_dir):
    """voxel_stats of every published array pair equals its models.csv row."""
    with open(bricks_dir / "models.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert rows
    for r in rows:
        stem = bricks_dir / "ndarrays" / f"{r['model']}_{r['resolution']}"
        fill = np.load(f"{stem}_fill.npy")
        out = np.load(f"{stem}_out.npy")
        got = M.voxel_stats(fill, out)
        assert got == {k: int(r[k]) for k in M.STAT_COLUMNS}, (r["model"], r["resolution"])


@pytest.mark.parametrize("name", FITTED)
def test_fitted_meshes_are_already_oriented(bricks_dir, name):
    """The BRICKS meshes were turned by the paper's KDE mode, so ours finds ~0 mod 90."""
    path = bricks_dir / "meshes_fitted_low" / f"{name}.ply_low.ply"
    assert path.is_file(), f"no fitted meshes in {bricks_dir / 'meshes_fitted_low'}"
    angle = M.orientation_angle(M.load_mesh(path))
    assert min(angle, 90 - angle) < 1.0, (name, angle)


# ---------------------------------------------------------------------------------------
# orientation


def _rotated(mesh, degrees):
    mesh = mesh.copy()
    mesh.apply_transform(trimesh.transformations.rotation_matrix(np.radians(degrees),
                                                                  [0, 0, 1]))
    return mesh


def _l_prism(height: float = 30.0):
    """An extruded L (non-convex; all side faces face one of two directions)."""
    ring = np.array([(0, 0), (60, 0), (60, 20), (20, 20), (20, 45), (0, 45)], float)
    n = len(ring)
    vertices = np.vstack([np.column_stack([ring, np.zeros(n)]),
                          np.column_stack([ring, np.full(n, height)])])
    # the L is star-shaped from its reflex corner (index 3): fan the caps from there
    fan = np.array([(3, 4, 5), (3, 5, 0), (3, 0, 1), (3, 1, 2)])
    sides = [(i, (i + 1) % n, n + (i + 1) % n) for i in range(n)]
    sides += [(i, n + (i + 1) % n, n + i) for i in range(n)]
    faces = np.vstack([fan[:, ::-1], fan + n, sides])
    mesh = trimesh.Trimesh(vertices, faces, process=True)
    assert mesh.is_watertight and mesh.volume > 0
    return mesh


@pytest.mark.parametrize("degrees", [0.0, 20.0, -20.0, 37.5, 70.0, 89.8, 135.0])
def test_orientation_of_rotated_box(degrees):
    box = _rotated(trimesh.creation.box(extents=(50, 30, 20)), degrees)
    found = M.orientation_angle(box)
    assert abs(((found - degrees) + 45) % 90 - 45) < 0.05


@pytest.mark.parametrize("degrees", [20.0, -33.0])
def test_orientation_of_extruded_shape(degrees):
    found = M.orientation_angle(_rotated(_l_prism(), degrees))
    assert abs(((found - degrees) + 45) % 90 - 45) < 0.05


def test_orientation_of_faceted_cylinder():
    """A 12-sided prism turned by 20 degrees: side faces every 30 degrees, so three equal
    candidates modulo 90; the mode must be one of them."""
    prism = _rotated(trimesh.creation.cylinder(radius=30, height=40, sections=12), 20.0)
    n = prism.face_normals
    side = np.hypot(n[:, 0], n[:, 1]) > 0.5
    candidates = np.degrees(np.arctan2(n[side, 1], n[side, 0])) % 90
    found = M.orientation_angle(prism, bandwidth=1.0)
    assert np.min(np.abs((candidates - found + 45) % 90 - 45)) < 0.1


@settings(max_examples=25, deadline=None)
@given(st.floats(-180, 180), st.floats(10, 80), st.floats(10, 80))
def test_orientation_property(degrees, ex, ey):
    box = _rotated(trimesh.creation.box(extents=(ex, ey, 15)), degrees)
    found = M.orientation_angle(box)
    assert 0.0 <= found < 90.0
    assert abs(((found - degrees) + 45) % 90 - 45) < 0.05


def test_orientation_ignores_horizontal_faces():
    flat = trimesh.creation.box(extents=(1000, 1000, 0.5))  # huge top and bottom
    found = M.orientation_angle(_rotated(flat, 20.0))
    assert abs(found - 20.0) < 0.05


def test_oriented_pipeline_undoes_rotation():
    """Voxelizing a box turned by 20 degrees with orientation on gives (nearly) the grid of
    the unturned box; without orientation it does not."""
    box = trimesh.creation.box(extents=(83.0, 45.0, 50.0))
    ref = M.mesh_to_voxels(box, 150e3, orient=False)
    turned = _rotated(box, 20.0)
    vox = M.mesh_to_voxels(turned, 150e3, orient=True)
    assert abs(vox.angle - 20.0) < 0.05
    assert vox.solid.shape == ref.solid.shape
    assert (vox.solid != ref.solid).sum() <= 0.02 * ref.solid.sum()
    plain = M.mesh_to_voxels(turned, 150e3, orient=False)
    assert plain.solid.shape != ref.solid.shape


def test_smallest_turn_is_applied():
    """A mode at 88 degrees is corrected by +2 degrees, not -88."""
    box = _rotated(trimesh.creation.box(extents=(50, 30, 20)), 88.0)
    vox = M.mesh_to_voxels(box, 30e3)
    assert abs(vox.angle - (-2.0)) < 0.05


# ---------------------------------------------------------------------------------------
# the voxelizer


def test_box_voxelization_exact():
    box = trimesh.creation.box(extents=(24.0, 16.0, 19.2))
    vox = M.mesh_to_voxels(box, box.volume, orient=False)
    # vertices land on 0..3, 0..2 and 0..2 cells; the solid is the whole grid
    assert vox.solid.shape == (4, 3, 3) and vox.solid.all()
    assert vox.shell.sum() == 4 * 3 * 3 - 2  # only the two centre cells are inside
    assert vox.scale == pytest.approx(1.0)


def test_shell_subset_of_solid_and_tight():
    sphere = trimesh.creation.icosphere(subdivisions=3, radius=1.0)
    vox = M.mesh_to_voxels(sphere, 0.7e6, orient=False)
    assert not (vox.shell & ~vox.solid).any()
    for axis in range(3):
        other = tuple(a for a in range(3) if a != axis)
        occupied = vox.solid.any(axis=other)
        assert occupied[0] and occupied[-1]
    assert vox.volume == pytest.approx(0.7e6, rel=1e-9)
    # about 1.6k-3.2k voxels at 0.7 litres, as in BRICKS
    assert 1000 < vox.solid.sum() < 3500


def test_predicted_shape_matches_voxelization():
    sphere = trimesh.creation.icosphere(subdivisions=2, radius=1.0)
    for litres in (0.05, 0.7, 3.0):
        m = sphere.copy()
        M.fit_to_volume(m, litres * M.LITRE)
        shell = M.voxelize_surface(m.vertices, m.faces)
        assert shell.shape == M.predicted_shape(m.bounds)


def test_long_edges_get_enough_rounds():
    """A wall needing 4 rounds, with max_iter=2: more rounds are made, no gap."""
    wall = trimesh.Trimesh([[0, 0, 0], [40, 0, 0], [40, 0, 38.4], [0, 0, 38.4]],
                           [[0, 1, 2], [0, 2, 3]], process=False)
    shell = M.voxelize_surface(wall.vertices, wall.faces, max_iter=2)
    assert shell.shape == (6, 1, 5) and shell.all()


def test_grouping_does_not_change_the_result():
    sphere = trimesh.creation.icosphere(subdivisions=2, radius=1.0)
    M.fit_to_volume(sphere, 0.7e6)
    whole = M.voxelize_surface(sphere.vertices, sphere.faces)
    messages = []
    parts = M.voxelize_surface(sphere.vertices, sphere.faces, chunk=500,
                               progress=messages.append)
    assert np.array_equal(whole, parts) and len(messages) > 3


def test_too_many_triangles_refused():
    sliver = trimesh.Trimesh([[0, 0, 0], [2e5, 0, 0], [0, 1, 1e5]], [[0, 1, 2]])
    with pytest.raises(M.MeshError, match="triangles"):
        M.voxelize_surface(sliver.vertices, sliver.faces)


def test_grid_limit_checked_before_subdividing(monkeypatch):
    def boom(*a, **k):
        raise AssertionError("subdivided before checking the grid size")

    monkeypatch.setattr(M, "voxelize_surface", boom)
    with pytest.raises(M.MeshError, match="grid"):
        M.mesh_to_voxels(trimesh.creation.box(), MAX_CELLS * 614.4 * 2)


def test_voxel_stats_small():
    g = np.zeros((2, 1, 5), dtype=bool)
    g[0, 0, :] = [1, 0, 1, 1, 0]  # a floating 2-stack above an empty cell
    g[1, 0, :] = [1, 1, 0, 1, 1]
    s = M.voxel_stats(g, g)
    assert s["voxels"] == 7 and s["outside"] == 7
    # column 0: iz 2, 3 are above the empty iz 1; column 1: iz 3, 4 above the empty iz 2
    assert s["overhangs"] == 4
    assert s["unsupported"] == 1  # column 0, iz 0: nothing above, nothing below
    g2 = np.zeros((1, 1, 3), dtype=bool)
    g2[0, 0, 1] = True
    assert M.voxel_stats(g2)["unsupported"] == 1


# ---------------------------------------------------------------------------------------
# loading, repair


def _textured_cube_obj(path: Path) -> None:
    """A unit cube whose every face has its own texture coordinates, so a plain trimesh
    load splits it along the seams."""
    v = [(x, y, z) for x in (0, 1) for y in (0, 1) for z in (0, 1)]
    box = trimesh.creation.box(extents=(1, 1, 1))
    box.apply_translation((0.5, 0.5, 0.5))
    index = {tuple(np.round(p).astype(int)): i + 1 for i, p in enumerate(v)}
    lines = [f"v {x} {y} {z}" for x, y, z in v]
    lines += [f"vt {u} {w}" for u in (0, 1) for w in (0, 1)]
    for k, f in enumerate(box.faces):
        ids = [index[tuple(np.round(box.vertices[i]).astype(int))] for i in f]
        lines.append("f " + " ".join(f"{i}/{(k + j) % 4 + 1}" for j, i in enumerate(ids)))
    path.write_text("\n".join(lines) + "\n")


def test_obj_seams_are_merged(tmp_path):
    path = tmp_path / "cube.obj"
    _textured_cube_obj(path)
    mesh = M.load_mesh(path)
    assert mesh.is_watertight and len(mesh.vertices) == 8
    assert mesh.volume == pytest.approx(1.0)


@pytest.mark.parametrize("fmt", ["obj", "ply", "stl", "off"])
def test_formats_give_the_same_grid(fmt, tmp_path):
    sphere = trimesh.creation.icosphere(subdivisions=2, radius=3.0)
    sphere.apply_translation((1, 2, 3))
    path = tmp_path / f"sphere.{fmt}"
    sphere.export(path)
    # orientation off: the icosphere's mode sits exactly on the 45-degree tie, where the
    # 1e-10 rounding of the OFF writer decides between the two equivalent turns
    ref = M.mesh_to_voxels(sphere, 0.7e6, orient=False)
    vox = M.mesh_to_voxels(path, 0.7e6, orient=False)
    assert np.array_equal(vox.solid, ref.solid) and np.array_equal(vox.shell, ref.shell)


@pytest.mark.skipif(not (SHARED_MESHES / "spot.obj").is_file(), reason="no shared meshes")
def test_spot_is_watertight_after_merge_and_stands_up():
    mesh = M.load_mesh(SHARED_MESHES / "spot.obj")
    assert mesh.is_watertight
    vox = M.mesh_to_voxels(mesh, 0.7e6, up="y")
    # Y-up file turned z-up: the cow is taller (z) than wide (x)
    assert vox.solid.shape[2] > vox.solid.shape[0]


def test_bundled_spot_matches_pipeline():
    """data/spot_low.npy is what `legocp voxelize spot.obj --volume 0.7 --up y` gives."""
    from legocp import DEFAULT_MODEL

    solid = np.load(DEFAULT_MODEL)
    shell = np.load(DEFAULT_MODEL.with_name("spot_low_out.npy"))
    assert solid.dtype == bool and solid.shape == shell.shape
    assert not (shell & ~solid).any()
    if (SHARED_MESHES / "spot.obj").is_file():
        vox = M.mesh_to_voxels(SHARED_MESHES / "spot.obj", 0.7e6, up="y")
        assert np.array_equal(vox.solid, solid) and np.array_equal(vox.shell, shell)


def test_up_axis_rotations_are_proper():
    m = trimesh.creation.box(extents=(1, 2, 3))
    for up, height in (("x", 1), ("y", 2), ("z", 3)):
        t = M.to_z_up(m.copy(), up)
        assert t.extents[2] == pytest.approx(height)
        assert t.volume == pytest.approx(6.0)  # no mirroring: still outward


def test_inside_out_mesh_is_flipped():
    box = trimesh.creation.box(extents=(30, 30, 30))
    box.invert()
    vox = M.mesh_to_voxels(box, 0.1e6, orient=False)
    assert any("inside-out" in r for r in vox.repairs)
    assert vox.volume == pytest.approx(0.1e6)


def _open_bowl():
    """A sphere with its top cap removed: one large boundary loop."""
    s = trimesh.creation.icosphere(subdivisions=3, radius=10.0)
    s.update_faces(s.triangles_center[:, 2] < 7.0)
    s.remove_unreferenced_vertices()
    return s


def test_open_surface_refused_then_capped():
    bowl = _open_bowl()
    with pytest.raises(M.MeshError, match="open"):
        M.mesh_to_voxels(bowl, 0.7e6)
    vox = M.mesh_to_voxels(bowl, 0.7e6, allow_open=True)
    assert vox.method == "closed" and any("capped 1" in r for r in vox.repairs)
    assert vox.volume == pytest.approx(0.7e6, rel=1e-6)
    assert vox.solid.sum() > vox.shell.sum()  # really filled


def test_open_fallback_for_non_manifold_surface():
    """A bowl with a fin on one of its edges stays non-manifold after capping: the
    surface is voxelized and filled, scaled so the filled voxels hold the target volume."""
    bowl = _open_bowl()
    a, b = bowl.edges_unique[0]
    tip = bowl.vertices[[a, b]].mean(axis=0) + (0.0, 0.0, 30.0)
    finned = trimesh.Trimesh(np.vstack([bowl.vertices, tip]),
                             np.vstack([bowl.faces, [[a, b, len(bowl.vertices)]]]),
                             process=False)
    with pytest.raises(M.MeshError, match="open"):
        M.mesh_to_voxels(finned, 0.7e6)
    vox = M.mesh_to_voxels(finned, 0.7e6, allow_open=True)
    assert vox.method == "open"
    assert vox.solid.sum() > vox.shell.sum()
    assert vox.volume == pytest.approx(0.7e6, rel=0.1)


def test_cap_boundaries_winding():
    bowl = _open_bowl()
    loops, edges = M.cap_boundaries(bowl)
    assert loops == 1 and edges > 4
    assert bowl.is_watertight and bowl.is_winding_consistent and bowl.volume > 0


# ---------------------------------------------------------------------------------------
# command line errors: one line, exit 2


def _cli_error(capsys, argv) -> str:
    rc = cli.main(argv)
    err = capsys.readouterr().err
    assert rc == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("legocp ")
    return lines[0]


def _write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


@pytest.mark.parametrize("case, expect", [
    ("missing", "no such file"),
    ("garbage", "not a readable"),
    ("empty", "empty"),
    ("nan", "NaN"),
    ("flat", "no volume"),
    ("open", "open"),
    ("suffix", "unknown mesh format"),
])
def test_bad_meshes(case, expect, tmp_path, capsys):
    tet = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n"
    if case == "missing":
        path = tmp_path / "nothing.obj"
    elif case == "garbage":
        path = tmp_path / "bad.ply"
        path.write_bytes(b"\x00\x01garbage\xff" * 10)
    elif case == "empty":
        path = _write(tmp_path / "empty.stl", "")
    elif case == "nan":
        path = _write(tmp_path / "nan.obj", tet.replace("v 0 0 1", "v 0 nan 1"))
    elif case == "flat":  # a closed tetrahedron squashed into a plane
        path = _write(tmp_path / "flat.obj", tet.replace("v 0 0 1", "v 0.3 0.3 0"))
    elif case == "open":
        path = tmp_path / "bowl.ply"
        _open_bowl().export(path)
    else:
        path = _write(tmp_path / "mesh.gltf2", tet)
    line = _cli_error(capsys, ["voxelize", str(path), "--volume", "0.7",
                               "--out", str(tmp_path / "o.npy")])
    assert expect in line
    assert not (tmp_path / "o.npy").exists()


def test_bad_volume_and_too_big(tmp_path, capsys):
    path = tmp_path / "box.stl"
    trimesh.creation.box(extents=(1, 1, 1)).export(path)
    out = str(tmp_path / "o.npy")
    with pytest.raises(SystemExit) as exit_info:  # refused by the argument parser
        cli.main(["voxelize", str(path), "--volume", "0", "--out", out])
    assert exit_info.value.code == cli.EXIT_BAD_INPUT
    assert "must be positive" in capsys.readouterr().err
    assert "limit" in _cli_error(capsys, ["voxelize", str(path), "--volume", "1e6",
                                          "--out", out])


def test_voxelize_command_output(tmp_path, capsys):
    path = tmp_path / "sphere.off"
    trimesh.creation.icosphere(subdivisions=2).export(path)
    solid, shell = _voxelize_cli(path, 0.7, tmp_path)
    text = capsys.readouterr().out
    s = M.voxel_stats(solid, shell)
    for key, value in s.items():
        assert f"{key} {value}: {M.STAT_MEANINGS[key]}" in text
    # the statistics named after the files agree with the files
    assert f"voxels {int(solid.sum())}: solid" in text
    assert f"outside {int(shell.sum())}: shell voxels" in text
    assert not list(tmp_path.glob(".*.tmp"))  # atomic writes leave no temp file


def test_solve_takes_a_mesh(tmp_path, monkeypatch):
    """`legocp solve MESH --volume V` hands the voxelized solid to the solver."""
    path = tmp_path / "sphere.stl"
    trimesh.creation.icosphere(subdivisions=2).export(path)
    src, voxels = load_input(str(path), None, 0.2)
    ref = M.mesh_to_voxels(path, 0.2e6)
    assert src == path and np.array_equal(voxels, ref.solid)
    args = cli.build_parser().parse_args(["solve", str(path), "--volume", "0.2"])
    assert args.volume == 0.2
    with pytest.raises(cli.UserError, match="open"):
        bowl = tmp_path / "bowl.obj"
        _open_bowl().export(bowl)
        load_input(str(bowl), None, 0.7)


def test_fix_winding_matches_trimesh():
    """Our vectorised winding repair makes the same faces as trimesh's on a scrambled
    sphere (up to the per-patch majority choice)."""
    rng = np.random.default_rng(1)
    s = trimesh.creation.icosphere(subdivisions=3)
    faces = s.faces.copy()
    bad = rng.random(len(faces)) < 0.3
    faces[bad] = faces[bad][:, ::-1]
    mine = trimesh.Trimesh(s.vertices, faces, process=False)
    flipped = M.fix_winding(mine)
    assert flipped == bad.sum()
    assert mine.is_winding_consistent and np.array_equal(mine.faces, s.faces)


@pytest.mark.parametrize("content", [b"\x00\xff" * 1500, b"not a mesh at all\n" * 20])
def test_garbage_stl_says_it_is_not_an_stl_file(tmp_path, content):
    path = tmp_path / "g.stl"
    path.write_bytes(content)
    with pytest.raises(M.MeshError, match="not an STL file") as info:
        M.load_mesh(path)
    assert "ModuleNotFoundError" not in str(info.value) and "\n" not in str(info.value)


def test_binary_stl_passes_the_size_check(tmp_path):
    trimesh = pytest.importorskip("trimesh")
    path = tmp_path / "box.stl"
    trimesh.creation.box(extents=(10, 10, 10)).export(path)
    assert len(M.load_mesh(path).faces) == 12
