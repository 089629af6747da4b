"""The default budgets are work, not the clock: a seed gives one layout whatever the load.

Two fresh processes run the same command at the same time while four CPU-bound processes
compete for the cores (the clock-dependent decisions this guards against are window
counts and sizes, greedy shares, CP-SAT limits and the certificate's stopping point,
which all depend on how much the machine gets done in a given time); they must write the
same brick rows (and colours) and report the same bound, gap and certificate figures,
and where the stability analysis runs (its default budgets count iterations) the same
verdict and utilisation. ``prove`` of a buildable shape answers with its first search,
which without ``--time-limit`` stops on work too; of an unbuildable one it writes the same
certificate (its region solves stop on CP-SAT's deterministic time), and a proof search
cut by its work budget stops at the same point.
"""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from legocp.layout import read_layout

FIGURES = ("voxels", "bricks", "components", "bricks_bound", "gap_percent", "bound_kind",
           "proven_optimal", "windows_tried", "windows_accepted", "greedy_windows_tried",
           "work_used", "gap_reached")


def ellipsoid(rx: int, ry: int, rz: int) -> np.ndarray:
    x, y, z = np.ogrid[-rx:rx + 1, -ry:ry + 1, -rz:rz + 1]
    return (x / rx) ** 2 + (y / ry) ** 2 + (z / rz) ** 2 <= 1.0


def _hogs(n: int = 4) -> list[subprocess.Popen]:
    return [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(n)]


#: The stability figures of a solve's summary (present when the analysis ran).
PHYSICS = ("stable", "max_utilisation", "margin", "utilisation_kind", "failing_joints",
           "failing_bricks", "physics_method")


def _twice_under_load(tmp_path, command: list[str], timeout: float = 600,
                      codes=(0, 3)) -> list[tuple]:
    """``legocp COMMAND ... --out|--layout-out LAYOUT`` (``{out}`` in ``command`` is
    replaced by a layout path of each run) in two fresh processes at once beside four
    CPU-bound ones: per run (its JSON line, its layout, the layout document)."""
    hogs = _hogs()
    try:
        procs = []
        for i in (1, 2):
            out = tmp_path / f"layout{i}.json"
            argv = [str(out) if a == "{out}" else a for a in command]
            procs.append((out, subprocess.Popen(
                [sys.executable, "-m", "legocp.cli", *argv, "--quiet", "--json"],
                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)))
        results = []
        for out, proc in procs:
            stdout, stderr = proc.communicate(timeout=timeout)
            assert proc.returncode in codes, stderr
            line = json.loads(stdout.strip().splitlines()[-1])
            assert not line.get("wall_capped"), "the clock cap ended a run: raise WALL_CAP"
            results.append((line, *read_layout(out)))
    finally:
        for h in hogs:
            h.kill()
            h.wait()
    return results


def _same_rows(run1, run2) -> None:
    """The same bricks (and colours) in both runs' layouts, in any order."""
    (_, lay1, doc1), (_, lay2, doc2) = run1, run2
    rows1, rows2 = lay1.bricks, lay2.bricks
    o1, o2 = np.lexsort(rows1.T[::-1]), np.lexsort(rows2.T[::-1])
    np.testing.assert_array_equal(rows1[o1], rows2[o2])
    assert ("colors" in doc1) == ("colors" in doc2)
    if "colors" in doc1:
        np.testing.assert_array_equal(np.asarray(doc1["colors"])[o1],
                                      np.asarray(doc2["colors"])[o2])


def _same_solve_twice(tmp_path, args: list[str], timeout: float = 600,
                      physics: bool = False, figures=None) -> list[dict]:
    """``legocp solve ARGS`` twice under load (``--no-physics`` unless ``physics``):
    the same rows and the same ``figures`` of the ``--json`` line (default:
    :data:`FIGURES`, and :data:`PHYSICS` with the analysis); returns the two lines."""
    run1, run2 = _twice_under_load(
        tmp_path, ["solve", *args, *([] if physics else ["--no-physics"]), "--out", "{out}"],
        timeout=timeout)
    _same_rows(run1, run2)
    line1, line2 = run1[0], run2[0]
    if figures is None:
        figures = FIGURES + (PHYSICS if physics else ())
    assert {k: line1.get(k) for k in figures} == {k: line2.get(k) for k in figures}
    if physics:
        assert line1["stable"] is not None, "the analysis did not decide"
    return [line1, line2]


def test_default_solve_is_the_same_under_load(tmp_path):
    # the bundled model (low resolution), the default certificate rule, with its physics
    line = _same_solve_twice(tmp_path, ["--seed", "3"], physics=True)[0]
    assert line["bound_kind"] and line["bricks_bound"] <= line["bricks"]


