"""The explorer's sliders and typed-value limits come from the one table of rules (issue 22 item 1), without a browser.

Every slider of a rig parameter is compared with the rule written in solver/parameter_table.py or, for a
station field, in its kind's :class:`solver.stations.FieldRule` (its range in units of the field's scale,
worked out here from the rig by hand); then a rule changed in the table (monkeypatched) changes the slider a
new explorer builds and what it takes typed.
"""
from __future__ import annotations

import dataclasses
import math

import pytest

from cablelink.server.scene import messages, sliders
from cablelink.solver import parameter_table
from cablelink.solver.parameter_table import RULES, Slider
from cablelink.solver.stations import FLAT_VIEW, PointMass


def _by_hand(name, rig):
    """(low, high, log, shown per SI) of ``name``'s slider from the rules, the station scales written out."""
    rule = RULES[name]
    if rule.slider is not None:
        return rule.slider.low, rule.slider.high, rule.slider.log, 1.0
    kind, field = FLAT_VIEW[name]
    fr = kind.rule(field)
    scale = {"L": rig.L, "rho L": rig.rho * rig.L, "rho L^3": rig.rho * rig.L**3, "EI/L": rig.EI / rig.L}[fr.slider_scale]
    grams = 1e3 if (kind.kind, field) == ("point_mass", "m") else 1.0
    return fr.slider[0] * scale, fr.slider[1] * scale, fr.log, grams


def test_every_table_parameter_the_explorer_shows_has_its_slider_and_typed_range_from_the_table(make_explorer):
    e = make_explorer()
    rig = e.base
    shown = {**sliders.RANGED_PARAMETERS, **sliders.STATION_PARAMETERS}
    # every parameter of the table with a slider is one of the explorer's controls
    assert {n for n, r in RULES.items() if r.slider is not None} <= set(shown.values())
    for control, name in shown.items():
        w = e.controls.handle(control)
        lo, hi, log, grams = _by_hand(name, rig)
        if log:          # log10 of the value, the ends at whole steps of decades
            assert w.label.startswith("log10 ") and name in w.label, w.label
            assert math.log10(lo) - w.step - 1e-9 < w.min <= math.log10(lo) + 1e-9, (name, w.min)
            assert math.log10(hi) - 1e-9 <= w.max < math.log10(hi) + w.step + 1e-9, (name, w.max)
        else:
            assert (w.min, w.max) == pytest.approx((grams * lo, grams * hi), rel=1e-12), name
        assert w.label.startswith(("log10 " + name, name)), w.label
        if RULES[name].slider is not None:
            assert w.step == RULES[name].slider.step, name
        if control in sliders.RANGED_PARAMETERS:       # what a typed value may be: the API's request range
            r_lo, r_hi = RULES[name].request_range
            want = (math.log10(r_lo), math.log10(r_hi)) if log else (grams * r_lo, grams * r_hi)
            assert e.controls.allowed[control] == pytest.approx(want, rel=1e-12), name
            assert messages.ALLOWED[control] == pytest.approx(want, rel=1e-12), name
    assert e.w_ms.label == "m_s [g]" and e.w_khub.label == "log10 k_hub [N m/rad]"


def test_a_rule_changed_in_the_table_changes_the_slider_and_what_a_typed_value_may_be(make_explorer, monkeypatch):
    monkeypatch.setitem(RULES, "k", dataclasses.replace(RULES["k"], slider=Slider(0.0, 8000.0, 40.0),
                                                        request_range=(0.0, 1e4)))
    monkeypatch.setitem(RULES, "k_hub", dataclasses.replace(RULES["k_hub"], slider=Slider(1.0, 1e6, 0.5, log=True)))
    fields = tuple(dataclasses.replace(f, slider=(0.0, 0.1)) if f.name == "m" else f for f in PointMass.FIELDS)
    monkeypatch.setattr(PointMass, "FIELDS", fields)
    assert parameter_table.RULES is RULES
    e = make_explorer()
    assert (e.w_k.min, e.w_k.max, e.w_k.step) == (0.0, 8000.0, 40.0)
    assert (e.w_khub.min, e.w_khub.max, e.w_khub.step) == (0.0, 6.0, 0.5)
    assert e.w_ms.max == pytest.approx(1e3 * 0.1 * e.base.rho * e.base.L, rel=1e-12)
    e.w_k.value = 9000.0                        # beyond the slider, within the request range: the range grows
    assert e.rig.k == 9000.0 and e.w_k.max == 1e4
    e.w_k.value = 2e4                           # beyond the request range: refused with it
    assert e.rig.k == 9000.0 and e.w_k.value == 9000.0 and "0 to 10000." in e.t0_note.content


def test_the_station_sliders_scale_with_the_rig_and_the_presentation_is_undone_exactly():
    from cablelink.solver.parameters import PAPER_RIG
    longer = PAPER_RIG.replace(L=1.2)
    for name in ("m_s", "s_m", "k_s", "s_k"):
        spec = sliders.parameter_slider(name, longer)
        lo, hi, log, grams = _by_hand(name, longer)
        if log:
            assert 10.0 ** (spec.high - spec.step) < hi <= 10.0 ** spec.high * (1 + 1e-12), name
            assert 10.0 ** spec.low <= lo * (1 + 1e-12) < 10.0 ** (spec.low + spec.step), name
        else:
            assert (spec.low, spec.high) == pytest.approx((grams * lo, grams * hi), rel=1e-12), name
        for v in (0.013, 0.3, 7.5):
            assert sliders.si_value(name, sliders.shown_value(name, v)) == pytest.approx(v, rel=1e-12)
    assert sliders.shown_value("m_s", 0.007) == pytest.approx(7.0, rel=1e-12)
    assert sliders.shown_value("k_hub", 100.0) == pytest.approx(2.0, rel=1e-12)
    with pytest.raises(LookupError):
        sliders.parameter_slider("EI", PAPER_RIG)
