"""Every reader, fed random and adversarial files under a memory cap, ends in one line.

Each example writes one file per reader (``.npy``, ``.npz``, ``.binvox``, ``.vox``, a
coloured ``.npz``, layout JSON, certificate, ``.ldr``/``.mpd``, ``.obj``, ``.ply``, ``.stl``,
``.off``, a palette file), then runs the commands that read them in one subprocess
(tests/hostile_driver.py) whose address space is capped (``RLIMIT_AS``): every command must
end with exit 0, 2, 3 or 4 and no exception out of ``legocp.cli.main`` (a traceback for the
user). The files are random bytes, truncated valid files, or valid files with a header
that announces a hostile size (a ``.vox`` SIZE of 100000^3, a layout ``shape`` of
1000^3, LDraw bricks 2,000,000 LDU apart, a PLY of 10^12 vertices). The examples are
fixed (the suite's hypothesis profile); ``-m slow`` runs more of them.
"""

from __future__ import annotations

import io
import json
import struct
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

DRIVER = Path(__file__).with_name("hostile_driver.py")
#: Address space the commands get beyond the imported interpreter.
HEADROOM_MIB = 1500
OK_CODES = {0, 2, 3, 4}
#: ``legocp verify``: 1 is its answer "the certificate does not check out".
VERIFY_CODES = OK_CODES | {1}


# --------------------------------------------------------------------------------------
# file makers: (kind, params) -> bytes


def _npy_bytes(arr) -> bytes:
    buf = io.BytesIO()
    np.save(buf, arr, allow_pickle=False)
    return buf.getvalue()


def _npy_header(shape, dtype="|b1") -> bytes:
    header = repr({"descr": dtype, "fortran_order": False, "shape": tuple(shape)})
    header = header + " " * (-(len(header) + 11) % 64) + "\n"
    return b"\x93NUMPY\x01\x00" + struct.pack("<H", len(header)) + header.encode("latin-1")


def _vox(size, xyzi=((0, 0, 0, 1),), count=None, palette=True) -> bytes:
    def chunk(cid, content, children=b""):
        return cid + struct.pack("<ii", len(content), len(children)) + content + children

    voxels = b"".join(bytes(v) for v in xyzi)
    body = (chunk(b"SIZE", struct.pack("<iii", *size))
            + chunk(b"XYZI", struct.pack("<i", len(xyzi) if count is None else count) + voxels)
            + (chunk(b"RGBA", bytes([200, 10, 10, 255]) * 256) if palette else b""))
    return b"VOX " + struct.pack("<i", 150) + chunk(b"MAIN", b"", body)


def _zip(members: dict) -> bytes:
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as z:
        for name, data in members.items():
            z.writestr(name, data)
    return buf.getvalue()


def _layout_json(shape, bricks, **extra) -> bytes:
    doc = {"format": "legocp-layout", "version": 1, "shape": shape, "bricks": bricks,
           **extra}
    return json.dumps(doc).encode()


def _certificate(grid, core, region) -> bytes:
    doc = {"format": "legocp-certificate", "version": 1,
           "shape": {"grid": grid, "path": "grid.npy"},
           "proofs": [{"kind": "attach", "claim": "detached", "region": region,
                       "core": core}]}
    return json.dumps(doc).encode()


def _ldraw(positions, grid=None) -> bytes:
    head = f"0 // legocp grid {grid[0]} {grid[1]} {grid[2]}\n" if grid else ""
    lines = [f"1 71 {x} {y} {z} 1 0 0 0 1 0 0 0 1 3005.dat" for x, y, z in positions]
    return (head + "\n".join(lines) + "\n").encode()


def _obj(vertices, faces) -> bytes:
    return ("".join(f"v {x} {y} {z}\n" for x, y, z in vertices)
            + "".join(f"f {a} {b} {c}\n" for a, b, c in faces)).encode()


