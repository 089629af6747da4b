"""legocp.outputs: output paths refused before any work, atomic writes, one file mode;
and every command checking its outputs before it starts."""

from __future__ import annotations

import os
import socket
import stat

import numpy as np
import pytest

from legocp import cli
from legocp.outputs import (OutputError, check_output, check_output_dir, check_outputs,
                            file_mode, save_npy, write_bytes, write_text)

ROOT = hasattr(os, "geteuid") and os.geteuid() == 0


def test_regular_and_new_files_are_accepted(tmp_path):
    assert check_output(tmp_path / "new.json") == tmp_path / "new.json"
    (tmp_path / "old.json").write_text("old")
    check_output(tmp_path / "old.json", "--out")


def test_symlinks_fifos_sockets_and_folders_are_refused(tmp_path):
    target = tmp_path / "target.json"
    target.write_text("keep")
    (tmp_path / "link.json").symlink_to(target)
    (tmp_path / "dangling.json").symlink_to(tmp_path / "nowhere")
    os.mkfifo(tmp_path / "fifo.json")
    (tmp_path / "dir.json").mkdir()
    sock = socket.socket(socket.AF_UNIX)
    sock.bind(str(tmp_path / "s.sock"))
    try:
        for name, says in [("link.json", "symbolic link"), ("dangling.json", "symbolic link"),
                           ("fifo.json", "FIFO"), ("dir.json", "folder"),
                           ("s.sock", "socket")]:
            with pytest.raises(OutputError, match=says):
                check_output(tmp_path / name, "--out")
            with pytest.raises(OutputError, match=says):
                write_text(tmp_path / name, "x")
    finally:
        sock.close()
    assert target.read_text() == "keep" and (tmp_path / "link.json").is_symlink()
    assert stat.S_ISFIFO(os.lstat(tmp_path / "fifo.json").st_mode)


def test_a_device_is_refused_without_touching_it():
    before = os.lstat("/dev/null")
    assert stat.S_ISCHR(before.st_mode)
    with pytest.raises(OutputError, match="character device"):
        check_output("/dev/null", "--out")
    with pytest.raises(OutputError, match="character device"):
        write_bytes("/dev/null", b"x")
    after = os.lstat("/dev/null")
    assert stat.S_ISCHR(after.st_mode) and after.st_rdev == before.st_rdev


def test_missing_parent_folder(tmp_path):
    with pytest.raises(OutputError, match="does not exist"):
        check_output(tmp_path / "no" / "x.json", "--out")


@pytest.mark.skipif(ROOT, reason="root passes every permission check (os.access), so a "
                    "read-only folder cannot be refused in advance")
