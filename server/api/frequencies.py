"""POST /api/frequencies: the ``cablelink freq`` answer of any rig (Tables 2 and 4, Eq. 37, Eq. 39);
POST /api/frequencies/batch: the same for up to MAX_SWEEP_POINTS rigs at once, by the vectorised solver."""
from __future__ import annotations

import hashlib
import inspect
import json
from typing import Annotated

import numpy as np
from fastapi import APIRouter, Header, Query
from fastapi.responses import Response

from cablelink.solver.buckling import rig_buckling_pretension
from cablelink.solver.frequencies import analyse, chi, empirical_fundamental, natural_frequencies_many
from cablelink.solver.beam_column import frequency_hz
from cablelink.solver.frequency_equation import BucklingError, Groups, check_stable, eigenvalues
from cablelink.solver.parameters import ParameterError, Rig, nondimensional, with_material

from ..json_safe import json_safe
from .deps import documented, off_loop, off_process, require_finite, rig_of
from .errors import RigError, parameter_error_answer
from .limits import MAX_SWEEP_CELLS, heavy_job
from .schemas import (ERRORS, FrequenciesAnswer, FrequenciesBatchAnswer, FrequenciesBatchRequest, FrequenciesQuery,
                      FrequenciesRequest, query_overrides)

router = APIRouter(tags=["frequencies"])


def encode(rig: Rig, modes: int) -> bytes:
    """The answer's JSON bytes (repeated bodies are answered by :mod:`.response_cache`)."""
    raw = analyse(rig, modes)
    require_finite("frequency answer", raw.without_cables_hz, raw.with_cables_hz)
    answer = json_safe(raw.to_json())
    if "hints" in answer:
        answer["hints"] = documented(answer["hints"])
    FrequenciesAnswer.model_validate(answer)          # the answer keeps its documented shape
    return json.dumps(answer, allow_nan=False, separators=(",", ":")).encode()


@router.post("/frequencies", operation_id="frequencies", response_model=FrequenciesAnswer, responses=ERRORS,
             summary="Natural frequencies with and without cables, chi, buckling")
async def frequencies(req: FrequenciesRequest) -> Response:
    """Frequencies [Hz] of the first `modes` modes with and without cables (Eq. 35 and the effects),
    chi (Eq. 37), Mp, Gamma_p, K (Eq. 39) and the buckling pretension. Past buckling: 422 on `T0`."""
    rig = rig_of(req.scenario, req.params.overrides())     # microseconds: on the loop (its errors are 422s)
    body = await off_loop(encode, rig, req.modes)          # the solver, in the solver thread
    return Response(content=body, media_type="application/json")


#: how long a client or proxy may keep a GET answer without asking again [s]: an answer is a function of the
#: query and the server's version alone, so it may be kept; an hour bounds what an upgrade leaves stale
GET_MAX_AGE_S = 3600


@router.get("/frequencies", operation_id="frequencies_get", response_model=FrequenciesAnswer,
            responses={**ERRORS, 304: {"description": "not modified (If-None-Match held the answer's ETag)"}},
            summary="The same answer as POST /api/frequencies, from a query string (cacheable)")
async def frequencies_get(query: Annotated[FrequenciesQuery, Query()],   # type: ignore[valid-type]
                          if_none_match: Annotated[str | None, Header()] = None) -> Response:
    """POST /api/frequencies' answer for `?scenario=...&modes=...&k=...` (every parameter of `params` by its
    name beside `scenario` and `modes`; `cables=true|false`; k_hub and k_s: leave them out for clamped and
    intact). An idempotent query: the answer has an `ETag` and `Cache-Control`, and `If-None-Match` with that
    ETag is answered 304. Bad values: 422 naming the field, as POST."""
    try:
        rig = rig_of(query.scenario, query_overrides(query))
        body = await off_loop(encode, rig, query.modes)
    except ParameterError as err:      # named as the query names it (flat: ["query", "T0"])
        return parameter_error_answer(err, where="query")
    etag = '"' + hashlib.sha256(body).hexdigest()[:32] + '"'
    headers = {"ETag": etag, "Cache-Control": f"public, max-age={GET_MAX_AGE_S}"}
    held = {t.strip().removeprefix("W/") for t in (if_none_match or "").split(",")}   # weak comparison (RFC 9110)
    if etag in held or "*" in held:
        return Response(status_code=304, headers=headers)
    return Response(content=body, media_type="application/json", headers=headers)