CUBE_V = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1)]
CUBE_F = [(1, 3, 2), (1, 4, 3), (5, 6, 7), (5, 7, 8), (1, 2, 6), (1, 6, 5), (2, 3, 7),
          (2, 7, 6), (3, 4, 8), (3, 8, 7), (4, 1, 5), (4, 5, 8)]


def _ply(n_vertices, n_faces, body=b"") -> bytes:
    return (f"ply\nformat binary_little_endian 1.0\nelement vertex {n_vertices}\n"
            f"property float x\nproperty float y\nproperty float z\n"
            f"element face {n_faces}\nproperty list uchar int vertex_indices\n"
            f"end_header\n").encode() + body


def _stl_binary(count, n_triangles) -> bytes:
    tri = struct.pack("<12fH", *([0.0] * 3 + [0, 0, 0, 1, 0, 0, 0, 1, 0]), 0)
    return b"\0" * 80 + struct.pack("<I", count) + tri * n_triangles


#: the hostile sizes the issue met, and their kin
HUGE = st.sampled_from([10**5, 10**6, 2**31 - 1, 3000, 70000])


@st.composite
def hostile_files(draw) -> dict[str, bytes]:
    """One file per reader: ``{file name: bytes}``; each file random bytes, a truncated
    valid file, or a valid file announcing a hostile size."""
    junk = draw(st.binary(max_size=300))
    huge = draw(HUGE)
    small = draw(st.integers(1, 4))
    mode = draw(st.sampled_from(["hostile", "junk", "truncated", "valid"]))
    grid = np.ones((small, 2, 2), dtype=bool)
    valid = {
        "grid.npy": _npy_bytes(grid),
        "grid.npz": _zip({"voxels.npy": _npy_bytes(grid)}),
        "grid.binvox": b"#binvox 1\ndim 2 2 2\ntranslate 0 0 0\nscale 1\ndata\n\x01\x08",
        "grid.vox": _vox((small, 2, 2), [(0, 0, 0, 1), (1 % small, 1, 1, 1)]),
        "colour.npz": _zip({"voxels.npy": _npy_bytes(grid),
                            "rgb.npy": _npy_bytes(np.full(grid.shape + (3,), 90, np.uint8))}),
        "lay.json": _layout_json([2, 2, 1], [[0, 0, 0, 2, 2]]),
        "cert.json": _certificate([small, 2, 2], [[0, 0, 0]], [0, 1, 0, 1, 0, 1]),
        "lay.ldr": _ldraw([(10, -24, 10), (30, -24, 10)]),
        "lay.mpd": b"0 FILE a.ldr\n" + _ldraw([(10, -24, 10)]) + b"0 NOFILE\n",
        "mesh.obj": _obj([(x * 30, y * 30, z * 30) for x, y, z in CUBE_V], CUBE_F),
        "mesh.ply": _ply(0, 0),
        "mesh.stl": _stl_binary(1, 1),
        "mesh.off": b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n",
        "palette.csv": b"ldraw,name,rgb\n71,grey,#969696\n",
        "palette.ldr": b"0 !COLOUR Light_Bluish_Grey CODE 71 VALUE #969696 EDGE #333333\n",
    }
    if mode == "valid":
        return valid
    if mode == "junk":
        return {name: (data[:4] + junk if draw(st.booleans()) else junk)
                for name, data in valid.items()}
    if mode == "truncated":
        return {name: data[:draw(st.integers(0, max(len(data) - 1, 0)))]
                for name, data in valid.items()}
    far = draw(st.sampled_from([2_000_000, 40_000, 10**9, 1e300]))
    return {
        "grid.npy": _npy_header((huge, huge, 2)) + junk,
        "grid.npz": _zip({"voxels.npy": _npy_header((2, huge, huge)) + junk}),
        "grid.binvox": f"#binvox 1\ndim {huge} {huge} {huge}\ndata\n".encode() + junk,
        "grid.vox": draw(st.sampled_from([
            _vox((huge, huge, huge)), _vox((-1, 2, 2)), _vox((2, 2, 2), count=huge),
            _vox((2, 2, 2), palette=False), _vox((256, 256, huge))])),
        "colour.npz": _zip({"voxels.npy": _npy_bytes(grid),
                            "rgb.npy": _npy_header((huge, huge, 2, 3), "|u1")}),
        "lay.json": draw(st.sampled_from([
            _layout_json([1000, 1000, 1000], [[0, 0, 0, 1, 1]]),
            _layout_json([huge, 2, 2], []),
            _layout_json([4, 4, 4], [[huge, 0, 0, 1, 1]]),
            _layout_json([4, 4, 4], [[0, 0, 0, 1, 1]], colors=[9999]),
            b"[" * 100_000 + b"]" * 100_000,
            _layout_json([4, 4, 4], [[0, 0, 0, 1, 1]], source={"path": "grid.npy"}),
            _layout_json([4, 4, 4], [[0, 0, 0, 1, 1]],
                         source={"path": "mesh.obj", "kind": "mesh", "volume": 1e30}),
        ])),
        "cert.json": draw(st.sampled_from([
            _certificate([huge, huge, huge], [[0, 0, 0]], [0, huge, 0, huge, 0, huge]),
            _certificate([2, 2, 2], [[huge, 0, 0]] * 3, [0, 1, 0, 1, 0, 1]),
            b"{" * 50_000,
        ])),
        "lay.ldr": draw(st.sampled_from([
            _ldraw([(10, -24, 10), (far, -24, 10)]),
            _ldraw([(10, -24, 10)], grid=(huge, huge, huge)),
            _ldraw([(10, -24 * huge, 10), (10, -24, 10)]),
            b"1 71 nan 0 0 1 0 0 0 1 0 0 0 1 3005.dat\n",
        ])),
        "lay.mpd": (b"0 FILE a.ldr\n1 71 0 0 0 1 0 0 0 1 0 0 0 1 b.ldr\n0 NOFILE\n"
                    b"0 FILE b.ldr\n1 71 0 0 0 1 0 0 0 1 0 0 0 1 a.ldr\n0 NOFILE\n"),
        "mesh.obj": _obj([(0, 0, 0), (far, 0, 0), (0, far, 0), (0, 0, far)],
                         [(1, 2, 3), (1, 3, 4), (1, 4, 2), (2, 4, 3)]),
        "mesh.ply": _ply(huge * 10**6, huge) + junk,
        "mesh.stl": _stl_binary(huge, 1),
        "mesh.off": f"OFF\n{huge} {huge} 0\n0 0 0\n".encode(),
        "palette.csv": b"ldraw,name,rgb\n" + b"71,grey,#969696\n" * 10 + junk,
        "palette.ldr": b"0 !COLOUR X CODE 9999 VALUE #FFFFFF EDGE #000000\n" + junk,
    }


