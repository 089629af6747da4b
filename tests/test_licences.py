"""legocp ships under MIT: nothing that ``pip install legocp`` pulls in may be copyleft.

The runtime dependency closure is read from the installed packages' metadata
(``importlib.metadata``: legocp's ``Requires-Dist`` without extras, then theirs,
recursively, markers evaluated for this interpreter), and each package's licence from, in
order: its ``License-Expression`` (SPDX; an ``OR`` with one permissive choice is fine),
its ``License ::`` classifiers, its one-line ``License`` field. A GPL, LGPL or AGPL licence
fails the test; a package whose metadata says neither (a licence text pasted into the
field, an unknown name) must be in :data:`REVIEWED`, with what a person read and where.
"""

from __future__ import annotations

import re
from importlib.metadata import PackageNotFoundError, distribution

import pytest

packaging_requirements = pytest.importorskip("packaging.requirements")

COPYLEFT = re.compile(r"\b(A|L)?GPL|GNU (Affero |Lesser |Library )?General Public", re.I)
PERMISSIVE = re.compile(r"\b(MIT|BSD|0BSD|Apache|PSF|Python Software Foundation|ISC|Zlib|"
                        r"MIT-CMU|MIT-0|CC0|Unlicense|HPND|MPL)\b", re.I)

#: Packages whose metadata names no licence a machine can read, each reviewed by hand.
#: (None today on the pinned versions: every package of the closure declares a licence in
#: its metadata. Add an entry only with what was read and where.)
REVIEWED: dict[str, str] = {}


def _key(name: str) -> str:
    return re.sub(r"[-_.]+", "-", name).lower()


def runtime_closure(root: str = "legocp") -> dict:
    """``{normalised name: Distribution}`` of ``root`` and everything it needs at run time
    (no extras, markers evaluated)."""
    Requirement = packaging_requirements.Requirement
    seen, todo = {}, [root]
    while todo:
        name = todo.pop()
        key = _key(name)
        if key in seen:
            continue
        try:
            seen[key] = dist = distribution(name)
        except PackageNotFoundError:  # a requirement this platform does not install
            continue
        for text in dist.requires or []:
            req = Requirement(text)
            if req.marker is not None and not req.marker.evaluate({"extra": ""}):
                continue  # an extra's (the test extras are not runtime) or another platform's
            todo.append(req.name)
    return seen


def verdict(metadata) -> str:
    """``"permissive"``, ``"copyleft"`` or ``"unclear"`` for one package's metadata.

    >>> verdict({"License-Expression": "BSD-3-Clause"})
    'permissive'
    >>> verdict({"License-Expression": "LGPL-2.1-or-later OR MIT"})
    'permissive'
    >>> verdict({"License": "GNU General Public License v3 (GPLv3)"})
    'copyleft'
    >>> verdict({"Classifier": ["License :: OSI Approved :: GNU General Public License v3 (GPLv3)"]})
    'copyleft'
    >>> verdict({"License": "Copyright (c) 2012 someone.  All rights reserved."})
    'unclear'
    """
    get = metadata.get
    expr = (get("License-Expression") or "").strip()
    if expr:
        choices = re.split(r"\s+OR\s+", expr.strip("() "))
        if any(not COPYLEFT.search(c) for c in choices):
            return "permissive"
        return "copyleft"
    classifiers = (metadata.get_all("Classifier") if hasattr(metadata, "get_all")
                   else get("Classifier")) or []
    lic = [c for c in classifiers if c.startswith("License ::")]
    named = [c for c in lic if c.strip() not in ("License :: OSI Approved",)]
    if named:
        if all(COPYLEFT.search(c) for c in named):
            return "copyleft"
        if not any(COPYLEFT.search(c) for c in named):
            return "permissive"
        return "unclear"  # a mixture: dual licensing, or not; read it
    text = (get("License") or "").strip()
    if text and "\n" not in text and len(text) <= 100:
        if COPYLEFT.search(text):
            return "copyleft"
        if PERMISSIVE.search(text):
            return "permissive"
    elif text and COPYLEFT.search(text):  # a licence text pasted in: GPL named anywhere
        return "copyleft"
    return "unclear"


def test_the_runtime_closure_is_what_pyproject_asks():
    closure = runtime_closure()
    assert "legocp" in closure
    for name in ("numpy", "scipy", "ortools", "highspy", "clarabel", "pymetis"):
        assert name in closure, name
    assert "cvxopt" not in closure  # GPL-3.0: replaced by SuperLU and Clarabel
    assert "pytest" not in closure and "hypothesis" not in closure  # test extras


def test_no_runtime_dependency_is_copyleft():
    table = {name: verdict(dist.metadata) for name, dist in runtime_closure().items()}
    copyleft = sorted(n for n, v in table.items() if v == "copyleft")
    unclear = sorted(n for n, v in table.items() if v == "unclear" and n not in REVIEWED)
    assert not copyleft, f"copyleft runtime dependencies: {copyleft}"
    assert not unclear, f"licences no metadata field states; review and add to REVIEWED: {unclear}"