def test_coloured_solve_is_the_same_under_load(tmp_path):
    from legocp.colour.grid import save_colored_npz

    solid = ellipsoid(9, 7, 5)
    x = np.arange(solid.shape[0])[:, None, None]
    z = np.arange(solid.shape[2])[None, None, :]
    rgb = np.zeros(solid.shape + (3,), np.uint8)
    rgb[...] = np.where(((x < 9) ^ (z < 5))[..., None], [200, 30, 30], [240, 240, 240])
    path = tmp_path / "two_colours.npz"
    save_colored_npz(path, solid, rgb)
    lines = _same_solve_twice(tmp_path, [str(path), "--seed", "1"], physics=True)
    assert lines[0]["colour"] == lines[1]["colour"] and lines[0]["colour"]["colors"] == 2


def test_prove_of_a_buildable_shape_is_the_same_under_load(tmp_path):
    # the first search (work, not the clock) finds the connected layout
    path = tmp_path / "ellipsoid.npy"
    np.save(path, ellipsoid(17, 13, 9))  # about 8,000 voxels: windows enough to differ
    run1, run2 = _twice_under_load(tmp_path, ["prove", str(path), "--seed", "2",
                                              "--out", str(tmp_path / "cert.json"),
                                              "--layout-out", "{out}"], codes=(0,))
    _same_rows(run1, run2)
    keys = ("result", "bricks", "voxels", "islands", "component_lower_bound", "proofs")
    assert {k: run1[0].get(k) for k in keys} == {k: run2[0].get(k) for k in keys}
    assert run1[0]["result"] == "connected"
    # and it is the quick budget's layout, as 'solve --fast' finds it on a quiet machine
    solved = subprocess.run([sys.executable, "-m", "legocp.cli", "solve", str(path), "--fast",
                             "--seed", "2", "--no-bounds", "--no-physics", "--quiet", "--out",
                             str(tmp_path / "fast.json")], capture_output=True, text=True)
    assert solved.returncode == 0, solved.stderr
    fast = read_layout(tmp_path / "fast.json")
    _same_rows(run1, (None, *fast))


def figure16_on_a_body(n: int = 12) -> np.ndarray:
    """The paper's Figure-16 configuration beside an ``n`` x ``n`` x 3 block (437 voxels
    at 12: too big to be decided whole, so the OP layout's detached component is
    examined by the region search): no connected layout exists."""
    vox = np.zeros((n + 3, n + 4, 3), dtype=bool)
    vox[2, 2, :] = True                  # C's column
    vox[2:2 + n, 3:3 + n, :] = True      # the body, beside the column
    vox[1, 2, 1] = vox[2, 1, 1] = True   # A and B, nothing above or below
    return vox


def _certificates_equal(path1, path2) -> dict:
    """Two certificates, byte for byte but for the voxel file's path; returns one."""
    doc1, doc2 = (json.loads(p.read_text()) for p in (path1, path2))
    assert doc1 == doc2
    return doc1


