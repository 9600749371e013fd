r"""The kinds of station a link can carry, each defined once (issue 22, item 3).

A **station** is a located effect at ``s`` [m] from the hub. Each kind is one class here holding all that is
particular to it:

* its fields, with units, meanings, rules and slider ranges (:class:`FieldRule`, ``FIELDS``): the rules are
  data, checked by :class:`solver.parameters.Rig` (the one place a rig is validated) and meant to be folded into
  the one table of parameter rules;
* its **junction**, :meth:`StationKind.junction`: the terms it adds to the generic junction of
  :class:`solver.link_layout.Station` (a point mass ``mass`` and rotary ``inertia``, a rotational ``hinge``, a
  transverse ``spring`` to ground). The exact solver (:mod:`solver.segmented`, the junction condition) and the
  FE model (:mod:`solver.fem`, the element at a node) treat every term of that junction, so a kind is written
  against it, never against the solvers;
* its effect-library entry (:class:`LibraryEntry`, ``LIBRARY``): the calibration's amplitude, range and how a
  fitted value goes into a rig (:mod:`solver.calibration.effects` builds the located effects from it).

Kinds register themselves in :data:`STATION_KINDS` by their ``kind`` name (the TOML and JSON form
``{kind = "point_mass", s = 0.15, m = 0.008}``, docs/conventions.md "Stations"). A new kind is one class here
(plus its test and its documentation); nothing else changes.

A rig holds its stations once, in ``Rig.located``: the rig's flat fields ``m_s, J_s, s_m`` and ``k_s, s_k`` (the
REST and TOML forms that exist) are a view of its *first* point mass and *first* hinge there (:data:`FLAT_VIEW`),
``Rig.stations`` a view of the further stations of any kind, and :func:`solver.link_layout.layout_of` is the one
bridge from a rig to all of them.

This module needs nothing of the rig (only the error type), so the rig can import it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Callable, ClassVar

from .errors import ParameterError

__all__ = ["FieldRule", "LibraryEntry", "StationKind", "PointMass", "Hinge", "GroundSpring", "Band", "STATION_KINDS",
           "FLAT_VIEW",
           "register", "station_from_dict", "stations_from_list", "slider_descriptions"]


@dataclass(frozen=True)
class FieldRule:
    """One field of a station kind: ``name`` (the TOML/JSON key), ``unit``, ``meaning`` and its rule.

    ``number`` holds the keywords of :func:`solver.parameters.check_number` (``positive``, ``nonnegative``,
    ``allow_inf``); ``within_link``: 0 <= value <= L; ``rigid_body_floor``: the value must be at least
    :data:`solver.parameters.HUB_STIFFNESS_MIN` EI/L (a hinge softer than that is free). ``slider`` is ``(lo, hi)`` in units of the field's scale
    ``slider_scale`` (``"L"`` [m], ``"rho L"`` [kg], ``"EI/L"`` [N m/rad], ``"EI/L^3"`` [N/m], ``"rho L^3"``
    [kg m^2]) for the explorer, ``log`` when the slider is logarithmic. ``request_range`` ``(lo, hi)`` is the closed
    range one API request may give (as :class:`solver.parameter_table.ParameterRule`'s: wider than any rig, it keeps
    absurd magnitudes out of the solver); the flat view's parameters take theirs from here."""

    name: str
    unit: str
    meaning: str
    number: dict
    default: float | None = None
    within_link: bool = False
    rigid_body_floor: bool = False
    slider: tuple | None = None
    slider_scale: str = ""
    log: bool = False
    request_range: tuple | None = None


