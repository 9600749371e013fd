"""``Rig.replace`` checks only what changed (issue 24 item 2): a replaced rig must refuse exactly what a fresh
``Rig(...)`` of the same fields refuses, with the same error, and accept exactly what it accepts."""
from __future__ import annotations

import math

import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from cablelink.solver.parameters import PARAMETER_NAMES, ParameterError, Rig


def log_uniform(lo, hi):
    return st.floats(math.log10(lo), math.log10(hi)).map(lambda x: 10.0**x)


def stations_of(length_hint: float):
    """Lists of station tables, within and beyond a link of about ``length_hint`` m, some invalid."""
    s = st.one_of(st.floats(0.0, 1.5 * length_hint), st.sampled_from([-0.1, math.nan, math.inf]))
    point_mass = st.fixed_dictionaries({"kind": st.just("point_mass"), "s": s,
                                        "m": st.one_of(log_uniform(1e-4, 1.0), st.sampled_from([-1.0, math.nan]))})
    hinge = st.fixed_dictionaries({"kind": st.just("hinge"), "s": s,
                                   "k": st.one_of(log_uniform(1e-20, 1e6), st.sampled_from([0.0, math.inf]))})
    return st.lists(st.one_of(point_mass, hinge), max_size=3)


#: valid base rigs (Table 1 varied, with a point mass, a hinge and valid stations at times)
base_rigs = st.builds(
    Rig,
    EI=log_uniform(1e-2, 1e2), rho=log_uniform(1e-2, 10.0), L=log_uniform(0.1, 2.0),
    mp=st.one_of(st.just(0.0), log_uniform(1e-4, 1.0)), e=st.one_of(st.just(0.0), st.floats(-0.05, 0.05)),
    k=st.one_of(st.just(0.0), log_uniform(1e-2, 1e6)), cables=st.booleans(),
    k_hub=st.one_of(st.just(math.inf), log_uniform(10.0, 1e6)),
    m_s=st.one_of(st.just(0.0), log_uniform(1e-4, 0.1)), s_m=st.floats(0.0, 0.1),
    k_s=st.one_of(st.just(math.inf), log_uniform(10.0, 1e6)), s_k=st.floats(0.0, 0.1),
    stations=st.lists(st.builds(dict, kind=st.just("point_mass"), s=st.floats(0.0, 0.1), m=log_uniform(1e-4, 0.1)),
                      max_size=2).map(tuple),
)

#: any value a caller might pass: ordinary, at and beyond the domains' edges, of the wrong type
values = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    log_uniform(1e-3, 1e3),
    st.sampled_from([0.0, -0.0, -1.0, 5e-324, 1e-300, 1e300, math.inf, -math.inf, math.nan, 1, 0, True, False]),
    st.none(), st.text(max_size=2),
)


def outcome(make):
    """What ``make()`` gives: the rig's fields with their types, or the refusal's type, name and message."""
    try:
        rig = make()
    except ParameterError as exc:
        return ("refused", exc.name, str(exc))
    except (TypeError, ValueError) as exc:   # anything else refused must be refused alike
        return ("refused", type(exc).__name__, str(exc))
    return ("made", {name: (type(getattr(rig, name)), getattr(rig, name)) for name in PARAMETER_NAMES},
            rig.stations, rig.located)      # the views and the one store they read (issue 22 item 3)


@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(base_rigs, st.data())
def test_replaced_rig_refuses_exactly_what_a_fresh_one_refuses(base, data):
    names = data.draw(st.lists(st.sampled_from(PARAMETER_NAMES + ("stations",)), min_size=1, max_size=4,
                               unique=True), label="changed")
    changes = {name: data.draw(stations_of(base.L) if name == "stations" else values, label=name) for name in names}
    fields = {name: getattr(base, name) for name in PARAMETER_NAMES} | {"stations": base.stations}
    fresh = outcome(lambda: Rig(**(fields | changes)))
    replaced = outcome(lambda: base.replace(**changes))
    assert replaced == fresh


@pytest.mark.parametrize("changes, name", [
    ({"L": 0.3}, "stations[1].s"),      # an unchanged station beyond the shorter link
    ({"L": 0.05}, "s_m"),               # an unchanged flat station beyond it
    ({"EI": 1e15}, "stations[2].k"),    # an unchanged hinge below the floor of a stiffer link
    ({"rho": 1e-320}, "L"),             # the scaled problem of unchanged EI and L overflows
])
def test_replace_rechecks_what_depends_on_the_change(changes, name):
    base = Rig(s_m=0.1, stations=({"kind": "point_mass", "s": 0.45, "m": 0.01}, {"kind": "hinge", "s": 0.2, "k": 1.0}))
    with pytest.raises(ParameterError) as fresh:
        Rig(**({n: getattr(base, n) for n in PARAMETER_NAMES} | {"stations": base.stations} | changes))
    with pytest.raises(ParameterError) as replaced:
        base.replace(**changes)
    assert (replaced.value.name, str(replaced.value)) == (fresh.value.name, str(fresh.value))
    assert replaced.value.name == name
