"""What every subcommand shares: exit codes, the one-line error of bad input, the
check of output paths before any work, how a run ends on an error, an interrupt or a
closed standard output, and the progress line on stderr.

Standard library only: importing it costs nothing at start-up.
"""

from __future__ import annotations

import os
import signal
import sys
import threading
import time

EXIT_OK = 0
EXIT_BAD_INPUT = 2
EXIT_DISCONNECTED = 3
EXIT_UNBUILDABLE = 4
#: ``legocp solve --stable``: one connected component, but the layout does not stand on
#: ``--support`` (or the analysis could not decide in its time).
EXIT_UNSTABLE = 5
EXIT_INTERRUPTED = 130
EXIT_BROKEN_PIPE = 141
#: ``legocp verify``: the certificate does not check out.
EXIT_CERTIFICATE_INVALID = 1


#: The one line of a run that ran out of memory.
OUT_OF_MEMORY = ("out of memory: the input needs more than this machine (or the process's "
                 "memory limit) can give; use a coarser grid or a smaller --volume")


class UserError(Exception):
    """Bad input: reported as one line on stderr, exit code 2, nothing written."""


def raise_lazy_error(exc: BaseException, module: str, name: str) -> None:
    """Raise :class:`UserError` (the one line of ``exc``) when ``exc`` is an instance of
    ``module.name``, an error class of a module imported only when needed: the module is
    looked up among those already imported, never imported here (if it is not loaded,
    ``exc`` cannot be one of its errors). Otherwise return, for the caller to re-raise.

    >>> raise_lazy_error(ValueError("x"), "legocp.not_loaded", "SomeError")
    >>> raise_lazy_error(OSError("no"), "builtins", "OSError")
    Traceback (most recent call last):
    ...
    legocp.cli.common.UserError: no
    """
    loaded = sys.modules.get(module)
    if loaded is not None and isinstance(exc, getattr(loaded, name)):
        raise UserError(str(exc)) from None


def check_outputs(*pairs, folders=(), inputs=()) -> None:
    """Refuse, before any work, output paths that must not or cannot be written:
    ``pairs`` of (path, option) for files, ``folders`` likewise for output folders, and
    an output that is one of ``inputs``, the (path, option) pairs of the files the
    command reads (option None for the main input), by the same path or through a link
    (see legocp.outputs)."""
    from ..outputs import OutputError, check_output_dir, check_outputs as check_files

    try:
        check_files(*pairs, inputs=inputs)
        for path, what in folders:
            if path is not None:
                check_output_dir(path, what)
    except OutputError as exc:
        raise UserError(str(exc)) from None


class Progress:
    """A one-line progress display on stderr that appears only once work has taken more
    than ``delay`` seconds, and only on a terminal unless ``enabled``.

    A daemon thread redraws the latest message with its clock (at ``delay``, then once a
    second), so the line is up from the first second and keeps counting through a long
    step that sends no message (preparing a 10^7-voxel grid, one CP-SAT solve). Call
    :meth:`done` when the work ends: it stops the thread and clears the line.
    """

    def __init__(self, label: str, delay: float = 1.0, enabled: bool | None = None):
        self.label = label
        self.start = time.monotonic()
        self.delay = delay
        self.enabled = sys.stderr.isatty() if enabled is None else enabled
        self._shown = False
        self._last = 0.0
        self._message: str | None = None
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._ticker: threading.Thread | None = None

    def __call__(self, message: str) -> None:
        if not self.enabled:
            return
        self._message = message
        if self._ticker is None:
            self._ticker = threading.Thread(target=self._tick, name="legocp-progress",
                                            daemon=True)
            self._ticker.start()
        now = time.monotonic()
        if now - self.start < self.delay or now - self._last < 0.2:
            return
        self._draw(now)

    def _tick(self) -> None:
        while not self._stop.wait(1.0 if self._shown else
                                  max(0.05, self.delay - (time.monotonic() - self.start))):
            self._draw(time.monotonic())

    def _draw(self, now: float) -> None:
        with self._lock:
            if self._stop.is_set() or self._message is None:
                return
            self._last = now
            self._shown = True
            sys.stderr.write(f"\r\x1b[K{self.label}: {self._message} "
                             f"[{now - self.start:.1f} s]")
            sys.stderr.flush()

    def done(self) -> None:
        self._stop.set()
        with self._lock:
            if self._shown:
                sys.stderr.write("\r\x1b[K")
                sys.stderr.flush()


def print_json(value) -> None:
    """Print ``value`` as one line of strict JSON (legocp.jsonio: a figure that is not a
    finite number is null) on stdout, in one write, flushed: a reader that reads the line
    gets all of it, and a reader already gone is seen here (exit 141), not at exit."""
    from ..jsonio import dumps  # standard library only

    sys.stdout.write(dumps(value) + "\n")
    sys.stdout.flush()


def clock(seconds: float) -> str:
    """``m:ss`` or ``h:mm:ss``; "not known yet" for NaN."""
    if seconds != seconds:  # NaN: nothing to estimate from yet
        return "not known yet"
    seconds = max(0, int(round(seconds)))
    h, rest = divmod(seconds, 3600)
    return f"{h}:{rest // 60:02d}:{rest % 60:02d}" if h else f"{rest // 60}:{rest % 60:02d}"


def _sigterm(signum, frame):  # pragma: no cover - exercised by a subprocess test
    raise KeyboardInterrupt


def run_command(args) -> int:
    """Run the parsed subcommand ``args._run(args)``; its exit code, or the one of how it
    ended: bad input (one line on stderr, 2), Ctrl-C or SIGTERM (130), the reader of
    stdout gone (141)."""
    # A terminated run ends like Ctrl-C: the best layout so far is returned and written.
    try:
        previous = signal.signal(signal.SIGTERM, _sigterm)
    except ValueError:  # not the main thread: leave signals alone
        previous = None
    from ..outputs import OutputError  # standard library only: costs nothing at start-up

    try:
        return int(args._run(args))
    except (UserError, OutputError) as exc:  # OutputError: an output changed mid-run
        print(f"legocp {args.command}: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except MemoryError:
        # the readers refuse what is beyond legocp.limits before allocating it; this is
        # a solve or analysis that needed more than the estimate said
        print(f"legocp {args.command}: error: {OUT_OF_MEMORY}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print(f"legocp {args.command}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:
        # The reader of stdout is gone: leave quietly with the shell's code for SIGPIPE,
        # and point stdout at /dev/null so that the flush at exit does not fail again.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_BROKEN_PIPE
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
