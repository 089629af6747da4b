"""Hollow models (--hollow K): the validator's optional voxels, supports, the driver."""

import json

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from strategies import voxel_grids

from legocp.graphs import components
from legocp.hollow import (column_edges, connect_columns, hollow_from_solid, solve_hollow,
                           support_columns)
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
    r = solve_hollow(box, 2, windows="none", bounds=False)
    _check(box, 2, r)
    assert r.metrics["hollow"]["warm_chosen"] == "pruned"


def test_bad_arguments():
    box = np.ones((4, 4, 4), dtype=bool)
    with pytest.raises(ValueError, match="thickness"):
        solve_hollow(box, 0)
    with pytest.raises(ValueError, match="warm start"):
        solve_hollow(box, 1, warm_mode="nope")
    with pytest.raises(ValueError, match="windows"):
        solve_hollow(box, 1, windows="heuristic")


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


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(voxel_grids(max_side=7, max_height=5))
def test_every_hollow_layout_passes_the_validator(vox):
    for k in (1, 2):
        r = solve_hollow(vox, k, seed=0, max_windows=3, bounds=False)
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
    assert main(["solve", str(src), "--stable", "--quiet"]) == EXIT_BAD_INPUT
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
