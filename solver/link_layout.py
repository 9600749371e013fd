r"""The general layout of a link: segments and stations (issue 11, located effects).

One description shared by the exact solver (:mod:`solver.segmented`) and the
independent FE model (:mod:`solver.fem`), so both solve the same link:

* **segments** ``(length, EI, rho)`` from the hub to the tip, each uniform;
* **stations** at a position ``s`` from the hub, each the generic junction every
  kind of :mod:`solver.stations` is written against: a point mass
  ``mass`` [kg], its rotary inertia ``inertia`` [kg m^2] about its own centre,
  a rotational hinge of stiffness ``hinge`` [N m/rad] (``inf``: none) and a
  transverse spring to ground ``spring`` [N/m] (0: none).

The FE model also accepts smooth profiles ``EI_profile(s)``, ``rho_profile(s)``
(a tapered link), which the exact solver refuses (it needs uniform segments).

Physics at a station (Euler-Bernoulli, motor locked, ``v = Psi(s) sin(w t)``,
the cables' compression ``P``; moment ``M = EI Psi''``, transverse force
``Q = EI Psi''' + P Psi'``)::

    Psi(s+) = Psi(s-)                                   deflection continuous
    Psi'(s+) - Psi'(s-) = M(s-) / k_s                   the hinge (k_s = inf: slope continuous)
    M(s+) - M(s-) = -J_s w^2 Psi'(s+)                   rotary inertia
    Q(s+) - Q(s-) = (m_s w^2 - k_g) Psi(s)              point mass, spring to ground k_g

The signs are those of the tip (:func:`solver.frequency_equation.tip_conditions`):
the tip is a station with nothing beyond it (``M(L+) = Q(L+) = 0``). When a
station has both a hinge and a mass, the hinge is on the hub side: the mass
turns with the outboard slope ``Psi'(s+)``. A station at ``s = 0`` sits
between the hub spring ``k_hub`` and the link (a hinge there is in series
with ``k_hub``: today's ``hub_compliance``; a point mass there does not move);
a station at ``s = L`` sits between the link and the payload and cables.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Optional

from .parameters import ParameterError, Rig, check_number
from .stations import FLAT_VIEW

__all__ = ["Segment", "Station", "LinkLayout", "layout_of"]


@dataclass(frozen=True)
class Segment:
    """A uniform piece of the link: ``length`` [m], ``EI`` [N m^2], ``rho`` [kg/m]."""

    length: float
    EI: float
    rho: float

    def __post_init__(self):
        object.__setattr__(self, "length", check_number("segment.length", self.length, positive=True))
        object.__setattr__(self, "EI", check_number("segment.EI", self.EI, positive=True))
        object.__setattr__(self, "rho", check_number("segment.rho", self.rho, positive=True))


@dataclass(frozen=True)
class Station:
    """Located effects at ``s`` [m] from the hub: point ``mass`` [kg], rotary ``inertia``
    [kg m^2], rotational ``hinge`` [N m/rad] (``inf``: intact), transverse ``spring`` to ground [N/m].
    See the module docstring."""

    s: float
    mass: float = 0.0
    inertia: float = 0.0
    hinge: float = math.inf
    #: the Rig parameter names, for error messages (``s_m``, ``m_s`` ...)
    names: tuple = ("station.s", "station.mass", "station.inertia", "station.hinge", "station.spring")
    spring: float = 0.0

    def __post_init__(self):
        s_name, m_name, j_name, k_name, g_name = (*self.names, "station.spring")[:5]
        object.__setattr__(self, "s", check_number(s_name, self.s))
        object.__setattr__(self, "mass", check_number(m_name, self.mass, nonnegative=True))
        object.__setattr__(self, "inertia", check_number(j_name, self.inertia, nonnegative=True))
        object.__setattr__(self, "hinge", check_number(k_name, self.hinge, positive=True, allow_inf=True))
        object.__setattr__(self, "spring", check_number(g_name, self.spring, nonnegative=True))

    @property
    def has_hinge(self) -> bool:
        return not math.isinf(self.hinge)


@dataclass(frozen=True)
class LinkLayout:
    """Segments from the hub to the tip and the stations on them (module docstring).

    ``stations`` are kept in the order given among equal ``s`` (the solver and
    the FE model put them one after the other, hub side first) and sorted by
    ``s`` otherwise. ``EI_profile``/``rho_profile`` (callables of ``s`` [m],
    vectorised over numpy arrays), when given, replace the segments' values
    in the FE model only.
    """

    segments: tuple
    stations: tuple = ()
    EI_profile: Optional[Callable] = None
    rho_profile: Optional[Callable] = None

    def __post_init__(self):
        segments = tuple(self.segments)
        if not segments or not all(isinstance(seg, Segment) for seg in segments):
            raise ParameterError("layout.segments", "must be a non-empty sequence of Segment")
        stations = tuple(sorted(self.stations, key=lambda st: st.s))
        L = sum(seg.length for seg in segments)
        for st in stations:
            if not isinstance(st, Station):
                raise ParameterError("layout.stations", f"must be Station objects, got {st!r}")
            if not 0.0 <= st.s <= L * (1 + 1e-12):
                raise ParameterError(st.names[0], f"must be within the link, 0 <= {st.names[0]} <= L = {L:g} m, "
                                                  f"got {st.s:g}")
        object.__setattr__(self, "segments", segments)
        object.__setattr__(self, "stations", stations)

    @property
    def L(self) -> float:
        """Length of the link [m]."""
        return math.fsum(seg.length for seg in self.segments)

    @property
    def boundaries(self) -> tuple:
        """Positions [m] where one segment ends and the next begins (interior only)."""
        out, s = [], 0.0
        for seg in self.segments[:-1]:
            s += seg.length
            out.append(s)
        return tuple(out)

    @property
    def has_profiles(self) -> bool:
        return self.EI_profile is not None or self.rho_profile is not None

    @property
    def is_plain(self) -> bool:
        """One uniform segment and no station with an effect: today's link."""
        return (len(self.segments) == 1 and not self.has_profiles
                and not any(st.mass > 0 or st.inertia > 0 or st.has_hinge or st.spring > 0 for st in self.stations))

    def segment_at(self, s: float, *, right: bool = True) -> Segment:
        """The segment holding ``s`` (at a boundary the outboard one, or the inboard one if not ``right``)."""
        edge = 0.0
        for i, seg in enumerate(self.segments):
            edge += seg.length
            if s < edge or (not right and s <= edge) or i == len(self.segments) - 1:
                return seg
        return self.segments[-1]


