"""Bounds in every solve result, and exit 4 when every detached component is proven."""

import json

import numpy as np

from legocp.cli import EXIT_DISCONNECTED, EXIT_OK, EXIT_UNBUILDABLE, main
from legocp.solve import solve


def figure16() -> np.ndarray:
    """Two voxels beside a column on perpendicular sides, unsupported: one is always
    detached (the paper's Figure 16), next to a solid body."""
    vox = np.zeros((5, 6, 3), dtype=bool)
    vox[2, 2, :] = True
    vox[2:4, 3:5, :] = True
    vox[1, 2, 1] = vox[2, 1, 1] = True
    return vox


def test_bounds_hold_on_a_box():
    vox = np.ones((8, 8, 4), dtype=bool)
    r = solve(vox, windows="exact", seed=0, time_limit=2)
    b = r.metrics["bounds"]
    assert b["bricks"] <= r.metrics["bricks"] and b["gap_percent"] >= 0
    assert b["components"] == 1 and not b["unavoidable"]
    s = r.summary()
    assert s["bricks_bound"] == b["bricks"] and s["components_bound"] == 1


def test_no_bounds_leaves_them_out():
    r = solve(np.ones((4, 4, 2), dtype=bool), bounds=False)
    assert "bounds" not in r.metrics and "bricks_bound" not in r.summary()


def test_unavoidable_component_exits_4(tmp_path, capsys):
    path = tmp_path / "fig16.npy"
    np.save(path, figure16())
    assert main(["solve", str(path), "--json", "--fast"]) == EXIT_UNBUILDABLE
    line = json.loads(capsys.readouterr().out.strip())
    assert line["components"] == 2 and line["components_bound"] == 2 and line["unavoidable"]
    assert main(["solve", str(path), "--prove-time", "0", "--fast"]) == EXIT_DISCONNECTED
    assert "proven unavoidable" not in capsys.readouterr().out


def test_one_voxel_more_connects_and_exits_0(tmp_path):
    vox = figure16()
    vox[1, 2, 0] = True  # a support under one of the two: now a legal layout connects
    path = tmp_path / "closed.npy"
    np.save(path, vox)
    assert main(["solve", str(path), "--time-limit", "2"]) == EXIT_OK


def test_prove_optimal_certifies_and_never_returns_less_than_the_search():
    vox = np.ones((4, 4, 3), dtype=bool)
    plain = solve(vox, windows="exact", seed=2, max_windows=3, time_limit=30, physics=None)
    r = solve(vox, windows="exact", seed=2, max_windows=3, time_limit=30, physics=None,
              prove_optimal=30.0)
    ws = r.solver_info["window_stats"]
    assert (r.metrics["components"], r.metrics["bricks"]) <= \
        (plain.metrics["components"], plain.metrics["bricks"])
    assert ws["proven_optimal"] and r.metrics["bounds"]["gap_percent"] == 0
    assert ws["certified_bricks_bound"] == r.metrics["bricks"] == 6


def test_cli_windows_greedy_and_prove_optimal(tmp_path, capsys):
    path = tmp_path / "box.npy"
    np.save(path, np.ones((4, 4, 2), dtype=bool))
    assert main(["solve", str(path), "--windows", "greedy", "--json", "--no-physics"]) == \
        EXIT_OK
    out = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert out["windows"] == "greedy" and out["windows_tried"] == 0
    assert main(["solve", str(path), "--prove-optimal", "20", "--json", "--no-physics"]) == \
        EXIT_OK
    out = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert out["proven_optimal"] and out["bricks"] == out["bricks_bound"] == 4



def test_background_brick_bound_equals_the_bound_computed_in_place():
    # solve computes the fast brick bound in a thread beside the search; it is the same
    # bound as brick_lower_bound's, and a failure there reaches the caller.
    import numpy as np
    import pytest

    from legocp.bounds import BackgroundBound, brick_lower_bound
    from legocp.solve import solve

    vox = np.ones((7, 5, 4), dtype=bool)
    vox[3:, 2:, 2:] = False
    r = solve(vox, warm="op", windows="none", physics=None)
    assert r.metrics["bounds"]["bricks"] == brick_lower_bound(vox, fast=True)["bound"]
    assert r.metrics["bounds"]["bricks_seconds"] >= 0
    with pytest.raises(ValueError, match="3-D grid"):  # raised in the thread
        BackgroundBound(np.ones((2, 2), dtype=bool)).result()  # not a 3-D grid


