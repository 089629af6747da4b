"""Hollow models (--hollow K): the validator's optional voxels, supports, the driver."""

import json

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from strategies import voxel_grids

from legocp.graphs import components
from legocp.hollow import (column_edges, connect_columns, connect_supports, hollow_from_solid,
                           solve_hollow, stitch_edges, support_columns)
from legocp.layout import Layout, LayoutError, validate_layout
from legocp.shell import hollow
from legocp.solve import solve


def _check(voxels, k, result):
    """Mandatory voxels covered exactly once, optional ones at most once, nothing else."""
    shell, interior = hollow(voxels, k)
    validate_layout(voxels, result.layout, optional=interior)
    own = result.layout.owner
    assert (own[shell] >= 0).all()
    assert not (own[~voxels] >= 0).any()
    h = result.metrics["hollow"]
    assert h["shell_voxels"] == int(shell.sum())
    assert h["support_voxels"] == int((own[interior] >= 0).sum())
    assert h["built_voxels"] == h["shell_voxels"] + h["support_voxels"]


# --- the validator's optional cells -----------------------------------------------------


def test_validator_optional_cells_may_stay_empty_but_not_be_covered_twice():
    vox = np.ones((2, 1, 1), dtype=bool)
    opt = np.zeros_like(vox)
    opt[1, 0, 0] = True
    one = Layout.from_bricks(vox.shape, [[0, 0, 0, 1, 1]])
    validate_layout(vox, one, optional=opt)  # the optional cell left empty
    with pytest.raises(LayoutError, match="filled but not covered"):
        validate_layout(vox, one)  # without the mask it is mandatory
    both = Layout.from_bricks(vox.shape, [[0, 0, 0, 2, 1]])
    validate_layout(vox, both, optional=opt)  # ... or covered once
    twice = Layout.from_bricks(vox.shape, [[0, 0, 0, 2, 1], [1, 0, 0, 1, 1]])
    with pytest.raises(LayoutError, match="covered more than once"):
        validate_layout(vox, twice, optional=opt)


def test_validator_mandatory_cells_exactly_once_and_nothing_outside():
    vox = np.zeros((3, 1, 1), dtype=bool)
    vox[:2] = True
    opt = np.zeros_like(vox)
    opt[1, 0, 0] = True
    with pytest.raises(LayoutError, match="filled but not covered"):
        validate_layout(vox, Layout.from_bricks(vox.shape, [[1, 0, 0, 1, 1]]), optional=opt)
    with pytest.raises(LayoutError, match="covered but empty"):
        validate_layout(vox, Layout.from_bricks(vox.shape, [[0, 0, 0, 3, 1]]), optional=opt)
    with pytest.raises(LayoutError, match="optional mask"):
        validate_layout(vox, Layout.from_bricks(vox.shape, [[0, 0, 0, 2, 1]]),
                        optional=opt[:2])


# --- columns ------------------------------------------------------------------------------


def test_column_edges_need_free_cells_all_the_way():
    lab = -np.ones((1, 1, 5), dtype=int)
    lab[0, 0, 0], lab[0, 0, 4] = 0, 1
    free = lab < 0
    assert column_edges(lab, free).tolist() == [[0, 1, 0, 0, 0, 4]]
    free[0, 0, 2] = False  # an empty cell in the way: no column
    assert len(column_edges(lab, free)) == 0
    lab[0, 0, 4] = 0  # the same component at both ends: nothing to join
    assert len(column_edges(lab, lab < 0)) == 0


def test_connect_columns_span_the_components_with_the_shortest_columns():
    lab = -np.ones((2, 1, 6), dtype=int)
    lab[0, 0, 0], lab[0, 0, 5] = 0, 1  # a column of 4 free cells joins 0 and 1
    lab[1, 0, 0], lab[1, 0, 2] = 0, 1  # a column of 1 joins them too: the one chosen
    lab[1, 0, 5] = 2  # 2 is joined to 1 by a column of 2
    cols = connect_columns(lab, lab < 0)
    assert sorted(cols.tolist()) == [[1, 0, 0, 2], [1, 0, 2, 5]]


def test_stitches_join_adjacent_components_under_and_over_them():
    lab = -np.ones((3, 2, 3), dtype=int)
    lab[0, 0, 1], lab[1, 0, 1], lab[2, 0, 1] = 0, 1, 1  # one layer: 0 | 1 1
    edges = stitch_edges(lab, lab < 0)
    # under and over the one pair of different components, along x
    assert sorted(edges.tolist()) == [[0, 1, 0, 0, 0, 2, 1], [0, 1, 0, 0, 2, 2, 1]]
    free = lab < 0
    free[1, 0, 0] = False  # one cell of the stitch below taken: only the one above
    assert stitch_edges(lab, free).tolist() == [[0, 1, 0, 0, 2, 2, 1]]


@given(st.integers(0, 2**32 - 1))
@settings(max_examples=40, deadline=None)
def test_connect_supports_are_legal_bricks_that_never_split_a_component(seed):
    """Random 1x1 layouts in a box, the rest free: the support bricks lie on free cells,
    never overlap, and the layout with them has no more components (each joins the two
    it was chosen for)."""
    rng = np.random.default_rng(seed)
    shape = tuple(int(v) for v in rng.integers(2, 6, size=3))
    covered = rng.random(shape) < 0.35
    lay = Layout.from_bricks(shape, [[x, y, z, 1, 1] for x, y, z in np.argwhere(covered)])
    before = components(lay)[0] if lay.n_bricks else 0
    from legocp.hollow import _voxel_labels

    sup, n = connect_supports(_voxel_labels(lay), ~covered, rng)
    assert n <= max(before - 1, 0) and (n > 0) == (len(sup) > 0)
    both = Layout.from_bricks(shape, np.vstack([lay.bricks, sup]).astype(np.int64))
    assert int((both.owner >= 0).sum()) == int(covered.sum() + (sup[:, 3] * sup[:, 4]).sum())
    if lay.n_bricks:
        assert components(both)[0] <= before
        assert components(both)[0] < before or len(sup) == 0


