"""Tests of 'legocp bench': the job runner, jobs.jsonl, the executors and the report.

Two tiny synthetic models in the BRICKS file layout stand in for the benchmark, so the
whole pipeline (jobs in their own processes, tables, statistics, plots) runs in seconds.
"""

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from scipy import stats as sps

from legocp.bench import jobs as J
from legocp.bench import paper, report
from legocp.cli import main
from legocp.voxels import surface_voxels

FIGURES = [name for name, *_ in report.FIGURES]
PAPER_TEXT = Path("/work/shared/paper/fanni-2022-outside-in-priority-lego.txt")


def _models() -> dict[str, np.ndarray]:
    rng = np.random.default_rng(3)
    blob = rng.random((7, 7, 4)) < 0.7  # ragged: the random warm start leaves detached bits
    blob[:, :, 0] = True
    arch = np.zeros((8, 3, 4), dtype=bool)
    arch[:2, :, :3] = arch[-2:, :, :3] = True  # two legs
    arch[:, :, 3] = True  # and the span on top
    return {"blob": blob, "arch": arch}


@pytest.fixture(scope="module")
def data(tmp_path_factory) -> Path:
    """A BRICKS-like folder: DATA/ndarrays/{name}.ply_low_{fill,out}.npy."""
    root = tmp_path_factory.mktemp("bricks")
    (root / "ndarrays").mkdir()
    for name, vox in _models().items():
        np.save(root / "ndarrays" / f"{name}.ply_low_fill.npy", vox)
        np.save(root / "ndarrays" / f"{name}.ply_low_out.npy", surface_voxels(vox))
    # Brickr's per-model figures, for one of the two models only
    (root / "brickr_measured.csv").write_text(
        "model,resolution,voxels,bricks_mean,components_mean,seconds_mean,runs\n"
        f"blob,low,{int(_models()['blob'].sum())},40.0,1,0.01,3\n")
    return root


def _bench(data, out, *extra, methods="random,op+exact", quiet=True):
    argv = ["bench", "--data", str(data), "--resolutions", "low", "--runs", "2",
            "--methods", methods, "--time-limit", "0.2", "--jobs", "2", "--out", str(out),
            *extra]
    return main(argv + (["--quiet"] if quiet else []))


def _lines(out) -> list[bytes]:
    return (Path(out) / "jobs.jsonl").read_bytes().split(b"\n")


@pytest.fixture(scope="module")
def finished(data, tmp_path_factory) -> Path:
    """The tiny bench, run once: 2 models x 2 runs x (random, op+exact)."""
    out = tmp_path_factory.mktemp("bench") / "out"
    assert _bench(data, out) == 0
    return out


def test_tiny_bench_writes_every_table_and_plot(finished):
    records, ignored = J.read_records(finished / "jobs.jsonl")
    assert ignored == 0 and len(records) == 8
    assert {r["status"] for r in records} == {"ok"}
    assert {(r["model"], r["method"], r["run"]) for r in records} == {
        (m, meth, run) for m in ("blob", "arch") for meth in ("random", "op+exact")
        for run in (0, 1)}
    assert all(r["seed"] == r["run"] and r["time_limit"] == 0.2 for r in records)
    text = (finished / "report.md").read_text()
    for heading in ("Table 1", "Table 2", "Table 3", "Table 4", "Statistics", "Figures"):
        assert f"## {heading}" in text
    assert "33 models" in text and "this data has 2" in text
    assert "| low | random | 2 | 4 | " in text and "(542.6)" in text  # ours (paper)
    assert "| low | op+exact | 2 | 4 | " in text and "(444.3)" in text
    # Brickr per model: its row is blob's alone (1 model), never a 25-model average
    assert "Brickr (measured here) | 1 | - | 0.0100 (0.130) | 40.0 (449.2)" in text
    assert "448.7" not in text and "no Brickr figures for arch" in text
    per_model = (finished / "table4_models.csv").read_text().splitlines()
    arch = next(line for line in per_model if line.startswith("arch,"))
    assert arch.endswith(",,,")  # no Brickr columns for a model Brickr lacks
    for n in (1, 2, 3, 4):
        rows = (finished / f"table{n}.csv").read_text().splitlines()
        assert len(rows) >= 2, n
    assert "avg_bricks_paper" in (finished / "table1.csv").read_text()
    for name in FIGURES:
        png = finished / "figures" / name
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name
        assert f"figures/{name}" in text


