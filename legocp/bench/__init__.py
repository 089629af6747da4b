"""The benchmark: the paper's evaluation (section 5) on BRICKS, as ``legocp bench``.

:mod:`legocp.bench.jobs` builds the job list and runs it (local processes or Dask),
appending one line per job to ``OUT/jobs.jsonl``; :mod:`legocp.bench.report` turns those
lines into the paper's Tables 1-4, its statistics and box plots beside the published
numbers of :mod:`legocp.bench.paper`.
"""

from .jobs import (DEFAULT_METHODS, DEFAULT_RESOLUTIONS, EXECUTORS, METHODS, BenchError,
                   ExecutorUnavailable, Job, make_jobs, read_records, run_sweep)
from .report import write_report

__all__ = ["METHODS", "DEFAULT_METHODS", "DEFAULT_RESOLUTIONS", "EXECUTORS", "BenchError",
           "ExecutorUnavailable", "Job", "make_jobs", "read_records", "run_sweep",
           "write_report"]
