"""Build a BRICKS-style benchmark from a folder of meshes.

Layout of the output folder, as in the BRICKS repository (``code/out``)::

    OUT_DIR/models.csv
    OUT_DIR/ndarrays/{name}_{resolution}_fill.npy   solid voxels
    OUT_DIR/ndarrays/{name}_{resolution}_out.npy    surface (shell) voxels

``name`` is the mesh file name with its suffix (``bunny.ply``, as BRICKS names them),
``resolution`` is ``low``, ``medium`` or ``high`` for 0.7, 7 and 70 litres and ``{volume}L``
otherwise (``2.5L``). Every array is written atomically (a temporary file, then a rename),
so an interrupted build leaves whole files only, and a rerun skips the (mesh, resolution)
pairs whose two arrays exist.

``models.csv`` has the columns of the original, ``,model,resolution,volume,voxels,overhangs,
unsupported,outside,surface`` (the first is the row index): ``volume`` is the scaled mesh's
volume in mm^3 and the counts are :func:`legocp.mesh.voxel_stats`; ``surface`` is computed
as the BRICKS notebook did, quirks included (see :func:`legocp.mesh.voxel_stats`), so it
matches the published column.

Examples
--------
>>> resolution_name(0.7), resolution_name(70), resolution_name(2.5)
('low', 'high', '2.5L')
>>> parse_volumes("0.7, 7,70")
[0.7, 7.0, 70.0]
"""

from __future__ import annotations

import csv
import io
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .mesh import LITRE, MESH_SUFFIXES, MeshError, load_mesh, mesh_to_voxels

__all__ = [
    "DEFAULT_VOLUMES",
    "CSV_COLUMNS",
    "resolution_name",
    "parse_volumes",
    "save_npy_atomic",
    "array_paths",
    "find_meshes",
    "Job",
    "build_dataset",
]

#: BRICKS volumes in litres.
DEFAULT_VOLUMES = (0.7, 7.0, 70.0)
_NAMES = {0.7: "low", 7.0: "medium", 70.0: "high"}
#: Columns of models.csv after the unnamed index column.
CSV_COLUMNS = ("model", "resolution", "volume", "voxels", "overhangs", "unsupported",
               "outside", "surface")


def resolution_name(litres: float) -> str:
    """``low``/``medium``/``high`` for 0.7/7/70 litres, else ``{litres:g}L``."""
    return _NAMES.get(round(float(litres), 9), f"{float(litres):g}L")


def parse_volumes(text: str) -> list[float]:
    """Parse a comma-separated list of positive volumes in litres."""
    try:
        out = [float(s) for s in text.split(",") if s.strip()]
    except ValueError:
        raise ValueError(f"--volumes must be numbers separated by commas, got {text!r}") from None
    if not out or any(not (np.isfinite(v) and v > 0) for v in out):
        raise ValueError(f"--volumes must be positive litres, got {text!r}")
    return out


def save_npy_atomic(path, arr: np.ndarray) -> None:
    """Write ``arr`` with ``np.save`` to a temporary file next to ``path``, then rename it,
    so readers never see a partial file."""
    from .outputs import save_npy

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    save_npy(path, arr)


def _save_text_atomic(path: Path, text: str) -> None:
    from .outputs import write_text

    write_text(path, text)


def array_paths(out_dir, name: str, litres: float) -> tuple[Path, Path]:
    """``(fill, out)`` paths of one model at one volume."""
    base = Path(out_dir) / "ndarrays" / f"{name}_{resolution_name(litres)}"
    return base.with_name(base.name + "_fill.npy"), base.with_name(base.name + "_out.npy")


def find_meshes(mesh_dir) -> list[Path]:
    """Mesh files directly in ``mesh_dir`` (suffixes of :data:`legocp.mesh.MESH_SUFFIXES`),
    sorted by name."""
    mesh_dir = Path(mesh_dir)
    if not mesh_dir.is_dir():
        raise MeshError(f"{mesh_dir}: no such directory")
    return sorted(p for p in mesh_dir.iterdir()
                  if p.is_file() and p.suffix.lower() in MESH_SUFFIXES)


@dataclass
class Job:
    """One mesh at all its volumes; the unit of work of the process pool."""

    mesh: Path
    out_dir: Path
    volumes: tuple
    orient: bool = True
    up: str = "z"
    allow_open: bool = False


