"""``cablelink calibrate``: placeholder until its issue lands."""
from __future__ import annotations


def add_parser(sub):
    p = sub.add_parser("calibrate", help="(not yet available)")
    p.set_defaults(run=run)


def run(args) -> int:
    from ..cli import UsageError
    raise UsageError("calibrate is not available yet")
