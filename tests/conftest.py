"""Shared pytest fixtures."""

import os
from pathlib import Path

import pytest


@pytest.fixture(scope="session")
def bricks_dir() -> Path:
    """The BRICKS benchmark folder named by ``LEGOCP_BRICKS_DIR`` (CI: ../shared/data/bricks).

    Unset: the test is skipped. Set but without ``ndarrays/`` and ``models.csv``: the test
    fails, since CI meant to run it.
    """
    value = os.environ.get("LEGOCP_BRICKS_DIR")
    if not value:
        pytest.skip("LEGOCP_BRICKS_DIR is not set (BRICKS data not available)")
    path = Path(value)
    missing = [p for p in ("ndarrays", "models.csv") if not (path / p).exists()]
    if missing:
        pytest.fail(f"LEGOCP_BRICKS_DIR={value} lacks {', '.join(missing)}")
    return path