def commands(d: Path) -> list[list[str]]:
    """Every command that reads one of the files, with quick options."""
    p = lambda name: str(d / name)  # noqa: E731
    quick = ["--quiet", "--json", "--max-windows", "20", "--prove-time", "0"]
    cmds = [["solve", p(n), *quick] for n in
            ("grid.npy", "grid.npz", "grid.binvox", "grid.vox", "mesh.obj", "mesh.ply",
             "mesh.stl", "mesh.off")]
    cmds += [["solve", p("colour.npz"), "--colors", *quick],
             ["solve", p("grid.npy"), "--shell", p("grid.npz"), *quick],
             ["solve", p("grid.vox"), "--palette", p("palette.csv"), *quick],
             ["solve", p("grid.vox"), "--palette", p("palette.ldr"), *quick],
             ["solve", p("mesh.obj"), "--colors", "--volume", "0.01", *quick],
             ["solve", p("mesh.ply"), "--colors", "--volume", "0.01", *quick],
             ["dataset", "build", str(d), p("ds"), "--volumes", "0.01"],
             ["voxelize", p("mesh.obj"), "--volume", "0.01", "--out", p("v.npy")]]
    for lay in ("lay.json", "lay.ldr", "lay.mpd"):
        cmds += [["export", p(lay), "--bom", p("parts.csv")],
                 ["analyze", p(lay), "--json"],
                 ["render", p(lay), "--out", p("r.png"), "--size", "64x48"],
                 ["instructions", p(lay), "--out", p("b.html"), "--size", "64x48"]]
    cmds += [["export", p("lay.json"), "--voxels", p("grid.npy"), "--ldraw", p("x.ldr")],
             ["verify", p("cert.json"), "--json", "--time-limit", "2"],
             ["verify", p("cert.json"), "--voxels", p("grid.npy"), "--time-limit", "2"],
             ["prove", p("grid.npy"), "--out", p("c.json"), "--time-limit", "2",
              "--quiet"],
             ["prove", p("grid.binvox"), "--layout", p("lay.json"), "--out", p("c.json"),
              "--time-limit", "2", "--quiet"]]
    return cmds