@dataclass(frozen=True)
class LibraryEntry:
    """A kind's entry in the calibration's effect library (:mod:`solver.calibration.effects`): the effect
    ``name``, the kind's ``field`` that is fitted (positive, in log space), the names of the fitted
    ``amplitude`` and ``station`` parameters, the ``physics`` sentence and the amplitude's range
    ``lo(rigs), hi(rigs)`` over the records' rigs. ``apply(rig, amplitude, s)`` (the rig with the effect) is
    needed only by a kind with a flat view (the first point mass and hinge are written into ``m_s, s_m``,
    ``k_s, s_k``); by default the station is added to ``rig.stations``. ``auto``: part of ``--effects auto``
    (a kind added later joins it when the golden answers are regenerated; until then it is chosen by name).
    ``absent_at_root``: the kind does nothing at ``s = 0`` (it acts on the deflection, which the hub holds at
    zero: a point mass without rotary inertia, a spring to ground), so there its amplitude is not determined by
    any data; a fit that ends there is reported with the amplitude at its lower bound, the kind absent
    (:func:`solver.calibration.fit.absent_at_root`), and the scan starts past the hub."""

    name: str
    field: str
    amplitude: str
    station: str
    physics: str
    lo: Callable
    hi: Callable
    apply: Callable | None = None
    auto: bool = True
    absent_at_root: bool = False


#: the registered kinds by name, in the order they were defined
STATION_KINDS: dict[str, type[StationKind]] = {}


def register(cls):
    """Class decorator: the kind ``cls`` known by its ``kind`` name (TOML, JSON)."""
    STATION_KINDS[cls.kind] = cls
    return cls


@dataclass(frozen=True)
class StationKind:
    """A located effect at ``s`` [m] from the hub (a subclass per kind, module docstring)."""

    kind: ClassVar[str] = ""
    FIELDS: ClassVar[tuple] = ()
    LIBRARY: ClassVar[LibraryEntry | None] = None

    s: float

    def junction(self) -> dict:
        """The terms this station adds to the generic junction: any of ``mass`` [kg], ``inertia`` [kg m^2],
        ``hinge`` [N m/rad] (inf: none), ``spring`` [N/m] (:class:`solver.link_layout.Station`)."""
        raise NotImplementedError

    def band(self) -> tuple | None:
        """A stretch ``(start, end, EI_factor, rho_factor)`` [m, m, 1, 1] of the link this station changes
        (:func:`solver.link_layout.layout_of` cuts the segments there), or None (a point station)."""
        return None

    @property
    def extent(self) -> float:
        """The farthest point from the hub the station reaches [m] (its ``s``, or a band's end)."""
        b = self.band()
        return self.s if b is None else b[1]

    @property
    def acts(self) -> bool:
        """False when the station changes nothing (every term at its neutral value)."""
        b = self.band()
        if b is not None:
            return b[1] > b[0] and (b[2] != 1.0 or b[3] != 1.0)
        j = self.junction()
        return any(j.get(n, 0.0) > 0 for n in ("mass", "inertia", "spring")) or not math.isinf(j.get("hinge", math.inf))

    def to_dict(self) -> dict:
        """The JSON/TOML form: ``kind`` and every field (``inf`` as None)."""
        out: dict = {"kind": self.kind}
        for f in fields(self):
            v = getattr(self, f.name)
            out[f.name] = None if isinstance(v, float) and math.isinf(v) else v
        return out

    @classmethod
    def rule(cls, name: str) -> FieldRule:
        for r in cls.FIELDS:
            if r.name == name:
                return r
        raise KeyError(name)


_S_RULE = FieldRule("s", "m", "station from the hub", {}, within_link=True, slider=(0.0, 1.0), slider_scale="L",
                    request_range=(0.0, 100.0))


