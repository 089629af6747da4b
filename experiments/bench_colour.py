"""The cost of colour: bricks of coloured vs uncoloured layouts, colour error, time (issue 12).

Usage::

    python experiments/bench_colour.py [--data DIR] [--out experiments/reports/colour]
        [--resolutions low,medium,high] [--bob-volumes 0.7,7,70] [--time-limit S]
        [--tolerances 0,2,5,10] [--shape-tolerances DE,...] [--shapes NAME:RECIPE,...]
        [--bob OBJ] [--connect-cases N] [--choices search,fixed] [--tables no,yes]
        [--lp-bound-voxels N]

Cases
-----
* ``bob`` (CC0, ``meshes_textured/bob`` beside the BRICKS folder, or ``--bob``): the
  textured OBJ voxelized at each of ``--bob-volumes`` litres, its voxels coloured by
  sampling the texture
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
budget unless ``--time-limit``) runs on the same voxels without colour, then with the
colour labels at each colour tolerance of ``--tolerances`` (CIEDE2000, default
0,2,5,10; :mod:`legocp.colour.tolerance`: 0 keeps every visible voxel's matched colour),
for each way of choosing among the allowed colours of ``--choices``
(:data:`legocp.colour.colored.COLOUR_CHOICES`: ``search``, the windows choose; ``fixed``,
chosen once before the search) and each
visibility rule of ``--tables`` (``no``: the bottom of layer 0 stands on the table and is
not seen, the default; ``yes``: it is seen).
Reported per row: voxels, bricks uncoloured and coloured (and the increase), the
tiling-LP lower bound on the coloured bricks (``bricks_lp_bound``, :func:`colour_lp_bound`:
per layer, every voxel covered once by placements whose cells allow a common colour,
rounded up; connectivity ignored; for models of at most ``--lp-bound-voxels`` voxels), components of both, colours used, CIEDE2000 of
the seen faces against the sampled colours (mean and 95th percentile), solve wall and CPU
seconds of both (in-process), the load average, the visible voxels recoloured
(``fixed``), and, when the coloured layout has more components than the uncoloured one,
the prover's components bound on the colour classes and whether its certificate verifies
(``certified``). Writes ``results.csv``, ``results.md``,
``pareto.png`` (bricks against colour error, one curve per case) and, for bob,
``bob_<volume>.png``: the textured mesh (matplotlib) next to the coloured bricks at the
smallest and the middle tolerance.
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
from legocp.jsonio import dumps, loads_strict  # noqa: E402
from legocp.layout import validate_layout  # noqa: E402
from legocp.render import render_model  # noqa: E402
from legocp.solve import solve  # noqa: E402

#: bob's textured OBJ relative to the folder that holds the BRICKS folder (``--data``).
BOB = Path("meshes_textured") / "bob" / "bob_tri.obj"
BLOCK_COLOURS = np.array([(0, 133, 43), (176, 160, 111), (95, 49, 9)], np.uint8)
COLUMNS = ("case", "recipe", "resolution", "tolerance", "choice", "table", "voxels",
           "bricks_plain", "bricks_colour", "increase_percent", "bricks_lp_bound",
           "components_plain", "components_colour", "components_bound", "certified",
           "colours", "delta_e_mean", "delta_e_p95", "seconds_plain", "seconds_colour",
           "cpu_plain", "cpu_colour", "load", "recoloured", "split_bricks")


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


def plain_solve(solid, time_limit):
    """The uncoloured solve of a case: ``(result, (wall, cpu) seconds)``."""
    t, c = time.perf_counter(), time.process_time()
    plain = solve(solid, warm="op", windows="exact", seed=0, bounds=False,
                  time_limit=time_limit, physics=None)
    return plain, (time.perf_counter() - t, time.process_time() - c)


def colour_lp_bound(solid, masks) -> int:
    """A lower bound on the bricks of every coloured layout (connectivity ignored): per
    layer, the tiling LP's optimum over the placements whose cells allow a common colour
    (every cell covered once, ``0 <= x <= 1``, HiGHS), rounded up, summed over the layers
    (bricks are one layer high, so the layers are independent)."""
    import scipy.sparse as sp
    from scipy.optimize import linprog

    from legocp.exact.placements import enumerate_placements
    from legocp.layout import expand_cells

    total = 0
    for z in range(solid.shape[2]):
        layer = solid[:, :, z:z + 1]
        n = int(layer.sum())
        if not n:
            continue
        rows = enumerate_placements(layer, labels=np.ascontiguousarray(masks[:, :, z:z + 1]))
        idx = np.full(layer.shape, -1, np.int64)
        idx[layer] = np.arange(n)
        b, x, y, zz = expand_cells(rows)
        a = sp.csr_matrix((np.ones(len(b)), (idx[x, y, zz], b)), shape=(n, len(rows)))
        r = linprog(np.ones(len(rows)), A_eq=a, b_eq=np.ones(n), bounds=(0, 1),
                    method="highs")
        if r.status != 0:
            raise RuntimeError(f"layer {z}: the tiling LP did not solve ({r.message})")
        total += int(np.ceil(r.fun - 1e-6))
    return total


def run_case(name, recipe, resolution, shape, time_limit, plain, t_plain,
             tolerance=0.0, lp_voxels: int = 0) -> tuple[dict, object, np.ndarray]:
    import os

    solid = shape.solid
    t, c = time.perf_counter(), time.process_time()
    col = solve(solid, labels=shape.search_colour(), warm="op", windows="exact", seed=0,
                bounds=False, time_limit=time_limit, physics=None)
    codes, stats = colour_layout(col.layout, shape)
    t_col, c_col = time.perf_counter() - t, time.process_time() - c
    lp = colour_lp_bound(solid, shape.masks) if int(solid.sum()) <= lp_voxels else ""
    validate_layout(solid, col.layout)
    comps = col.metrics["components"]
    bound, certified = "", ""
    if comps > plain.metrics["components"]:  # did colour force it? ask the prover
        bound, certified = certify(shape)
    tol = shape.info.get("tolerance", {})
    row = {"case": name, "recipe": recipe, "resolution": resolution,
           "tolerance": tolerance, "choice": tol.get("choice", "") if tolerance else "",
           "table": "seen" if shape.info.get("table") else "not seen",
           "voxels": int(solid.sum()), "bricks_lp_bound": lp,
           "bricks_plain": plain.layout.n_bricks, "bricks_colour": col.layout.n_bricks,
           "increase_percent": round(100 * (col.layout.n_bricks / plain.layout.n_bricks - 1),
                                     1),
           "components_plain": plain.metrics["components"], "components_colour": comps,
           "components_bound": bound, "certified": certified, "colours": stats["colors"],
           "delta_e_mean": round(stats["delta_e_mean"], 2),
           "delta_e_p95": round(stats["delta_e_p95"], 2),
           "seconds_plain": round(t_plain[0], 2), "seconds_colour": round(t_col, 2),
           "cpu_plain": round(t_plain[1], 2), "cpu_colour": round(c_col, 2),
           "load": round(os.getloadavg()[0], 1),
           "recoloured": tol.get("recoloured", 0),
           "split_bricks": col.metrics["colour"]["split_bricks"]}
    return row, col.layout, codes


def certify(shape, time_limit: float = 60.0) -> tuple[int, bool]:
    """The prover's components bound on the colour classes, and whether the certificate
    it makes verifies (:func:`legocp.certificate.verify_certificate`)."""
    from legocp.certificate import certificate_document, verify_certificate
    from legocp.colour.certify import colour_record
    from legocp.prove import prove

    res = prove(shape.solid, colour=shape.search_colour(), colour_names=shape.colour_names(),
                time_limit=time_limit)
    if not res.unbuildable:
        return res.component_bound, False
    doc = loads_strict(dumps(certificate_document(shape.solid, res,
                                                  colour=colour_record(shape))))
    rep = verify_certificate(doc, shape.solid, colour=shape.search_colour(),
                             colour_names=shape.colour_names())
    return res.component_bound, bool(rep["valid"])


def with_tolerance(shape, tolerance, choice="search", table=False):
    """The same coloured shape with the allowed colours of ``tolerance``, chosen by
    ``choice``, under the visibility rule ``table``."""
    out = coloured_grid(shape.solid, shape.rgb, shape.palette, tolerance=tolerance,
                        colour_choice=choice, table=table)
    out.voxelization = shape.voxelization
    return out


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


def side_by_side(path: Path, views, palette, out: Path, azimuth: float) -> None:
    """The textured mesh next to the coloured bricks of each ``(title, layout, codes)``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(6 * (1 + len(views)), 5), dpi=100)
    ax = fig.add_subplot(1, 1 + len(views), 1, projection="3d")
    mesh_picture(path, ax)
    ax.set_title("textured mesh")
    for i, (title, layout, codes) in enumerate(views):
        bricks = render_model(layout, size=(600, 500), caption=False,
                              brick_rgb=palette.rgb_of(codes), azimuth=azimuth,
                              elevation=25)
        ax2 = fig.add_subplot(1, 1 + len(views), 2 + i)
        ax2.imshow(bricks)
        ax2.set_axis_off()
        ax2.set_title(f"{title}: {layout.n_bricks} bricks, {len(np.unique(codes))} colours")
    fig.tight_layout()
    fig.savefig(out)
    plt.close(fig)


