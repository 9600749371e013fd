"""The one table of the rig's parameters: name, unit, meaning, domain, default (docs/conventions.md).

Every front end reads its rules from here instead of writing them again: :class:`solver.parameters.Rig`
validates against :data:`PARAMETERS`, the REST models (``server/api/schemas.py``) are generated from it,
the CLI's ``--set`` help and the 3D explorer's sliders take their bounds and labels from it, and the
conventions' parameter table is :func:`markdown_table` (``tests/solver/test_parameter_table.py``
compares it with docs/conventions.md; ``--write`` rewrites it there).

Pure Python (no numpy): ``cablelink --help`` may import it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from .stations import FLAT_VIEW

__all__ = ["ParameterRule", "Slider", "PARAMETERS", "RULES", "rule_text", "markdown_table",
           "DOCS_BEGIN", "DOCS_END"]


@dataclass(frozen=True)
class Slider:
    """A classroom control's range for a parameter (the 3D explorer's slider): ``low`` to ``high`` in
    steps of ``step``, in the parameter's own unit; ``log``: a logarithmic slider from ``low`` to ``high``
    (both > 0) in steps of ``step`` decades (the explorer shows log10 of the value)."""

    low: float
    high: float
    step: float
    log: bool = False


@dataclass(frozen=True)
class ParameterRule:
    """One parameter of :class:`solver.parameters.Rig`, written once.

    Parameters
    ----------
    name, unit, meaning : str
        The docs/conventions.md name, its SI unit (``bool`` for a switch) and what it is.
    default
        The value of Table 1's rig (:data:`solver.parameters.PAPER_RIG`).
    kind : type
        ``float`` or ``bool`` (a later non-scalar field, such as a list of stations, gets its own kind;
        :attr:`is_number` tells the front ends whether the numeric bounds below apply).
    lower : float or None
        The domain's lower bound (None: none); ``lower_open`` makes it strict (``> 0`` instead of ``>= 0``).
    within_link : bool
        A station: ``0 <= value <= L`` (checked by the rig, which knows L).
    infinite : str or None
        What ``inf`` means when it is allowed (``null`` in JSON, ``"inf"`` in a manifest): "clamped", "intact".
        None: the value must be finite.
    request_range : (float, float) or None
        The closed range one API request may give (wider than any rig: it keeps denormals and absurd
        magnitudes out of the solver; the physics may still refuse a rig inside it).
    example : float or None
        The OpenAPI example (None: none is shown).
    slider : Slider or None
        The explorer's slider range, when the parameter has a linear slider.
    note : str
        Said after the rule in the docs and the API's descriptions (e.g. "below buckling").
    """

    name: str
    unit: str
    meaning: str
    default: Any
    kind: type = float
    lower: float | None = None
    lower_open: bool = False
    within_link: bool = False
    infinite: str | None = None
    request_range: tuple[float, float] | None = None
    example: float | None = None
    slider: Slider | None = None
    note: str = ""

    @property
    def is_number(self) -> bool:
        """True for a real-valued parameter (the numeric bounds apply)."""
        return self.kind is float

    @property
    def label(self) -> str:
        """The control's label: ``"k [N/m]"``."""
        return f"{self.name} [{self.unit}]" if self.is_number else self.name


def _p(name, unit, meaning, default, **rule) -> ParameterRule:
    return ParameterRule(name, unit, meaning, default, **rule)


def _flat(name, meaning, infinite: str | None = None, **shown) -> ParameterRule:
    """A field of the flat view (the rig's first point mass and first hinge, :data:`solver.stations.FLAT_VIEW`):
    its unit, default, domain and the API's request range are its station kind's field's
    (:class:`solver.stations.FieldRule`), written there once; only the meaning as a rig parameter, what ``inf``
    means and how it is shown (``example``, ``note``) are said here."""
    kind, field = FLAT_VIEW[name]
    rule = kind.rule(field)
    number = rule.number
    if bool(number.get("allow_inf")) != (infinite is not None):
        raise TypeError(f"{name}: say what inf means exactly when its kind's field allows it")
    bounded = number.get("positive") or number.get("nonnegative")
    return ParameterRule(name, rule.unit, meaning, rule.default if rule.default is not None else 0.0,
                         lower=0.0 if bounded else None, lower_open=bool(number.get("positive")),
                         within_link=rule.within_link, infinite=infinite, request_range=rule.request_range, **shown)


