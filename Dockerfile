# cablelink: the explorer (REST API + pages on 8000, 3D scene on 8080).
#   docker build -t cablelink . && docker run -p 8000:8000 -p 8080:8080 cablelink
FROM python:3.11-slim

ENV PYTHONDONTWRITEBYTECODE=1 \
    PYTHONUNBUFFERED=1 \
    PIP_NO_CACHE_DIR=1 \
    PIP_DISABLE_PIP_VERSION_CHECK=1

WORKDIR /build

# Dependencies first, from the lock alone (`make lock`: the exact versions the tests passed with, every file's
# hash checked, setuptools to build the wheel among them): this layer is rebuilt only when the lock changes.
COPY requirements.lock ./
RUN pip install --require-hashes --no-deps -r requirements.lock

# Then the package's sources (tests, benchmarks and most docs are not in the wheel), built into a wheel
# and installed as a user's `pip install` would: the image runs the wheel, not the source tree.
COPY pyproject.toml README.md __init__.py py.typed ./
COPY solver ./solver
COPY server ./server
COPY scenarios ./scenarios
COPY static ./static
COPY docs/conventions.md docs/classroom.md ./docs/
RUN pip wheel --no-deps --no-build-isolation --wheel-dir dist . && pip install --no-deps dist/cablelink-*.whl && \
    cd .. && rm -rf build

RUN useradd --create-home --uid 10001 cablelink
USER cablelink
WORKDIR /home/cablelink

EXPOSE 8000 8080
# the REST API's own liveness answer (status "ok", or "degraded" with a reason: the 3D scene died); no curl in a
# slim image, so Python's urllib. A first start imports numpy, scipy and viser: 20 s of grace.
HEALTHCHECK --interval=30s --timeout=5s --start-period=20s --retries=3 \
    CMD python -c "import json, sys, urllib.request; a = json.load(urllib.request.urlopen('http://127.0.0.1:8000/api/health', timeout=4)); sys.exit(a['status'] != 'ok')"
CMD ["cablelink", "serve", "--host", "0.0.0.0"]
