"""The rig: parameters of the link, payload, cables and effects (CONVENTIONS.md).

Every quantity is SI. :class:`Rig` is frozen and validated on construction,
so any function that receives one can trust it. The cable linearisation
(Eq. 6 and its pretensioned form) has its one owner here:
:func:`tip_spring_and_axial_load`.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np
from dataclasses import dataclass

from .errors import ParameterError, check_known
from .parameter_table import PARAMETERS, RULES, ParameterRule
from .flat_view import FLAT_DEFAULTS, VIEW_INDEX, flat_part, flat_view
from .stations import FLAT_VIEW, StationKind, station_from_dict

__all__ = [
    "Rig", "ParameterError", "MATERIALS", "Material", "PARAMETER_NAMES", "OVERRIDE_NAMES",
    "PAPER_RIG", "with_material", "material_scaled", "rectangular_section", "circular_section",
    "nondimensional", "paper_cable_spring", "tip_spring_and_axial_load",
    "rig_tip_spring_and_axial_load", "check_number", "check_rule", "PARAMETERS", "RULES", "paper_EI", "paper_modulus",
    "paper_material", "cable_taut", "inert_cables_hint", "mass_group", "inertia_group", "stiffness_group", "hub_group",
    "axial_group", "taut_cables_spring", "cables_taut_count", "physical_of_group", "GROUP_PARAMETER",
]


@dataclass(frozen=True)
class Material:
    """Young's modulus E [Pa] and density [kg/m^3] (Table 3 and CONVENTIONS.md)."""

    name: str
    E: float
    density: float


MATERIALS: dict[str, Material] = {
    "steel": Material("steel", 207e9, 7850.0),
    "copper": Material("copper", 110e9, 8960.0),
    "aluminium": Material("aluminium", 69e9, 2700.0),
}
#: Table 1's bending stiffness belongs to steel; the paper scales it by E/E_steel.
PAPER_EI_STEEL = 0.1775
#: a rig "follows the paper's scaling" for a material when its EI is that material's to this relative error
PAPER_EI_RTOL = 1e-6


def material_scaled(value, old, new):
    """The same section made of another material: ``value x new/old``, a bending stiffness EI [N m^2] scaled by
    the moduli E (``old``, ``new`` [Pa]) or a mass per length rho [kg/m] by the densities [kg/m^3]. The one place
    this scaling is written (:func:`paper_EI`, the explorer's material choice, the calibration's density effect)."""
    return value * new / old


def paper_EI(E: float, steel_EI: float = PAPER_EI_STEEL) -> float:
    """The paper's EI scaling (Tables 2 and 4): a steel section of bending stiffness ``steel_EI``
    [N m^2] (Table 1's by default) made of a material of Young's modulus ``E`` [Pa], rho kept:
    ``EI = steel_EI x E/E_steel`` [N m^2] (:func:`material_scaled`)."""
    return material_scaled(steel_EI, MATERIALS["steel"].E, E)


def paper_modulus(EI: float) -> float:
    """The inverse of :func:`paper_EI`: the modulus E [Pa] that ``EI`` [N m^2] implies under the scaling."""
    return EI / PAPER_EI_STEEL * MATERIALS["steel"].E


def paper_material(EI: float) -> str | None:
    """The material whose :func:`paper_EI` is ``EI`` (to :data:`PAPER_EI_RTOL`), None if none is."""
    for name, m in MATERIALS.items():
        if abs(EI / paper_EI(m.E) - 1.0) < PAPER_EI_RTOL:
            return name
    return None


