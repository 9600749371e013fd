r"""Physical ranges of the candidates' parameters: a fit outside them is flagged implausible, listed, never chosen.

A candidate fits the frequencies; whether its parameters describe a rig one
could build is a separate question. A fit outside these ranges keeps its
place in the ranking with the key ``implausible`` (the reason), is never the
chosen effect, the best candidate of the headline or the partial
explanation, and is not compared by ``measure_next``.

Ranges, relative to the declared values, from materials and tolerances:

* ``EI_factor`` (``link_stiffness``) in [:data:`EI_FACTOR_RANGE`]: ``EI =
  E b t^3/12``. The declared modulus is that of the declared metal; within
  one family of engineering metals the modulus varies by about +-10 % (steels
  190-215 GPa, aluminium alloys 68-73 GPa, copper and its alloys 110-130 GPa;
  the metals as a whole span 45 GPa, magnesium, to 410 GPa, tungsten), a
  rolled strip's thickness by +-5 % (so ``t^3`` by +-15 %) and its width by
  +-2 %: ``0.90 * 0.95^3 * 0.98 = 0.756`` to ``1.10 * 1.05^3 * 1.02 = 1.299``.
  A factor beyond is another material or another section than declared
  (the issue's steel at 354 GPa, EI x 1.77, is no steel).
* ``rho_factor`` (``link_density``) in [:data:`RHO_FACTOR_RANGE`]: ``rho A =
  density b t``, density within a family +-3 % (steels 7750-8050, aluminium
  alloys 2640-2810 kg/m^3), thickness +-5 %, width +-2 %: ``0.97 * 0.95 *
  0.98 = 0.903`` to ``1.03 * 1.05 * 1.02 = 1.103``.
* ``m_s`` (``point_mass``) at most the link's own mass ``rho L`` (of the
  lightest record's link): the effect is a sensor, a clamp, a fitting; a mass
  larger than the link is a second payload, which a manifest would declare.
* ``T0`` (``cable_pretension``) in ``[0, 0.9 T_cr]``, ``T_cr`` the buckling
  pretension of the weakest cabled record (:func:`solver.buckling.buckling_pretension`):
  at 0.9 ``T_cr`` the fundamental is down to about ``sqrt(0.1)`` = 32 % of its
  unstressed value and the link is on the edge of buckling under any
  additional load; no rig is run there, and a fit that needs it is making up
  for something else. A negative pretension is no pretension (a cable cannot
  push).
* The hinge (``k_s``) has no range: a shallow crack is a hinge many times
  stiffer than ``EI/L`` (a rotational spring ``EI/(5.35 h f(a/h))``, Rizos
  et al. 1990: a crack of a tenth of the thickness in a 5 mm strip 0.76 m
  long is about 1750 ``EI/L``), and a loose joint may be arbitrarily soft.
  Likewise ``k_hub`` (a set screw), and ``k``, ``Jp``, ``e``, whose ranges of
  fit are already their physical ones (:mod:`.effects`).
"""
from __future__ import annotations

from ..buckling import buckling_pretension
from ..parameters import ParameterError

__all__ = ["EI_FACTOR_RANGE", "RHO_FACTOR_RANGE", "T0_MAX_OF_BUCKLING", "implausible_reason", "plausible_ranges"]

#: relative tolerances of the ranges (the module's docstring): modulus, density within a family; thickness, width
_E_TOL, _DENSITY_TOL, _THICKNESS_TOL, _WIDTH_TOL = 0.10, 0.03, 0.05, 0.02
#: the plausible EI factor: modulus x thickness^3 x width tolerances (0.756 - 1.299)
EI_FACTOR_RANGE = ((1 - _E_TOL) * (1 - _THICKNESS_TOL) ** 3 * (1 - _WIDTH_TOL),
                   (1 + _E_TOL) * (1 + _THICKNESS_TOL) ** 3 * (1 + _WIDTH_TOL))
#: the plausible rho factor: density x thickness x width tolerances (0.903 - 1.103)
RHO_FACTOR_RANGE = ((1 - _DENSITY_TOL) * (1 - _THICKNESS_TOL) * (1 - _WIDTH_TOL),
                    (1 + _DENSITY_TOL) * (1 + _THICKNESS_TOL) * (1 + _WIDTH_TOL))
#: the largest plausible pretension as a share of the buckling pretension of the weakest cabled record
T0_MAX_OF_BUCKLING = 0.9


def _link_mass(recs) -> float:
    return min(o.rig.rho * o.rig.L for o in recs)


def _t0_buckling(recs) -> float | None:
    cabled = [o.rig for o in recs if o.rig.cables]
    if not cabled:
        return None
    try:
        return min(buckling_pretension(r.replace(T0=0.0))[0] for r in cabled)
    except ParameterError:
        return None


def plausible_ranges(recs) -> dict:
    """The answer's ``plausible_ranges``: every bounded parameter's [low, high] (None: unbounded)."""
    t_cr = _t0_buckling(recs)
    return {"EI_factor": list(EI_FACTOR_RANGE), "rho_factor": list(RHO_FACTOR_RANGE),
            "m_s": [0.0, _link_mass(recs)],
            "T0": [0.0, None if t_cr is None else T0_MAX_OF_BUCKLING * t_cr]}


def implausible_reason(fit, recs) -> str:
    """Why the parameters of ``fit`` (a :class:`.fit.Fit`) are outside the physical ranges, or ``""``."""
    reasons = []
    ranges = plausible_ranges(recs)
    for name, value in fit.phys.items():
        if name not in ranges:
            continue
        lo, hi = ranges[name]
        if value < lo or (hi is not None and value > hi):
            what = {"EI_factor": "the link's modulus and thickness tolerances",
                    "rho_factor": "the link's density and thickness tolerances",
                    "m_s": "the link's own mass", "T0": f"{T0_MAX_OF_BUCKLING:g} times the buckling pretension"}[name]
            reasons.append(f"{name} = {value:.4g} outside {lo:.4g}-{hi:.4g} ({what})" if hi is not None
                           else f"{name} = {value:.4g} below {lo:.4g}")
    return "; ".join(reasons)
