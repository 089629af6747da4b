"""legocp.physics: hand-checked force cases, properties, a second solution path, the CLI.

Units in the hand calculations: newtons, lever arms in stud cells (8 mm); ``T`` = 0.98 N
per knob; weights ``w = mass * 9.81e-3`` (1x2: 0.00795 N, 1x8: 0.02972 N).
"""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from legocp.cli import EXIT_BAD_INPUT, EXIT_DISCONNECTED, EXIT_OK, main
from legocp.graphs import components
from legocp.layout import Layout, validate_layout, write_layout
from legocp.physics import (KNOB_CAPACITY_N, analyze, brick_weights, contacts, floating_bricks,
                            solve_forces)
from legocp.physics.lp import EPS, W_OVER, W_SLACK
from legocp.physics.screen import load_path

T = KNOB_CAPACITY_N
W8 = 3.03e-3 * 9.81
W2 = 0.81e-3 * 9.81


def lay(rows, shape=None) -> Layout:
    rows = np.asarray(rows)
    if shape is None:
        shape = (int((rows[:, 0] + rows[:, 3]).max()), int((rows[:, 1] + rows[:, 4]).max()),
                 int(rows[:, 2].max()) + 1)
    layout = Layout.from_bricks(shape, rows)
    validate_layout(layout.voxels(), layout)
    return layout


def cantilever(k: int) -> Layout:
    """A 1x2 (cells x 0-1) carrying k aligned 1x8s (cells x 1-8): one shared stud, seven
    overhanging."""
    return lay([[0, 0, 0, 2, 1]] + [[1, 0, z, 8, 1] for z in range(1, k + 1)])


# ---------------------------------------------------------------------------------------
# hand-checked cases


@pytest.mark.parametrize("method", ["lp", "auto"])
@pytest.mark.parametrize("support", ["table", "plate"])
def test_2x4_on_the_table(support, method):
    r = analyze(lay([[0, 0, 0, 2, 4]]), support, method=method)
    assert r.stable and r.max_utilisation == pytest.approx(0, abs=1e-9)
    assert len(r.failing_joints) == 0 and len(r.failing_bricks) == 0


@pytest.mark.parametrize("method", ["lp", "auto"])
def test_towers_stand_without_any_pull(method):
    # aligned 2x2 tower, and a running-bond 1x4 wall two bricks long
    tower = lay([[0, 0, z, 2, 2] for z in range(6)])
    wall = lay([[0, 0, 0, 4, 1], [4, 0, 0, 4, 1], [2, 0, 1, 4, 1], [0, 0, 2, 4, 1],
                [4, 0, 2, 4, 1]])
    for layout in (tower, wall):
        r = analyze(layout, "table", method=method)
        assert r.stable and r.max_utilisation == pytest.approx(0, abs=1e-6)


def test_a_centred_t_stands_and_an_offset_one_tips_on_the_table():
    """A 1x8 bar on a 1x2 post. Centred (post under cells 3-4, bar's centre at x = 4, on
    the shared rectangle's edge [3, 5]... inside it): press alone holds it. Offset so that
    the bar's centre (x = 4) is beyond the post (cells 0-1, shared rectangle [0, 2]): the
    post would need the table to pull."""
    centred = lay([[3, 0, 0, 2, 1], [0, 0, 1, 8, 1]])
    r = analyze(centred, "table", method="lp")
    assert r.stable and r.max_utilisation == pytest.approx(0, abs=1e-6)
    assert analyze(centred, "table").method == "lp"
    assert analyze(centred, "table", method="screen").method == "screen"
    offset = lay([[0, 0, 0, 2, 1], [0, 0, 1, 8, 1]])
    r = analyze(offset, "table")
    assert not r.stable and r.method == "lp" and len(r.failing_bricks) >= 1


@pytest.mark.parametrize("k", [1, 2, 3, 4])
def test_cantilever_on_a_table_tips_for_any_k(k):
    """The 1x2's only support is the table, which pushes: about the 1x2's centre (x = 1)
    the stack's weight W = k w8 at x = 5 needs Q2 - Q0 = 4W from table pushes Q0, Q2 at
    x = 0, 2 with Q0 + Q2 = W + w2, so Q0 = (w2 - 3W) / 2 < 0 for every k >= 1."""
    r = analyze(cantilever(k), "table")
    assert not r.stable and len(r.failing_bricks) >= 1


def test_cantilever_on_a_plate_breaks_at_k_6():
    """Hand calculation (lever arms from the shared knob's centre x = 1.5). The stack of k
    1x8s is one rigid body of weight W = k w8 at x = 5. Through the one shared stud it gets
    presses P1, P2 at x = 1, 2 and the knob's pull f at x = 1.5: force P1 + P2 - f = W,
    torque 0.5 (P2 - P1) = 3.5 W, so f = 2 P1 + 6 W >= 6 W, least at P1 = 0. The joint holds
    while 6 k w8 <= T: k <= 0.98 / (6 * 0.029724) = 5.49. The plate under the 1x2 needs
    only h = 2 W - 2 w2 / 3 on its far knob (holds up to k = 16). So k = 5 stands at
    utilisation 30 w8 / T = 0.910 and k = 6 breaks at the 1x2-1x8 joint (1.092)."""
    r5 = analyze(cantilever(5), "plate")
    assert r5.stable
    assert r5.max_utilisation == pytest.approx(30 * W8 / T, rel=1e-4)
    assert r5.margin == pytest.approx(1 - 30 * W8 / T, rel=1e-3)
    r6 = analyze(cantilever(6), "plate")
    assert not r6.stable and len(r6.failing_bricks) == 0
    (j,) = r6.failing_joints
    assert (r6.joint_lower[j], r6.joint_upper[j]) == (0, 1)
    # the least overload: 36 w8 of pull on a knob that holds T (an unstable layout's
    # utilisations are not reported; its overloads are)
    assert r6.joint_overload[j] == pytest.approx(36 * W8 - T, rel=1e-3)
    assert r6.utilisation_kind == "not-measured" and np.isnan(r6.joint_utilisation[j])
    assert r6.joint_overload[j] == pytest.approx(36 * W8 - T, rel=1e-3)
    for k in range(1, 5):
        assert analyze(cantilever(k), "plate").stable


