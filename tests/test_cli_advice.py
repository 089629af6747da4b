"""The command line does what its messages and the README say: prove looks for a
connected layout first, --allow-open exists where it is advised, an unknown LDraw colour
is refused or named, hollow --json counts its windows, the --prove-optimal refusal says
what helps, and the exit-141 example of the README gives 141."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from legocp.cli import main
from legocp.jsonio import loads_strict
from legocp.layout import Layout, read_layout, validate_layout, write_layout


def _json(capsys) -> dict:
    lines = [ln for ln in capsys.readouterr().out.splitlines() if ln.strip()]
    assert len(lines) == 1, lines
    return loads_strict(lines[0])


def test_prove_finds_the_connected_layout_before_trying_proofs(tmp_path, capsys):
    # every voxel its own 1x1 brick: 144 detached columns, each a component for the proof
    # search to explain, while a plain solve connects the slab at once
    vox = np.ones((12, 12, 3), dtype=bool)
    np.save(tmp_path / "slab.npy", vox)
    rows = [[x, y, z, 1, 1] for x in range(12) for y in range(12) for z in range(3)]
    write_layout(tmp_path / "ones.json", Layout.from_bricks(vox.shape, rows))
    code = main(["prove", str(tmp_path / "slab.npy"), "--layout", str(tmp_path / "ones.json"),
                 "--out", str(tmp_path / "c.json"), "--layout-out", str(tmp_path / "l.json"),
                 "--time-limit", "10", "--json", "--quiet"])
    rec = _json(capsys)
    assert code == 0 and rec["result"] == "connected", rec
    assert rec["prove_seconds"] == 0.0  # answered before any proof was tried
    found, _ = read_layout(tmp_path / "l.json")
    validate_layout(vox, found)
    assert not (tmp_path / "c.json").exists()


def _tube(path: Path) -> None:
    import trimesh

    m = trimesh.creation.cylinder(radius=30, height=60, sections=24)
    keep = np.abs(m.face_normals[:, 2]) < 0.5  # the side only: open at both ends
    trimesh.Trimesh(m.vertices, m.faces[keep]).export(path)


def test_allow_open_is_taken_where_it_is_advised(tmp_path, capsys):
    tube = tmp_path / "tube.obj"
    _tube(tube)
    code = main(["solve", str(tube), "--volume", "0.05", "--quiet"])
    err = capsys.readouterr().err
    assert code == 2 and "--allow-open" in err
    out = tmp_path / "tube.json"
    code = main(["solve", str(tube), "--volume", "0.05", "--allow-open", "--quiet",
                 "--json", "--out", str(out), "--no-physics", "--fast"])
    rec = _json(capsys)
    assert code in (0, 3) and rec["voxels"] > 0
    assert read_layout(out)[1]["source"]["allow_open"] is True
    # the layout's voxels are re-created from the open mesh as they were made
    assert main(["export", str(out), "--bom", str(tmp_path / "p.csv")]) == 0
    capsys.readouterr()
    code = main(["prove", str(tube), "--volume", "0.05", "--allow-open", "--out",
                 str(tmp_path / "c.json"), "--time-limit", "5", "--quiet", "--json"])
    assert code in (0, 3, 4) and _json(capsys)["voxels"] == rec["voxels"]


@pytest.fixture
def box_layout(tmp_path):
    np.save(tmp_path / "box.npy", np.ones((4, 2, 1), dtype=bool))
    assert main(["solve", str(tmp_path / "box.npy"), "--out", str(tmp_path / "box.json"),
                 "--quiet", "--no-physics", "--fast"]) == 0
    return tmp_path / "box.json"


def test_an_unknown_ldraw_colour_is_refused_as_the_shop_lists_refuse_it(box_layout, capsys):
    d = box_layout.parent
    capsys.readouterr()
    with pytest.raises(SystemExit) as exit_:  # refused at parse time
        main(["export", str(box_layout), "--ldraw", str(d / "o.ldr"), "--color", "9999"])
    code = exit_.value.code
    err = capsys.readouterr().err
    assert code == 2 and "9999" in err and len(err.strip().splitlines()) == 1
    assert not (d / "o.ldr").exists()
    assert main(["export", str(box_layout), "--ldraw", str(d / "o.ldr"), "--color",
                 "71"]) == 0
    # a layout file whose own colours hold one: written with a warning, and a shop list
    # refuses it before anything is written
    doc = json.loads(box_layout.read_text())
    doc["colors"] = [9999] * len(doc["bricks"])
    coloured = d / "coloured.json"
    coloured.write_text(json.dumps(doc))
    capsys.readouterr()
    assert main(["export", str(coloured), "--ldraw", str(d / "c.ldr")]) == 0
    err = capsys.readouterr().err
    assert "warning" in err and "9999" in err
    assert " 9999 " in (d / "c.ldr").read_text()
    assert main(["instructions", str(coloured), "--out", str(d / "b.html"),
                 "--size", "64x48"]) == 0
    assert "warning" in capsys.readouterr().err
    code = main(["export", str(coloured), "--ldraw", str(d / "c2.ldr"), "--bricklink",
                 str(d / "c.xml")])
    err = capsys.readouterr().err
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert not (d / "c2.ldr").exists() and not (d / "c.xml").exists()


def test_hollow_json_counts_its_windows(tmp_path, capsys):
    np.save(tmp_path / "cube.npy", np.ones((8, 8, 6), dtype=bool))
    code = main(["solve", str(tmp_path / "cube.npy"), "--hollow", "1", "--json", "--quiet",
                 "--no-physics", "--prove-time", "0"])
    rec = _json(capsys)
    assert code == 0
    for key in ("windows_tried", "windows_accepted", "time_to_one_component"):
        assert key in rec, key
    assert rec["windows_tried"] >= rec["windows_accepted"] >= 0


def test_the_prove_optimal_refusal_says_what_helps(tmp_path, capsys):
    np.save(tmp_path / "big.npy", np.ones((20, 20, 13), dtype=bool))  # 5,200 voxels
    code = main(["solve", str(tmp_path / "big.npy"), "--prove-optimal", "--quiet"])
    err = capsys.readouterr().err
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert "--prove-optimal" in err and "--force" in err and "--warm op" not in err
    code = main(["solve", str(tmp_path / "big.npy"), "--warm", "none", "--quiet"])
    err = capsys.readouterr().err
    assert code == 2 and "--warm op" in err


def test_the_readme_exit_141_example(tmp_path):
    np.save(tmp_path / "box.npy", np.ones((4, 4, 2), dtype=bool))
    legocp = Path(sys.executable).with_name("legocp")
    script = (f"'{legocp}' solve box.npy --json --no-physics | true; "
              "echo ${PIPESTATUS[0]}")
    proc = subprocess.run(["bash", "-c", script], cwd=tmp_path, capture_output=True,
                          text=True, timeout=120)
    assert proc.stdout.strip() == "141", proc.stderr
    assert "Traceback" not in proc.stderr
    # a reader that reads first gets the line in one piece, and legocp its own code
    script = (f"'{legocp}' solve box.npy --json --no-physics | head -c 10; "
              "echo \" ${PIPESTATUS[0]}\"")
    for _ in range(3):
        proc = subprocess.run(["bash", "-c", script], cwd=tmp_path, capture_output=True,
                              text=True, timeout=120)
        assert proc.stdout == '{"input":" 0\n', (proc.stdout, proc.stderr)
    readme = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    assert "legocp solve --json | true" in readme
