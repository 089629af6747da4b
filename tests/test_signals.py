"""Ctrl-C and SIGTERM at the stages tests/test_interrupt.py (the LNS) does not reach.

Each test runs ``legocp`` in a fresh process, lets it reach a long stage and signals it.
The bound on the reaction is deliberately loose (the requirement is 2 s; the 2-core CI
machine is shared): what is tested is that the stage does not run to its own time limit
(60 s and more here), not how fast the machine is.
"""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from legocp import solve as solve_module
from legocp.layout import read_layout, validate_layout
from legocp.solve import solve

#: Seconds a signalled process may take to exit in these tests (see the module docstring).
REACTION = 15.0


def _default_sigint():
    # A child started with SIGINT ignored (as by a shell's background job, which CI may
    # be) never turns Ctrl-C into KeyboardInterrupt: give it the default disposition.
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _start(args, tmp_path):
    return subprocess.Popen([sys.executable, "-m", "legocp.cli", *args],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            cwd=tmp_path, preexec_fn=_default_sigint)


def _signal_and_wait(proc, sig, after: float):
    time.sleep(after)
    assert proc.poll() is None, proc.communicate()
    t0 = time.monotonic()
    proc.send_signal(sig)
    stdout, stderr = proc.communicate(timeout=120)
    return time.monotonic() - t0, stdout, stderr


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_signal_stops_a_long_cp_sat_solve(tmp_path, sig):
    # One CP-SAT model of this ragged 764-voxel blob does not finish in 60 s (a box does:
    # its per-layer tilings stack into a proven optimum in a second); before
    # legocp.cpsat.run_solver, a signal waited for the solve's end.
    from scipy import ndimage

    blob = ndimage.binary_opening(np.random.default_rng(5).random((18, 18, 10)) < 0.7)
    labels, _ = ndimage.label(blob)
    vox = labels == 1 + np.bincount(labels.ravel())[1:].argmax()
    np.save(tmp_path / "blob.npy", vox)
    proc = _start(["solve", "blob.npy", "--warm", "none", "--force", "--time-limit", "60",
                   "--json", "--out", "layout.json"], tmp_path)
    took, _, stderr = _signal_and_wait(proc, sig, after=8.0)
    assert proc.returncode == 130, stderr
    assert took < REACTION
    assert "interrupted" in stderr


def test_signal_stops_the_prover(tmp_path):
    # prove's CP-SAT region solves get up to --time-limit each.
    vox = np.random.default_rng(2).random((20, 20, 6)) < 0.75
    np.save(tmp_path / "blob.npy", vox)
    proc = _start(["prove", "blob.npy", "--time-limit", "300", "--out", "cert.json"],
                  tmp_path)
    time.sleep(8.0)
    if proc.poll() is not None:  # decided before the signal: nothing to test here
        pytest.skip("the prover finished before the signal")
    t0 = time.monotonic()
    proc.send_signal(signal.SIGINT)
    _, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 130, stderr
    assert time.monotonic() - t0 < REACTION


def test_interrupt_during_the_bounds_still_returns_the_layout(monkeypatch):
    # A complete layout exists once the search is over: Ctrl-C in the bounds keeps it.
    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(solve_module, "add_bounds", interrupted)
    vox = np.ones((6, 6, 3), dtype=bool)
    r = solve(vox, warm="op", windows="none", bounds=True)
    assert r.interrupted and "bounds" not in r.metrics
    validate_layout(vox, r.layout)


def test_sigterm_during_the_bounds_writes_the_layout(tmp_path):
    # --bound-time runs per-layer CP-SAT tilings for up to that many seconds.
    vox = np.random.default_rng(3).random((30, 30, 8)) < 0.8
    np.save(tmp_path / "blob.npy", vox)
    proc = _start(["solve", "blob.npy", "--windows", "none", "--bound-time", "300",
                   "--json", "--out", "layout.json"], tmp_path)
    took, stdout, stderr = _signal_and_wait(proc, signal.SIGTERM, after=8.0)
    assert proc.returncode == 130, stderr
    summary = json.loads(stdout.strip().splitlines()[-1])
    assert summary["interrupted"] is True
    layout, _ = read_layout(tmp_path / "layout.json")
    validate_layout(vox, layout)
    assert took < REACTION


def test_interrupt_during_the_stability_analysis_still_returns_the_layout(monkeypatch):
    import legocp.physics

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(legocp.physics, "analyze", interrupted)
    vox = np.ones((6, 6, 3), dtype=bool)
    r = solve(vox, warm="op", windows="none", bounds=False, physics="table")
    assert r.interrupted and "physics" not in r.metrics
    validate_layout(vox, r.layout)
