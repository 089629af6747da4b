"""The certified default with its LP bound beside the search (legocp.beside): the same
answer however the two threads are timed, legal layouts, sound and consistent bounds."""

from __future__ import annotations

import json
import random
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from legocp.beside import BesideBound, Lockstep
from legocp.bounds import layer_lp_bound
from legocp.budget import WorkBudget
from legocp.certify import certified_search
from legocp.layout import read_layout, validate_layout
from legocp.warm.op import op_warm_start


def ellipsoid(rx: int, ry: int, rz: int) -> np.ndarray:
    x, y, z = np.ogrid[-rx:rx + 1, -ry:ry + 1, -rz:rz + 1]
    return (x / rx) ** 2 + (y / ry) ** 2 + (z / rz) ** 2 <= 1.0


def rough(seed: int, dents: float = 0.03, radii=(17, 13, 9)) -> np.ndarray:
    """An ellipsoid with random dents: above the whole model's size (step 2 does not
    apply), with layer regions of many sizes for the LP bound."""
    rng = np.random.default_rng(seed)
    v = ellipsoid(*radii)
    v &= ~(rng.random(v.shape) < dents)
    return v


def tall(seed: int) -> np.ndarray:
    """A tall one (about 5,800 voxels) whose small layers' LPs end well within the
    budget, so that the search gets the bound's core for the rest."""
    return rough(seed, 0.02, (8, 6, 30))


def test_the_bound_at_a_work_is_the_lp_bound_of_that_budget():
    v = rough(0)
    beside = BesideBound(v, 5.0)
    final = beside.finish()
    works = beside._works
    assert works == sorted(works) and beside._bounds == sorted(beside._bounds)
    assert final == layer_lp_bound(v, WorkBudget(5.0))["bound"]
    # between two publications, the bound of a budget of that much work
    for a, b in zip(works[1:-1:7], works[2::7]):
        w = (a + b) / 2
        assert beside.bound_at(w) == layer_lp_bound(v, WorkBudget(w))["bound"]


def _run(v, monkeypatch=None, delay=None, threads=2, seconds=1.5, target=0.0):
    if delay is not None:  # the bound thread slowed at random: timing, not work
        publish = BesideBound._publish
        rng = random.Random(delay)

        def slow(self, *args):
            time.sleep(rng.random() * 0.05)
            publish(self, *args)

        monkeypatch.setattr(BesideBound, "_publish", slow)
    start = op_warm_start(v, seed=0)
    out = certified_search(v, start, target=target, seconds=seconds, seed=1,
                           threads=threads)
    validate_layout(v, out.layout)
    return out


FIGURES = ("bricks", "certified_bricks_bound", "certified_gap_percent", "search_work",
           "bound_work", "spare_work", "lp_regions", "windows_tried", "windows_paired", "work_used")


@pytest.mark.parametrize("target", [0.0, 0.05])
def test_beside_gives_the_same_answer_whatever_the_timing(monkeypatch, target):
    v = tall(0)
    fast = _run(v, target=target, seconds=2.0)
    with monkeypatch.context() as m:
        slow = _run(v, m, delay=3, target=target, seconds=2.0)
    np.testing.assert_array_equal(fast.layout.bricks, slow.layout.bricks)
    assert {k: fast.stats[k] for k in FIGURES} == {k: slow.stats[k] for k in FIGURES}
    s = fast.stats
    assert s["threads"] == 2 and s["certified_bricks_bound"] <= s["bricks"]
    assert s["search_work"] <= s["work_seconds"] + 0.5
    if target == 0.0:  # the whole budget: the bound ends, its core goes to window pairs
        assert s["windows_paired"] > 0 and s["spare_work"] > 0
        assert s["bound_work"] + s["spare_work"] <= 2.0 + 0.5
        assert s["certified_bricks_bound"] == layer_lp_bound(v, WorkBudget(2.0))["bound"] \
            or s["proven_optimal"]


def test_one_thread_is_the_bound_then_the_search():
    v = tall(1)
    out = _run(v, threads=1, seconds=2.0)
    s = out.stats
    assert s["threads"] == 1 and "bound_wait_seconds" not in s and s["bound_work"] > 0
    assert s["search_work"] + s["bound_work"] <= s["work_seconds"] + 0.5
    assert s["certified_bricks_bound"] <= s["bricks"]


def test_lockstep_answers_at_checkpoints_only():
    v = rough(3)
    beside = BesideBound(v, 2.0)
    seen = []
    lock = Lockstep(beside, lambda b: (1, b), every=0.5)
    assert lock(0.1) is None and lock(0.49) is None
    seen.append(lock(0.5))
    assert lock(0.7) is None
    seen.append(lock(1.9))  # passes 1.0 and 1.5: the bound at 1.5
    assert lock.seen == 1.5 and lock.checkpoints == 2
    assert seen[1][1] == beside.bound_at(1.5) >= seen[0][1] == beside.bound_at(0.5)
    beside.finish()


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_during_the_threads_writes_the_best_layout(tmp_path, sig):
    # the default rule above 5,000 voxels: the bound thread beside the search
    rng = np.random.default_rng(0)
    vox = rng.random((24, 24, 14)) < 0.8
    path = tmp_path / "blob.npy"
    np.save(path, vox)
    out = tmp_path / "layout.json"
    proc = subprocess.Popen(
        [sys.executable, "-m", "legocp.cli", "solve", str(path), "--gap", "0",
         "--no-physics", "--out", str(out), "--json"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    time.sleep(8)  # start-up on a loaded machine, the warm start, some windows
    proc.send_signal(sig)
    stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 130, stderr
    assert "Traceback" not in stderr
    summary = json.loads(stdout.strip().splitlines()[-1])
    assert summary["interrupted"] is True
    layout, _ = read_layout(out)
    validate_layout(vox, layout)
