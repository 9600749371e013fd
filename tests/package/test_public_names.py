"""The Python names docs/conventions.md promises to scripts (its "The Python package" section) import."""
from __future__ import annotations

import importlib
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def promised_names() -> list[tuple[str, str]]:
    text = (ROOT / "docs" / "conventions.md").read_text()
    section = text.split("### The Python package", 1)[1].split("\n#", 1)[0]
    names = section.split("The Python names a script may use", 1)[1]
    pairs = []
    # "`A`, `B` (`cablelink.x.y`...)": every backticked name before a parenthesised module
    for group, module in re.findall(r"((?:`\w+`(?:,\s*|\s+))+)\(`(cablelink\.[\w.]+)`", names):
        pairs += [(module, name) for name in re.findall(r"`(\w+)`", group)]
    return pairs


def test_every_promised_name_imports():
    pairs = promised_names()
    assert len(pairs) >= 15, pairs        # the section lists them all: a broken parse must not pass
    missing = [f"{m}.{n}" for m, n in pairs if not hasattr(importlib.import_module(m), n)]
    assert not missing, missing


def test_every_code_package_is_in_the_wheel():
    """Each folder of solver/ and server/ holding an __init__.py is listed in pyproject's packages: a
    forgotten one installs from the tree (-e) but is missing from the wheel."""
    import tomllib

    listed = set(tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])
    found = {"cablelink." + ".".join(init.parent.relative_to(ROOT).parts)
             for top in ("solver", "server") for init in (ROOT / top).rglob("__init__.py")}
    assert found, "no package found"
    assert found <= listed, sorted(found - listed)


def test_every_promised_module_is_type_checked():
    """`make lint` runs mypy on pyproject's ``[tool.mypy] packages``: every module the section names is
    among them (a module added to the contract is checked from then on)."""
    import tomllib

    checked = set(tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["mypy"]["packages"])
    promised = {module for module, _ in promised_names()}
    assert len(promised) >= 9, promised
    assert promised <= checked, sorted(promised - checked)
