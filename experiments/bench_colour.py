"""The cost of colour: bricks of coloured vs uncoloured layouts, colour error, time (issue 12).

Usage::

    python experiments/bench_colour.py [--data DIR] [--out experiments/reports/colour]
        [--resolutions low,medium,high] [--bob-volumes 0.7,7,70] [--time-limit S]

Cases
-----
* ``bob`` (CC0, ``../shared/data/meshes_textured/bob``): the textured OBJ voxelized at each
  of ``--bob-volumes`` litres, its voxels coloured by sampling the texture
  (:func:`legocp.colour.sample.mesh_colors`), palette ``current``.
* ``bunny_alessia`` coloured by **height bands**: four equal bands by z, from the bottom
  red (180, 0, 0), yellow (250, 200, 10), blue (30, 90, 168), white (244, 244, 244)
  (:func:`legocp.colour.colored.height_bands`), palette ``bricks``. Bricks are one layer
  high, so these bands never cut a brick: with a fixed number of windows the coloured and
  uncoloured layouts are the same (checked: 241 = 241 bricks on low with 200 exact windows),
  so under the default time budget their difference is the search's run-to-run noise.
* ``bunny_alessia`` coloured by **diagonal bands**: the same four colours by
  ``((x + y + z) // 6) % 4``, bands that cut every layer.
* ``cactus`` coloured by a **3-D block pattern**: voxel (x, y, z) gets colour
  ``(x // 4 + y // 4 + z // 3) % 3`` of green (0, 133, 43), tan (176, 160, 111) and
  reddish brown (95, 49, 9): 4 x 4 x 3 blocks, palette ``bricks``.

For each case the same solver (OP warm start, exact LNS windows, seed 0, the default time
budget unless ``--time-limit``) runs twice on the same voxels: without colour and with the
colour labels (visible voxels keep their matched colour). Reported: voxels, bricks
uncoloured and coloured (and the increase), components of both, colours used, CIEDE2000 of
the visible faces against the sampled colours (mean and 95th percentile: the palette's
matching error, since the layout keeps every visible voxel's matched colour), solve
seconds of both (in-process wall clock). Writes ``results.csv``, ``results.md`` and, for
bob, ``bob_<volume>.png``: the textured mesh (matplotlib) next to the coloured bricks.
"""

from __future__ import annotations

import csv
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from common import load, parser  # noqa: E402

from legocp.colour.colored import (coloured_grid, coloured_input, colour_layout,  # noqa: E402
                                   height_bands)
from legocp.colour.palette import load_palette  # noqa: E402
from legocp.layout import validate_layout  # noqa: E402
from legocp.render import render_model  # noqa: E402
from legocp.solve import solve  # noqa: E402

BOB = Path(__file__).resolve().parents[2] / "shared" / "data" / "meshes_textured" / "bob" \
    / "bob_tri.obj"
BLOCK_COLOURS = np.array([(0, 133, 43), (176, 160, 111), (95, 49, 9)], np.uint8)
COLUMNS = ("case", "recipe", "resolution", "voxels", "bricks_plain", "bricks_colour",
           "increase_percent", "components_plain", "components_colour", "colours",
           "delta_e_mean", "delta_e_p95", "seconds_plain", "seconds_colour", "split_bricks")


