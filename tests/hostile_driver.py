"""Run legocp commands in this process under an address-space cap; report each outcome.

Used by tests/test_hostile_inputs.py in a subprocess::

    python tests/hostile_driver.py HEADROOM_MIB < cases.json

``cases.json`` is a list of argument lists (``["solve", "g.npy", "--json"]``). The heavy
modules are imported first; then ``RLIMIT_AS`` is set to the process's current size plus
``HEADROOM_MIB``, and every case runs through :func:`legocp.cli.main`. One JSON line per
case on stdout: ``{"argv", "code", "error", "stderr"}``, where ``error`` names an exception
that escaped ``main`` (a traceback for a user) and ``code`` is the exit code.
"""

from __future__ import annotations

import contextlib
import io
import json
import resource
import sys


def _vm_size() -> int:
    with open("/proc/self/status") as fh:
        for line in fh:
            if line.startswith("VmSize:"):
                return int(line.split()[1]) * 1024
    return 0


def main() -> None:
    headroom = int(float(sys.argv[1]) * 2**20)
    cases = json.loads(sys.stdin.read())
    # what the commands import anyway, before the cap (imports map shared libraries)
    import numpy  # noqa: F401
    import scipy.ndimage  # noqa: F401
    import trimesh  # noqa: F401

    import legocp.cli as cli
    import legocp.export  # noqa: F401
    import legocp.physics  # noqa: F401
    import legocp.prove  # noqa: F401
    import legocp.render  # noqa: F401
    import legocp.solve  # noqa: F401
    import legocp.colour.colored  # noqa: F401
    import legocp.instructions  # noqa: F401
    import legocp.certificate  # noqa: F401

    cap = _vm_size() + headroom
    resource.setrlimit(resource.RLIMIT_AS, (cap, resource.getrlimit(resource.RLIMIT_AS)[1]))
    for argv in cases:
        err = io.StringIO()
        out = io.StringIO()
        error = None
        try:
            with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
                code = cli.main(list(argv))
        except SystemExit as exc:  # argparse
            code = exc.code if isinstance(exc.code, int) else 2
        except BaseException as exc:  # noqa: BLE001 - what the test looks for
            code, error = None, f"{type(exc).__name__}: {str(exc)[:200]}"
        print(json.dumps({"argv": argv, "code": code, "error": error,
                          "stderr": err.getvalue()[-2000:]}), flush=True)


if __name__ == "__main__":
    main()
