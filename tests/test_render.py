"""Pictures: visible faces, the z-buffer, PNG files of the requested size, the command."""

from __future__ import annotations

import matplotlib.image
import numpy as np
import pytest

from legocp.cli import main
from legocp.layout import Layout, validate_layout, write_layout
from legocp.render import (MAIN_RGB, SECONDARY_RGB, Camera, parse_size, render_layers,
                           render_model, visible_faces)

SIZE = (160, 120)


def _ones(v: np.ndarray) -> Layout:
    cells = np.argwhere(v)
    return Layout.from_bricks(v.shape, np.column_stack([cells, np.ones((len(cells), 2), int)]))


def _red(img: np.ndarray) -> int:
    r, g, b = (img[..., k].astype(int) for k in range(3))
    return int(((r > 120) & (r > 2 * g) & (r > 2 * b)).sum())


def _read_png(path) -> np.ndarray:
    return (matplotlib.image.imread(path)[..., :3] * 255).round().astype(np.uint8)


def test_visible_faces_of_a_solid_box_are_its_surface():
    v = np.ones((3, 4, 2), dtype=bool)
    cells, d = visible_faces(v)
    assert len(d) == 2 * (3 * 4 + 3 * 2 + 4 * 2)
    # no face between two filled cells
    axis = np.array([0, 0, 1, 1, 2, 2])[d]
    sign = np.array([1, -1, 1, -1, 1, -1])[d]
    nb = cells.copy()
    nb[np.arange(len(d)), axis] += sign
    inside = np.all((nb >= 0) & (nb < v.shape), axis=1)
    assert not v[tuple(nb[inside].T)].any()
    # a hollow cell adds its 6 inner faces
    v2 = np.ones((3, 3, 3), dtype=bool)
    v2[1, 1, 1] = False
    assert len(visible_faces(v2)[1]) == 6 * 9 + 6


def test_camera_is_a_right_handed_orthonormal_basis():
    r, u, t = Camera(-120, 30).axes()
    assert np.allclose([r @ r, u @ u, t @ t], 1) and np.allclose([r @ u, r @ t, u @ t], 0)
    assert np.allclose(np.cross(r, u), t)  # no mirroring
    assert u[2] > 0  # up is up


def test_render_writes_png_of_requested_size_not_blank(tmp_path):
    v = np.zeros((4, 4, 3), dtype=bool)
    v[:, :, 0] = True
    v[1:4, 1:3, 1:] = True
    lay = Layout.from_bricks(v.shape, [[0, 0, 0, 4, 2], [0, 2, 0, 4, 2], [1, 1, 1, 3, 2],
                                       [1, 1, 2, 2, 2], [3, 1, 2, 1, 2]])
    validate_layout(v, lay)
    out = tmp_path / "m.png"
    img = render_model(lay, out, size=SIZE)
    png = _read_png(out)
    assert png.shape == (SIZE[1], SIZE[0], 3) and img.shape == png.shape
    assert np.array_equal(png, img)
    background = np.all(png == 255, axis=2)
    assert 0.1 < 1 - background.mean() < 0.95  # the model fills a good part of the frame
    assert len(np.unique(png.reshape(-1, 3), axis=0)) > 10  # shading and outlines
    assert _red(png) == 0  # one component: nothing highlighted


def test_render_other_sizes_and_views():
    lay = _ones(np.ones((2, 2, 2), dtype=bool))
    for size in [(16, 16), (301, 77), (64, 200)]:
        img = render_model(lay, size=size, supersample=1, caption=False)
        assert img.shape == (size[1], size[0], 3)
        assert (img < 250).any()
    for az, el in [(0, 0), (90, 89.9), (-45, -30), (200, 60)]:
        assert (render_model(lay, size=(40, 40), azimuth=az, elevation=el) < 250).any()


def _wall_and_loose_brick(y: int) -> Layout:
    """A staggered (connected) wall 6 x 2 x 3 at y = 1..2, and a detached 1x1 at y."""
    rows = []
    for z in (0, 2):
        rows += [[0, 1, z, 2, 2], [2, 1, z, 2, 2], [4, 1, z, 2, 2]]
    rows += [[1, 1, 1, 2, 2], [3, 1, 1, 2, 2], [0, 1, 1, 1, 2], [5, 1, 1, 1, 2]]
    rows.append([2, y, 1, 1, 1])
    return Layout.from_bricks((6, 5, 3), rows)


def test_detached_components_are_red_unless_hidden():
    # azimuth -90 looks from -y: the loose brick at y = 0 is in front, at y = 4 behind
    view = dict(size=SIZE, azimuth=-90, elevation=10)
    assert _red(render_model(_wall_and_loose_brick(0), **view)) > 20
    assert _red(render_model(_wall_and_loose_brick(4), **view)) == 0
    assert _red(render_model(_wall_and_loose_brick(0), highlight=False, **view)) == 0


def test_no_cracks_between_faces():
    # Seen from straight above, a 5 x 5 plate of 1x1 bricks is a solid square: every
    # pixel well inside it is a face (grey or outline), none is background.
    lay = _ones(np.ones((5, 5, 1), dtype=bool))
    img = render_model(lay, size=(100, 100), azimuth=-90, elevation=90, caption=False,
                       highlight=False)
    fg = ~np.all(img > 250, axis=2)
    rows, cols = np.nonzero(fg)
    inner = fg[rows.min() + 3:rows.max() - 3, cols.min() + 3:cols.max() - 3]
    assert inner.all()
    grey = np.asarray(MAIN_RGB) * 255
    assert np.abs(img[50, 50].astype(float) - grey).max() < 60


