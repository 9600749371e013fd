"""The explorer's teacher code, shared by `cablelink serve` (which prints it), the scene's supervisor and the
scene itself (which checks it): a module of its own below all three, light enough for the REST process, which
must not load the scene (viser) to make one."""
from __future__ import annotations

import secrets

__all__ = ["new_teacher_code"]


def new_teacher_code() -> str:
    """A fresh teacher code for the explorer: six digits, easy to type from a projector, 1 in 10^6 to guess."""
    return f"{secrets.randbelow(10**6):06d}"