def test_rerun_adds_nothing(finished, data, tmp_path, capsys):
    out = tmp_path / "out"
    shutil.copytree(finished, out)
    before = (out / "jobs.jsonl").read_bytes()
    assert _bench(data / "ndarrays", out, quiet=False) == 0  # the folder itself works too
    assert (out / "jobs.jsonl").read_bytes() == before
    assert "0 jobs finished, 0 timed out, 0 failed, 8 already done" in capsys.readouterr().out


def test_partial_trailing_line_is_ignored_and_its_job_rerun(finished, data, tmp_path, capsys):
    out = tmp_path / "out"
    shutil.copytree(finished, out)
    path = out / "jobs.jsonl"
    whole = path.read_bytes()
    last = json.loads(whole.rstrip(b"\n").rsplit(b"\n", 1)[1])
    path.write_bytes(whole[:-40])  # a writer killed in the middle of the last line
    records, ignored = J.read_records(path)
    assert len(records) == 7 and ignored == 1
    assert _bench(data, out) == 0
    assert "1 jobs finished" in capsys.readouterr().out
    records, ignored = J.read_records(path)
    assert len(records) == 8 and ignored == 1  # the fragment, now ended by a newline
    assert J.job_key(records[-1]) == J.job_key(last)
    assert _lines(out)[-1] == b""  # every line complete
    assert "1 unreadable lines ignored" in (out / "report.md").read_text()


def test_job_over_its_limit_is_killed_recorded_and_retried(data, tmp_path, capsys):
    out = tmp_path / "out"
    # exact windows for 0.2 s cannot finish in 0.05 s: every job is killed
    assert _bench(data, out, "--job-timeout", "0.05", methods="random+exact") == 0
    records, _ = J.read_records(out / "jobs.jsonl")
    assert [r["status"] for r in records] == ["timeout"] * 4
    assert all(r["job_timeout"] == 0.05 and "bricks" not in r for r in records)
    text = (out / "report.md").read_text()
    assert "4 timed out" in text and "## Jobs not finished" in text
    assert _bench(data, out, "--job-timeout", "0.05", methods="random+exact") == 0
    assert "0 jobs finished, 0 timed out, 0 failed, 4 already done" in capsys.readouterr().out
    assert _bench(data, out, methods="random+exact") == 0  # a longer limit retries them
    latest = J.latest_records(J.read_records(out / "jobs.jsonl")[0])
    assert len(latest) == 4 and {r["status"] for r in latest.values()} == {"ok"}
    assert "## Jobs not finished" not in (out / "report.md").read_text()


def test_killed_bench_leaves_whole_lines_and_resumes(data, tmp_path):
    out = tmp_path / "out"
    cmd = [sys.executable, "-c", "import sys; from legocp.cli import main; "
           "sys.exit(main(sys.argv[1:]))", "bench", "--data", str(data), "--resolutions",
           "low", "--runs", "4", "--methods", "random+exact", "--time-limit", "0.3",
           "--jobs", "1", "--quiet", "--out", str(out)]
    proc = subprocess.Popen(cmd, start_new_session=True, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline and proc.poll() is None:
            if (out / "jobs.jsonl").exists() and (out / "jobs.jsonl").read_bytes().count(b"\n"):
                break
            time.sleep(0.05)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)  # the parent and the job it was running
        proc.wait()
    done_before = len(J.read_records(out / "jobs.jsonl")[0])
    assert 1 <= done_before < 8
    assert main(cmd[3:]) == 0
    records, ignored = J.read_records(out / "jobs.jsonl")
    assert ignored == 0 and len(records) == 8
    assert len({J.job_key(r) for r in records}) == 8 and {r["status"] for r in records} == {"ok"}


