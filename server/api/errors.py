"""Exception handlers: invalid input is a 422 with the field and the reason, never a 500.

Invalid input is a :class:`ParameterError` (the solver's, naming the parameter) or a request the schema refuses
(pydantic's); nothing else is: any other exception, a ``ValueError`` or an ``ArithmeticError`` included, is a bug,
answered 500 with a log line (``cablelink.api``), so that a bug never reaches a user as "bad input".
"""
from __future__ import annotations

import logging

from fastapi import FastAPI, HTTPException, Request
from fastapi.exception_handlers import http_exception_handler
from fastapi.exceptions import RequestValidationError
from starlette.exceptions import HTTPException as StarletteHTTPException
from fastapi.responses import JSONResponse
from starlette.types import ASGIApp, Receive, Scope, Send

from cablelink.solver.errors import refusal, unknown_name
from cablelink.solver.parameter_table import RULES
from cablelink.solver.parameters import OVERRIDE_NAMES, ParameterError, check_rule

from .limits import MAX_BODY_BYTES, MAX_UPLOAD_BYTES

log = logging.getLogger("cablelink.api")

#: names that live in the request's ``params`` object rather than at its top level
_PARAM_FIELDS = set(OVERRIDE_NAMES)


def _in_params(name: str) -> bool:
    """A name of the request's ``params``: a parameter, ``material``, ``stations`` or a station's field
    (``stations[1].m``, as the rig names it)."""
    return name in _PARAM_FIELDS or name.startswith("stations[")


def _item(loc, msg, type_, field=None, reason=None):
    return {"loc": list(loc), "msg": msg, "type": type_, "field": field, "reason": reason or msg}


class RigError(ParameterError):
    """The ParameterError of one rig of a batch (``POST /api/frequencies/batch``): ``index`` in ``rigs``.

    Its 422 says where: ``loc = ["body", "rigs", index, name]`` (``name`` alone for a rig's own
    parameter, as pydantic's own errors of that rig are), the type of the rig's error kept."""

    def __init__(self, index: int, name: str, reason: str, kind: str = "parameter_error"):
        super().__init__(name, f"rig {index}: {reason}")
        self.index, self.kind, self.rig_reason = index, kind, reason

    @classmethod
    def of(cls, index: int, err: ParameterError) -> "RigError":
        return cls(index, err.name, err.reason, _kind(err))

    def __reduce__(self):   # across the worker processes, as ParameterError
        return (self.__class__, (self.index, self.name, self.rig_reason, self.kind))


#: the 422 ``type`` of the ParameterError subclasses that have their own (docs/api.md): a pretension at or past
#: buckling; valid parameters the solver cannot compute to full precision (an extreme but schema-valid rig)
_KINDS = {"BucklingError": "buckling", "SolverError": "solver_range"}


def _kind(err: ParameterError) -> str:
    return _KINDS.get(type(err).__name__, "parameter_error")


def parameter_error_answer(err: ParameterError, where: str = "body") -> JSONResponse:
    name = err.name
    if isinstance(err, RigError):
        loc = [where, "rigs", err.index] + ([name] if _in_params(name) else [])
        kind = err.kind
    else:   # a query string (GET /api/frequencies) has its parameters flat: ["query", "k"]
        loc = [where, "params", name] if _in_params(name) and where != "query" else [where, name]
        kind = _kind(err)
    return JSONResponse(status_code=422, content={"detail": [_item(loc, refusal(err), kind, name, err.reason)]})


def schema_error_words(loc: list, field, error: dict) -> tuple[str, str]:
    """``msg`` and ``reason`` of one error pydantic found at ``loc`` (``field`` its last name): at a rig parameter
    (``params``, a batch's ``rigs``, the query), the CLI's words for the same mistake (an unknown name:
    :func:`solver.errors.unknown_name`; a value outside the domain: the rig's refusal); else pydantic's."""
    msg = error.get("msg", "invalid")
    in_params = "params" in loc or "rigs" in loc
    if error.get("type") == "extra_forbidden" and in_params and isinstance(field, str):
        unknown = unknown_name(field, field, OVERRIDE_NAMES)       # as `--set`'s
        return refusal(unknown), unknown.reason
    if field in RULES and (in_params or loc[:1] == ["query"]):
        return _rule_words(field, error, msg, msg)
    return msg, msg


