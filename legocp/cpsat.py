"""Loading OR-Tools' CP-SAT cheaply, and solving so that Ctrl-C and SIGTERM stop a solve.

Two start-up and interruption details every CP-SAT user in legocp shares:

* ``ortools.sat.python.cp_model`` imports pandas at module level only to name
  ``pd.Index`` and ``pd.Series`` in type hints and ``isinstance`` checks of its
  ``*_series`` helpers, which legocp never calls. pandas costs about 0.3 s of import on
  the 2-core CI machine (``python -X importtime -c "import pandas"``: 296 ms), more than
  the whole search budget of a low-resolution model. ``legocp.cpsat.cp_model`` is
  imported on first use, with a stand-in ``pandas`` module in :data:`sys.modules` for the
  duration of that import; the stand-in is removed straight after, so a later
  ``import pandas`` (dask, a user's script) gets the real package. If pandas is already
  imported, nothing is stubbed.
* A CP-SAT solve is one long C++ call: Python runs its signal handlers only between
  bytecodes, so Ctrl-C (and SIGTERM, which ``legocp``'s command line turns into
  KeyboardInterrupt) would wait for the solve's time limit (a whole-model solve: 60 s).
  :func:`run_solver` runs the solve in a thread and waits for it in short slices in the
  main thread; a KeyboardInterrupt there calls ``stop_search`` and is re-raised as soon as
  the solve has returned (well within a second). Set ``catch_sigint_signal = False`` on the
  solver's parameters, or CP-SAT takes SIGINT for itself and ends just this solve
  (:func:`new_solver` does).

Examples
--------
>>> from legocp.cpsat import cp_model  # ortools.sat.python.cp_model, without pandas
>>> model = cp_model.CpModel()
>>> x = model.new_bool_var("x")
>>> model.maximize(x)
>>> solver = new_solver()
>>> run_solver(solver, model) == cp_model.OPTIMAL
True
"""

from __future__ import annotations

import signal
import sys
import threading
import types

__all__ = ["cp_model", "new_solver", "run_solver"]


def _import_cp_model():
    if "pandas" in sys.modules or "ortools.sat.python.cp_model" in sys.modules:
        from ortools.sat.python import cp_model as module

        return module
    stub = types.ModuleType("pandas")
    stub.__doc__ = "legocp's stand-in while ortools.sat.python.cp_model is imported"
    for name in ("Index", "Series", "DataFrame"):
        setattr(stub, name, type(name, (), {}))  # never an instance: isinstance is False
    sys.modules["pandas"] = stub
    try:
        from ortools.sat.python import cp_model as module
    finally:
        if sys.modules.get("pandas") is stub:
            del sys.modules["pandas"]
    return module


def __getattr__(name: str):
    # ``cp_model`` is imported on first use: legocp.exact.window drives CP-SAT's C++
    # wrapper (ortools.sat.python.cp_model_helper) directly and needs only run_solver.
    if name == "cp_model":
        module = _import_cp_model()
        globals()["cp_model"] = module
        return module
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

#: Seconds between checks for a pending KeyboardInterrupt while a solve runs.
POLL = 0.05
_STOP_SIGNALS = {signal.SIGINT, signal.SIGTERM}

#: Whether :func:`run_solver` stopped a search for a KeyboardInterrupt in this process
#: (:func:`legocp.cli.main` then leaves with ``os._exit``: see there).
stopped_by_interrupt = False


def new_solver():
    """A ``CpSolver`` that leaves SIGINT to Python (see :func:`run_solver`)."""
    solver = __getattr__("cp_model").CpSolver()
    solver.parameters.catch_sigint_signal = False
    return solver


def block_stop_signals() -> None:
    """Block the stop signals in the calling (worker) thread, so that they reach the main
    thread and never one inside a solver's C++ code (see :func:`run_solver`)."""
    signal.pthread_sigmask(signal.SIG_BLOCK, _STOP_SIGNALS)


def run_solver(solver, model, callback=None):
    """``solver.solve(model, callback)``, interruptible: returns the status.

    The solve runs in a helper thread (CP-SAT releases the GIL while it searches); the
    calling thread waits in slices of :data:`POLL` seconds, so a KeyboardInterrupt raised
    by a signal handler lands within one slice; then the search is stopped, its thread
    joined, and the KeyboardInterrupt re-raised. Outside the main thread (where no signal
    handler runs) the solve is called directly.
    """
    if threading.current_thread() is not threading.main_thread():
        return solver.solve(model, callback) if callback else solver.solve(model)
    out: dict = {}

    def work():
        # Signals go to the main thread, which turns them into KeyboardInterrupt. Taken
        # here, in the middle of CP-SAT's C++ code, they made the process abort at exit
        # ("terminate called without an active exception") once numba was loaded.
        signal.pthread_sigmask(signal.SIG_BLOCK, _STOP_SIGNALS)
        try:
            out["status"] = solver.solve(model, callback) if callback else solver.solve(model)
        except BaseException as exc:  # noqa: BLE001 - re-raised in the calling thread
            out["error"] = exc

    thread = threading.Thread(target=work, name="legocp-cpsat", daemon=True)
    thread.start()
    try:
        while thread.is_alive():
            thread.join(POLL)
    except KeyboardInterrupt:
        global stopped_by_interrupt
        stopped_by_interrupt = True
        solver.stop_search()
        thread.join()
        raise
    if "error" in out:
        raise out["error"]
    return out["status"]