def test_plate_hold_down_under_the_post():
    """k = 1 on a plate, LP: the plate's far knob (x = 0.5) holds the 1x2 down with
    2 w8 - 2 w2 / 3 (see the k = 6 test); that joint has 2 knobs."""
    r = analyze(cantilever(1), "plate", method="lp")
    ground = np.flatnonzero(r.joint_lower == -1)
    (g,) = ground
    assert r.joint_knobs[g] == 2
    # the LP spreads nothing it does not need: total pull / (2 T)
    assert r.joint_utilisation[g] == pytest.approx((2 * W8 - 2 * W2 / 3) / (2 * T), rel=1e-3)


def test_a_floating_brick_is_unstable_and_named():
    layout = lay([[0, 0, 0, 2, 2], [0, 0, 1, 2, 2], [4, 0, 2, 1, 1]], shape=(5, 2, 3))
    for support in ("table", "plate"):
        r = analyze(layout, support)
        assert not r.stable
        assert r.failing_bricks.tolist() == [2]
        assert r.brick_slack[2] == pytest.approx(brick_weights(layout.bricks)[2], rel=1e-6)
        rec = r.record(layout.bricks)
        assert rec["failing_brick_list"][0]["brick"] == [4, 0, 2, 1, 1]


def test_a_hanging_brick_is_held_by_the_knobs_above():
    """A 1x1 hanging (nothing under it) from the far cell of a 2x1 that a tower of two
    1x1s holds up. Everything's centre of mass is at x = (0.43 (0.5 + 0.5 + 1.5) + 0.81)
    / 2.1 = 0.90, inside the tower's footprint [0, 1]: it stands; the hanging brick's one
    knob carries exactly its weight."""
    layout = lay([[0, 0, 0, 1, 1], [0, 0, 1, 1, 1], [0, 0, 2, 2, 1], [1, 0, 1, 1, 1]],
                 shape=(2, 1, 3))
    w1 = 0.43e-3 * 9.81
    r = analyze(layout, "table", method="lp")
    assert r.stable
    (j,) = np.flatnonzero(r.joint_lower == 3)
    assert r.joint_utilisation[j] == pytest.approx(w1 / T, rel=1e-4)
    auto = analyze(layout, "table")
    assert auto.stable and auto.utilisation_kind == "exact"
    # the maximin forces: the hanging brick's knob carries at least its weight
    assert auto.joint_utilisation[j] >= w1 / T - 1e-9


# ---------------------------------------------------------------------------------------
# properties


def _forces(layout, support, scale=1.0):
    c = contacts(layout, support)
    c = dataclasses.replace(c, weight=c.weight * scale)
    _, labels = components(layout)
    return c, solve_forces(c, labels.astype(np.int64))


@pytest.mark.parametrize("scale", [0.5, 2.0, 3.0])
def test_scaling_masses_scales_forces(scale):
    """Where no capacity binds, the LP's optimal pull and worst utilisation scale with the
    masses (the objective's u and EPS terms are homogeneous, slack and overload stay 0)."""
    layout = cantilever(1)
    _, base = _forces(layout, "plate")
    _, scaled = _forces(layout, "plate", scale)
    assert base.slack.max() < 1e-9 and scaled.slack.max() < 1e-9
    assert scaled.u.max() == pytest.approx(scale * base.u.max(), rel=1e-6)
    assert scaled.objective == pytest.approx(scale * base.objective, rel=1e-6)


@pytest.mark.parametrize("k", [1, 2, 3])
def test_a_support_under_a_failing_cantilever_never_hurts(k):
    """A 1x1 column under the tip (x = 8) of the table cantilever."""
    before = analyze(cantilever(k), "table")
    rows = cantilever(k).bricks.tolist() + [[8, 0, 0, 1, 1]]
    after = analyze(lay(rows), "table")
    assert not before.stable and after.stable
    assert after.brick_slack.sum() <= before.brick_slack.sum() + 1e-12
    assert before.utilisation_kind == "not-measured" and after.utilisation_kind == "exact"


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_brick_order_does_not_matter(seed):
    rows = np.array(cantilever(3).bricks.tolist() + [[0, 1, 0, 2, 1], [3, 1, 1, 2, 1]])
    perm = np.random.default_rng(seed).permutation(len(rows))
    a = _forces(lay(rows), "plate")[1]
    b = _forces(lay(rows[perm]), "plate")[1]
    assert a.objective == pytest.approx(b.objective, rel=1e-7, abs=1e-12)
    ra, rb = analyze(lay(rows), "plate"), analyze(lay(rows[perm]), "plate")
    assert ra.stable == rb.stable
    assert ra.method == rb.method
    assert ra.max_utilisation == pytest.approx(rb.max_utilisation, rel=1e-6, abs=1e-9,
                                               nan_ok=True)


# ---------------------------------------------------------------------------------------
# a second solution path: a dense LP written brick by brick, cell by cell


