"""The ``legocp solve`` command: JSON summary, layout file, exit codes, bad input, seeds."""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from legocp.cli import EXIT_BAD_INPUT, EXIT_DISCONNECTED, EXIT_OK, EXIT_UNBUILDABLE, main
from legocp.layout import read_layout, validate_layout

SUMMARY_KEYS = {"voxels", "bricks", "components", "snc", "seconds", "valid"}


@pytest.fixture
def box(tmp_path) -> Path:
    """A connected 4 x 4 x 3 box."""
    path = tmp_path / "box.npy"
    np.save(path, np.ones((4, 4, 3), dtype=bool))
    return path


@pytest.fixture
def islands(tmp_path) -> Path:
    """Two 2 x 2 x 2 boxes with an empty column between them: two components always."""
    vox = np.zeros((5, 2, 2), dtype=bool)
    vox[0:2] = True
    vox[3:5] = True
    path = tmp_path / "islands.npy"
    np.save(path, vox)
    return path


# The warm start alone: these tests are about the command, the core and their contract, so
# they do not depend on the window solver's default or on its time limits.
WARM_ONLY = ["--windows", "none", "--quiet"]


def run(capsys, *argv):
    code = main(["solve", *map(str, argv), *WARM_ONLY])
    out, err = capsys.readouterr()
    return code, out, err


def test_json_line(box, capsys):
    code, out, err = run(capsys, box, "--json")
    assert code == EXIT_OK
    lines = out.splitlines()
    assert len(lines) == 1
    summary = json.loads(lines[0])
    assert SUMMARY_KEYS <= set(summary)
    assert summary["voxels"] == 48
    assert summary["components"] == 1
    assert summary["valid"] is True
    assert 1 <= summary["bricks"] <= 48
    assert summary["seconds"] >= 0 and summary["snc"] >= 0


def test_out_writes_a_valid_layout(box, tmp_path, capsys):
    out_path = tmp_path / "out" / "layout.json"
    # a missing folder is refused before the solve (legocp.outputs), not created
    code, _, err = run(capsys, box, "--out", out_path, "--json")
    assert code == EXIT_BAD_INPUT and "does not exist" in err
    out_path.parent.mkdir()
    code, _, _ = run(capsys, box, "--out", out_path, "--json")
    assert code == EXIT_OK
    lay, doc = read_layout(out_path)
    validate_layout(np.load(box), lay)
    assert doc["metrics"]["components"] == 1
    assert [p.name for p in out_path.parent.iterdir()] == ["layout.json"]


@pytest.mark.parametrize("warm", ["op", "random"])
def test_exit_code_3_for_two_islands_without_bounds(islands, tmp_path, capsys, warm):
    out_path = tmp_path / "l.json"
    code, out, _ = run(capsys, islands, "--warm", warm, "--json", "--out", out_path,
                       "--no-bounds")
    assert code == EXIT_DISCONNECTED
    assert json.loads(out)["components"] == 2
    lay, _ = read_layout(out_path)          # a disconnected layout is still written
    validate_layout(np.load(islands), lay)


def test_exit_code_4_for_two_islands(islands, capsys):
    # two 6-connected islands: no layout has fewer than two components, a proof in itself
    code, out, _ = run(capsys, islands, "--json")
    assert code == EXIT_UNBUILDABLE
    line = json.loads(out)
    assert line["components"] == line["components_bound"] == 2 and line["unavoidable"]


def test_human_summary(box, capsys):
    code, out, _ = run(capsys, box)
    assert code == EXIT_OK
    assert "bricks" in out and "valid" in out


def _bad_inputs(tmp_path) -> dict[str, Path]:
    np.save(tmp_path / "flat.npy", np.ones((4, 4), dtype=bool))
    np.save(tmp_path / "twos.npy", np.full((2, 2, 2), 2, dtype=np.uint8))
    np.save(tmp_path / "empty.npy", np.zeros((2, 2, 2), dtype=bool))
    np.save(tmp_path / "good.npy", np.ones((4, 4, 4), dtype=bool))
    data = (tmp_path / "good.npy").read_bytes()
    (tmp_path / "truncated.npy").write_bytes(data[:-10])
    (tmp_path / "garbage.npy").write_bytes(b"\x93NUMPY\x01\x00\x76\x00{'descr': oops}")
    (tmp_path / "corrupt.binvox").write_bytes(b"#binvox 1\ndim 2 2 2\ndata\n\x01\x03")
    (tmp_path / "corrupt.npz").write_bytes(b"PK\x03\x04 broken")
    np.save(tmp_path / "obj.npy", np.array([[[1]]], dtype=object), allow_pickle=True)
    (tmp_path / "grid.txt").write_text("1 1 1\n")
    return {
        "2-D array": tmp_path / "flat.npy",
        "values other than 0/1": tmp_path / "twos.npy",
        "empty grid": tmp_path / "empty.npy",
        "missing file": tmp_path / "missing.npy",
        "truncated npy": tmp_path / "truncated.npy",
        "corrupt npy header": tmp_path / "garbage.npy",
        "corrupt binvox": tmp_path / "corrupt.binvox",
        "corrupt npz": tmp_path / "corrupt.npz",
        "pickled object array": tmp_path / "obj.npy",
        "unknown suffix": tmp_path / "grid.txt",
    }