def test_box_roof_one_layer_thick_is_stitched_not_propped():
    """A 22 x 22 x 10 box at K=1: its floor and roof are one layer thick, too wide for a
    brick to reach a wall, so they need support; stitches (1x2 bricks under or over the
    seams) join them in the layers next to them, where columns would rise 8 layers."""
    box = np.ones((22, 22, 10), dtype=bool)
    r = solve_hollow(box, 1, seed=0, bounds=False, physics=False)
    _check(box, 1, r)
    shell, interior = hollow(box, 1)
    used = np.argwhere((r.layout.owner >= 0) & interior)
    assert len(used) and set(used[:, 2].tolist()) <= {1, 8}


def test_support_column_goes_down_to_the_covered_voxel_below():
    vox = np.zeros((1, 1, 5), dtype=bool)
    vox[0, 0, [0, 4]] = True
    lay = Layout.from_bricks(vox.shape, [[0, 0, 0, 1, 1], [0, 0, 4, 1, 1]])
    free = ~vox
    assert support_columns(lay, np.array([1]), free).tolist() == [[0, 0, 0, 4]]
    assert len(support_columns(lay, np.array([0]), free)) == 0  # on the table


def test_solid_layout_hollowed_keeps_bricks_that_reach_the_shell():
    box = np.ones((5, 5, 5), dtype=bool)
    shell, interior = hollow(box, 1)
    lay = Layout.from_bricks(box.shape, [[x, y, z, 1, 1] for x, y, z in np.argwhere(box)])
    h = hollow_from_solid(lay, shell)
    assert h.layout.n_bricks == int(shell.sum())
    validate_layout(box, h.layout, optional=interior)


# --- the driver ---------------------------------------------------------------------------


def test_box_at_k1_builds_exactly_its_surface_layer_plus_supports():
    box = np.ones((8, 7, 6), dtype=bool)
    r = solve_hollow(box, 1, seed=1, max_windows=20, bounds=False)
    _check(box, 1, r)
    assert r.metrics["components"] == 1
    assert r.metrics["hollow"]["shell_voxels"] == 8 * 7 * 6 - 6 * 5 * 4


def test_wide_box_shell_falls_apart_alone_and_is_connected_with_supports():
    """A 20 x 20 roof one layer thick (K=1) cannot be held by its rim alone (bricks are at
    most 8 long); OP and windows on the shell leave it in pieces, the supports join it."""
    box = np.ones((20, 20, 5), dtype=bool)
    shell, _ = hollow(box, 1)
    alone = solve(shell, windows="exact", seed=0, max_windows=30, bounds=False)
    assert alone.metrics["components"] > 1
    r = solve_hollow(box, 1, seed=0, max_windows=30, bounds=False)
    _check(box, 1, r)
    assert r.metrics["components"] == 1
    assert r.metrics["hollow"]["support_voxels"] > 0


def test_two_boxes_joined_by_a_neck_come_out_connected():
    vox = np.zeros((26, 8, 8), dtype=bool)
    vox[0:8], vox[18:26] = True, True
    vox[8:18, 2:6, 2:6] = True  # the solid neck
    for mode in ("shell", "solid", "pruned", "best"):
        r = solve_hollow(vox, 1, seed=0, max_windows=30, bounds=False, warm_mode=mode)
        _check(vox, 1, r)
        assert r.metrics["components"] == 1, mode


def test_a_shape_that_cannot_be_connected_gets_the_bound_and_the_proof():
    """Two separate boxes: no support joins them; the bounds say the two components are
    unavoidable (the solid's islands), as for a solid."""
    vox = np.zeros((14, 6, 5), dtype=bool)
    vox[0:6], vox[8:14] = True, True
    r = solve_hollow(vox, 1, seed=0, max_windows=10, prove_time=5.0)
    _check(vox, 1, r)
    assert r.metrics["components"] == 2
    assert r.metrics["bounds"]["components"] == 2 and r.metrics["bounds"]["unavoidable"]


def test_windows_none_is_still_legal_and_records_the_warm_start():
    box = np.ones((12, 12, 5), dtype=bool)
    for objective, warm in (("voxels", "shell"), ("bricks", "pruned")):
        r = solve_hollow(box, 2, windows="none", bounds=False, objective=objective)
        _check(box, 2, r)
        assert r.metrics["hollow"]["warm_chosen"] == warm
        assert r.metrics["hollow"]["objective"] == objective


def test_voxels_objective_builds_the_shell_and_the_supports_connectivity_needs():
    """The default objective (components, failures, voxels, bricks): a box at K=1 builds
    at most 1.15 x its shell's voxels; the bricks objective, where supports are free,
    keeps more interior voxels."""
    box = np.ones((10, 10, 6), dtype=bool)
    r = solve_hollow(box, 1, seed=0, max_windows=20, bounds=False)
    _check(box, 1, r)
    h = r.metrics["hollow"]
    assert r.metrics["components"] == 1
    assert h["built_voxels"] <= 1.15 * h["shell_voxels"]
    b = solve_hollow(box, 1, seed=0, max_windows=20, bounds=False, objective="bricks")
    _check(box, 1, b)
    assert b.metrics["hollow"]["built_voxels"] > h["built_voxels"]


def test_voxels_objective_with_interior_windows_does_not_add_free_supports():
    box = np.ones((10, 10, 6), dtype=bool)
    r = solve_hollow(box, 1, seed=0, max_windows=20, bounds=False, interior_windows=True,
                     window_time=0.2)
    _check(box, 1, r)
    h = r.metrics["hollow"]
    plain = solve_hollow(box, 1, seed=0, max_windows=20, bounds=False)
    assert r.metrics["components"] == 1
    assert h["built_voxels"] <= plain.metrics["hollow"]["built_voxels"]


