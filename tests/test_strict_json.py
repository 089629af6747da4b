"""Every JSON legocp writes is strict JSON: no NaN or Infinity (null instead).

Each command that writes JSON runs on a small case; every line it prints and every JSON
file it writes (layout files, certificates, parts lists, bench records) is parsed with
a parser that refuses ``NaN``, ``Infinity`` and ``-Infinity``
(:func:`legocp.jsonio.loads_strict`).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from legocp.cli import main
from legocp.jsonio import dumps, finite, loads_strict
from legocp.layout import Layout, read_layout, write_layout


def _strict_lines(text: str) -> list:
    return [loads_strict(line) for line in text.splitlines() if line.strip()]


def _strict_files(folder) -> int:
    n = 0
    for path in sorted(folder.rglob("*")):
        if path.suffix == ".json":
            loads_strict(path.read_text())
            n += 1
        elif path.suffix == ".jsonl":
            _strict_lines(path.read_text())
            n += 1
    return n


def test_the_writer_turns_non_finite_figures_into_null():
    value = {"u": float("nan"), "v": [np.float64("inf"), -math.inf, 1.5],
             "w": np.array([1.0, np.nan]), "n": np.int64(3), "t": (np.float32(0.5),)}
    assert finite(value) == {"u": None, "v": [None, None, 1.5], "w": [1.0, None],
                             "n": 3, "t": [0.5]}
    assert loads_strict(dumps(value)) == finite(value)
    with pytest.raises(ValueError, match="not strict JSON"):
        loads_strict(json.dumps({"u": float("nan")}))


def test_a_layout_file_with_a_nan_figure_is_strict(tmp_path):
    lay = Layout.from_bricks((2, 2, 1), [[0, 0, 0, 2, 2]])
    write_layout(tmp_path / "l.json", lay, metrics={"physics": {"max_utilisation": math.nan,
                                                                "joints": [math.inf]}})
    doc = loads_strict((tmp_path / "l.json").read_text())
    assert doc["metrics"]["physics"] == {"max_utilisation": None, "joints": [None]}
    assert read_layout(tmp_path / "l.json")[0].bricks.tolist() == [[0, 0, 0, 2, 2]]


def _run(capsys, *argv) -> tuple[int, list]:
    code = main([str(a) for a in argv])
    out = capsys.readouterr().out
    return code, _strict_lines(out) if "--json" in argv else out


def test_every_command_writes_strict_json(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    box = np.ones((4, 4, 2), dtype=bool)
    np.save("box.npy", box)
    islands = np.zeros((4, 1, 1), dtype=bool)
    islands[[0, 2]] = True  # two islands: unbuildable, a certificate
    np.save("islands.npy", islands)
    overhang = np.zeros((8, 1, 6), dtype=bool)
    overhang[0, 0, 0] = True
    overhang[:, 0, 1:] = True  # a long arm on one stud: unstable
    np.save("arm.npy", overhang)

    quick = ["--quiet", "--json", "--prove-time", "0"]
    code, lines = _run(capsys, "solve", "box.npy", "--out", "box.json", *quick)
    assert code == 0 and len(lines) == 1 and lines[0]["components"] == 1
    code, lines = _run(capsys, "solve", "arm.npy", "--out", "arm.json", *quick)
    assert len(lines) == 1
    code, lines = _run(capsys, "solve", "box.npy", "--hollow", "1", "--out", "hollow.json",
                       *quick)
    assert len(lines) == 1
    code, lines = _run(capsys, "analyze", "arm.json", "--json")
    assert len(lines) == 1 and lines[0]["stable"] is not None
    code, lines = _run(capsys, "prove", "box.npy", "--out", "c.json", "--layout-out",
                       "proved.json", "--json", "--quiet", "--time-limit", "5")
    assert code == 0 and lines[0]["result"] == "connected"
    code, lines = _run(capsys, "prove", "islands.npy", "--out", "cert.json", "--json",
                       "--quiet", "--time-limit", "5")
    assert code == 4 and lines[0]["result"] == "unbuildable"
    code, lines = _run(capsys, "verify", "cert.json", "--json")
    assert code == 0 and lines[0]["valid"] is True
    import trimesh

    trimesh.creation.box(extents=(40, 40, 30)).export(tmp_path / "box.obj")
    code, lines = _run(capsys, "voxelize", "box.obj", "--volume", "0.05", "--out",
                       "vox.npy", "--json")
    assert code == 0 and len(lines) == 1
    code, _ = _run(capsys, "export", "box.json", "--bom", "parts.json")
    assert code == 0
    code, _ = _run(capsys, "instructions", "box.json", "--out", "book.html",
                   "--size", "64x48")
    assert code == 0
    assert _strict_files(tmp_path) == 6  # box, arm, hollow, proved, cert, parts
    # the booklet's data for its viewer (JSON.parse in the browser)
    page = (tmp_path / "book.html").read_text()
    start = page.index('id="lcp-data">') + len('id="lcp-data">')
    loads_strict(page[start:page.index("</script>", start)].replace("<\\/", "</"))


def test_bench_writes_strict_json(tmp_path, capsys):
    from legocp.voxels import surface_voxels

    data = tmp_path / "data" / "ndarrays"
    data.mkdir(parents=True)
    vox = np.ones((4, 4, 2), dtype=bool)
    np.save(data / "box.ply_low_fill.npy", vox)
    np.save(data / "box.ply_low_out.npy", surface_voxels(vox))
    code = main(["bench", "--data", str(tmp_path / "data"), "--out", str(tmp_path / "b"),
                 "--runs", "1", "--methods", "op+exact", "--resolutions", "low",
                 "--jobs", "1", "--quiet"])
    capsys.readouterr()
    assert code == 0
    assert _strict_files(tmp_path / "b") >= 1