def test_prove_of_an_unbuildable_shape_is_the_same_under_load(tmp_path):
    # the first search fails, the proof search (CP-SAT regions, by deterministic time)
    # proves the detached component: the same certificate and figures in both runs
    path = tmp_path / "figure16.npy"
    np.save(path, figure16_on_a_body())
    hogs = _hogs()
    try:
        procs = [subprocess.Popen(
            [sys.executable, "-m", "legocp.cli", "prove", str(path), "--seed", "1",
             "--out", str(tmp_path / f"cert{i}.json"), "--quiet", "--json"],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for i in (1, 2)]
        outs = [p.communicate(timeout=600) for p in procs]
    finally:
        for h in hogs:
            h.kill()
            h.wait()
    for p, (_, err) in zip(procs, outs):
        assert p.returncode == 4, err  # unbuildable
    lines = [json.loads(o.strip().splitlines()[-1]) for o, _ in outs]
    keys = ("result", "component_lower_bound", "proofs", "kinds", "timed_out",
            "work_seconds", "work_used", "budget")
    assert {k: lines[0][k] for k in keys} == {k: lines[1][k] for k in keys}
    assert lines[0]["budget"] == "work" and not lines[0]["wall_capped"]
    doc = _certificates_equal(tmp_path / "cert1.json", tmp_path / "cert2.json")
    assert doc["budget"]["mode"] == "work"
    assert any(p["kind"] == "cp-sat-region" for p in doc["proofs"])
    from legocp.cli import EXIT_OK, main

    assert main(["verify", str(tmp_path / "cert1.json")]) == EXIT_OK


#: ``prove`` of a box of a buildable shape (the relaxation is feasible, so the box grows)
#: with a budget of work too small for its region solves: the search is cut where the
#: work runs out, which must be the same point in both runs.
CUT_SEARCH = """
import json, sys
import numpy as np
from legocp.prove import prove
vox = np.load(sys.argv[1])
res = prove(vox, regions=[(7, 12, 5, 10, 3, 8)], time_limit=float(sys.argv[2]), seed=1)
print(json.dumps({"timed_out": res.timed_out, "bound": res.component_bound,
                  "proofs": [[p.kind, p.region, p.seconds, p.solver] for p in res.proofs],
                  "components": res.components, "budget": res.budget}))
"""


def test_prove_cut_by_its_work_budget_is_the_same_under_load(tmp_path):
    path = tmp_path / "ellipsoid.npy"
    np.save(path, ellipsoid(9, 7, 5))
    hogs = _hogs()
    try:
        procs = [subprocess.Popen([sys.executable, "-c", CUT_SEARCH, str(path), "0.5"],
                                  stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
                 for _ in (1, 2)]
        outs = [p.communicate(timeout=600) for p in procs]
    finally:
        for h in hogs:
            h.kill()
            h.wait()
    for p, (_, err) in zip(procs, outs):
        assert p.returncode == 0, err
    run1, run2 = (json.loads(o) for o, _ in outs)
    assert run1 == run2
    assert run1["timed_out"] and run1["budget"]["mode"] == "work"
    assert run1["budget"]["work_used"] >= run1["budget"]["work_seconds"]


def test_stable_solve_is_the_same_under_load(tmp_path):
    # the stand phase (legocp.stable) charges its analyses by the solvers' iterations,
    # its windows by CP-SAT's deterministic time: the same repair in both runs
    vox = np.zeros((42, 2, 5), dtype=bool)  # a post under a bar 42 studs long
    vox[20:22, :2] = True
    vox[:, :2, 3:] = True
    path = tmp_path / "tee.npy"
    np.save(path, vox)
    lines = _same_solve_twice(tmp_path, [str(path), "--stable", "--seed", "0"],
                              physics=True)
    keys = ("result", "windows_tried", "windows_accepted", "analyses", "work_used",
            "bricks_after", "failing_after")
    s1, s2 = (line["stable_search"] for line in lines)
    assert {k: s1[k] for k in keys} == {k: s2[k] for k in keys}
    assert s1["work_used"] > 0 and s1["result"] in ("repaired", "stable")


def test_fast_medium_solve_is_the_same_under_load(tmp_path):
    path = tmp_path / "ellipsoid.npy"
    np.save(path, ellipsoid(17, 13, 9))  # about 8,000 voxels: the quick budget, as work
    line = _same_solve_twice(tmp_path, [str(path), "--fast", "--seed", "1"])[0]
    assert line["work_used"] > 0


def test_max_windows_mode_is_the_same_under_load(tmp_path):
    # the older reproducible mode: a window count, with a clock limit that does not bind
    _same_solve_twice(tmp_path, ["--max-windows", "20", "--seed", "3", "--time-limit",
                                 "1000", "--no-bounds"])


@pytest.mark.slow
def test_default_medium_solve_is_the_same_under_load(tmp_path):
    path = tmp_path / "ellipsoid.npy"
    np.save(path, ellipsoid(30, 24, 12))  # about 36,000 voxels: the medium rule
    _same_solve_twice(tmp_path, [str(path), "--seed", "1"], timeout=1800)


@pytest.mark.slow
def test_default_brick_medium_solve_is_the_same_under_load(tmp_path):
    # a BRICKS medium model: the LP bound beside the search to its end, its core then
    # solving windows beside the search's (legocp.beside), the two threads in lock-step
    import os
    from pathlib import Path

    data = os.environ.get("LEGOCP_BRICKS_DIR")
    fill = None if not data else next(Path(data).rglob("kitten.ply_medium_fill.npy"), None)
    if fill is None:
        pytest.skip("set LEGOCP_BRICKS_DIR to the BRICKS data")
    lines = _same_solve_twice(tmp_path, [str(fill), "--seed", "0"], timeout=3000,
                              figures=FIGURES + ("search_work", "bound_work", "spare_work",
                                                 "windows_paired", "threads"))
    assert lines[0]["threads"] == 2 and lines[0]["bound_kind"] == "layers-lp"


@pytest.mark.slow
def test_fast_high_solve_is_the_same_under_load(tmp_path):
    path = tmp_path / "ellipsoid.npy"
    np.save(path, ellipsoid(60, 45, 25))  # about 280,000 voxels
    _same_solve_twice(tmp_path, [str(path), "--fast", "--seed", "1"], timeout=1800)
