"""The FastAPI application: REST API under /api, OpenAPI at /docs, static/ at /, and the viser scene.

:func:`create_app` builds it; its lifespan starts the 3D explorer (a viser
server in a child process, :mod:`server.scene_process`, so its animation never
holds this process's interpreter lock) and stops it on shutdown, so ``uvicorn``
owning the main thread and its signals stops both.
"""
from __future__ import annotations

import gc
import logging
import os
from contextlib import asynccontextmanager
from pathlib import Path

from fastapi import FastAPI, HTTPException
from fastapi.responses import FileResponse, HTMLResponse, Response
from fastapi_offline import FastAPIOffline

from .. import __version__
from . import api
from .api import errors
from .api.client_schema import for_generators
from .api.deps import ExplorerState, shutdown_workers
from .api.response_cache import ResponseCache

log = logging.getLogger("cablelink.app")

STATIC_DIR = Path(os.environ.get("CABLELINK_STATIC", Path(__file__).resolve().parent.parent / "static"))
#: the project's own documents (docs/*.md), served read-only at /doc/NAME.md
DOCS_DIR = Path(os.environ.get("CABLELINK_DOCS", Path(__file__).resolve().parent.parent / "docs"))
#: the documents /doc/ serves (a fixed list: nothing else under docs/ is reachable)
SERVED_DOCS = ("conventions.md", "classroom.md")


def plotly_js_path() -> Path:
    """plotly.min.js of the installed plotly package (never a CDN)."""
    import plotly

    return Path(plotly.__file__).resolve().parent / "package_data" / "plotly.min.js"


def create_app(*, viser_host: str | None = "127.0.0.1", viser_port: int | None = 8080,
               max_viewers: int | None = None, teacher_code: str | None = None) -> FastAPI:
    """The app; ``viser_port=None`` runs without the 3D explorer (REST tests); ``max_viewers`` bounds
    the explorer's browsers (default :data:`server.scene.MAX_CLIENTS`); ``teacher_code`` is the code a
    browser gives to lead the class (None: the scene makes one and logs it)."""
    state = ExplorerState()

    @asynccontextmanager
    async def lifespan(app: FastAPI):
        scene = None
        if viser_port is not None:
            from .scene_process import SupervisedScene

            # raises if the port is taken; afterwards restarted after any exit of its process
            scene = SupervisedScene(host=viser_host, port=viser_port, max_clients=max_viewers,
                                    teacher_code=teacher_code)
            state.scene = scene
            log.info("3D explorer on http://%s:%d (process %d)", viser_host, scene.port, scene.pid)
        # Everything imported and built so far lives as long as the server: take it out of the garbage
        # collector's view. A full collection then scans only what requests made (~1 ms), not the ~10^5
        # objects of numpy, scipy, pydantic and plotly (30-40 ms, measured with gc.callbacks under load).
        gc.collect()
        gc.freeze()
        try:
            yield
        finally:
            if scene is not None:
                state.scene = None
                scene.stop()
            shutdown_workers()

    # FastAPI's own /docs and /redoc load Swagger UI and ReDoc from a CDN: a classroom may be offline.
    app = FastAPIOffline(
        static_url="/vendor/docs",
        redoc_url=None,             # ReDoc fetches its logo from its CDN even when bundled; /docs is the contract
        title="cablelink",
        version=__version__,
        summary="Single-link flexible manipulator with two cables (Tang et al. 2021): frequencies, sweeps, "
                "time simulation, calibration",
        description="REST API of the project's [conventions](/doc/conventions.md). Invalid input answers 422 with the field and the reason; "
                    "heavy jobs (sweep, simulate, calibrate) answer 429 with Retry-After when the server is busy.",
        lifespan=lifespan,
    )
    app.state.explorer = state
    errors.install(app)
    app.add_middleware(ResponseCache, paths=frozenset({"/api/frequencies", "/api/frequencies/batch"}))
    app.add_middleware(errors.BodyLimit)            # added last: the outermost, so it also bounds the cache's reads
    app.include_router(api.router)

    def openapi() -> dict:
        """FastAPI's document, made once, in the shape client generators handle (:mod:`.api.client_schema`)."""
        if app.openapi_schema is None:
            app.openapi_schema = for_generators(FastAPI.openapi(app))
        return app.openapi_schema

    # FastAPI's documented hook ("Extending OpenAPI": assign app.openapi), which its class types as a method;
    # FastAPIOffline builds the app, so there is no subclass to override it in
    app.openapi = openapi  # type: ignore[method-assign]

    @app.get("/vendor/plotly.min.js", include_in_schema=False)
    def plotly_js():
        path = plotly_js_path()
        if not path.is_file():
            raise HTTPException(status_code=404, detail="plotly.min.js is not in the installed plotly package")
        return FileResponse(path, media_type="application/javascript",
                            headers={"Cache-Control": "public, max-age=86400"})

    @app.get("/favicon.ico", include_in_schema=False)
    def favicon():
        """No icon (the pages declare an empty one; a browser showing /doc/*.md as text asks for this)."""
        return Response(status_code=204)

    @app.get("/doc/{name}", include_in_schema=False)
    def project_doc(name: str):
        """The project's own docs/conventions.md and docs/classroom.md, read-only: NAME.md as text, NAME.html
        rendered (:mod:`.doc_pages`)."""
        page = name.endswith(".html")
        source = name[: -len(".html")] + ".md" if page else name
        target = DOCS_DIR / source
        if source not in SERVED_DOCS or not target.is_file():
            served = ", ".join(f"{d}, {d[:-3]}.html" for d in SERVED_DOCS)
            raise HTTPException(status_code=404, detail=f"no document {name!r} (served: {served})")
        if page:
            from .doc_pages import render_doc
            return HTMLResponse(render_doc(target.read_text(encoding="utf-8"), source, SERVED_DOCS))
        return FileResponse(target, media_type="text/plain; charset=utf-8")

    root = STATIC_DIR.resolve()

    @app.get("/", include_in_schema=False)
    def index():
        return static_file("index.html")

    @app.get("/{name}", include_in_schema=False)
    def static_file(name: str):
        """static/ at / (flat: a route per name, not a mount, so /api paths keep their own 405 and Allow)."""
        target = (root / name).resolve()
        if target.parent != root or not target.is_file():
            raise HTTPException(status_code=404, detail="not found")
        return FileResponse(target)

    return app
