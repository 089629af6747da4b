"""Shared pytest fixtures."""

import os
from pathlib import Path

import pytest
from hypothesis import settings

# The property tests draw the same examples on every run ("derandomize"), so a run of the
# suite on a fresh checkout (CI) sees exactly what a developer's run saw: a random draw
# once picked a 26-voxel shape whose exhaustive enumeration ran for minutes. To explore
# new examples locally: HYPOTHESIS_PROFILE=explore.
settings.register_profile("fixed", derandomize=True)
settings.register_profile("explore", derandomize=False)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "fixed"))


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
