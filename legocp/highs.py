"""A silent HiGHS instance, as every HiGHS user in legocp needs one.

``highspy.Highs()`` prints its banner on the C-level standard output in its constructor,
before any option can silence it, and standard output carries ``legocp solve --json``'s
line. :func:`quiet_highs` builds the instance with file descriptor 1 pointed at
``/dev/null``, then sets ``output_flag`` off and the options asked for.

Do not set HiGHS's ``threads`` option anywhere: its scheduler is global to the process,
and a run that asks for another thread count than the process's first HiGHS run fails.

Examples
--------
>>> h = quiet_highs(solver="simplex", presolve="off")
>>> h.getOptionValue("presolve")[1], h.getOptionValue("output_flag")[1]
('off', False)
"""

from __future__ import annotations

import os
import sys

__all__ = ["quiet_highs"]


def quiet_highs(**options):
    """A ``highspy.Highs`` built without its banner, ``output_flag`` off and ``options``
    (name: value) set."""
    import highspy

    sys.stdout.flush()
    saved = os.dup(1)
    null = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(null, 1)
        h = highspy.Highs()
    finally:
        os.dup2(saved, 1)
        os.close(saved)
        os.close(null)
    h.setOptionValue("output_flag", False)
    for key, value in options.items():
        h.setOptionValue(key, value)
    return h