def test_bad_arguments():
    box = np.ones((4, 4, 4), dtype=bool)
    with pytest.raises(ValueError, match="thickness"):
        solve_hollow(box, 0)
    with pytest.raises(ValueError, match="warm start"):
        solve_hollow(box, 1, warm_mode="nope")
    with pytest.raises(ValueError, match="windows"):
        solve_hollow(box, 1, windows="heuristic")
    with pytest.raises(ValueError, match="objective"):
        solve_hollow(box, 1, objective="plastic")


def test_stable_supports_a_wide_roof():
    """A roof one layer thick over an empty interior: the shell's own layout leaves roof
    bricks hanging (unstable: nothing holds them); ``stable`` gives one that stands on a
    table per the force analysis."""
    from legocp.physics import analyze

    box = np.ones((18, 18, 4), dtype=bool)
    shell, _ = hollow(box, 1)
    alone = solve(shell, windows="exact", seed=0, max_windows=20, bounds=False)
    assert analyze(alone.layout, support="table").stable is False
    r = solve_hollow(box, 1, seed=0, max_windows=20, bounds=False, stable=True)
    _check(box, 1, r)
    assert r.metrics["components"] == 1
    assert r.metrics["hollow"]["stable"] is True
    assert analyze(r.layout, support="table").stable



def test_stable_layout_that_stands_costs_one_analysis():
    """The stand phase runs on the final bricks: a layout that stands is analysed once
    (no columns, no re-bonding)."""
    box = np.ones((6, 6, 4), dtype=bool)  # every voxel within 2 of the outside: no interior
    r = solve_hollow(box, 2, seed=0, max_windows=10, bounds=False, stable=True)
    _check(box, 2, r)
    h = r.metrics["hollow"]
    assert h["interior_voxels"] == 0 and h["stable"] is True
    assert h["analyses"] == 1 and h["columns"] == 0 and h["repair"] is None
    assert h["stand_seconds"] >= 0

@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(voxel_grids(max_side=7, max_height=5))
def test_every_hollow_layout_passes_the_validator(vox):
    for k in (1, 2):
        for objective in ("voxels", "bricks"):
            r = solve_hollow(vox, k, seed=0, max_windows=3, bounds=False,
                             objective=objective)
            _check(vox, k, r)
            # supports never disconnect what the shell's own layout connected
            assert r.metrics["components"] == components(r.layout)[0]


# --- command line and layout file ------------------------------------------------------


def test_cli_hollow_layout_file_is_read_back_by_render_export_analyze(tmp_path, capsys):
    from legocp.cli import EXIT_BAD_INPUT, EXIT_OK, main
    from legocp.layout import read_layout
    from legocp.source import load_layout

    box = np.ones((10, 9, 6), dtype=bool)
    src = tmp_path / "box.npy"
    np.save(src, box)
    out = tmp_path / "h.json"
    assert main(["solve", str(src), "--hollow", "1", "--hollow-warm", "shell",
                 "--max-windows", "5", "--no-bounds", "--quiet", "--json",
                 "--out", str(out)]) == EXIT_OK
    line = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert line["hollow"]["k"] == 1 and line["components"] == 1
    layout, doc = read_layout(out)
    assert doc["hollow"] == {"k": 1}
    assert not layout.voxels().all()  # the shell and a few supports, not the box
    loaded = load_layout(out)  # checked with the interior optional
    assert (loaded.voxels == layout.voxels()).all()  # readers get the solid built
    assert main(["export", str(out), "--ldraw", str(tmp_path / "h.ldr")]) == EXIT_OK
    assert main(["render", str(out), "--layers", str(tmp_path / "layers")]) == EXIT_OK
    # the same bricks claimed as a solid layout are not a layout of the box
    doc.pop("hollow")
    (tmp_path / "solid.json").write_text(json.dumps(doc))
    assert main(["render", str(tmp_path / "solid.json"), "--out",
                 str(tmp_path / "x.png")]) == EXIT_BAD_INPUT
    assert "filled but not covered" in capsys.readouterr().err
    assert main(["solve", str(src), "--hollow", "1", "--warm", "random",
                 "--quiet"]) == EXIT_BAD_INPUT
    with pytest.raises(SystemExit) as exc:
        main(["solve", str(src), "--hollow", "0", "--quiet"])
    assert exc.value.code == EXIT_BAD_INPUT


def test_bench_hollow_method_on_a_bricks_model(bricks_dir):
    """``legocp bench --methods op+hollow2``: the job solves the hollow model and its
    record carries the hollow statistics."""
    from legocp.bench.jobs import HOLLOW_METHODS, METHODS, make_jobs, run_job

    assert set(HOLLOW_METHODS) <= set(METHODS)
    (job,) = make_jobs(bricks_dir, models=["kitten"], resolutions=["low"],
                       methods=["op+hollow2"], runs=1, time_limit=0.2)
    rec = run_job(job.spec())
    assert rec["status"] == "ok" and rec["hollow"]["k"] == 2
    assert rec["components"] == 1
    assert rec["voxels"] == rec["hollow"]["built_voxels"]


