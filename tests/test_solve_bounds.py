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
