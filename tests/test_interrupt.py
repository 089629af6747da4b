"""A real Ctrl-C (SIGINT) or SIGTERM during a long solve: exit 130, best layout written."""

import json
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from legocp.layout import read_layout, validate_layout


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_signal_writes_best_layout_and_exits_130(tmp_path, sig):
    rng = np.random.default_rng(0)
    vox = rng.random((24, 24, 10)) < 0.8
    path = tmp_path / "blob.npy"
    np.save(path, vox)
    out = tmp_path / "layout.json"
    proc = subprocess.Popen(
        [sys.executable, "-m", "legocp.cli", "solve", str(path), "--time-limit", "120",
         "--greedy-share", "0.01", "--out", str(out), "--json"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        # started with SIGINT ignored (a background job), Python would ignore Ctrl-C
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    time.sleep(6)  # interpreter start (slow on a loaded machine), warm start, a few windows
    proc.send_signal(sig)
    stdout, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 130, stderr
    summary = json.loads(stdout.strip().splitlines()[-1])
    assert summary["interrupted"] is True
    layout, doc = read_layout(out)
    validate_layout(vox, layout)
    assert doc["metrics"]["bricks"] == layout.n_bricks == summary["bricks"]
