"""legocp: connected LEGO brick layouts of voxel shapes.

Pipeline: voxels -> warm start (OP or random aggregation, :mod:`legocp.warm`) -> window
re-solving -> metrics -> layout file and exports. :func:`legocp.solve.solve` runs it.
"""

from pathlib import Path

__version__ = "0.1.0"

#: The bundled default model: spot (Keenan Crane, CC0) voxelized by legocp at 0.7 litres.
#: It lives in the repository's ``data/`` folder (see data/README.md), so an editable
#: install (``pip install -e .``) finds it.
DEFAULT_MODEL = Path(__file__).resolve().parent.parent / "data" / "spot_low.npy"
