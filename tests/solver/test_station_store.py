"""One store of the located effects (issue 22, item 3): ``Rig.located`` holds every station once; the flat names
``m_s, J_s, s_m, k_s, s_k`` are a view of its first point mass and first hinge, ``Rig.stations`` of the rest.

The contracts that existed before the store (docs/conventions.md: ``Rig(m_s=..., s_m=...)``, ``rig.replace(m_s=...)``,
``to_dict()``'s keys, the refusals) are guarded by tests/solver/test_stations.py, test_rig_replace.py and the golden
guards; here the store itself: nothing of the flat names is held beside it, writing a flat name writes the
station, a flat view at its defaults is no station, and the order that makes "the hinge on the hub side of the
point mass" true. The physics of the same link given either way is checked against the FE model in
tests/solver/test_stations.py and, through the front ends, in tests/server/test_stations_front_ends.py.
"""
from __future__ import annotations

import math

import pytest

from cablelink.solver.link_layout import layout_of
from cablelink.solver.parameters import PAPER_RIG, ParameterError, Rig
from cablelink.solver.stations import FLAT_VIEW, Hinge, PointMass


def test_the_flat_names_are_read_from_the_stations_and_not_held_beside_them():
    rig = Rig(m_s=0.008, J_s=1e-6, s_m=0.2, k_s=15.0, s_k=0.35)
    assert rig.located == (Hinge(0.35, k=15.0), PointMass(0.2, m=0.008, J=1e-6))
    assert rig.stations == () and rig.flat_stations == rig.located
    assert not set(vars(rig)) & set(FLAT_VIEW), "a flat name held beside the stations: a second store"
    assert (rig.m_s, rig.J_s, rig.s_m, rig.k_s, rig.s_k) == (0.008, 1e-6, 0.2, 15.0, 0.35)
    assert (PAPER_RIG.m_s, PAPER_RIG.J_s, PAPER_RIG.s_m, PAPER_RIG.k_s, PAPER_RIG.s_k) == (0.0, 0.0, 0.0, math.inf, 0.0)


def test_writing_a_flat_name_writes_its_station():
    rig = Rig(k_s=15.0, s_k=0.35, m_s=0.008, s_m=0.2)
    heavier = rig.replace(m_s=0.01)
    assert heavier.located == (Hinge(0.35, k=15.0), PointMass(0.2, m=0.01))
    assert rig.located[1].m == 0.008, "the rig replaced from must keep its own station"
    intact = Rig.from_dict({"k_s": None, "s_k": 0.0}, base=rig)         # None: the intact link
    assert intact.located == (PointMass(0.2, m=0.008),) and intact.k_s == math.inf
    moved = intact.replace(s_k=0.1)         # an intact hinge's station alone is kept: the view reads it back
    assert moved.located == (Hinge(0.1), PointMass(0.2, m=0.008)) and moved.s_k == 0.1


def test_a_flat_view_at_its_defaults_is_no_station():
    assert Rig(m_s=0.0, J_s=0.0, s_m=0.0, k_s=math.inf, s_k=0.0) == PAPER_RIG
    assert hash(Rig(m_s=0.0)) == hash(PAPER_RIG)
    gone = Rig(m_s=0.01, s_m=0.3).replace(m_s=0.0, s_m=0.0)
    assert gone == PAPER_RIG and gone.located == ()
    placed = PAPER_RIG.replace(s_m=0.3)         # no mass yet, but where it will be: the view keeps it
    assert placed.located == (PointMass(0.3),) and placed.s_m == 0.3 and not placed.has_located_effects


def test_the_flat_view_is_first_and_the_listed_stations_follow():
    listed = (PointMass(0.42, m=0.005), Hinge(0.3, k=5.0))
    rig = Rig(m_s=0.008, s_m=0.15, stations=listed)
    assert rig.located == (PointMass(0.15, m=0.008),) + listed and rig.stations == listed
    assert rig.m_s == 0.008, "the flat m_s is the first point mass"
    alone = Rig(stations=listed)
    assert alone.stations == listed and alone.m_s == 0.0, "listed stations are further ones, not the flat view"
    assert rig.replace(stations=()).located == (PointMass(0.15, m=0.008),), "stations= replaces only the further"
    d = rig.to_dict()
    assert (d["m_s"], d["s_m"], len(d["stations"])) == (0.008, 0.15, 2) and Rig.from_dict(d) == rig


def test_the_hinge_stays_on_the_hub_side_of_the_point_mass_whatever_is_written_first():
    """docs/conventions.md: at s_k == s_m the hinge is on the hub side (the mass turns with the outboard slope),
    so the order of the two junctions at one station is physics; it must not follow the order of the writes."""
    mass_first = Rig(m_s=0.01, s_m=0.3).replace(k_s=5.0, s_k=0.3)
    hinge_first = Rig(k_s=5.0, s_k=0.3).replace(m_s=0.01, s_m=0.3)
    assert mass_first == hinge_first == Rig(m_s=0.01, s_m=0.3, k_s=5.0, s_k=0.3)
    assert [(st.hinge, st.mass) for st in layout_of(hinge_first).stations] == [(5.0, 0.0), (math.inf, 0.01)]


def test_a_refused_flat_value_names_the_flat_parameter():
    with pytest.raises(ParameterError) as err:
        Rig(stations=(PointMass(0.2, m=0.01),)).replace(s_m=0.9)
    assert err.value.name == "s_m" and "within the link" in err.value.reason
