"""Does an input carry colour? The cheap look that decides whether a solve is coloured.

``legocp solve`` builds in the input's colours by default when the input has them
(``--no-colors`` makes it grey, ``--colors`` insists): a MagicaVoxel ``.vox``; a ``.npz``
with ``rgb`` or ``ldraw``; a glTF/GLB (read through its visuals in any case); an OBJ whose
material names a texture image that exists (``map_Kd``) or whose vertices carry colours
(``v x y z r g b``); a PLY whose header declares ``red``, ``green``, ``blue`` properties;
a colour OFF (``COFF``). A plain material colour (``Kd`` alone, often an exporter's default
grey) does not count. Only headers and text lines are read, never the texture.

Examples
--------
>>> import os, tempfile
>>> d = tempfile.mkdtemp()
>>> p = os.path.join(d, "a.obj")
>>> _ = open(p, "w").write("v 0 0 0 1 0 0\\nv 1 0 0 1 0 0\\nv 0 1 0 1 0 0\\nf 1 2 3\\n")
>>> carries_colour(p), carries_colour(os.path.join(d, "x.npy"))
(True, False)
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["carries_colour", "COLOUR_ALWAYS"]

#: Suffixes that are coloured inputs whatever they hold.
COLOUR_ALWAYS = (".vox", ".glb", ".gltf")

#: How much of a text mesh is read to find vertex colours or a material library.
SCAN_BYTES = 1 << 22


def carries_colour(path) -> bool:
    """True when ``path`` (an existing input file) holds colours legocp can use.

    Unreadable or missing files give False: the input's own reader reports them.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix in COLOUR_ALWAYS:
        return True
    try:
        if suffix == ".npz":
            import numpy as np

            with np.load(path, allow_pickle=False) as z:
                return "rgb" in z.files or "ldraw" in z.files
        if suffix == ".obj":
            return _obj_colour(path)
        if suffix == ".ply":
            return _ply_colour(path)
        if suffix == ".off":
            with open(path, "rb") as fh:
                return fh.read(4).upper() == b"COFF"
    except Exception:  # a corrupt file (zipfile.BadZipFile, ...): its reader says so
        return False
    return False


def _obj_colour(path: Path) -> bool:
    with open(path, "rb") as fh:
        text = fh.read(SCAN_BYTES).decode("utf-8", errors="replace")
    for line in text.splitlines():
        parts = line.split()
        if not parts:
            continue
        if parts[0] == "v" and len(parts) >= 7:
            return True  # vertex colours
        if parts[0] == "mtllib" and len(parts) >= 2:
            mtl = path.parent / " ".join(parts[1:])
            if _mtl_texture(mtl):
                return True
    return False


def _mtl_texture(mtl: Path) -> bool:
    try:
        text = mtl.read_text(encoding="utf-8", errors="replace")
    except OSError:
        return False
    for line in text.splitlines():
        parts = line.split()
        if parts and parts[0].lower() == "map_kd" and len(parts) >= 2:
            if (mtl.parent / parts[-1]).is_file():
                return True
    return False


def _ply_colour(path: Path) -> bool:
    with open(path, "rb") as fh:
        head = fh.read(1 << 16)
    end = head.find(b"end_header")
    header = head[:end if end >= 0 else len(head)].decode("ascii", errors="replace")
    props = {line.split()[-1] for line in header.splitlines()
             if line.startswith("property") and len(line.split()) >= 3}
    return {"red", "green", "blue"} <= props or {"r", "g", "b"} <= props