def run_capped(d: Path, cmds, headroom_mib: float = HEADROOM_MIB, timeout: float = 600):
    proc = subprocess.run([sys.executable, str(DRIVER), str(headroom_mib)],
                          input=json.dumps(cmds), capture_output=True, text=True,
                          timeout=timeout, cwd=d)
    lines = [json.loads(line) for line in proc.stdout.splitlines() if line.startswith("{")]
    assert len(lines) == len(cmds), (proc.returncode, proc.stderr[-3000:])
    return lines


def check_outcomes(lines) -> None:
    bad = [r for r in lines if r["error"] or "Traceback" in r["stderr"]
           or "out of memory" in r["stderr"]  # allocated first: the reader must refuse
           or r["code"] not in (VERIFY_CODES if r["argv"][0] == "verify" else OK_CODES)]
    assert not bad, json.dumps(bad, indent=1)[:6000]
    for r in lines:  # a refusal is one line (dataset build: a line per mesh)
        if r["code"] == 2 and r["argv"][0] != "dataset":
            assert len(r["stderr"].strip().splitlines()) == 1, r


def _write(d: Path, files: dict) -> None:
    for name, data in files.items():
        (d / name).write_bytes(data)


def test_the_known_crashes_end_in_one_line(tmp_path):
    _write(tmp_path, {
        "big.json": _layout_json([1000, 1000, 1000], [[0, 0, 0, 1, 1]]),
        "far.ldr": _ldraw([(10, -24, 10), (2_000_010, -24, 10)]),
        "huge.vox": _vox((100000, 100000, 100000)),
    })
    cmds = [[c, str(tmp_path / "big.json"), *o] for c, o in (
        ("render", ["--out", "r.png"]), ("export", ["--bom", "b.csv"]), ("analyze", []),
        ("instructions", ["--out", "i.html"]))]
    cmds += [["export", str(tmp_path / "far.ldr"), "--bom", "b.csv"],
             ["solve", str(tmp_path / "huge.vox"), "--quiet"],
             ["solve", str(tmp_path / "huge.vox"), "--colors", "--quiet"]]
    lines = run_capped(tmp_path, cmds)
    check_outcomes(lines)
    assert all(r["code"] == 2 for r in lines), lines


@settings(max_examples=6, deadline=None, suppress_health_check=list(HealthCheck))
@given(files=hostile_files())
def test_readers_end_in_one_line_under_a_memory_cap(tmp_path_factory, files):
    d = tmp_path_factory.mktemp("hostile")
    _write(d, files)
    check_outcomes(run_capped(d, commands(d)))


@pytest.mark.slow
@settings(max_examples=60, deadline=None, suppress_health_check=list(HealthCheck))
@given(files=hostile_files())
def test_readers_end_in_one_line_under_a_memory_cap_long(tmp_path_factory, files):
    d = tmp_path_factory.mktemp("hostile")
    _write(d, files)
    check_outcomes(run_capped(d, commands(d)))
