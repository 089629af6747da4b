"""The work budget's charges: counts the pieces report themselves, never a clock.

The stand phase (:func:`legocp.stable.make_stable`) charges each force analysis by what
its solvers counted (``StabilityReport.steps``), each window by CP-SAT's deterministic
time and placements, :func:`legocp.stable.cannot_stand` by its LPs and cells; the prover
(:func:`legocp.prove.prove`) each region solve by its deterministic time and placements.
The same input then charges the same work, which these tests pin in one process (the
loaded case is tests/test_reproducible.py).
"""

from __future__ import annotations

import numpy as np
import pytest

from legocp.budget import RATES, WorkBudget
from legocp.layout import Layout, validate_layout
from legocp.physics import analyze
from legocp.stable import analysis_work, cannot_stand, charge_analysis, make_stable


def lay(rows, shape=None):
    rows = np.asarray(rows, dtype=np.int64)
    if shape is None:
        shape = (int((rows[:, 0] + rows[:, 3]).max()), int((rows[:, 1] + rows[:, 4]).max()),
                 int(rows[:, 2].max()) + 1)
    return Layout.from_bricks(shape, rows)


def tee(L=20, H=2, W=2, post=2, h=3) -> np.ndarray:
    """A post under a centred bar (experiments/bench_stable.py's ``tee``)."""
    v = np.zeros((2 * L + post, max(W, post), h + H), bool)
    v[L:L + post, :post] = True
    v[:, :W, h:] = True
    return v


@pytest.mark.parametrize("method, counted", [("lp", "simplex_work"),
                                             ("maximin", "maximin_work"),
                                             ("ipm", "ipm_work")])
def test_each_step_of_the_analysis_reports_its_iterations(method, counted):
    floor = [[x, y, 0, 1, 1] for x in range(6) for y in range(6)]
    layout = lay(floor + [[0, 0, 1, 4, 2], [2, 2, 1, 2, 4]])
    rep = analyze(layout, "plate", method=method)
    (step,) = rep.steps
    assert step["method"] == method and step["bricks"] == layout.n_bricks
    assert step["iterations"] > 0
    work = analysis_work(rep)
    assert work[counted] > 0 and work["analyses"] == 1
    again = analysis_work(analyze(layout, "plate", method=method))
    assert again == work  # counts, not seconds


def test_the_default_ladder_lists_every_step_that_ran():
    # a small layout: the simplex LP alone; a mid-size one that stands: the maximin
    small = analyze(lay([[0, 0, 0, 2, 2], [0, 0, 1, 2, 4]], (2, 4, 2)), "table")
    assert [s["method"] for s in small.steps] == ["lp"]
    floor = [[x, y, 0, 1, 1] for x in range(12) for y in range(12)]
    mid = analyze(lay(floor + [[0, 0, 1, 8, 1], [4, 2, 1, 2, 4]]), "plate")
    assert mid.stable and [s["method"] for s in mid.steps] == ["maximin"]
    b = WorkBudget(10.0)
    cost = charge_analysis(b, mid)
    assert cost == pytest.approx(sum(RATES["stable"][k] * v
                                     for k, v in analysis_work(mid).items()))
    assert b.counts["stable"]["maximin_setup"] > 0


def test_cannot_stand_counts_its_lps_and_cells():
    vox = np.zeros((10, 1, 2), bool)
    vox[0, 0, 0] = True
    vox[:, 0, 1] = True
    counts: dict = {}
    assert cannot_stand(vox, "table", counts=counts)
    assert counts["cut_lps"] >= 1 and counts["cut_cells"] > 0
    again: dict = {}
    cannot_stand(vox, "table", counts=again)
    assert again == counts


def test_make_stable_charges_the_same_work_twice():
    from legocp.solve import solve

    vox = tee()
    r = solve(vox, windows="exact", seed=0, physics="table", bounds=False)
    runs = [make_stable(vox, r.layout, support="table", seed=0, time_limit=10.0)
            for _ in range(2)]
    (lay1, st1), (lay2, st2) = runs
    validate_layout(vox, lay1)
    np.testing.assert_array_equal(lay1.bricks, lay2.bricks)
    assert st1["work_used"] == st2["work_used"] > 0
    assert st1["result"] == st2["result"]