def check_number(name, value, *, positive=False, nonnegative=False, allow_inf=False) -> float:
    """``value`` as a float, or a ParameterError naming ``name`` (not a number, NaN, infinite, sign)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParameterError(name, f"must be a number, got {value!r}")
    try:
        value = float(value)
    except OverflowError:                   # an int beyond every float (a JSON 1e400 written as digits)
        raise ParameterError(name, "must be finite, got an integer beyond every float") from None
    if math.isnan(value):
        raise ParameterError(name, "is NaN")
    if math.isinf(value) and not (allow_inf and value > 0):
        raise ParameterError(name, f"must be finite, got {value}")
    if positive and not value > 0:
        raise ParameterError(name, f"must be > 0, got {value:g}")
    if nonnegative and not value >= 0:
        raise ParameterError(name, f"must be >= 0, got {value:g}")
    return value


def check_rule(rule: ParameterRule, value):
    """``value`` checked against its rule of :data:`solver.parameter_table.PARAMETERS` (a float, or the bool of
    a switch), or a ParameterError naming the parameter. The station's ``<= L`` is the rig's (it needs L)."""
    if rule.kind is bool:
        if not isinstance(value, bool):
            raise ParameterError(rule.name, f"must be true or false, got {value!r}")
        return value
    if not rule.is_number:          # a structured field (a list of stations) is checked by its own type
        return value
    value = check_number(rule.name, value, allow_inf=rule.infinite is not None)
    if rule.lower is not None and not (value > rule.lower if rule.lower_open else value >= rule.lower):
        raise ParameterError(rule.name, f"must be {'>' if rule.lower_open else '>='} {rule.lower:g}, got {value:g}")
    return value


# Eq. 39's groups (one place each; Rig checks them, the frequency equation and the sweep use them)
def mass_group(m, rho, L):
    """Eq. 39's ``Mp = m/(rho L)``: a mass [kg] against the link's (floats or arrays)."""
    return m / (rho * L)


def inertia_group(J, rho, L):
    """Eq. 39's ``Gamma_p = J/(rho L^3)``: a rotary inertia [kg m^2] against the link's (floats or arrays)."""
    return J / (rho * L**3)


def stiffness_group(k, L, EI):
    """Eq. 39's ``K = k L^3/EI``: a transverse spring [N/m] against the link's bending stiffness (floats or
    arrays; also the cables' linearised tip spring, ``Kt`` of the frequency equation)."""
    return k * L**3 / EI


def hub_group(k_rot, L, EI):
    """``kh = k_rot L/EI``: a rotational spring [N m/rad] (the hub's ``k_hub``, a hinge's ``k_s``) against the
    link's bending stiffness (floats or arrays; ``inf`` stays ``inf``, the clamped root or the intact link)."""
    return k_rot * L / EI


def axial_group(P, L, EI):
    """``p = P L^2/EI``: the link's compression [N] against its bending stiffness (floats or arrays)."""
    return P * L**2 / EI


#: the scalar parameters (every parameter but the list of ``stations``), in the table's order
PARAMETER_NAMES: tuple[str, ...] = tuple(r.name for r in PARAMETERS)

#: the names a front end's overrides take (``--set``, the API's ``params``): the parameters, ``material`` (EI scaled
#: first, :func:`with_material`) and ``stations`` (the further located effects, a list of tables)
OVERRIDE_NAMES: tuple[str, ...] = PARAMETER_NAMES + ("material", "stations")

#: the stations among the parameters (``0 <= s <= L``): all of the flat view
_WITHIN_LINK = tuple(r.name for r in PARAMETERS if r.within_link)


@dataclass(frozen=True, init=False)
class Rig:
    """A single-link flexible manipulator with two cables (Fig. 3).

    Parameters
    ----------
    EI : float
        Bending stiffness of the link [N m^2], > 0.
    rho : float
        Mass per unit length [kg/m], > 0.
    L : float
        Link length [m], > 0.
    mp, Jp : float
        Payload mass [kg] and moment of inertia about its own centre [kg m^2], >= 0.
    D : float
        Half-length of the rigid hub bar [m]; cable anchors at (0, +-D), >= 0.
    k : float
        Axial stiffness of each cable [N/m], >= 0.
    Jm : float
        Motor inertia [kg m^2] (torque-driven time simulation only), >= 0.
    cables : bool
        Cables attached.
    k_hub : float
        Hub torsional stiffness [N m/rad] (effect ``hub_compliance``); ``inf``
        is the paper's clamped root.
    T0 : float
        Cable pretension [N] (effect ``cable_pretension``); 0 is the paper's model.
    e : float
        Payload centre offset beyond the tip along the tip tangent [m]
        (effect ``payload_offset``).
    m_s, J_s : float
        Point mass on the link [kg] and its rotary inertia about its own
        centre [kg m^2] (effect ``point_mass``), >= 0.
    s_m : float
        Station of the point mass from the hub [m], 0 <= s_m <= L.
    k_s : float
        Rotational hinge in the link [N m/rad] (effect ``hinge``: a crack, a
        loose joint), > 0; ``inf`` is the intact link. A hinge at s_k = 0 is
        ``hub_compliance`` in series with ``k_hub``.
    s_k : float
        Station of the hinge from the hub [m], 0 <= s_k <= L. When
        ``s_k == s_m`` the hinge is on the hub side of the point mass.
    stations : tuple
        Further located effects of any kind (:mod:`solver.stations`: point masses, hinges, ...), after the
        point mass and the hinge that the flat names above describe; a list of tables ``{kind = ..., s = ...}``
        is read too.

    **One store of the located effects** (issue 22, docs/conventions.md "Stations"): the rig holds them once,
    in :attr:`located`, a tuple of :class:`solver.stations.StationKind`: the flat view's hinge and point mass
    first (those that ``m_s, J_s, s_m`` and ``k_s, s_k`` describe; absent while their values are the
    defaults), then the further ``stations``. ``m_s ... s_k`` and ``stations`` are views of it: reading
    ``rig.m_s`` reads the flat point mass, giving ``m_s`` (here, in :meth:`replace`, :meth:`from_dict`) writes
    it, ``rig.stations`` is the rest. Given both, the flat names are the *first* point mass (and hinge) and
    the listed ones come after it, as every form before the store did.

    The physics of a station and the solver of a link with located effects
    are in :mod:`solver.link_layout` and :mod:`solver.segmented`. Each field's unit, domain and default are
    written once, in :data:`solver.parameter_table.PARAMETERS` (docs/conventions.md's table is generated
    from it); :func:`check_rule` applies them.
    """

    # the defaults are Table 1's, from the one table of rules (solver.parameter_table)
    EI: float = RULES["EI"].default
    rho: float = RULES["rho"].default
    L: float = RULES["L"].default
    mp: float = RULES["mp"].default
    Jp: float = RULES["Jp"].default
    D: float = RULES["D"].default
    k: float = RULES["k"].default
    Jm: float = RULES["Jm"].default
    cables: bool = RULES["cables"].default
    k_hub: float = RULES["k_hub"].default
    T0: float = RULES["T0"].default
    e: float = RULES["e"].default
    #: every located effect, once: the flat view's stations (of the kinds ``_flat`` names), then the further ones
    located: tuple = ()
    #: the kinds of the flat view's stations at the head of ``located`` ("hinge", "point_mass"), in that order
    _flat: tuple = dataclasses.field(default=(), repr=False)

    m_s = flat_view("m_s")
    J_s = flat_view("J_s")
    s_m = flat_view("s_m")
    k_s = flat_view("k_s")
    s_k = flat_view("s_k")

    def __init__(self, EI=RULES["EI"].default, rho=RULES["rho"].default, L=RULES["L"].default,
                 mp=RULES["mp"].default, Jp=RULES["Jp"].default, D=RULES["D"].default, k=RULES["k"].default,
                 Jm=RULES["Jm"].default, cables=RULES["cables"].default, k_hub=RULES["k_hub"].default,
                 T0=RULES["T0"].default, e=RULES["e"].default, m_s=FLAT_DEFAULTS["m_s"], J_s=FLAT_DEFAULTS["J_s"],
                 s_m=FLAT_DEFAULTS["s_m"], k_s=FLAT_DEFAULTS["k_s"], s_k=FLAT_DEFAULTS["s_k"], stations=()):
        self.__dict__.update(EI=EI, rho=rho, L=L, mp=mp, Jp=Jp, D=D, k=k, Jm=Jm, cables=cables, k_hub=k_hub, T0=T0,
                             e=e, located=(), _flat=())
        self._check(PARAMETER_NAMES, dict(m_s=m_s, J_s=J_s, s_m=s_m, k_s=k_s, s_k=s_k), stations)

    def _flat_values(self) -> dict:
        """Every flat name's value (the view, read at once)."""
        out = dict(FLAT_DEFAULTS)
        for name, (i, field) in VIEW_INDEX[self._flat].items():
            out[name] = self.located[i].__dict__[field]
        return out

    @property
    def flat_stations(self) -> tuple:
        """The flat view's stations: :attr:`located`'s head that ``k_s, s_k`` and ``m_s, J_s, s_m`` describe."""
        return self.located[:len(self._flat)]

    @property
    def stations(self) -> tuple:
        """The further located effects: :attr:`located` after the flat view's stations."""
        return self.located[len(self._flat):]

    def _check(self, names, flat: dict | None, stations):
        """Check the parameters ``names`` (each by its rule, in the table's order; the flat names' values are
        in ``flat``, every flat name, or None when none changed), write the flat view's stations, check every
        relation between fields (the scaled groups, the stations within L, the hinge and hub floors), then, unless
        ``stations`` is None, the further stations (which depend on L and EI only). A fresh rig checks
        everything; :meth:`replace` only what changed, the rest having passed when the rig it comes from was made."""
        d = self.__dict__
        for name in names:
            if name in FLAT_VIEW:
                flat[name] = check_rule(RULES[name], flat[name])      # type: ignore[index]
            else:
                d[name] = check_rule(RULES[name], d[name])
        if flat is not None:
            part, kinds = flat_part(flat)
            d["located"], d["_flat"] = part + self.located[len(self._flat):], kinds
        self._check_relations(flat if flat is not None else self._flat_values())
        if stations is not None:             # checked last, by its kinds
            d["located"] = self.located[:len(self._flat)] + self._checked_stations(stations)

    def _check_relations(self, flat: dict):
        """The checks that involve more than one field (``flat``: the flat names' values), or a ParameterError
        naming the field."""
        scaled = {
            "L": lambda: self.EI / (self.rho * self.L**4), "mp": lambda: mass_group(self.mp, self.rho, self.L),
            "Jp": lambda: inertia_group(self.Jp, self.rho, self.L), "k": lambda: stiffness_group(self.k, self.L, self.EI),
            "e": lambda: self.e / self.L,
        }
        for name, group in scaled.items():    # e.g. L = 5e-324: finite, but the scaled problem is not
            try:
                value = group()
            except (ZeroDivisionError, OverflowError):
                value = math.inf
            if not (math.isfinite(value) and (value > 0 or name != "L")):
                raise ParameterError(name, f"{getattr(self, name):g} is out of range with EI = {self.EI:g}, "
                                           f"rho = {self.rho:g}, L = {self.L:g} (the scaled problem overflows)")
        for station in _WITHIN_LINK:
            s = flat[station]
            if not 0.0 <= s <= self.L:
                raise ParameterError(station, f"must be within the link, 0 <= {station} <= L = {self.L:g} m, got {s:g}")
        scaled_located = {"m_s": lambda: mass_group(flat["m_s"], self.rho, self.L),
                          "J_s": lambda: inertia_group(flat["J_s"], self.rho, self.L)}
        for name, group in scaled_located.items():
            try:
                value = group()
            except (ZeroDivisionError, OverflowError):
                value = math.inf
            if not math.isfinite(value):
                raise ParameterError(name, f"{flat[name]:g} is out of range with rho = {self.rho:g}, "
                                           f"L = {self.L:g} (the scaled problem overflows)")
        if hub_group(flat["k_s"], self.L, self.EI) < HUB_STIFFNESS_MIN:
            raise ParameterError("k_s", f"must be at least {HUB_STIFFNESS_MIN:g} EI/L = "
                                        f"{HUB_STIFFNESS_MIN * self.EI / self.L:.3g} N m/rad: a softer hinge is free "
                                        f"(its rigid-body frequency is below what the solver resolves)")
        if hub_group(self.k_hub, self.L, self.EI) < HUB_STIFFNESS_MIN:
            raise ParameterError("k_hub", f"must be at least {HUB_STIFFNESS_MIN:g} EI/L = "
                                          f"{HUB_STIFFNESS_MIN * self.EI / self.L:.3g} N m/rad: a softer hub is free "
                                          f"(its rigid-body frequency is below what the solver resolves)")

    def _checked_stations(self, items) -> tuple:
        """The further ``items`` as a tuple of :class:`solver.stations.StationKind`, every field checked by its
        kind's rule (:class:`solver.stations.FieldRule`), named ``stations[i].field`` (i from 1)."""
        if isinstance(items, StationKind) or not isinstance(items, (list, tuple)):
            raise ParameterError("stations", f"must be a list of stations, got {items!r}")
        out = []
        for i, st in enumerate(items, start=1):
            where = f"stations[{i}]"
            st = station_from_dict(st, where)
            values = {}
            for rule in st.FIELDS:
                name = f"{where}.{rule.name}"
                value = check_number(name, getattr(st, rule.name), **rule.number)
                if rule.within_link and not 0.0 <= value <= self.L:
                    raise ParameterError(name, f"must be within the link, 0 <= s <= L = {self.L:g} m, got {value:g}")
                if rule.rigid_body_floor and value * self.L / self.EI < HUB_STIFFNESS_MIN:
                    raise ParameterError(name, f"must be at least {HUB_STIFFNESS_MIN:g} EI/L = "
                                               f"{HUB_STIFFNESS_MIN * self.EI / self.L:.3g} {rule.unit}: softer is free "
                                               f"(its rigid-body frequency is below what the solver resolves)")
                values[rule.name] = value
            st = dataclasses.replace(st, **values)
            if st.extent > self.L * (1 + 1e-12):
                raise ParameterError(f"{where}.{st.FIELDS[1].name}", f"reaches {st.extent:g} m, beyond the link's "
                                                                     f"end L = {self.L:g} m")
            out.append(st)
        return tuple(out)

    def replace(self, **changes) -> "Rig":
        """A copy with ``changes`` applied; unknown names raise ParameterError.

        The copy refuses exactly what a fresh ``Rig(**fields, **changes)`` refuses, with the same error, but
        checks only the changed fields by their rules (in field order, as a fresh rig meets them), every
        relation between fields, and the stations only when they, ``L`` or ``EI`` change: the calibration's
        inner loops replace one field tens of thousands of times (docs/performance.md, issue 24). A flat name
        writes the flat view's station of its kind (made when the rig has none, gone when all its values are
        the defaults); ``stations`` replaces the further stations, the flat view's kept.
        """
        check_known((name for name in changes if name != "stations"), PARAMETER_NAMES)
        new = object.__new__(type(self))
        d = new.__dict__
        d.update(self.__dict__)
        flat = None
        for name, value in changes.items():
            if name in FLAT_VIEW:
                if flat is None:
                    flat = self._flat_values()
                flat[name] = value
            elif name != "stations":
                d[name] = value
        stations = None
        if not STATIONS_DEPEND_ON.isdisjoint(changes):
            stations = changes["stations"] if "stations" in changes else self.stations
        new._check([name for name in PARAMETER_NAMES if name in changes], flat, stations)
        return new

    @property
    def has_located_effects(self) -> bool:
        """A station that acts on the link: a point mass (``m_s`` or ``J_s`` > 0), a hinge (finite ``k_s``), ..."""
        return any(st.acts for st in self.located)

    def to_dict(self) -> dict:
        """JSON-ready parameters (``k_hub = inf`` and ``k_s = inf`` become ``None``); ``stations`` (a list of
        :meth:`solver.stations.StationKind.to_dict`, the further stations) only when the rig has any."""
        out = {name: getattr(self, name) for name in PARAMETER_NAMES}
        for name in INF_IS_NONE:
            if math.isinf(out[name]):
                out[name] = None
        if self.stations:
            out["stations"] = [st.to_dict() for st in self.stations]
        return out

    @classmethod
    def from_dict(cls, values: dict, base: "Rig | None" = None) -> "Rig":
        """A rig from ``values`` over ``base`` (default: Table 1); ``k_hub=None`` is clamped,
        ``k_s=None`` the intact link; ``stations`` a list of tables (:func:`solver.stations.station_from_dict`)."""
        values = dict(values)
        for name in INF_IS_NONE:
            if name in values and values[name] is None:
                values[name] = math.inf
        return (base or cls()).replace(**values)


#: parameters whose infinite value (None in JSON, "inf" in a manifest) means "absent": a clamped hub, an intact link
INF_IS_NONE: tuple[str, ...] = tuple(r.name for r in PARAMETERS if r.infinite)


#: smallest hub stiffness, as k_hub L/EI: the rigid-body mode of a softer hub has lam below 1e-4,
#: where the frequency determinant loses its digits
HUB_STIFFNESS_MIN = 1e-15


#: the fields that the check of the stations reads (:meth:`Rig._checked_stations`): a replaced rig re-checks its
#: stations only when one of these changes
STATIONS_DEPEND_ON = frozenset({"stations", "L", "EI"})

#: Table 1, steel link, cables on.
PAPER_RIG = Rig()


def with_material(rig: Rig, material: str, *, paper_scaling: bool = True) -> Rig:
    """The rig with the link made of ``material``.

    With ``paper_scaling`` (the paper's Tables 2 and 4) only EI changes, as
    EI_steel E/E_steel, and rho is kept; otherwise the caller should also set
    rho from a cross-section (:func:`rectangular_section`).
    """
    try:
        m = MATERIALS[material]
    except KeyError:
        raise ParameterError("material", f"unknown material {material!r} (known: {', '.join(MATERIALS)})") from None
    if not paper_scaling:
        raise ParameterError("material", "use rectangular_section() for a consistent link")
    return rig.replace(EI=paper_EI(m.E))


def rectangular_section(material: Material | str, width: float, thickness: float) -> dict:
    """EI [N m^2] and rho [kg/m] of a rectangular strip bending about its thin axis."""
    m = MATERIALS[material] if isinstance(material, str) else material
    width = check_number("width", width, positive=True)
    thickness = check_number("thickness", thickness, positive=True)
    return {"EI": m.E * width * thickness**3 / 12.0, "rho": m.density * width * thickness}


def circular_section(material: Material | str, diameter: float) -> dict:
    """EI [N m^2] and rho [kg/m] of a round rod."""
    m = MATERIALS[material] if isinstance(material, str) else material
    d = check_number("diameter", diameter, positive=True)
    return {"EI": m.E * math.pi * d**4 / 64.0, "rho": m.density * math.pi * d**2 / 4.0}


#: Eq. 39's groups and the Rig parameter each one scales
GROUP_PARAMETER = {"Mp": "mp", "Gamma_p": "Jp", "K": "k"}


def nondimensional(rig: Rig) -> dict:
    """Eq. 39: Mp = mp/(rho L), Gamma_p = Jp/(rho L^3), K = k L^3/EI."""
    return {
        "Mp": mass_group(rig.mp, rig.rho, rig.L),
        "Gamma_p": inertia_group(rig.Jp, rig.rho, rig.L),
        "K": stiffness_group(rig.k, rig.L, rig.EI),
    }


def physical_of_group(name: str, value, rig: Rig):
    """The inverse of Eq. 39: the value of ``GROUP_PARAMETER[name]`` that gives the group ``value``
    (floats or arrays) with the rest of ``rig`` held (a sweep over Mp, Gamma_p or K)."""
    if name == "Mp":
        return value * rig.rho * rig.L
    if name == "Gamma_p":
        return value * rig.rho * rig.L**3
    if name == "K":
        return value * rig.EI / rig.L**3
    raise ParameterError("param", f"not an Eq. 39 group: {name!r} (known: {', '.join(GROUP_PARAMETER)})")


def paper_cable_spring(rig: Rig) -> float:
    """Eq. 6: the tip spring of the one taut cable, k D^2/(D^2 + L^2) [N/m] (:func:`taut_cables_spring`, one cable, no T0)."""
    return taut_cables_spring(1, rig.k, rig.D, rig.L, 0.0)[0]


def cable_taut(tension):
    """The one taut predicate: a cable is taut when its tension by the cable law, ``T0 + k (l - l0)``
    before clipping at 0, is positive (a slack cable's clipped tension is exactly 0). Floats or arrays."""
    return tension > 0


def taut_cables_spring(count, k, D, L, T0, sqrt=math.sqrt):
    """Transverse tip spring K_tip [N/m] and link compression P [N] of ``count`` taut cables at rest.

    The linearisation of the cable law ``T = T0 + k (l - l0)`` (docs/conventions.md, ``cable_pretension``)
    about the straight link, each taut cable adding the same (floats or arrays)::

        K_tip = count (k D^2/l^2 + T0 L^2/l^3),   P = count T0 L / l,   l = sqrt(D^2 + L^2).

    ``count = 1, T0 = 0`` is the paper's Eq. 6, ``k D^2/(D^2 + L^2)``; arrays want ``sqrt = numpy.sqrt``.
    The one place this law is written: the
    frequency solver (:func:`tip_spring_and_axial_load`), the buckling search and the simulator's linearised
    cable spring (``solver/simulation/cables.py``) take it from here.
    """
    l2 = D * D + L * L
    l = sqrt(l2)
    return count * (k * D * D / l2 + T0 * L * L / (l2 * l)), count * T0 * L / l


def cables_taut_count(cables, T0):
    """How many cables are taut at rest (floats or arrays): none without cables; one with ``T0 = 0`` (the
    paper's model: the cable on the side the tip moves away from); both with a pretension ``T0 > 0``."""
    return cables * (1 + (T0 > 0))


def tip_spring_and_axial_load(cables, k, D, L, T0):
    """Transverse tip spring k_tip [N/m] and link compression P [N] of the cables.

    Without cables both are 0. With ``T0 = 0`` one cable is taut at a time and
    the spring is Eq. 6 with no axial load. With ``T0 > 0`` both cables stay
    taut for small motion (``cable_pretension``, CONVENTIONS.md)::

        k_tip = 2 (k D^2/l^2 + T0 L^2/l^3),   P = 2 T0 L / l,   l = sqrt(D^2 + L^2).

    The limit T0 -> 0+ doubles the spring of T0 = 0: a real discontinuity of
    the *linear* frequencies (with T0 tiny the second cable slackens at tiny
    amplitude); the simulator's backbone curve bridges it.

    :func:`taut_cables_spring` with :func:`cables_taut_count` cables, element-wise on numpy arrays as well
    as on floats (one formula for both).
    """
    if all(isinstance(x, (bool, int, float)) for x in (cables, k, D, L, T0)):   # one rig: plain floats
        return taut_cables_spring(cables_taut_count(cables, T0), k, D, L, T0)
    cables, k, D, L, T0 = (np.asarray(x, dtype=float) for x in (cables, k, D, L, T0))
    K_tip, P = taut_cables_spring(cables_taut_count(cables > 0, T0), k, D, L, T0, np.sqrt)
    return np.asarray(K_tip)[()], np.asarray(P)[()]


def cables_inert(rig: Rig) -> bool:
    """True when the rig's cables are on but do nothing: no stiffness (k = 0) or no lever (D = 0), and no pretension.

    Then the cables give no tip spring and no compression (:func:`tip_spring_and_axial_load`: k_tip = k D^2/l^2
    = 0 and P = 0 at T0 = 0), so the rig is the same as with the cables off (its frequencies are; the simulator's
    nonlinear cable law along the link, D = 0, only adds a compression of second order that feeds flutter, which the
    linear model does not have). With T0 > 0 the pretension alone stiffens the tip (2 T0 L^2/l^3): not inert.
    The one owner of this rule (explorer and API import it; :func:`without_inert_cables`).
    """
    return bool(rig.cables) and rig.T0 == 0 and (rig.k == 0 or rig.D == 0)


def without_inert_cables(rig: Rig) -> Rig:
    """The rig with its cables off when they are inert (:func:`cables_inert`), else the rig itself."""
    return rig.replace(cables=False) if cables_inert(rig) else rig


def inert_cables_hint(rig: Rig) -> dict | None:
    """The hint of a rig whose cables do nothing (:func:`cables_inert`), None if they act: ``id``,
    ``cause`` (one sentence) and ``what_to_do`` (one sentence), for a student (docs/conventions.md,
    "Hints and refusals")."""
    if not cables_inert(rig):
        return None
    why = ("k = 0: a cable without stiffness pulls nothing" if rig.k == 0 else
           "D = 0: cables anchored on the link's own axis cannot pull its tip sideways")
    return {"id": "cables_inert",
            "cause": f"{why}, so with cables on this is the same rig as with cables off, and that is what is answered.",
            "what_to_do": "To see the cables stiffen the link, give them a stiffness k > 0 and a bar D > 0 "
                          "(Table 1: k = 3700 N/m, D = 0.1 m)."}


def rig_tip_spring_and_axial_load(rig: Rig) -> tuple[float, float]:
    """:func:`tip_spring_and_axial_load` of a :class:`Rig` (its fields are floats by construction: the law on floats)."""
    return taut_cables_spring(cables_taut_count(rig.cables, rig.T0), rig.k, rig.D, rig.L, rig.T0)