def _run_job(job: Job) -> list[dict]:
    """Voxelize one mesh at every volume (in a worker process); return the csv rows.

    The mesh is loaded once. Each volume starts from the loaded mesh (the scale is set from
    the target volume, not chained), and existing array pairs are read back for their
    statistics instead of being recomputed.
    """
    from .mesh import voxel_stats

    rows = []
    mesh = None
    for litres in job.volumes:
        fill_path, out_path = array_paths(job.out_dir, job.mesh.name, litres)
        row = {"model": job.mesh.name, "resolution": resolution_name(litres)}
        if fill_path.is_file() and out_path.is_file():
            solid = np.load(fill_path, allow_pickle=False)
            shell = np.load(out_path, allow_pickle=False)
            row.update(volume=litres * LITRE, **voxel_stats(solid, shell), skipped=True)
            rows.append(row)
            continue
        if mesh is None:
            mesh = load_mesh(job.mesh)
        vox = mesh_to_voxels(mesh, litres * LITRE, orient=job.orient, up=job.up,
                             allow_open=job.allow_open, name=str(job.mesh))
        save_npy_atomic(fill_path, vox.solid)
        save_npy_atomic(out_path, vox.shell)
        row.update(volume=vox.volume, **vox.stats(), skipped=False)
        rows.append(row)
    return rows


def build_dataset(mesh_dir, out_dir, volumes=DEFAULT_VOLUMES, jobs: int = 1,
                  orient: bool = True, up: str = "z", allow_open: bool = False,
                  progress=None) -> dict:
    """Voxelize every mesh of ``mesh_dir`` at every volume into ``out_dir``.

    Parameters
    ----------
    mesh_dir, out_dir : str or Path
    volumes : sequence of float
        Litres.
    jobs : int
        Worker processes (1: run in this process).
    orient, up, allow_open
        As for :func:`legocp.mesh.mesh_to_voxels`.
    progress : callable, optional
        Called with a one-line message after each mesh.

    Returns
    -------
    dict
        ``rows`` (list of csv rows), ``done`` and ``skipped`` (voxelizations made and
        reused), ``failed`` (``{mesh name: message}``), ``csv`` (path of models.csv).
    """
    out_dir = Path(out_dir)
    meshes = find_meshes(mesh_dir)
    if not meshes:
        raise MeshError(f"{mesh_dir}: no mesh file ({', '.join(MESH_SUFFIXES)})")
    (out_dir / "ndarrays").mkdir(parents=True, exist_ok=True)
    work = [Job(m, out_dir, tuple(float(v) for v in volumes), orient, up, allow_open)
            for m in meshes]
    rows: dict[str, list[dict]] = {}
    failed: dict[str, str] = {}
    start = time.monotonic()

    def record(job, result=None, error=None):
        if error is not None:
            failed[job.mesh.name] = error
        else:
            rows[job.mesh.name] = result
        if progress is not None:
            n = len(rows) + len(failed)
            if error:
                state = "failed: " + error
            else:
                reused = sum(r["skipped"] for r in result)
                state = f"{len(result) - reused} made, {reused} already there"
            progress(f"[{n}/{len(work)}] {job.mesh.name} {state} "
                     f"({time.monotonic() - start:.1f} s)")

    if jobs <= 1:
        for job in work:
            try:
                result = _run_job(job)
            except Exception as exc:  # one bad mesh must not stop the build
                record(job, error=_describe(job, exc))
            else:
                record(job, result)
    else:
        with ProcessPoolExecutor(max_workers=jobs) as pool:
            futures = {pool.submit(_run_job, job): job for job in work}
            for fut in as_completed(futures):
                try:
                    result = fut.result()
                except Exception as exc:
                    record(futures[fut], error=_describe(futures[fut], exc))
                else:
                    record(futures[fut], result)
    ordered = [r for m in meshes for r in rows.get(m.name, [])]
    csv_path = out_dir / "models.csv"
    # a reused pair keeps the scaled-mesh volume of the table it was first written with
    previous = _read_volumes(csv_path)
    for r in ordered:
        if r["skipped"]:
            r["volume"] = previous.get((r["model"], r["resolution"]), r["volume"])
    _save_text_atomic(csv_path, _csv_text(ordered))
    return {
        "rows": ordered,
        "done": sum(not r["skipped"] for r in ordered),
        "skipped": sum(r["skipped"] for r in ordered),
        "failed": failed,
        "csv": csv_path,
    }


def _describe(job: Job, exc: Exception) -> str:
    """One line for a failed mesh: the MeshError message, or the exception type and text."""
    if isinstance(exc, MeshError):
        return str(exc)
    return f"{job.mesh}: {type(exc).__name__}: {' '.join(str(exc).split())[:200]}"


def _read_volumes(csv_path: Path) -> dict:
    """``{(model, resolution): volume}`` of an existing models.csv (empty if none)."""
    if not csv_path.is_file():
        return {}
    try:
        with open(csv_path, newline="") as fh:
            return {(r["model"], r["resolution"]): float(r["volume"])
                    for r in csv.DictReader(fh)}
    except (KeyError, ValueError, csv.Error):
        return {}


def _csv_text(rows: list[dict]) -> str:
    """models.csv text: an unnamed index column, then :data:`CSV_COLUMNS`."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["", *CSV_COLUMNS])
    for i, r in enumerate(rows):
        w.writerow([i, *(r[c] for c in CSV_COLUMNS)])
    return buf.getvalue()