def dense_objective(rows, support: str) -> float:
    """The same model, assembled differently: a dense matrix filled by Python loops over
    bricks and cells, press at the four corners of every shared *cell* (the same cone as
    the rectangle's corners), joints found by comparing every pair of bricks' cell sets,
    and components by a union-find of its own. (The torques are about each brick's centre
    as in the sparse LP: the L1 size of a torque slack depends on the reference point.)"""
    from scipy.optimize import linprog

    rows = [tuple(int(v) for v in r) for r in rows]
    n = len(rows)
    zmin = min(r[2] for r in rows)
    mass = {(1, 1): 0.43, (1, 2): 0.81, (1, 3): 1.19, (1, 4): 1.57, (1, 6): 2.28,
            (1, 8): 3.03, (2, 2): 1.15, (2, 3): 1.66, (2, 4): 2.16, (2, 6): 3.23,
            (2, 8): 4.30}
    cells = [{(x, y) for x in range(r[0], r[0] + r[3]) for y in range(r[1], r[1] + r[4])}
             for r in rows]
    # joints as (lower or -1, upper, shared cells)
    joints = [(-1, i, sorted(cells[i])) for i in range(n) if rows[i][2] == zmin]
    for i in range(n):
        for j in range(n):
            if rows[j][2] == rows[i][2] + 1 and cells[i] & cells[j]:
                joints.append((i, j, sorted(cells[i] & cells[j])))
    comp = list(range(n))  # union-find over the joints for the u per component

    def find(a):
        while comp[a] != a:
            a = comp[a]
        return a

    for lo, up, _ in joints:
        if lo >= 0:
            comp[find(lo)] = find(up)
    roots = sorted({find(i) for i in range(n)})
    cols = []  # (kind, joint, point, sign on upper)
    for jid, (lo, up, shared) in enumerate(joints):
        for (x, y) in shared:
            for px, py in ((x, y), (x + 1, y), (x, y + 1), (x + 1, y + 1)):
                cols.append(("press", jid, (px, py)))
        if lo >= 0 or support == "plate":
            for (x, y) in shared:
                cols.append(("pull", jid, (x + 0.5, y + 0.5)))
                cols.append(("over", jid, (x + 0.5, y + 0.5)))
    nf = len(cols)
    nvar = nf + 6 * n + len(roots)
    A = np.zeros((3 * n, nvar))
    b = np.zeros(3 * n)
    cost = np.zeros(nvar)
    ub = [None] * nvar
    npull = sum(1 for c in cols if c[0] == "pull")
    for k, (kind, jid, (px, py)) in enumerate(cols):
        lo, up, _ = joints[jid]
        s = 1.0 if kind == "press" else -1.0
        for brick, sign in ((up, s), (lo, -s)):
            if brick < 0:
                continue
            bx, by = rows[brick][0] + rows[brick][3] / 2, rows[brick][1] + rows[brick][4] / 2
            A[3 * brick, k] += sign
            A[3 * brick + 1, k] += sign * (py - by)
            A[3 * brick + 2, k] += sign * (px - bx)
        if kind == "pull":
            ub[k] = 1.0
            cost[k] = EPS / max(npull, 1)
        elif kind == "over":
            cost[k] = W_OVER
    for i, r in enumerate(rows):
        w = mass[tuple(sorted(r[3:]))] * 9.81e-3 / T
        b[3 * i] = w
        for m in range(3):
            A[3 * i + m, nf + 3 * i + m] = 1.0
            A[3 * i + m, nf + 3 * n + 3 * i + m] = -1.0
    cost[nf:nf + 6 * n] = W_SLACK
    cost[nf + 6 * n:] = 1.0
    Aub, bub = [], []
    for jid, (lo, up, shared) in enumerate(joints):
        if lo < 0 and support == "table":
            continue
        row = np.zeros(nvar)
        for k, c in enumerate(cols):
            if c[1] == jid and c[0] in ("pull", "over"):
                row[k] = 1.0
        row[nf + 6 * n + roots.index(find(up))] = -len(shared)
        Aub.append(row)
        bub.append(0.0)
    res = linprog(cost, A_ub=np.array(Aub) if Aub else None, b_ub=bub if Aub else None,
                  A_eq=A, b_eq=b, bounds=[(0, u) for u in ub], method="highs")
    assert res.status == 0
    return float(res.fun)


TINY = {
    "2x4": [[0, 0, 0, 2, 4]],
    "cantilever1": cantilever(1).bricks.tolist(),
    "cantilever6": cantilever(6).bricks.tolist(),
    "t": [[3, 0, 0, 2, 1], [0, 0, 1, 8, 1]],
    "bridge": [[0, 0, 0, 1, 2], [3, 0, 0, 1, 2], [0, 0, 1, 4, 2], [1, 1, 2, 2, 2]],
    "floating": [[0, 0, 0, 2, 2], [3, 0, 1, 1, 1]],
}


@pytest.mark.parametrize("support", ["table", "plate"])
@pytest.mark.parametrize("name", sorted(TINY))
def test_dense_formulation_gives_the_same_objective(name, support):
    rows = TINY[name]
    _, sol = _forces(lay(rows), support)
    assert sol.objective == pytest.approx(dense_objective(rows, support), rel=1e-6, abs=1e-9)


# ---------------------------------------------------------------------------------------
# the screen is sound: whenever it answers, the LP agrees


@st.composite
def stacks(draw):
    """Random small stacks: each layer's bricks placed over the previous layer's cells."""
    rng = np.random.default_rng(draw(st.integers(0, 10_000)))
    from strategies import random_layout_rows

    return random_layout_rows(rng, (6, 4, 4))


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(stacks(), st.sampled_from(["table", "plate"]))
def test_screen_answers_only_when_the_lp_says_stable(rows, support):
    rows = np.asarray(rows)
    if len(rows) == 0:
        return
    layout = Layout.from_bricks((6, 4, 4), rows)
    c = contacts(layout, support)
    pull = load_path(c, layout.bricks[:, 2])
    lp = analyze(layout, support, method="lp")
    if pull is not None:
        assert lp.stable
        scr = analyze(layout, support, method="screen")
        assert scr.method == "screen" and scr.stable
        assert lp.max_utilisation <= scr.max_utilisation + 1e-6


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.data(), st.sampled_from(["table", "plate"]))
def test_screen_is_sound_on_warm_start_layouts(data, support):
    """Dense layouts of random shapes (OP warm start): whatever answers agrees with the
    exact simplex LP, and an exact figure is the simplex LP's."""
    from strategies import voxel_grids

    from legocp.solve import solve

    vox = data.draw(voxel_grids(max_side=6, max_height=4))
    layout = solve(vox, warm="op", windows="none", bounds=False, physics=None).layout
    auto = analyze(layout, support)
    if auto.method == "floating":  # a part in the air: the LP must agree
        assert analyze(layout, support, method="lp").stable is False
    if auto.stable is not None and auto.method != "floating":
        lp = analyze(layout, support, method="lp")
        assert auto.stable == lp.stable
        if auto.stable and auto.utilisation_kind == "exact":
            assert auto.max_utilisation == pytest.approx(lp.max_utilisation, abs=1e-3)


