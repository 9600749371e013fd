"""The explorer's sliders and the limits of its typed values, read from the one table of rules (issue 22 item 1).

Every slider of a rig parameter takes its label, range, step and scale (linear or logarithmic) from
:data:`cablelink.solver.parameter_table.RULES` (``Slider``), or, for a station's field (the flat view's
``m_s, s_m, k_s, s_k`` and any further station), from its kind's :class:`cablelink.solver.stations.FieldRule`
through :func:`cablelink.solver.stations.slider_descriptions` (a range in units of the field's scale: ``L``,
``rho L``, ``EI/L``, ...). What a typed value may be (a number beyond the slider grows its range up to it) is
the parameter's ``request_range``, the API's. Only presentation is said here: grams for a mass
(:data:`DISPLAY_UNITS`), log10 on a logarithmic slider, the step of a station's slider.

Pure (no viser): tests/server/test_scene_sliders.py checks it without a browser.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from cablelink.solver import parameter_table
from cablelink.solver import stations as station_kinds

__all__ = ["DISPLAY_UNITS", "NUMBER_BOX_DIGITS", "RANGED_PARAMETERS", "STATION_PARAMETERS", "VIEW_LIMITS", "SliderSpec", "allowed_ranges",
           "field_scale", "parameter_slider", "shown_value", "si_value", "station_sliders",
           "station_typed_limits", "typed_limits"]

#: the explorer's presentation of a station field: (kind, field) -> (unit shown, shown value per SI value); a
#: point mass in grams (the flat view's m_s is that field); one choice, here
DISPLAY_UNITS = {("point_mass", "m"): ("g", 1e3)}

#: the ranged controls (a typed value beyond the slider grows its range) that set a rig parameter of the table
RANGED_PARAMETERS = {"w_k": "k", "w_D": "D", "w_mp": "mp", "w_Jp": "Jp", "w_T0": "T0", "w_e": "e",
                     "w_khub": "k_hub", "w_ms": "m_s", "w_Js": "J_s", "w_ks": "k_s"}
#: the stations' sliders of the flat view (range 0 .. L: not grown by a typed value)
STATION_PARAMETERS = {"w_sm": "s_m", "w_sk": "s_k"}
#: what a typed value of the explorer's own ranged controls may be (no rig parameter: the page's sense)
VIEW_LIMITS = {"w_zeta": (0.0, 0.9), "w_speed": (0.01, 10.0), "w_amp": (0.01, 1000.0), "w_mag": (1.0, 1e5)}
#: digits a slider's number box takes (viser derives them from the step: D = 0.001 was typed as 0.00); the
#: API takes any float, six decimals is below every parameter's meaningful resolution here
NUMBER_BOX_DIGITS = 6
#: steps of a station's slider over its range (its kind's rules give no step: a 1-2-5 step near range/STEPS)
STEPS = 100


@dataclass(frozen=True)
class SliderSpec:
    """A slider as shown: ``label``, ``low`` .. ``high`` in steps of ``step``, in the shown unit (``factor``
    shown per SI value) or, when ``log``, as log10 of the shown value (``step`` in decades)."""

    label: str
    low: float
    high: float
    step: float
    log: bool = False
    factor: float = 1.0

    def shown(self, value: float) -> float:
        """The slider's position for the SI ``value``."""
        return math.log10(value * self.factor) if self.log else value * self.factor

    def value(self, shown: float) -> float:
        """The SI value at the slider's position ``shown``."""
        return (10.0 ** shown if self.log else shown) / self.factor


def _shown_unit(unit: str, kind: str = "", field: str = "") -> tuple[str, float]:
    return DISPLAY_UNITS.get((kind, field), (unit, 1.0))


def _flat_field(name: str) -> tuple[str, str]:
    """The (kind, field) of a flat-view parameter (``m_s`` -> ``("point_mass", "m")``), else ``("", "")``."""
    if name in station_kinds.FLAT_VIEW:
        kind, field = station_kinds.FLAT_VIEW[name]
        return kind.kind, field
    return "", ""


def _label(name: str, unit: str, log: bool) -> str:
    text = f"{name} [{unit}]" if unit and unit != "1" else name
    return f"log10 {text}" if log else text


def _nice_step(x: float) -> float:
    """The largest of 1, 2, 5 x 10^n at or below x > 0."""
    e = math.floor(math.log10(x))
    for m in (5.0, 2.0, 1.0):
        v = float(f"{m * 10.0**e:.12g}")
        if v <= x * (1 + 1e-12):
            return v
    return 10.0 ** (e - 1)


def field_scale(scale: str, rig) -> float:
    """The value of a station field's slider scale (:class:`cablelink.solver.stations.FieldRule`) for ``rig``:
    ``""`` 1, ``"L"`` [m], ``"rho L"`` [kg], ``"EI/L"`` [N m/rad], ``"EI/L^3"`` [N/m], ``"rho L^3"`` [kg m^2]."""
    scales = {"": 1.0, "L": rig.L, "rho L": rig.rho * rig.L, "EI/L": rig.EI / rig.L, "EI/L^3": rig.EI / rig.L**3,
              "rho L^3": rig.rho * rig.L**3}
    if scale not in scales:
        raise LookupError(f"unknown slider scale {scale!r} (known: {', '.join(repr(s) for s in scales)})")
    return float(scales[scale])


def _description(kind: str, field: str) -> dict:
    for d in station_kinds.slider_descriptions():
        if d["kind"] == kind and d["field"] == field:
            return d
    raise LookupError(f"the {kind} field {field} has no slider in its kind's rules")


