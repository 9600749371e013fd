"""Exception handlers: invalid input is a 422 with the field and the reason, never a 500."""
from __future__ import annotations

import logging

from fastapi import FastAPI, HTTPException, Request
from fastapi.exception_handlers import http_exception_handler
from fastapi.exceptions import RequestValidationError
from starlette.exceptions import HTTPException as StarletteHTTPException
from fastapi.responses import JSONResponse
from starlette.types import ASGIApp, Receive, Scope, Send

from cablelink.solver.parameters import PARAMETER_NAMES, ParameterError

from .limits import MAX_BODY_BYTES, MAX_UPLOAD_BYTES

log = logging.getLogger("cablelink.api")

#: names that live in the request's ``params`` object rather than at its top level
_PARAM_FIELDS = set(PARAMETER_NAMES) | {"material"}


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


def _kind(err: ParameterError) -> str:
    return "buckling" if type(err).__name__ == "BucklingError" else "parameter_error"


def parameter_error_answer(err: ParameterError, where: str = "body") -> JSONResponse:
    name = err.name
    if isinstance(err, RigError):
        loc = [where, "rigs", err.index] + ([name] if name in _PARAM_FIELDS else [])
        kind = err.kind
    else:   # a query string (GET /api/frequencies) has its parameters flat: ["query", "k"]
        loc = [where, "params", name] if name in _PARAM_FIELDS and where != "query" else [where, name]
        kind = _kind(err)
    return JSONResponse(status_code=422, content={"detail": [_item(loc, f"{name}: {err.reason}", kind, name, err.reason)]})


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
            items.append(_item(loc, e.get("msg", "invalid"), e.get("type", "value_error"), field, e.get("msg")))
        return JSONResponse(status_code=422, content={"detail": items})

    @app.exception_handler(ValueError)
    async def _value_error(request: Request, err: ValueError):   # a solver domain error that is not a ParameterError
        return JSONResponse(status_code=422, content={"detail": [_item(["body"], str(err), "value_error", None, str(err))]})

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

    @app.exception_handler(ArithmeticError)
    async def _arithmetic_error(request: Request, err: ArithmeticError):
        # Extreme but schema-valid parameters (L = 5e-324, k_hub = 5e-324, ...) that the solver's
        # root bracketing or float range cannot handle: the input's fault, so a 422, never a 500.
        reason = f"the solver cannot handle these parameters ({type(err).__name__}: {err})"
        return JSONResponse(status_code=422, content={"detail": [_item(["body", "params"], reason, "solver_range", "params", reason)]})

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