#: the names a flat view's station is refused by (:class:`Station`'s ``names``), by kind
_FLAT_NAMES = {"hinge": ("s_k", "m_s", "J_s", "k_s"), "point_mass": ("s_m", "m_s", "J_s", "k_s")}


def layout_of(rig: Rig, *, segments=None, EI_profile=None, rho_profile=None) -> LinkLayout:
    """The layout of ``rig``: its uniform link (or ``segments``, which must span ``rig.L``)
    and its located effects as stations: the rig's one store of them, :attr:`solver.parameters.Rig.located` (the
    flat view's hinge ``k_s`` at ``s_k``, then its point mass ``m_s, J_s`` at ``s_m``, then ``rig.stations`` in
    their order), each kind's :meth:`solver.stations.StationKind.junction`; a station without an effect is left
    out. The one bridge from a rig to its stations.

    ``segments`` (a sequence of :class:`Segment`) and the profiles let a caller add a band of
    changed EI or rho, or a taper, to the rig's own effects (the FE model's synthetic data). The rig's
    bands (:class:`solver.stations.Band`) cut the segments at their ends and scale EI and rho inside.
    """
    if segments is None:
        segments = (Segment(rig.L, rig.EI, rig.rho),)
    else:
        segments = tuple(segments)
        total = math.fsum(seg.length for seg in segments)
        if abs(total - rig.L) > 1e-12 * rig.L:
            raise ParameterError("layout.segments", f"must span the link, L = {rig.L:g} m; they span {total:g} m")
    for st in rig.stations:
        band = st.band()
        if band is not None and st.acts:
            segments = _with_band(segments, *band)
    stations = []
    flat = len(rig.flat_stations)
    for i, st in enumerate(rig.located):
        if st.acts:                 # the flat view's stations are named by their flat names, the others stations[i]
            where = f"stations[{i - flat + 1}]"
            names = _FLAT_NAMES[st.kind] if i < flat else (f"{where}.s",) + (where,) * 4
            stations.append(Station(st.s, **st.junction(), names=names))
    return LinkLayout(segments=segments, stations=tuple(stations), EI_profile=EI_profile, rho_profile=rho_profile)


def _with_band(segments: tuple, start: float, end: float, EI_factor: float, rho_factor: float) -> tuple:
    """``segments`` cut at ``start`` and ``end`` [m] (cuts closer than 1e-12 of the link to an edge are not
    made), EI and rho multiplied by the factors between them."""
    L = math.fsum(seg.length for seg in segments)
    out, a = [], 0.0
    for seg in segments:
        b = a + seg.length
        cuts = [a] + [x for x in (start, end) if a + 1e-12 * L < x < b - 1e-12 * L] + [b]
        for x0, x1 in zip(cuts[:-1], cuts[1:]):
            inside = start - 1e-12 * L <= 0.5 * (x0 + x1) <= end + 1e-12 * L
            out.append(Segment(x1 - x0, seg.EI * EI_factor, seg.rho * rho_factor) if inside else
                       Segment(x1 - x0, seg.EI, seg.rho))
        a = b
    return tuple(out)


def check_layout_matches(rig: Rig, layout: LinkLayout):
    """A layout given beside a rig must have the rig's length and hold the rig's own located
    effects (``layout_of(rig, segments=...)`` does): they are never silently dropped."""
    if abs(layout.L - rig.L) > 1e-12 * rig.L:
        raise ParameterError("layout", f"spans {layout.L:g} m but the rig's link is L = {rig.L:g} m")
    if rig.has_located_effects:
        have = [(st.s, st.mass, st.inertia, st.hinge, st.spring) for st in layout.stations]
        for st in layout_of(rig).stations:
            if (st.s, st.mass, st.inertia, st.hinge, st.spring) not in have:
                raise ParameterError("layout", f"the rig's located effects ({', '.join(FLAT_VIEW)}, stations) are "
                                               "not in the layout: build it with layout_of(rig, segments=...)")