#: the rig's parameters in :class:`solver.parameters.Rig`'s field order
PARAMETERS: tuple[ParameterRule, ...] = (
    _p("EI", "N m^2", "bending stiffness of the link (Table 1's: steel)", 0.1775, lower=0.0, lower_open=True,
       request_range=(1e-9, 1e9), example=0.1775),
    _p("rho", "kg/m", "mass per unit length of the link", 0.164, lower=0.0, lower_open=True,
       request_range=(1e-9, 1e6), example=0.164),
    _p("L", "m", "link length", 0.6, lower=0.0, lower_open=True, request_range=(1e-3, 100.0), example=0.6),
    _p("mp", "kg", "payload mass", 0.01, lower=0.0, request_range=(0.0, 1e4), example=0.01,
       slider=Slider(0.0, 0.2, 0.005)),
    _p("Jp", "kg m^2", "payload moment of inertia about its own centre", 3.537e-3, lower=0.0,
       request_range=(0.0, 1e4), example=3.537e-3, slider=Slider(0.0, 0.01, 1e-6)),
    _p("D", "m", "half-length of the rigid hub bar: cable anchors at (0, +D), (0, -D)", 0.1, lower=0.0,
       request_range=(0.0, 100.0), example=0.1, slider=Slider(0.0, 0.3, 0.01)),
    _p("k", "N/m", "axial stiffness of each cable (its linearised tip spring is k_tip, Eq. 6)", 3700.0, lower=0.0,
       request_range=(0.0, 1e10), example=3700.0, slider=Slider(0.0, 20000.0, 100.0)),
    _p("Jm", "kg m^2", "motor inertia (time simulation with a driven hub)", 1e-4, lower=0.0,
       request_range=(0.0, 1e4), example=1e-4),
    _p("cables", "bool", "cables attached or not", True, kind=bool),
    _p("k_hub", "N m/rad", "hub torsional stiffness (effect hub_compliance)", math.inf, lower=0.0, lower_open=True,
       infinite="clamped", request_range=(1e-6, 1e12),
       slider=Slider(0.1, 1e4, 0.1, log=True)),
    _p("T0", "N", "cable pretension (effect cable_pretension); 0 is the paper's model", 0.0, lower=0.0,
       request_range=(0.0, 1e6), example=0.0, slider=Slider(0.0, 6.0, 0.1), note="below buckling"),
    _p("e", "m", "payload centre offset beyond the tip along the tip tangent (effect payload_offset)", 0.0,
       request_range=(-100.0, 100.0), example=0.0, slider=Slider(-0.05, 0.1, 0.005)),
    # the flat view of the first point mass and hinge: their domains are the station kinds' (solver.stations)
    _flat("m_s", "a point mass on the link (effect point_mass)", example=0.0),
    _flat("J_s", "the point mass's rotary inertia about its own centre", example=0.0),
    _flat("s_m", "the point mass's station from the hub", example=0.0),
    _flat("k_s", "a rotational hinge in the link (effect hinge: a crack, a loose joint)", infinite="intact"),
    _flat("s_k", "the hinge's station from the hub", example=0.0, note="on the hub side of the point mass when s_k = s_m"),
)

#: the rules by name
RULES: dict[str, ParameterRule] = {p.name: p for p in PARAMETERS}

def rule_text(rule: ParameterRule, *, brief: bool = False) -> str:
    """The domain as the docs and the API's descriptions write it: ``> 0``, ``>= 0``, ``0 <= s_m <= L``,
    ``true or false``; ``inf`` = what it means when allowed; ``any finite`` without bounds; then the note.
    ``brief`` (a command's help): the domain alone, ``or inf (clamped)`` where inf is allowed."""
    if rule.kind is bool:
        return "true or false"
    if not rule.is_number:              # a structured field (a list of stations): its note says its rule
        return rule.note
    if rule.within_link:
        text = f"0 <= {rule.name} <= L"
    elif rule.lower is not None:
        text = f"{'>' if rule.lower_open else '>='} {rule.lower:g}"
    else:
        text = "any finite"
    if brief:
        return f"{text} or inf ({rule.infinite})" if rule.infinite else text
    if rule.infinite:
        text += f"; inf (null in JSON) = {rule.infinite}"
    return f"{text}; {rule.note}" if rule.note else text


def _default_text(rule: ParameterRule) -> str:
    if rule.kind is bool:
        return "true" if rule.default else "false"
    return "inf" if math.isinf(rule.default) else f"{rule.default:g}"


#: the markers around the generated table in docs/conventions.md
DOCS_BEGIN = "<!-- generated from solver/parameter_table.py (tests/solver/test_parameter_table.py --write); do not edit -->"
DOCS_END = "<!-- end of the generated parameter table -->"


def markdown_table() -> str:
    """The conventions' parameter table (docs/conventions.md, "Parameters"), between its markers."""
    lines = [DOCS_BEGIN, "| name | unit | meaning | Table 1 value | rule |", "|---|---|---|---|---|"]
    for r in PARAMETERS:
        lines.append(f"| `{r.name}` | {r.unit} | {r.meaning} | {_default_text(r)} | {rule_text(r)} |")
    lines.append(DOCS_END)
    return "\n".join(lines)