@register
@dataclass(frozen=True)
class PointMass(StationKind):
    """A point mass ``m`` [kg] with rotary inertia ``J`` [kg m^2] about its own centre at ``s`` (a sensor, a
    clamp, a cable tie). Junction (the signs of :mod:`solver.link_layout`, transverse force ``Q = EI Psi''' + P Psi'``):
    ``Q(s+) - Q(s-) = m w^2 Psi(s)``, ``M(s+) - M(s-) = -J w^2 Psi'(s+)``."""

    kind: ClassVar[str] = "point_mass"
    FIELDS: ClassVar[tuple] = (
        _S_RULE,
        FieldRule("m", "kg", "point mass", {"nonnegative": True}, default=0.0, slider=(0.0, 0.5),
                  slider_scale="rho L", request_range=(0.0, 1e4)),
        FieldRule("J", "kg m^2", "its rotary inertia about its own centre", {"nonnegative": True}, default=0.0,
                  slider=(0.0, 0.01), slider_scale="rho L^3", request_range=(0.0, 1e4)),
    )
    LIBRARY: ClassVar[LibraryEntry | None] = LibraryEntry(
        "point_mass", "m", "m_s", "s_m",
        "a point mass m_s at the station s_m from the hub (a sensor, a clamp, a fitting): it lowers most the modes "
        "that move much at s_m and leaves alone a mode with its node there",
        lambda rigs: 1e-4 * min(r.rho * r.L for r in rigs), lambda rigs: 2.0 * min(r.rho * r.L for r in rigs),
        lambda rig, amplitude, s: rig.replace(m_s=amplitude, s_m=min(s, rig.L)), absent_at_root=True)

    m: float = 0.0
    J: float = 0.0

    def junction(self) -> dict:
        return {"mass": self.m, "inertia": self.J}


@register
@dataclass(frozen=True)
class Hinge(StationKind):
    """A rotational hinge of stiffness ``k`` [N m/rad] at ``s`` (a crack, a loose joint; ``inf``: intact).
    Junction: ``Psi'(s+) - Psi'(s-) = M(s-)/k``; at ``s = 0`` it is in series with ``k_hub``."""

    kind: ClassVar[str] = "hinge"
    FIELDS: ClassVar[tuple] = (
        _S_RULE,
        FieldRule("k", "N m/rad", "rotational hinge stiffness (inf: intact)", {"positive": True, "allow_inf": True},
                  default=math.inf, rigid_body_floor=True, slider=(0.1, 1e4), slider_scale="EI/L", log=True,
                  request_range=(1e-6, 1e12)),
    )
    LIBRARY: ClassVar[LibraryEntry | None] = LibraryEntry(
        "hinge", "k", "k_s", "s_k",
        "a rotational hinge of stiffness k_s at the station s_k (a crack, a loose joint; at s_k = 0 it is the "
        "hub's compliance): it lowers most the modes that bend much at s_k",
        lambda rigs: 0.05 * min(r.EI / r.L for r in rigs), lambda rigs: 1e4 * max(r.EI / r.L for r in rigs),
        lambda rig, amplitude, s: rig.replace(k_s=amplitude, s_k=min(s, rig.L)))

    k: float = math.inf

    def junction(self) -> dict:
        return {"hinge": self.k}


@register
@dataclass(frozen=True)
class GroundSpring(StationKind):
    """A transverse spring ``k_g`` [N/m] from the link at ``s`` to the ground (a guide, a soft support, a tie
    to the frame). Junction: the point mass's with ``m w^2 -> -k_g``, ``Q(s+) - Q(s-) = -k_g Psi(s)`` in the
    signs of :mod:`solver.link_layout` (``Q = EI Psi''' + P Psi'``; with the shear of the opposite sign it
    reads ``+k_g Psi``); the FE model adds ``k_g`` on the station node's deflection."""

    kind: ClassVar[str] = "ground_spring"
    FIELDS: ClassVar[tuple] = (
        _S_RULE,
        FieldRule("k_g", "N/m", "transverse spring to ground", {"nonnegative": True}, default=0.0,
                  slider=(0.0, 200.0), slider_scale="EI/L^3", request_range=(0.0, 1e10)),
    )
    LIBRARY: ClassVar[LibraryEntry | None] = LibraryEntry(
        "ground_spring", "k_g", "k_g", "s_g",
        "a transverse spring k_g from the station s_g to the ground (a guide, a soft support): it raises most the "
        "modes that move much at s_g, the fundamental of a link without cables most",
        lambda rigs: 0.1 * min(r.EI / r.L**3 for r in rigs), lambda rigs: 1e3 * max(r.EI / r.L**3 for r in rigs),
        auto=False, absent_at_root=True)

    k_g: float = 0.0

    def junction(self) -> dict:
        return {"spring": self.k_g}