def test_cli_render_cut_shows_the_supports(tmp_path, capsys):
    """``legocp render LAYOUT --cut [x|y]``: the section view of a hollow layout."""
    from legocp.cli import EXIT_BAD_INPUT, EXIT_OK, main
    from legocp.hollow import cut_open
    from legocp.layout import read_layout

    box = np.ones((12, 10, 6), dtype=bool)
    src = tmp_path / "box.npy"
    np.save(src, box)
    out = tmp_path / "h.json"
    assert main(["solve", str(src), "--hollow", "1", "--max-windows", "5", "--no-bounds",
                 "--quiet", "--out", str(out)]) == EXIT_OK
    for axis in ("x", "y"):
        png = tmp_path / f"cut_{axis}.png"
        assert main(["render", str(out), "--cut", axis, "--out", str(png),
                     "--size", "320x240"]) == EXIT_OK
        assert png.stat().st_size > 0
    assert main(["render", str(out), "--cut", "--layers", str(tmp_path / "cut_layers"),
                 "--size", "320x240"]) == EXIT_OK
    assert (tmp_path / "cut_layers" / "layer_000.png").exists()
    capsys.readouterr()
    with pytest.raises(SystemExit) as exc:
        main(["render", str(out), "--cut", "z", "--out", str(tmp_path / "z.png")])
    assert exc.value.code == EXIT_BAD_INPUT
    # the half: bricks wholly below the middle, supports (interior cells) flagged
    layout, _ = read_layout(out)
    _, interior = hollow(box, 1)
    half, rgb = cut_open(layout, interior, axis=1)
    assert 0 < half.n_bricks < layout.n_bricks
    assert (half.bricks[:, 1] + half.bricks[:, 4] <= 5).all()
    uses = np.array([interior[x:x + sx, y:y + sy, z].any() for x, y, z, sx, sy in
                     half.bricks.tolist()])
    assert (rgb[uses] == np.array([254, 138, 24])).all()
    assert (rgb[~uses] == np.array([160, 165, 169])).all()


def test_cli_hollow_stable_supports_a_wide_flat_roof(tmp_path, capsys):
    """The issue's case on the command line: ``--hollow 1`` alone may leave the roof
    hanging; ``--hollow 1 --stable`` gives a layout the force analysis finds standing."""
    from legocp.cli import EXIT_OK, main
    from legocp.physics import analyze
    from legocp.layout import read_layout

    box = np.ones((18, 18, 4), dtype=bool)
    src = tmp_path / "roof.npy"
    np.save(src, box)
    out = tmp_path / "s.json"
    assert main(["solve", str(src), "--hollow", "1", "--stable", "--max-windows", "20",
                 "--no-bounds", "--quiet", "--json", "--out", str(out)]) == EXIT_OK
    line = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert line["hollow"]["stable"] is True and line["components"] == 1
    layout, _ = read_layout(out)
    validate_layout(box, layout, optional=hollow(box, 1)[1])
    assert analyze(layout, support="table").stable


def test_cli_stable_that_cannot_stand_exits_with_its_own_code(tmp_path, capsys):
    """A one-stud foot under a wide arm: no layout stands on a table. ``--stable`` says why
    in the JSON (stable_search "impossible") and exits EXIT_UNSTABLE (5), not 0; without
    ``--stable`` the same layout is a success (0)."""
    from legocp.cli import EXIT_OK, EXIT_UNSTABLE, main

    vox = np.zeros((12, 3, 5), dtype=bool)
    vox[0, 1, :] = True  # a one-stud post
    vox[:, :, 3:] = True  # under a 12 x 3 arm two layers thick
    src = tmp_path / "arm.npy"
    np.save(src, vox)
    args = ["solve", str(src), "--hollow", "1", "--max-windows", "5", "--no-bounds",
            "--quiet", "--json"]
    assert main(args + ["--stable", "--stable-time", "2"]) == EXIT_UNSTABLE
    captured = capsys.readouterr()
    line = json.loads(captured.out.strip().splitlines()[-1])
    assert line["components"] == 1 and line["stable"] is False
    assert line["stable_search"]["result"] == "impossible"
    assert "does not stand" in captured.err
    assert main(args) == EXIT_OK
    line = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert line["hollow"]["objective"] == "voxels" and "mass_g" in line
    args[args.index("--hollow") + 2:args.index("--hollow") + 2] = ["--hollow-objective",
                                                                   "bricks"]
    assert main(args) == EXIT_OK
    assert json.loads(capsys.readouterr().out.strip().splitlines()[-1])["hollow"][
        "objective"] == "bricks"


# --- the hollow brick bound (legocp.bounds, optional=) -------------------------------------


def _fewest_bricks_2d(mask, opt):
    """Exhaustive: the fewest bricks covering ``mask & ~opt`` exactly once and ``opt`` at
    most once (one layer, every legal placement inside ``mask``)."""
    from legocp.bricks import FOOTPRINTS

    X, Y = mask.shape
    pls = [frozenset((x + i, y + j) for i in range(sx) for j in range(sy))
           for sx, sy in FOOTPRINTS for x in range(X - sx + 1) for y in range(Y - sy + 1)
           if mask[x:x + sx, y:y + sy].all()]
    mand = [tuple(c) for c in np.argwhere(mask & ~opt).tolist()]
    best = [len(mand)]

    def rec(used, k):
        if k >= best[0]:
            return
        left = [c for c in mand if c not in used]
        if not left:
            best[0] = k
            return
        for p in pls:
            if left[0] in p and not (p & used):
                rec(used | p, k + 1)

    rec(frozenset(), 0)
    return best[0]


@settings(max_examples=40, deadline=None)
@given(st_seed=__import__("hypothesis").strategies.integers(0, 2**32 - 1))
def test_hollow_bound_is_exact_on_tiny_layers_and_the_fast_one_below(st_seed):
    from legocp.bounds import brick_lower_bound

    rng = np.random.default_rng(st_seed)
    X, Y = int(rng.integers(1, 5)), int(rng.integers(1, 6))
    mask = rng.random((X, Y)) < 0.85
    opt = mask & (rng.random((X, Y)) < 0.4)
    best = _fewest_bricks_2d(mask, opt)
    full = brick_lower_bound(mask[:, :, None], optional=opt[:, :, None])
    fast = brick_lower_bound(mask[:, :, None], fast=True, optional=opt[:, :, None])
    assert fast["bound"] <= best
    assert full["bound"] <= best
    if full["optimal_layers"] == full["layers"]:  # CP-SAT proved every region
        assert full["bound"] == best