# ---------------------------------------------------------------------------------------
# command line


def test_analyze_command(tmp_path, capsys):
    tip = tmp_path / "tip.json"
    write_layout(tip, cantilever(1))
    assert main(["analyze", str(tip)]) == EXIT_DISCONNECTED
    assert "UNSTABLE" in capsys.readouterr().out
    png, ldr = tmp_path / "h.png", tmp_path / "h.ldr"
    assert main(["analyze", str(tip), "--support", "plate", "--json", "--heatmap",
                 str(png)]) == EXIT_OK
    rec = json.loads(capsys.readouterr().out)
    assert rec["stable"] is True and rec["failing_joints"] == 0
    assert rec["max_utilisation"] == pytest.approx(6 * W8 / T, rel=1e-3)
    assert rec["utilisation_kind"] == "exact"
    assert png.stat().st_size > 0
    assert main(["analyze", str(tip), "--heatmap", str(ldr)]) == EXIT_DISCONNECTED
    text = ldr.read_text()
    assert "3004.dat" in text and "3008.dat" in text
    assert main(["analyze", str(tmp_path / "missing.json")]) == EXIT_BAD_INPUT
    with pytest.raises(SystemExit) as exc:  # argparse's own one-line error
        main(["analyze", str(tip), "--heatmap", str(tmp_path / "h.jpg")])
    assert exc.value.code == EXIT_BAD_INPUT


def test_a_spent_wall_clock_budget_leaves_the_answer_undecided():
    r = analyze(cantilever(2), "table", time_limit=1e-9)
    assert r.stable is None and r.method == "lp-timeout"
    assert r.summary()["max_utilisation"] is None
    assert r.summary()["utilisation_kind"] == "not-measured"
    assert "undecided" in r.human(cantilever(2).bricks)[0]


def test_an_iteration_budget_that_runs_out_leaves_the_answer_undecided(monkeypatch):
    import legocp.physics as physics

    monkeypatch.setattr(physics, "IPM_ITERATIONS", 1)
    monkeypatch.setattr(physics, "SIMPLEX_BRICKS", 0)
    monkeypatch.setattr(physics, "LADDER", (physics.Step("ipm", None, physics._interior_point),))
    # a wide slab with a cantilever: not decidable in one iteration
    rows = [[x, y, 0, 1, 1] for x in range(8) for y in range(8)] + [[0, 0, 1, 8, 1]]
    r = analyze(lay(rows), "table")
    assert r.stable is None and r.method == "undecided"
    assert "iteration budget" in r.human(lay(rows).bricks)[0]


def test_solve_reports_physics(tmp_path, capsys):
    box = tmp_path / "box.npy"
    np.save(box, np.ones((4, 4, 3), dtype=bool))
    base = ["solve", str(box), "--windows", "none", "--quiet", "--json"]
    assert main(base + ["--physics-time", "30"]) == EXIT_OK
    rec = json.loads(capsys.readouterr().out)
    assert rec["stable"] is True and rec["failing_joints"] == 0
    assert rec["support"] == "table" and rec["physics_method"] in ("ipm", "lp")
    assert rec["utilisation_kind"] == "exact"
    assert main(base + ["--no-physics"]) == EXIT_OK
    assert "stable" not in json.loads(capsys.readouterr().out)


# ---------------------------------------------------------------------------------------
# the interior point feasibility LP (method "ipm") decides as the maximin LP does


def test_interior_point_matches_linprog_on_a_small_lp():
    from scipy.optimize import linprog

    from legocp.physics.ipm import interior_point

    rng = np.random.default_rng(0)
    A = rng.standard_normal((5, 12))
    b = A @ rng.random(12)
    c = rng.random(12)
    up = np.full(12, np.inf)
    up[:4] = 1.0
    r = interior_point(c, A, b, up, tol=1e-8)
    ref = linprog(c, A_eq=A, b_eq=b, bounds=list(zip([0] * 12, up)), method="highs")
    assert r.converged and r.objective == pytest.approx(ref.fun, rel=1e-6)


def test_ipm_on_the_hand_checked_cantilever():
    """On a table the 1x2 + 1x8 tips (a brick named); on a plate it holds."""
    r = analyze(cantilever(1), "table", method="ipm")
    assert r.method in ("ipm", "lp") and not r.stable and len(r.failing_bricks) >= 1
    r = analyze(cantilever(1), "plate", method="ipm")
    assert r.stable and r.method == "ipm" and np.isnan(r.max_utilisation)
    assert r.summary()["max_utilisation"] is None
    assert r.summary()["utilisation_kind"] == "not-measured"


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(stacks(), st.sampled_from(["table", "plate"]))
def test_ipm_decides_as_the_maximin_lp(rows, support):
    rows = np.asarray(rows)
    if len(rows) == 0:
        return
    layout = Layout.from_bricks((6, 4, 4), rows)
    lp = analyze(layout, support, method="lp")
    ipm = analyze(layout, support, method="ipm")
    assert ipm.stable == lp.stable
    if not ipm.stable:  # which bricks fail is not unique across optima, that some do is
        assert len(ipm.failing_bricks) + len(ipm.failing_joints) > 0