def test_dask_executor_on_a_local_cluster(data, tmp_path):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster:
        assert _bench(data, tmp_path / "dask", "--executor", "dask", "--scheduler",
                      cluster.scheduler_address, methods="random,op") == 0
    assert _bench(data, tmp_path / "local", methods="random,op") == 0
    got = J.latest_records(J.read_records(tmp_path / "dask" / "jobs.jsonl")[0])
    want = J.latest_records(J.read_records(tmp_path / "local" / "jobs.jsonl")[0])
    assert got.keys() == want.keys() and len(got) == 8
    for key, rec in got.items():
        assert rec["status"] == "ok" and rec["executor"] == "dask"
        for field in ("bricks", "components", "snc", "secondary_voxels"):
            assert rec[field] == want[key][field], (key, field)
    text = (tmp_path / "dask" / "report.md").read_text()
    assert "## Table 1" in text and "random vs op" in text


def test_dask_executor_starts_a_local_cluster(data, tmp_path):
    pytest.importorskip("distributed")
    out = tmp_path / "out"
    assert main(["bench", "--data", str(data), "--models", "arch", "--resolutions", "low",
                 "--runs", "1", "--methods", "op", "--executor", "dask", "--jobs", "1",
                 "--quiet", "--out", str(out)]) == 0
    (rec,) = J.read_records(out / "jobs.jsonl")[0]
    assert rec["status"] == "ok" and rec["executor"] == "dask" and rec["parallel"] == 1


