"""Output files: checked before any work, written atomically, all with one file mode.

Every file legocp writes goes through this module, so every command behaves the same:

* :func:`check_output` (and :func:`check_output_dir` for folders of outputs) is called for
  every output path *before* the command does any work, so a typo costs nothing
  (:func:`check_outputs` also refuses an output that is one of the command's inputs,
  by the same path or through a link): it
  refuses a path that is a symlink, a device, a FIFO, a socket or a folder (a regular file
  is replaced), and a missing or unwritable parent folder. Replacing ``/dev/full`` or a
  FIFO by a regular file, or a symlink by a copy, is never what the user meant.
* :func:`write_bytes` / :func:`write_text` / :func:`save_npy` write through a temporary
  file in the same folder, ``fsync`` and ``os.replace``: a reader never sees a half-written
  file and an interruption leaves the old file. The path is checked again just before
  the rename (something may have appeared there during a long solve).
* Every output gets the mode :func:`file_mode`, ``0o666 & ~umask``, the mode ``open()``
  would give a new file (``mkstemp`` alone makes them 0600).

Examples
--------
>>> import os, tempfile
>>> d = tempfile.mkdtemp()
>>> p = check_output(os.path.join(d, "a.txt"))
>>> write_text(p, "hello\\n")
>>> open(p).read()
'hello\\n'
>>> check_output(d)
Traceback (most recent call last):
...
legocp.outputs.OutputError: ... is a folder; give a file name
"""

from __future__ import annotations

import io
import os
import stat
from pathlib import Path

__all__ = ["OutputError", "check_output", "check_outputs", "check_output_dir", "same_file",
           "write_bytes", "write_text", "save_npy", "file_mode"]


class OutputError(ValueError):
    """An output path that cannot or must not be written; the message is one line."""


_KINDS = ((stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
          (stat.S_ISFIFO, "a FIFO (named pipe)"), (stat.S_ISSOCK, "a socket"))


def _label(path, what: str | None) -> str:
    return f"{what} {path}" if what else str(path)


def _check_parent(parent: Path, label: str) -> None:
    if not parent.is_dir():
        raise OutputError(f"{label}: the folder {parent} does not exist")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise OutputError(f"{label}: the folder {parent} is not writable")
    # os.access says yes to root everywhere, and knows nothing of file systems that
    # refuse new files (sysfs, some network mounts): make, and at once remove, the kind
    # of temporary file the write will use.
    import tempfile  # here, not at start-up: with random, 4.6 ms CPU where nothing is written

    try:
        fd, probe = tempfile.mkstemp(prefix=".legocp-probe.", suffix=".tmp", dir=parent)
    except OSError as exc:
        raise OutputError(f"{label}: the folder {parent} is not writable "
                          f"({exc.strerror or exc})") from None
    os.close(fd)
    os.unlink(probe)


def check_output(path, what: str | None = None) -> Path:
    """Return ``path`` as a :class:`~pathlib.Path` if a regular file may be written there.

    Parameters
    ----------
    path : path-like
        The output file. It may not exist yet, or be a regular file (replaced).
    what : str, optional
        How the user named it, e.g. ``"--out"``, for the message.

    Raises
    ------
    OutputError
        The path is a symlink (even to a regular file: the rename would replace the link),
        a device, FIFO or socket, or a folder; or its folder is missing or not writable.
    """
    path = Path(path)
    label = _label(path, what)
    try:
        st = os.lstat(path)
    except FileNotFoundError:
        st = None
    except OSError as exc:
        raise OutputError(f"{label}: cannot examine it ({exc.strerror or exc})") from None
    if st is not None:
        if stat.S_ISLNK(st.st_mode):
            raise OutputError(f"{label} is a symbolic link; refusing to replace it "
                              f"(give the target's path)")
        if stat.S_ISDIR(st.st_mode):
            raise OutputError(f"{label} is a folder; give a file name")
        for test, kind in _KINDS:
            if test(st.st_mode):
                raise OutputError(f"{label} is {kind}; refusing to replace it by a file")
    _check_parent(path.parent if str(path.parent) else Path("."), label)
    return path


def same_file(a, b) -> bool:
    """Whether the paths ``a`` and ``b`` name the same file: the same resolved path (for
    a file that does not exist yet), or the same file through a symbolic or hard link
    (:func:`os.path.samefile`)."""
    if os.path.realpath(a) == os.path.realpath(b):
        return True
    try:
        return os.path.samefile(a, b)
    except OSError:  # one of them does not exist (yet)
        return False


def check_outputs(*pairs, inputs=()) -> None:
    """:func:`check_output` for each ``(path, what)`` pair whose path is not None; refuse
    the same file named twice, and an output that is one of ``inputs`` (``(path, what)``
    pairs of the files the command reads; ``what`` None for the main input), through
    a link or not: the command would replace what it reads."""
    seen: list = []
    given = [(i, w) for i, w in inputs if i is not None]
    for path, what in pairs:
        if path is None:
            continue
        p = check_output(path, what)
        for other, other_what in seen:
            if same_file(p, other):
                raise OutputError(f"{what} {path} is also given as {other_what}")
        for src, src_what in given:
            if same_file(p, src):
                name = f"the input {src}" if src_what is None else f"{src_what} {src}"
                raise OutputError(f"{_label(path, what)} is {name}; refusing to overwrite "
                                  f"an input (give another output name)")
        seen.append((p, what))


def check_output_dir(path, what: str | None = None) -> Path:
    """Return ``path`` if it is a folder that files can be written into, or one that can be
    made (its parent exists and is writable). A symlink to a folder is accepted: files
    are written inside it, not over it."""
    path = Path(path)
    label = _label(path, what)
    if path.is_dir():
        _check_parent(path, label)
        return path
    if os.path.lexists(path):
        raise OutputError(f"{label} exists and is not a folder")
    parent = path.parent if str(path.parent) else Path(".")
    while not parent.exists() and parent != parent.parent:  # mkdir -p makes the missing
        parent = parent.parent
    if not parent.is_dir() or not os.access(parent, os.W_OK | os.X_OK):
        raise OutputError(f"{label}: cannot create it, {parent} is not a writable folder")
    return path


def file_mode() -> int:
    """``0o666 & ~umask``: the mode of a file made by ``open(path, "w")``."""
    mask = os.umask(0o022)
    os.umask(mask)
    return 0o666 & ~mask


def write_bytes(path, data: bytes, what: str | None = None) -> None:
    """Write ``data`` to ``path`` atomically (temporary file, fsync, rename), mode
    :func:`file_mode`. Raises :class:`OutputError` as :func:`check_output` does."""
    import tempfile

    path = check_output(path, what)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp",
                               dir=path.parent if str(path.parent) else ".")
    try:
        with os.fdopen(fd, "wb") as fh:
            os.fchmod(fh.fileno(), file_mode())
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        check_output(path, what)  # nothing special appeared there meanwhile
        os.replace(tmp, path)
    except BaseException:
        if os.path.lexists(tmp):
            os.unlink(tmp)
        raise


def write_text(path, text: str, what: str | None = None) -> None:
    """:func:`write_bytes` of ``text`` in UTF-8 (newlines as given)."""
    write_bytes(path, text.encode("utf-8"), what)


def save_npy(path, arr, what: str | None = None) -> None:
    """:func:`write_bytes` of ``np.save(arr, allow_pickle=False)``."""
    import numpy as np

    buf = io.BytesIO()
    np.save(buf, np.ascontiguousarray(arr), allow_pickle=False)
    write_bytes(path, buf.getvalue(), what)