def test_summary_lines_of_an_answer_without_utilisation():
    # the interior point answer ("ipm", above 100 bricks) decides stability but measures
    # no utilisation: the terminal line says so instead of failing on None
    from legocp.physics.report import describe

    rec = {"stable": True, "support": "table", "physics_method": "ipm",
           "max_utilisation": None, "utilisation_kind": "not-measured", "failing_joints": 0,
           "failing_bricks": 0, "physics_seconds": 0.05}
    (line,) = describe(rec)
    assert "stable, utilisations not measured" in line


# ---------------------------------------------------------------------------------------
# the interior point method's factorisation (SuperLU, METIS ordering above a few thousand
# bricks), its early stop, and its certificate of instability


def _feasibility(layout, support, **kw):
    from legocp.physics.lp import solve_feasibility

    c = contacts(layout, support)
    _, labels = components(layout)
    return solve_feasibility(c, labels.astype(np.int64), **kw)


def _verdict(sol):
    from legocp.physics.lp import OVER_TOL, SLACK_TOL

    if sol is None:
        return None
    return bool((np.abs(sol.slack).sum(axis=1) <= SLACK_TOL).all() and (sol.over <= OVER_TOL).all())


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_normal_solver_agrees_with_a_dense_solve(seed):
    import scipy.sparse as sp

    from legocp.physics.ipm import NormalSolver

    rng = np.random.default_rng(seed)
    A = sp.random(30, 80, density=0.1, random_state=seed, format="csr") + sp.eye(30, 80)
    A = sp.csr_matrix(A)
    theta = np.exp(rng.normal(size=80) * 3)
    r = rng.normal(size=30)
    dense = np.linalg.solve((A.toarray() * theta) @ A.toarray().T, r)
    for ordered in (True, False):
        ns = NormalSolver(A, ordered=ordered)
        ns.factor(theta)
        assert np.allclose(ns.solve(r), dense, rtol=1e-6, atol=1e-9), ordered
        ns.factor(theta * 2.0)  # a second numeric factorisation on the same pattern
        assert np.allclose(ns.solve(r), dense / 2.0, rtol=1e-6, atol=1e-9)


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(stacks(), st.sampled_from(["table", "plate"]))
def test_every_factorisation_path_decides_as_the_simplex(rows, support):
    """The METIS ordering with the early stops, SuperLU's own ordering run to
    convergence, and the projected start, against the exact simplex LP."""
    rows = np.asarray(rows)
    if len(rows) == 0:
        return
    layout = Layout.from_bricks((6, 4, 4), rows)
    exact = analyze(layout, support, method="lp").stable
    new = _feasibility(layout, support, ordering="metis")
    old = _feasibility(layout, support, ordering="auto", early=False)
    projected = _feasibility(layout, support, start="projected")
    assert _verdict(new) == exact
    assert _verdict(projected) == exact
    if old is not None:
        assert _verdict(old) == exact
    if not exact:
        assert "unstable certified" in new.status or "(not converged)" not in new.status


def _certificate_inputs(layout, support):
    from legocp.physics.lp import _height_potential, assemble

    c = contacts(layout, support)
    _, labels = components(layout)
    cost, A, b, *_ = assemble(c, labels.astype(np.int64))
    J, K = c.n_joints, len(c.knob_joint)
    s0 = 4 * J + 2 * K
    return A[:, :s0].tocsc().T.tocsr(), b, 4 * J, _height_potential(c)


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(stacks(), st.sampled_from(["table", "plate"]), st.integers(0, 2**31 - 1),
       st.floats(1e-3, 1e4))
def test_no_dual_vector_certifies_a_stable_layout_unstable(rows, support, seed, scale):
    """The instability certificate is sound: on layouts the exact LP finds stable, no dual
    vector whatever (random ones here, of any scale) gives a positive bound."""
    from legocp.physics.lp import infeasibility_bound

    rows = np.asarray(rows)
    if len(rows) == 0:
        return
    layout = Layout.from_bricks((6, 4, 4), rows)
    if not analyze(layout, support, method="lp").stable:
        return
    At, b, n_press, h = _certificate_inputs(layout, support)
    rng = np.random.default_rng(seed)
    for _ in range(5):
        y = rng.normal(size=len(b)) * scale
        assert infeasibility_bound(At, b, y, n_press, h)[0] <= 0


def test_the_certificate_of_a_floating_brick_and_of_the_tipping_cantilever():
    from legocp.physics.lp import infeasibility_bound

    # a brick in the air: y = 1 on its force row proves it (its weight, nothing holds it)
    floating = lay([[0, 0, 0, 2, 2], [4, 0, 1, 2, 1]])
    At, b, n_press, h = _certificate_inputs(floating, "table")
    y = np.zeros(len(b))
    y[3] = 1.0
    bound, _ = infeasibility_bound(At, b, y, n_press, h)
    assert bound == pytest.approx(b[3] - 1e-5)
    # the interior point method certifies the cantilever unstable on its own
    sol = _feasibility(cantilever(1), "table")
    assert "unstable certified" in sol.status and not _verdict(sol)
    assert analyze(cantilever(1), "table", method="ipm").method == "ipm"


def test_heights_without_layers_match_the_layers():
    from legocp.physics.lp import _height_potential

    layout = lay([[0, 0, 0, 2, 2], [0, 0, 1, 2, 4], [0, 2, 2, 2, 2], [5, 0, 2, 1, 1],
                  [5, 0, 3, 1, 2]])
    c = contacts(layout, "table")
    h = _height_potential(c)
    assert h[0::3].tolist() == [1.0, 2.0, 3.0, 3.0, 4.0]
    h2 = _height_potential(dataclasses.replace(c, layer=None))
    # the floating pair gets an arbitrary offset; differences along joints are what count
    assert h2[0:9:3].tolist() == [1.0, 2.0, 3.0] and h2[12] - h2[9] == 1.0


