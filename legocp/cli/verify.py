"""``legocp verify``: re-check an unbuildability certificate from scratch."""

from __future__ import annotations

import argparse

from ..text import plural
from .common import EXIT_CERTIFICATE_INVALID, EXIT_OK, UserError, print_json
from .inputs import load_input
from .options import add_json, add_up, positive_float


def add(p: argparse.ArgumentParser) -> None:
    p.add_argument("certificate", help="a certificate written by 'legocp prove'")
    p.add_argument("--voxels", help="the voxel grid it is about (default: the path the "
                   "certificate records)")
    add_up(p, "voxel file")
    p.add_argument("--time-limit", type=positive_float, default=60.0, metavar="S",
                   help="CP-SAT seconds per proof (default: 60)")
    p.add_argument("--no-exhaustive", action="store_true",
                   help="skip the second check by exhaustive enumeration on small regions")
    add_json(p, "print the report as JSON")


def run(args) -> int:
    from ..certificate import (CertificateError, certificate_voxels, read_certificate,
                              verify_certificate)

    try:
        doc = read_certificate(args.certificate)
    except CertificateError as exc:
        raise UserError(str(exc)) from None
    if args.voxels:
        src, voxels = load_input(args.voxels, args.up)
    else:
        try:
            src, voxels = certificate_voxels(doc, args.certificate, up=args.up)
        except CertificateError as exc:
            raise UserError(str(exc)) from None
    colour = {}
    if doc.get("colour") is not None:  # a coloured model: its colour classes, re-made
        from ..colour.certify import recorded_colour

        try:
            labels, names = recorded_colour(doc, src, up=args.up)
        except CertificateError as exc:
            raise UserError(str(exc)) from None
        colour = {"colour": labels, "colour_names": names}
    rep = verify_certificate(doc, voxels, time_limit=args.time_limit,
                             exhaustive=not args.no_exhaustive, **colour)
    if args.json:
        print_json(rep)
    else:
        state = "valid" if rep["valid"] else f"INVALID ({rep.get('error', '')})"
        bound = rep.get("component_lower_bound")  # absent when the shape did not match
        print(f"{args.certificate} for {src}: {state}"
              + (f"; at least {plural(bound, 'component')}" if bound is not None else ""))
        for i, r in enumerate(rep["proofs"]):
            checks = ", ".join(f"{k} {'ok' if v else 'FAILED'}"
                               for k, v in r.get("checks", {}).items()) or r.get("error", "")
            print(f"  proof {i}: {r.get('kind')} {r.get('claim')}: "
                  f"{'ok' if r['ok'] else 'FAILED'} ({checks})")
    return EXIT_OK if rep["valid"] else EXIT_CERTIFICATE_INVALID