BAD = ["2-D array", "values other than 0/1", "empty grid", "missing file", "truncated npy",
       "corrupt npy header", "corrupt binvox", "corrupt npz", "pickled object array",
       "unknown suffix"]


@pytest.mark.parametrize("kind", BAD)
def test_bad_input_exit_2_one_line_nothing_written(kind, tmp_path, capsys):
    src = _bad_inputs(tmp_path)[kind]
    out_path = tmp_path / "never.json"
    code, out, err = run(capsys, src, "--out", out_path, "--json")
    assert code == EXIT_BAD_INPUT
    assert out == ""
    assert len(err.splitlines()) == 1, err
    assert err.startswith("legocp solve: error:")
    assert not out_path.exists()
    assert not any(p.name.startswith(".never.json") for p in tmp_path.iterdir())


def test_seed_determinism_of_the_written_bricks(tmp_path, capsys):
    vox = np.random.default_rng(3).random((8, 8, 4)) < 0.8
    src = tmp_path / "r.npy"
    np.save(src, vox)
    bricks = {}
    for name, seed in (("a", 5), ("b", 5), ("c", 6)):
        for warm in ("op", "random"):
            out_path = tmp_path / f"{name}{warm}.json"
            run(capsys, src, "--warm", warm, "--seed", seed, "--out", out_path)
            bricks[name + warm] = read_layout(out_path)[0].bricks
    for warm in ("op", "random"):
        np.testing.assert_array_equal(bricks["a" + warm], bricks["b" + warm])
    assert not all(np.array_equal(bricks["a" + w], bricks["c" + w]) for w in ("op", "random"))


def _console_script() -> str:
    script = Path(sys.executable).with_name("legocp")
    if script.exists():
        return str(script)
    import shutil
    found = shutil.which("legocp")
    if found is None:
        pytest.skip("the legocp console script is not installed")
    return found


def test_console_script_subprocess(box, tmp_path):
    out_path = tmp_path / "layout.json"
    env = {**os.environ, "PYTHONHASHSEED": "0"}
    proc = subprocess.run([_console_script(), "solve", str(box), "--json", *WARM_ONLY,
                           "--out", str(out_path)], capture_output=True, text=True,
                          timeout=120, env=env)
    assert proc.returncode == EXIT_OK, proc.stderr
    summary = json.loads(proc.stdout)
    assert SUMMARY_KEYS <= set(summary) and summary["valid"] is True
    lay, _ = read_layout(out_path)
    validate_layout(np.load(box), lay)
    # the same seed in-process gives the same bricks as the separate process
    main(["solve", str(box), *WARM_ONLY, "--out", str(tmp_path / "again.json")])
    np.testing.assert_array_equal(read_layout(tmp_path / "again.json")[0].bricks, lay.bricks)


# ---------------------------------------------------------------------------------------
# Exit codes and argument checks of the "files" work (issue 13, deliverable 7)


def test_warm_none_without_a_layout_exits_3_not_2(box, monkeypatch, capsys):
    """CP-SAT finding nothing in its time is a timeout, not bad input."""
    import legocp.solve

    def nothing(*args, **kwargs):
        raise legocp.solve.NoLayoutFound("CP-SAT found no layout of the whole shape in the "
                                         "time limit (UNKNOWN); raise --time-limit")

    monkeypatch.setattr(legocp.solve, "solve", nothing)
    out = box.parent / "l.json"
    assert main(["solve", str(box), "--warm", "none", "--out", str(out)]) == \
        EXIT_DISCONNECTED
    err = capsys.readouterr().err
    assert "found no layout" in err and err.count("\n") == 1 and not out.exists()


@pytest.mark.parametrize("flag,value", [("--workers", "-2"), ("--workers", "0"),
                                        ("--max-windows", "-1"), ("--patience", "0"),
                                        ("--prove-time", "-1"), ("--bound-time", "nan"),
                                        ("--volume", "0"), ("--time-limit", "-5"),
                                        ("--workers", "two")])
def test_numeric_flags_are_validated_before_any_work(flag, value, capsys):
    with pytest.raises(SystemExit) as info:
        main(["solve", flag, value])
    assert info.value.code == EXIT_BAD_INPUT
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert flag in err and ("at least" in err or "positive" in err or "0 or more" in err
                            or "not an integer" in err)


def test_plural_helper_in_messages():
    from legocp.text import plural

    assert [plural(n, "voxel") for n in (0, 1, 2)] == ["0 voxels", "1 voxel", "2 voxels"]


def test_a_reader_that_goes_away_ends_the_run_quietly(tmp_path):
    # `legocp solve --json | head -c 10`: the reader closes the pipe before the summary
    # is written; the run leaves with 141 (the shell's code for SIGPIPE), no traceback.
    import subprocess
    import sys

    import numpy as np

    np.save(tmp_path / "box.npy", np.ones((4, 4, 2), dtype=bool))
    proc = subprocess.Popen([sys.executable, "-m", "legocp.cli", "solve", "box.npy",
                             "--fast", "--json", "--no-physics", "--no-bounds"], cwd=tmp_path,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    proc.stdout.close()  # before the solve has printed anything
    stderr = proc.stderr.read().decode()
    assert proc.wait(timeout=120) == 141, stderr
    assert "Traceback" not in stderr