def test_hollow_bound_examples():
    from legocp.bounds import brick_lower_bound, lp_bound, min_tiling

    # a 1 x 8 strip whose second row is optional: one 2x8 brick, not a 1x8 ... still one
    strip = np.ones((2, 8, 1), dtype=bool)
    opt = np.zeros_like(strip)
    opt[1] = True
    assert brick_lower_bound(strip, optional=opt)["bound"] == 1
    # a ring of mandatory cells around an optional core: the core lets 2x bricks in
    sq = np.ones((4, 4), dtype=bool)
    core = np.zeros_like(sq)
    core[1:3, 1:3] = True
    assert min_tiling(sq & ~core) == (4, True)  # the ring alone: 4 bricks
    assert min_tiling(sq, optional=core) == (2, True)  # two 2x4 bricks over the core
    assert lp_bound(sq, optional=core) == 2
    assert brick_lower_bound(sq[:, :, None], fast=True, optional=core[:, :, None])[
        "bound"] == 2
    # all optional: nothing to cover
    assert brick_lower_bound(sq[:, :, None], optional=sq[:, :, None])["bound"] == 0
    assert brick_lower_bound(sq[:, :, None], fast=True, optional=sq[:, :, None])[
        "bound"] == 0


@pytest.mark.parametrize("mode", ["pruned", "shell"])
def test_hollow_bound_below_every_hollow_layout_and_in_the_summary(mode):
    from legocp.bounds import brick_lower_bound

    rng = np.random.default_rng(5)
    for _ in range(3):
        vox = np.zeros((10, 9, 6), dtype=bool)
        vox[1:9, 1:8, :5] = rng.random((8, 7, 5)) < 0.9
        for k in (1, 2):
            r = solve_hollow(vox, k, seed=0, max_windows=5, warm_mode=mode, prove_time=0)
            _check(vox, k, r)
            interior = hollow(vox, k)[1]
            bound = brick_lower_bound(vox, fast=True, optional=interior)["bound"]
            assert r.metrics["hollow"]["bricks_bound"] == bound
            assert r.metrics["bounds"]["bricks"] == bound <= r.metrics["bricks"]
            # the hollow bound never exceeds the solid one (fewer cells must be covered)
            assert bound <= brick_lower_bound(vox, fast=True)["bound"] + 0


# --- windows that choose optional voxels (legocp.exact.optional) --------------------------


def test_window_covers_an_optional_voxel_to_join_two_pieces():
    from legocp.exact.window import solve_region

    vox = np.ones((1, 1, 3), dtype=bool)
    opt = np.zeros_like(vox)
    opt[0, 0, 1] = True
    r = solve_region(vox, None, np.full(vox.shape, -1, np.int32), vox, time_limit=5,
                     optional=opt)
    assert (r.status, r.components, len(r.rows)) == ("optimal", 1, 3)
    # left out, the two ends are two components: the model counts them so
    r2 = solve_region(vox, None, np.full(vox.shape, -1, np.int32), vox & ~opt,
                      time_limit=5, optional=opt & False)
    assert r2.components == 2


def test_window_drops_optional_voxels_it_does_not_need():
    """A 2 x 8 x 2 slab whose second row is optional, tiled by 1x1 bricks everywhere: the
    window covers the mandatory row of each layer with one 1x8 brick and drops the
    optional row (or uses 2x8 bricks): two bricks, one component, never a cell twice."""
    from legocp.exact.window import solve_region

    vox = np.ones((2, 8, 2), dtype=bool)
    opt = np.zeros_like(vox)
    opt[1] = True
    hint = np.array([[x, y, z, 1, 1] for x in range(2) for y in range(8) for z in range(2)])
    r = solve_region(vox, None, np.full(vox.shape, -1, np.int32), vox, hint_rows=hint,
                     time_limit=5, optional=opt)
    assert r.status == "optimal" and len(r.rows) == 2 and r.components == 1
    validate_layout(vox, Layout.from_bricks(vox.shape, r.rows), optional=opt)


def test_window_with_voxel_cost_leaves_out_an_optional_cell_a_brick_would_take():
    """Two 2 x 2 layers, one cell of the lower optional: two 2x2 bricks cover all eight;
    with the voxel cost the window leaves that cell out (three bricks). Components still
    come first: the optional middle of a column that joins its two ends is covered."""
    from legocp.exact.window import solve_region

    vox = np.ones((2, 2, 2), dtype=bool)
    opt = np.zeros_like(vox)
    opt[1, 1, 0] = True
    empty = np.full(vox.shape, -1, np.int32)
    free = solve_region(vox, None, empty, vox, time_limit=5, optional=opt)
    assert free.status == "optimal" and len(free.rows) == 2
    r = solve_region(vox, None, empty, vox, time_limit=5, optional=opt, voxel_cost=True)
    assert r.status == "optimal" and len(r.rows) == 3 and r.components == 1
    lay = Layout.from_bricks(vox.shape, r.rows)
    validate_layout(vox, lay, optional=opt)
    assert lay.owner[1, 1, 0] < 0
    col = np.ones((1, 1, 3), dtype=bool)
    mid = np.zeros_like(col)
    mid[0, 0, 1] = True
    r = solve_region(col, None, np.full(col.shape, -1, np.int32), col, time_limit=5,
                     optional=mid, voxel_cost=True)
    assert (r.status, r.components, len(r.rows)) == ("optimal", 1, 3)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=__import__("hypothesis").strategies.integers(0, 2**32 - 1))