def test_default_certifies_and_says_what_it_knows(tmp_path, capsys):
    """The default (certify=True): a small shape is proven optimal, and the summary,
    the JSON line and the layout file's metrics give the bricks, the bound and its
    kind, the gap and the proof."""
    from legocp.layout import read_layout, validate_layout

    vox = np.ones((8, 4, 2), dtype=bool)  # the bond between layers costs a brick: 5
    r = solve(vox, windows="exact", seed=0, physics=None, certify=True)
    validate_layout(vox, r.layout)
    b, s = r.metrics["bounds"], r.summary()
    assert r.metrics["bricks"] == b["bricks"] == 5 and b["proven_optimal"]
    assert b["kind"] in ("layers", "connected") and b["gap_percent"] == 0
    assert s["bound_kind"] == b["kind"] and s["proven_optimal"] and s["gap_reached"]
    assert s["work_used"] <= s["work_seconds"] + 1 and not s["wall_capped"]
    path = tmp_path / "box.npy"
    np.save(path, vox)
    out = tmp_path / "box.json"
    assert main(["solve", str(path), "--json", "--no-physics", "--out", str(out)]) == EXIT_OK
    line = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert line["proven_optimal"] and line["bricks_bound"] == 5
    metrics = json.loads(out.read_text())["metrics"]["bounds"]
    assert metrics["kind"] == line["bound_kind"] and metrics["proven_optimal"]
    assert read_layout(out)[0].n_bricks == 5
    assert main(["solve", str(path), "--no-physics"]) == EXIT_OK
    assert "proven optimal" in capsys.readouterr().out


def test_gap_stops_at_its_target_and_fast_has_no_certificate():
    from legocp.bounds import brick_lower_bound

    vox = np.ones((9, 7, 5), dtype=bool)
    vox[4:, 3:, 2:] = False
    loose = solve(vox, windows="exact", seed=1, physics=None, certify=60.0)
    ws = loose.solver_info["window_stats"]
    assert ws["gap_reached"] and ws["certified_gap_percent"] <= 60
    assert ws["work_used"] < 0.5  # the quick search already met a 60 % gap
    fast = solve(vox, windows="exact", seed=1, physics=None)
    assert "gap_reached" not in fast.summary()
    assert fast.metrics["bounds"]["bricks"] == brick_lower_bound(vox, fast=True)["bound"]
    assert fast.metrics["bounds"]["kind"] == "layers-fast"


def test_certified_search_never_returns_worse_than_its_start_and_stays_valid():
    from legocp.certify import certified_search
    from legocp.graphs import components
    from legocp.layout import validate_layout
    from legocp.warm import op_warm_start

    rng = np.random.default_rng(5)
    vox = rng.random((10, 9, 4)) < 0.8
    start = op_warm_start(vox, seed=0)
    out = certified_search(vox, start, target=0.0, seconds=0.5, seed=0)
    validate_layout(vox, out.layout)
    assert (components(out.layout)[0], out.layout.n_bricks) <= \
        (components(start)[0], start.n_bricks)
    st = out.stats
    if st["certified_bricks_bound"] is not None:
        assert st["certified_bricks_bound"] <= out.layout.n_bricks
    assert st["work_used"] >= 0 and st["target_gap_percent"] == 0


def test_default_on_an_unbuildable_shape_still_exits_4(tmp_path, capsys):
    path = tmp_path / "fig16.npy"
    np.save(path, figure16())
    assert main(["solve", str(path), "--json", "--no-physics"]) == EXIT_UNBUILDABLE
    line = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert line["components"] == 2 and line["unavoidable"]