# --------------------------------------------------------------------------- batches

#: the Rig parameters the vectorised solver reads (whatever Groups.from_arrays takes, but cables)
_GROUP_INPUTS = tuple(n for n in inspect.signature(Groups.from_arrays).parameters if n != "cables")


def batch_rigs(scenario: str | None, shared: dict, each: list[dict]) -> list[Rig]:
    """The batch's rigs: ``each[i]`` over ``shared`` over the scenario, as a request's ``params`` go over
    its scenario (solver.scenario.rig_from): ``material`` first (EI scaled), then the others.
    A refused rig raises RigError(i)."""
    base = rig_of(scenario, shared)
    of_material: dict = {None: base}          # a Rig is built in 25 us: once per material, not per rig
    rigs = []
    for i, overrides in enumerate(each):
        overrides = dict(overrides)
        material = overrides.pop("material", None)
        try:
            if material not in of_material:
                of_material[material] = with_material(base, material)
            rigs.append(Rig.from_dict(overrides, base=of_material[material]))
        except ParameterError as err:
            raise RigError.of(i, err) from None
    return rigs


def _one_by_one(rigs: list[Rig], rows, modes: int, hz: dict) -> None:
    """``rows`` through the single request's solver (:func:`analyse`): its answer, or its error with the index."""
    for i in rows:
        i = int(i)
        try:
            answer = analyse(rigs[i], modes)
        except ParameterError as err:
            raise RigError.of(i, err) from None
        hz[False][i], hz[True][i] = answer.without_cables_hz, answer.with_cables_hz


def batch_frequencies(rigs: list[Rig], modes: int) -> dict:
    """Frequencies [Hz] without (``False``) and with (``True``) cables of every rig, arrays (rigs, modes).

    As :func:`solver.frequencies.sweep`, but each rig its own: :meth:`Groups.from_arrays` and
    :func:`eigenvalues` on all rigs at once, ``omega = lam^2 omega_scale`` (:class:`Groups`).
    Rigs the vectorised solver refuses (past buckling by :func:`check_stable`; every rig if it
    raises) go through :func:`analyse` one by one, so a refusal is the single request's error,
    naming the rig's index; a rig it does answer keeps that answer.
    """
    n = len(rigs)
    columns = {name: np.array([getattr(r, name) for r in rigs], float) for name in _GROUP_INPUTS}
    groups = {cables: Groups.from_arrays(cables=float(cables), **columns) for cables in (False, True)}
    hz = {cables: np.empty((n, modes)) for cables in (False, True)}

    def solve(rows):
        for cables, G in groups.items():
            lam = eigenvalues(G.take(rows), modes)
            hz[cables][rows] = frequency_hz(lam, G.omega_scale[rows, None])

    # located effects (a point mass, a hinge along the link) are not in the Groups: the segmented solver
    located = np.array([r.has_located_effects for r in rigs], bool)
    rows = np.flatnonzero(~located)
    try:
        try:
            solve(rows)
        except BucklingError:               # some rigs past buckling: the others still in one go
            stable = check_stable(groups[True])     # (without cables nothing compresses the link)
            rows = np.flatnonzero(stable & ~located)
            if rows.size:
                solve(rows)
        rest = np.setdiff1d(np.flatnonzero(~located), rows)
    except (ParameterError, ArithmeticError):
        rest = np.flatnonzero(~located)
    segmented = np.flatnonzero(located)
    if segmented.size:
        try:
            for cables in (False, True):
                hz[cables][segmented] = natural_frequencies_many(
                    [rigs[i].replace(cables=cables) for i in segmented], modes)
        except (ParameterError, ArithmeticError):
            rest = np.union1d(rest, segmented)
    _one_by_one(rigs, rest, modes, hz)
    return hz


