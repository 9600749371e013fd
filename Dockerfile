# cablelink: the explorer (REST API + pages on 8000, 3D scene on 8080).
#   docker build -t cablelink . && docker run -p 8000:8000 -p 8080:8080 cablelink
FROM python:3.11-slim

ENV PYTHONDONTWRITEBYTECODE=1 \
    PYTHONUNBUFFERED=1 \
    PIP_NO_CACHE_DIR=1 \
    PIP_DISABLE_PIP_VERSION_CHECK=1

WORKDIR /build

# Dependencies first, from pyproject.toml alone: this layer is rebuilt only when they change.
COPY pyproject.toml ./
RUN python -c "import tomllib; print('\n'.join(tomllib.load(open('pyproject.toml', 'rb'))['project']['dependencies']))" > requirements.txt && pip install -r requirements.txt

# Then the package's sources (tests, benchmarks and most docs are not in the wheel), built into a wheel
# and installed as a user's `pip install` would: the image runs the wheel, not the source tree.
COPY README.md __init__.py py.typed ./
COPY solver ./solver
COPY server ./server
COPY scenarios ./scenarios
COPY static ./static
COPY docs/conventions.md docs/classroom.md ./docs/
RUN pip wheel --no-deps --wheel-dir dist . && pip install --no-deps dist/cablelink-*.whl && cd .. && rm -rf build

RUN useradd --create-home --uid 10001 cablelink
USER cablelink
WORKDIR /home/cablelink

EXPOSE 8000 8080
CMD ["cablelink", "serve", "--host", "0.0.0.0"]