@register
@dataclass(frozen=True)
class Band(StationKind):
    """A band of the link from ``s`` to ``s + length`` [m] whose bending stiffness and mass per length are
    ``EI_factor`` and ``rho_factor`` times the link's there (a sleeve, a clamp's stiffening, a weakened
    stretch). No junction terms: its ends are segment boundaries (deflection, slope, moment and force
    continuous); the exact solver and the FE model take the segments (:func:`solver.link_layout.layout_of`).
    Bands that overlap multiply. No library entry: a band stays outside the calibration's library (the weak
    band of :mod:`solver.synthetic` is its test of "not explained")."""

    kind: ClassVar[str] = "band"
    FIELDS: ClassVar[tuple] = (
        _S_RULE,
        FieldRule("length", "m", "length of the band (s + length <= L)", {"nonnegative": True}, default=0.0,
                  slider=(0.0, 1.0), slider_scale="L", request_range=(0.0, 100.0)),
        FieldRule("EI_factor", "1", "its bending stiffness over the link's", {"positive": True}, default=1.0,
                  slider=(0.2, 5.0), log=True, request_range=(1e-6, 1e6)),
        FieldRule("rho_factor", "1", "its mass per length over the link's", {"positive": True}, default=1.0,
                  slider=(0.2, 5.0), log=True, request_range=(1e-6, 1e6)),
    )

    length: float = 0.0
    EI_factor: float = 1.0
    rho_factor: float = 1.0

    def junction(self) -> dict:
        return {}

    def band(self) -> tuple:
        return (self.s, self.s + self.length, self.EI_factor, self.rho_factor)


#: the rig's flat fields as a view of its first station of a kind: flat name -> (kind, field)
FLAT_VIEW: dict[str, tuple] = {"m_s": (PointMass, "m"), "J_s": (PointMass, "J"), "s_m": (PointMass, "s"),
                               "k_s": (Hinge, "k"), "s_k": (Hinge, "s")}


def station_from_dict(values, where: str = "stations") -> StationKind:
    """A station from its TOML/JSON form ``{kind = ..., s = ..., <fields>}`` (``None`` or ``"inf"`` for an
    infinite field); unknown kinds and keys are ParameterErrors naming ``where``. The numbers are checked
    when the station joins a rig."""
    if isinstance(values, StationKind):
        return values
    if not isinstance(values, dict):
        raise ParameterError(where, f"must be a table {{kind = ..., s = ...}}, got {values!r}")
    kind = values.get("kind")
    if not isinstance(kind, str) or kind not in STATION_KINDS:
        raise ParameterError(f"{where}.kind", f"unknown station kind {kind!r} (known: {', '.join(STATION_KINDS)})")
    cls = STATION_KINDS[kind]
    known = [r.name for r in cls.FIELDS]
    args = {}
    for key, v in values.items():
        if key == "kind":
            continue
        if not isinstance(key, str) or key not in known:
            raise ParameterError(f"{where}.{key}", f"unknown field of a {kind} (known: {', '.join(known)})")
        if v is None or (isinstance(v, str) and v.lower() == "inf"):
            v = math.inf
        args[key] = v
    if "s" not in args:
        raise ParameterError(f"{where}.s", "missing: the station from the hub [m]")
    return cls(**args)


def stations_from_list(items, where: str = "stations") -> tuple:
    """Stations from a list of TOML/JSON tables (:func:`station_from_dict`), named ``where[i]`` (from 1)."""
    if isinstance(items, StationKind) or not isinstance(items, (list, tuple)):
        raise ParameterError(where, "must be a list of station tables ([[rig.stations]] or stations = [...])")
    return tuple(station_from_dict(v, f"{where}[{i}]") for i, v in enumerate(items, start=1))


def slider_descriptions() -> list[dict]:
    """Per kind and field the explorer's slider: ``kind``, ``field``, ``unit``, ``meaning``, ``range``
    (``[lo, hi]`` in units of ``scale``), ``scale`` and ``log`` (module docstring, :class:`FieldRule`)."""
    return [{"kind": cls.kind, "field": r.name, "unit": r.unit, "meaning": r.meaning, "range": list(r.slider),
             "scale": r.slider_scale, "log": r.log}
            for cls in STATION_KINDS.values() for r in cls.FIELDS if r.slider is not None]
