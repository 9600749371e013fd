"""The locked build (issue 24): the locks agree with pyproject.toml, and the version is written once.

``requirements-test.lock`` (what ``make`` installs: the package's dependencies, its test tools, setuptools to build
it) and ``requirements.lock`` (what the Dockerfile installs: the dependencies and setuptools) are written by
``make lock`` (uv, for CPython 3.11 on Linux x86-64). Here, for that platform's markers:

* every requirement of pyproject.toml (dependencies, the test extra, the build system) is pinned in its lock, and
  the pin satisfies the requirement's specifier;
* each lock holds exactly the closure of its requirements (the installed packages' own requirements followed):
  nothing missing, nothing stray;
* every pin carries a hash, the two locks pin one version of each package, and this venv has those versions;
* ``cablelink.__version__`` is the one version: the installed metadata, the OpenAPI schema and /api/health
  read it, and no other source file writes it.
"""
from __future__ import annotations

import re
import tomllib
from importlib import metadata
from pathlib import Path

import pytest
from packaging.markers import default_environment
from packaging.requirements import Requirement
from packaging.utils import canonicalize_name

ROOT = Path(__file__).resolve().parents[2]
#: the platform the locks are for (make lock: --python-version 3.11 --python-platform x86_64-manylinux_2_28)
PLATFORM = {**default_environment(), "sys_platform": "linux", "platform_system": "Linux", "os_name": "posix",
            "platform_machine": "x86_64", "python_version": "3.11", "implementation_name": "cpython",
            "platform_python_implementation": "CPython"}


def read_lock(path: Path) -> dict[str, tuple[str, list[str]]]:
    """``{canonical name: (version, [hashes])}`` of a requirements file written by ``uv pip compile``."""
    pins: dict[str, tuple[str, list[str]]] = {}
    name = None
    for line in path.read_text().splitlines():
        pin = re.match(r"^([A-Za-z0-9][A-Za-z0-9._-]*)==(\S+)", line)
        if pin:
            name = canonicalize_name(pin.group(1))
            assert name not in pins, f"{path.name}: {name} pinned twice"
            pins[name] = (pin.group(2), [])
        elif line.strip().startswith("--hash=") and name:
            pins[name][1].append(line.strip().split("=", 1)[1].rstrip(" \\"))
        elif line.strip() and not line.lstrip().startswith("#"):
            pytest.fail(f"{path.name}: a line that is neither a pin, a hash nor a comment: {line!r}")
    return pins


def _applies(req: Requirement, extras=("",)) -> bool:
    return req.marker is None or any(req.marker.evaluate({**PLATFORM, "extra": e}) for e in extras)


def _project():
    return tomllib.loads((ROOT / "pyproject.toml").read_text())


def requirements(test: bool) -> list[Requirement]:
    """pyproject.toml's requirements for the platform: the dependencies and the build system, and the test extra."""
    project = _project()
    reqs = [*project["project"]["dependencies"], *project["build-system"]["requires"]]
    if test:
        reqs += project["project"]["optional-dependencies"]["test"]
    return [r for r in map(Requirement, reqs) if _applies(r)]


def closure(reqs: list[Requirement]) -> set[str]:
    """The canonical names of ``reqs`` and of everything their installed distributions require, for the platform."""
    seen: set[str] = set()
    todo = [(r, ("",)) for r in reqs]
    while todo:
        req, _ = todo.pop()
        name = canonicalize_name(req.name)
        extras = ("", *sorted(req.extras))
        new_extras = name not in seen or req.extras
        seen.add(name)
        if not new_extras:
            continue
        for sub in map(Requirement, metadata.requires(req.name) or []):
            if _applies(sub, extras) and (canonicalize_name(sub.name) not in seen or sub.extras):
                todo.append((sub, extras))
    return seen


LOCKS = {"requirements-test.lock": True, "requirements.lock": False}


@pytest.mark.parametrize("lock,test", LOCKS.items())
def test_every_requirement_of_pyproject_is_pinned_in_the_lock_within_its_specifier(lock, test):
    pins = read_lock(ROOT / lock)
    for req in requirements(test):
        name = canonicalize_name(req.name)
        assert name in pins, f"{lock}: {req} is not pinned (run make lock)"
        assert req.specifier.contains(pins[name][0], prereleases=True), \
            f"{lock}: {name}=={pins[name][0]} does not satisfy pyproject.toml's {req} (run make lock)"


@pytest.mark.parametrize("lock,test", LOCKS.items())
def test_the_lock_holds_exactly_the_closure_of_its_requirements(lock, test):
    pins = set(read_lock(ROOT / lock))
    needed = closure(requirements(test))
    assert not needed - pins, f"{lock}: required but not pinned: {sorted(needed - pins)} (run make lock)"
    assert not pins - needed, f"{lock}: pinned but required by nothing: {sorted(pins - needed)} (run make lock)"


def test_every_pin_has_a_hash_and_both_locks_pin_one_version_and_this_venv_has_it():
    test_pins, image_pins = read_lock(ROOT / "requirements-test.lock"), read_lock(ROOT / "requirements.lock")
    for lock, pins in (("requirements-test.lock", test_pins), ("requirements.lock", image_pins)):
        assert all(hashes and all(h.startswith("sha256:") for h in hashes) for _, hashes in pins.values()), lock
    assert set(image_pins) < set(test_pins)
    assert {n: v for n, (v, _) in image_pins.items()} == {n: test_pins[n][0] for n in image_pins}
    installed = {canonicalize_name(d.metadata["Name"]): d.version for d in metadata.distributions()}
    off = {n: (v, installed.get(n)) for n, (v, _) in test_pins.items() if installed.get(n) != v}
    assert not off, f"this venv differs from requirements-test.lock (pinned, installed): {off} (make install)"


def test_one_version_source(client):
    from cablelink import __version__

    assert re.fullmatch(r"\d+\.\d+\.\d+", __version__)
    assert _project()["tool"]["setuptools"]["dynamic"]["version"] == {"attr": "cablelink.__version__"}
    assert metadata.version("cablelink") == __version__
    assert client.get("/openapi.json").json()["info"]["version"] == __version__
    assert client.get("/api/health").json()["version"] == __version__
    literal = re.compile(rf"""["']{re.escape(__version__)}["']""")
    writers = [str(p.relative_to(ROOT)) for folder in ("solver", "server", "static")
               for p in (ROOT / folder).rglob("*") if p.suffix in (".py", ".js", ".html") and
               literal.search(p.read_text(errors="replace"))]
    assert writers == [], f"the version written again in {writers}: read cablelink.__version__"