def diagonal_bands(solid: np.ndarray) -> np.ndarray:
    """The diagonal-band recipe of the module docstring."""
    colours = np.array([(180, 0, 0), (250, 200, 10), (30, 90, 168), (244, 244, 244)],
                       np.uint8)
    x, y, z = np.indices(solid.shape)
    rgb = colours[((x + y + z) // 6) % 4]
    rgb[~solid] = 0
    return rgb


def block_pattern(solid: np.ndarray) -> np.ndarray:
    """The 3-D block recipe of the module docstring."""
    x, y, z = np.indices(solid.shape)
    rgb = BLOCK_COLOURS[(x // 4 + y // 4 + z // 3) % 3]
    rgb[~solid] = 0
    return rgb


def run_case(name, recipe, resolution, shape, time_limit) -> dict:
    solid = shape.solid
    opts = dict(warm="op", windows="exact", seed=0, bounds=False, time_limit=time_limit)
    t = time.perf_counter()
    plain = solve(solid, **opts)
    t_plain = time.perf_counter() - t
    t = time.perf_counter()
    col = solve(solid, labels=shape.labels, **opts)
    codes, stats = colour_layout(col.layout, shape)
    t_col = time.perf_counter() - t
    validate_layout(solid, col.layout)
    row = {"case": name, "recipe": recipe, "resolution": resolution,
           "voxels": int(solid.sum()), "bricks_plain": plain.layout.n_bricks,
           "bricks_colour": col.layout.n_bricks,
           "increase_percent": round(100 * (col.layout.n_bricks / plain.layout.n_bricks - 1),
                                     1),
           "components_plain": plain.metrics["components"],
           "components_colour": col.metrics["components"], "colours": stats["colors"],
           "delta_e_mean": round(stats["delta_e_mean"], 2),
           "delta_e_p95": round(stats["delta_e_p95"], 2),
           "seconds_plain": round(t_plain, 2), "seconds_colour": round(t_col, 2),
           "split_bricks": col.metrics["colour"]["split_bricks"]}
    return row, col.layout, codes


def mesh_picture(path: Path, ax) -> None:
    """The textured mesh, each triangle in the texture colour at its centroid's UV."""
    import trimesh

    from legocp.colour.sample import _to_srgb8, load_colored_mesh

    cm = load_colored_mesh(path)
    centre = np.full((len(cm.faces), 3), 1.0 / 3.0)
    rgb = _to_srgb8(cm.colors_at(np.arange(len(cm.faces)), centre)) / 255.0
    m = trimesh.Trimesh(cm.vertices, cm.faces, process=False)
    v = m.vertices[:, [0, 2, 1]] * [1, -1, 1]  # bob's y is up: show it upright
    light = np.clip(m.face_normals[:, [0, 2, 1]] @ np.array([0.3, -0.5, 0.8]), 0, 1)
    shade = (0.45 + 0.55 * light)[:, None]
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    ax.add_collection3d(Poly3DCollection(v[cm.faces], facecolors=np.clip(rgb * shade, 0, 1),
                                         linewidths=0))
    lo, hi = v.min(axis=0), v.max(axis=0)
    c, r = (lo + hi) / 2, (hi - lo).max() / 2
    ax.set_xlim(c[0] - r, c[0] + r), ax.set_ylim(c[1] - r, c[1] + r)
    ax.set_zlim(c[2] - r, c[2] + r)
    ax.view_init(elev=25, azim=-60)
    ax.set_axis_off()


def side_by_side(path: Path, layout, codes, palette, out: Path, azimuth: float) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    bricks = render_model(layout, size=(600, 500), caption=False,
                          brick_rgb=palette.rgb_of(codes), azimuth=azimuth, elevation=25)
    fig = plt.figure(figsize=(12, 5), dpi=100)
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    mesh_picture(path, ax)
    ax.set_title("textured mesh")
    ax2 = fig.add_subplot(1, 2, 2)
    ax2.imshow(bricks)
    ax2.set_axis_off()
    ax2.set_title(f"{layout.n_bricks} bricks, {len(np.unique(codes))} colours")
    fig.tight_layout()
    fig.savefig(out)
    plt.close(fig)


def main(argv=None) -> int:
    ap = parser(__doc__, out=Path(__file__).resolve().parent / "reports" / "colour",
                resolutions="low,medium,high", time_limit=None)
    ap.add_argument("--bob-volumes", default="0.7,7,70")
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    rows = []

    def report(row):
        rows.append(row)
        print(" ".join(f"{k}={row[k]}" for k in COLUMNS), flush=True)

    current = load_palette("current")
    for litres in [float(v) for v in args.bob_volumes.split(",") if v]:
        t = time.perf_counter()
        shape = coloured_input(BOB, palette=current, volume=litres, up="y")
        sample_s = time.perf_counter() - t
        row, layout, codes = run_case("bob", "texture", f"{litres:g} L", shape,
                                      args.time_limit)
        row["sample_seconds"] = round(sample_s, 2)
        report(row)
        side_by_side(BOB, layout, codes, current, args.out / f"bob_{litres:g}L.png",
                     azimuth=-60.0 - shape.voxelization.angle)
    for name, recipe, colour in (("bunny_alessia", "height bands", height_bands),
                                 ("bunny_alessia", "diagonal bands", diagonal_bands),
                                 ("cactus", "3-D blocks", block_pattern)):
        for res in args.resolutions.split(","):
            solid, _ = load(args.data, name, res)
            shape = coloured_grid(solid, colour(solid), "bricks")
            row, layout, codes = run_case(name, recipe, res, shape, args.time_limit)
            report(row)
            if res == "medium":
                pal = load_palette("bricks")
                tag = recipe.replace(" ", "_").replace("-", "")
                render_model(layout, args.out / f"{name}_{tag}_{res}.png", size=(600, 500),
                             caption=False, brick_rgb=pal.rgb_of(codes))
    cols = list(COLUMNS) + ["sample_seconds"]
    with open(args.out / "results.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=cols, extrasaction="ignore")
        w.writeheader()
        w.writerows(rows)
    with open(args.out / "results.md", "w") as fh:
        fh.write("| " + " | ".join(COLUMNS) + " |\n|" + "---|" * len(COLUMNS) + "\n")
        for r in rows:
            fh.write("| " + " | ".join(str(r[k]) for k in COLUMNS) + " |\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