def test_a_perforated_layout_is_decided_unstable_by_the_interior_point_alone():
    """Hollow shells with holes leave parts hanging: the interior point method proves them
    unstable itself (its primal residual stalls near 3e-6 on such layouts, so before the
    certificate it fell back on the cubic simplex LP)."""
    from strategies import random_layout_rows

    rng = np.random.default_rng(3)
    rows = np.asarray(random_layout_rows(rng, (12, 10, 8)))
    keep = np.random.default_rng(4).random(len(rows)) > 0.15
    layout = Layout.from_bricks((12, 10, 8), rows[keep])
    r = analyze(layout, "table", method="ipm")
    assert r.method == "ipm"
    assert r.stable == analyze(layout, "table", method="lp").stable


@pytest.mark.parametrize("rows", [[], [[0, 0, 0, 1, 1]], [[0, 0, 0, 2, 1], [1, 0, 1, 2, 1]]])
def test_the_interior_point_on_empty_and_tiny_layouts(rows):
    layout = Layout.from_bricks((4, 2, 3), np.asarray(rows, dtype=np.int64).reshape(-1, 5))
    for support in ("table", "plate"):
        assert analyze(layout, support, method="ipm").stable is True


def test_normal_solver_twins_form_the_same_matrix():
    """Columns equal up to sign (``twins``) add the same ``a a^T``: forming the normal
    matrix from the distinct columns only, their theta summed, solves the same system."""
    import scipy.sparse as sp

    from legocp.physics.ipm import NormalSolver

    rng = np.random.default_rng(3)
    B = sp.random(12, 20, density=0.3, random_state=rng, format="csr") + sp.eye(12, 20)
    A = sp.hstack([B, -B[:, :7]], format="csr")  # columns 20..26 repeat 0..6, negated
    twins = np.concatenate([np.arange(20), np.arange(7)])
    theta = rng.uniform(0.1, 2.0, A.shape[1])
    r = rng.normal(size=12)
    plain, merged = NormalSolver(A), NormalSolver(A, twins=twins)
    plain.factor(theta)
    merged.factor(theta)
    assert np.allclose(plain.solve(r), merged.solve(r), rtol=1e-8, atol=1e-10)
    with pytest.raises(ValueError):
        NormalSolver(A, twins=np.concatenate([np.arange(20), np.arange(20, 27) - 1]))


def test_a_projected_stable_answer_balances_in_the_lps_own_matrix():
    """The interior point's projected point (accepted a factorisation early) is measured
    like any answer: its press and pull balance every brick of the LP's own matrix within
    SLACK_TOL, with every pull within capacity."""
    from legocp.physics.lp import OVER_TOL, SLACK_TOL, assemble

    floor = [[x, y, 0, 1, 1] for x in range(10) for y in range(11)]
    rows = floor + [[0, 0, 1, 2, 4], [2, 0, 1, 4, 2], [1, 1, 2, 4, 2], [0, 4, 1, 2, 2]]
    layout = lay(rows)
    sol = _feasibility(layout, "table")
    assert _verdict(sol) is True
    c = contacts(layout, "table")
    _, A, b, *_ = assemble(c, np.zeros(c.n_bricks, np.int64))
    x = np.concatenate([sol.press.ravel(), sol.pull - sol.over, sol.over])
    per_brick = np.abs(A[:, :len(x)] @ x - b).reshape(-1, 3).sum(axis=1)
    assert per_brick.max() <= SLACK_TOL
    assert sol.press.min() >= 0 and (sol.over <= OVER_TOL).all()


# ---------------------------------------------------------------------------------------
# the exact maximin figure (Clarabel, legocp.physics.maximin) and what the figures say


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(stacks(), st.sampled_from(["table", "plate"]))
def test_maximin_agrees_with_the_simplex_lp(rows, support):
    """Clarabel's maximin answers exactly when the simplex LP says stable, with the same
    worst utilisation; its forces balance every brick (they are measured, not trusted)."""
    rows = np.asarray(rows)
    if len(rows) == 0:
        return
    layout = Layout.from_bricks((6, 4, 4), rows)
    lp = analyze(layout, support, method="lp")
    mm = analyze(layout, support, method="maximin")
    if lp.stable:
        assert mm.stable and mm.utilisation_kind == "exact"
        assert mm.max_utilisation == pytest.approx(lp.max_utilisation, abs=1e-4)
        assert (mm.brick_slack <= 1e-5 * T).all()
    else:
        assert mm.stable is None  # it cannot prove a layout unstable


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(stacks(), st.sampled_from(["table", "plate"]), st.integers(0, 2**31 - 1),
       st.floats(1e-3, 1e3))
def test_no_multipliers_bound_the_maximin_above_the_exact_figure(rows, support, seed, scale):
    """The maximin's lower bound is sound: on layouts the simplex LP finds stable, no
    multipliers whatever (random ones here, of any scale) bound any component above the
    exact figure (which the simplex LP gives), and the maximin's own answer is certified
    by it."""
    from legocp.physics.lp import assemble
    from legocp.physics.maximin import maximin_lower_bound, solve_maximin

    rows = np.asarray(rows)
    if len(rows) == 0:
        return
    layout = Layout.from_bricks((6, 4, 4), rows)
    ref = analyze(layout, support, method="lp")
    if not ref.stable:
        return
    c = contacts(layout, support)
    labels = components(layout)[1].astype(np.int64)
    _, A_eq, b_eq, A_ub, _, _ = assemble(c, labels)
    Af = A_eq[:, :4 * c.n_joints + len(c.knob_joint)]
    rng = np.random.default_rng(seed)
    for _ in range(5):
        lb = maximin_lower_bound(c, labels, Af, b_eq, rng.normal(size=len(b_eq)) * scale,
                                 rng.normal(size=A_ub.shape[0]) * scale)
        assert lb.max(initial=-np.inf) <= ref.max_utilisation + 1e-9
    sol = solve_maximin(c, labels)
    assert sol.status.startswith("maximin, exact")
    assert float(sol.u.max()) - 1e-4 <= ref.max_utilisation + 1e-9 <= float(sol.u.max()) + 1e-9