def _rule_words(name: str, error: dict, msg: str, reason: str) -> tuple[str, str]:
    """The words of a rig parameter the schema refused by its bounds: the solver's refusal when the value is
    outside the parameter's domain (the CLI's words: ``k: must be >= 0, got -1``), else the request range
    (solver/parameter_table.py), both as the table says them; other errors (a string for a number) keep
    pydantic's words."""
    rule, value = RULES.get(name), error.get("input")
    if isinstance(value, str):          # a query string's number
        try:
            value = float(value)
        except ValueError:
            return msg, reason
    if rule is None or not rule.is_number or isinstance(value, bool) or not isinstance(value, (int, float)):
        return msg, reason
    try:
        check_rule(rule, value)
    except ParameterError as err:
        return refusal(err), err.reason
    if rule.request_range is None:
        return msg, reason
    low, high = rule.request_range
    words = f"must be from {low:g} to {high:g} in an API request, got {value:g}"
    return f"{name}: {words}", words


def _allowed(request: Request, default: str) -> str:
    """The ``Allow`` of a 405: every method the OpenAPI document gives the request's path (GET and POST
    /api/frequencies are two routes, and Starlette names only the first that matches), else ``default``."""
    paths = request.app.openapi().get("paths", {})
    methods = {m.upper() for m in paths.get(request.url.path, {}) if m in ("get", "post", "put", "patch", "delete")}
    return ", ".join(sorted(methods)) if methods else default


def install(app: FastAPI) -> None:
    @app.exception_handler(ParameterError)
    async def _parameter_error(request: Request, err: ParameterError):
        return parameter_error_answer(err)

    @app.exception_handler(RequestValidationError)
    async def _validation_error(request: Request, err: RequestValidationError):
        items = []
        for e in err.errors():
            loc = [p for p in e.get("loc", ())]
            names = [p for p in loc if isinstance(p, str) and p not in ("body", "query", "path")]
            field = names[-1] if names else None
            error = (e.get("ctx") or {}).get("error")
            if isinstance(error, ParameterError):    # a check of ours the schema ran (a station's request range)
                loc, field = loc[:-1] + [error.name], error.name
                msg, reason = refusal(error), error.reason
            else:
                msg, reason = schema_error_words(loc, field, e)
            items.append(_item(loc, msg, e.get("type", "value_error"), field, reason))
        return JSONResponse(status_code=422, content={"detail": items})

    @app.exception_handler(StarletteHTTPException)
    async def _http_error(request: Request, err: StarletteHTTPException):
        if err.status_code == 400:      # a body that is not even JSON/UTF-8/multipart: invalid input, a 422
            reason = str(err.detail)
            return JSONResponse(status_code=422, content={"detail": [_item(["body"], reason, "body_error", "body", reason)]})
        if err.status_code == 405:      # every method of the path (GET and POST /api/frequencies are two routes)
            headers = dict(err.headers or {})
            headers["Allow"] = _allowed(request, headers.get("Allow", headers.get("allow", "")))
            headers.pop("allow", None)
            return await http_exception_handler(request, StarletteHTTPException(405, err.detail, headers=headers))
        return await http_exception_handler(request, err)

    @app.exception_handler(Exception)
    async def _unexpected(request: Request, err: Exception):
        log.exception("unexpected error on %s", request.url.path)
        return JSONResponse(status_code=500, content={"detail": f"internal error: {type(err).__name__}"})


class BodyLimit:
    """ASGI middleware: a request body over the limit is a 413 (by Content-Length or while it streams)."""

    def __init__(self, app: ASGIApp, json_limit: int = MAX_BODY_BYTES, upload_limit: int = MAX_UPLOAD_BYTES):
        self.app, self.json_limit, self.upload_limit = app, json_limit, upload_limit

    async def __call__(self, scope: Scope, receive: Receive, send: Send):
        if scope["type"] != "http":
            return await self.app(scope, receive, send)
        headers = dict(scope.get("headers") or [])
        ctype = headers.get(b"content-type", b"").decode("latin-1")
        limit = self.upload_limit if ctype.startswith("multipart/") else self.json_limit
        length = headers.get(b"content-length")
        too_big = JSONResponse(status_code=413, content={"detail": f"request body larger than {limit} bytes"})
        if length is not None:
            try:
                if int(length) > limit:
                    return await too_big(scope, receive, send)
            except ValueError:
                pass
        seen = 0

        async def limited_receive():
            nonlocal seen
            message = await receive()
            if message["type"] == "http.request":
                seen += len(message.get("body", b""))
                if seen > limit:
                    raise HTTPException(status_code=413, detail=f"request body larger than {limit} bytes")
            return message

        await self.app(scope, limited_receive, send)