def test_dask_without_distributed_is_a_clear_error(data, tmp_path, monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed fails
    assert _bench(data, tmp_path / "out", "--executor", "dask") == 2
    assert "pip install 'legocp[cluster]'" in capsys.readouterr().err
    assert not (tmp_path / "out" / "jobs.jsonl").exists()


@pytest.mark.parametrize("args, message", [
    (["--data", "/nonexistent/bricks"], "no such folder"),
    (["--models", "nope"], "no model nope"),
    (["--methods", "random,bogus"], "unknown method bogus"),
    (["--resolutions", "high"], "no arrays at resolution 'high'"),
    (["--scheduler", "tcp://127.0.0.1:1"], "needs --executor dask"),
    (["--jobs", "0"], "at least 1"),
])
def test_bad_input_exits_2(data, tmp_path, capsys, args, message):
    argv = ["bench", "--data", str(data), "--out", str(tmp_path / "out"), "--quiet"]
    try:
        code = main(argv + args)
    except SystemExit as exc:  # refused by the argument parser (e.g. --jobs 0)
        code = exc.code
    assert code == 2
    assert message in capsys.readouterr().err


# ---------------------------------------------------------------------------------------
# the pieces


def test_read_records_ignores_partial_and_garbage_lines(tmp_path):
    path = tmp_path / "jobs.jsonl"
    path.write_bytes(b'{"a": 1}\nnot json\n[1, 2]\n\n{"b": 2}\n{"c": ')
    records, ignored = J.read_records(path)
    assert records == [{"a": 1}, {"b": 2}] and ignored == 3
    assert J.read_records(tmp_path / "missing.jsonl") == ([], 0)


def test_job_log_ends_a_partial_line_before_appending(tmp_path):
    (tmp_path / "jobs.jsonl").write_bytes(b'{"a": 1}\n{"b"')
    with J.JobLog(tmp_path) as log:
        log.append({"c": 3})
        with pytest.raises(J.BenchError, match="another legocp bench"):
            J.JobLog(tmp_path).__enter__()
    assert J.read_records(tmp_path / "jobs.jsonl") == ([{"a": 1}, {"c": 3}], 1)


def test_is_done():
    assert not J.is_done(None, 10)
    assert J.is_done({"status": "ok"}, 10)
    assert not J.is_done({"status": "error"}, 10)
    assert J.is_done({"status": "timeout", "job_timeout": 10}, 10)
    assert not J.is_done({"status": "timeout", "job_timeout": 5}, 10)


def test_jobs_are_keyed_by_the_settings_and_data(data):
    a = J.make_jobs(data, resolutions=["low"], methods=["op"], runs=2)
    b = J.make_jobs(data, resolutions=["low"], methods=["op"], runs=2, time_limit=1.0)
    assert [j.run for j in a] == [0, 1, 0, 1] and {j.model for j in a} == {"blob", "arch"}
    assert not {j.key() for j in a} & {j.key() for j in b}
    assert len({j.data for j in a}) == 2  # one hash per model's files


def _rows(rng, methods=("random", "op"), resolutions=("low", "medium"), models=6, runs=3):
    rows = []
    for res in resolutions:
        for m in range(models):
            for method in methods:
                for run in range(runs):
                    cc = int(rng.integers(1, 4))
                    sec = cc - 1
                    rows.append({"model": f"m{m}", "resolution": res, "method": method,
                                 "run": run, "bricks": int(rng.integers(400, 500)),
                                 "components": cc, "snc": float(rng.random() * 4),
                                 "seconds": float(rng.random()), "warm_seconds": 0.0,
                                 "secondary_count": sec, "secondary_bricks": 2 * sec,
                                 "secondary_voxels": 5 * sec, "secondary_on_surface": sec,
                                 "reassembly_seconds": float(rng.random())})
    return rows


def test_table1_averages_per_model_and_takes_the_best_run():
    rows = [{"model": "a", "resolution": "low", "method": "op", "run": r, "bricks": b,
             "components": c, "snc": s, "seconds": 1.0, "warm_seconds": 1.0}
            for r, b, c, s in ((0, 100, 2, 1.0), (1, 120, 1, 2.0), (2, 90, 3, 3.0))]
    rows += [{"model": "b", "resolution": "low", "method": "op", "run": 0, "bricks": 10,
              "components": 1, "snc": 4.0, "seconds": 3.0, "warm_seconds": 3.0}]
    (row,) = report.table1(rows)
    assert row["best_bricks"] == pytest.approx((120 + 10) / 2)  # fewest components first
    assert row["best_snc"] == pytest.approx(3.0)
    assert row["avg_bricks"] == pytest.approx((310 / 3 + 10) / 2)
    assert row["time"] == pytest.approx(2.0)
    assert row["success"] == pytest.approx(100 * (1 / 3 + 1) / 2)
    assert row["avg_bricks_paper"] == 446.6


def test_paired_t_tests_match_scipy():
    rows = _rows(np.random.default_rng(1))
    got = {(s["quantity"], s["resolution"]): s for s in report.statistics(rows)
           if s["test"] == "paired t"}
    for res in ("low", "medium", "all"):
        pick = [r for r in rows if res == "all" or r["resolution"] == res]
        means = {}
        for r in pick:
            means.setdefault((r["resolution"], r["model"], r["method"]), []).append(r["bricks"])
        keys = sorted({k[:2] for k in means})
        a = [np.mean(means[k + ("random",)]) for k in keys]
        b = [np.mean(means[k + ("op",)]) for k in keys]
        assert got[("bricks", res)]["p"] == pytest.approx(sps.ttest_rel(a, b).pvalue)
        assert got[("bricks", res)]["n"] == len(keys)


def test_anova2_matches_the_balanced_textbook_formulas():
    rng = np.random.default_rng(2)
    a_levels, b_levels, n = ["random", "op"], ["low", "medium", "high"], 5
    y, a, b = [], [], []
    for i, la in enumerate(a_levels):
        for j, lb in enumerate(b_levels):
            y += list(rng.normal(i + 0.5 * j + 0.3 * i * j, 1.0, n))
            a += [la] * n
            b += [lb] * n
    y, a, b = np.array(y), np.array(a), np.array(b)
    grand = y.mean()
    mean_a = {la: y[a == la].mean() for la in a_levels}
    mean_b = {lb: y[b == lb].mean() for lb in b_levels}
    cell = {(la, lb): y[(a == la) & (b == lb)].mean() for la in a_levels for lb in b_levels}
    ss_a = len(b_levels) * n * sum((m - grand) ** 2 for m in mean_a.values())
    ss_b = len(a_levels) * n * sum((m - grand) ** 2 for m in mean_b.values())
    ss_ab = n * sum((cell[la, lb] - mean_a[la] - mean_b[lb] + grand) ** 2
                    for la in a_levels for lb in b_levels)
    ss_e = sum(((y[(a == la) & (b == lb)] - cell[la, lb]) ** 2).sum()
               for la in a_levels for lb in b_levels)
    t = report.anova2(y, a, b)
    assert t["method"]["ss"] == pytest.approx(ss_a)
    assert t["resolution"]["ss"] == pytest.approx(ss_b)
    assert t["method x resolution"]["ss"] == pytest.approx(ss_ab)
    assert t["residual"]["ss"] == pytest.approx(ss_e)
    assert (t["method"]["df"], t["resolution"]["df"], t["method x resolution"]["df"],
            t["residual"]["df"]) == (1, 2, 2, 24)
    f_ab = (ss_ab / 2) / (ss_e / 24)
    assert t["method x resolution"]["p"] == pytest.approx(sps.f.sf(f_ab, 2, 24))


def test_anova2_with_one_resolution_has_no_resolution_effect():
    t = report.anova2([1.0, 2.0, 3.0, 5.0], ["r", "r", "o", "o"], ["low"] * 4)
    assert t["resolution"]["df"] == 0 and np.isnan(t["resolution"]["p"])
    assert t["method"]["df"] == 1 and t["method"]["ss"] == pytest.approx(6.25)


@pytest.mark.skipif(not PAPER_TEXT.exists(), reason="the paper's text is not available")
def test_paper_numbers_appear_in_the_paper():
    text = PAPER_TEXT.read_text()
    for table in (paper.TABLE1, paper.TABLE2, paper.TABLE3, paper.TABLE4):
        for (res, method), cells in table.items():
            for value in cells.values():
                assert any(s in text for s in (f"{value:g}", f"{value:.1f}", f"{value:.2f}")), (
                    res, method, value)


def test_table4_compares_with_brickr_model_by_model():
    rows = [{"model": m, "resolution": "low", "method": "op+exact", "run": 0, "bricks": b,
             "components": 1, "seconds": 1.0} for m, b in (("a", 110), ("b", 50), ("c", 7))]
    brickr = {("a", "low"): {"bricks": 100.0, "components": 1.0, "time": 0.1},
              ("b", "low"): {"bricks": 50.0, "components": 1.0, "time": 0.3}}
    head, ours = report.table4(rows, brickr)
    assert head["models"] == 2 and head["bricks"] == pytest.approx(75.0)
    assert ours["brickr_models"] == 2
    assert ours["vs_brickr"] == pytest.approx(100 * (80 / 75 - 1))  # a and b only, not c
    assert report.table4(rows[2:], brickr)[0]["vs_brickr"] is None  # c alone: no Brickr
    per = {r["model"]: r for r in report.table4_models(rows, brickr)}
    assert per["a"]["vs_brickr"] == pytest.approx(10.0) and per["c"]["brickr_bricks"] is None


def test_read_brickr_reads_the_shared_file(bricks_dir):
    path = bricks_dir / "brickr_measured.csv"
    if not path.is_file():
        pytest.skip("no brickr_measured.csv in the BRICKS folder")
    got = report.read_brickr(path)
    assert got[("armadillo", "low")]["bricks"] == pytest.approx(483.7)