def test_render_layers(tmp_path):
    v = np.ones((4, 4, 3), dtype=bool)
    v[:, :, 2] = False
    v[0, 0, 2] = True
    lay = _ones(v)
    paths = render_layers(lay, tmp_path / "steps", size=SIZE)
    assert [p.name for p in paths] == ["layer_000.png", "layer_001.png", "layer_002.png"]
    imgs = [_read_png(p) for p in paths]
    assert all(i.shape == (SIZE[1], SIZE[0], 3) for i in imgs)
    assert all((i < 250).any() for i in imgs)
    assert not np.array_equal(imgs[1], imgs[2])


def test_render_refuses_bad_arguments():
    lay = _ones(np.ones((1, 1, 1), dtype=bool))
    with pytest.raises(ValueError):
        render_model(lay, size=(8, 8))
    with pytest.raises(ValueError):
        render_model(lay, supersample=7)
    with pytest.raises(ValueError):
        render_model(Layout.from_bricks((1, 1, 1), []))
    assert parse_size("64X48") == (64, 48)
    for bad in ("64", "ax4", "10x10", "64x48x2", "100000x10"):
        with pytest.raises(ValueError):
            parse_size(bad)


def test_cli_render(tmp_path, capsys):
    v = np.ones((3, 3, 2), dtype=bool)
    np.save(tmp_path / "v.npy", v)
    layout_path = tmp_path / "l.json"
    write_layout(layout_path, _ones(v), source={"path": str(tmp_path / "v.npy")})
    rc = main(["render", str(layout_path), "--out", str(tmp_path / "m.png"), "--layers",
               str(tmp_path / "layers"), "--size", "96x64"])
    assert rc == 0
    assert _read_png(tmp_path / "m.png").shape == (64, 96, 3)
    assert len(list((tmp_path / "layers").glob("layer_*.png"))) == 2
    # bad input: one line on stderr, exit 2, nothing written
    (tmp_path / "bad.json").write_text('{"format": "legocp-layout", "version": 0}')
    capsys.readouterr()
    assert main(["render", str(tmp_path / "bad.json"), "--out", str(tmp_path / "b.png")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("legocp render: error: ") and "\n" not in err
    np.save(tmp_path / "v.npy", np.ones((3, 3, 3), dtype=bool))  # no longer its grid
    assert main(["render", str(layout_path), "--out", str(tmp_path / "b.png")]) == 2
    assert main(["render", str(layout_path)]) == 2
    assert not (tmp_path / "b.png").exists()
    for argv in (["--out", "x.jpg"], ["--out", "x.png", "--size", "12"]):
        with pytest.raises(SystemExit) as exc:
            main(["render", str(layout_path), *argv])
        assert exc.value.code == 2
    assert SECONDARY_RGB[0] > 0.5  # red stays red


def test_brick_rgb_paints_each_brick_in_its_colour(tmp_path):
    lay = Layout.from_bricks((4, 2, 1), [[0, 0, 0, 2, 2], [2, 0, 0, 2, 2]])
    view = dict(size=(100, 100), azimuth=-90, elevation=90, caption=False, supersample=1)
    img = render_model(lay, brick_rgb=np.array([[255, 0, 0], [0, 0, 255]], np.uint8), **view)
    r, g, b = (img[..., k].astype(int) for k in range(3))
    assert ((r > 100) & (g < 40) & (b < 40)).sum() > 100  # the red brick
    assert ((b > 100) & (g < 40) & (r < 40)).sum() > 100  # the blue brick
    same = render_model(lay, brick_rgb=np.array([[1.0, 0, 0], [0, 0, 1.0]]), **view)
    assert np.abs(same.astype(int) - img).max() <= 1
    with pytest.raises(ValueError, match="one RGB per brick"):
        render_model(lay, brick_rgb=np.zeros((3, 3)))
    paths = render_layers(lay, tmp_path, size=SIZE, brick_rgb=[[1.0, 0, 0], [0, 0, 1.0]])
    assert len(paths) == 1 and _red(_read_png(paths[0])) > 20


def test_incremental_step_pictures_equal_a_picture_of_the_whole_model():
    from legocp.instructions import building_steps
    from legocp.render import render_steps
    from legocp.solve import solve

    v = np.zeros((7, 6, 5), dtype=bool)
    v[:, :, :2] = True
    v[1:6, 1:5, 2:] = True
    v[3, 2, 4] = False
    lay = solve(v, warm="op", windows="none", bounds=False).layout
    rgb = np.random.default_rng(1).integers(0, 255, (lay.n_bricks, 3)).astype(np.uint8)
    steps = [s.bricks for s in building_steps(lay, max_step_bricks=3)]
    pictures = list(render_steps(lay, steps, size=SIZE, fade=0.0, brick_rgb=rgb))
    assert len(pictures) == len(steps)
    whole = next(render_steps(lay, [np.arange(lay.n_bricks)], size=SIZE, fade=0.0,
                              brick_rgb=rgb))
    assert np.array_equal(pictures[-1], whole)
    assert not np.array_equal(pictures[0], whole)  # the first step shows less
    with pytest.raises(ValueError, match="above"):
        next(render_steps(lay, steps, elevation=-10))
