"""What the explorer says to a student: refusals in two sentences (the cause, then what to do) with the
equations behind them, the hint for cables that do nothing, the ranges of the controls.

Pure text (no viser): every rule is tested without a browser (tests/server/test_scene_messages.py).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from cablelink.solver import parameters
from cablelink.solver.parameters import Rig
from cablelink.solver.simulation import SMALL_DEFLECTION_LIMIT

from .sliders import allowed_ranges

#: where the model's equations are, named in every refusal (a link when the explorer knows the API's address)
EQUATIONS = "Tang et al. 2021, Eqs. 3-11 and 35"
EQUATIONS_DOC = "/doc/conventions.md"


@dataclass(frozen=True)
class Refusal:
    """A refusal for a student: ``cause`` (one sentence), ``todo`` (one sentence), the parameter ``name``."""
    name: str
    cause: str
    todo: str

    def markdown(self, api_url: str | None = None) -> str:
        """**Refused** cause todo (equations: a link to the API's documents when ``api_url`` is known)."""
        ref = (f"[the equations]({api_url.rstrip('/')}{EQUATIONS_DOC})" if api_url else f"the equations: {EQUATIONS}")
        return f"**Not shown: {self.name}.** {self.cause} {self.todo} ({ref})"


def _sentence(text: str) -> str:
    text = text.strip()
    text = text[:1].upper() + text[1:]
    return text if text.endswith((".", "!", "?")) else text + "."


def student_refusal(name: str, reason: str, rig: Rig | None = None) -> Refusal:
    """The refusal of the solver or the simulator (``name``: the parameter, ``reason``: its message) rewritten
    for a student: the known causes in words of the rig, anything else its first clause and "change ``name``"."""
    low = reason.lower()
    if "diverges" in low or "flutter" in low:
        where = f" (D = {rig.D:g} m, k = {rig.k:g} N/m)" if rig is not None and rig.cables else ""
        return Refusal("the motion", f"With these cables{where} the simulated vibration grows without bound: "
                       "the cables push along the link and feed it energy every swing (flutter), which this "
                       "small-deflection model cannot follow.",
                       "Move the anchors further out (a larger D) or soften the cables (a smaller k), or untick "
                       "cables; the frequencies above still hold.")
    if "buckl" in low:
        return Refusal("T0", "This pretension squeezes the link harder than it can carry: it would buckle.",
                       "Lower T0 below the buckling value shown under its slider.")
    if name == "shaper_modes":
        return shaper_modes_refusal(reason)
    first = reason.split(";")[0].split(": ")[0]
    return Refusal(name, _sentence(f"{name} {first}" if first.startswith(("must", "is", "has")) else first),
                   f"Change {name} back to a value the model takes.")


def shaper_modes_refusal(reason: str, largest: int = 4) -> Refusal:
    """"modes shaped" outside 1 .. ``largest``: each mode shaped adds impulses to the move."""
    return Refusal("modes shaped", f"The shaper can cancel 1 to {largest} of the rig's modes at once "
                   f"({reason.split(', got ')[-1] if ', got ' in reason else 'that number'} asked).",
                   f"Choose a whole number from 1 to {largest}: each extra mode makes the shaped move longer.")


def deflection_refusal(max_deflection_m: float, L: float, show: str) -> Refusal:
    """The run bends the link beyond the small-deflection range (:data:`SMALL_DEFLECTION_LIMIT` L): not drawn."""
    pct = 100 * abs(max_deflection_m) / L
    return Refusal(show, f"It bends this link {1e3 * abs(max_deflection_m):.0f} mm at the tip, {pct:.0f} % of its "
                   f"length; the small-deflection model only holds up to {100 * SMALL_DEFLECTION_LIMIT:.0f} %, "
                   "so its numbers would be wrong.",
                   "Tick the cables, stiffen them (a larger k), choose a stiffer material or a lighter payload, or "
                   "watch a mode shape; the frequencies above still hold.")


def inert_cables_hint(rig: Rig) -> str | None:
    """The hint when the cables are ticked but do nothing (k = 0 or D = 0 without pretension), else None: the
    solver's hint (:func:`cablelink.solver.parameters.inert_cables_hint`, the API's too) as the page's note."""
    hint = parameters.inert_cables_hint(rig)
    return None if hint is None else f"**Hint:** {hint['cause']} {hint['what_to_do']}"


def lesson_frequencies_markdown(answer: dict, modes: int = 3) -> str:
    """f1 .. f``modes`` without and with the cables, as numbers (the Lesson tab; ``answer``: analyse().to_json())."""
    n = min(modes, len(answer["with_cables_hz"]))
    names = ", ".join(f"f{i + 1}" for i in range(n))
    off = ", ".join(f"{v:.4g}" for v in answer["without_cables_hz"][:n])
    on = ", ".join(f"{v:.4g}" for v in answer["with_cables_hz"][:n])
    return f"**{names} [Hz]**: no cables {off}; **cables {on}**"


# ----------------------------------------------------------------------------- the ranges of the controls

#: what the explorer takes for each ranged control, read from the table of rules at import (a rig parameter's
#: ``request_range``, the API's; :func:`~.sliders.allowed_ranges`): a typed value beyond the slider's range but
#: within these grows the range; beyond these it is refused with the range
ALLOWED = allowed_ranges()


def nice_ceiling(x: float) -> float:
    """The smallest of 1, 2, 5 x 10^n at or above x > 0 (a grown slider ends at a round number)."""
    e = math.floor(math.log10(x))
    for m in (1.0, 2.0, 5.0, 10.0):
        v = float(f"{m * 10.0**e:.12g}")
        if v >= x * (1 - 1e-12):
            return v
    return 10.0 ** (e + 1)


@dataclass(frozen=True)
class RangeDecision:
    """What a typed value does to its slider: ``take`` it (with the range ``lo`` .. ``hi``, grown if needed) or
    refuse it (``message`` says the range)."""
    take: bool
    lo: float
    hi: float
    message: str = ""


def range_for(label: str, value: float, lo: float, hi: float, allowed: tuple[float, float]) -> RangeDecision:
    """The slider ``label`` (range ``lo`` .. ``hi``) given ``value``: inside, taken as it is; beyond the range but
    within ``allowed``, taken with the range grown to a round number; beyond ``allowed`` (or not a number),
    refused with the range it may have. Never clamped silently."""
    a_lo, a_hi = allowed
    if not math.isfinite(value) or value < a_lo or value > a_hi:
        return RangeDecision(False, lo, hi, f"**{label}**: {value:g} is outside what the explorer takes, "
                             f"{a_lo:g} to {a_hi:g}. Type a value in that range.")
    new_lo, new_hi = lo, hi
    if value > hi:
        new_hi = min(nice_ceiling(value), a_hi)
    if value < lo:
        new_lo = max(-nice_ceiling(-value), a_lo) if value < 0 else a_lo
    return RangeDecision(True, new_lo, new_hi)
