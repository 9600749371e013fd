r"""The effect library: the terms the declared model may lack, their parameters, ranges and starts, and how each
changes a record's :class:`solver.parameters.Rig`.

Each effect of :data:`EFFECTS` changes every record's rig through a few
parameters shared by all records (one physical rig, one payload, one pair of
cables). Positive parameters are fitted in log space (``log_params``): the
internal coordinates ``x`` are their logarithms, ``to_phys`` gives the named
values. **Located effects** (``point_mass``: ``m_s`` at ``s_m``; ``hinge``:
``k_s`` at ``s_k``; one per station kind of :mod:`solver.stations`, from its
:class:`solver.stations.LibraryEntry`) have a station along the link
(``station``), scanned by :mod:`.located`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..buckling import buckling_pretension
from ..parameters import MATERIALS, ParameterError, material_scaled
from ..stations import STATION_KINDS

__all__ = ["Effect", "EFFECTS", "EFFECT_NAMES", "AUTO_EFFECTS", "SECOND_STATIONS", "ALL_EFFECTS", "parse_effects",
           "is_located"]


@dataclass(frozen=True)
class Effect:
    """A term the declared model lacks, with parameters shared by all records.

    ``to_phys(x, recs)`` maps internal coordinates (log of positive
    quantities) to named parameters; ``apply(rig, phys, rec)`` the rig with it.
    """

    name: str
    params: tuple
    physics: str
    applies: Callable
    bounds: Callable            # recs -> (lo, hi) arrays, internal
    grid: Callable              # recs -> list of internal start vectors
    to_phys: Callable           # (x, recs) -> dict
    from_phys: Callable         # (dict, recs) -> x
    apply: Callable             # (rig, phys, rec) -> rig
    log_params: tuple = ()      # names fitted in log space (for the uncertainty)
    station: str | None = None  # a located effect's station parameter [m]: scanned along the link
    absent_at_root: bool = False  # a located effect that does nothing at the hub (LibraryEntry.absent_at_root)


def _any_cables(recs):
    return any(r.rig.cables for r in recs)


def _log_effect(name, pname, physics, lo, hi, apply, applies=lambda recs: True, n_grid=9):
    """An effect of one positive parameter ``pname`` in ``[lo(recs), hi(recs)]``, fitted in log space from
    ``n_grid`` log-spaced starts inside the range."""
    return Effect(
        name=name, params=(pname,), physics=physics, applies=applies,
        bounds=lambda recs: (np.array([math.log(lo(recs))]), np.array([math.log(hi(recs))])),
        grid=lambda recs: [np.array([v]) for v in np.linspace(math.log(lo(recs)), math.log(hi(recs)), n_grid + 2)[1:-1]],
        to_phys=lambda x, recs: {pname: float(math.exp(x[0]))},
        from_phys=lambda d, recs: np.array([math.log(d[pname])]),
        apply=apply, log_params=(pname,))


def _t0_max(recs):
    """The largest pretension fitted [N]: just below the buckling pretension of the weakest cabled record."""
    return 0.995 * min(buckling_pretension(r.rig.replace(T0=0.0))[0] for r in recs if r.rig.cables)


def _density_applies(recs):
    mats = {r.material for r in recs}
    rhos = {round(r.rig.rho, 12) for r in recs}
    return None not in mats and len(mats) > 1 and len(rhos) == 1


def _density_apply(rig, phys, rec):
    return rig.replace(rho=material_scaled(rig.rho, MATERIALS["steel"].density, MATERIALS[rec.material].density))


def _link_length(recs):
    return min(r.rig.L for r in recs)


def _link_mass(recs):
    return min(r.rig.rho * r.rig.L for r in recs)


def _located_effect(kind, second: bool = False):
    """The located effect of a station kind (:class:`solver.stations.LibraryEntry`): its amplitude (fitted in log
    space) at its station [m]. ``second``: a further station of the kind (the effect ``<name>_2``, parameters
    ``<amplitude>2``, ``<station>2``), always added to the rig's ``stations``; it is only fitted in a pair with
    the first (:mod:`.pairs`, two stations)."""
    entry = kind.LIBRARY
    suffix = "2" if second else ""
    name = entry.name + ("_2" if second else "")
    amp, station = entry.amplitude + suffix, entry.station + suffix
    physics = entry.physics if not second else f"a second station of the kind: {entry.physics}"

    def lo(recs):
        return entry.lo([r.rig for r in recs])

    def hi(recs):
        return entry.hi([r.rig for r in recs])

    def apply(rig, ph, rec):
        if entry.apply is not None and not second:
            return entry.apply(rig, ph[amp], ph[station])
        added = kind(s=min(ph[station], rig.L), **{entry.field: ph[amp]})
        return rig.replace(stations=rig.stations + (added,))

    return Effect(
        name=name, params=(amp, station), physics=physics, applies=lambda recs: True,
        bounds=lambda recs: (np.array([math.log(lo(recs)), 0.0]), np.array([math.log(hi(recs)), _link_length(recs)])),
        grid=lambda recs: [np.array([a, f * _link_length(recs)])
                           for a in np.linspace(math.log(lo(recs)), math.log(hi(recs)), 5)[1:-1]
                           for f in (0.25, 0.5, 0.75, 1.0)],
        to_phys=lambda x, recs: {amp: float(math.exp(x[0])), station: float(x[1])},
        from_phys=lambda d, recs: np.array([math.log(d[amp]), d[station]]),
        apply=apply, log_params=(amp,), station=station, absent_at_root=entry.absent_at_root)


_LIBRARY = (
    _log_effect(
        "hub_compliance", "k_hub",
        "the link root turns on a torsional spring k_hub in the hub (clamp, set screw, shaft): every mode drops, "
        "the fundamental of a stiff link most",
        lambda recs: 0.05 * min(r.rig.EI / r.rig.L for r in recs),
        lambda recs: 1e4 * max(r.rig.EI / r.rig.L for r in recs),
        lambda rig, ph, rec: rig.replace(k_hub=ph["k_hub"]), n_grid=12),
    Effect(
        name="cable_pretension", params=("T0",),
        physics="both cables carry T0 at rest: both stay taut (the tip spring doubles and grows with T0) and their "
                "pull compresses the link (geometric softening); only records with cables change",
        applies=_any_cables,
        bounds=lambda recs: (np.array([1e-6]), np.array([_t0_max(recs)])),
        grid=lambda recs: [np.array([f * _t0_max(recs)]) for f in (0.02, 0.1, 0.25, 0.4, 0.55, 0.7, 0.85, 0.95)],
        to_phys=lambda x, recs: {"T0": float(x[0])},
        from_phys=lambda d, recs: np.array([d["T0"]]),
        apply=lambda rig, ph, rec: rig.replace(T0=ph["T0"]) if rig.cables else rig),
    Effect(
        name="payload_offset", params=("e",),
        physics="the payload's centre of mass sits a distance e beyond the tip along the tip tangent: its "
                "rotary inertia about the tip grows by mp e^2 and couples tip rotation to translation",
        applies=lambda recs: any(r.rig.mp > 0 for r in recs),
        bounds=lambda recs: (np.array([-0.15 * min(r.rig.L for r in recs)]),
                             np.array([0.5 * min(r.rig.L for r in recs)])),
        grid=lambda recs: [np.array([v * min(r.rig.L for r in recs)])
                           for v in (-0.12, -0.08, -0.04, -0.01, 0.01, 0.04, 0.08, 0.15, 0.3, 0.45)],
        to_phys=lambda x, recs: {"e": float(x[0])},
        from_phys=lambda d, recs: np.array([d["e"]]),
        apply=lambda rig, ph, rec: rig.replace(e=ph["e"])),
    _log_effect(
        "payload_inertia", "Jp",
        "the payload's moment of inertia is not the declared one (the same payload on every record): the "
        "fundamental depends on Gamma_p = Jp/(rho L^3) most",
        lambda recs: 1e-4 * max(max(r.rig.Jp for r in recs), max(r.rig.mp * r.rig.L**2 for r in recs) * 1e-2, 1e-9),
        lambda recs: 10.0 * max(max(r.rig.Jp for r in recs), 1e-6) + 1e-6,
        lambda rig, ph, rec: rig.replace(Jp=ph["Jp"]), n_grid=12),
    _log_effect(
        "cable_stiffness", "k",
        "the cables' axial stiffness is not the declared one (the same cables on every record): only records "
        "with cables change, mostly their second mode",
        lambda recs: 1e-3 * max(r.rig.k for r in recs) + 1e-3,
        lambda recs: 100.0 * max(r.rig.k for r in recs) + 1.0,
        lambda rig, ph, rec: rig.replace(k=ph["k"]), applies=_any_cables, n_grid=10),
    _log_effect(
        "link_stiffness", "EI_factor",
        "every link's bending stiffness is EI_factor times the declared one (modulus or thickness): frequencies "
        "of bending-dominated modes scale with sqrt(EI)",
        lambda recs: 0.2, lambda recs: 5.0,
        lambda rig, ph, rec: rig.replace(EI=rig.EI * ph["EI_factor"]), n_grid=8),
    _log_effect(
        "link_density", "rho_factor",
        "every link's mass per length is rho_factor times the declared one",
        lambda recs: 0.2, lambda recs: 5.0,
        lambda rig, ph, rec: rig.replace(rho=rig.rho * ph["rho_factor"]), n_grid=8),
    Effect(
        name="material_density", params=(),
        physics="the declared rho is the same for every material (the paper's choice); a link of the same section "
                "made of copper or aluminium has its own density (steel 7850, copper 8960, aluminium 2700 kg/m^3)",
        applies=_density_applies,
        bounds=lambda recs: (np.zeros(0), np.zeros(0)), grid=lambda recs: [np.zeros(0)],
        to_phys=lambda x, recs: {}, from_phys=lambda d, recs: np.zeros(0),
        apply=_density_apply),
    # the located effects: one per station kind of solver.stations, from its library entry
    *(_located_effect(kind) for kind in STATION_KINDS.values() if kind.LIBRARY is not None),
)

#: the library by name, in the order candidates are fitted
EFFECTS: dict[str, Effect] = {e.name: e for e in _LIBRARY}
EFFECT_NAMES = tuple(EFFECTS)
#: a second station of each located kind, by effect name (``point_mass`` -> ``point_mass_2``): fitted only in a
#: pair with the first (two point masses), never alone nor named in ``--effects``
SECOND_STATIONS: dict[str, Effect] = {kind.LIBRARY.name: _located_effect(kind, second=True)
                                      for kind in STATION_KINDS.values() if kind.LIBRARY is not None}
#: every effect by name, the second stations' too (what a fitted candidate's name is made of)
ALL_EFFECTS: dict[str, Effect] = {**EFFECTS, **{e.name: e for e in SECOND_STATIONS.values()}}
#: the effects of ``--effects auto``: every one but the located effects of kinds whose entry is not ``auto``
AUTO_EFFECTS = tuple(nm for nm in EFFECT_NAMES
                     if all(k.LIBRARY is None or k.LIBRARY.name != nm or k.LIBRARY.auto for k in STATION_KINDS.values()))


def parse_effects(effects) -> list[str]:
    """The effect names of ``--effects``: ``auto`` (or None) the library's :data:`AUTO_EFFECTS`, ``none``
    nothing, else the names given; an unknown name is a ParameterError naming ``--effects``."""
    if effects in (None, "auto"):
        return list(AUTO_EFFECTS)
    if effects == "none" or effects == ["none"]:
        return []
    names = [effects] if isinstance(effects, str) else list(effects)
    for nm in names:
        if nm not in EFFECTS:
            raise ParameterError("--effects", f"unknown effect {nm!r} (known: auto, {', '.join(EFFECT_NAMES)})")
    return names


def is_located(effect) -> bool:
    """An effect with a station, or a pair (:class:`.pairs.Combined`) holding one."""
    return bool(getattr(effect, "station", None)) or any(getattr(e, "station", None)
                                                          for e in getattr(effect, "effects", ()))