def test_optional_windows_predict_components_and_never_break_the_cover(seed):
    """Random grids, optional masks and layouts (1x1 bricks on every mandatory voxel and
    some optional ones), a random window: the answer covers the freed mandatory cells
    once and optional ones at most once, predicts the whole layout's components exactly,
    and (solved to optimality from the layout as hint) is no worse than it."""
    from legocp.exact.window import solve_region
    from legocp.graphs import owner_components
    from legocp.layout import owner_grid

    rng = np.random.default_rng(seed)
    shape = tuple(int(v) for v in rng.integers(2, 6, size=3))
    vox = rng.random(shape) < 0.8
    opt = vox & (rng.random(shape) < 0.4)
    use = vox & (~opt | (rng.random(shape) < 0.5))
    cells = np.argwhere(use)
    if not len(cells):
        return
    rows = np.column_stack([cells, np.ones((len(cells), 2), dtype=int)])
    owner = owner_grid(shape, rows)
    lo = rng.integers(0, np.array(shape))
    hi = np.minimum(lo + rng.integers(2, 5, size=3), shape)
    box = np.zeros(shape, dtype=bool)
    box[lo[0]:hi[0], lo[1]:hi[1], lo[2]:hi[2]] = True
    ids = np.unique(owner[box])
    ids = ids[ids >= 0]
    is_freed = np.zeros(len(rows) + 1, dtype=bool)
    is_freed[ids] = True
    freed = is_freed[owner] | (box & opt & (owner < 0))
    if not freed.any():
        return
    fixed = np.where(is_freed[owner], -1, owner).astype(np.int32)
    for cost in (False, True):  # (components, bricks), (components, voxels, bricks)
        r = solve_region(vox, None, fixed, freed, hint_rows=rows[ids], time_limit=5,
                         seed=1, optional=opt, voxel_cost=cost)
        assert r.rows is not None
        validate_layout(freed, Layout.from_bricks(shape, r.rows), optional=freed & opt)
        new = np.concatenate([rows[~is_freed[:-1]], r.rows])
        lay = Layout.from_bricks(shape, new)
        validate_layout(vox, lay, optional=opt)
        comps = owner_components(lay.owner, len(new))[0]
        assert comps == r.components
        if r.status == "optimal":
            before = owner_components(owner, len(rows))[0]
            covered = int((lay.owner >= 0).sum()), int(use.sum())
            if cost:
                assert (comps, covered[0], len(new)) <= (before, covered[1], len(rows))
            else:
                assert (comps, len(new)) <= (before, len(rows))


def test_exact_lns_with_optional_voxels_stays_legal_and_no_worse():
    from legocp.graphs import owner_components
    from legocp.lns import exact_lns
    from legocp.warm import op_warm_start

    box = np.ones((8, 8, 5), dtype=bool)
    shell, interior = hollow(box, 1)
    start = op_warm_start(box, seed=0)  # the interior all covered
    out = exact_lns(box, start, time_limit=30, max_windows=6, seed=0, optional=interior,
                    window_time=0.2)
    validate_layout(box, out.layout, optional=interior)
    assert (out.layout.owner[shell] >= 0).all()
    before = (owner_components(start.owner, start.n_bricks)[0], start.n_bricks)
    after = (owner_components(out.layout.owner, out.layout.n_bricks)[0],
             out.layout.n_bricks)
    assert after <= before and after[0] == 1


def test_exact_lns_with_voxel_cost_never_covers_more_voxels():
    from legocp.graphs import owner_components
    from legocp.lns import exact_lns
    from legocp.warm import op_warm_start

    box = np.ones((8, 8, 5), dtype=bool)
    shell, interior = hollow(box, 1)
    start = op_warm_start(box, seed=0)  # the interior all covered
    out = exact_lns(box, start, time_limit=30, max_windows=8, seed=0, optional=interior,
                    window_time=0.2, voxel_cost=True)
    validate_layout(box, out.layout, optional=interior)
    assert (out.layout.owner[shell] >= 0).all()
    lay = out.layout

    def key(x):
        return (owner_components(x.owner, x.n_bricks)[0], int((x.owner >= 0).sum()),
                x.n_bricks)

    assert key(lay) <= key(start)
    assert int((lay.owner >= 0).sum()) < int(box.sum())  # some interior dropped