def pareto_plot(rows, out: Path) -> None:
    """Bricks over the uncoloured layout against the mean CIEDE2000, a curve per case,
    each point labelled by its tolerance."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(13, 5.5), dpi=100)
    cases = {}
    many_choices = len({r["choice"] for r in rows if r["choice"]}) > 1
    many_tables = len({r["table"] for r in rows}) > 1
    for r in rows:  # a tolerance-0 row starts the curve of every choice
        same = [q["choice"] for q in rows if q["choice"] and q["case"] == r["case"]
                and q["recipe"] == r["recipe"] and q["resolution"] == r["resolution"]]
        for ch in ([r["choice"]] if r["choice"] else sorted(set(same)) or [""]):
            cases.setdefault((r["case"], r["recipe"], r["resolution"], ch, r["table"]),
                             []).append(r)
    for (case, recipe, res, ch, table), rs in cases.items():
        bob = case == "bob"
        ax = axes[0] if bob else axes[1]
        rs = sorted(rs, key=lambda r: r["tolerance"])
        x = [r["increase_percent"] for r in rs]
        y = [r["delta_e_mean"] for r in rs]
        label = f"{case} {res}" if bob else f"{case} {recipe} {res}"
        label += (f", {ch}" if many_choices else "") + (f", table {table}" if many_tables
                                                        else "")
        line, = ax.plot(x, y, "o-", label=label)
        for r, xi, yi in zip(rs, x, y):
            ax.annotate(f"{r['tolerance']:g}", (xi, yi), textcoords="offset points",
                        xytext=(4, 4), fontsize=8, color=line.get_color())
    for ax, title in zip(axes, ("bob (texture, palette current)",
                                "BRICKS shapes (palette colours, palette bricks)")):
        ax.set_xlabel("bricks over the uncoloured layout (%)")
        ax.set_ylabel("CIEDE2000 of visible faces, mean")
        ax.set_title(title + "\npoints labelled by --colour-tolerance", fontsize=10)
        ax.grid(alpha=0.3)
        if ax.lines:
            ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out)
    plt.close(fig)


def connect_cases(n: int, out: Path) -> dict:
    """Small coloured shapes that the colour classes let be connected: how many the
    default solve leaves disconnected.

    Seeds 0..n-1 draw a box of 3-6 x 3-6 x 2-3 voxels with 5, 15 or 30 % of them removed
    and 2 x 2 colour patches of 2 or 3 colours; shapes of one island whose exact
    whole-island model (:func:`legocp.prove.prove` on the colour classes) finds a
    connected coloured layout are solved with the defaults (OP, exact windows, seed 0).
    """
    from legocp.colour import colour_labels
    from legocp.prove import prove
    from legocp.regions import island_labels

    checked = disconnected = 0
    for seed in range(n):
        rng = np.random.default_rng(seed)
        holes, classes = (0.05, 0.15, 0.3)[seed % 3], 2 + seed % 2
        solid = rng.random((int(rng.integers(3, 7)), int(rng.integers(3, 7)),
                            int(rng.integers(2, 4)))) >= holes
        if not solid.any() or island_labels(solid)[0] != 1:
            continue
        coarse = rng.integers(0, classes, (4, 4, solid.shape[2]))
        index = coarse[np.arange(solid.shape[0]) // 2][:, np.arange(solid.shape[1]) // 2]
        labels = colour_labels(solid, index.astype(np.int32))
        res = prove(solid, colour=labels, time_limit=10)
        if res.component_bound > 1 or res.layout is None:
            continue
        r = solve(solid, warm="op", windows="exact", labels=labels, seed=0, physics=None,
                  bounds=False)
        checked += 1
        disconnected += r.metrics["components"] > 1
    row = {"seeds": n, "connectable": checked, "disconnected": disconnected}
    out.write_text("| seeds | connectable in colour | left disconnected |\n|---|---|---|\n"
                   f"| {n} | {checked} | {disconnected} |\n")
    return row


def main(argv=None) -> int:
    ap = parser(__doc__, out=Path(__file__).resolve().parent / "reports" / "colour",
                resolutions="low,medium,high", time_limit=None)
    ap.add_argument("--bob-volumes", default="0.7,7,70")
    ap.add_argument("--bob", type=Path, default=None,
                    help="bob's textured OBJ (default: meshes_textured/bob/bob_tri.obj "
                         "beside the --data folder)")
    ap.add_argument("--tolerances", default="0,2,5,10",
                    help="colour tolerances (CIEDE2000) to run, comma-separated")
    ap.add_argument("--shape-tolerances", default=None,
                    help="tolerances for the BRICKS cases (default: --tolerances)")
    ap.add_argument("--connect-cases", type=int, default=0, metavar="N",
                    help="also the small random connectability check over N seeds "
                         "(connect.md)")
    ap.add_argument("--shapes", default="bunny_alessia:height,bunny_alessia:diagonal,"
                    "cactus:blocks", help="BRICKS cases (name:recipe); empty for none")
    ap.add_argument("--choices", default="search",
                    help="who chooses among the allowed colours (search, fixed)")
    ap.add_argument("--tables", default="no",
                    help="is the bottom of layer 0 seen (no, yes), comma-separated")
    ap.add_argument("--lp-bound-voxels", type=int, default=20000, metavar="N",
                    help="the coloured tiling-LP bound for models up to N voxels")
    args = ap.parse_args(argv)
    choices = [v for v in args.choices.split(",") if v]
    tables = [v == "yes" for v in args.tables.split(",") if v]

    def variants(tolerance):
        """(choice, table) pairs at a tolerance: the choice matters only above 0."""
        return [(ch, tb) for ch in (choices if tolerance > 0 else choices[:1])
                for tb in tables]

    args.out.mkdir(parents=True, exist_ok=True)
    tolerances = [float(v) for v in args.tolerances.split(",") if v]
    shape_tolerances = tolerances if args.shape_tolerances is None else \
        [float(v) for v in args.shape_tolerances.split(",") if v]
    rows = []

    def report(row):
        rows.append(row)
        print(" ".join(f"{k}={row[k]}" for k in COLUMNS), flush=True)

    current = load_palette("current")
    bob = args.bob or Path(args.data).resolve().parent / BOB
    for litres in [float(v) for v in args.bob_volumes.split(",") if v]:
        t = time.perf_counter()
        shape = coloured_input(bob, palette=current, volume=litres, up="y")
        sample_s = time.perf_counter() - t
        plain, t_plain = plain_solve(shape.solid, args.time_limit)
        views = []
        for de in tolerances:
            for choice, table in variants(de):
                row, layout, codes = run_case("bob", "texture", f"{litres:g} L",
                                              with_tolerance(shape, de, choice, table),
                                              args.time_limit, plain, t_plain, de,
                                              args.lp_bound_voxels)
                row["sample_seconds"] = round(sample_s, 2)
                report(row)
                if (choice, table) == variants(de)[0]:
                    views.append((f"tolerance {de:g}", layout, codes))
        keep = [views[0]] + ([views[len(views) // 2]] if len(views) > 1 else [])
        side_by_side(bob, keep, current, args.out / f"bob_{litres:g}L.png",
                     azimuth=-60.0 - shape.voxelization.angle)
    recipes = {"height": ("height bands", height_bands),
               "diagonal": ("diagonal bands", diagonal_bands),
               "blocks": ("3-D blocks", block_pattern)}
    for item in [v for v in args.shapes.split(",") if v]:
        name, key = item.split(":")
        recipe, colour = recipes[key]
        for res in args.resolutions.split(","):
            solid, _ = load(args.data, name, res)
            base = coloured_grid(solid, colour(solid), "bricks")
            plain, t_plain = plain_solve(solid, args.time_limit)
            for de, (choice, table) in [(de, v) for de in shape_tolerances
                                        for v in variants(de)]:
                row, layout, codes = run_case(name, recipe, res,
                                              with_tolerance(base, de, choice, table),
                                              args.time_limit, plain, t_plain, de,
                                              args.lp_bound_voxels)
                report(row)
                if res == "medium" and de == shape_tolerances[0] and \
                        (choice, table) == variants(de)[0]:
                    pal = load_palette("bricks")
                    tag = recipe.replace(" ", "_").replace("-", "")
                    render_model(layout, args.out / f"{name}_{tag}_{res}.png",
                                 size=(600, 500), caption=False, brick_rgb=pal.rgb_of(codes))
    cols = list(COLUMNS) + ["sample_seconds"]
    with open(args.out / "results.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=cols, extrasaction="ignore")
        w.writeheader()
        w.writerows(rows)
    with open(args.out / "results.md", "w") as fh:
        fh.write("| " + " | ".join(COLUMNS) + " |\n|" + "---|" * len(COLUMNS) + "\n")
        for r in rows:
            fh.write("| " + " | ".join(str(r[k]) for k in COLUMNS) + " |\n")
    if rows:
        pareto_plot(rows, args.out / "pareto.png")
    if args.connect_cases:
        print(connect_cases(args.connect_cases, args.out / "connect.md"), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