def test_a_figure_certified_only_within_the_figure_gap_is_an_upper_bound(monkeypatch):
    """With the exact threshold at 0, every maximin answer is certified only within
    FIGURE_GAP: the analysis labels it an upper bound (summary and text), at least the
    exact figure and within the gap of it; with the gap at 0 no figure is certified and
    the interior point decides, its figure not measured."""
    import legocp.physics.maximin as maximin

    floor = [[x, y, 0, 1, 1] for x in range(12) for y in range(12)]
    layout = lay(floor + [[0, 0, 1, 8, 1], [4, 2, 1, 2, 4]])
    ref = analyze(layout, "plate", method="lp")
    monkeypatch.setattr(maximin, "EXACT_GAP", 0.0)
    r = analyze(layout, "plate")
    assert r.method == "maximin" and r.stable and r.utilisation_kind == "upper-bound"
    assert ref.max_utilisation - 1e-9 <= r.max_utilisation <= ref.max_utilisation + 0.02
    assert r.record(layout.bricks)["utilisation_kind"] == "upper-bound"
    assert "at most" in " ".join(r.human(layout.bricks))
    monkeypatch.setattr(maximin, "FIGURE_GAP", -1.0)
    r = analyze(layout, "plate")
    assert r.method == "ipm" and r.stable and r.utilisation_kind == "not-measured"


def test_mid_size_layouts_get_the_exact_figure_and_large_ones_say_not_measured(monkeypatch):
    """Above SIMPLEX_BRICKS the maximin LP decides a standing layout with its figure;
    above EXACT_BRICKS the interior point decides, no figure is reported, and the summary
    and the text say so."""
    import legocp.physics as physics

    floor = [[x, y, 0, 1, 1] for x in range(12) for y in range(12)]
    layout = lay(floor + [[0, 0, 1, 8, 1], [4, 2, 1, 2, 4]])
    r = analyze(layout, "plate")
    assert r.method == "maximin" and r.stable and r.utilisation_kind == "exact"
    ref = analyze(layout, "plate", method="lp")
    assert r.max_utilisation == pytest.approx(ref.max_utilisation, abs=1e-4)
    small = physics.Step("maximin", 10, physics._maximin)
    monkeypatch.setattr(physics, "LADDER", (physics.LADDER[0], small, physics.LADDER[2]))
    monkeypatch.setattr(physics, "UTILISATION", small)
    big = analyze(layout, "plate")
    assert big.stable and big.utilisation_kind == "not-measured"
    rec = big.record(layout.bricks)
    assert rec["max_utilisation"] is None and rec["utilisation_kind"] == "not-measured"
    assert "not measured" in big.human(layout.bricks)[0]
    json.loads(json.dumps(rec, allow_nan=False))


def test_figures_are_the_same_run_to_run():
    floor = [[x, y, 0, 1, 1] for x in range(12) for y in range(12)]
    layout = lay(floor + [[0, 0, 1, 8, 1], [4, 2, 1, 2, 4]])
    a, b = analyze(layout, "plate"), analyze(layout, "plate")
    assert a.record(layout.bricks) | {"physics_seconds": 0} == \
        b.record(layout.bricks) | {"physics_seconds": 0}


def test_failing_joints_write_no_nan_and_the_heatmap_shows_them_red(tmp_path):
    """An unstable layout decided by the interior point (no utilisations): the failing
    joints' utilisation is null in strict JSON, the text has no "nan", and the heatmap
    colours the failing joint's bricks red and the rest grey, saying so in its caption."""
    from legocp.physics.report import (OVER_RGB, UNMEASURED_RGB, heatmap_caption,
                                       utilisation_ldraw_colors, utilisation_rgb)

    floor = [[x, y, 0, 1, 1] for x in range(12) for y in range(12)]
    layout = lay(floor + [[0, 0, 1, 1, 1], [0, 0, 2, 8, 1], [0, 0, 3, 8, 1], [0, 0, 4, 8, 1],
                          [0, 0, 5, 8, 1], [0, 0, 6, 8, 1], [0, 0, 7, 8, 1]])
    r = analyze(layout, "plate", capacity=0.002)
    assert r.stable is False and r.method == "ipm" and len(r.failing_joints)
    assert r.utilisation_kind == "not-measured"
    rec = r.record(layout.bricks)
    text = json.dumps(rec, allow_nan=False)
    assert "NaN" not in text and all(j["utilisation"] is None for j in rec["failing_joint_list"])
    lines = "\n".join(r.human(layout.bricks))
    assert "nan" not in lines.lower() and "over capacity" in lines
    rgb = utilisation_rgb(r)
    fj = r.failing_joints
    red = np.unique(np.concatenate([r.joint_lower[fj], r.joint_upper[fj]]))
    red = red[(red >= 0) & ~np.isin(red, r.failing_bricks)]
    assert len(red) and np.allclose(rgb[red], OVER_RGB)
    others = np.setdiff1d(np.arange(layout.n_bricks), np.concatenate([red, r.failing_bricks]))
    assert np.allclose(rgb[others], UNMEASURED_RGB)
    assert (utilisation_ldraw_colors(r)[red] == 4).all()
    caption = heatmap_caption(layout.n_bricks, r)
    assert "not measured" in caption and "failing joint" in caption


