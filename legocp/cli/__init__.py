"""The ``legocp`` command line: argument parsing, exit codes and progress display.

One module a subcommand (:mod:`legocp.cli.solve`, :mod:`legocp.cli.prove`, ...), each
with ``add(parser)`` (its options) and ``run(args)`` (its wiring; it returns the exit
code), listed with its one-line help in :data:`COMMANDS`. The option groups and argument
types several subcommands take are in :mod:`legocp.cli.options`, reading inputs and
layouts in :mod:`legocp.cli.inputs`; exit codes, the one-line error, the handling of
interrupts and the progress line in :mod:`legocp.cli.common`. Stages are called through
:mod:`legocp.solve` and friends; nothing here computes layouts itself.

:func:`main` imports only the module of the subcommand the command line names, and that
module imports its stages only when it runs: ``legocp --help`` imports nothing of
legocp's stages, ``legocp solve`` nothing of ``bench``'s.

Exit codes: 0 success (one connected component), 2 bad input, 3 more than one component
(or no layout at all: ``--warm none`` out of time), 4 unbuildable proven, 130 interrupted,
141 the reader of standard output went away before legocp wrote to it
(``legocp ... --json | true``).
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys

from .common import (EXIT_BAD_INPUT, EXIT_BROKEN_PIPE, EXIT_CERTIFICATE_INVALID,
                     EXIT_DISCONNECTED, EXIT_INTERRUPTED, EXIT_OK, EXIT_UNBUILDABLE,
                     EXIT_UNSTABLE, Progress, UserError, run_command)

__all__ = ["main", "build_parser", "COMMANDS", "EXIT_OK", "EXIT_BAD_INPUT",
           "EXIT_DISCONNECTED", "EXIT_UNBUILDABLE", "EXIT_INTERRUPTED", "EXIT_BROKEN_PIPE",
           "EXIT_CERTIFICATE_INVALID", "EXIT_UNSTABLE", "Progress", "UserError"]

#: Subcommand name -> (one-line help, module of legocp.cli), in the order ``--help``
#: lists them; listing them imports none of the modules.
COMMANDS = {
    "solve": ("Turn a voxel grid (or mesh) into a brick layout.", "solve"),
    "voxelize": ("Voxelize a mesh BRICKS-style (8 x 8 x 9.6 mm cells).", "voxelize"),
    "dataset": ("Build a BRICKS-style benchmark from a folder of meshes.", "dataset"),
    "export": ("Export a layout: LDraw model with build steps, parts list.", "export"),
    "render": ("Draw a layout: shaded model and per-layer instruction pictures.",
               "render"),
    "instructions": ("Write a building booklet: one offline HTML file, plans and a 3D viewer.",
                     "instructions"),
    "analyze": ("Static stability of a layout: forces, failing joints, heatmap.",
                "analyze"),
    "prove": ("Prove a shape unbuildable (certificate) or find a connected layout.",
              "prove"),
    "verify": ("Re-check an unbuildability certificate from scratch.", "verify"),
    "bench": ("Reproduce the paper's evaluation on BRICKS: jobs, tables, statistics, plots.",
              "bench"),
}


def command_module(name: str):
    """The module of subcommand ``name`` (imported on first use)."""
    return importlib.import_module(f"{__name__}.{COMMANDS[name][1]}")


class _Parser(argparse.ArgumentParser):
    """argparse with its errors on one line, like every other legocp error (exit 2); the
    usage is one ``--help`` away. Subcommand parsers inherit the class."""

    def error(self, message: str):
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message} (see {self.prog} "
                                  f"--help)\n")


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The whole parser, or with ``command`` one whose only subcommand with its options is
    ``command`` (the others are listed, without options; "" for none): :func:`main` builds
    just what the command line names, so ``legocp --help`` imports nothing of legocp's
    stages and ``legocp solve`` nothing of ``bench``'s."""
    from .. import __version__

    parser = _Parser(prog="legocp", description="Connected LEGO layouts of "
                                     "voxel shapes, with exact CP-SAT improvement and proofs.")
    parser.add_argument("--version", action="version", version=f"legocp {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    for name, (help_text, _) in COMMANDS.items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        if command is None or command == name:
            module = command_module(name)
            module.add(p)
            p.set_defaults(_run=module.run)
    return parser


def _named_command(argv: list[str]) -> str:
    """The subcommand ``argv`` names ("" if none): the first word that is not an option
    (the top-level options, -h and --version, take no value)."""
    word = next((a for a in argv if not a.startswith("-")), "")
    return word if word in COMMANDS else ""


def __getattr__(name: str):
    """``solve``'s hard-coded choices (WARM_CHOICES, WINDOW_CHOICES, MAX_WHOLE_VOXELS),
    still read as ``legocp.cli.NAME``; they live in :mod:`legocp.cli.solve`."""
    if name in ("WARM_CHOICES", "WINDOW_CHOICES", "MAX_WHOLE_VOXELS"):
        return getattr(command_module("solve"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def main(argv: list[str] | None = None) -> int:
    """Run the command line ``argv`` (default: ``sys.argv[1:]``); its exit code.

    Run as the ``legocp`` command (``argv`` None), the process then leaves at once with
    that code (:func:`_leave`), without the interpreter's teardown."""
    code = _main(sys.argv[1:] if argv is None else list(argv))
    if argv is None:
        _leave(code)
    return code


def _leave(code: int) -> None:
    """End a command-line run with ``code`` through ``os._exit``, after flushing stdout
    and stderr and running the ``atexit`` handlers (temporary folders, logging, worker
    pools): what the interpreter's teardown would add is freeing every module's objects
    one by one (0.04-0.08 CPU s after a solve that loaded numpy and scipy, 10-15 % of the
    bundled solve). With a thread still working that is not a daemon, the normal exit
    waits for it instead.

    It also keeps a process whose CP-SAT search a signal stopped from aborting at exit:
    that sometimes happened in OR-Tools' static destructors ("terminate called without an
    active exception", exit 134 instead of 130)."""
    import atexit
    import threading

    if any(t.is_alive() and not t.daemon for t in threading.enumerate()
           if t is not threading.main_thread()):
        return
    run_exit_handlers = getattr(atexit, "_run_exitfuncs", None)
    if run_exit_handlers is None:  # not CPython: leave the usual way
        return
    run_exit_handlers()
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):  # the reader is gone (exit 141 is set) or closed
            pass
    os._exit(code)


def _main(argv: list[str]) -> int:
    parser = build_parser(_named_command(argv))
    return run_command(parser.parse_args(argv))
