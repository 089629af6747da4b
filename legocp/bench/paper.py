"""The published numbers of Fanni, De Rossi and Giachetti (STAG 2022), section 5.

Copied from the paper's Tables 1-4 and its text; the report prints them beside legocp's.
The paper averages the 33 models of BRICKS; the copy in this project has 25 of them.
Keys are ``(resolution, row)`` with resolutions ``low``, ``medium``, ``high``.

>>> TABLE1[("low", "op")]["avg_bricks"]
446.6
>>> TABLE4[("high", "brickr")]["components"]
1.03
"""

from __future__ import annotations

__all__ = ["TABLE1", "TABLE2", "TABLE3", "TABLE4", "OVERALL", "TESTS",
           "MODELS", "RESOLUTIONS"]

#: Models the paper averages over.
MODELS = 33
RESOLUTIONS = ("low", "medium", "high")


def _rows(columns, values):
    return {key: dict(zip(columns, row)) for key, row in values.items()}


#: Table 1: initial layouts, 10 runs per model. ``success`` is % of runs in one component.
TABLE1 = _rows(
    ("time", "avg_bricks", "best_bricks", "avg_cc", "best_cc", "avg_snc", "best_snc",
     "success"),
    {("low", "random"): (0.45, 542.6, 531.8, 4.1, 3.5, 2.96, 3.53, 25.7),
     ("low", "op"): (0.39, 446.6, 441.1, 1.7, 1.3, 2.69, 3.09, 62.8),
     ("medium", "random"): (4.76, 4039.2, 3983.1, 6.6, 4.2, 3.61, 3.63, 13.3),
     ("medium", "op"): (4.08, 2982.0, 2957.9, 1.9, 1.4, 3.69, 3.47, 61.9),
     ("high", "random"): (141.6, 34335.5, 33853.0, 12.3, 9.3, 4.11, 3.88, 3.0),
     ("high", "op"): (114.8, 25023.8, 24925.8, 1.6, 1.3, 4.74, 4.74, 66.0)})

#: Table 2: secondary (non-maximal) components of all runs; ``surface`` is % of them
#: with a voxel on the model's surface.
TABLE2 = _rows(
    ("bricks_per_component", "voxels_per_component", "surface"),
    {("low", "random"): (1.7, 4.1, 100.0), ("low", "op"): (1.2, 3.4, 100.0),
     ("medium", "random"): (1.5, 3.1, 100.0), ("medium", "op"): (3.0, 10.6, 100.0),
     ("high", "random"): (1.4, 2.3, 100.0), ("high", "op"): (2.5, 9.7, 100.0)})

#: Table 3: after the heuristic reassembly (Algorithm 2), by starting layout. ``time`` is
#: the reassembly alone (Table 4's OP time is Table 1's plus this one).
TABLE3 = _rows(
    ("time", "bricks", "cc", "snc"),
    {("low", "random"): (0.89, 523.3, 1.0, 3.03), ("low", "op"): (0.28, 444.3, 1.0, 2.71),
     ("medium", "random"): (12.5, 3890.3, 1.0, 3.65),
     ("medium", "op"): (3.1, 2972.3, 1.05, 3.70),
     ("high", "random"): (274.2, 33075.4, 1.04, 4.18),
     ("high", "op"): (27.3, 24997.9, 1.04, 4.75)})

#: Table 4: OP + reassembly against Brickr [TSP13]; ``time`` is the whole pipeline.
TABLE4 = _rows(
    ("time", "bricks", "components"),
    {("low", "brickr"): (0.13, 449.2, 1.00), ("low", "op"): (0.67, 444.3, 1.00),
     ("medium", "brickr"): (0.81, 3269.5, 1.00), ("medium", "op"): (7.18, 2972.3, 1.05),
     ("high", "brickr"): (26.02, 27963.9, 1.03), ("high", "op"): (142.12, 24997.9, 1.04)})

#: Averages over all three resolutions quoted in the text of sections 5.1 and 5.2.
OVERALL = {
    ("initial", "random"): {"time": 48.9, "bricks": 12972.0, "cc": 7.6, "snc": 3.56},
    ("initial", "op"): {"time": 39.8, "bricks": 9484.0, "cc": 1.7, "snc": 3.71},
    ("reassembly", "random"): {"time": 95.9, "iterations": 6.8},
    ("reassembly", "op"): {"time": 10.2, "iterations": 1.6},
}

#: The p-values the text gives, keyed like :func:`legocp.bench.report.statistics` rows:
#: ``(comparison, quantity, resolution)``, resolution ``"all"`` for pooled tests.
TESTS = {
    ("random vs op", "time", "all"): "2.2e-10",
    ("random vs op", "snc", "all"): "0.007",
    ("random vs op", "snc", "low"): "8e-08",
    ("random vs op", "snc", "medium"): "0.34",
    ("random vs op", "snc", "high"): "2e-09",
    ("random+heuristic vs op+heuristic", "snc", "all"): "0.07",
    ("random+heuristic vs op+heuristic", "bricks", "all"): "significant",
    # Two-way ANOVA of SNC on method and resolution (section 5.1 and 5.2).
    ("anova random/op", "method", "all"): "< 0.05",
    ("anova random/op", "resolution", "all"): "< 0.05",
    ("anova random/op", "method x resolution", "all"): "< 0.05",
    ("anova random+heuristic/op+heuristic", "method", "all"): "not significant",
    ("anova random+heuristic/op+heuristic", "method x resolution", "all"): "< 0.05",
}
