"""What the experiment scripts share: where BRICKS is, and its models one by one."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from legocp.bench.jobs import find_arrays


def default_data() -> Path:
    """``$LEGOCP_BRICKS_DIR``, or ``../shared/data/bricks`` beside the repository."""
    return Path(os.environ.get("LEGOCP_BRICKS_DIR", Path(__file__).resolve().parents[2]
                               / "shared" / "data" / "bricks"))


def model_names(data: Path, models: str = "") -> list[str]:
    """The comma-separated ``models``, or every model with a low-resolution array."""
    if models:
        return models.split(",")
    return sorted({name for name, res in find_arrays(data) if res == "low"})


def load(data: Path, name: str, resolution: str) -> tuple[np.ndarray, np.ndarray | None]:
    """The solid and (where present) shell arrays of one BRICKS voxelization."""
    fill, shell = find_arrays(data)[(name, resolution)]
    return (np.load(fill, allow_pickle=False),
            None if shell is None else np.load(shell, allow_pickle=False))
