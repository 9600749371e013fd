"""The paper's derived results: frequencies with and without cables, chi, sweeps.

* :func:`natural_frequencies` -- Tables 2 and 4 (Eq. 35 and the effects);
* :func:`analyse` -- the ``cablelink freq`` answer (CONVENTIONS.md);
* :func:`chi` -- Eq. 37; :func:`empirical_fundamental` -- Eq. 36;
* :func:`sweep` -- any parameter, or Mp, Gamma_p, K (Eq. 39, Fig. 12),
  vectorised over the whole sweep;
* :func:`natural_frequencies_many` -- many rigs at once (e.g. a station
  profile of located effects for calibration), vectorised by piece structure.

A rig with located effects (``m_s``, ``J_s``, ``k_s``; issue 11) is solved by
the segmented link of :mod:`solver.segmented`; every other rig by the
single-segment path of :mod:`solver.frequency_equation`, unchanged.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np

from .buckling import rig_buckling_pretension
from .beam_column import frequency_hz
from .errors import unknown_name
from .frequency_equation import (_NO_DIGITS, BucklingError, Groups, SolverError, _check_modes, check_stable, eigenvalues,
                                 eigenvalues_scalar,
                                 scalar_groups)
from .parameters import (GROUP_PARAMETER, PARAMETER_NAMES, ParameterError, Rig, inert_cables_hint, nondimensional,
                         physical_of_group)
from .segmented import layout_eigenvalues, layout_eigenvalues_scalar, layout_groups

__all__ = [
    "natural_frequencies", "analyse", "FrequencyAnswer", "chi", "empirical_fundamental",
    "sweep", "SweepAnswer", "SWEEP_PARAMETERS", "NONDIMENSIONAL_PARAMETERS", "natural_frequencies_many",
]

#: the Eq. 39 groups a sweep may vary (solver.parameters owns them)
NONDIMENSIONAL_PARAMETERS = tuple(GROUP_PARAMETER)
SWEEP_PARAMETERS = tuple(n for n in PARAMETER_NAMES if n != "cables") + NONDIMENSIONAL_PARAMETERS


def _buckling(rig: Rig) -> tuple[float, float]:
    """``(T0_cr, P_cr)``: a hinge changes the static stiffness (point masses do not)."""
    return rig_buckling_pretension(rig)


def _check_pretension(rig: Rig):
    if rig.cables and rig.T0 > 0:
        T0_cr, P_cr = _buckling(rig)
        if rig.T0 >= T0_cr:
            raise BucklingError(
                "T0", f"{rig.T0:g} N is at or past buckling: the link buckles at T0 = {T0_cr:.6g} N "
                      f"(axial load {P_cr:.6g} N)")


def natural_frequencies(rig: Rig, modes: int = 5, *, cables: bool | None = None, layout=None) -> np.ndarray:
    """The first ``modes`` natural frequencies [Hz] of the rig (Eq. 35 with its effects).

    ``cables`` overrides ``rig.cables``. Raises BucklingError past buckling (of the segmented link
    when it has a hinge or an explicit layout: :func:`solver.segmented.check_stable_layout`). A rig with located
    effects, or an explicit ``layout`` (:class:`solver.link_layout.LinkLayout`: segments of
    their own EI and rho, stations; it must hold the rig's own located effects), is solved as
    a segmented link (:func:`solver.segmented.layout_eigenvalues_scalar`).
    """
    if cables is not None and cables != rig.cables:
        rig = rig.replace(cables=cables)
    if layout is None:                 # (an explicit layout is checked against its own buckling load)
        _check_pretension(rig)
    p, Kt, kh, Mp, Gamma, eps, omega_scale = scalar_groups(rig)   # plain floats: no numpy wrappers for one configuration
    try:
        if layout is not None:
            lams = layout_eigenvalues_scalar(rig, modes, layout)
        elif rig.has_located_effects:
            lams = layout_eigenvalues_scalar(rig, modes)
        else:
            lams = eigenvalues_scalar(p, Kt, kh, Mp, Gamma, eps, modes)
    except ZeroDivisionError:
        # the count's sub-element elimination met a pivot of exactly 0 (every digit lost: an extreme ratio of
        # parameters, as the API's fuzzing finds): valid parameters the solver cannot resolve, said so
        raise SolverError("params", _NO_DIGITS) from None
    return np.array([frequency_hz(lam, omega_scale) for lam in lams])


def natural_frequencies_many(rigs: Sequence[Rig], modes: int = 5) -> np.ndarray:
    """The first ``modes`` natural frequencies [Hz] of each rig, ``(len(rigs), modes)``.

    Vectorised: rigs without located effects go through
    :func:`solver.frequency_equation.eigenvalues` together, rigs with located effects through
    :func:`solver.segmented.layout_eigenvalues`, grouped by piece structure (a profile of
    stations, masses or hinge stiffnesses is one batch). Each rig's own ``cables`` is used.
    Raises BucklingError (naming ``T0``) if one is past buckling.
    """
    _check_modes(modes)
    rigs = list(rigs)
    if not rigs or not all(isinstance(r, Rig) for r in rigs):
        raise ParameterError("rigs", "must be a non-empty list of rigs")
    out = np.empty((len(rigs), modes))
    plain = [i for i, r in enumerate(rigs) if not r.has_located_effects]
    located = [i for i, r in enumerate(rigs) if r.has_located_effects]
    for i in range(len(rigs)):
        _check_pretension(rigs[i])
    if plain:
        G = Groups(*(np.array(col, dtype=float) for col in zip(*(scalar_groups(rigs[i]) for i in plain))))
        lam = eigenvalues(G, modes)
        out[plain] = frequency_hz(lam, G.omega_scale[:, None])
    if located:
        for idx, LG in layout_groups([rigs[i] for i in located]):
            lam = layout_eigenvalues(LG, modes)
            out[np.asarray(located)[idx]] = frequency_hz(lam, LG.base.omega_scale[:, None])
    return out



def chi(with_cables, without_cables):
    """Eq. 37: relative gain of each frequency from the cables."""
    w, wo = np.asarray(with_cables, float), np.asarray(without_cables, float)
    return (w - wo) / wo


def empirical_fundamental(rig: Rig) -> float:
    """Eq. 36 [Hz]: sqrt(3 EI/((mp + 33/140 rho L) L^3)), a tip-mass cantilever without cables
    and without the payload inertia. (The paper prints 8.26 rad/s for Table 1; the formula gives
    8.618 rad/s, which is the 1.372 Hz it also prints.)"""
    return math.sqrt(3 * rig.EI / ((rig.mp + 33 / 140 * rig.rho * rig.L) * rig.L**3)) / (2 * math.pi)


@dataclass
class FrequencyAnswer:
    """The ``freq`` JSON answer (CONVENTIONS.md), plus extensions."""

    params: dict
    without_cables_hz: list
    with_cables_hz: list
    chi: list
    nondimensional: dict
    buckling_load_N: float | None
    buckling_T0_N: float | None = None
    empirical_fundamental_hz: float | None = None
    #: what a reader should know (docs/conventions.md, "Hints and refusals"); the JSON has the key only when any
    hints: list = field(default_factory=list)

    def to_json(self) -> dict:
        out = dict(self.__dict__)
        if not out["hints"]:
            del out["hints"]
        return out


def analyse(rig: Rig, modes: int = 5) -> FrequencyAnswer:
    """Frequencies with and without cables, chi, Eq. 39 and the buckling load."""
    without = natural_frequencies(rig, modes, cables=False)
    with_ = natural_frequencies(rig, modes, cables=True)
    T0_cr, P_cr = _buckling(rig)
    return FrequencyAnswer(
        params=rig.to_dict(),
        without_cables_hz=without.tolist(),
        with_cables_hz=with_.tolist(),
        chi=chi(with_, without).tolist(),
        nondimensional=nondimensional(rig),
        buckling_load_N=P_cr,
        buckling_T0_N=T0_cr,
        empirical_fundamental_hz=empirical_fundamental(rig),
        hints=[h for h in [inert_cables_hint(rig)] if h],
    )


# --------------------------------------------------------------------------
# sweeps


@dataclass
class SweepAnswer:
    """The ``sweep`` JSON answer: rows follow ``values``."""

    param: str
    values: list
    without_cables_hz: list
    with_cables_hz: list
    chi: list
    params: dict = field(default_factory=dict)

    def to_json(self) -> dict:
        return dict(self.__dict__)


def _physical_values(rig: Rig, param: str, values: np.ndarray) -> dict:
    """Arrays of every physical parameter for the sweep of ``param``."""
    arrays = {n: np.full(values.shape, float(getattr(rig, n))) for n in PARAMETER_NAMES if n != "cables"}
    if param in GROUP_PARAMETER:
        arrays[GROUP_PARAMETER[param]] = physical_of_group(param, values, rig)
    else:
        arrays[param] = values
    return arrays


#: the physical parameters of :meth:`Groups.from_arrays` (the single-segment sweep)
_GROUP_PARAMS = ("EI", "rho", "L", "mp", "Jp", "D", "k", "k_hub", "T0", "e")
#: located effects: a sweep over one of them goes through the segmented link
_LOCATED = ("m_s", "J_s", "s_m", "k_s", "s_k")
#: what only the cables feel: without cables, every value of one of them is the same configuration
#: (each configuration is solved on its own, so its one solve gives every row to the last bit)
_CABLES_ONLY = ("k", "D", "T0", "K")


def sweep(rig: Rig, param: str, values: Sequence[float], modes: int = 5, *,
          chunk: int = 2000, progress: Callable[[int, int], None] | None = None) -> SweepAnswer:
    """Frequencies with and without cables over ``values`` of ``param``.

    ``param`` is a parameter of :class:`Rig` or ``Mp``, ``Gamma_p``, ``K``
    (Eq. 39, the others held). Each end of the range is validated as a rig;
    past buckling raises BucklingError naming the first offending value.
    ``progress(done, total)`` is called after each chunk.
    """
    if param not in SWEEP_PARAMETERS:
        raise unknown_name("param", param, SWEEP_PARAMETERS)
    grid = np.asarray(values, float)      # the swept values as an array (``values`` may be a list)
    if grid.ndim != 1 or grid.size == 0:
        raise ParameterError("values", "must be a non-empty list of numbers")
    phys = _physical_values(rig, param, grid)
    for i in np.unique([np.argmin(grid), np.argmax(grid)]):   # domain rules are intervals
        try:
            rig.replace(**{n: float(v[i]) for n, v in phys.items()})
        except ParameterError as err:
            raise ParameterError(param, f"value {grid[i]:g}: {err}") from None
    out = {False: np.empty((grid.size, modes)), True: np.empty((grid.size, modes))}
    total = grid.size
    located = bool(rig.has_located_effects) or param in _LOCATED
    cables_only = param in _CABLES_ONLY and not located
    for start in range(0, total, chunk):
        sl = slice(start, min(start + chunk, total))
        for cables in (False, True):
            if located:
                rigs = [rig.replace(cables=cables, **{n: float(v[i]) for n, v in phys.items()})  # stations kept
                        for i in range(sl.start, sl.stop)]
                try:
                    out[cables][sl] = natural_frequencies_many(rigs, modes)
                except ParameterError as err:          # named by the swept parameter, as the plain sweep
                    raise type(err)(param, err.reason if err.name == param else f"{err.name}: {err.reason}") from None
                continue
            if cables_only and not cables:
                if start == 0:      # one solve serves every row: without cables they are one configuration
                    G = Groups.from_arrays(cables=0.0, **{n: v[:1] for n, v in phys.items() if n in _GROUP_PARAMS})
                    out[False][:] = frequency_hz(eigenvalues(G, modes), G.omega_scale[:, None])
                continue
            G = Groups.from_arrays(cables=float(cables), **{n: v[sl] for n, v in phys.items() if n in _GROUP_PARAMS})
            stable = check_stable(G)
            if not stable.all():
                i = sl.start + int(np.flatnonzero(~stable)[0])
                raise BucklingError(param, f"value {grid[i]:g}: the cables' pretension T0 = {phys['T0'][i]:g} N "
                                           f"buckles the link (see `cablelink freq` for the buckling pretension)")
            lam = eigenvalues(G, modes)
            out[cables][sl] = frequency_hz(lam, G.omega_scale[:, None])
        if progress:
            progress(sl.stop, total)
    return SweepAnswer(
        param=param, values=grid.tolist(),
        without_cables_hz=out[False].tolist(), with_cables_hz=out[True].tolist(),
        chi=chi(out[True], out[False]).tolist(), params=rig.to_dict(),
    )