def _require_finite_rows(what: str, *rows: np.ndarray) -> None:
    """:func:`require_finite` on each rig's row of ``rows`` (arrays (rigs, ...)): the first rig with an
    inf or NaN is a RigError naming it."""
    finite = np.logical_and.reduce([np.isfinite(r).all(axis=1) for r in rows])
    for i in np.flatnonzero(~finite)[:1]:
        try:
            require_finite(what, *(r[i] for r in rows))
        except ParameterError as err:
            raise RigError.of(int(i), err) from None


def _buckling(rigs: list[Rig]) -> list[tuple[float, float]]:
    out = []
    for i, rig in enumerate(rigs):
        try:
            out.append(rig_buckling_pretension(rig))        # a hinge's or a band's too, as a single answer
        except ParameterError as err:
            raise RigError.of(i, err) from None
    return out


def encode_batch(scenario: str | None, shared: dict, each: list[dict], modes: int, buckling: bool) -> bytes:
    """The batch answer's JSON bytes (:class:`FrequenciesBatchAnswer`), in a worker process."""
    rigs = batch_rigs(scenario, shared, each)
    hz = batch_frequencies(rigs, modes)
    chi_rows = chi(hz[True], hz[False])
    nondim = [nondimensional(r) for r in rigs]
    empirical = np.array([empirical_fundamental(r) for r in rigs])
    _require_finite_rows("frequency answer", hz[False], hz[True], chi_rows, empirical[:, None],
                         np.array([list(d.values()) for d in nondim]))
    answer = {
        # Rig.to_dict (no deep copy since the stations: its stations as tables, present only when the rig has any)
        "modes": modes, "params": [r.to_dict() for r in rigs],
        "without_cables_hz": hz[False].tolist(), "with_cables_hz": hz[True].tolist(), "chi": chi_rows.tolist(),
        "nondimensional": nondim, "empirical_fundamental_hz": empirical.tolist(),
        "buckling_load_N": None, "buckling_T0_N": None,
    }
    if buckling:                                      # inf (no buckling) is written null, as json_safe does
        T0_cr, P_cr = zip(*_buckling(rigs))
        answer["buckling_T0_N"], answer["buckling_load_N"] = list(T0_cr), list(P_cr)
    # validated (the answer keeps its documented shape) and written by pydantic's encoder: json.dumps
    # and json_safe took 60 ms of the 2000-rig batch's 190
    return FrequenciesBatchAnswer.model_validate(answer).model_dump_json().encode()


@router.post("/frequencies/batch", operation_id="frequencies_batch", response_model=FrequenciesBatchAnswer,
             responses=ERRORS, summary="The frequencies of many rigs in one request (the vectorised solver)")
async def frequencies_batch(req: FrequenciesBatchRequest) -> Response:
    """Each entry of `rigs` over the scenario and the shared `params`: one row per rig of what
    `POST /api/frequencies` answers for it (buckling only if asked). Limits as a sweep's (the number
    of rigs, rigs x modes). A refused rig is a 422 whose `loc` is `["body", "rigs", index, field]`."""
    if len(req.rigs) * req.modes > MAX_SWEEP_CELLS:
        raise ParameterError("rigs", f"rigs x modes = {len(req.rigs) * req.modes} is over the limit {MAX_SWEEP_CELLS}")
    each = [item.overrides() for item in req.rigs]       # plain dicts: cheap to send to the worker
    with heavy_job():
        body = await off_process(encode_batch, req.scenario, req.params.overrides(), each, req.modes, req.buckling)
    return Response(content=body, media_type="application/json")