def _field_spec(desc: dict, rig, name: str) -> SliderSpec:
    """A station field's slider (its description from :func:`slider_descriptions`) for ``rig``."""
    unit, factor = _shown_unit(desc["unit"], desc["kind"], desc["field"])
    scale = field_scale(desc["scale"], rig)
    lo, hi = (float(v) * scale * factor for v in desc["range"])
    if not desc["log"]:
        return SliderSpec(_label(name, unit, False), lo, hi, _nice_step((hi - lo) / STEPS), False, factor)
    lo, hi = math.log10(lo), math.log10(hi)
    step = _nice_step((hi - lo) / STEPS)
    # whole steps of decades: the ends widened to the step (a slider at round exponents)
    lo, hi = (float(f"{step * f(v / step - d):.12g}") for f, v, d in ((math.floor, lo, -1e-9), (math.ceil, hi, 1e-9)))
    return SliderSpec(_label(name, unit, True), lo, hi, step, True, factor)


def parameter_slider(name: str, rig) -> SliderSpec:
    """The slider of the rig parameter ``name``: its rule's ``Slider`` (:data:`parameter_table.RULES`) or, for a
    field of the flat view (``m_s``, ``s_m``, ``k_s``, ``s_k``), its station kind's field's slider scaled by
    ``rig``. LookupError when the table gives it none."""
    rule = parameter_table.RULES[name]
    if rule.slider is not None:
        unit, factor = _shown_unit(rule.unit, *_flat_field(name))
        sl = rule.slider
        lo, hi = sl.low * factor, sl.high * factor
        if sl.log:
            lo, hi = math.log10(lo), math.log10(hi)
        return SliderSpec(_label(name, unit, sl.log), lo, hi, sl.step, sl.log, factor)
    if name in station_kinds.FLAT_VIEW:
        kind, field = station_kinds.FLAT_VIEW[name]
        return _field_spec(_description(kind.kind, field), rig, name)
    raise LookupError(f"{name} has no slider in the table of rules")


def station_sliders(kind: str, rig) -> dict[str, SliderSpec]:
    """Field name -> slider of a station of ``kind`` (:func:`cablelink.solver.stations.slider_descriptions`),
    scaled by ``rig``, in its kind's field order."""
    out = {d["field"]: _field_spec(d, rig, d["field"]) for d in station_kinds.slider_descriptions() if d["kind"] == kind}
    if not out:
        raise LookupError(f"the station kind {kind!r} has no sliders")
    return out


def _is_log(name: str) -> bool:
    rule = parameter_table.RULES[name]
    if rule.slider is not None:
        return rule.slider.log
    if name in station_kinds.FLAT_VIEW:
        kind, field = station_kinds.FLAT_VIEW[name]
        return bool(_description(kind.kind, field)["log"])
    return False


def _shown_limits(lo: float, hi: float, factor: float, log: bool) -> tuple[float, float]:
    """The SI limits ``lo .. hi`` as a slider shows them (``factor`` shown per SI value; log10 when ``log``)."""
    if log:
        return math.log10(lo * factor), math.log10(hi * factor)
    return lo * factor, hi * factor


def typed_limits(name: str) -> tuple[float, float]:
    """What a typed value of the parameter ``name``'s slider may be, in its shown unit (log10 on a logarithmic
    slider): the rule's ``request_range`` (the API's), refused beyond."""
    rule = parameter_table.RULES[name]
    if rule.request_range is None:
        raise LookupError(f"{name} has no request range in the table of rules")
    lo, hi = rule.request_range
    _, factor = _shown_unit(rule.unit, *_flat_field(name))
    return _shown_limits(lo, hi, factor, _is_log(name))


def station_typed_limits(kind: str, field: str, rig) -> tuple[float, float]:
    """What a typed value of a further station's slider (``kind``, ``field``) may be, in its shown unit (log10 on
    a logarithmic slider), from its kind's :class:`cablelink.solver.stations.FieldRule`: its ``request_range``
    (the API's, as for the rig's own sliders), and for a field ``within_link`` (a station's ``s``) the link of
    ``rig``, 0 .. L. A typed value within these grows the slider to it; beyond, it is refused with them."""
    rule = station_kinds.STATION_KINDS[kind].rule(field)
    if rule.request_range is None:
        raise LookupError(f"the {kind} field {field} has no request range in its kind's rules")
    lo, hi = rule.request_range
    if rule.within_link:
        lo, hi = max(lo, 0.0), min(hi, float(rig.L))
    _, factor = _shown_unit(rule.unit, kind, field)
    return _shown_limits(lo, hi, factor, rule.log)


def _presentation(name: str) -> tuple[float, bool]:
    rule = parameter_table.RULES[name]
    return _shown_unit(rule.unit, *_flat_field(name))[1], _is_log(name)


def shown_value(name: str, value: float) -> float:
    """The slider position of the parameter ``name`` at its SI ``value`` (grams, log10: :func:`parameter_slider`)."""
    factor, log = _presentation(name)
    return math.log10(value * factor) if log else value * factor


def si_value(name: str, shown: float) -> float:
    """The SI value of the parameter ``name`` at its slider's position ``shown`` (the inverse of :func:`shown_value`)."""
    factor, log = _presentation(name)
    return (10.0 ** shown if log else shown) / factor


def allowed_ranges() -> dict[str, tuple[float, float]]:
    """Control name -> what a typed value may be (:func:`typed_limits` for a rig parameter, :data:`VIEW_LIMITS`
    for the explorer's own), read from the table now (:data:`cablelink.server.scene.messages.ALLOWED` is this at
    import)."""
    out = {control: typed_limits(name) for control, name in RANGED_PARAMETERS.items()}
    out.update(VIEW_LIMITS)
    return out