def test_read_only_parent_folder(tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    try:
        with pytest.raises(OutputError, match="not writable"):
            check_output(ro / "x.json")
        with pytest.raises(OutputError, match="writable"):
            check_output_dir(ro / "layers")
    finally:
        ro.chmod(0o755)


def test_the_same_file_twice(tmp_path):
    with pytest.raises(OutputError, match="also given as"):
        check_outputs((tmp_path / "a.ldr", "--ldraw"), (tmp_path / "./a.ldr", "--out"))


def test_output_folders(tmp_path):
    assert check_output_dir(tmp_path / "a" / "b") == tmp_path / "a" / "b"  # made later
    (tmp_path / "f").write_text("x")
    with pytest.raises(OutputError, match="not a folder"):
        check_output_dir(tmp_path / "f", "--layers")


def test_atomic_writes_have_one_mode_and_leave_no_temporary(tmp_path):
    old = os.umask(0o027)
    try:
        write_text(tmp_path / "a.txt", "hé\n")
        write_bytes(tmp_path / "b.png", b"\x89PNG")
        save_npy(tmp_path / "c.npy", np.ones((2, 2, 2), dtype=bool))
        mode = file_mode()
    finally:
        os.umask(old)
    assert mode == 0o640
    for name in ("a.txt", "b.png", "c.npy"):
        assert stat.S_IMODE(os.stat(tmp_path / name).st_mode) == 0o640
    assert (tmp_path / "a.txt").read_text(encoding="utf-8") == "hé\n"
    assert np.load(tmp_path / "c.npy").all()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.txt", "b.png", "c.npy"]


def test_png_and_json_outputs_of_the_cli_get_the_same_mode(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    vox = tmp_path / "v.npy"
    np.save(vox, np.ones((4, 2, 2), dtype=bool))
    assert cli.main(["solve", str(vox), "--fast", "--out", "l.json", "--render", "l.png",
                     "--ldraw", "l.ldr", "--quiet", "--no-bounds"]) == 0
    assert cli.main(["export", "l.json", "--bom", "p.csv"]) == 0
    modes = {p: stat.S_IMODE(os.stat(p).st_mode) for p in ("l.json", "l.png", "l.ldr",
                                                           "p.csv")}
    assert set(modes.values()) == {file_mode()}, modes


@pytest.mark.parametrize("argv", [
    ["solve", "{vox}", "--out", "{bad}"],
    ["solve", "{vox}", "--ldraw", "{bad}.ldr"],
    ["solve", "{vox}", "--render", "{bad}.png"],
    ["voxelize", "{mesh}", "--volume", "0.7", "--out", "{bad}"],
    ["voxelize", "{mesh}", "--volume", "0.7", "--out", "ok.npy", "--shell", "{bad}"],
    ["prove", "{vox}", "--out", "{bad}"],
    ["prove", "{vox}", "--out", "c.json", "--layout-out", "{bad}"],
    ["export", "{layout}", "--ldraw", "{bad}.ldr"],
    ["export", "{layout}", "--bom", "{bad}.csv"],
    ["render", "{layout}", "--out", "{bad}.png"],
])
def test_every_command_refuses_a_fifo_before_any_work(tmp_path, monkeypatch, capsys, argv):
    monkeypatch.chdir(tmp_path)
    for suffix in ("", ".ldr", ".png", ".csv"):
        os.mkfifo(tmp_path / f"fifo{suffix}")
    called = []
    # nothing may be computed: the solvers and the mesh pipeline are never reached
    monkeypatch.setattr("legocp.source.load_input", lambda *a, **k: called.append(a))
    monkeypatch.setattr("legocp.mesh.mesh_to_voxels", lambda *a, **k: called.append(a))
    args = [a.format(vox="v.npy", mesh="m.obj", layout="l.json", bad="fifo")
            for a in argv]
    assert cli.main(args) == cli.EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert "FIFO" in err and err.count("\n") == 1, err
    assert not called
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fifo", "fifo.csv", "fifo.ldr",
                                                         "fifo.png"]


def test_render_layers_folder_that_is_a_file(tmp_path, capsys):
    (tmp_path / "layers").write_text("x")
    assert cli.main(["render", str(tmp_path / "l.json"), "--layers",
                     str(tmp_path / "layers")]) == cli.EXIT_BAD_INPUT
    assert "not a folder" in capsys.readouterr().err


def test_render_layers_checks_every_picture_before_drawing(tmp_path, capsys):
    from legocp.layout import Layout, write_layout

    lay = Layout.from_bricks((2, 2, 3), [[0, 0, z, 2, 2] for z in range(3)])
    write_layout(tmp_path / "l.json", lay)
    steps = tmp_path / "steps"
    steps.mkdir()
    (tmp_path / "keep.png").write_bytes(b"keep")
    (steps / "layer_002.png").symlink_to(tmp_path / "keep.png")
    assert cli.main(["render", str(tmp_path / "l.json"), "--layers", str(steps),
                     "--size", "64x48"]) == cli.EXIT_BAD_INPUT
    assert "symbolic link" in capsys.readouterr().err
    assert sorted(p.name for p in steps.iterdir()) == ["layer_002.png"]  # none drawn
    assert (tmp_path / "keep.png").read_bytes() == b"keep"


@pytest.mark.skipif(not os.path.isdir("/sys/kernel"), reason="needs Linux sysfs")
def test_a_folder_that_refuses_new_files_is_found_even_as_root():
    """sysfs refuses new files to root too, where os.access says yes: the check makes
    (and at once removes) a temporary file, as the write will."""
    with pytest.raises(OutputError, match="not writable"):
        check_output("/sys/kernel/legocp-test.json", "--out")
    assert not os.path.exists("/sys/kernel/legocp-test.json")


def test_the_check_leaves_nothing_behind(tmp_path):
    check_output(tmp_path / "a.json")
    check_output_dir(tmp_path)
    assert list(tmp_path.iterdir()) == []