@settings(max_examples=10, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(voxel_grids(max_side=6, max_height=4))
def test_every_hollow_layout_with_interior_windows_passes_the_validator(vox):
    for k in (1, 2):
        for objective in ("voxels", "bricks"):
            r = solve_hollow(vox, k, seed=0, max_windows=3, bounds=False,
                             interior_windows=True, window_time=0.2, objective=objective)
            _check(vox, k, r)
            assert r.metrics["components"] == components(r.layout)[0]


def test_stable_rebonds_where_no_column_can_help():
    """A T on a table: a 2x2 post under a 34-stud arm, too thin to have an interior, so no
    support column exists. OP's shell layout leaves seams where the arm breaks; ``stable``
    re-bonds the bricks (legocp.stable.make_stable) and the layout stands."""
    from legocp.physics import analyze

    vox = np.zeros((34, 2, 8), dtype=bool)
    vox[16:18, :2] = True
    vox[:, :, 6:] = True
    plain = solve_hollow(vox, 3, seed=0, windows="none", warm_mode="shell", bounds=False,
                         physics=False)
    assert analyze(plain.layout, support="table").stable is False
    r = solve_hollow(vox, 3, seed=0, windows="none", warm_mode="shell", bounds=False,
                     stable=True, stable_time=20)
    _check(vox, 3, r)
    h = r.metrics["hollow"]
    assert h["interior_voxels"] == 0 and h["columns"] == 0
    assert h["repair"] == "repaired" and h["stable"] is True
    assert analyze(r.layout, support="table").stable


def test_slab_supports_fills_around_failing_joints_and_never_adds_a_component():
    """The slab fills free cells in the box around the failing joint's bricks; a run of
    free cells touching nothing covered above or below it would be a new component and
    is left out; the result passes the validator with the interior optional."""
    from types import SimpleNamespace

    from legocp.hollow import Hollowed, slab_supports

    vox = np.ones((6, 4, 5), dtype=bool)
    # keep the walls x = 0 and x = 5 and the roof z = 4; free the rest of x = 1..4 below it
    keep = np.zeros(vox.shape, bool)
    keep[[0, 5]] = True
    keep[:, :, 4] = True
    ones = np.argwhere(keep)
    lay = Layout.from_bricks(vox.shape, np.column_stack([ones, np.ones((len(ones), 2), int)]))
    free = vox & ~keep
    free[:, :, 2] = False  # layer 2 stays empty: the runs at z = 0..1 touch nothing above
    roof = int(lay.owner[2, 1, 4])
    wall = int(lay.owner[0, 1, 3])
    rep = SimpleNamespace(failing_joints=np.array([0]), joint_lower=np.array([wall]),
                          joint_upper=np.array([roof]), failing_bricks=np.zeros(0, int))
    out = slab_supports(Hollowed(lay.owner >= 0, lay), rep, free, span=4, margin=8)
    added = (out.layout.owner >= 0) & ~(lay.owner >= 0)
    assert added[1:5, :, 3].all()  # under the roof: joined through it
    assert not added[1:5, :, :2].any()  # floating runs below the empty layer: left out
    validate_layout(vox, out.layout, optional=vox & ~keep)
    assert components(out.layout)[0] <= components(lay)[0]


# --- what a builder pays (legocp.cost) ----------------------------------------------------


def test_summary_reports_voxels_built_shell_supports_bricks_and_grams():
    from legocp.cost import builder_cost
    from legocp.physics import MASS_G

    box = np.ones((10, 10, 6), dtype=bool)
    solid = solve(box, windows="exact", seed=0, max_windows=5, bounds=False)
    s = solid.summary()
    assert s["voxels_built"] == s["shell_voxels"] == int(box.sum())
    assert s["support_voxels"] == 0
    grams = sum(MASS_G[tuple(sorted((int(w), int(d))))] for *_, w, d in solid.layout.bricks)
    assert s["mass_g"] == pytest.approx(grams, abs=0.01)
    assert "builder pays" in solid.human_summary("box")
    r = solve_hollow(box, 1, seed=0, max_windows=5, bounds=False)
    h, s = r.metrics["hollow"], r.summary()
    assert s["voxels_built"] == h["built_voxels"] == int((r.layout.owner >= 0).sum())
    assert (s["shell_voxels"], s["support_voxels"]) == (h["shell_voxels"], h["support_voxels"])
    assert builder_cost(r.layout, h["shell_voxels"])["bricks"] == r.layout.n_bricks
    assert s["mass_g"] < solid.summary()["mass_g"]  # hollow is lighter
    json.dumps(s, allow_nan=False)


# --- the stand phase's record and the solid's verdict --------------------------------------


def test_stand_phase_records_its_outcome_like_a_solid_stable_search():
    box = np.ones((18, 18, 4), dtype=bool)
    r = solve_hollow(box, 1, seed=0, max_windows=20, bounds=False, stable=True)
    _check(box, 1, r)
    rec = r.metrics["stable_search"]
    assert r.metrics["hollow"]["stable_search"] == rec
    assert rec["result"] in ("stable", "repaired") and rec["stable_after"] is True
    assert rec["failing_after"] == 0 and rec["bricks_after"] == r.layout.n_bricks
    assert rec["support_voxels_after"] == r.metrics["hollow"]["support_voxels"]
    assert set(rec["moves"]) <= set(("thicken", "columns", "ribs", "rebond", "slabs",
                                     "interior", "tidy", "prune"))
    assert rec["support_bound"] == 0  # nothing proven: this shell can stand
    assert r.summary()["stable_search"]["result"] == rec["result"]
    json.dumps(r.summary(), allow_nan=False)
    from legocp.stable import describe_search

    assert "stable search" in describe_search(rec)


def test_a_shape_no_layout_can_stand_says_why_and_adds_no_interior():
    """A 1x1 post under a 12-stud arm, all on one side: its centre of mass lies outside its
    base on a table whatever the bricks (legocp.stable.cannot_stand); the stand phase says
    so (result impossible) and does not fill the interior."""
    vox = np.zeros((12, 3, 5), dtype=bool)
    vox[0, 1, :] = True  # a one-stud post
    vox[:, :, 3:] = True  # under a 12 x 3 arm two layers thick
    r = solve_hollow(vox, 1, seed=0, max_windows=5, bounds=False, stable=True,
                     stable_time=2)
    _check(vox, 1, r)
    rec = r.metrics["stable_search"]
    assert rec["result"] == "impossible" and rec["impossible"]
    assert "centre of mass" in rec["impossible"][0]["reason"]
    assert "interior" not in rec["tried"] and "slabs" not in rec["tried"]


def test_prune_drops_supports_a_standing_layout_does_not_need():
    """A box's K=1 shell standing on its own plus a column of interior 1x1 bricks the stand
    phase added: the prune move takes the column out (it stands without it, same
    components), through the one rule of the stand phase."""
    from legocp.hollow import Hollowed, _prune
    from legocp.physics import analyze
    from legocp.warm import op_warm_start

    box = np.ones((6, 6, 6), dtype=bool)
    shell, interior = hollow(box, 1)
    base = op_warm_start(shell, seed=0)
    assert analyze(base, support="table").stable
    col = [[2, 2, z, 1, 1] for z in range(1, 5)]
    lay = Layout.from_bricks(box.shape, np.vstack([base.bricks, col]))
    validate_layout(box, lay, optional=interior)
    cur = {"state": Hollowed(lay.owner >= 0, lay), "report": analyze(lay, support="table")}

    def offer(cand, move, must_stand=False):
        rep = analyze(cand.layout, support="table")
        if rep.stable and cand.objective(True) < cur["state"].objective(True):
            cur["state"], cur["report"] = cand, rep
            return True
        return False

    _prune(cur, interior, offer)
    out = cur["state"].layout
    validate_layout(box, out, optional=interior)
    assert not (out.owner[interior] >= 0).any()
    assert components(out)[0] == components(lay)[0]


def test_stand_phase_thickens_the_wall_where_thin_seams_break():
    """An inverted step pyramid, each layer a stud wider all round: its K=1 shell walls
    step outwards a stud a layer, so their joints hold over a knob or two and break on a
    table. The first move thickens the wall around the failing joints (the interior
    within a stud, tiled) and the layout stands with few support voxels."""
    from legocp.physics import analyze

    vox = np.zeros((22, 22, 8), dtype=bool)
    for z in range(8):
        a = max(7 - z, 0)
        vox[a:22 - a, a:22 - a, z] = True
    r = solve_hollow(vox, 1, seed=0, max_windows=20, bounds=False, stable=True)
    _check(vox, 1, r)
    rec = r.metrics["stable_search"]
    assert rec["stable_before"] is False and rec["result"] == "repaired"
    assert rec["moves"].get("thicken", 0) >= 1
    h = r.metrics["hollow"]
    assert h["support_voxels"] < 0.2 * h["shell_voxels"]
    assert analyze(r.layout, support="table").stable


# --- the lower bound on the support -------------------------------------------------------


def _tipping_tower(arm=30):
    """A 6 x 6 tower 12 high with a 2 x 2 arm ``arm`` studs long at its top: the solid may
    balance on the table (no cut of it fails), its K=1 shell cannot (its centre of mass
    lies outside the base whatever the bricks)."""
    vox = np.zeros((6 + arm, 6, 12), dtype=bool)
    vox[:6, :6, :] = True
    vox[6:, 2:4, 10:12] = True
    return vox


def test_support_bound_counts_each_tipping_part_with_its_own_hood():
    from legocp.hollow import support_lower_bound
    from legocp.stable import cannot_stand

    one = _tipping_tower()
    shell, interior = hollow(one, 1)
    assert not cannot_stand(one) and cannot_stand(shell)
    bound, found = support_lower_bound(shell, interior)
    assert bound == 1 and found[0]["layer"] == -1 and found[0]["counted"]
    # two such towers apart (side by side; the LP's tolerance grows with the grid, so the
    # arms are longer): two islands, disjoint hoods, two voxels at least
    one = _tipping_tower(32)
    two = np.concatenate([one, np.zeros((one.shape[0], 1, one.shape[2]), bool), one], axis=1)
    shell2, interior2 = hollow(two, 1)
    assert support_lower_bound(shell2, interior2)[0] == 2
    # a shell that stands: nothing proven
    box = np.ones((6, 6, 6), dtype=bool)
    assert support_lower_bound(*hollow(box, 1))[0] == 0


@given(st.integers(0, 2**32 - 1))
@settings(max_examples=15, deadline=None)
def test_support_missing_a_counted_hood_never_lets_the_shell_stand(seed):
    """The lemma under the bound: a support that misses the hood of a counted part leaves
    a cut of the built solid that no choice of bricks holds (``cannot_stand`` finds one),
    whatever else it adds; one voxel in every counted hood is allowed to help."""
    from legocp.hollow import support_lower_bound
    from legocp.stable import cannot_stand

    rng = np.random.default_rng(seed)
    vox = _tipping_tower(int(rng.integers(32, 36)))
    if rng.random() < 0.5:  # a second tower beside it: two islands
        vox = np.concatenate([vox, np.zeros((vox.shape[0], 1, vox.shape[2]), bool), vox],
                             axis=1)
    shell, interior = hollow(vox, 1)
    bound, found = support_lower_bound(shell, interior)
    assert bound >= 1
    from scipy import ndimage

    # the hood of the first counted part, recomputed; a random support that misses it
    r = next(f for f in found if f["counted"])
    lab, _ = ndimage.label(shell)
    part = lab == r["island"]
    hood = ndimage.binary_dilation(part) & ~part & interior
    sup = interior & (rng.random(vox.shape) < rng.random()) & ~hood
    built, _ = ndimage.label(shell | sup)
    island = int(built[tuple(np.argwhere(part)[0])])  # the built island holding the part
    assert island in [f["island"] for f in cannot_stand(shell | sup)]


def test_stand_phase_records_and_prints_the_support_bound():
    """The tipping tower's stand phase: its shell tips for every choice of bricks, so the
    record proves at least one support voxel and the summary line says so."""
    from legocp.stable import describe_search

    r = solve_hollow(_tipping_tower(), 1, stable=True, bounds=False, seed=0)
    rec = r.metrics["stable_search"]
    assert rec["support_bound"] == 1 and rec["shell_cannot_stand"][0]["counted"]
    assert r.metrics["hollow"]["support_voxels"] >= rec["support_bound"]
    assert "at least 1 needed" in describe_search(rec)
    json.dumps(rec, allow_nan=False)  # strict JSON


def test_a_shell_that_needs_no_support_loads_no_scipy():
    """The shell's erosion is numpy's, the spanning tree's scipy.sparse is imported only
    when supports are needed: a hollow solve of a box, in a fresh process, loads neither
    scipy.ndimage nor scipy.sparse (a third of a quick hollow solve's CPU was their
    import)."""
    import subprocess
    import sys

    probe = ("import sys, numpy as np\nfrom legocp.hollow import solve_hollow\n"
             "r = solve_hollow(np.ones((8, 8, 6), bool), 1, physics=False, bounds=False)\n"
             "assert r.metrics['hollow']['support_voxels'] == 0, r.metrics['hollow']\n"
             "print(sorted(m for m in sys.modules if m.startswith('scipy')))")
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                         timeout=300, check=True)
    loaded = json.loads(out.stdout.strip().replace("'", '"'))
    assert not [m for m in loaded if m.startswith(("scipy.ndimage", "scipy.sparse"))], loaded
