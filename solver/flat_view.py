"""The rig's flat names ``m_s, J_s, s_m`` and ``k_s, s_k`` as a view of its stations (issue 22, item 3).

:class:`solver.parameters.Rig` holds its located effects once, in ``Rig.located`` (docs/conventions.md, "One
store of the located effects"): the station the flat names describe first (the hinge, then the point mass), then
the further stations. Here is how the five names map onto that head of the store: which stations a set of flat
values makes (:func:`flat_part`) and how a name reads its station (:func:`flat_view`). Pure Python, no rig.
"""
from __future__ import annotations

from .parameter_table import RULES
from .stations import FLAT_VIEW, Hinge, PointMass, StationKind

__all__ = ["FLAT_GROUPS", "FLAT_DEFAULTS", "VIEW_INDEX", "flat_part", "flat_view"]

#: the flat view's stations by kind, in the order the rig holds them (the hinge on the hub side of the point mass
#: when both are at one s, docs/conventions.md), each with its flat names (:data:`solver.stations.FLAT_VIEW`)
FLAT_GROUPS: tuple[tuple[type[StationKind], tuple[str, ...]], ...] = tuple(
    (kind, tuple(name for name, (k, _) in FLAT_VIEW.items() if k is kind)) for kind in (Hinge, PointMass))
#: the value a flat name reads when the rig holds no station of its kind in the view (the table's default)
FLAT_DEFAULTS: dict[str, float] = {name: RULES[name].default for name in FLAT_VIEW}


#: :data:`FLAT_GROUPS` as the store writes them: the kind, its name, and per flat name its field and default
_FLAT_SPECS = tuple((kind, kind.kind, tuple((name, FLAT_VIEW[name][1], FLAT_DEFAULTS[name]) for name in names))
                    for kind, names in FLAT_GROUPS)


def flat_part(values: dict) -> tuple[tuple, tuple]:
    """The stations the flat names ``values`` (every name of :data:`FLAT_VIEW`, checked) describe, in
    :data:`FLAT_GROUPS`' order, and their kinds' names. A kind whose flat values are all their defaults has no
    station (it would read the same and change nothing), so ``Rig(m_s=0)`` is ``Rig()``. The stations are made
    from the checked floats without their dataclass ``__init__`` (the flat view is written ~26 000 times in a
    calibration, docs/performance.md)."""
    part, kinds = [], []
    for kind, kind_name, spec in _FLAT_SPECS:
        for name, _, default in spec:
            if values[name] != default:
                station: StationKind = object.__new__(kind)
                station.__dict__.update({field: values[n] for n, field, _ in spec})
                part.append(station)
                kinds.append(kind_name)
                break
    return tuple(part), tuple(kinds)


#: per kinds of the flat view held (``Rig._flat``): flat name -> (index in ``Rig.located``, the station's field)
VIEW_INDEX: dict[tuple, dict[str, tuple[int, str]]] = {
    kinds: {name: (kinds.index(kind.kind), field) for name, (kind, field) in FLAT_VIEW.items() if kind.kind in kinds}
    for kinds in ((), ("hinge",), ("point_mass",), ("hinge", "point_mass"))}


def flat_view(name: str) -> property:
    """The flat name ``name`` as a view: the field of the rig's flat station of its kind, or the default."""
    kind, field = FLAT_VIEW[name]
    default = FLAT_DEFAULTS[name]

    def read(self) -> float:
        at = VIEW_INDEX[self._flat].get(name)
        return default if at is None else self.located[at[0]].__dict__[field]

    return property(read, doc=f"{RULES[name].meaning} [{RULES[name].unit}]: read from the rig's flat {kind.kind} station "
                              f"(its ``{field}``; the rig's first, before the listed ``stations``), {default:g} "
                              f"without one")
