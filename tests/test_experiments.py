"""The experiment scripts share one argument preamble (experiments/common.py): each still
parses its command line (``--help``, in a fresh process; nothing is measured)."""

import subprocess
import sys
from pathlib import Path

import pytest

EXPERIMENTS = Path(__file__).resolve().parents[1] / "experiments"
SCRIPTS = sorted(p.name for p in EXPERIMENTS.glob("*.py") if p.name != "common.py")


@pytest.mark.parametrize("script", SCRIPTS)
def test_every_experiment_parses_its_command_line(script):
    out = subprocess.run([sys.executable, str(EXPERIMENTS / script), "--help"],
                         capture_output=True, text=True, timeout=120, cwd=EXPERIMENTS)
    assert out.returncode == 0, out.stderr
    assert out.stdout.startswith("usage:")


def test_the_shared_parser_adds_the_options_asked_for():
    sys.path.insert(0, str(EXPERIMENTS))
    try:
        from common import parser
    finally:
        sys.path.remove(str(EXPERIMENTS))
    args = parser("Time a thing.\n\nMore.", models="", seed=1, out=Path("x.csv")).parse_args(
        ["--seed", "3", "--data", "d"])
    assert (args.seed, args.models, args.out, args.data) == (3, "", Path("x.csv"), Path("d"))
    assert not hasattr(args, "clock")