def test_the_verdict_and_figures_do_not_depend_on_the_load(tmp_path):
    """The same analysis in two fresh processes while CPU-bound processes compete for the
    cores: the same JSON line (the seconds aside). The budgets count iterations."""
    import subprocess
    import sys

    floor = [[x, y, 0, 1, 1] for x in range(12) for y in range(12)]
    path = tmp_path / "lay.json"
    write_layout(path, lay(floor + [[0, 0, 1, 8, 1], [4, 2, 1, 2, 4], [1, 0, 2, 8, 1]]))
    cmd = [sys.executable, "-m", "legocp.cli", "analyze", str(path), "--support", "plate", "--json"]
    busy = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(4)]
    try:
        lines = [subprocess.run(cmd, capture_output=True, text=True, check=True).stdout
                 for _ in range(2)]
    finally:
        for p in busy:
            p.kill()
            p.wait()
    recs = [json.loads(line) for line in lines]
    for r in recs:
        r.pop("physics_seconds")
    assert recs[0] == recs[1]
    assert recs[0]["stable"] is True and recs[0]["utilisation_kind"] == "exact"


def test_a_floating_part_is_named_before_any_lp():
    """A part that touches no support decides the layout unstable at once ("floating"),
    as the exact LP says; the part's bricks are the failing ones."""
    layout = lay([[0, 0, 0, 2, 2], [0, 0, 1, 2, 2], [4, 0, 2, 1, 1], [4, 0, 3, 1, 1]],
                 shape=(5, 2, 4))
    for support in ("table", "plate"):
        r = analyze(layout, support)
        assert r.method == "floating" and not r.stable
        assert r.failing_bricks.tolist() == [2, 3]
        assert r.summary()["utilisation_kind"] == "not-measured"
        assert analyze(layout, support, method="lp").stable is False
    assert floating_bricks(lay([[0, 0, 0, 2, 2], [0, 0, 1, 2, 2]])).tolist() == []


def test_the_interior_point_decides_when_the_maximin_does_not(monkeypatch):
    """A layout the maximin LP does not find standing goes on to the interior point: with
    the maximin made to fail in the ladder, the interior point decides, and the figure is
    measured after it (by the maximin step of UTILISATION, not the failed one)."""
    import legocp.physics as physics

    monkeypatch.setattr(physics, "LADDER", (
        physics.Step("maximin", physics.EXACT_BRICKS, lambda *a: None),
        physics.Step("ipm", None, physics._interior_point)))
    floor = [[x, y, 0, 1, 1] for x in range(12) for y in range(12)]
    layout = lay(floor + [[0, 0, 1, 8, 1], [4, 2, 1, 2, 4]])
    r = analyze(layout, "plate")
    assert r.method == "ipm" and r.stable and r.utilisation_kind == "exact"
    assert r.max_utilisation == pytest.approx(
        analyze(layout, "plate", method="lp").max_utilisation, abs=1e-4)


def test_a_mid_size_layout_that_cannot_stand_gets_the_interior_points_verdict():
    """The maximin LP cannot prove a layout unstable: the interior point does, as before."""
    floor = [[x, y, 0, 1, 1] for x in range(12) for y in range(12)]
    layout = lay(floor + [[0, 0, 1, 1, 1], [0, 0, 2, 8, 1]])
    r = analyze(layout, "table")
    assert r.stable is False and r.method == "ipm" and r.utilisation_kind == "not-measured"
    assert r.failing_bricks.tolist() or r.failing_joints.tolist()


def test_the_maximin_decides_when_the_interior_point_does_not(monkeypatch):
    """The ladder's next step answers when one gives up: with the interior point made to
    fail, the maximin LP finds the mid-size layout stable, with the exact figure."""
    import legocp.physics as physics

    monkeypatch.setattr(physics, "LADDER", (
        physics.Step("ipm", None, lambda *a: None),
        physics.Step("maximin", physics.EXACT_BRICKS, physics._maximin)))
    floor = [[x, y, 0, 1, 1] for x in range(12) for y in range(12)]
    layout = lay(floor + [[0, 0, 1, 8, 1], [4, 2, 1, 2, 4]])
    r = analyze(layout, "plate")
    assert r.method == "maximin" and r.stable and r.utilisation_kind == "exact"
    assert r.max_utilisation == pytest.approx(
        analyze(layout, "plate", method="lp").max_utilisation, abs=1e-4)


# ---------------------------------------------------------------------------------------
# legocp.physics.csc: the numpy CSC matrices the LPs are assembled as


@settings(max_examples=40, deadline=None)
@given(st.integers(1, 7), st.integers(1, 7), st.integers(0, 40), st.integers(0, 2**31 - 1))
def test_the_numpy_csc_matrices_are_scipys(m, n, nnz, seed):
    """COO assembly (duplicates summed, explicit zeros kept), stacking, column selection and
    both products give scipy.sparse's arrays and figures."""
    import scipy.sparse as sp

    from legocp.physics import csc

    rng = np.random.default_rng(seed)
    rows, cols = rng.integers(0, m, nnz), rng.integers(0, n, nnz)
    vals = rng.integers(-2, 3, nnz).astype(float)
    A = csc.CSC.from_coo(rows, cols, vals, (m, n))
    S = sp.coo_matrix((vals, (rows, cols)), shape=(m, n)).tocsc()
    for mine, ref in ((A, S), (csc.vstack([A, -A]), sp.vstack([S, -S], format="csc")),
                      (csc.hstack([A, csc.identity(m), csc.zeros(m, 2)]),
                       sp.hstack([S, sp.identity(m), sp.csc_matrix((m, 2))], format="csc"))):
        assert mine.indptr.tolist() == ref.indptr.tolist()
        assert mine.indices.tolist() == ref.indices.tolist()
        assert mine.data.tolist() == ref.data.tolist()
        x, y = rng.normal(size=mine.shape[1]), rng.normal(size=mine.shape[0])
        assert np.allclose(mine @ x, ref @ x) and np.allclose(mine.rmatvec(y), ref.T @ y)
        assert (mine.tocsc() != ref).nnz == 0
    keep = rng.integers(0, n, 5)
    assert np.array_equal(A[:, keep].toarray(), S[:, keep].toarray())
    assert np.array_equal(A[:, : n // 2].toarray(), S[:, : n // 2].toarray())
